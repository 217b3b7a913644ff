//! Every CSV reader on the shared `csv`-crate helper (`workloop::io::csv_in`): comma, tab and
//! semicolon files read alike, columns chosen by name or 1-based index, and a malformed file
//! is one line naming the file and line, exit 2. (`analyze`'s reader: tests/analyze.rs.)

use std::path::Path;
use workloop::config::formulations::prescribed_length::read_table;
use workloop::io::reference_h5::read_reference;

mod common;
use common::{example, repo, run, text};

/// The same rows with `sep` between the fields.
fn join(rows: &[Vec<String>], sep: &str) -> String {
    rows.iter().map(|r| r.join(sep) + "\n").collect()
}

fn one_line_exit_2(o: &std::process::Output, file: &str, says: &str) {
    common::refused(o, &[file, says]);
}

/// `compare`'s CSV OTHER: the reference's own series with x moved by 1e-6 m, written with
/// tabs and with semicolons (and a comment, a column order of its own and an extra column),
/// gives exactly that error for x and none for a and xdot; a short row is refused, and so is
/// a file without a state column, unless `--states` leaves that state out.
#[test]
fn compare_csv_tab_and_semicolon() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let o = run(
        dir.path(),
        &[
            "reference",
            ex.to_str().unwrap(),
            "-o",
            "ref.h5",
            "--times",
            "0,0.3,0.7,1.2,2",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let r = read_reference(&dir.path().join("ref.h5")).unwrap();
    assert_eq!(r.names, ["a", "x", "xdot"]);
    let mut rows = vec![vec!["xdot", "time", "extra", "x", "a"]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()];
    for k in 0..r.t.len() {
        rows.push(vec![
            format!("{:e}", r.columns[2][k]),
            format!("{:e}", r.t[k]),
            "7".into(),
            format!("{:e}", r.columns[1][k] + 1e-6),
            format!("{:e}", r.columns[0][k]),
        ]);
    }
    for (name, sep) in [("tab.csv", "\t"), ("semi.csv", ";")] {
        std::fs::write(
            dir.path().join(name),
            format!("# {name}\n{}", join(&rows, sep)),
        )
        .unwrap();
        let o = run(dir.path(), &["compare", "ref.h5", name, "--json"]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let by = |n: &str| {
            v.as_array()
                .unwrap()
                .iter()
                .find(|c| c["name"] == n)
                .unwrap()["max_abs"]
                .as_f64()
                .unwrap()
        };
        // {:e} prints the shortest representation that reads back exactly.
        assert_eq!(by("a"), 0.0, "{name}");
        assert_eq!(by("xdot"), 0.0, "{name}");
        let want = (0..r.t.len())
            .map(|k| ((r.columns[1][k] + 1e-6) - r.columns[1][k]).abs())
            .fold(0.0, f64::max);
        assert_eq!(by("x"), want, "{name}");
    }
    // Line 4 (after the comment and the header, the second data row) has a field missing.
    let mut bad = rows.clone();
    bad[2].pop();
    std::fs::write(
        dir.path().join("bad.csv"),
        format!("# c\n{}", join(&bad, ";")),
    )
    .unwrap();
    let o = run(dir.path(), &["compare", "ref.h5", "bad.csv"]);
    one_line_exit_2(&o, "bad.csv", "line 4: 4 fields, the header has 5");

    // A state column missing (xdot) was compared as if the others were all: it is refused,
    // naming it, unless --states chooses the states compared.
    let partial: Vec<Vec<String>> = rows.iter().map(|r| r[1..].to_vec()).collect();
    std::fs::write(dir.path().join("partial.csv"), join(&partial, ",")).unwrap();
    let o = run(dir.path(), &["compare", "ref.h5", "partial.csv"]);
    one_line_exit_2(
        &o,
        "partial.csv",
        "no column for the reference's state xdot",
    );
    assert!(
        text(&o.stderr).contains("--states a,x"),
        "{}",
        text(&o.stderr)
    );
    let o = run(
        dir.path(),
        &[
            "compare",
            "ref.h5",
            "partial.csv",
            "--states",
            "x,a",
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(common::compared_states(&v), ["a", "x"]);
    for (states, needle) in [
        (
            "a,v",
            "`v` is not a state of the reference (its states: a, x, xdot)",
        ),
        ("a,a", "`a` is given twice"),
        ("xdot", "none of the states compared (xdot) is a column"),
    ] {
        let o = run(
            dir.path(),
            &["compare", "ref.h5", "partial.csv", "--states", states],
        );
        one_line_exit_2(
            &o,
            if states == "xdot" {
                "partial.csv"
            } else {
                "--states"
            },
            needle,
        );
    }
}

/// `fit`'s data: the shipped comma file, and the same points with tabs or semicolons, a
/// header with an SD column, the columns chosen by name or by index, fit to the same curve;
/// a short row and an unknown column are refused.
#[test]
fn fit_data_tab_and_semicolon() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = repo("data/active_force_length_tomalka_2017.csv");
    let fit = |file: &Path, extra: &[&str]| {
        let mut args = vec![
            "fit",
            "--curve",
            "active-force-length",
            file.to_str().unwrap(),
            "-o",
            "fit",
            "--max-evals",
            "1500",
            "--force",
        ];
        args.extend(extra);
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(0), "{file:?}: {}", text(&o.stderr));
        text(&o.stdout)
    };
    let want = fit(&shipped, &[]);
    // The points, as this test reads them: numeric rows of two comma-separated fields.
    let points: Vec<(String, String)> = std::fs::read_to_string(&shipped)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let mut f = l.split(',').map(str::trim);
            let (x, y) = (f.next()?, f.next()?);
            (x.parse::<f64>().is_ok() && y.parse::<f64>().is_ok()).then(|| (x.into(), y.into()))
        })
        .collect();
    assert_eq!(points.len(), 24);
    assert!(want.contains("on 24 points"), "{want}");
    // SD first: x and y are found by name.
    let mut named = vec![vec!["SD".to_string(), "x".into(), "y".into()]];
    named.extend(
        points
            .iter()
            .map(|(x, y)| vec!["0.05".into(), x.clone(), y.clone()]),
    );
    std::fs::write(dir.path().join("named.tsv"), join(&named, "\t")).unwrap();
    assert_eq!(fit(&dir.path().join("named.tsv"), &[]), want);
    // No names x and y: by index, or by the header's own names.
    let mut other = vec![vec!["length".to_string(), "sd".into(), "force".into()]];
    other.extend(
        points
            .iter()
            .map(|(x, y)| vec![x.clone(), "0.1".into(), y.clone()]),
    );
    std::fs::write(dir.path().join("other.csv"), join(&other, ";")).unwrap();
    assert_eq!(
        fit(&dir.path().join("other.csv"), &["--x", "1", "--y", "3"]),
        want
    );
    assert_eq!(
        fit(
            &dir.path().join("other.csv"),
            &["--x", "length", "--y", "force"]
        ),
        want
    );

    let o = run(
        dir.path(),
        &[
            "fit",
            "--curve",
            "active-force-length",
            "other.csv",
            "--x",
            "1",
            "--y",
            "tension",
        ],
    );
    one_line_exit_2(&o, "other.csv", "--y tension: no such column");
    let mut short = other.clone();
    short[3].pop();
    std::fs::write(dir.path().join("short.csv"), join(&short, ";")).unwrap();
    let o = run(
        dir.path(),
        &[
            "fit",
            "--curve",
            "active-force-length",
            "short.csv",
            "--y",
            "3",
        ],
    );
    one_line_exit_2(
        &o,
        "short.csv",
        "line 4: expected 3 columns (x, y, ...), got 2",
    );
}

