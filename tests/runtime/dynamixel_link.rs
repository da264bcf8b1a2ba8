//! `backend = "dynamixel"` against the emulated servo bus on a pseudo-terminal
//! (`spinal_runtime::dynamixel::fake`), through `spinal drive`, and the emulator against
//! ROBOTIS's own SDK. Each fault ends in the servos' safe state with a complete record.

use spinal_runtime::dynamixel::emulator::Servo;
use spinal_runtime::dynamixel::fake::{FakeBus, Fault, servos};
use spinal_runtime::dynamixel::table::{self, Mode, XM430_W350};

/// The manifest of `examples/dynamixel.toml` (examples/quad.circuit on four XM430s in
/// current mode) with its device replaced and `extra` added to `[dynamixel]`.
fn quad_manifest(dir: &std::path::Path, device: &str, extra: &str) -> std::path::PathBuf {
    let example =
        std::fs::read_to_string(crate::support::root().join("examples/dynamixel.toml")).unwrap();
    let text = example.replace(
        "device = \"../target/dynamixel-bus\"",
        &format!("device = \"{device}\"\n{extra}"),
    );
    assert!(text.contains(device));
    // A key of `extra` replaces the example's line of that key.
    let mut text = text;
    for line in extra.lines() {
        if let Some((key, _)) = line.split_once(" = ") {
            let old: Vec<&str> = text
                .lines()
                .filter(|l| l.starts_with(&format!("{key} = ")) && *l != line)
                .collect();
            for o in old.iter().map(|o| format!("{o}\n")).collect::<Vec<_>>() {
                text = text.replace(&o, "");
            }
        }
    }
    let path = dir.join("bus.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn drive(
    circuit: &str,
    manifest: &std::path::Path,
    rate: &str,
    duration: &str,
    rec: &std::path::Path,
) -> (i32, String, String) {
    crate::support::cli(&[
        "drive",
        circuit,
        "--binding",
        manifest.to_str().unwrap(),
        "--rate",
        rate,
        "--duration",
        duration,
        "--record",
        rec.to_str().unwrap(),
    ])
}

/// The record's rows (header dropped); every field must be a finite number or empty (nothing
/// sent yet), and the ticks must count up from 0 without a gap.
fn record_rows(rec: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(rec).unwrap();
    assert!(text.ends_with('\n'), "the record ends with a whole line");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .filter(|v| !v.is_empty())
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], k as f64, "tick {k} is row {k}");
    }
    rows
}

fn number_after(text: &str, key: &str) -> u64 {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("no `{key}` in {text}"))
        + key.len();
    text[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect::<String>()
        .parse()
        .unwrap()
}

