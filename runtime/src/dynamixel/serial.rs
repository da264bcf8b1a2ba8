//! A serial line in raw mode, and a pseudo-terminal pair to stand in for one: the bytes of a
//! Dynamixel bus with deadlines to the microsecond (`ppoll(2)`), no threads, no buffering
//! beyond the kernel's. Unix only (termios); elsewhere opening fails with a message.

use std::time::{Duration, Instant};

use crate::hal::HwError;

/// An open serial device (or the terminal side of a pseudo-terminal) in raw mode.
pub struct SerialPort {
    fd: std::os::fd::OwnedFd,
    pub path: String,
}

/// The termios speed constant for a baud rate (Linux has the Dynamixel rates up to 4 Mbit/s).
#[cfg(target_os = "linux")]
fn speed(baud: u32) -> Option<libc::speed_t> {
    Some(match baud {
        9_600 => libc::B9600,
        57_600 => libc::B57600,
        115_200 => libc::B115200,
        1_000_000 => libc::B1000000,
        2_000_000 => libc::B2000000,
        3_000_000 => libc::B3000000,
        4_000_000 => libc::B4000000,
        _ => return None,
    })
}

#[cfg(all(unix, not(target_os = "linux")))]
fn speed(baud: u32) -> Option<libc::speed_t> {
    Some(match baud {
        9_600 => libc::B9600,
        57_600 => libc::B57600,
        115_200 => libc::B115200,
        _ => return None,
    })
}

/// The baud rates [`SerialPort::open`] can set on this system.
pub fn supported_bauds() -> &'static [u32] {
    if cfg!(target_os = "linux") {
        &[
            9_600, 57_600, 115_200, 1_000_000, 2_000_000, 3_000_000, 4_000_000,
        ]
    } else {
        &[9_600, 57_600, 115_200]
    }
}