/// The prescribed_length table: tab and semicolon files, the columns in either order and
/// with an extra one, give a spline through the same samples; bad rows are named by line.
#[test]
fn prescribed_length_table_tab_and_semicolon() {
    let dir = tempfile::tempdir().unwrap();
    let f = 2.0;
    let n = 40;
    let samples: Vec<(f64, f64)> = (0..n)
        .map(|j| {
            let t = j as f64 / n as f64 / f;
            (t, 1.0 + 0.1 * (2.0 * std::f64::consts::PI * f * t).sin())
        })
        .collect();
    let mut rows = vec![vec!["lh".to_string(), "note".into(), "t".into()]];
    rows.extend(
        samples
            .iter()
            .map(|(t, l)| vec![format!("{l:e}"), "x".into(), format!("{t:e}")]),
    );
    for (name, sep) in [("table.tsv", "\t"), ("table.csv", ";")] {
        let path = dir.path().join(name);
        std::fs::write(&path, format!("# {name}\n{}", join(&rows, sep))).unwrap();
        let sp = read_table(&path, f).unwrap_or_else(|e| panic!("{e}"));
        // The spline interpolates the samples, at q = f t.
        for (t, l) in &samples {
            let (v, _, _) = sp.eval(t * f);
            assert!((v - l).abs() <= 1e-14, "{name}: at t = {t}: {v} vs {l}");
        }
    }
    for (text_, says) in [
        ("t;lh\n0;1\n0.1;x\n", "line 3: not two numbers t,lh"),
        (
            "t\tlh\n0\t1\n0.1\n",
            "line 3: expected 2 columns as the header (t,lh), got 1",
        ),
        ("time;length\n0;1\n", "the first line must be `t,lh`"),
    ] {
        let path = dir.path().join("bad.csv");
        std::fs::write(&path, text_).unwrap();
        let Err(e) = read_table(&path, f) else {
            panic!("{text_:?} is accepted")
        };
        assert!(e.contains("bad.csv") && e.contains(says), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}
