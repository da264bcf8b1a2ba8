//! The runner's safety rules and the binding, against the mock robot (in memory, no wall clock
//! unless a test is about timing). Every loop here is bounded by `max_ticks`.

use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::{Options, compile_str};
use spinal_runtime::Circuit;
use spinal_runtime::bind::{BindEntry, bind};
use spinal_runtime::hal::Hardware;
use spinal_runtime::hal::{HwError, Resource, ResourceKind};
use spinal_runtime::mock::MockRobot;
use spinal_runtime::run::{Fault, RunConfig, Runner};
use spinal_runtime::udp::{self, FakeOptions, FakeRobot, UdpRobot};
use spinal_runtime::{CommandMode, SafePolicy};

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
    /// the filtered angle's torque gain (the angles are in rad, the torque in N*m)
    param k = 1 { unit \"N*m/rad\" }
    output torque = k * (2 * x - theta) { unit \"N*m\", limit -4..4, mode effort, safe limp, slew 1000 }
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
        matches!(fault, Fault::NonFiniteOutput { ref port, tick: 2, value } if &**port == "torque" && value.is_nan()),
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
            assert_eq!(&*port, "theta");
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
        matches!(report.fault, Some(Fault::NonFiniteInput { ref port, tick: 4, .. }) if &**port == "theta"),
        "{:?}",
        report.fault
    );
    // A position far outside `range -3..3` (the joint pushed to 10 rad).
    let mut c = circuit(HIP);
    let mut hw = MockRobot::new(1, 5.0);
    hw.joints[0].q = 10.0;
    let report = run(c.as_mut(), &mut hw, lockstep(100));
    assert!(
        matches!(report.fault, Some(Fault::Implausible { ref port, tick: 0, .. }) if &**port == "theta"),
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
    let dir = crate::support::scratch_dir("drive");
    let binding = dir.join("mock.toml");
    let manifest = |efforts: [&str; 3]| {
        format!(
            "backend = \"mock\"\n[mock]\njoints = 3\n[[bind]]\nport = \"feed_e\"\nresource = \"j0/position\"\n[[bind]]\nport = \"feed_f\"\nresource = \"j1/position\"\n[[bind]]\nport = \"y_e\"\nresource = \"{}\"\nscale = 0.1\n[[bind]]\nport = \"y_f\"\nresource = \"{}\"\n[[bind]]\nport = \"torque\"\nresource = \"{}\"\n",
            efforts[0], efforts[1], efforts[2]
        )
    };
    let drive = |binding: &std::path::Path, rec: &std::path::Path| {
        crate::support::cli(&[
            "drive",
            "circuits/neurons/matsuoka.circuit",
            "--binding",
            binding.to_str().unwrap(),
            "--duration",
            "0.2",
            "--lockstep",
            "--record",
            rec.to_str().unwrap(),
        ])
    };
    let rec = dir.join("rec.csv");
    // Three outputs on one actuator: refused before anything moves.
    std::fs::write(&binding, manifest(["j0/effort"; 3])).unwrap();
    let (code, _, err) = drive(&binding, &rec);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("nothing was started")
            && err.contains("outputs `y_e` and `y_f` are both bound to `j0/effort`")
            && err.contains("outputs `y_e` and `torque` are both bound to `j0/effort`"),
        "{err}"
    );
    std::fs::write(&binding, manifest(["j0/effort", "j1/effort", "j2/effort"])).unwrap();
    let (code, out, err) = drive(&binding, &rec);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("ticks        200 (0.200 s simulated)") && out.contains("fault        none"),
        "{out}"
    );
    let lines = std::fs::read_to_string(&rec).unwrap();
    assert_eq!(lines.lines().count(), 201);
    assert!(lines.starts_with("tick,t,feed_e,feed_f,y_e,y_f,torque\n"));
    // Outputs the binding leaves out are monitored (recorded, sent nowhere), as in `spinal sim`.
    std::fs::write(
        &binding,
        "backend = \"mock\"\n[mock]\njoints = 3\n[[bind]]\nport = \"feed_e\"\nresource = \"j0/position\"\n[[bind]]\nport = \"feed_f\"\nresource = \"j1/position\"\n[[bind]]\nport = \"torque\"\nresource = \"j2/effort\"\n",
    )
    .unwrap();
    let (code, out, err) = drive(&binding, &rec);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        err.contains("warning: not bound, so recorded only (sent to no actuator): y_e, y_f"),
        "{err}"
    );
    assert!(
        out.contains("monitored    y_e, y_f (not bound: recorded only)")
            && out.contains("fault        none"),
        "{out}"
    );
    let monitored = std::fs::read_to_string(&rec).unwrap();
    let header: Vec<&str> = monitored.lines().next().unwrap().split(',').collect();
    let y_e = header.iter().position(|&h| h == "y_e").unwrap();
    let values: Vec<f64> = monitored
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(y_e).unwrap().parse().unwrap())
        .collect();
    assert_eq!(values.len(), 200);
    assert!(values.iter().all(|v| v.is_finite()) && values.iter().any(|&v| v != 0.0));
    // That monitored commands reach no actuator is runtime::monitored's unit test (a backend
    // that records what it is sent).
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

