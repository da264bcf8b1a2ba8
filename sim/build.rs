//! Puts the pinned MuJoCo (3.17.0, the version mujoco-rs 7.0.0+mj-3.17.0 binds) on the link path.
//!
//! Two ways, in this order:
//! 1. `MUJOCO_DYNAMIC_LINK_DIR` set in the environment to a folder holding `libmujoco.so`:
//!    that folder is used as it is.
//! 2. Otherwise (`.cargo/config.toml` points that variable at `sim/mujoco-shim/`, a linker
//!    script): the PyPI wheel `mujoco==3.17.0` is fetched with pip into
//!    `<target>/mujoco-3.17.0/`, once, and its `libmujoco.so.3.17.0` unpacked into
//!    `<target>/mujoco-3.17.0/lib/` beside a `libmujoco.so` link.
//!
//! If neither works the build fails with a message naming both. The folder is passed on to
//! dependents as `DEP_SPINAL_MUJOCO_LIB_DIR`, which the `spinal` binary and the test binary use
//! as their rpath.

use std::path::{Path, PathBuf};
use std::process::Command;

const VERSION: &str = "3.17.0";
const LIB: &str = "libmujoco.so.3.17.0";
/// SHA-256 of `libmujoco.so.3.17.0` in the x86-64 manylinux wheels (the same file in the wheel
/// of every Python version).
const LIB_SHA256_X86_64: &str = "23496b023ee80fb61ab71167e94bc649f9941710fde96b18bb8204fb332523ad";

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo::rerun-if-changed=build.rs");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let shim = manifest.join("mujoco-shim");
    let dir = match std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR").map(PathBuf::from) {
        Some(d) if !same(&d, &shim) => {
            if !d.join("libmujoco.so").exists() {
                fail(&format!(
                    "MUJOCO_DYNAMIC_LINK_DIR is `{}`, which holds no `libmujoco.so`",
                    d.display()
                ));
            }
            d
        }
        _ => match fetch_wheel() {
            Ok(d) => d,
            Err(e) => fail(&e),
        },
    };
    println!("cargo::rustc-link-search=native={}", dir.display());
    println!("cargo::metadata=lib_dir={}", dir.display());
}

fn same(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

fn fail(why: &str) -> ! {
    panic!(
        "\n\nspinal-sim needs MuJoCo {VERSION} and could not get it: {why}.\n\
         Either way works:\n  \
         1. let the build fetch it: it runs `python3 -m pip download mujoco=={VERSION} --no-deps \
         --only-binary=:all:` (needs python3 with pip and access to PyPI), or\n  \
         2. point MUJOCO_DYNAMIC_LINK_DIR at a folder holding MuJoCo {VERSION}'s `libmujoco.so` \
         (e.g. from `pip install mujoco=={VERSION}`: link `libmujoco.so` to the \
         `{LIB}` in the package folder).\n"
    );
}

/// The target directory: the nearest ancestor of OUT_DIR holding cargo's `CACHEDIR.TAG`, else
/// the folder above the profile folder (OUT_DIR is `<target>/<profile>/build/<pkg>/out`; cargo
/// writes no tag into a `target/` that existed before it, as one does when `scripts/setup.sh`
/// made `target/pyenv` first).
fn target_dir() -> Result<PathBuf, String> {
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return Ok(PathBuf::from(t));
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").map_err(|_| "OUT_DIR is not set")?);
    if let Some(t) = out.ancestors().find(|a| a.join("CACHEDIR.TAG").is_file()) {
        return Ok(t.to_path_buf());
    }
    out.ancestors()
        .find(|a| a.file_name().is_some_and(|n| n == "build"))
        .and_then(|build| build.parent()?.parent())
        .map(Path::to_path_buf)
        .ok_or_else(|| format!("no target directory above `{}`", out.display()))
}

fn fetch_wheel() -> Result<PathBuf, String> {
    let root = target_dir()?.join(format!("mujoco-{VERSION}"));
    let lib_dir = root.join("lib");
    let lib = lib_dir.join(LIB);
    if !lib.is_file() {
        let wheels = root.join("wheel");
        std::fs::create_dir_all(&wheels)
            .map_err(|e| format!("cannot create `{}`: {e}", wheels.display()))?;
        let status = Command::new("python3")
            .args(["-m", "pip", "download", &format!("mujoco=={VERSION}")])
            .args(["--no-deps", "--only-binary=:all:", "--quiet", "-d"])
            .arg(&wheels)
            .status()
            .map_err(|e| format!("cannot run python3: {e}"))?;
        if !status.success() {
            return Err(format!(
                "`pip download mujoco=={VERSION}` failed ({status})"
            ));
        }
        let wheel = std::fs::read_dir(&wheels)
            .map_err(|e| e.to_string())?
            .flatten()
            .map(|e| e.path())
            .find(|p| p.extension().is_some_and(|x| x == "whl"))
            .ok_or("pip downloaded no wheel")?;
        std::fs::create_dir_all(&lib_dir).map_err(|e| e.to_string())?;
        // A wheel is a zip file; Python's zipfile unpacks the one member needed.
        let unpack = format!(
            "import sys, zipfile, shutil\n\
             with zipfile.ZipFile(sys.argv[1]) as z, z.open('mujoco/{LIB}') as src, \
             open(sys.argv[2] + '.part', 'wb') as dst:\n    shutil.copyfileobj(src, dst)\n"
        );
        let status = Command::new("python3")
            .args(["-c", &unpack])
            .arg(&wheel)
            .arg(&lib)
            .status()
            .map_err(|e| format!("cannot run python3: {e}"))?;
        if !status.success() {
            return Err(format!(
                "cannot unpack `mujoco/{LIB}` from `{}`",
                wheel.display()
            ));
        }
        let part = lib_dir.join(format!("{LIB}.part"));
        verify(&part)?;
        std::fs::rename(&part, &lib).map_err(|e| e.to_string())?;
    }
    let link = lib_dir.join("libmujoco.so");
    if std::fs::symlink_metadata(&link).is_err() {
        std::os::unix::fs::symlink(LIB, &link)
            .map_err(|e| format!("cannot link `{}`: {e}", link.display()))?;
    }
    Ok(lib_dir)
}

/// Checks the unpacked library against the pinned hash (x86-64; other targets are not pinned).
fn verify(path: &Path) -> Result<(), String> {
    if std::env::var("CARGO_CFG_TARGET_ARCH").as_deref() != Ok("x86_64") {
        println!("cargo::warning=MuJoCo {VERSION} from PyPI is not hash-checked on this target");
        return Ok(());
    }
    let out = Command::new("python3")
        .args(["-c", "import hashlib, sys; print(hashlib.sha256(open(sys.argv[1], 'rb').read()).hexdigest())"])
        .arg(path)
        .output()
        .map_err(|e| format!("cannot run python3: {e}"))?;
    let got = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if got != LIB_SHA256_X86_64 {
        let _ = std::fs::remove_file(path);
        return Err(format!(
            "the downloaded `{LIB}` has SHA-256 {got}, not the pinned {LIB_SHA256_X86_64}"
        ));
    }
    Ok(())
}
