//! The `workloop simulate` command on bad input: every mistake exits 2 with one line on
//! stderr that names the file or key, the value and what is allowed, never panics, and leaves
//! no output (nor temporary) file behind. Plus the good path and `--force`.
//!
//! Every test runs the real binary in its own temporary directory.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Output;

mod common;
use common::{example, run};

/// The config file each bad-input test writes.
const CFG: &str = "bad.toml";
/// Overrides that keep good-path runs short.
const FAST: [&str; 4] = [
    "--set",
    "solver.rtol=1e-8",
    "--set",
    "solver.steady_tol=1e-6",
];

/// Names of all entries in `dir`, hidden ones included.
fn entries(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .expect("list dir")
        .map(|e| {
            e.expect("dir entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect()
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// Checks a refused run: exit 2, nothing on stdout, exactly one stderr line starting with
/// `workloop: ` that contains every needle (case-insensitively), no panic, and `dir` holding
/// exactly `left` afterwards (so no output file and no `.NAME.tmp-*`). Returns the line.
fn assert_refused(out: &Output, dir: &Path, needles: &[&str], left: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    eprintln!("stderr: {}", stderr.trim_end());
    assert!(
        !stderr.contains("panicked") && !stdout.contains("panicked"),
        "panic:\n{stderr}{stdout}"
    );
    assert_eq!(out.status.code(), Some(2), "exit status; stderr:\n{stderr}");
    assert!(
        stdout.trim().is_empty(),
        "stdout should be empty, got:\n{stdout}"
    );
    let line = stderr.trim();
    assert_eq!(
        line.lines().count(),
        1,
        "stderr must be exactly one line:\n{stderr}"
    );
    assert!(
        line.starts_with("workloop: "),
        "stderr must start with `workloop: `: {line}"
    );
    let lower = line.to_lowercase();
    for n in needles {
        assert!(
            lower.contains(&n.to_lowercase()),
            "stderr does not mention `{n}`: {line}"
        );
    }
    assert_eq!(
        entries(dir),
        set(left),
        "files left in the directory (stderr: {line})"
    );
    line.to_string()
}

/// Writes `toml` as bad.toml, runs `simulate bad.toml EXTRA... -o out.h5` and checks the
/// refusal: the line names where the bad value came from (bad.toml, or the `--set` that gave
/// it) and every needle, and only bad.toml is left.
fn refused(toml: &str, extra: &[&str], needles: &[&str]) -> String {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join(CFG), toml).expect("write config");
    let mut args = vec!["simulate", CFG];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-o", "out.h5"]);
    let out = run(dir.path(), &args);
    let origin = match extra.iter().position(|a| *a == "--set") {
        Some(i) => format!("workloop: --set {}", extra[i + 1]),
        None => format!("workloop: {CFG}"),
    };
    let mut all = vec![origin.as_str()];
    all.extend_from_slice(needles);
    assert_refused(&out, dir.path(), &all, &[CFG])
}

/// One test per bad config: `name`, TOML text, extra CLI args, needles.
macro_rules! bad_config {
    ($($name:ident: $toml:expr, [$($extra:expr),*], [$($needle:expr),+ $(,)?];)+) => {
        $(
            #[test]
            fn $name() {
                refused($toml, &[$($extra),*], &[$($needle),+]);
            }
        )+
    };
}

/// A zero and a negative value of one key must both be refused as "> 0".
macro_rules! positive_key {
    ($($zero:ident, $neg:ident: $section:literal, $key:literal;)+) => {
        $(
            #[test]
            fn $zero() {
                refused(
                    concat!("[", $section, "]\n", $key, " = 0\n"),
                    &[],
                    &[concat!($section, ".", $key), "= 0", "> 0"],
                );
            }
            #[test]
            fn $neg() {
                refused(
                    concat!("[", $section, "]\n", $key, " = -1.5\n"),
                    &[],
                    &[concat!($section, ".", $key), "-1.5", "> 0"],
                );
            }
        )+
    };
}

// ---------------------------------------------------------------------------------------------
// Syntax, unknown names, types.

bad_config! {
    malformed_toml_names_line:
        "[muscle]\nl0 = 0.02\nsigma0 = = 3\n", [], ["line 3"];
    malformed_toml_unclosed_table:
        "[muscle]\n[oscillator\nc1 = 0.8\n", [], ["line 2"];
    unknown_key_in_section:
        "[muscle]\nfoo = 1\n", [], ["muscle.foo", "unknown", "l0", "sigma0"];
    unknown_section:
        "[bogus]\nx = 1\n", [], ["bogus", "unknown", "muscle", "solver"];
    unknown_curve:
        "[curves.bogus]\npoints = []\n", [], ["curves.bogus", "force_velocity"];
    wrong_type_string_for_number:
        "[muscle]\nl0 = \"a\"\n", [], ["muscle.l0", "\"a\"", "expected a number"];
    wrong_enum_value:
        "[solver]\nmethod = \"rk4\"\n", [], ["solver.method", "rk4", "bdf", "adams"];
    negative_unsigned:
        "[solver]\nmax_cycles = -1\n", [], ["solver.max_cycles", "-1", "an integer from 0 to"];
    // The type a key takes in words, not serde's Rust type name ("expected u32").
    float_for_integer:
        "[solver]\nmax_cycles = 500.0\n", [], ["solver.max_cycles", "500.0", "expected an integer from 0 to 4294967295"];
    boolean_for_integer:
        "[output]\nsamples_per_cycle = true\n", [], ["output.samples_per_cycle", "true", "expected an integer"];
    // serde wrote a float it refused with every digit (301 of them).
    huge_float_for_integer:
        "[solver]\nmax_cycles = 1e300\n", [], ["solver.max_cycles", "floating point `1e300`", "expected an integer"];
    // The phase check named the file's frequency, and wrote the duty with 300 digits.
    tiny_duty_named_by_its_set:
        "", ["--set", "excitation.duty=1e-300"], ["excitation.frequency = 1: with duty 1e-300 the shorter phase lasts 1e-300 s"];
    string_for_boolean:
        "[output]\nwhole_run = \"yes\"\n", [], ["output.whole_run", "\"yes\"", "expected true or false"];
}

// ---------------------------------------------------------------------------------------------
// Non-finite and non-positive physical values.

bad_config! {
    l0_nan: "[muscle]\nl0 = nan\n", [], ["muscle.l0", "nan", "finite"];
    sigma0_inf: "[muscle]\nsigma0 = inf\n", [], ["muscle.sigma0", "inf", "finite"];
    // Finite values whose consequences are not: caught as input, not as a solver failure.
    l0_huge: "[muscle]\nl0 = 1e308\n", [], ["derived cross-sectional area", "inf", "muscle.l0"];
    lambda_huge: "[scaling]\nlambda = 1e200\n", [], ["derived", "scaling.lambda"];
    // Subnormal: F0 lost its digits (CVODE then refused a zero error weight at t = 0), and
    // P* = f W / m_m overflowed to inf.
    sigma0_subnormal: "[muscle]\nsigma0 = 1e-308\n", [], ["derived isometric force F0", "normal"];
    rho_subnormal: "[muscle]\nrho = 1e-308\n", [], ["derived muscle mass m_m", "normal"];
    atol_underflows_on_the_work_scale:
        "[muscle]\nsigma0 = 1e-290\n", [], ["solver.atol", "work scale F0 l0", "normal"];
    frequency_huge: "[excitation]\nfrequency = 1e300\n", [], ["excitation.frequency", "1e300", "1e-9 s"];
    duplicate_key: "[muscle]\nl0 = 0.02\nl0 = 0.03\n", [], ["line 3", "duplicate key"];
    empty_points: "[curves.force_velocity]\npoints = []\n", [], ["curves.force_velocity.points", "got 0"];
    rho_minus_inf: "[muscle]\nrho = -inf\n", [], ["muscle.rho", "-inf", "finite"];
    frequency_nan: "[excitation]\nfrequency = nan\n", [], ["excitation.frequency", "nan", "finite"];
}

/// `depth` levels of `open` around a 1 and as many `close`: hostile nesting.
fn nested(prefix: &str, open: &str, close: &str, depth: usize) -> String {
    format!("{prefix}{}1{}\n", open.repeat(depth), close.repeat(depth))
}

// Deeply nested junk: the parser's recursion limit refuses it (no stack overflow), and junk
// nested within the limit is a type error naming the key.
bad_config! {
    nested_arrays_5000_deep: &nested("[muscle]\nl0 = ", "[", "]", 5000), [], ["line 2", "recursion depth"];
    nested_inline_tables_3000_deep: &nested("[muscle]\nl0 = ", "{a = ", "}", 3000), [], ["line 2", "recursion depth"];
    nested_arrays_in_points: &nested("[curves.force_velocity]\npoints = ", "[", "]", 40), [], ["curves.force_velocity", "points[0][0]", "invalid type", "expected a number"];
    nested_tables_in_a_number: &nested("[muscle]\nl0 = ", "{a = ", "}", 30), [], ["muscle.l0", "invalid type", "expected a number"];
    nested_table_headers: &format!("[{}]\nx = 1\n", vec!["a"; 2000].join(".")), [], ["line 1", "recursion depth"];
}

positive_key! {
    l0_zero, l0_negative: "muscle", "l0";
    sigma0_zero, sigma0_negative: "muscle", "sigma0";
    rho_zero, rho_negative: "muscle", "rho";
    aspect_ratio_zero, aspect_ratio_negative: "muscle", "aspect_ratio";
    strain_rate_max_zero, strain_rate_max_negative: "muscle", "strain_rate_max";
    tau_act_zero, tau_act_negative: "muscle", "tau_act";
    c1_zero, c1_negative: "oscillator", "c1";
    c2_zero, c2_negative: "oscillator", "c2";
    frequency_zero, frequency_negative: "excitation", "frequency";
    f_d_zero, f_d_negative: "oscillator", "f_d";
    lambda_zero, lambda_negative: "scaling", "lambda";
    atol_zero, atol_negative: "solver", "atol";
}

// ---------------------------------------------------------------------------------------------
// Ranges and combinations.

bad_config! {
    beta_zero: "[muscle]\nbeta = 0\n", [], ["muscle.beta", "= 0", "(0, 1]"];
    beta_above_one: "[muscle]\nbeta = 1.5\n", [], ["muscle.beta", "1.5", "(0, 1]"];
    duty_zero: "[excitation]\nduty = 0\n", [], ["excitation.duty", "= 0", "(0, 1)"];
    duty_one: "[excitation]\nduty = 1\n", [], ["excitation.duty", "= 1", "(0, 1)"];
    duty_above_one: "[excitation]\nduty = 1.2\n", [], ["excitation.duty", "1.2", "(0, 1)"];
    u_max_negative: "[excitation]\nu_max = -0.1\n", [], ["excitation.u_max", "-0.1", "[0, 1]"];
    u_max_above_one: "[excitation]\nu_max = 1.5\n", [], ["excitation.u_max", "1.5", "[0, 1]"];
    c3_negative: "[oscillator]\nc3 = -1\n", [], ["oscillator.c3", "-1", ">= 0"];
    eps0_without_tau_act:
        "[muscle]\nstrain_rate_max = 7\n", [],
        ["muscle.tau_act", "required", "muscle.strain_rate_max = 7", "5", "10"];
    f_d_with_retune:
        "[oscillator]\nf_d = 1.0\nretune = true\n", [], ["oscillator.f_d", "oscillator.retune"];
}

// ---------------------------------------------------------------------------------------------
// Curves.

bad_config! {
    active_force_length_not_monotone:
        "[curves.active_force_length]\n\
         points = [[0.44, 0.0], [0.7, 0.0], [0.2, 1.0], [1.0, 1.0], [1.3, 1.0], [1.3, 0.0], [1.8, 0.0]]\n",
        [],
        ["curves.active_force_length", "increasing", "(0.44, 0)", "(0.7, 0)", "(0.2, 1)", "(1, 1)"];
    active_force_length_wrong_count:
        "[curves.active_force_length]\n\
         points = [[0.44, 0.0], [0.7, 0.0], [0.7, 1.0], [1.0, 1.0], [1.3, 1.0], [1.3, 0.0]]\n",
        [],
        ["curves.active_force_length", "7", "6"];
    passive_force_length_wrong_count:
        "[curves.passive_force_length]\npoints = [[0.7, 0.0], [1.1, 0.0], [1.65, 1.0]]\n",
        [],
        ["curves.passive_force_length", "4", "3"];
    force_velocity_isometric_point_moved:
        "[curves.force_velocity]\n\
         points = [[-1.0, 0.0], [-0.4, 0.15], [-0.15, 0.4], [0.0, 0.9], [0.075, 1.3], [0.3, 1.5], [1.0, 1.5]]\n",
        [],
        ["curves.force_velocity", "point 3", "(0, 0.9)", "(0, 1)"];
    force_velocity_start_moved:
        "[curves.force_velocity]\n\
         points = [[-0.9, 0.0], [-0.4, 0.15], [-0.15, 0.4], [0.0, 1.0], [0.075, 1.3], [0.3, 1.5], [1.0, 1.5]]\n",
        [],
        ["curves.force_velocity", "point 0", "(-0.9, 0)", "(-1, 0)"];
    active_force_length_optimum_moved:
        "[curves.active_force_length]\n\
         points = [[0.44, 0.0], [0.7, 0.0], [0.7, 1.0], [1.05, 1.0], [1.3, 1.0], [1.3, 0.0], [1.8, 0.0]]\n",
        [],
        ["curves.active_force_length", "point 3", "(1.05, 1)", "(1, 1)"];
    curve_point_nan:
        "[curves.passive_force_length]\npoints = [[0.7, 0.0], [1.1, 0.0], [1.45, nan], [1.65, 1.0]]\n",
        [],
        ["curves.passive_force_length", "point 2", "nan", "finite"];
    curve_point_one_coordinate:
        "[curves.passive_force_length]\npoints = [[0.7, 0.0], [1.1], [1.45, 0.35], [1.65, 1.0]]\n",
        [],
        ["curves.passive_force_length", "points[1]", "length 2"];
}

// ---------------------------------------------------------------------------------------------
// Solver settings.

bad_config! {
    rtol_zero: "[solver]\nrtol = 0\n", [], ["solver.rtol", "= 0", "(0, 1)"];
    rtol_negative: "[solver]\nrtol = -1e-8\n", [], ["solver.rtol", "(0, 1)"];
    rtol_too_small: "[solver]\nrtol = 1e-15\nsteady_tol = 1e-6\n", [], ["solver.rtol", "1e-14"];
    steady_tol_below_100_rtol:
        "[solver]\nrtol = 1e-3\nsteady_tol = 0.05\n", [],
        ["solver.steady_tol", "0.05", "100 * solver.rtol"];
    steady_tol_below_100_rtol_default_rtol:
        "[solver]\nsteady_tol = 1e-9\n", [], ["solver.steady_tol", ">= 100 * solver.rtol"];
    atol_one_or_more: "[solver]\natol = 2.5\n", [], ["solver.atol", "= 2.5", "must be < 1"];
    steady_tol_one_or_more:
        "[solver]\nsteady_tol = 1e308\n", [], ["solver.steady_tol", "= 1e308", "must be < 1"];
    c3_leaves_the_muscle_no_length:
        "[oscillator]\nc3 = 2\n", [], ["oscillator.c3", "= 2", "must be < 2"];
    max_cycles_zero: "[solver]\nmax_cycles = 0\n", [], ["solver.max_cycles", "= 0", ">= 2"];
    max_cycles_one: "[solver]\nmax_cycles = 1\n", [], ["solver.max_cycles", "= 1", ">= 2"];
    min_cycles_above_max_cycles:
        "[solver]\nmin_cycles = 10\nmax_cycles = 5\n", [],
        ["solver.min_cycles", "10", "solver.max_cycles = 5"];
    max_steps_zero: "[solver]\nmax_steps = 0\n", [], ["solver.max_steps", "= 0", "1..="];
    max_steps_huge: "[solver]\nmax_steps = 1000000000\n", [], ["solver.max_steps", "1..=100000000"];
    max_cycles_huge: "[solver]\nmax_cycles = 4000000000\n", [], ["solver.max_cycles", "<= 100000"];
    tau_act_tiny: "[muscle]\ntau_act = 1e-300\n", [], ["muscle.tau_act", "1e-300", "[1e-6, 1e6]"];
    whole_run_too_big:
        "[output]\nwhole_run = true\nsamples_per_cycle = 100000\n[solver]\nmax_cycles = 1000\n",
        [],
        ["output.whole_run", "100000000 samples", "at most 10000000"];
    curve_point_far:
        "[curves.passive_force_length]\npoints = [[0.7, 0.0], [1.1, 0.0], [1.45, 0.35], [1e300, 1.0]]\n",
        [],
        ["curves.passive_force_length", "1e300", "+-1000"];
    max_order_too_high: "[solver]\nmax_order = 9\n", [], ["solver.max_order", "9", "1..=5"];
    samples_per_cycle_zero:
        "[output]\nsamples_per_cycle = 0\n", [], ["output.samples_per_cycle", "= 0", "2..="];
    samples_per_cycle_huge:
        "[output]\nsamples_per_cycle = 4000000000\n", [], ["output.samples_per_cycle", "2..=1000000"];
}

// ---------------------------------------------------------------------------------------------
// --set.

bad_config! {
    set_without_equals: "", ["--set", "solver.rtol"], ["--set solver.rtol", "SECTION.KEY=VALUE"];
    set_without_section: "", ["--set", "rtol=1e-8"], ["--set rtol=1e-8", "SECTION.KEY=VALUE"];
    set_unknown_key: "", ["--set", "muscle.foo=1"], ["muscle.foo", "unknown", "l0"];
    set_unknown_section: "", ["--set", "bogus.x=1"], ["bogus", "unknown", "muscle"];
    set_bad_value: "", ["--set", "muscle.l0=-1"], ["muscle.l0", "-1", "> 0"];
    set_empty_value: "", ["--set", "muscle.l0="], ["--set muscle.l0=", "not a TOML value"];
    set_not_a_value: "", ["--set", "muscle.l0=1 2"], ["--set muscle.l0=1 2", "not a TOML value"];
}

// ---------------------------------------------------------------------------------------------
// Files.

/// steady_tol equal to 100 rtol is allowed, though 100 * 1e-13 rounds to 1.0000000000000001e-11;
/// just below it is refused, and the message shows the bound as 1e-11.
#[test]
fn steady_tol_of_exactly_100_rtol_is_accepted() {
    let with = |tol: &str| {
        workloop::config::LoadedConfig::from_text(
            "",
            "test",
            &[
                "solver.rtol=1e-13".to_string(),
                format!("solver.steady_tol={tol}"),
            ],
        )
        .map(|_| ())
        .map_err(|e| e.to_string())
    };
    assert_eq!(with("1e-11"), Ok(()));
    let e = with("9.9e-12").unwrap_err();
    assert!(e.contains("100 * solver.rtol = 1e-11:"), "{e}");
}

#[test]
fn config_file_missing() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(dir.path(), &["simulate", "missing.toml", "-o", "out.h5"]);
    assert_refused(
        &out,
        dir.path(),
        &["missing.toml", "cannot read", "no such file"],
        &[],
    );
}

#[test]
fn config_file_is_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("conf")).unwrap();
    let out = run(dir.path(), &["simulate", "conf", "-o", "out.h5"]);
    assert_refused(&out, dir.path(), &["conf", "cannot read"], &["conf"]);
}

