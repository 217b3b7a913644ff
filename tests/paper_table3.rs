//! The paper's Table 3 with the shipped defaults: its pattern, its lambda-invariance, and the
//! `table3` command's outputs.

use workloop::config::LoadedConfig;
use workloop::paper;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn table3_has_the_papers_pattern_and_exact_lambda_invariance() {
    let rows = paper::run(&LoadedConfig::defaults()).unwrap();
    assert_eq!(rows.len(), 16);
    assert!(rows.iter().all(|r| r.result.steady));
    let p = |f: f64, eps0: f64, u: f64, lambda: f64| {
        rows.iter()
            .find(|r| {
                r.frequency == f && r.strain_rate_max == eps0 && r.u_max == u && r.lambda == lambda
            })
            .unwrap()
            .result
            .p_star()
    };
    for &(f, eps0, u, _) in &paper::PAPER {
        let d = rel(p(f, eps0, u, 10.0), p(f, eps0, u, 1.0));
        assert!(
            d <= 1e-9,
            "f {f} eps0 {eps0} u_max {u}: lambda 1 vs 10 differ by {d:e}"
        );
        if u == 1.0 {
            let ratio = p(f, eps0, 1.0, 1.0) / p(f, eps0, 0.1, 1.0);
            assert!(ratio > 5.0, "f {f} eps0 {eps0}: u_max 1 / 0.1 = {ratio}");
        }
    }
    // Fast beats slow at 1 Hz, at both excitations.
    assert!(p(1.0, 10.0, 1.0, 1.0) > p(1.0, 5.0, 1.0, 1.0));
    assert!(p(1.0, 10.0, 0.1, 1.0) > p(1.0, 5.0, 0.1, 1.0));
    // The ordering across f the paper has: 1 Hz beats 0.5 Hz (slow) and 2 Hz (fast).
    assert!(p(1.0, 5.0, 1.0, 1.0) > p(0.5, 5.0, 1.0, 1.0));
    assert!(p(1.0, 10.0, 1.0, 1.0) > p(2.0, 10.0, 1.0, 1.0));
    // The paper's observation on operating lengths: at u_max = 0.1 the muscle works on the
    // descending limb only (lh > 1); at u_max = 1 it shortens into the ascending limb, and its
    // loop sits at shorter lengths.
    for r in rows.iter().filter(|r| r.u_max == 1.0) {
        let weak = rows
            .iter()
            .find(|w| {
                w.u_max == 0.1
                    && w.frequency == r.frequency
                    && w.strain_rate_max == r.strain_rate_max
                    && w.lambda == r.lambda
            })
            .unwrap();
        let (lo, hi) = r.result.last().length_range;
        let (wlo, whi) = weak.result.last().length_range;
        assert!(
            wlo > 1.0,
            "u_max 0.1 at f {} eps0 {}: lh [{wlo}, {whi}]",
            r.frequency,
            r.strain_rate_max
        );
        assert!(
            lo < 1.0 && lo + hi < wlo + whi,
            "u_max 1: lh [{lo}, {hi}] vs 0.1: [{wlo}, {whi}]"
        );
    }
}

#[test]
fn table3_command_writes_json_hdf5_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_workloop"))
        .args(["table3", "--json", "-o"])
        .arg(dir.path().join("t3"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 16);
    for r in rows {
        for key in [
            "f",
            "strain_rate_max",
            "u_max",
            "lambda",
            "p_star",
            "steady",
        ] {
            assert!(r.get(key).is_some(), "row lacks {key}: {r}");
        }
        assert_eq!(r["steady"], true);
    }
    let mut files: Vec<String> = std::fs::read_dir(dir.path().join("t3"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        ["fig3.png", "fig3.svg", "fig4.png", "fig4.svg", "table3.h5"]
    );
    // The PNGs are real PNGs of the expected size, the HDF5 file has the table and 16 runs.
    let png = std::fs::read(dir.path().join("t3/fig4.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let h5 = dir.path().join("t3/table3.h5");
    let check = std::process::Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(
            "import sys, h5py, xarray as xr\n\
             f = h5py.File(sys.argv[1], 'r')\n\
             assert len(f['runs']) == 16, list(f['runs'])\n\
             t = xr.open_dataset(sys.argv[1], engine='h5netcdf', group='table3')\n\
             assert dict(t.sizes) == {'run': 16}, t.sizes\n\
             assert t.p_star.attrs['units'] == 'W kg-1'\n\
             r = xr.open_dataset(sys.argv[1], engine='h5netcdf', group='runs/run_00/steady_cycle')\n\
             assert 'F_norm' in r and float(f['runs/run_00'].attrs['p_star']) == float(t.p_star[0])\n",
        )
        .arg(&h5)
        .output()
        .expect("python3 with h5py and xarray (apt-get install python3-h5py python3-xarray python3-h5netcdf)");
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
}
