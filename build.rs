//! Binds the system SUNDIALS 6.x (Debian `libsundials-dev`) with bindgen and links it, and
//! refuses an `HDF5_DIR` (HDF5 itself is built from source by `hdf5-metno-sys`'s `static`
//! feature).
//!
//! Every failure is reported as one line naming the cause and the fix, so nobody has to read a
//! bindgen or linker backtrace to learn that a package is missing.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const INCLUDE_DIR: &str = "/usr/include";
const INSTALL_HINT: &str = "install them with: apt-get install -y libsundials-dev libclang-dev";

/// Libraries needed by src/ffi, in link order.
const LIBS: &[&str] = &[
    "sundials_cvodes",
    "sundials_nvecserial",
    "sundials_sunmatrixdense",
    "sundials_sunlinsoldense",
    "sundials_sunmatrixband",
    "sundials_sunlinsolband",
    "sundials_sunnonlinsolfixedpoint",
    "sundials_arkode",
];

fn fail(msg: impl AsRef<str>) -> ! {
    eprintln!("workloop build: {}", msg.as_ref());
    std::process::exit(1);
}

/// `CV_*` / `CVLS_*` are `int` in C: make them `i32` so they compare with return codes.
#[derive(Debug)]
struct IntMacros;

impl bindgen::callbacks::ParseCallbacks for IntMacros {
    fn int_macro(&self, name: &str, _value: i64) -> Option<bindgen::callbacks::IntKind> {
        if name.starts_with("CV_") || name.starts_with("CVLS_") {
            Some(bindgen::callbacks::IntKind::Int)
        } else {
            None
        }
    }
}

/// Value of `#define NAME value` in a header, if present.
fn define(text: &str, name: &str) -> Option<String> {
    text.lines().find_map(|line| {
        let mut it = line.split_whitespace();
        (it.next() == Some("#define") && it.next() == Some(name))
            .then(|| it.collect::<Vec<_>>().join(" "))
    })
}

fn check_headers() -> String {
    let cvodes_h = Path::new(INCLUDE_DIR).join("cvodes/cvodes.h");
    if !cvodes_h.is_file() {
        fail(format!(
            "SUNDIALS headers not found ({}); {INSTALL_HINT}",
            cvodes_h.display()
        ));
    }
    let config_h = Path::new(INCLUDE_DIR).join("sundials/sundials_config.h");
    let config = fs::read_to_string(&config_h).unwrap_or_else(|e| {
        fail(format!(
            "cannot read {} ({e}); {INSTALL_HINT}",
            config_h.display()
        ))
    });
    let version = define(&config, "SUNDIALS_VERSION")
        .map(|v| v.trim_matches('"').to_string())
        .unwrap_or_else(|| "unknown".to_string());
    let major = define(&config, "SUNDIALS_VERSION_MAJOR").unwrap_or_default();
    if major != "6" {
        fail(format!(
            "found SUNDIALS {version} in {} but SUNDIALS 6.x is required (Debian 12's libsundials-dev 6.4.1)",
            config_h.display()
        ));
    }
    // The Rust side assumes realtype = f64 and sunindextype = i64.
    if define(&config, "SUNDIALS_DOUBLE_PRECISION").is_none() {
        fail(format!(
            "SUNDIALS {version} in {} is not built in double precision",
            config_h.display()
        ));
    }
    if define(&config, "SUNDIALS_INDEX_TYPE").as_deref() != Some("int64_t") {
        fail(format!(
            "SUNDIALS {version} in {} does not use 64-bit indices",
            config_h.display()
        ));
    }
    println!("cargo:rerun-if-changed={}", config_h.display());
    version
}

/// Candidate multiarch library directories, most specific first.
fn lib_dir_candidates() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Ok(ma) = env::var("DEB_HOST_MULTIARCH") {
        dirs.push(PathBuf::from(format!("/usr/lib/{ma}")));
    }
    // Target triple x86_64-unknown-linux-gnu -> x86_64-linux-gnu (right when cross-compiling too).
    if let (Ok(arch), Ok(os), Ok(envv)) = (
        env::var("CARGO_CFG_TARGET_ARCH"),
        env::var("CARGO_CFG_TARGET_OS"),
        env::var("CARGO_CFG_TARGET_ENV"),
    ) {
        dirs.push(PathBuf::from(format!("/usr/lib/{arch}-{os}-{envv}")));
    }
    if let Ok(out) = Command::new("cc").arg("-print-multiarch").output() {
        let ma = String::from_utf8_lossy(&out.stdout).trim().to_string();
        if out.status.success() && !ma.is_empty() {
            dirs.push(PathBuf::from(format!("/usr/lib/{ma}")));
        }
    }
    if let Ok(rd) = fs::read_dir("/usr/lib") {
        let mut scanned: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_dir() && p.to_string_lossy().ends_with("-linux-gnu"))
            .collect();
        scanned.sort();
        dirs.extend(scanned);
    }
    dirs.push(PathBuf::from("/usr/lib64"));
    dirs.push(PathBuf::from("/usr/lib"));
    dirs
}

