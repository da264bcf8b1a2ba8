//! The runner's safety rules and the binding, against the mock robot (in memory, no wall clock
//! unless a test is about timing). Every loop here is bounded by `max_ticks`.

use spinal_compiler::driver::{Options, compile_str};
use spinal_compiler::instance::{Backend, instantiate};
use spinal_runtime::Circuit;
use spinal_runtime::bind::{BindEntry, bind};
use spinal_runtime::hal::Hardware;
use spinal_runtime::mock::MockRobot;
use spinal_runtime::run::{Fault, RunConfig, Runner};

fn circuit(src: &str) -> Box<dyn Circuit> {
    let c = compile_str("drive.circuit", src, &Options::default())
        .unwrap_or_else(|f| panic!("{:?}", f.diags));
    instantiate(
        &c.sources,
        &c.checked,
        &[],
        Backend::Jit(Default::default()),
    )
    .unwrap()
}

const HIP: &str = "circuit Hip {
    input theta = 0 { unit \"rad\", range -3..3, stale 0.005 }
    state x = 0.5
    x(t+1) = 0.9 * x + 0.1 * theta
    output torque = 2 * x - theta { unit \"N*m\", limit -4..4, mode effort, safe limp, slew 1000 }
}";

fn entries() -> Vec<BindEntry> {
    vec![
        BindEntry::new("theta", "j0/position"),
        BindEntry::new("torque", "j0/effort"),
    ]
}

fn lockstep(ticks: u64) -> RunConfig {
    RunConfig {
        rate_hz: 1000.0,
        max_ticks: Some(ticks),
        lockstep: true,
        ..Default::default()
    }
}

fn run(c: &mut dyn Circuit, hw: &mut MockRobot, cfg: RunConfig) -> spinal_runtime::run::Report {
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries()).expect("binding");
    let mut r = Runner::new(c, hw, binding, cfg).expect("runner");
    r.run(&|| false, &mut |_, _, _, _| {})
}

#[test]
fn a_clean_run_commands_the_joint() {
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    hw.keep_history = true;
    let report = run(c.as_mut(), &mut hw, lockstep(500));
    assert!(report.fault.is_none(), "{report}");
    assert_eq!(report.ticks, 500);
    assert_eq!(hw.written.len(), 500);
    assert!(
        hw.written
            .iter()
            .all(|w| w[0].is_finite() && w[0].abs() <= 4.0)
    );
    assert!(hw.joints[0].q != 0.0, "the joint moved");
}

#[test]
fn nan_from_the_circuit_reaches_no_motor() {
    // The circuit's output becomes NaN at tick 3 (log of a negative number).
    let src = "circuit Bad { state n = 0  n(t+1) = n + 1  input theta = 0
                 output torque = if n >= 3 then log(-1) else 1 { limit -4..4, mode effort, safe 0.25 } }";
    let mut c = circuit(src);
    let mut hw = MockRobot::new(1, 5.0);
    hw.keep_history = true;
    let report = run(c.as_mut(), &mut hw, lockstep(100));
    let fault = report.fault.expect("fault");
    assert!(
        matches!(fault, Fault::NonFiniteOutput { ref port, tick: 2, value } if port == "torque" && value.is_nan()),
        "{fault:?}"
    );
    assert!(
        fault
            .to_string()
            .starts_with("output `torque` was NaN at tick 2"),
        "{fault}"
    );
    assert!(
        hw.written.iter().flatten().all(|v| v.is_finite()),
        "a NaN was written: {:?}",
        hw.written
    );
    assert_eq!(hw.written.len(), 2, "ticks 0 and 1 only");
    assert_eq!(
        hw.safe_stops.last().unwrap(),
        &vec![0.25],
        "the safe value went out"
    );
}