#[cfg(unix)]
fn raw_mode(fd: libc::c_int, baud: Option<u32>) -> Result<(), String> {
    // SAFETY: `t` is a plain C struct that tcgetattr fills in completely on success; `fd` is an
    // open descriptor owned by the caller for the duration of these calls.
    unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        if libc::tcgetattr(fd, &mut t) != 0 {
            return Err(format!(
                "not a terminal: {}",
                std::io::Error::last_os_error()
            ));
        }
        libc::cfmakeraw(&mut t);
        t.c_cflag |= libc::CLOCAL | libc::CREAD;
        t.c_cc[libc::VMIN] = 0;
        t.c_cc[libc::VTIME] = 0;
        if let Some(b) = baud {
            let s = speed(b).ok_or_else(|| {
                format!(
                    "baud rate {b} is not one this system sets; use one of {:?}",
                    supported_bauds()
                )
            })?;
            libc::cfsetispeed(&mut t, s);
            libc::cfsetospeed(&mut t, s);
        }
        if libc::tcsetattr(fd, libc::TCSANOW, &t) != 0 {
            return Err(format!(
                "cannot set raw mode: {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    Ok(())
}

#[cfg(unix)]
fn open_fd(path: &str) -> Result<std::os::fd::OwnedFd, String> {
    use std::os::fd::FromRawFd;
    let c = std::ffi::CString::new(path).map_err(|_| "a path with a NUL byte".to_string())?;
    // SAFETY: `c` is a valid NUL-terminated string; open returns a new descriptor or -1.
    let fd = unsafe {
        libc::open(
            c.as_ptr(),
            libc::O_RDWR | libc::O_NOCTTY | libc::O_NONBLOCK | libc::O_CLOEXEC,
        )
    };
    if fd < 0 {
        return Err(std::io::Error::last_os_error().to_string());
    }
    // SAFETY: `fd` was just returned by open and is owned by nothing else.
    Ok(unsafe { std::os::fd::OwnedFd::from_raw_fd(fd) })
}

impl SerialPort {
    /// Opens `path` in raw mode (8N1, no flow control, no echo) at `baud` bit/s.
    #[cfg(unix)]
    pub fn open(path: &str, baud: u32) -> Result<SerialPort, HwError> {
        use std::os::fd::AsRawFd;
        let fd = open_fd(path).map_err(|e| {
            HwError(format!(
                "cannot open `{path}`: {e} (is the adapter plugged in, or `spinal fake-dynamixel` running?)"
            ))
        })?;
        raw_mode(fd.as_raw_fd(), Some(baud))
            .map_err(|e| HwError(format!("serial device `{path}`: {e}")))?;
        let port = SerialPort {
            fd,
            path: path.to_string(),
        };
        port.discard_input();
        Ok(port)
    }

    #[cfg(not(unix))]
    pub fn open(path: &str, _baud: u32) -> Result<SerialPort, HwError> {
        Err(HwError(format!(
            "cannot open `{path}`: the Dynamixel backend needs a Unix serial device"
        )))
    }

    /// Drops whatever the kernel has buffered for reading (a late answer to an earlier tick).
    #[cfg(unix)]
    pub fn discard_input(&self) {
        use std::os::fd::AsRawFd;
        // SAFETY: flushing the input queue of an open descriptor has no memory effects.
        unsafe {
            libc::tcflush(self.fd.as_raw_fd(), libc::TCIFLUSH);
        }
    }

    /// Writes all of `bytes`, waiting (up to `timeout`) while the kernel's buffer is full.
    #[cfg(unix)]
    pub fn write_all(&self, mut bytes: &[u8], timeout: Duration) -> Result<(), HwError> {
        use std::os::fd::AsRawFd;
        let deadline = Instant::now() + timeout;
        while !bytes.is_empty() {
            // SAFETY: `bytes` is a valid buffer of `bytes.len()` readable bytes.
            let n = unsafe {
                libc::write(
                    self.fd.as_raw_fd(),
                    bytes.as_ptr().cast(),
                    bytes.len() as libc::size_t,
                )
            };
            if n > 0 {
                bytes = &bytes[n as usize..];
                continue;
            }
            let e = std::io::Error::last_os_error();
            match e.kind() {
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted => {
                    if Instant::now() >= deadline {
                        return Err(HwError(format!(
                            "`{}`: the write did not drain within {} us",
                            self.path,
                            timeout.as_micros()
                        )));
                    }
                    wait(
                        self.fd.as_raw_fd(),
                        libc::POLLOUT,
                        Duration::from_micros(100),
                    );
                }
                _ => return Err(HwError(format!("`{}`: write: {e}", self.path))),
            }
        }
        Ok(())
    }

    /// Appends what arrives to `buf` until `done(buf)` or `deadline`; true if `done`. Never
    /// reads more than `max` bytes into `buf` in all (a babbling line cannot grow it).
    #[cfg(unix)]
    pub fn read_until(
        &self,
        buf: &mut Vec<u8>,
        max: usize,
        deadline: Instant,
        done: &mut dyn FnMut(&[u8]) -> bool,
    ) -> Result<bool, HwError> {
        use std::os::fd::AsRawFd;
        let mut chunk = [0u8; 512];
        loop {
            if done(buf) {
                return Ok(true);
            }
            let room = max.saturating_sub(buf.len()).min(chunk.len());
            if room == 0 {
                return Ok(false);
            }
            // SAFETY: `chunk` has `room` (<= its length) writable bytes.
            let n = unsafe { libc::read(self.fd.as_raw_fd(), chunk.as_mut_ptr().cast(), room) };
            if n > 0 {
                buf.extend_from_slice(&chunk[..n as usize]);
                // A line that keeps talking must not stretch the deadline.
                if Instant::now() >= deadline {
                    return Ok(done(buf));
                }
                continue;
            }
            if n < 0 {
                let e = std::io::Error::last_os_error();
                if !matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted
                ) {
                    return Err(HwError(format!("`{}`: read: {e}", self.path)));
                }
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(done(buf));
            }
            wait(self.fd.as_raw_fd(), libc::POLLIN, deadline - now);
        }
    }
}

/// Blocks until `fd` is ready for `events` or `timeout` has passed (a signal ends it early).
#[cfg(unix)]
pub(crate) fn wait(fd: libc::c_int, events: libc::c_short, timeout: Duration) {
    let mut fds = libc::pollfd {
        fd,
        events,
        revents: 0,
    };
    #[cfg(any(target_os = "linux", target_os = "android"))]
    {
        let ts = libc::timespec {
            tv_sec: timeout.as_secs().min(i32::MAX as u64) as libc::time_t,
            tv_nsec: libc::c_long::from(timeout.subsec_nanos() as i32),
        };
        // SAFETY: one valid `pollfd` (count 1) on an open descriptor; a valid `timespec`; a null
        // signal mask leaves the thread's mask alone. ppoll writes `fds.revents` only.
        let _ = unsafe { libc::ppoll(&mut fds, 1, &ts, std::ptr::null()) };
    }
    #[cfg(not(any(target_os = "linux", target_os = "android")))]
    {
        let ms = timeout.as_micros().div_ceil(1000).min(i32::MAX as u128) as libc::c_int;
        // SAFETY: one valid `pollfd`, count 1; poll writes `revents` only.
        let _ = unsafe { libc::poll(&mut fds, 1, ms) };
    }
}

pub fn device_name(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// The FTDI latency timer of a `/dev/ttyUSBn` device, if the kernel exposes one.
pub fn latency_timer_ms(device: &str) -> Option<u32> {
    let resolved = std::fs::canonicalize(device).ok()?;
    let name = resolved.file_name()?.to_str()?.to_string();
    let path = format!("/sys/bus/usb-serial/devices/{name}/latency_timer");
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

/// Reads what is there from `fd` into `buf` (never blocks on a non-blocking descriptor): the
/// byte count, 0 or a negative value as read(2) returns them.
#[cfg(unix)]
pub(crate) fn read_some(fd: libc::c_int, buf: &mut [u8]) -> isize {
    // SAFETY: `buf` is a valid, writable buffer of `buf.len()` bytes; `fd` is open.
    unsafe { libc::read(fd, buf.as_mut_ptr().cast(), buf.len()) }
}

/// Writes some of `bytes` to `fd`: the count written, or a negative value as write(2).
#[cfg(unix)]
pub(crate) fn write_some(fd: libc::c_int, bytes: &[u8]) -> isize {
    // SAFETY: `bytes` is a valid buffer of `bytes.len()` readable bytes; `fd` is open.
    unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) }
}

/// Asks for real-time scheduling (SCHED_FIFO, priority 10) for the calling thread, where the
/// system allows it (root or CAP_SYS_NICE): a servo answers within microseconds whatever else
/// the computer does, and an emulator starved by a busy machine would not. Quietly keeps the
/// normal policy otherwise; true if granted.
pub fn try_realtime() -> bool {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 10 };
        // SAFETY: `param` is a valid sched_param; pthread_self names the calling thread.
        unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) == 0 }
    }
    #[cfg(not(target_os = "linux"))]
    {
        false
    }
}

