//! MuJoCo's warnings, captured, and its errors reported. MuJoCo ends the process on an error
//! (`mju_error`: an arena or stack overflow, a bad model); its handler must not return, and no
//! Rust unwinding may cross MuJoCo's C frames, so [`on_error`] says clearly what happened and
//! exits with code 1 (the default printed a bare line and exited too). A `--record` file then holds
//! all but about its last second (it is flushed once a second).
//!
//! MuJoCo's warnings, captured. By default MuJoCo prints a warning to stdout and appends it to a
//! `MUJOCO_LOG.TXT` in the working folder; here the process-wide handler keeps the last message
//! of the calling thread instead (MuJoCo warns on the thread that steps, so simulations on other
//! threads do not mix their messages), and [`crate::MujocoRobot`] puts it into the fault it
//! raises. The text is best effort: MuJoCo calls the hook on a warning's first occurrence in a
//! run only; the warning counters, not the text, decide the fault.

use std::cell::RefCell;
use std::ffi::{CStr, c_char};
use std::sync::Once;

thread_local! {
    static LAST: RefCell<Option<String>> = const { RefCell::new(None) };
}
static INSTALL: Once = Once::new();

unsafe extern "C" fn on_warning(msg: *const c_char) {
    if msg.is_null() {
        return;
    }
    // SAFETY: MuJoCo passes a NUL-terminated message that lives for the duration of the call.
    let text = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .trim()
        .to_string();
    LAST.with(|l| *l.borrow_mut() = Some(text));
}

/// The first line of what [`on_error`] prints.
pub const ERROR_PREFIX: &str = "error: MuJoCo stopped the simulation:";

unsafe extern "C" fn on_error(msg: *const c_char) {
    let text = if msg.is_null() {
        String::from("(no message)")
    } else {
        // SAFETY: MuJoCo passes a NUL-terminated message that lives for the duration of the call.
        unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .trim()
            .to_string()
    };
    use std::io::Write as _;
    let mut err = std::io::stderr();
    let _ = writeln!(
        err,
        "{ERROR_PREFIX} {text}\n  MuJoCo ends the process on such an error, so no report follows; a --record \
         file holds all but about its last second. A model's `<size memory=...>` that is too small \
         is the usual cause."
    );
    let _ = err.flush();
    // Never return into MuJoCo (it assumes this does not return) and never unwind through it.
    std::process::exit(1);
}

/// Routes MuJoCo's warnings and errors here (once per process).
pub fn install() {
    INSTALL.call_once(|| {
        // SAFETY: `mju_user_warning` and `mju_user_error` are MuJoCo's documented hooks, plain
        // function pointers read by MuJoCo when it warns or fails; they are written once, here,
        // before any model of this process is stepped by this crate (every `MujocoRobot::new`
        // calls `install` first).
        unsafe {
            mujoco_rs::mujoco_c::mju_user_warning = Some(on_warning);
            mujoco_rs::mujoco_c::mju_user_error = Some(on_error);
        }
    });
}

/// The last warning MuJoCo gave on this thread, taken (so each is reported once).
pub fn take() -> Option<String> {
    LAST.with(|l| l.borrow_mut().take())
}