#[test]
fn output_parent_does_not_exist() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = example();
    let out = run(
        dir.path(),
        &["simulate", cfg.to_str().unwrap(), "-o", "nodir/out.h5"],
    );
    assert_refused(
        &out,
        dir.path(),
        &["nodir/out.h5", "directory nodir", "does not exist"],
        &[],
    );
}

#[test]
fn output_in_directory_root_cannot_write() {
    // Tests may run as root, so a chmod-ed directory would not stop the write; /proc refuses
    // new files even to root.
    let dir = tempfile::tempdir().unwrap();
    let cfg = example();
    let out = run(
        dir.path(),
        &["simulate", cfg.to_str().unwrap(), "-o", "/proc/out.h5"],
    );
    assert_refused(&out, dir.path(), &["/proc/out.h5", "cannot create"], &[]);
    assert!(!Path::new("/proc/out.h5").exists());
}

#[test]
fn output_is_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("d")).unwrap();
    let cfg = example();
    let out = run(dir.path(), &["simulate", cfg.to_str().unwrap(), "-o", "d"]);
    assert_refused(&out, dir.path(), &["d", "is a directory"], &["d"]);
    assert!(entries(&dir.path().join("d")).is_empty());
}

#[test]
fn output_path_ending_in_slash() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = example();
    let out = run(dir.path(), &["simulate", cfg.to_str().unwrap(), "-o", "x/"]);
    assert_refused(&out, dir.path(), &["x/", "not a file name"], &[]);
}

