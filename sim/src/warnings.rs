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

/// Routes MuJoCo's warnings here (once per process).
pub fn install() {
    INSTALL.call_once(|| {
        // SAFETY: `mju_user_warning` is MuJoCo's documented hook, a plain function pointer read
        // by MuJoCo when it warns; it is written once, here, before any model of this process is
        // stepped by this crate (every `MujocoRobot::new` calls `install` first).
        unsafe {
            mujoco_rs::mujoco_c::mju_user_warning = Some(on_warning);
        }
    });
}

/// The last warning MuJoCo gave on this thread, taken (so each is reported once).
pub fn take() -> Option<String> {
    LAST.with(|l| l.borrow_mut().take())
}
