//! `spinal fake-dynamixel --binding FILE.toml`: the servo bus a manifest describes, emulated on
//! a pseudo-terminal (runtime::dynamixel::fake), for trying `spinal drive` without hardware.
use std::io::Write;
use std::path::Path;

use spinal_runtime::dynamixel::emulator::Servo;
use spinal_runtime::dynamixel::fake::{self, FakeBus, Fault};

use crate::args::FakeDynamixelArgs;
use crate::usage;

pub fn fake_dynamixel_cmd(
    a: FakeDynamixelArgs,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0)
    {
        return usage(
            stderr,
            "`--duration` must be a positive, finite number of seconds",
        );
    }
    if a.return_delay_us > 508 {
        return usage(stderr, "`--return-delay-us` must be between 0 and 508");
    }
    let faults = match a
        .faults
        .iter()
        .map(|f| Fault::parse(f))
        .collect::<Result<Vec<_>, _>>()
    {
        Ok(f) => f,
        Err(e) => return usage(stderr, &format!("`--fault`: {e}")),
    };
    let manifest = match crate::drive::read_manifest(&a.binding) {
        Ok(m) => m,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    let Some(d) = manifest.dynamixel.as_ref() else {
        let _ = writeln!(
            stderr,
            "error: `{}` has no `[dynamixel]` table: the fake bus emulates the servos it lists",
            a.binding.display()
        );
        return 1;
    };
    let joints = match d.joints() {
        Ok(j) => j,
        Err(e) => {
            let _ = writeln!(stderr, "error: {}: {e}", a.binding.display());
            return 1;
        }
    };
    for f in &faults {
        if !joints.iter().any(|j| j.id == f.id) {
            return usage(
                stderr,
                &format!("`--fault`: the manifest has no servo with ID {}", f.id),
            );
        }
    }
    let servos: Vec<Servo> = joints
        .iter()
        .map(|j| {
            let mut s = Servo::new(j.id, j.model);
            s.set_return_delay_us(a.return_delay_us);
            s
        })
        .collect();
    let link = a.link.clone().unwrap_or_else(|| d.device_path());
    if std::fs::symlink_metadata(&link).is_ok_and(|m| !m.file_type().is_symlink()) {
        let _ = writeln!(
            stderr,
            "error: `{}` exists and is not a link; the fake bus will not replace it (`--link` elsewhere)",
            link.display()
        );
        return 1;
    }
    let mut bus = match FakeBus::spawn(servos, faults) {
        Ok(b) => b,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return 1;
        }
    };
    if let Err(e) = relink(&bus.path, &link) {
        let _ = writeln!(stderr, "error: cannot link `{}`: {e}", link.display());
        return 1;
    }
    let ids: Vec<String> = joints.iter().map(|j| j.id.to_string()).collect();
    let _ = writeln!(
        stdout,
        "fake Dynamixel bus on {} (linked from {}): servos {}; Ctrl-C to stop",
        bus.path,
        link.display(),
        ids.join(", ")
    );
    let _ = stdout.flush();
    let signals = crate::drive::signal_count();
    let baseline = signals.load(std::sync::atomic::Ordering::SeqCst);
    let end = a
        .duration
        .and_then(|d| std::time::Instant::now().checked_add(std::time::Duration::from_secs_f64(d)));
    while end.is_none_or(|end| std::time::Instant::now() < end)
        && signals.load(std::sync::atomic::Ordering::SeqCst) == baseline
    {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    bus.stop();
    let _ = std::fs::remove_file(&link);
    let c = bus.counts();
    let _ = writeln!(
        stdout,
        "packets {} (pings {}, reads {}, writes {}, sync reads {}, sync writes {}), bad {}, status packets sent {}",
        c.packets,
        c.pings,
        c.reads,
        c.writes,
        c.sync_reads,
        c.sync_writes,
        c.bad_packets,
        c.status_sent
    );
    for line in bus.with_bus(|b| fake::summary(b)) {
        let _ = writeln!(stdout, "{line}");
    }
    0
}

#[cfg(unix)]
fn relink(target: &str, link: &Path) -> std::io::Result<()> {
    let _ = std::fs::remove_file(link);
    std::os::unix::fs::symlink(target, link)
}

#[cfg(not(unix))]
fn relink(_target: &str, _link: &Path) -> std::io::Result<()> {
    Err(std::io::Error::other("needs a Unix system"))
}
