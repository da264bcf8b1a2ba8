//! The link does what `docs/udp-protocol.md` says: the reply deadline, the activation handshake,
//! the timeout limit, the record of the fault tick, Ctrl-C and the run duration.

#[allow(unused_imports)]
use super::*;
#[test]
fn a_lost_reply_costs_the_deadline_not_a_kernel_tick() {
    // Every second command's reply is dropped by the robot; the controller waits 0.9 ms for
    // each. The documented deadline must hold to well under a millisecond, on a loaded machine.
    let c = circuit(HIP);
    let schema = spinal_runtime::schema_hash(c.inputs(), c.outputs());
    let opts = FakeOptions {
        drop_every: Some(2),
        ..Default::default()
    };
    let robot = FakeRobot::spawn("127.0.0.1:0", schema, 1, 5.0, vec![0], vec![2], opts).unwrap();
    let mock = MockRobot::new(1, 5.0);
    let mut hw = UdpRobot::new(
        mock.describe().to_vec(),
        "127.0.0.1:0",
        &robot.addr.to_string(),
        schema,
        std::time::Duration::from_micros(900),
    )
    .unwrap()
    .with_max_consecutive_timeouts(1000);
    hw.configure(&[0], &[2]).unwrap();
    hw.activate().unwrap();
    let (mut v, mut fresh) = ([0.0], [false]);
    let mut lost = Vec::new();
    for k in 0..200 {
        let before = hw.stats.timeouts;
        let t0 = std::time::Instant::now();
        hw.read(k as f64 * 0.001, &mut v, &mut fresh).unwrap();
        let waited = t0.elapsed();
        if hw.stats.timeouts > before {
            lost.push(waited.as_secs_f64() * 1e3);
        }
        hw.write(k as f64 * 0.001, &[0.0]).unwrap();
    }
    drop(hw);
    robot.stop();
    assert!(lost.len() >= 90, "{} lost replies", lost.len());
    lost.sort_by(f64::total_cmp);
    let mean = lost.iter().sum::<f64>() / lost.len() as f64;
    let (p50, p90, max) = (
        lost[lost.len() / 2],
        lost[lost.len() * 9 / 10],
        lost[lost.len() - 1],
    );
    eprintln!(
        "lost replies {}: wait mean {mean:.3} ms, p50 {p50:.3}, p90 {p90:.3}, max {max:.3} (deadline 0.9 ms)",
        lost.len()
    );
    assert!(
        lost[0] >= 0.9,
        "a wait ended before the deadline: {:.3} ms",
        lost[0]
    );
    // The median is robust to a preempted wait on a busy CI machine; the documented tolerance
    // is 0.2 ms. (With a socket read timeout, rounded to the kernel tick, the median was 8 ms.)
    assert!(
        p50 < 0.9 + 0.2,
        "median wait per lost reply {p50:.3} ms (mean {mean:.3})"
    );
    assert!(mean < 0.9 + 1.0, "mean wait per lost reply {mean:.3} ms");
}

#[test]
fn no_command_is_written_before_every_sensor_was_fresh() {
    // Reads 0..=2 are not fresh: the runner must not act on input defaults.
    let mut c = circuit(HIP);
    let mut hw = Quiet::new(5.0);
    hw.fresh_from = 3;
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries()).unwrap();
    let report = Runner::new(c.as_mut(), &mut hw, binding, lockstep(10))
        .unwrap()
        .run(&|| false, &mut |_, _, _, _| {});
    assert!(report.fault.is_none(), "{report}");
    assert_eq!(
        hw.first_write_after_reads,
        Some(4),
        "the first command must follow the first fresh read (the fourth)"
    );
    assert_eq!(hw.writes, 7);
}

