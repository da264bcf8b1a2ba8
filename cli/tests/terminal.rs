//! Every long-running command run on a terminal (a pseudo-terminal, through Python's `pty`), as
//! people run them: progress lines appear, the command ends, Ctrl-C stops a run with its report.
//! `spinal sweep` used to deadlock here every time (its workers printed progress while the
//! binary held stderr's lock). These tests need the binary itself, so they live with its
//! package (cargo builds it for them: `CARGO_BIN_EXE_spinal`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

/// Runs `spinal ARGS` on a terminal from the repository root; returns what the terminal showed
/// and the exit code (`None`: still running after `timeout_s`, killed).
fn on_terminal(args: &[&str], timeout_s: f64, interrupt_after_s: f64) -> (String, Option<i32>) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/pty_run.py");
    let o = Command::new("python3")
        .arg(script)
        .arg(timeout_s.to_string())
        .arg(interrupt_after_s.to_string())
        .arg(env!("CARGO_BIN_EXE_spinal"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("python3 runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let code = text
        .lines()
        .last()
        .and_then(|l| l.strip_prefix("exit "))
        .and_then(|c| c.parse().ok());
    (text, code)
}

/// `spinal sweep` of the Matsuoka oscillator's `w_fe` over `sets` values, on a terminal.
fn sweep(sets: usize, steps: usize, extra: &[&str]) -> (String, Option<i32>) {
    let values = format!("w_fe=-2.5:-1.5:{sets}");
    let steps = steps.to_string();
    let mut args = vec![
        "sweep",
        "circuits/neurons/matsuoka.circuit",
        "--circuit",
        "Matsuoka",
        "--set",
        &values,
        "--steps",
        &steps,
        "--metric",
        "max(torque)",
    ];
    args.extend_from_slice(extra);
    on_terminal(&args, 120.0, 0.0)
}

#[test]
fn sweep_on_a_terminal_shows_progress_and_ends() {
    let (text, code) = sweep(40, 3000, &["--threads", "2"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("sweep 40/40 instances"), "{text}");
    assert!(text.contains("40 instances x 3000 steps"), "{text}");
    // One instance per kernel too.
    let (text, code) = sweep(8, 1000, &["--lanes", "1"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("sweep 8/8 instances"), "{text}");
}

/// `spinal bench` runs in fresh processes (10 by default); on a terminal it says which one runs,
/// then prints each figure's median and worst over them.
#[test]
fn bench_on_a_terminal_shows_its_processes_and_their_median_and_worst() {
    let (text, code) = on_terminal(
        &[
            "bench",
            "circuits/bench/so2.circuit",
            "--processes",
            "3",
            "--steps",
            "2000",
            "--runs",
            "1",
        ],
        120.0,
        0.0,
    );
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("bench: process 3/3"), "{text}");
    assert!(
        text.contains("3 processes, each the median of 1 rounds of 2000 steps per backend"),
        "{text}"
    );
    let row = text
        .lines()
        .find(|l| l.trim_start().starts_with("jit in place "))
        .unwrap_or_else(|| panic!("no `jit in place` row: {text}"));
    let numbers: Vec<f64> = row
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    assert_eq!(numbers.len(), 2, "{row}");
    assert!(
        numbers[0] > 0.0 && numbers[0] <= numbers[1],
        "median <= worst: {row}"
    );
}

/// A wrong `--peers` path is refused before the benchmark runs: one line, exit 2, no figures.
#[test]
fn bench_refuses_a_missing_peer_harness_before_it_runs() {
    let o = Command::new(env!("CARGO_BIN_EXE_spinal"))
        .args(["bench", "circuits/bench/quad4.circuit", "--processes", "1"])
        .args(["--peers", "no/such/peers.py"])
        .current_dir(root())
        .output()
        .expect("spinal runs");
    let text = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{text}{err}");
    assert!(text.is_empty(), "the benchmark ran: {text}");
    assert!(
        err.contains("no peer harness at `no/such/peers.py`"),
        "{err}"
    );
}

/// `spinal bench --peers`: the peer harness (scripts/peers) builds the hand-written C with gcc,
/// checks its outputs against this binary's interpreter, and prints it beside the JIT's
/// many-steps figure; numba and JAX are optional (reported as not installed when missing).
#[test]
fn bench_peers_check_the_gcc_peer_against_the_interpreter() {
    for (file, what) in [
        ("circuits/bench/quad4.circuit", "quad4"),
        ("circuits/bench/ring1000.circuit", "ring"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_spinal"))
            .args([
                "bench",
                file,
                "--processes",
                "1",
                "--runs",
                "1",
                "--steps",
                "2000",
            ])
            .arg("--peers")
            .env("SPINAL_PYTHON", "python3")
            .current_dir(root())
            .output()
            .expect("spinal runs");
        let text = String::from_utf8_lossy(&o.stdout);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{what}: {text}{err}");
        assert!(text.contains("spinal jit run"), "{what}: {text}");
        let gcc = text
            .lines()
            .find(|l| l.trim_start().starts_with("gcc "))
            .unwrap_or_else(|| panic!("{what}: no gcc row: {text}{err}"));
        assert!(gcc.contains("output: bit for bit"), "{what}: {gcc}");
        for peer in ["numba", "jax"] {
            let row = text
                .lines()
                .find(|l| l.trim_start().starts_with(peer))
                .unwrap_or_else(|| panic!("{what}: no {peer} row: {text}"));
            assert!(
                row.contains("not installed") || row.contains("output: "),
                "{what}: {row}"
            );
        }
    }
}

#[test]
fn trials_on_a_terminal_show_progress_and_end() {
    let (text, code) = on_terminal(
        &[
            "trials",
            "circuits/robots/kimura_quadruped.circuit",
            "--robot",
            "robots/quadruped/robot.toml",
            "--trials",
            "4",
            "--duration",
            "2",
            "--vary",
            "mass=0.9..1.1",
        ],
        180.0,
        0.0,
    );
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("trials 4/4"), "{text}");
    assert!(text.contains("rate         "), "{text}");
}

#[test]
fn tune_on_a_terminal_shows_progress_and_its_best() {
    let (text, code) = on_terminal(
        &[
            "tune",
            "circuits/robots/kimura_quadruped.circuit",
            "--robot",
            "robots/quadruped/robot.toml",
            "--param",
            "k_tsr=0.5..1.5",
            "--objective",
            "rate",
            "--trials",
            "2",
            "--duration",
            "1",
            "--generations",
            "2",
            "--population",
            "2",
        ],
        180.0,
        0.0,
    );
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("generation 2/2  candidate 2/2  trials 2/2"),
        "{text}"
    );
    assert!(text.contains("generation   2/2: best"), "{text}");
    assert!(text.contains("best         "), "{text}");
}

#[test]
fn sim_on_a_terminal_shows_progress_and_its_report() {
    let (text, code) = on_terminal(
        &[
            "sim",
            "circuits/robots/kimura_quadruped.circuit",
            "--robot",
            "robots/quadruped/robot.toml",
            "--duration",
            "2",
        ],
        180.0,
        0.0,
    );
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("sim t 2.0 / 2.0 s"), "{text}");
    assert!(text.contains("fault        none"), "{text}");
}

#[test]
fn drive_on_a_terminal_stops_at_ctrl_c_with_its_report() {
    let (text, code) = on_terminal(
        &[
            "drive",
            "examples/hip.circuit",
            "--binding",
            "examples/mock.toml",
            "--duration",
            "60",
        ],
        60.0,
        2.5,
    );
    assert_eq!(code, Some(130), "{text}");
    assert!(text.contains("tick 1000 t"), "{text}");
    assert!(text.contains("stopped by signal"), "{text}");
}

/// `spinal run --watch` on a terminal: it runs, runs again when the file is saved (the trace
/// rewritten), prints the diagnostics of a broken save and keeps the last trace, and stops at
/// Ctrl-C.
#[test]
fn run_watch_reruns_on_save_and_stops_at_ctrl_c() {
    let dir = std::env::temp_dir().join(format!("spinal-watch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("count.circuit");
    let out = dir.join("trace.csv");
    let body = |step: &str| {
        format!("circuit Count {{\n    state x = 0\n    x(t+1) = {step}\n    output o = x\n}}\n")
    };
    std::fs::write(&file, body("x + 1")).unwrap();
    let editor = {
        let (file, out) = (file.clone(), out.clone());
        std::thread::spawn(move || {
            // Each save once the previous run has written its trace.
            let wait_for = |want: &str| {
                let t0 = std::time::Instant::now();
                while !std::fs::read_to_string(&out).is_ok_and(|t| t.contains(want)) {
                    assert!(t0.elapsed().as_secs() < 30, "no trace with {want}");
                    std::thread::sleep(std::time::Duration::from_millis(50));
                }
            };
            wait_for("\n2,");
            std::fs::write(&file, body("x + 10")).unwrap();
            wait_for(",20.0\n");
            std::fs::write(&file, body("x + nope")).unwrap();
        })
    };
    let (text, code) = on_terminal(
        &[
            "run",
            file.to_str().unwrap(),
            "--steps",
            "3",
            "--out",
            out.to_str().unwrap(),
            "--watch",
        ],
        60.0,
        6.0,
    );
    editor.join().unwrap();
    assert_eq!(code, Some(130), "{text}");
    for want in [
        "watch: run 1 done",
        "count.circuit changed; running again",
        "watch: run 2 done",
        "nope",
        "watch: run 3 failed",
        "watch: stopped after 3 runs",
    ] {
        assert!(text.contains(want), "{want} missing from:\n{text}");
    }
    // The broken save left the last good trace (run 2: o = 10, 20, 30).
    let trace = std::fs::read_to_string(&out).unwrap();
    assert!(trace.contains(",20.0\n"), "{trace}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `spinal fake-dynamixel` and `spinal drive` on its emulated bus, each on a terminal: the
/// drive stops at Ctrl-C with its report and leaves the servos limp; the fake bus stops at
/// Ctrl-C with its summary (every servo's torque off) and removes its link.
#[test]
fn dynamixel_drive_and_fake_bus_stop_at_ctrl_c_on_a_terminal() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("terminal_dynamixel");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let link = dir.join("bus");
    let manifest = dir.join("bus.toml");
    // Patient settings: the other tests of this binary keep both cores busy, and a busy machine
    // delays a pty's bytes by tens of milliseconds (tests/runtime/dynamixel_link.rs, `PATIENT`).
    let text = std::fs::read_to_string(root().join("examples/dynamixel.toml"))
        .unwrap()
        .replace("../target/dynamixel-bus", link.to_str().unwrap())
        .replace("max_missed = 3", "max_missed = 1000");
    std::fs::write(&manifest, text).unwrap();
    let quad = std::fs::read_to_string(root().join("examples/quad.circuit"))
        .unwrap()
        .replace(
            "\"../circuits/neurons/matsuoka.circuit\"",
            "\"std/neurons/matsuoka\"",
        )
        .replace("stale 0.05 }", "stale 1 }");
    let circuit = dir.join("quad.circuit");
    std::fs::write(&circuit, quad).unwrap();
    let m = manifest.to_str().unwrap().to_string();
    let fake =
        std::thread::spawn(move || on_terminal(&["fake-dynamixel", "--binding", &m], 60.0, 5.0));
    let t0 = std::time::Instant::now();
    while std::fs::symlink_metadata(&link).is_err() {
        assert!(
            t0.elapsed().as_secs() < 4,
            "the fake bus never linked its pty"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let (text, code) = on_terminal(
        &[
            "drive",
            circuit.to_str().unwrap(),
            "--binding",
            manifest.to_str().unwrap(),
            "--rate",
            "500",
            "--duration",
            "30",
            "--record",
            dir.join("rec.csv").to_str().unwrap(),
        ],
        30.0,
        1.5,
    );
    assert_eq!(code, Some(130), "{text}");
    assert!(text.contains("tick 500 t"), "{text}");
    // The record has every tick, all finite; the safe frame went out after the last tick (the
    // fake bus's summary below shows every servo limp).
    let at = text.find("ticks        ").expect("a report") + 13;
    let ticks: usize = text[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect::<String>()
        .parse()
        .unwrap();
    let record = std::fs::read_to_string(dir.join("rec.csv")).unwrap();
    assert!(record.ends_with('\n'));
    let rows: Vec<&str> = record.lines().skip(1).collect();
    assert_eq!(rows.len(), ticks, "one row per tick");
    assert!(
        rows.iter().all(|r| r
            .split(',')
            .all(|v| v.parse::<f64>().is_ok_and(f64::is_finite))),
        "finite rows"
    );
    assert!(text.contains("stopped by signal"), "{text}");
    assert!(
        text.contains("dynamixel    4 servos at 4000000 bit/s"),
        "{text}"
    );
    let (fake_text, fake_code) = fake.join().unwrap();
    assert_eq!(fake_code, Some(0), "{fake_text}");
    assert!(
        fake_text.contains("fake Dynamixel bus on /dev/pts/"),
        "{fake_text}"
    );
    for id in 1..=4 {
        assert!(
            fake_text.contains(&format!("servo {id} XM430-W350: torque off, current mode")),
            "{fake_text}"
        );
    }
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "the link is gone"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Code review 2, R1, and issue 27, item 8: a MuJoCo error (here an arena too small for the
/// model) no longer ends the process. The run ends as a latched fault carrying MuJoCo's message,
/// with its report (exit 1, as for any fault) and a record of every tick it ran.
#[test]
fn a_mujoco_error_ends_the_run_as_a_fault_with_report_and_record() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mujoco-error");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    copy_dir(&root().join("robots/quadruped"), &dir);
    let xml = dir.join("quadruped.xml");
    let text = std::fs::read_to_string(&xml).unwrap();
    assert!(text.contains("<size memory=\"4M\"/>"));
    std::fs::write(
        &xml,
        text.replace("<size memory=\"4M\"/>", "<size memory=\"8K\"/>"),
    )
    .unwrap();
    let rec = dir.join("rec.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_spinal"))
        .args(["sim", "circuits/robots/kimura_quadruped.circuit", "--robot"])
        .arg(dir.join("robot.toml"))
        .args(["--duration", "1", "--json", "--record"])
        .arg(&rec)
        .current_dir(root())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{out}{err}");
    assert!(!err.contains("error:"), "{err}");
    let report: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    let fault = report["fault"].as_str().unwrap();
    assert!(
        fault.contains("MuJoCo stopped the simulation: mj_stackAlloc: out of memory")
            && fault.contains("size memory"),
        "{fault}"
    );
    // `--json`: stdout is the JSON line; the human report is on stderr.
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(err.contains("safe state latched"), "{err}");
    // One line per tick the run made, after the header; the last is the faulted tick.
    let lines = std::fs::read_to_string(&rec).unwrap();
    let ticks = err
        .lines()
        .find_map(|l| l.strip_prefix("simulated"))
        .and_then(|l| l.split(", ").nth(1))
        .and_then(|l| l.split(' ').next())
        .and_then(|n| n.parse::<usize>().ok())
        .unwrap();
    assert!(ticks > 0 && ticks < 1000, "{err}");
    assert_eq!(lines.lines().count(), ticks + 1, "{lines}");
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// Issue 27, item 8, for campaigns: a MuJoCo error fails its trial with MuJoCo's message and
/// the campaign goes on; and the binary's table is the library's (`run_with`), row for row.
#[test]
fn trials_survive_a_mujoco_error_and_the_binary_table_is_the_library_one() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("trials-isolated");
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&root().join("robots/quadruped"), &dir.join("q"));
    let xml = dir.join("q/quadruped.xml");
    let text = std::fs::read_to_string(&xml).unwrap();
    std::fs::write(
        &xml,
        text.replace("<size memory=\"4M\"/>", "<size memory=\"8K\"/>"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_spinal"))
        .args([
            "trials",
            "circuits/robots/kimura_quadruped.circuit",
            "--robot",
        ])
        .arg(dir.join("q/robot.toml"))
        .args([
            "--trials",
            "3",
            "--duration",
            "1",
            "--vary",
            "mass=0.9..1.1",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("rate         0 of 3"), "{out}");
    // A trial steps its physics inline on a supervised thread of its own: the error loses
    // that thread and the trial's report, not the campaign.
    assert_eq!(
        out.matches("no report: MuJoCo stopped the simulation: mj_stackAlloc")
            .count(),
        3,
        "{out}"
    );

    // The robot file by its full path: an in-process run reads it from this process's folder.
    let robot = root()
        .join("robots/quadruped/robot.toml")
        .display()
        .to_string();
    let args = [
        "trials",
        "circuits/robots/kimura_quadruped.circuit",
        "--robot",
        robot.as_str(),
        "--trials",
        "4",
        "--duration",
        "2",
        "--vary",
        "mass=0.85..1.15",
        "--vary",
        "friction=0.6..1.6",
        "--compare",
        "k_tsr=0",
        "--out",
    ];
    let binary = dir.join("binary.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_spinal"))
        .args(args)
        .arg(&binary)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let in_process = dir.join("in_process.csv");
    let mut argv: Vec<std::ffi::OsString> = vec!["spinal".into()];
    argv.extend(args.iter().map(Into::into));
    argv.push(in_process.clone().into());
    let (mut so, mut se) = (Vec::new(), Vec::new());
    let code = spinal_cli::run_with(
        argv,
        &mut spinal_cli::FsLoader::rooted(root()),
        &mut so,
        &mut se,
    );
    assert_eq!(code, 0, "{}", String::from_utf8_lossy(&se));
    assert_eq!(
        std::fs::read_to_string(&binary).unwrap(),
        std::fs::read_to_string(&in_process).unwrap()
    );
}

/// Issue 31: without a working EGL, or without ffmpeg for an MP4, `spinal sim --video` says what
/// to install, before any physics is done.
#[test]
fn a_video_without_egl_or_ffmpeg_names_what_to_install() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("video-missing");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let run = |video: &str, env: (&str, &str)| {
        Command::new(env!("CARGO_BIN_EXE_spinal"))
            .args(["sim", "circuits/robots/kimura_quadruped.circuit", "--robot"])
            .args([
                "robots/quadruped/robot.toml",
                "--duration",
                "0.2",
                "--video",
            ])
            .arg(dir.join(video))
            .env(env.0, env.1)
            .current_dir(root())
            .output()
            .unwrap()
    };
    // glvnd finds no EGL vendor library: as on a machine without Mesa's EGL.
    let o = run(
        "a.gif",
        ("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent.json"),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot render") && err.contains("libegl1 libegl-mesa0 libgl1-mesa-dri"),
        "{err}"
    );
    assert!(o.stdout.is_empty(), "no run without its video");
    let o = run("a.mp4", ("PATH", "/nonexistent"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("apt-get install ffmpeg"), "{err}");
}

/// Issue 31, item 2: `spinal view` under Xvfb (the `viewer` feature: its own CI step). It opens MuJoCo's viewer, draws frames while
/// the run goes on in real time, and ends with the report at the run's end or when `q` is typed
/// (the scripted close); without a display it says so.
#[cfg(feature = "viewer")]
#[test]
fn spinal_view_runs_in_a_window_under_xvfb_and_closes_on_q() {
    // Xvfb picks a free display and writes its number when it is ready (`-displayfd`).
    let mut xvfb = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "800x600x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("Xvfb (scripts/setup.sh --viewer installs it)");
    let mut number = String::new();
    {
        use std::io::BufRead as _;
        let mut out = std::io::BufReader::new(xvfb.stdout.take().unwrap());
        out.read_line(&mut number).unwrap();
    }
    assert!(!number.trim().is_empty(), "Xvfb did not start");
    let display = format!(":{}", number.trim());
    let view = |duration: &str, input: &[u8]| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_spinal"))
            .args([
                "view",
                "circuits/robots/kimura_quadruped.circuit",
                "--robot",
            ])
            .args(["robots/quadruped/robot.toml", "--duration", duration])
            .env("DISPLAY", &display)
            .env_remove("WAYLAND_DISPLAY")
            .current_dir(root())
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        // Typed after the window is up.
        std::thread::sleep(std::time::Duration::from_millis(1500));
        use std::io::Write as _;
        let _ = stdin.write_all(input);
        drop(stdin);
        let t = std::time::Instant::now();
        let out = child.wait_with_output().unwrap();
        (out, t.elapsed().as_secs_f64())
    };
    // To the run's end: 3 s in real time (about), the report, frames drawn. (A 1 s run drew a
    // single frame once, with Mesa's software renderer on a 2-core machine busy with two builds.)
    let (o, _) = view("3", b"");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(0), "{out}{err}");
    assert!(out.contains("simulated    3.000 s"), "{out}");
    let frames: u64 = err
        .lines()
        .find_map(|l| l.strip_prefix("view: "))
        .and_then(|l| l.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    assert!(frames >= 2, "{err}");
    // `q` typed: a 60 s run ends at once, with its report.
    let (o, waited) = view("60", b"q\n");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(130), "{out}{err}");
    assert!(out.contains("stopped      early"), "{out}");
    assert!(waited < 20.0, "ended {waited:.1} s after the q");
    let _ = xvfb.kill();
    let _ = xvfb.wait();
    // No display at all.
    let o = Command::new(env!("CARGO_BIN_EXE_spinal"))
        .args([
            "view",
            "circuits/robots/kimura_quadruped.circuit",
            "--robot",
        ])
        .arg("robots/quadruped/robot.toml")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("there is no display") && err.contains("--video"),
        "{err}"
    );
}