fn find_lib_dir() -> PathBuf {
    let has = |dir: &Path, lib: &str| {
        dir.join(format!("lib{lib}.so")).exists() || dir.join(format!("lib{lib}.a")).exists()
    };
    let candidates = lib_dir_candidates();
    if let Some(dir) = candidates.iter().find(|d| LIBS.iter().all(|l| has(d, l))) {
        return dir.clone();
    }
    // Name what is missing in the most likely directory.
    let dir = candidates
        .iter()
        .find(|d| has(d, LIBS[0]))
        .or_else(|| candidates.first())
        .cloned()
        .unwrap_or_else(|| PathBuf::from("/usr/lib"));
    let missing: Vec<String> = LIBS
        .iter()
        .filter(|l| !has(&dir, l))
        .map(|l| format!("lib{l}.so"))
        .collect();
    fail(format!(
        "SUNDIALS libraries not found ({} in {}); {INSTALL_HINT}",
        missing.join(", "),
        dir.display()
    ))
}

fn check_libclang() {
    // bindgen panics (with a backtrace hint) when libclang cannot be loaded: turn it into one line.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let res = std::panic::catch_unwind(bindgen::clang_version);
    std::panic::set_hook(hook);
    if res.is_err() {
        fail("libclang could not be loaded (bindgen needs it; set LIBCLANG_PATH if it is installed elsewhere); install it with: apt-get install -y libclang-dev");
    }
}

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=DEB_HOST_MULTIARCH");
    println!("cargo:rerun-if-env-changed=LIBCLANG_PATH");
    println!("cargo:rerun-if-env-changed=HDF5_DIR");

    // hdf5-metno-sys builds its bundled HDF5 only when HDF5_DIR is unset, and links the
    // library HDF5_DIR names otherwise: refuse that instead of silently linking another HDF5.
    if let Some(dir) = env::var_os("HDF5_DIR") {
        fail(format!(
            "HDF5_DIR is set ({}), which would link that HDF5 instead of the one built from hdf5-metno-src; unset it",
            Path::new(&dir).display()
        ));
    }

    let version = check_headers();
    let lib_dir = find_lib_dir();
    check_libclang();

    let bindings = bindgen::Builder::default()
        .header("wrapper.h")
        .clang_arg(format!("-I{INCLUDE_DIR}"))
        .parse_callbacks(Box::new(IntMacros))
        .allowlist_function("CVode.*")
        .allowlist_function("N_VNew_Serial|N_VDestroy|N_VGetArrayPointer|N_VGetLength")
        .allowlist_function("SUNContext_Create|SUNContext_Free")
        .allowlist_function(
            "SUNDenseMatrix|SUNDenseMatrix_(Data|Column|Rows|Columns)|SUNMatDestroy|SUNMatZero|SUNBandMatrix|SUNBandMatrix_(Data|LDim|StoredUpperBandwidth)",
        )
        .allowlist_function("SUNLinSol_Dense|SUNLinSol_Band|SUNLinSolFree")
        .allowlist_function("SUNNonlinSol_FixedPoint|SUNNonlinSolFree")
        .allowlist_function("ARKodeButcherTable_LoadERK|ARKodeButcherTable_Free")
        .allowlist_type("ARKODE_ERKTableID")
        .allowlist_var("CV_.*|CVLS_.*")
        .allowlist_type("realtype|sunrealtype|sunindextype|booleantype")
        .generate()
        .unwrap_or_else(|e| {
            fail(format!(
                "bindgen failed on wrapper.h: {}",
                e.to_string().replace('\n', " ")
            ))
        });

    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"))
        .join("sundials_bindings.rs");
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| fail(format!("cannot write {} ({e})", out.display())));

    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    for lib in LIBS {
        println!("cargo:rustc-link-lib=dylib={lib}");
    }
    println!("cargo:rustc-env=WORKLOOP_SUNDIALS_VERSION={version}");
    // The command-line binary as a position-dependent executable: a PIE's 20 000 relative
    // relocations are applied, and their ~90 pages copied on write, at every start, which
    // cost 0.5 to 1 ms of CPU of a 1.7 to 2.2 ms `workloop --version` (README "Start-up and
    // linking"). The objects stay position-independent; only the binary has a fixed address.
    println!("cargo:rustc-link-arg-bins=-no-pie");
}