#[test]
fn existing_output_refused_then_forced() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = example();
    let cfg = cfg.to_str().unwrap();
    let target = dir.path().join("out.h5");
    std::fs::write(&target, b"keep me").unwrap();

    let mut args = vec!["simulate", cfg, "-o", "out.h5"];
    args.extend_from_slice(&FAST);
    let out = run(dir.path(), &args);
    assert_refused(
        &out,
        dir.path(),
        &["out.h5", "exists", "--force"],
        &["out.h5"],
    );
    assert_eq!(
        std::fs::read(&target).unwrap(),
        b"keep me",
        "refused run touched the file"
    );

    args.push("--force");
    let out = run(dir.path(), &args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(0), "--force run failed:\n{stderr}");
    let bytes = std::fs::read(&target).unwrap();
    assert!(
        bytes.starts_with(b"\x89HDF\r\n\x1a\n"),
        "not overwritten with an HDF5 file"
    );
    assert_eq!(entries(dir.path()), set(&["out.h5"]));
}

// ---------------------------------------------------------------------------------------------
// The good path.

#[test]
fn example_json_summary() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = example();
    let out = run(dir.path(), &["simulate", cfg.to_str().unwrap(), "--json"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "stderr:\n{stderr}");
    assert!(
        stderr.trim().is_empty(),
        "stderr should be empty with --json:\n{stderr}"
    );
    assert_eq!(
        stdout.trim().lines().count(),
        1,
        "one JSON object on one line:\n{stdout}"
    );
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("stdout is JSON");
    assert!(v.is_object(), "{v}");
    assert!(entries(dir.path()).is_empty(), "no file without -o");
    check_example_summary(&v);
}