#[test]
fn a_stale_sensor_trips_after_its_limit() {
    // stale 0.005 s at 1 kHz: the sixth tick without a fresh sample trips.
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    hw.faults.stale_after = Some(10);
    let report = run(c.as_mut(), &mut hw, lockstep(1000));
    match report.fault {
        Some(Fault::Stale { port, tick, age_s }) => {
            assert_eq!(port, "theta");
            assert_eq!(tick, 15, "last fresh read at tick 9, limit 5 ms");
            assert!(age_s > 0.005 && age_s < 0.0061, "{age_s}");
        }
        other => panic!("expected a stale fault, got {other:?}"),
    }
    // Limp on an effort port: zero torque.
    assert_eq!(hw.safe_stops.last().unwrap(), &vec![0.0]);
}

#[test]
fn non_finite_and_implausible_inputs_fault() {
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    hw.faults.nan_after = Some(4);
    let report = run(c.as_mut(), &mut hw, lockstep(100));
    assert!(
        matches!(report.fault, Some(Fault::NonFiniteInput { ref port, tick: 4, .. }) if port == "theta"),
        "{:?}",
        report.fault
    );
    // A position far outside `range -3..3` (the joint pushed to 10 rad).
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    hw.joints[0].q = 10.0;
    let report = run(c.as_mut(), &mut hw, lockstep(100));
    assert!(
        matches!(report.fault, Some(Fault::Implausible { ref port, tick: 0, .. }) if port == "theta"),
        "{:?}",
        report.fault
    );
}

#[test]
fn commands_are_clamped_and_slew_limited() {
    let src = "circuit Big { input theta = 0  output torque = 100 { limit -4..4, mode effort, slew 500 } }";
    let mut c = circuit(src);
    let mut hw = MockRobot::new(1, 5.0);
    hw.keep_history = true;
    let report = run(c.as_mut(), &mut hw, lockstep(20));
    assert!(report.fault.is_none());
    let w: Vec<f64> = hw.written.iter().map(|x| x[0]).collect();
    // 500 /s at 1 kHz: 0.5 per tick up to the limit 4.
    assert_eq!(&w[..3], &[0.5, 1.0, 1.5]);
    assert_eq!(w[19], 4.0);
}

#[test]
fn the_safe_state_latches_until_rearmed() {
    let src = "circuit Bad { state n = 0  n(t+1) = n + 1  input theta = 0
                 output torque = if n == 3 then log(-1) else 1 { limit -4..4, mode effort, safe hold } }";
    let mut c = circuit(src);
    let mut hw = MockRobot::new(1, 5.0);
    hw.keep_history = true;
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries()).unwrap();
    let mut r = Runner::new(c.as_mut(), &mut hw, binding, lockstep(100)).unwrap();
    // After tick k the counter is k + 1: the output is NaN at tick 2.
    for k in 0..2 {
        r.tick(k as f64 * 0.001).unwrap();
    }
    assert!(r.tick(0.002).is_err());
    // Latched: later ticks do not step the circuit or write commands, only the safe value.
    assert!(r.tick(0.003).is_err());
    assert!(r.fault().is_some());
    r.rearm();
    assert!(
        r.tick(0.004).is_ok(),
        "re-armed: the circuit runs again (n is now 4)"
    );
    drop(r);
    assert_eq!(hw.written.len(), 3, "2 before the fault, 1 after re-arming");
    assert!(hw.safe_stops.len() >= 2);
    assert!(
        hw.safe_stops.iter().all(|s| s == &vec![1.0]),
        "hold = the last good command"
    );
    assert!(!hw.active, "deactivated when the runner is dropped");
}

