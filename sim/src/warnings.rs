//! MuJoCo's errors and warnings. MuJoCo's error hook (`mju_error`: an arena or stack overflow,
//! a bad model) must not return, and no Rust unwinding may cross MuJoCo's C frames. On the
//! physics thread of a running simulation [`on_error`] hands the message to the robot and parks
//! that thread for good ([`crate::physics_thread`]): the run ends as a fault with its report and
//! record. Anywhere else (compiling a model, checking geometry before a run: MuJoCo reports
//! almost everything there through return values) it says clearly what happened and exits with
//! code 1, as MuJoCo's default would.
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
    // Returns only off a supervised physics thread. MuJoCo's message has several lines; a
    // fault is one.
    let line: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    crate::physics_thread::fail_if_supervised(&line.join("; "));
    use std::io::Write as _;
    let mut err = std::io::stderr();
    let _ = writeln!(
        err,
        "{ERROR_PREFIX} {text}\n  This happened outside a running simulation, where MuJoCo's error \
         ends the process. A model's `<size memory=...>` that is too small is the usual cause."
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
