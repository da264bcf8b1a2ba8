//! `backend = "zenoh"` against a robot written with PyPI's eclipse-zenoh (same version as the
//! pinned crate) whose messages are (de)serialized by PyPI's rosbags (cli/tests/zenoh_robot.py):
//! a normal run, the robot going silent (stale → safe), a NaN reading, Ctrl-C on a terminal.
//! Only with `--features zenoh` (its own step in .ci/run): `cargo test -p spinal-cli --features
//! zenoh --test zenoh`.
#![cfg(feature = "zenoh")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

fn python() -> PathBuf {
    let p = root().join("target/pyenv/bin/python");
    let ok = Command::new(&p)
        .args(["-c", "import zenoh, rosbags"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "run scripts/setup.sh: it installs eclipse-zenoh and rosbags into target/pyenv"
    );
    p
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

const JOINTS: &str = "hip0,hip1,hip2,hip3";

struct Robot {
    child: Child,
    summary: PathBuf,
}

impl Robot {
    fn start(dir: &Path, port: u16, extra: &[&str]) -> Robot {
        let summary = dir.join("robot.json");
        let _ = std::fs::remove_file(&summary);
        let mut child = Command::new(python())
            .arg(root().join("cli/tests/zenoh_robot.py"))
            .arg(format!("tcp/127.0.0.1:{port}"))
            .arg("quad")
            .arg(JOINTS)
            .arg(&summary)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        // Wait for its first line: the session is open and listening.
        use std::io::BufRead;
        let mut line = String::new();
        let out = child.stdout.take().unwrap();
        std::io::BufReader::new(out).read_line(&mut line).unwrap();
        assert!(line.contains("robot listening"), "{line}");
        Robot { child, summary }
    }

    /// Stops the robot and returns its summary.
    fn finish(mut self) -> serde_json::Value {
        let _ = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status();
        let _ = self.child.wait();
        let text = std::fs::read_to_string(&self.summary).expect("the robot wrote its summary");
        serde_json::from_str(&text).unwrap()
    }
}

fn manifest(dir: &Path, port: u16) -> PathBuf {
    let mut m = format!(
        "backend = \"zenoh\"\n[zenoh]\nconnect = [\"tcp/127.0.0.1:{port}\"]\nnamespace = \"/quad\"\ntimeout_us = 3000\n"
    );
    for j in JOINTS.split(',') {
        m.push_str(&format!(
            "[[zenoh.joint]]\nname = \"{j}\"\ncommand = \"effort\"\n"
        ));
    }
    m.push_str("[[bind]]\nport = \"hip\"\nresource = [\"hip0/position\", \"hip1/position\", \"hip2/position\", \"hip3/position\"]\n");
    m.push_str("[[bind]]\nport = \"torque\"\nresource = [\"hip0/goal_effort\", \"hip1/goal_effort\", \"hip2/goal_effort\", \"hip3/goal_effort\"]\n");
    let path = dir.join("zenoh.toml");
    std::fs::write(&path, m).unwrap();
    path
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn drive(manifest: &Path, rec: &Path, duration: &str) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_spinal"))
        .args(["drive", "examples/quad.circuit", "--binding"])
        .arg(manifest)
        .args(["--rate", "200", "--duration", duration, "--record"])
        .arg(rec)
        .current_dir(root())
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn ticks_of(out: &str) -> u64 {
    let at = out.find("ticks        ").expect("a report") + 13;
    out[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect::<String>()
        .parse()
        .unwrap()
}

/// Every record row is complete: tick, t, 4 readings, 4 commands, all finite unless `nan_ok`
/// (a reading that tripped the guard is recorded as received).
fn check_record(rec: &Path, ticks: u64, nan_ok: bool) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(rec).unwrap();
    assert!(text.ends_with('\n'));
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, ticks);
    for r in &rows {
        assert_eq!(r.len(), 10, "{r:?}");
        assert!(nan_ok || r.iter().all(|v| v.is_finite()), "{r:?}");
        assert!(
            r[6..].iter().all(|v| v.is_finite()),
            "a command is always finite: {r:?}"
        );
    }
    rows
}

#[test]
fn drive_runs_the_quadruped_on_a_zenoh_robot_and_ends_safe() {
    let dir = scratch("zenoh_normal");
    let port = free_port();
    let robot = Robot::start(&dir, port, &[]);
    let m = manifest(&dir, port);
    let rec = dir.join("rec.csv");
    let (code, out, err) = drive(&m, &rec, "1");
    let s = robot.finish();
    assert_eq!(code, 0, "{out}\n{err}");
    let ticks = ticks_of(&out);
    assert!(ticks >= 100, "{out}");
    let rows = check_record(&rec, ticks, false);
    // The robot's CDR decoder (rosbags) and zenoh's attachment decoder accepted every message.
    assert_eq!(s["decode_errors"], serde_json::json!([]), "{s}");
    assert_eq!(s["attachment_errors"], serde_json::json!([]), "{s}");
    assert_eq!(s["sequences_increase"], true, "{s}");
    // One command per tick and the safe stop (limp: zero torques).
    assert_eq!(s["commands"].as_u64().unwrap(), ticks + 1, "{s}\n{out}");
    for j in JOINTS.split(',') {
        assert_eq!(s["last_command"][j], 0.0, "{s}");
    }
    // The robot's state reached the circuit: hip readings move from 0.1.
    assert_eq!(rows[0][2], 0.1);
    assert!(
        rows.iter().any(|r| (r[2] - 0.1).abs() > 1e-3),
        "the hips moved"
    );
    assert!(out.contains("zenoh        "), "{out}");
    let diag = s["diagnostics"].to_string();
    assert!(
        diag.contains("fault        none"),
        "the report reached the diagnostics topic: {diag}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_silent_or_nan_robot_ends_in_the_safe_state() {
    for (flag, want) in [
        ("--silent-after", "input `hip[0]` is stale at tick"),
        ("--nan-after", "input `hip[1]` read NaN at tick"),
    ] {
        let dir = scratch("zenoh_fault");
        let port = free_port();
        let robot = Robot::start(&dir, port, &[flag, "0.3"]);
        let m = manifest(&dir, port);
        let rec = dir.join("rec.csv");
        let (code, out, err) = drive(&m, &rec, "3");
        let s = robot.finish();
        assert_eq!(code, 1, "{flag}: {out}\n{err}");
        assert!(
            out.contains(want) && out.contains("safe state latched"),
            "{flag}: {out}"
        );
        let ticks = ticks_of(&out);
        assert!(ticks < 400, "{out}");
        let rows = check_record(&rec, ticks, flag == "--nan-after");
        assert_eq!(
            &rows.last().unwrap()[6..],
            &[0.0; 4],
            "the fault tick sent the safe frame"
        );
        assert_eq!(
            s["commands"].as_u64().unwrap(),
            ticks,
            "{flag}: every tick but the fault's sent a command, and the fault's the safe one: {s}"
        );
        for j in JOINTS.split(',') {
            assert_eq!(s["last_command"][j], 0.0, "{s}");
        }
        assert!(
            s["diagnostics"].to_string().contains("safe state latched"),
            "{s}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn no_robot_no_command_and_a_clear_error() {
    let dir = scratch("zenoh_none");
    let port = free_port();
    let m = manifest(&dir, port);
    let text = std::fs::read_to_string(&m).unwrap().replace(
        "timeout_us = 3000",
        "timeout_us = 3000\nwait_for_robot_s = 0.5",
    );
    std::fs::write(&m, text).unwrap();
    let (code, out, err) = drive(&m, &dir.join("rec.csv"), "1");
    assert_eq!(code, 1, "{out}{err}");
    assert!(err.contains("no joint state on `0/quad/joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e` within 0.5 s; no command was sent"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ctrl_c_on_a_terminal_stops_the_drive_with_the_safe_command_last() {
    let dir = scratch("zenoh_sigint");
    let port = free_port();
    let robot = Robot::start(&dir, port, &[]);
    let m = manifest(&dir, port);
    let o = Command::new("python3")
        .arg(root().join("cli/tests/pty_run.py"))
        .args([
            "30",
            "1.5",
            env!("CARGO_BIN_EXE_spinal"),
            "drive",
            "examples/quad.circuit",
            "--binding",
        ])
        .arg(&m)
        .args(["--rate", "200", "--duration", "60"])
        .current_dir(root())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let s = robot.finish();
    assert!(text.trim_end().ends_with("exit 130"), "{text}");
    assert!(text.contains("stopped by signal"), "{text}");
    for j in JOINTS.split(',') {
        assert_eq!(
            s["last_command"][j], 0.0,
            "the last command is the safe one: {s}"
        );
    }
    assert!(
        s["diagnostics"].to_string().contains("stopped by signal"),
        "{s}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
