//! The UDP link against the reference fake robot, the replay backend and the record file.

#[allow(unused_imports)]
use super::*;

pub(super) fn udp_setup(
    c: &dyn Circuit,
    opts: FakeOptions,
    timeout_ms: u64,
) -> (FakeRobot, UdpRobot, spinal_runtime::bind::Binding) {
    let mock = MockRobot::new(1, 5.0);
    let binding = bind(c.inputs(), c.outputs(), mock.describe(), &entries()).unwrap();
    let schema = spinal_runtime::schema_hash(c.inputs(), c.outputs());
    let sensors = binding.inputs.iter().map(|b| b.resource).collect();
    let commands = binding.outputs.iter().map(|b| b.resource).collect();
    let robot = FakeRobot::spawn("127.0.0.1:0", schema, 1, 5.0, sensors, commands, opts).unwrap();
    let hw = UdpRobot::new(
        mock.describe().to_vec(),
        "127.0.0.1:0",
        &robot.addr.to_string(),
        schema,
        std::time::Duration::from_millis(timeout_ms),
    )
    .unwrap();
    (robot, hw, binding)
}

#[test]
pub(super) fn udp_frames_dropped_by_the_robot_are_counted_exactly() {
    let mut c = circuit(HIP);
    let (robot, mut hw, binding) = udp_setup(
        c.as_ref(),
        FakeOptions {
            drop_every: Some(50),
            ..Default::default()
        },
        100,
    );
    // Lockstep with a long timeout: every reply that exists arrives in time.
    let cfg = RunConfig {
        rate_hz: 1000.0,
        max_ticks: Some(501),
        lockstep: true,
        ..Default::default()
    };
    let report = {
        let mut r = Runner::new(c.as_mut(), &mut hw, binding, cfg).unwrap();
        r.run(&|| false, &mut |_, _, _, _| {})
    };
    // Commands 50, 100, ..., 500 were dropped; the replies to the first ten are awaited at
    // ticks 51, 101, ..., 501 and time out.
    // One lost reply at a time: 2 ms old in lockstep, inside `stale 0.005`.
    assert!(report.fault.is_none(), "{report}");
    assert_eq!(hw.stats.timeouts, 10, "{:?}", hw.stats);
    assert_eq!(
        robot
            .stats
            .dropped
            .load(std::sync::atomic::Ordering::Relaxed),
        10
    );
    assert_eq!(hw.stats.received, 501 - 10);
    robot.stop();
}

#[test]
pub(super) fn udp_frames_with_bad_magic_schema_or_length_are_rejected() {
    let c = circuit(HIP);
    let schema = spinal_runtime::schema_hash(c.inputs(), c.outputs());
    let fake = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    fake.set_read_timeout(Some(std::time::Duration::from_secs(2)))
        .unwrap();
    let mock = MockRobot::new(1, 5.0);
    let mut hw = UdpRobot::new(
        mock.describe().to_vec(),
        "127.0.0.1:0",
        &fake.local_addr().unwrap().to_string(),
        schema,
        std::time::Duration::from_millis(500),
    )
    .unwrap();
    hw.configure(&[0], &[2]).unwrap();
    let ctrl = hw.local_addr().unwrap();
    let mut frame = Vec::new();
    let mut send = |schema: u64, seq: u32, values: &[f64], corrupt: fn(&mut Vec<u8>)| {
        udp::encode(&mut frame, schema, seq, 0, values);
        corrupt(&mut frame);
        fake.send_to(&frame, ctrl).unwrap();
    };
    // Queued before the activation poll goes out: the handshake skips the bad ones.
    send(schema, 0, &[0.5], |f| f[0] ^= 0xff); // wrong magic
    send(schema ^ 1, 0, &[0.5], |_| {}); // wrong schema hash
    send(schema, 0, &[0.5, 0.25], |_| {}); // wrong count
    send(schema, 0, &[], |_| {}); // no values at all
    send(schema, 0, &[0.5], |f| f.truncate(f.len() - 3)); // truncated
    send(schema, 0, &[0.125], |_| {}); // good
    hw.activate().unwrap(); // the poll, seq 0
    let mut buf = [0u8; 256];
    let (len, _) = fake.recv_from(&mut buf).unwrap();
    let mut none = [0.0; 1];
    assert_eq!(
        udp::decode(&buf[..len], schema, Some(0), &mut none)
            .unwrap()
            .n,
        0
    );
    let (mut v, mut fresh) = ([0.0], [false]);
    hw.read(0.0, &mut v, &mut fresh).unwrap();
    assert_eq!((v[0], fresh[0]), (0.125, true));
    let s = hw.stats;
    assert_eq!(
        (s.rejected_magic, s.rejected_schema, s.rejected_length),
        (1, 1, 3),
        "{s:?}"
    );
    // An old sequence number is dropped as out of order.
    hw.write(0.001, &[1.0]).unwrap(); // seq 1
    send(schema, 0, &[9.0], |_| {});
    send(schema, 1, &[0.75], |_| {});
    hw.read(0.001, &mut v, &mut fresh).unwrap();
    assert_eq!(v[0], 0.75);
    assert_eq!(hw.stats.out_of_order, 1);
}