#[test]
pub(super) fn spinal_drive_runs_the_quadruped_controller_on_the_emulated_bus() {
    // Four XM430s at the factory return delay (500 us); the manifest sets it to 0 at start.
    let mut bus = FakeBus::spawn(servos(&[1, 2, 3, 4], &XM430_W350, 500), vec![]).unwrap();
    let dir = crate::support::scratch_dir("dynamixel_quad");
    // A loaded 2-core machine may delay the pty's bytes (see `PATIENT`): allow it, count it.
    let manifest = quad_manifest(&dir, &bus.path, "max_missed = 250");
    let rec = dir.join("rec.csv");
    let (code, out, err) = drive(&patient_quad(&dir), &manifest, "500", "1", &rec);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        !err.contains("warning"),
        "4 Mbit/s and no return delay fit 500 Hz: {err}"
    );
    let ticks = number_after(&out, "ticks        ");
    // Wall time: fewer ticks than 500 when a busy machine made the loop skip periods.
    assert!((250..=500).contains(&ticks), "{out}");
    // One sync read and one sync write per tick, the first tick's torque on (after its goals)
    // and the safe stop's torque off.
    assert!(
        out.contains(&format!("{ticks} sync reads, {} sync writes", ticks + 2)),
        "{out}"
    );
    let missing = number_after(&out, "status packets, ");
    assert!(missing * 20 <= ticks * 4, "at most 5 % missing: {out}");
    assert!(out.contains("reply        median "), "{out}");
    let rows = record_rows(&rec);
    assert_eq!(rows.len() as u64, ticks);
    assert!(rows.iter().all(|r| r.iter().all(|v| v.is_finite())));
    // The CPG moved the joints: hip[0] (column 2) swept a range, and the command at each tick
    // is what the circuit computed (|torque| <= its limit of 2).
    let hip0: Vec<f64> = rows.iter().map(|r| r[2]).collect();
    let span = hip0.iter().cloned().fold(f64::MIN, f64::max)
        - hip0.iter().cloned().fold(f64::MAX, f64::min);
    assert!(span > 0.05, "the hips moved: {span}");
    assert!(
        rows.iter()
            .all(|r| r.len() < 7 || r[6..].iter().all(|t| t.abs() <= 2.0))
    );
    bus.stop();
    let counts = bus.counts();
    // Activation: 4 pings; then per servo reads of the error status, the return delay and the
    // position; the writes of torque, return delay, mode, goal and torque. The rest is one
    // sync read and one sync write per tick, the torque on, and the safe stop's torque off.
    assert_eq!(counts.pings, 4);
    assert_eq!(counts.sync_reads, ticks, "{counts:?}");
    assert_eq!(counts.sync_writes, ticks + 2, "{counts:?}");
    bus.with_bus(|b| {
        for s in &b.servos {
            assert!(!s.torque_on(), "limp: servo {} torque off", s.id);
            assert_eq!(
                s.return_delay_us(),
                0,
                "the manifest's return delay was written"
            );
            assert_eq!(s.mode(), Some(Mode::Current));
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// A circuit with position, current and velocity joints, and their safe policies: position
/// (default hold), current with `safe hold` (switched to position mode on the stop), velocity
/// (default limp: torque off).
const MIXED: &str = "circuit Mixed {
    input q[3] = 0 { unit \"rad\", range -3..3, stale 0.5 }
    param k_tau = 0.5 { unit \"N*m/rad\" }
    state phase = 0
    phase(t+1) = phase + 0.002
    output pos = 0.5 * sin(6.2832 * phase) { unit \"rad\", limit -1..1, mode position }
    output tau = -k_tau * q[1] { unit \"N*m\", limit -1..1, mode effort, safe hold }
    output vel = 1.0 { unit \"rad/s\", limit -2..2, mode velocity }
}";

fn mixed_manifest(dir: &std::path::Path, device: &str) -> std::path::PathBuf {
    let m = format!(
        "backend = \"dynamixel\"\n[dynamixel]\ndevice = \"{device}\"\nbaud = 4000000\nreturn_delay_us = 0\nmax_missed = 500\n\
         [[dynamixel.servo]]\nid = 1\nname = \"a\"\nmodel = \"XM430-W350\"\nmode = \"position\"\n\
         [[dynamixel.servo]]\nid = 2\nname = \"b\"\nmodel = \"XM430-W350\"\nmode = \"effort\"\n\
         [[dynamixel.servo]]\nid = 3\nname = \"c\"\nmodel = \"XL430-W250\"\nmode = \"velocity\"\n\
         [[bind]]\nport = \"q\"\nresource = [\"a/position\", \"b/position\", \"c/position\"]\n\
         [[bind]]\nport = \"pos\"\nresource = \"a/goal_position\"\n\
         [[bind]]\nport = \"tau\"\nresource = \"b/goal_effort\"\n\
         [[bind]]\nport = \"vel\"\nresource = \"c/goal_velocity\"\n"
    );
    let path = dir.join("mixed.toml");
    std::fs::write(&path, m).unwrap();
    path
}

#[test]
pub(super) fn at_1_khz_each_mode_stops_in_its_own_safe_state() {
    let mut bus = FakeBus::spawn(
        vec![
            Servo::new(1, &XM430_W350),
            // Away from the centre, so that holding it is not the same as centring it.
            {
                let mut s = Servo::new(2, &XM430_W350);
                s.angle = 0.7;
                s
            },
            Servo::new(3, &table::XL430_W250),
        ],
        vec![],
    )
    .unwrap();
    let dir = crate::support::scratch_dir("dynamixel_mixed");
    let circuit = dir.join("mixed.circuit");
    std::fs::write(&circuit, MIXED).unwrap();
    let manifest = mixed_manifest(&dir, &bus.path);
    let rec = dir.join("rec.csv");
    let (code, out, err) = drive(circuit.to_str().unwrap(), &manifest, "1000", "0.6", &rec);
    assert_eq!(code, 0, "{out}\n{err}");
    let ticks = number_after(&out, "ticks        ");
    assert!(ticks >= 150, "{out}");
    // Three goal registers: three sync writes a tick, and the first tick's torque on. The safe
    // stop: torque off for the limp servo, the held goal for the position servo, and four for
    // the current servo's switch to position mode (torque off, mode, goal, torque on).
    assert!(
        out.contains(&format!(
            "{ticks} sync reads, {} sync writes",
            3 * ticks + 7
        )),
        "{out}"
    );
    let rows = record_rows(&rec);
    assert_eq!(rows.len() as u64, ticks);
    let (last_q0, last_q1) = (rows.last().unwrap()[2], rows.last().unwrap()[3]);
    bus.stop();
    bus.with_bus(|b| {
        let a = &b.servos[0];
        assert!(
            a.torque_on() && a.mode() == Some(Mode::Position),
            "hold: position mode, torque on"
        );
        // The position servo's goal moved with the sine; its hold is its last reading.
        let a_goal = table::position_rad(a.goal_position_counts());
        assert!(
            (a_goal - last_q0).abs() < 0.004,
            "held {a_goal} at its last reading {last_q0}"
        );
        // Hold = the position it last reported (one count is 1.5 mrad).
        let (b2, c) = (&b.servos[1], &b.servos[2]);
        assert!(
            b2.torque_on() && b2.mode() == Some(Mode::Position),
            "`safe hold` switched the current-mode servo to position mode"
        );
        let held = table::position_rad(b2.goal_position_counts());
        assert!(
            (held - last_q1).abs() < 0.004 && held.abs() > 0.1,
            "held {held} at its last reading {last_q1}, away from the centre"
        );
        assert!(!c.torque_on(), "limp velocity servo: torque off");
        assert!(a.angle.abs() <= 0.5 + 1e-3);
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// A loaded 2-core test machine can delay a pty's bytes by tens of milliseconds (the kernel
/// moves them in a worker thread that competes with every busy test): the fault tests run at
/// 500 Hz, wait 1.5 ms a tick and 100 ticks in a row before a servo is missing, and use the
/// quadruped controller with its hips' `stale` limit at 0.5 s instead of 0.05 s, so that only
/// the injected fault can trip.
const PATIENT: &str = "max_missed = 100\ntimeout_us = 1500";

/// examples/quad.circuit with `stale 0.5`, in `dir`.
fn patient_quad(dir: &std::path::Path) -> String {
    let src = std::fs::read_to_string(crate::support::root().join("examples/quad.circuit"))
        .unwrap()
        .replace(
            "import \"../circuits/neurons/matsuoka.circuit\"",
            "import \"std/neurons/matsuoka\"",
        );
    assert!(src.contains("stale 0.05 }"));
    let path = dir.join("quad.circuit");
    std::fs::write(&path, src.replace("stale 0.05 }", "stale 0.5 }")).unwrap();
    path.to_str().unwrap().to_string()
}

struct FaultCase {
    fault: &'static str,
    extra: &'static str,
    message: &'static str,
}

#[test]
pub(super) fn every_bus_fault_ends_in_the_safe_state_with_a_complete_record() {
    let cases = [
        FaultCase {
            fault: "2:overload@0.3",
            extra: PATIENT,
            message: "servo 2 (`hip1`) reports a hardware error: overload error (Hardware Error Status 0x20)",
        },
        FaultCase {
            fault: "3:silent@0.3",
            extra: PATIENT,
            message: "servo 3 (`hip2`): no valid status packet in 100 sync reads in a row (the last: none within 1500 us)",
        },
        FaultCase {
            fault: "1:bad-crc@0.3",
            extra: PATIENT,
            message: "servo 1 (`hip0`): no valid status packet in 100 sync reads in a row (the last: a status packet with a CRC of",
        },
        FaultCase {
            fault: "4:position=5@0.3",
            extra: PATIENT,
            message: "input `hip[3]` read 4.99",
        },
        // With a bus that never gives up, the port's `stale` limit is what trips on a silent servo.
        FaultCase {
            fault: "3:silent@0.3",
            extra: "max_missed = 100000\ntimeout_us = 1500",
            message: "input `hip[2]` is stale at tick",
        },
    ];
    for case in cases {
        let mut bus = FakeBus::spawn(
            servos(&[1, 2, 3, 4], &XM430_W350, 0),
            vec![Fault::parse(case.fault).unwrap()],
        )
        .unwrap();
        let dir = crate::support::scratch_dir("dynamixel_fault");
        let manifest = quad_manifest(&dir, &bus.path, case.extra);
        let rec = dir.join("rec.csv");
        let circuit = patient_quad(&dir);
        let (code, out, err) = drive(&circuit, &manifest, "500", "3", &rec);
        assert_eq!(code, 1, "{}: {out}\n{err}", case.fault);
        assert!(out.contains(case.message), "{}: {out}", case.fault);
        assert!(out.contains("safe state latched"), "{out}");
        let ticks = number_after(&out, "ticks        ");
        assert!(
            ticks < 1400,
            "the fault ended the 1500-tick run early: {out}"
        );
        let rows = record_rows(&rec);
        assert_eq!(
            rows.len() as u64,
            ticks,
            "one row per tick, the fault tick included"
        );
        // The last row sent the safe frame: limp torques of 0.
        let last = rows.last().unwrap();
        assert_eq!(&last[last.len() - 4..], &[0.0; 4], "{last:?}");
        assert!(rows.iter().all(|r| r.iter().all(|v| v.is_finite())));
        // Stopping the bus first lets it take the last packets still in the pty.
        bus.stop();
        let counts = bus.counts();
        assert!(counts.sync_writes >= ticks, "{counts:?}");
        bus.with_bus(|b| {
            for s in &b.servos {
                assert!(
                    !s.torque_on(),
                    "{}: servo {} torque off after the fault",
                    case.fault,
                    s.id
                );
            }
        });
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
pub(super) fn a_wrong_model_a_missing_servo_or_a_slow_bus_is_said_before_the_first_command() {
    let mut bus = FakeBus::spawn(
        vec![
            Servo::new(1, &XM430_W350),
            Servo::new(2, &table::XL430_W250),
            Servo::new(3, &XM430_W350),
        ],
        vec![],
    )
    .unwrap();
    let dir = crate::support::scratch_dir("dynamixel_start");
    let manifest = quad_manifest(&dir, &bus.path, "");
    let rec = dir.join("rec.csv");
    let (code, out, err) = drive("examples/quad.circuit", &manifest, "500", "0.2", &rec);
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(err.contains("servo 2 (`hip1`) is an XL430-W250 (model number 1060), but the manifest says XM430-W350 (1020); no command was sent"), "{err}");
    bus.with_bus(|b| b.servos.retain(|s| s.id != 2));
    let (code, _, err) = drive("examples/quad.circuit", &manifest, "500", "0.2", &rec);
    assert_eq!(code, 1);
    assert!(
        err.contains("servo 2 (`hip1`) does not answer a ping on"),
        "{err}"
    );
    assert_eq!(bus.counts().writes, 0, "nothing was written to any servo");
    bus.stop();
    // A slow bus: 1 Mbit/s and the factory return delay at 1 kHz. The warning does the
    // arithmetic; the run starts anyway (and faults when replies go missing).
    let mut bus = FakeBus::spawn(servos(&[1, 2, 3, 4], &XM430_W350, 500), vec![]).unwrap();
    let manifest = quad_manifest(&dir, &bus.path, "");
    let text = std::fs::read_to_string(&manifest)
        .unwrap()
        .replace("baud = 4000000", "baud = 1000000")
        .replace("return_delay_us = 0", "");
    std::fs::write(&manifest, text).unwrap();
    let (_, out, err) = drive("examples/quad.circuit", &manifest, "1000", "0.2", &rec);
    assert!(
        err.contains("warning: the bus cannot keep 1000 Hz: a tick has 1000 us, and one sync read and the sync writes of 4 servos need 3280 us (128 bytes at 1000000 bit/s, 10 bits a byte: 1280 us; plus return delays of 2000 us in all)"),
        "{err}\n{out}"
    );
    bus.stop();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
pub(super) fn manifest_mistakes_are_errors_that_say_what_to_write() {
    let dir = crate::support::scratch_dir("dynamixel_manifest");
    let cases = [
        (
            "model = \"XM430-W350\"",
            "model = \"XM430\"",
            "no Dynamixel model `XM430`; the known ones are XM430-W350, XL430-W250",
        ),
        (
            "mode = \"effort\"",
            "mode = \"torque\"",
            "unknown mode `torque` (effort, velocity, position)",
        ),
        (
            "id = 2\n",
            "id = 1\n",
            "servos `hip0` and `hip1` both have ID 1",
        ),
        (
            "baud = 4000000",
            "baud = 250000",
            "`baud` 250000 is not a Dynamixel rate this system sets",
        ),
        (
            "max_missed = 3",
            "max_missed = 0",
            "`max_missed` must be at least 1",
        ),
        (
            "device = \"/nonexistent/tty\"",
            "device = \"/nonexistent/tty\"",
            "cannot open `/nonexistent/tty`",
        ),
    ];
    for (from, to, want) in cases {
        let manifest = quad_manifest(&dir, "/nonexistent/tty", "");
        let text = std::fs::read_to_string(&manifest)
            .unwrap()
            .replacen(from, to, 1);
        std::fs::write(&manifest, text).unwrap();
        let rec = dir.join("rec.csv");
        let (code, out, err) = drive("examples/quad.circuit", &manifest, "500", "0.1", &rec);
        assert_eq!(code, 1, "{to}: {out}{err}");
        assert!(err.contains(want), "{to}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// ROBOTIS's Dynamixel SDK (PyPI `dynamixel-sdk`, in target/pyenv) as the master of
/// `spinal fake-dynamixel`: ping, read and write, sync read and sync write, access and range
/// errors, the alert bit and the Hardware Error Status, a corrupt status packet.
#[test]
pub(super) fn the_robotis_sdk_drives_spinal_fake_dynamixel() {
    let python = crate::support::root().join("target/pyenv/bin/python");
    let ok = std::process::Command::new(&python)
        .args(["-c", "import dynamixel_sdk"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "this test needs ROBOTIS's SDK: run scripts/setup.sh (it installs python/requirements-test.txt, with dynamixel-sdk, into target/pyenv)"
    );
    let dir = crate::support::scratch_dir("dynamixel_sdk");
    let link = dir.join("bus");
    let manifest = dir.join("sdk.toml");
    std::fs::write(
        &manifest,
        format!(
            "backend = \"dynamixel\"\n[dynamixel]\ndevice = \"{}\"\n\
             [[dynamixel.servo]]\nid = 1\nname = \"a\"\nmodel = \"XM430-W350\"\nmode = \"position\"\n\
             [[dynamixel.servo]]\nid = 2\nname = \"b\"\nmodel = \"XM430-W350\"\nmode = \"position\"\n\
             [[dynamixel.servo]]\nid = 3\nname = \"c\"\nmodel = \"XL430-W250\"\nmode = \"position\"\n",
            link.display()
        ),
    )
    .unwrap();
    // `spinal fake-dynamixel` (in this process, on its own thread) for long enough.
    let m = manifest.to_str().unwrap().to_string();
    let fake = std::thread::spawn(move || {
        crate::support::cli(&[
            "fake-dynamixel",
            "--binding",
            &m,
            "--duration",
            "4.5",
            "--return-delay-us",
            "0",
            "--fault",
            "2:overload@2.0",
            "--fault",
            "3:bad-crc@2.0",
        ])
    });
    let t0 = std::time::Instant::now();
    while std::fs::symlink_metadata(&link).is_err() && t0.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let out = std::process::Command::new(&python)
        .arg(crate::support::root().join("tests/runtime/dynamixel_sdk_check.py"))
        .arg(&link)
        .output()
        .unwrap();
    let (code, summary, err) = fake.join().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("all SDK checks passed"),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(code, 0, "{summary}{err}");
    assert!(
        summary.contains("servo 2 XM430-W350: torque off")
            && summary.contains("hardware error 0x20"),
        "{summary}"
    );
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "the link is removed at the end"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