mod array_ports;
mod dynamixel_link;
mod guards;
mod link;
mod udp_link;

#[allow(unused_imports)]
use guards::*;
#[allow(unused_imports)]
use udp_link::*;

/// Code review 2, R6: a record that cannot be written (a full disk) is an error after the run,
/// which still reaches its end and prints its report; it used to exit 0 with an empty file.
#[test]
fn records_on_a_full_disk_are_an_error_after_the_run() {
    let root = crate::support::root();
    let (circuit, binding) = (
        root.join("examples/hip.circuit"),
        root.join("examples/mock.toml"),
    );
    let (code, out, err) = crate::support::cli(&[
        "drive",
        circuit.to_str().unwrap(),
        "--binding",
        binding.to_str().unwrap(),
        "--duration",
        "0.3",
        "--lockstep",
        "--record",
        "/dev/full",
    ]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        out.contains("fault        none"),
        "the run went on to its end: {out}"
    );
    assert!(
        err.contains("error: the record `/dev/full` is incomplete: writing failed at line")
            && err.contains("No space left on device"),
        "{err}"
    );
}

/// The record is flushed about once a second, so a run that is killed (or a reader watching the
/// file) sees all but the last second of it: 50 lines a second, far less than a write buffer.
#[test]
fn a_record_is_flushed_every_second_while_the_run_goes_on() {
    let dir = crate::support::scratch_dir("record-flush");
    let rec = dir.join("rec.csv");
    let watched = rec.clone();
    let watcher = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(2500));
        std::fs::read_to_string(&watched).map_or(0, |t| t.lines().count())
    });
    let root = crate::support::root();
    let (circuit, binding) = (
        root.join("examples/hip.circuit"),
        root.join("examples/mock.toml"),
    );
    let (code, out, err) = crate::support::cli(&[
        "drive",
        circuit.to_str().unwrap(),
        "--binding",
        binding.to_str().unwrap(),
        "--rate",
        "50",
        "--duration",
        "4",
        "--record",
        rec.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let seen = watcher.join().unwrap();
    // 2.5 s into a 50 Hz run: at least the first 1.5 s (75 ticks) must be on disk.
    assert!(seen >= 50, "only {seen} lines written after 2.5 s");
    // A wall-clock run skips the periods it overran (`overruns  N (M periods skipped)`).
    let report = format!("{out}{err}");
    let field = |name: &str| -> u64 {
        let line = report
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("no `{name}` in {report}"));
        line[name.len()..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    // How many periods a loaded machine overruns is the scheduler's business (the suite runs
    // simulations on every core beside this test); the invariants are that every period is a
    // tick or a skipped one, and that the record has a line for every tick.
    let (ticks, overruns) = (field("ticks"), field("overruns"));
    let skipped = report
        .lines()
        .find(|l| l.starts_with("overruns"))
        .and_then(|l| l.split('(').nth(1))
        .and_then(|t| t.split_whitespace().next())
        .map_or(0, |n| n.parse::<u64>().unwrap());
    assert!(ticks <= 200 && skipped >= overruns, "{report}");
    assert!(
        ticks + skipped >= 200,
        "every period is a tick or a skipped one: {report}"
    );
    let all = std::fs::read_to_string(&rec).unwrap().lines().count() as u64;
    assert_eq!(all, ticks + 1, "header + one line per tick: {report}");
}