#[test]
fn without_a_robot_only_polls_go_out() {
    // Nobody answers: activation fails after `max_consecutive_timeouts` polls, no command left.
    let silent = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    silent
        .set_read_timeout(Some(std::time::Duration::from_millis(300)))
        .unwrap();
    let mut c = circuit(HIP);
    let schema = spinal_runtime::schema_hash(c.inputs(), c.outputs());
    let mock = MockRobot::new(1, 5.0);
    let binding = bind(c.inputs(), c.outputs(), mock.describe(), &entries()).unwrap();
    let mut hw = UdpRobot::new(
        mock.describe().to_vec(),
        "127.0.0.1:0",
        &silent.local_addr().unwrap().to_string(),
        schema,
        std::time::Duration::from_millis(2),
    )
    .unwrap()
    .with_max_consecutive_timeouts(5);
    let cfg = RunConfig {
        rate_hz: 200.0,
        max_ticks: Some(20),
        ..Default::default()
    };
    let outcome = match Runner::new(c.as_mut(), &mut hw, binding, cfg) {
        Ok(mut r) => Ok(r.run(&|| false, &mut |_, _, _, _| {})),
        Err(e) => Err(e.to_string()),
    };
    let (mut buf, mut counts) = ([0u8; 1024], Vec::new());
    let mut values = [0.0; 8];
    while let Ok((len, _)) = silent.recv_from(&mut buf) {
        let h = udp::decode(&buf[..len], schema, None, &mut values).expect("a valid frame");
        counts.push(h.n);
    }
    let commands = counts.iter().filter(|&&n| n > 0).count();
    assert_eq!(
        commands, 0,
        "{commands} command frames went out: {outcome:?}"
    );
    match outcome {
        Err(msg) => assert!(msg.contains("no reply to the activation poll"), "{msg}"),
        Ok(report) => panic!("activated without a robot:\n{report}"),
    }
    assert_eq!(counts, vec![0; 5], "five polls");
}

