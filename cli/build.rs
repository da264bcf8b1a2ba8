//! The `spinal` binary finds MuJoCo where spinal-sim's build script put it (its rpath).

fn main() {
    mujoco_rpath();
}

/// The `spinal` binary finds MuJoCo where spinal-sim's build script put it.
fn mujoco_rpath() {
    if let Ok(dir) = std::env::var("DEP_SPINAL_MUJOCO_LIB_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