/// The README's example output, value by value. Floats are held to the digits the README
/// prints (half a unit of the last one) plus 1e-11 relative (the solver's last digits may
/// differ on another build of the same libraries), counters to 2%, the cycle and restart
/// counts exactly.
fn check_example_summary(v: &serde_json::Value) {
    let num = |path: &[&str]| {
        let mut x = v;
        for k in path {
            x = &x[*k];
        }
        x.as_f64()
            .unwrap_or_else(|| panic!("{path:?} is not a number: {x}"))
    };
    let close = |what: &str, got: f64, want: f64, half_unit: f64| {
        let tol = half_unit + 1e-11 * want.abs();
        assert!(
            (got - want).abs() <= tol,
            "{what}: {got} vs the README's {want} (tolerance {tol:e})"
        );
    };
    let p_star = num(&["p_star"]);
    eprintln!("example: P* = {p_star}");
    close("P*", p_star, 63.0526991939, 5e-11);
    close("work", num(&["work"]), 4.1994210074e-5, 5e-16);
    assert_eq!(v["steady"], serde_json::Value::Bool(true));
    assert_eq!((num(&["cycles"]), num(&["steady_cycle"])), (3.0, 2.0));
    // The default strategy: 3 loose cycles, then the 3 recorded ones.
    let acc = &v["acceleration"];
    assert_eq!(
        (acc["loose_cycles"].as_u64(), acc["tight_cycles"].as_u64()),
        (Some(3), Some(3))
    );
    assert!(acc["fallback"].is_null(), "{acc}");
    close("lh min", v["lh_range"][0].as_f64().unwrap(), 0.684832, 5e-7);
    close("lh max", v["lh_range"][1].as_f64().unwrap(), 1.504764, 5e-7);
    close(
        "vh min",
        v["vh_range"][0].as_f64().unwrap(),
        -0.169735,
        5e-7,
    );
    close("vh max", v["vh_range"][1].as_f64().unwrap(), 0.360537, 5e-7);
    let turns = v["turns"].as_array().unwrap();
    assert_eq!(turns.len(), 2, "{turns:?}");
    for (turn, (kind, t, lh)) in turns.iter().zip([
        ("shortening_start", 2.034553900, 1.504764),
        ("lengthening_start", 2.697191327, 0.684832),
    ]) {
        assert_eq!(turn["kind"], kind);
        close("turn t", turn["t"].as_f64().unwrap(), t, 5e-10);
        close("turn lh", turn["lh"].as_f64().unwrap(), lh, 5e-7);
    }
    let stats = &v["solver"]["stats"];
    for (name, want) in [
        ("steps", 2679.0),
        ("rhs_evals", 3297.0),
        ("jac_evals", 60.0),
    ] {
        let got = stats[name].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 0.02 * want,
            "{name}: {got} vs the README's {want}"
        );
    }
    assert_eq!(stats["rhs_evals_jac"], 0);
    assert_eq!(v["solver"]["edge_restarts"], 5);
    assert_eq!(v["solver"]["root_restarts"], 18);
    // Against the certified reference, 63.05269984055 +- 9.6e-13 W/kg (tests/reference_cli.rs
    // holds it): the default run is 1.03e-8 below it (the README's "1.0e-8 below").
    let below = (63.05269984055 - p_star) / 63.05269984055;
    assert!(
        below > 0.0 && below <= 3.9e-8,
        "{below:e} below the reference"
    );
}