#[test]
pub(super) fn a_killed_robot_leads_to_a_safe_stop_not_a_hang() {
    let mut c = circuit(HIP);
    let (robot, hw, binding) = udp_setup(
        c.as_ref(),
        FakeOptions {
            die_after: Some(100),
            ..Default::default()
        },
        20, // ms: late replies under load still count as replies
    );
    let mut hw = hw.with_max_consecutive_timeouts(10);
    let cfg = RunConfig {
        rate_hz: 500.0,
        max_ticks: Some(5_000),
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let report = {
        let mut r = Runner::new(c.as_mut(), &mut hw, binding, cfg).unwrap();
        r.run(&|| false, &mut |_, _, _, _| {})
    };
    assert!(
        t0.elapsed() < std::time::Duration::from_secs(5),
        "the run did not stop by itself"
    );
    match &report.fault {
        // The input declares `stale 0.005`: at 500 Hz the third missing reply trips it first.
        Some(Fault::Stale { port, .. }) => assert_eq!(&**port, "theta"),
        Some(Fault::Hardware { message, .. }) => {
            assert!(message.contains("no reply from the robot"), "{message}")
        }
        other => panic!("expected a safe stop, got {other:?}"),
    }
    assert!(report.ticks > 100 && report.ticks < 130, "{report}");
    robot.stop();
}

#[test]
pub(super) fn spinal_drive_runs_against_the_fake_udp_robot() {
    // The library Matsuoka oscillator on three mock joints behind the UDP protocol.
    let circuit_path = "circuits/neurons/matsuoka.circuit";
    let compiled = crate::support::compile(circuit_path);
    let layout = spinal_compiler::layout::Layout::new(&compiled.checked, &[]);
    let schema = spinal_runtime::schema_hash(&layout.inputs, &layout.outputs);
    // Resources of MockRobot::new(3, _): j{k}/position = 3k, velocity = 3k+1, effort = 3k+2.
    let robot = FakeRobot::spawn(
        "127.0.0.1:0",
        schema,
        3,
        5.0,
        vec![0, 3],
        vec![2, 5, 8],
        FakeOptions::default(),
    )
    .unwrap();
    let dir = crate::support::scratch_dir("udp");
    let manifest = dir.join("udp.toml");
    std::fs::write(
        &manifest,
        format!(
            "backend = \"udp\"\n[udp]\nrobot = \"{}\"\nmock_joints = 3\ntimeout_us = 50000\n\
             [[bind]]\nport = \"feed_e\"\nresource = \"j0/position\"\n\
             [[bind]]\nport = \"feed_f\"\nresource = \"j1/position\"\n\
             [[bind]]\nport = \"y_e\"\nresource = \"j0/effort\"\n\
             [[bind]]\nport = \"y_f\"\nresource = \"j1/effort\"\n\
             [[bind]]\nport = \"torque\"\nresource = \"j2/effort\"\n",
            robot.addr
        ),
    )
    .unwrap();
    let (code, out, err) = crate::support::cli(&[
        "drive",
        circuit_path,
        "--binding",
        manifest.to_str().unwrap(),
        "--rate",
        "200",
        "--duration",
        "0.25",
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    // `--duration` is wall time: 50 periods of 5 ms, fewer ticks if the loop had to skip.
    let number = |key: &str| -> u64 {
        let at = out
            .find(key)
            .unwrap_or_else(|| panic!("no `{key}` in {out}"))
            + key.len();
        let digits: String = out[at..].chars().take_while(char::is_ascii_digit).collect();
        digits.parse().unwrap()
    };
    let ticks = number("ticks        ");
    assert!((40..=50).contains(&ticks), "{out}");
    assert!(out.contains(" s wall clock)"), "{out}");
    // Sent: the activation poll, one command per tick, the final safe frame.
    assert_eq!(number("udp          sent "), ticks + 2, "{out}");
    assert_eq!(number("replies "), ticks, "{out}");
    assert!(
        out.contains("rate ")
            && out.contains("Hz achieved")
            && out.contains("overruns")
            && out.contains("p99"),
        "{out}"
    );
    // The robot's thread may still be processing the last frames: wait for them, bounded.
    let seen = || {
        robot
            .stats
            .commands
            .load(std::sync::atomic::Ordering::Relaxed)
    };
    let until = std::time::Instant::now() + std::time::Duration::from_secs(2);
    while seen() < ticks + 1 && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(seen(), ticks + 1, "one command per tick and the safe stop");
    robot.stop();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
pub(super) fn replay_plays_recorded_sensors_and_records_commands() {
    let dir = crate::support::scratch_dir("replay");
    std::fs::write(dir.join("sensors.csv"), "position\n0.0\n0.1\n0.2\n0.3\n").unwrap();
    let manifest = dir.join("replay.toml");
    std::fs::write(
        &manifest,
        "backend = \"replay\"\n[replay]\nsensors = \"sensors.csv\"\ncommands = [\"motor/effort\"]\n[[bind]]\nport = \"s\"\nresource = \"position\"\n[[bind]]\nport = \"o\"\nresource = \"motor/effort\"\n",
    )
    .unwrap();
    let rec = dir.join("rec.csv");
    let (code, out, err) = crate::support::cli(&[
        "drive",
        "circuits/neurons/hysteresis.circuit",
        "--binding",
        manifest.to_str().unwrap(),
        "--lockstep",
        "--duration",
        "0.006",
        "--record",
        rec.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("replay       4 rows played, 6 commands recorded"),
        "{out}"
    );
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(&rec)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // The last row (0.3) is held; the unit switches on once the input exceeds I*/w_in = 0.107.
    assert_eq!(
        rows.iter().map(|r| r[2]).collect::<Vec<_>>(),
        vec![0.0, 0.1, 0.2, 0.3, 0.3, 0.3]
    );
    assert!(rows[2][3] < 0.0 && rows[3][3] > 0.0, "{rows:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
pub(super) fn the_record_is_complete_up_to_the_fault() {
    let dir = crate::support::scratch_dir("rec");
    let circuit = dir.join("bad.circuit");
    std::fs::write(&circuit, "circuit Bad { state n = 0  n(t+1) = n + 1  input theta = 0 { unit \"rad\" }\n output torque = if n >= 40 then sqrt(-1) else 0.5 { unit \"N*m\", limit -2..2, mode effort, safe 0 } }").unwrap();
    let manifest = dir.join("mock.toml");
    std::fs::write(&manifest, "backend = \"mock\"\n[mock]\njoints = 1\n[[bind]]\nport = \"theta\"\nresource = \"j0/position\"\n[[bind]]\nport = \"torque\"\nresource = \"j0/effort\"\n").unwrap();
    let rec = dir.join("rec.csv");
    let (code, out, _) = crate::support::cli(&[
        "drive",
        circuit.to_str().unwrap(),
        "--binding",
        manifest.to_str().unwrap(),
        "--lockstep",
        "--duration",
        "1",
        "--record",
        rec.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("fault        output `torque` was NaN at tick 39; it was not written; safe state latched"), "{out}");
    let text = std::fs::read_to_string(&rec).unwrap();
    assert!(text.ends_with('\n'));
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 40, "header and ticks 0..=39");
    assert!(
        lines[1..].iter().all(|l| l
            .split(',')
            .all(|v| v.parse::<f64>().is_ok_and(f64::is_finite))),
        "only finite values were recorded as sent"
    );
    // Tick 38 sent 0.5; on the fault tick the safe frame (`safe 0`) went out instead.
    assert!(lines[39].ends_with(",0.5"), "{}", lines[39]);
    assert!(
        lines[40].starts_with("39,") && lines[40].ends_with(",0.0"),
        "{}",
        lines[40]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
pub(super) fn invalid_default_replaces_bad_readings_instead_of_faulting() {
    let src = "circuit Soft {
        input theta = 0.25 { unit \"rad\", range -3..3, stale 0.005, invalid default }
        param k = 1 { unit \"N*m/rad\" }
        output torque = k * theta { unit \"N*m\", limit -4..4, mode effort } }";
    let mut c = circuit(src);
    let mut hw = MockRobot::new(1, 5.0);
    hw.keep_history = true;
    hw.faults.nan_after = Some(10);
    let report = run(c.as_mut(), &mut hw, lockstep(30));
    assert!(report.fault.is_none(), "{report}");
    assert_eq!(report.input_defaults, 20);
    assert!(
        hw.written[10..].iter().all(|w| w[0] == 0.25),
        "the default 0.25 was used: {:?}",
        &hw.written[10..]
    );
}