#[test]
fn max_consecutive_timeouts_is_reachable_in_real_time() {
    // No `stale` limit: only the link's own limit (default 20 lost replies in a row) can end
    // the run once the robot dies. At 500 Hz a 0.9 ms deadline leaves time, so no overrun fault.
    let src = "circuit Open { input theta = 0 { unit \"rad\" }
                 state x = 0  x(t+1) = 0.9 * x + 0.1 * theta
                 output torque = x { unit \"N*m\", limit -4..4, mode effort } }";
    let mut c = circuit(src);
    let mock = MockRobot::new(1, 5.0);
    let binding = bind(c.inputs(), c.outputs(), mock.describe(), &entries()).unwrap();
    let schema = spinal_runtime::schema_hash(c.inputs(), c.outputs());
    let opts = FakeOptions {
        die_after: Some(50),
        ..Default::default()
    };
    let robot = FakeRobot::spawn("127.0.0.1:0", schema, 1, 5.0, vec![0], vec![2], opts).unwrap();
    let mut hw = UdpRobot::new(
        mock.describe().to_vec(),
        "127.0.0.1:0",
        &robot.addr.to_string(),
        schema,
        std::time::Duration::from_micros(900),
    )
    .unwrap();
    let cfg = RunConfig {
        rate_hz: 500.0,
        max_ticks: Some(1000),
        ..Default::default()
    };
    let report = Runner::new(c.as_mut(), &mut hw, binding, cfg)
        .unwrap()
        .run(&|| false, &mut |_, _, _, _| {});
    robot.stop();
    match &report.fault {
        Some(Fault::Hardware { tick, message }) => {
            assert!(message.contains("for 20 periods"), "{message}");
            // The robot answered 50 commands; the 20th missing reply in a row is at tick 70
            // (earlier only if some of the last replies were late).
            assert!((60..=70).contains(tick), "{report}");
        }
        other => panic!("expected the link's timeout fault, got {other:?}\n{report}"),
    }
    assert!(hw.stats.timeouts >= 20, "{:?}", hw.stats);
}

#[test]
fn the_record_shows_what_was_received_and_sent_on_the_fault_tick() {
    let src = "circuit R { input theta = 0 { unit \"rad\" }  param k = 1 { unit \"N*m/rad\" }
                 output torque = 1 + k * theta { unit \"N*m\", limit -4..4, mode effort, safe 0.25 } }";
    let mut c = circuit(src);
    let mut hw = MockRobot::new(1, 5.0);
    hw.faults.nan_after = Some(4);
    let mut record = Vec::new();
    let mut status = Vec::new();
    let mut rec = spinal_cli::record::Record::new(&mut record);
    let report = spinal_cli::drive::drive(
        c.as_mut(),
        &mut hw,
        &entries(),
        lockstep(100),
        Some(&mut rec),
        &mut status,
    )
    .expect("drive");
    rec.finish().expect("a record in memory cannot fail");
    assert!(
        matches!(report.fault, Some(Fault::NonFiniteInput { tick: 4, .. })),
        "{report}"
    );
    let text = String::from_utf8(record).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "tick,t,theta,torque");
    assert_eq!(lines.len(), 1 + 5, "ticks 0..=4:\n{text}");
    let last: Vec<&str> = lines[5].split(',').collect();
    assert_eq!(last[0], "4");
    assert_eq!(
        last[2], "NaN",
        "the value received at the fault tick: {text}"
    );
    assert_eq!(
        last[3], "0.25",
        "the safe frame sent at the fault tick: {text}"
    );
    let before: Vec<f64> = lines[4].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(
        before[3],
        1.0 + before[2],
        "a normal tick: the command sent"
    );
}

/// Runs this test binary again as a child (same test, `SPINAL_SIGINT_CHILD` set).
#[test]
fn ctrl_c_ends_a_drive_with_status_130_and_is_reset_per_drive() {
    const NAME: &str = "runtime::link::ctrl_c_ends_a_drive_with_status_130_and_is_reset_per_drive";
    let root = crate::support::root();
    if let Ok(rec) = std::env::var("SPINAL_SIGINT_CHILD") {
        // Child: a 30 s real-time drive the parent interrupts, then a second drive in the same
        // process, which must run to its end.
        let manifest = root.join("examples/mock.toml");
        let manifest = manifest.to_str().unwrap();
        let (code, out, err) = crate::support::cli(&[
            "drive",
            "examples/hip.circuit",
            "--binding",
            manifest,
            "--duration",
            "30",
            "--record",
            &rec,
        ]);
        println!("FIRST exit {code}\n{out}{err}");
        let (code2, out2, err2) = crate::support::cli(&[
            "drive",
            "examples/hip.circuit",
            "--binding",
            manifest,
            "--lockstep",
            "--duration",
            "0.05",
        ]);
        println!("SECOND exit {code2}\n{out2}{err2}");
        use std::io::Write as _;
        let _ = std::io::stdout().flush();
        std::process::exit(code);
    }
    let dir = crate::support::scratch_dir("sigint");
    let rec = dir.join("rec.csv");
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([NAME, "--exact", "--nocapture", "--test-threads", "1"])
        .env("SPINAL_SIGINT_CHILD", &rec)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the drive is running (its record has data), then send SIGINT.
    let t0 = std::time::Instant::now();
    while std::fs::metadata(&rec).map_or(true, |m| m.len() == 0) {
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(20),
            "the child's drive never started"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let until = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if std::time::Instant::now() > until {
            let _ = child.kill();
            panic!("the child did not stop after SIGINT");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let first = stdout.split("SECOND").next().unwrap_or("");
    let second = stdout.split("SECOND").nth(1).unwrap_or("");
    let record = std::fs::read_to_string(&rec).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(status.code(), Some(130), "{stdout}");
    assert!(
        first.contains("stopped by signal") && !first.contains("fault        none"),
        "{first}"
    );
    assert!(
        t0.elapsed() < std::time::Duration::from_secs(25),
        "the first drive ran on"
    );
    assert!(record.ends_with('\n') && record.lines().count() > 2);
    assert!(
        second.contains(" exit 0")
            && second.contains("ticks        50")
            && second.contains("fault        none"),
        "the second drive was stopped by the first one's signal:\n{second}"
    );
}

#[test]
fn a_real_time_run_lasts_its_wall_clock_duration_when_ticks_are_skipped() {
    // Every read takes 3 ms at 1 kHz: the loop skips periods. `spinal drive --duration 0.3`
    // used to mean 300 ticks (0.9 s here); it is 0.3 s of wall clock.
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    hw.faults.read_delay = Some(std::time::Duration::from_millis(3));
    let cfg = RunConfig {
        rate_hz: 1000.0,
        max_wall: Some(std::time::Duration::from_millis(300)),
        max_consecutive_overruns: u32::MAX,
        ..Default::default()
    };
    let report = run(c.as_mut(), &mut hw, cfg);
    assert!(report.fault.is_none(), "{report}");
    let wall = report.elapsed.as_secs_f64();
    assert!((0.3..0.5).contains(&wall), "{report}");
    assert!(report.ticks <= 100 && report.ticks >= 20, "{report}");
    assert_eq!(report.seconds, wall);
    assert!(
        report.to_string().starts_with(&format!(
            "ticks        {} ({:.3} s wall clock)",
            report.ticks, wall
        )),
        "{report}"
    );
    // Lockstep time is simulated: `max_wall` does not apply, ticks do.
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    let cfg = RunConfig {
        max_wall: Some(std::time::Duration::from_nanos(1)),
        ..lockstep(50)
    };
    let report = run(c.as_mut(), &mut hw, cfg);
    assert_eq!(report.ticks, 50, "{report}");
    assert!(
        report
            .to_string()
            .starts_with("ticks        50 (0.050 s simulated)")
    );
}