/// A pseudo-terminal: the controller side (`master`, which an emulated bus reads and writes)
/// and the path of its terminal side, which a Dynamixel master opens as if it were a serial
/// device. The terminal side is kept open here, in raw mode, so that it survives masters that
/// come and go, and nothing is echoed.
#[cfg(unix)]
pub struct Pty {
    pub master: std::os::fd::OwnedFd,
    _terminal: std::os::fd::OwnedFd,
    pub path: String,
}

#[cfg(unix)]
impl Pty {
    pub fn open() -> Result<Pty, String> {
        use std::os::fd::{AsRawFd, FromRawFd};
        // SAFETY: posix_openpt returns a new descriptor or -1; grantpt/unlockpt/ptsname_r act on
        // that descriptor; `name` is a writable buffer of the length passed.
        unsafe {
            let m = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY | libc::O_CLOEXEC);
            if m < 0 {
                return Err(format!(
                    "cannot open a pseudo-terminal: {}",
                    std::io::Error::last_os_error()
                ));
            }
            let master = std::os::fd::OwnedFd::from_raw_fd(m);
            if libc::grantpt(m) != 0 || libc::unlockpt(m) != 0 {
                return Err(format!(
                    "cannot unlock the pseudo-terminal: {}",
                    std::io::Error::last_os_error()
                ));
            }
            let mut name = [0 as libc::c_char; 128];
            if libc::ptsname_r(m, name.as_mut_ptr(), name.len()) != 0 {
                return Err("cannot name the pseudo-terminal".into());
            }
            let path = std::ffi::CStr::from_ptr(name.as_ptr())
                .to_string_lossy()
                .into_owned();
            let terminal = open_fd(&path).map_err(|e| format!("cannot open `{path}`: {e}"))?;
            raw_mode(terminal.as_raw_fd(), None)?;
            let flags = libc::fcntl(m, libc::F_GETFL);
            libc::fcntl(m, libc::F_SETFL, flags | libc::O_NONBLOCK);
            Ok(Pty {
                master,
                _terminal: terminal,
                path,
            })
        }
    }
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn bytes_cross_a_pty_unchanged_and_reads_keep_their_deadline() {
        use std::os::fd::AsRawFd;
        let pty = Pty::open().unwrap();
        let port = SerialPort::open(&pty.path, 1_000_000).unwrap();
        // Every byte value, CR and LF included, arrives as sent (raw mode, no echo).
        let all: Vec<u8> = (0..=255).collect();
        port.write_all(&all, Duration::from_millis(100)).unwrap();
        let mut got = vec![0u8; 256];
        let mut n = 0;
        let until = Instant::now() + Duration::from_secs(1);
        while n < 256 && Instant::now() < until {
            // SAFETY: `got[n..]` is writable.
            let r = unsafe {
                libc::read(
                    pty.master.as_raw_fd(),
                    got[n..].as_mut_ptr().cast(),
                    256 - n,
                )
            };
            if r > 0 {
                n += r as usize;
            }
        }
        assert_eq!(got, all);
        let mut buf = Vec::new();
        let t0 = Instant::now();
        let ok = port
            .read_until(&mut buf, 64, t0 + Duration::from_millis(3), &mut |b| {
                !b.is_empty()
            })
            .unwrap();
        let waited = t0.elapsed();
        assert!(!ok && buf.is_empty());
        assert!(waited >= Duration::from_millis(3) && waited < Duration::from_millis(50));
        let e = SerialPort::open(&pty.path, 12_345).err().unwrap();
        assert!(e.0.contains("baud rate 12345"), "{e}");
        let e = SerialPort::open("/nonexistent/tty", 1_000_000)
            .err()
            .unwrap();
        assert!(e.0.contains("cannot open `/nonexistent/tty`"), "{e}");
    }
}