#[test]
fn overruns_are_counted_and_the_consecutive_limit_trips() {
    // 1 kHz with a 3 ms read: every tick overruns; the fifth in a row trips.
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    hw.faults.read_delay = Some(std::time::Duration::from_millis(3));
    let cfg = RunConfig {
        rate_hz: 1000.0,
        max_ticks: Some(50),
        max_consecutive_overruns: 5,
        ..Default::default()
    };
    let report = run(c.as_mut(), &mut hw, cfg);
    assert_eq!(report.overruns, 5, "{report}");
    assert_eq!(report.ticks, 5);
    assert!(
        matches!(report.fault, Some(Fault::Overruns { consecutive: 5, .. })),
        "{:?}",
        report.fault
    );
    // A loop that keeps up has no overruns at a modest rate.
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    let cfg = RunConfig {
        rate_hz: 200.0,
        max_ticks: Some(40),
        ..Default::default()
    };
    let report = run(c.as_mut(), &mut hw, cfg);
    assert!(report.fault.is_none(), "{report}");
    assert!(
        report.achieved_hz > 100.0 && report.achieved_hz < 210.0,
        "{report}"
    );
}

#[test]
fn binding_errors_are_all_reported_with_valid_names() {
    let c = circuit(HIP);
    let hw = MockRobot::new(2, 3.0);
    let bad = vec![
        BindEntry::new("theta", "j0/postion"),
        BindEntry::new("torque", "j1/velocity"),
        BindEntry::new("torqe", "j0/effort"),
    ];
    let errs = bind(c.inputs(), c.outputs(), hw.describe(), &bad).unwrap_err();
    let text = errs.join("\n");
    assert!(
        text.contains("unknown resource `j0/postion`; did you mean `j0/position`?"),
        "{text}"
    );
    assert!(
        text.contains("valid: j0/effort, j0/position, j0/velocity, j1/effort"),
        "{text}"
    );
    assert!(
        text.contains("output `torque` is bound to `j1/velocity`, which is a sensor"),
        "{text}"
    );
    assert!(
        text.contains("unknown port `torqe`; did you mean `torque`?"),
        "{text}"
    );
    assert!(text.contains("port `theta` is not bound"), "{text}");
    // Twice, a limit wider than the actuator's (±4 on a ±3 motor), a unit mismatch.
    let twice = vec![
        BindEntry::new("theta", "j0/position"),
        BindEntry::new("theta", "j1/position"),
        BindEntry::new("torque", "j0/effort"),
    ];
    let text = bind(c.inputs(), c.outputs(), hw.describe(), &twice)
        .unwrap_err()
        .join("\n");
    assert!(text.contains("input `theta` is bound twice"), "{text}");
    assert!(
        text.contains("its limit -4..4 maps to -4..4, wider than `j0/effort`'s limit -3..3"),
        "{text}"
    );
    let units = vec![
        BindEntry::new("theta", "j0/velocity"),
        BindEntry::new("torque", "j1/effort"),
    ];
    let hw5 = MockRobot::new(2, 5.0);
    let text = bind(c.inputs(), c.outputs(), hw5.describe(), &units)
        .unwrap_err()
        .join("\n");
    assert!(
        text.contains("port `theta` is in rad but `j0/velocity` is in rad/s"),
        "{text}"
    );
}

