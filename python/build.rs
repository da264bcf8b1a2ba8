//! The extension module finds MuJoCo where spinal-sim's build script put it (its rpath).
fn main() {
    if let Ok(dir) = std::env::var("DEP_SPINAL_MUJOCO_LIB_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
