//! The parameter declarations: one per key, and each key is what `--set KEY=VALUE` sets.

use std::collections::BTreeSet;
use workloop::config::LoadedConfig;
use workloop::model::{Domain, Param};

fn all() -> Vec<Param> {
    LoadedConfig::defaults().params()
}

/// A value inside the domain, away from the default.
fn inside(p: &Param, default: f64) -> f64 {
    match p.domain {
        Domain::Positive => default * 1.25 + 0.5,
        Domain::NonNegative => default + 0.25,
        Domain::UnitOpen | Domain::UnitClosed | Domain::UnitLeftOpen => {
            if default > 0.5 {
                0.375
            } else {
                0.625
            }
        }
        Domain::Count(max) => {
            if default < f64::from(max) {
                default + 1.0
            } else {
                default - 1.0
            }
        }
    }
}

#[test]
fn names_and_keys_are_unique() {
    let ps = all();
    assert_eq!(ps.len(), 15, "{ps:?}");
    let names: BTreeSet<&str> = ps.iter().map(|p| p.name).collect();
    let keys: BTreeSet<&str> = ps.iter().map(|p| p.key).collect();
    assert_eq!(names.len(), ps.len());
    assert_eq!(keys.len(), ps.len());
}

#[test]
fn each_key_is_what_set_sets_and_the_typed_setter_agrees() {
    let base = LoadedConfig::defaults();
    for p in all() {
        let default = base.get(&p).expect("every declared parameter has a value");
        // A strain rate other than 5 or 10 needs tau_act (Table 1 gives only those).
        let mut extra: Vec<String> = vec![];
        if p.key == "muscle.strain_rate_max" {
            extra.push("muscle.tau_act=0.03".into());
        }
        if p.key == "oscillator.f_d" || p.key == "excitation.frequency" {
            extra.push("oscillator.retune=false".into());
        }
        let v = inside(&p, default);
        let mut sets = extra.clone();
        sets.push(format!("{}={v:?}", p.key));
        let by_text = LoadedConfig::from_text("", "test", &sets)
            .unwrap_or_else(|e| panic!("{}: {}", p.key, e.render()));
        assert_eq!(by_text.get(&p), Some(v), "{}", p.key);
        let typed = LoadedConfig::from_text("", "test", &extra)
            .unwrap()
            .with_values(&[(p, v)])
            .unwrap();
        assert_eq!(typed.config, by_text.config, "{}", p.key);
        // Outside the domain: refused by both routes, naming the key.
        let bad = -1.0;
        let mut sets = extra.clone();
        sets.push(format!("{}={bad:?}", p.key));
        let e = LoadedConfig::from_text("", "test", &sets).unwrap_err();
        assert!(e.render().contains(p.key), "{}", e.render());
        assert_eq!(e.exit_code(), 2);
        let e = base.with_values(&[(p, bad)]).unwrap_err();
        assert!(e.render().contains(p.key), "{}", e.render());
    }
}

#[test]
fn domains_hold_what_they_say() {
    assert!(Domain::Positive.contains(1e-300) && !Domain::Positive.contains(0.0));
    assert!(Domain::NonNegative.contains(0.0) && !Domain::NonNegative.contains(-1e-300));
    assert!(!Domain::UnitOpen.contains(0.0) && !Domain::UnitOpen.contains(1.0));
    assert!(Domain::UnitClosed.contains(0.0) && Domain::UnitClosed.contains(1.0));
    assert!(!Domain::UnitLeftOpen.contains(0.0) && Domain::UnitLeftOpen.contains(1.0));
    let count = Domain::Count(1000);
    assert!(count.contains(1.0) && count.contains(1000.0) && count.contains(8.0));
    assert!(!count.contains(0.0) && !count.contains(1001.0) && !count.contains(7.5));
    assert!(!count.is_continuous() && Domain::Positive.is_continuous());
    for d in [
        Domain::Positive,
        Domain::NonNegative,
        Domain::UnitOpen,
        Domain::UnitClosed,
        Domain::UnitLeftOpen,
        count,
    ] {
        assert!(!d.contains(f64::NAN) && !d.contains(f64::INFINITY), "{d:?}");
    }
}