/// Adams at the default tolerances: P* within 9e-9 of the certified reference (measured
/// 1.7e-10 above it, the README's "2e-10 with Adams"; with the hand-made curve it was 3.0e-9
/// below).
#[test]
fn example_with_adams_against_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = example();
    let args = [
        "simulate",
        cfg.to_str().unwrap(),
        "--json",
        "--set",
        "solver.method=adams",
    ];
    let out = run(dir.path(), &args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = v["p_star"].as_f64().unwrap();
    let below = (63.05269984055 - p) / 63.05269984055;
    eprintln!("Adams: P* {p}, {below:e} below the reference");
    assert!(below.abs() <= 9e-9, "{below:e}"); // measured -1.73e-10 (above)
}

#[test]
fn example_writes_output_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = example();
    let mut args = vec!["simulate", cfg.to_str().unwrap(), "-o", "out.h5"];
    args.extend_from_slice(&FAST);
    let out = run(dir.path(), &args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(0), "stderr:\n{stderr}");
    assert!(stdout.contains("P*"), "human summary on stdout:\n{stdout}");
    assert!(
        stderr.contains("out.h5"),
        "`wrote out.h5` on stderr:\n{stderr}"
    );
    assert_eq!(entries(dir.path()), set(&["out.h5"]));
    let bytes = std::fs::read(dir.path().join("out.h5")).unwrap();
    assert!(
        bytes.starts_with(b"\x89HDF\r\n\x1a\n"),
        "out.h5 is not an HDF5 file"
    );
}
