//! A real Slurm array job on this machine: installs (if needed) and starts munged, slurmctld
//! and slurmd through scripts/slurm/local-cluster, submits the paper's grid as 4 shards plus
//! an afterok merge job (scripts/slurm/submit), and checks with h5diff that the merged file
//! equals a single-process sweep. Needs root (CI runs as root); nothing is skipped: if Slurm
//! cannot be installed or started, the test fails saying so. The daemons are stopped by their
//! pids whatever happens.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_workloop");

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// Runs `cmd` to completion within `limit`, killing it (by its pid) on timeout.
fn run_with_timeout(mut cmd: Command, limit: Duration, what: &str) -> (bool, String) {
    let log = tempfile::NamedTempFile::new().unwrap();
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(log.reopen().unwrap())
        .stderr(log.reopen().unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = std::fs::read_to_string(log.path()).unwrap_or_default();
    match status {
        Some(s) => (s.success(), out),
        None => (false, format!("{out}\n{what}: timed out after {limit:?}")),
    }
}

/// Stops the daemons when dropped (also when the test fails).
struct Cluster {
    dir: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(repo("scripts/slurm/local-cluster"))
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
}

#[test]
fn slurm_array_job_of_the_paper_grid_merges_to_the_single_sweep() {
    let t0 = Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    // munged wants every directory above its socket searchable by all.
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    let cdir = tmp.path().join("cluster");
    let cluster = Cluster { dir: cdir.clone() };
    let mut start = Command::new(repo("scripts/slurm/local-cluster"));
    start.arg("start").arg(&cdir);
    let (ok, log) = run_with_timeout(start, Duration::from_secs(180), "local-cluster start");
    assert!(
        ok,
        "could not install or start Slurm on this machine (scripts/slurm/local-cluster start; needs root and Debian's slurmctld, slurmd, slurm-client, munge): {log}"
    );
    eprintln!("slurm up after {:.1} s", t0.elapsed().as_secs_f64());
    let conf = cdir.join("slurm.conf");

    let spec = repo("examples/sweeps/paper.toml");
    let shards = tmp.path().join("shards");
    let merged = tmp.path().join("merged.h5");
    let mut submit = Command::new(repo("scripts/slurm/submit"));
    submit
        .arg(&spec)
        .arg(&shards)
        .arg("4")
        .arg(&merged)
        .arg("--wait")
        .current_dir(tmp.path())
        .env("SLURM_CONF", &conf)
        .env("WORKLOOP", BIN);
    let t1 = Instant::now();
    let (ok, log) = run_with_timeout(submit, Duration::from_secs(120), "sbatch");
    let mut logs = String::new();
    if let Ok(rd) = std::fs::read_dir(&shards) {
        for e in rd.flatten() {
            if e.path().extension().is_some_and(|x| x == "out") {
                logs += &format!(
                    "--- {}:\n{}",
                    e.path().display(),
                    std::fs::read_to_string(e.path()).unwrap_or_default()
                );
            }
        }
    }
    assert!(ok, "the array + merge jobs failed: {log}\n{logs}");
    eprintln!("{log}jobs done in {:.1} s", t1.elapsed().as_secs_f64());
    for i in 0..4 {
        assert!(
            shards.join(format!("shard-{i}.h5")).exists(),
            "shard {i}: {logs}"
        );
    }
    assert!(merged.exists(), "no merged file: {logs}");

    let single = tmp.path().join("single.h5");
    let out = Command::new(BIN)
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "-o",
            single.to_str().unwrap(),
            "-q",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The root `history` lines (time and command line of each writer) differ by design:
    // compared are copies without them.
    let (ca, cb) = (
        single.with_extension("nohist.h5"),
        merged.with_extension("nohist.h5"),
    );
    std::fs::copy(&single, &ca).unwrap();
    std::fs::copy(&merged, &cb).unwrap();
    let strip = Command::new("/usr/bin/python3")
        .args([
            "-c",
            "import h5py, sys\nfor p in sys.argv[1:]:\n    with h5py.File(p, 'r+') as f:\n        del f.attrs['history']\n",
        ])
        .arg(&ca)
        .arg(&cb)
        .status()
        .unwrap();
    assert!(strip.success(), "removing history from the copies");
    let diff = Command::new("h5diff").arg(&ca).arg(&cb).output().unwrap();
    assert!(
        diff.status.success(),
        "merged file differs from the single-process sweep: {}{}",
        String::from_utf8_lossy(&diff.stdout),
        String::from_utf8_lossy(&diff.stderr)
    );
    // Every shard is done: `missing` prints nothing.
    let m = Command::new(BIN)
        .args(["missing", spec.to_str().unwrap(), shards.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(m.status.success());
    assert_eq!(String::from_utf8_lossy(&m.stdout), "");
    drop(cluster);
    eprintln!("slurm test took {:.1} s", t0.elapsed().as_secs_f64());
}