#[test]
fn spinal_drive_runs_a_library_oscillator_on_the_mock() {
    let dir = std::env::temp_dir().join(format!("spinal-drive-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let binding = dir.join("mock.toml");
    std::fs::write(
        &binding,
        "backend = \"mock\"\n[mock]\njoints = 1\n[[bind]]\nport = \"feed_e\"\nresource = \"j0/position\"\n[[bind]]\nport = \"feed_f\"\nresource = \"j0/velocity\"\nscale = 0.0\n[[bind]]\nport = \"y_e\"\nresource = \"j0/effort\"\nscale = 0.1\n[[bind]]\nport = \"y_f\"\nresource = \"j0/effort\"\n[[bind]]\nport = \"torque\"\nresource = \"j0/effort\"\n",
    )
    .unwrap();
    let rec = dir.join("rec.csv");
    let (code, out, err) = crate::support::cli(&[
        "drive",
        "circuits/neurons/matsuoka.circuit",
        "--binding",
        binding.to_str().unwrap(),
        "--duration",
        "0.2",
        "--lockstep",
        "--record",
        rec.to_str().unwrap(),
    ]);
    // Three outputs on one effort resource is allowed by the binding only if each is bound once;
    // here they are, so the run goes ahead.
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("ticks        200") && out.contains("fault        none"),
        "{out}"
    );
    let lines = std::fs::read_to_string(&rec).unwrap();
    assert_eq!(lines.lines().count(), 201);
    assert!(lines.starts_with("tick,t,feed_e,feed_f,y_e,y_f,torque\n"));
    // A manifest with a typo: reported before anything runs.
    std::fs::write(
        &binding,
        "backend = \"mock\"\n[[bind]]\nport = \"feed_e\"\nresource = \"j9/position\"\n",
    )
    .unwrap();
    let (code, _, err) = crate::support::cli(&[
        "drive",
        "circuits/neurons/matsuoka.circuit",
        "--binding",
        binding.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("nothing was started") && err.contains("unknown resource `j9/position`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

// ------------------------------------------------------------------ UDP

use spinal_runtime::udp::{self, FakeOptions, FakeRobot, UdpRobot};

fn udp_setup(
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
fn udp_frames_dropped_by_the_robot_are_counted_exactly() {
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
    assert!(
        report.fault.is_none() || matches!(report.fault, Some(Fault::Stale { .. })),
        "{report}"
    );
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
fn udp_frames_with_bad_magic_schema_or_length_are_rejected() {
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
    hw.activate().unwrap(); // the poll, seq 0
    let mut buf = [0u8; 256];
    let (_, ctrl) = fake.recv_from(&mut buf).unwrap();
    let mut frame = Vec::new();
    let mut send = |schema: u64, seq: u32, values: &[f64], corrupt: fn(&mut Vec<u8>)| {
        udp::encode(&mut frame, schema, seq, 0, values);
        corrupt(&mut frame);
        fake.send_to(&frame, ctrl).unwrap();
    };
    send(schema, 0, &[0.5], |f| f[0] ^= 0xff); // wrong magic
    send(schema ^ 1, 0, &[0.5], |_| {}); // wrong schema hash
    send(schema, 0, &[0.5, 0.25], |_| {}); // wrong count
    send(schema, 0, &[0.5], |f| f.truncate(f.len() - 3)); // truncated
    send(schema, 0, &[0.125], |_| {}); // good
    let (mut v, mut fresh) = ([0.0], [false]);
    hw.read(0.0, &mut v, &mut fresh).unwrap();
    assert_eq!((v[0], fresh[0]), (0.125, true));
    let s = hw.stats;
    assert_eq!(
        (s.rejected_magic, s.rejected_schema, s.rejected_length),
        (1, 1, 2),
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
fn a_killed_robot_leads_to_a_safe_stop_not_a_hang() {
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
        Some(Fault::Stale { port, .. }) => assert_eq!(port, "theta"),
        Some(Fault::Hardware { message, .. }) => {
            assert!(message.contains("no reply from the robot"), "{message}")
        }
        other => panic!("expected a safe stop, got {other:?}"),
    }
    assert!(report.ticks > 100 && report.ticks < 130, "{report}");
    robot.stop();
}

#[test]
fn spinal_drive_runs_against_the_fake_udp_robot() {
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
    let dir = std::env::temp_dir().join(format!("spinal-udp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    assert!(out.contains("ticks        50"), "{out}");
    assert!(
        out.contains("udp          sent 52, replies 50, timeouts 0"),
        "{out}"
    );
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
    while seen() < 51 && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(seen(), 51, "50 ticks and the safe stop");
    robot.stop();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_plays_recorded_sensors_and_records_commands() {
    let dir = std::env::temp_dir().join(format!("spinal-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
fn the_record_is_complete_up_to_the_fault() {
    let dir = std::env::temp_dir().join(format!("spinal-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn invalid_default_replaces_bad_readings_instead_of_faulting() {
    let src = "circuit Soft {
        input theta = 0.25 { unit \"rad\", range -3..3, stale 0.005, invalid default }
        output torque = theta { unit \"N*m\", limit -4..4, mode effort } }";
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
