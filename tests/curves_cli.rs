//! `workloop curves`: the TOML it prints is the exchange format (it parses back into the same
//! control points, to the bit, and a config made of it runs the same model), and its figure
//! files are a PNG and an SVG.

use workloop::config::LoadedConfig;
use workloop::model::curves::CurveKind;

mod common;
use common::{example, run, text};

fn p_star(lc: &LoadedConfig) -> f64 {
    let model = lc.build_root().unwrap();
    workloop::sim::simulate(&model, &lc.settings(&model))
        .unwrap()
        .p_star()
}

/// Runs `curves` on the example with `sets`, checks the files, and returns the printed TOML.
fn curves(sets: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let mut args = vec!["curves", ex.to_str().unwrap(), "-o", "fig"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = run(dir.path(), &args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let png = std::fs::read(dir.path().join("fig.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && &png[12..16] == b"IHDR");
    let (w, h) = (
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        u32::from_be_bytes(png[20..24].try_into().unwrap()),
    );
    assert!(w >= 600 && h >= 200, "{w} x {h}");
    let svg = std::fs::read_to_string(dir.path().join("fig.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
    for name in ["force", "length", "velocity"] {
        assert!(svg.contains(name), "the SVG has no label with {name}");
    }
    text(&o.stdout)
}

fn check_round_trip(sets: &[&str]) {
    let printed = curves(sets);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let lc = LoadedConfig::from_file(&example(), &sets).unwrap();
    // The printed points, read as plain TOML, are the config's to the bit.
    let table: toml::Table = toml::from_str(&printed).expect("curves prints TOML");
    for kind in [
        CurveKind::ForceVelocity,
        CurveKind::ActiveForceLength,
        CurveKind::PassiveForceLength,
    ] {
        let want = lc.config.curves.points(kind).unwrap();
        let got: Vec<[f64; 2]> = table["curves"][kind.name()]["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                let p = p.as_array().unwrap();
                [p[0].as_float().unwrap(), p[1].as_float().unwrap()]
            })
            .collect();
        assert_eq!(got, want, "{}", kind.name());
    }
    // Pasted into a config (the example's other keys, these curves), it is the same model.
    let pasted = LoadedConfig::from_text(&printed, "printed", &[]).unwrap();
    for kind in [
        CurveKind::ForceVelocity,
        CurveKind::ActiveForceLength,
        CurveKind::PassiveForceLength,
    ] {
        assert!(!pasted.config.curves.is_parametric(kind));
        assert_eq!(
            pasted.config.curves.points(kind).unwrap(),
            lc.config.curves.points(kind).unwrap()
        );
    }
    let mut other: Vec<String> = sets.clone();
    other.retain(|s| !s.starts_with("curves."));
    let pasted = LoadedConfig::from_text(&printed, "printed", &other).unwrap();
    assert_eq!(p_star(&pasted).to_bits(), p_star(&lc).to_bits());
}

/// The defaults: force-velocity as points, the force-length curves from their parameters.
#[test]
fn curves_of_the_example_round_trip() {
    check_round_trip(&[]);
}

/// Points given in the config come back as given.
#[test]
fn curves_given_as_points_come_back_as_given() {
    check_round_trip(&[
        "curves.passive_force_length.points=[[0.7, 0.0], [1.1, 0.0], [1.45, 0.35], [1.65, 1.0]]",
        "curves.force_velocity.points=[[-1, 0], [-0.5, 0.1], [-0.2, 0.45], [0, 1], [0.1, 1.3], [0.4, 1.5], [1, 1.5]]",
    ]);
}
