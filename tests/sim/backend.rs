//! The MuJoCo backend on a one-joint pendulum written here: resources by name, the lockstep
//! physics, instability as a latched fault, scenes and robot-file errors.

use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::{Options, compile_str};
use spinal_runtime::CommandMode;
use spinal_runtime::bind::{BindEntry, bind};
use spinal_runtime::hal::{Hardware, ResourceKind};
use spinal_runtime::run::{Fault, RunConfig, Runner};
use spinal_sim::{MujocoRobot, SimOptions};

/// A pendulum on a hinge `swing` with a torque motor and a position servo on a second hinge.
const PENDULUM: &str = r#"<mujoco>
  <option timestep="0.001"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="arm" pos="0 0 1">
      <joint name="swing" type="hinge" axis="0 1 0" damping="0.05"/>
      <geom name="rod" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.02" mass="1"/>
      <site name="tip" pos="0 0 -0.5"/>
      <body name="tip_body" pos="0 0 -0.5">
        <joint name="wrist" type="hinge" axis="0 1 0" damping="0.5" armature="0.001"/>
        <geom name="foot" type="sphere" size="0.03" mass="0.1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="swing" joint="swing" ctrllimited="true" ctrlrange="-3 3"/>
    <position name="wrist" joint="wrist" kp="5" ctrlrange="-1 1"/>
    <general name="swing_dc" joint="swing" gainprm="0.5" biastype="affine" biasprm="0 0 -0.2" ctrlrange="-12 12"/>
  </actuator>
  <sensor>
    <touch name="tip_touch" site="tip"/>
    <force name="tip_force" site="tip"/>
    <framequat name="arm_quat" objtype="body" objname="arm"/>
  </sensor>
</mujoco>"#;

fn options(steps: u32) -> SimOptions {
    SimOptions {
        physics_dt: 0.001,
        steps_per_tick: steps,
        torso: "arm".into(),
        feet: vec!["foot".into()],
        perturbation: Default::default(),
        rhythm_joint: None,
        start_key: None,
        physics_thread: true,
    }
}

fn names(hw: &MujocoRobot) -> Vec<(String, ResourceKind)> {
    hw.describe()
        .iter()
        .map(|r| (r.name.clone(), r.kind))
        .collect()
}

#[test]
fn every_joint_actuator_and_sensor_is_a_named_resource() {
    let hw = MujocoRobot::new(PENDULUM, &options(1)).unwrap();
    let got = names(&hw);
    let has = |n: &str, k: ResourceKind| got.iter().any(|(a, b)| a == n && *b == k);
    for j in ["swing", "wrist"] {
        for i in ["position", "velocity", "effort"] {
            assert!(
                has(&format!("{j}/{i}"), ResourceKind::Sensor),
                "{j}/{i} in {got:?}"
            );
        }
    }
    assert!(has(
        "swing/effort",
        ResourceKind::Command(CommandMode::Effort)
    ));
    assert!(has(
        "wrist/position",
        ResourceKind::Command(CommandMode::Position)
    ));
    assert!(has("sensor/tip_touch", ResourceKind::Sensor));
    for a in ["x", "y", "z"] {
        assert!(has(&format!("sensor/tip_force/{a}"), ResourceKind::Sensor));
    }
    for a in ["roll", "pitch", "yaw"] {
        assert!(has(&format!("sensor/arm_quat/{a}"), ResourceKind::Sensor));
    }
    // Every named actuator by its own name too; a DC-motor model (gain on a voltage, back-EMF
    // as a velocity bias) is a command of its own, not a velocity servo.
    assert!(has(
        "actuator/swing",
        ResourceKind::Command(CommandMode::Effort)
    ));
    assert!(has(
        "actuator/wrist",
        ResourceKind::Command(CommandMode::Position)
    ));
    assert!(has(
        "actuator/swing_dc",
        ResourceKind::Command(CommandMode::None)
    ));
    assert!(!has(
        "swing/velocity",
        ResourceKind::Command(CommandMode::Velocity)
    ));
    let swing = hw
        .describe()
        .iter()
        .find(|r| r.name == "swing/effort" && r.kind != ResourceKind::Sensor);
    assert_eq!(
        swing.unwrap().limit,
        Some((-3.0, 3.0)),
        "the actuator's ctrlrange is its limit"
    );
}

const SERVO: &str = "circuit Servo {
    dt = 0.01
    input angle = 0 { unit \"rad\" }
    input wrist_angle = 0 { unit \"rad\" }
    state n = 0
    n(t+1) = n + 1
    output torque = 0 { unit \"N*m\", limit -3..3, mode effort }
    output wrist = 0.5 { unit \"rad\", limit -1..1, mode position }
}";

fn servo(src: &str) -> Box<dyn spinal_runtime::Circuit> {
    let c = compile_str("servo.circuit", src, &Options::default())
        .unwrap_or_else(|f| panic!("{:?}", f.diags));
    instantiate(&c.sources, &c.checked, &[], Backend::Interp).unwrap()
}

fn run(
    hw: &mut MujocoRobot,
    circuit: &mut dyn spinal_runtime::Circuit,
    ticks: u64,
) -> spinal_runtime::run::Report {
    let entries = vec![
        BindEntry::new("angle", "swing/position"),
        BindEntry::new("wrist_angle", "wrist/position"),
        BindEntry::new("torque", "swing/effort"),
        BindEntry::new("wrist", "wrist/position"),
    ];
    let binding = bind(circuit.inputs(), circuit.outputs(), hw.describe(), &entries).unwrap();
    let cfg = RunConfig {
        rate_hz: 100.0,
        max_ticks: Some(ticks),
        lockstep: true,
        ..Default::default()
    };
    run_reading(hw, circuit, binding, cfg).0
}

/// A run and the inputs of its last tick.
fn run_reading(
    hw: &mut MujocoRobot,
    circuit: &mut dyn spinal_runtime::Circuit,
    binding: spinal_runtime::bind::Binding,
    cfg: RunConfig,
) -> (spinal_runtime::run::Report, Vec<f64>) {
    let mut last = Vec::new();
    let mut runner = Runner::new(circuit, hw, binding, cfg).unwrap();
    let report = runner.run(&|| false, &mut |_, _, received, _| {
        last.clear();
        last.extend_from_slice(received);
    });
    (report, last)
}

#[test]
fn a_position_port_reads_the_sensor_and_commands_the_servo_of_the_same_name() {
    let mut hw = MujocoRobot::new(PENDULUM, &options(10)).unwrap();
    let probe = hw.probe();
    let mut c = servo(SERVO);
    let entries = vec![
        BindEntry::new("angle", "swing/position"),
        BindEntry::new("wrist_angle", "wrist/position"),
        BindEntry::new("torque", "swing/effort"),
        BindEntry::new("wrist", "wrist/position"),
    ];
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries).unwrap();
    let cfg = RunConfig {
        rate_hz: 100.0,
        max_ticks: Some(200),
        lockstep: true,
        ..Default::default()
    };
    let (report, inputs) = run_reading(&mut hw, c.as_mut(), binding, cfg);
    assert!(report.fault.is_none(), "{report}");
    // 200 ticks of 10 physics steps of 1 ms: 2 s simulated.
    assert!((probe.get().t - 2.0).abs() < 1e-9, "{}", probe.get().t);
    // The servo pulled the wrist towards 0.5 rad (kp 5 against a small mass: close to it),
    // as the port of the same name reads it.
    assert!((inputs[1] - 0.5).abs() < 0.05, "wrist at {}", inputs[1]);
}

#[test]
fn instability_is_a_fault_that_latches_the_safe_state_not_a_silent_reset() {
    // A stiff spring far too stiff for the 1 ms step: MuJoCo diverges and would reset.
    let unstable = PENDULUM
        .replace(r#"damping="0.05""#, r#"damping="0.05" stiffness="1e12""#)
        .replace(
            r#"<option timestep="0.001"/>"#,
            r#"<option timestep="0.001" integrator="Euler"/>"#,
        );
    let mut hw = MujocoRobot::new(&unstable, &options(10)).unwrap();
    let mut c = servo(&SERVO.replace("output torque = 0", "output torque = 3"));
    // Start the spring displaced.
    let report = run(&mut hw, c.as_mut(), 500);
    let fault = report.fault.expect("an unstable simulation must fault");
    let text = fault.to_string();
    assert!(matches!(fault, Fault::Hardware { .. }), "{text}");
    assert!(text.contains("MuJoCo"), "{text}");
    // MuJoCo's own words, captured instead of printed (and no MUJOCO_LOG.TXT written).
    assert!(text.contains("simulation is unstable"), "{text}");
}

#[test]
fn bad_names_in_the_robot_setup_are_errors_naming_them() {
    let mut o = options(1);
    o.torso = "body".into();
    let e = MujocoRobot::new(PENDULUM, &o).err().unwrap();
    assert!(e.contains("no body `body`"), "{e}");
    let mut o = options(1);
    o.feet = vec!["toe".into()];
    let e = MujocoRobot::new(PENDULUM, &o).err().unwrap();
    assert!(e.contains("no geom `toe`"), "{e}");
    let e = MujocoRobot::new(
        "<mujoco><worldbody><geom type=\"box\"/></worldbody>",
        &options(1),
    )
    .err()
    .unwrap();
    assert!(e.starts_with("MuJoCo:"), "{e}");
}

#[test]
fn a_terrain_is_pasted_into_the_world_body() {
    let robot = "<mujoco><worldbody><body name=\"b\"/></worldbody></mujoco>";
    let terrain = "<mujoco><worldbody><geom name=\"floor\" type=\"plane\" size=\"1 1 1\"/></worldbody></mujoco>";
    let s = spinal_sim::scene::compose(robot, terrain).unwrap();
    let floor = s.find("name=\"floor\"").unwrap();
    let body = s.find("name=\"b\"").unwrap();
    assert!(floor < body, "{s}");
    let e = spinal_sim::scene::compose(robot, "<mujoco/>").unwrap_err();
    assert!(e.contains("no `<worldbody>"), "{e}");
    // Attributes on the tag, a tag inside a comment, and what a terrain may not bring.
    let robot2 = "<mujoco><!-- <worldbody> is below --><worldbody childclass=\"r\"><body name=\"b\"/></worldbody></mujoco>";
    let s = spinal_sim::scene::compose(robot2, terrain).unwrap();
    assert!(
        s.find("childclass").unwrap() < s.find("name=\"floor\"").unwrap(),
        "{s}"
    );
    assert!(
        s.find("name=\"floor\"").unwrap() < s.find("name=\"b\"").unwrap(),
        "{s}"
    );
    let with_asset = "<mujoco><asset><texture name=\"t\" type=\"2d\" builtin=\"checker\" width=\"8\" height=\"8\"/></asset><worldbody><geom type=\"plane\" size=\"1 1 1\"/></worldbody></mujoco>";
    // A terrain's `<asset>` (a procedural heightfield) goes in before the robot's world body;
    // anything else outside its world body (defaults) is refused.
    let s = spinal_sim::scene::compose(robot, with_asset).unwrap();
    assert!(
        s.find("<texture").unwrap() < s.find("<worldbody").unwrap(),
        "{s}"
    );
    let with_default = "<mujoco><default><geom rgba=\"1 0 0 1\"/></default><worldbody><geom type=\"plane\" size=\"1 1 1\"/></worldbody></mujoco>";
    let e = spinal_sim::scene::compose(robot, with_default).unwrap_err();
    assert!(e.contains("outside its `<worldbody>`"), "{e}");
    let e = spinal_sim::scene::compose(robot, "<mujoco><worldbody><geom/></mujoco>").unwrap_err();
    assert!(e.contains("not closed"), "{e}");
}

#[test]
fn the_actuators_ctrlrange_is_the_limit_a_port_must_fit_in() {
    let hw = MujocoRobot::new(PENDULUM, &options(1)).unwrap();
    let c = servo(&SERVO.replace("limit -3..3", "limit -10..10"));
    let entries = vec![
        BindEntry::new("angle", "swing/position"),
        BindEntry::new("wrist_angle", "wrist/position"),
        BindEntry::new("torque", "swing/effort"),
        BindEntry::new("wrist", "wrist/position"),
    ];
    let errors = bind(c.inputs(), c.outputs(), hw.describe(), &entries).unwrap_err();
    assert!(
        errors
            .iter()
            .any(|e| e.contains("output `torque`: its limit -10..10")
                && e.contains("wider than `swing/effort`'s limit -3..3")),
        "{errors:?}"
    );
}

#[test]
fn a_fixed_command_is_held_for_the_run_and_cannot_also_be_bound() {
    let mut hw = MujocoRobot::new(PENDULUM, &options(10)).unwrap();
    let e = hw.fix("swing/position", 1.0).unwrap_err();
    assert!(
        e.contains("no such command") && e.contains("actuator/swing_dc"),
        "{e}"
    );
    let e = hw.fix("actuator/swing_dc", 20.0).unwrap_err();
    assert!(e.contains("outside its limit"), "{e}");
    // 6 V into the DC-motor model swings the arm; the circuit's torque stays 0.
    hw.fix("actuator/swing_dc", 6.0).unwrap();
    let probe = hw.probe();
    let mut c = servo(SERVO);
    let report = run(&mut hw, c.as_mut(), 50);
    assert!(report.fault.is_none(), "{report}");
    assert!(
        probe.get().rpy[1].abs() > 0.1,
        "the arm did not move: {:?}",
        probe.get().rpy
    );
    let mut hw = MujocoRobot::new(PENDULUM, &options(10)).unwrap();
    hw.fix("swing/effort", 1.0).unwrap();
    let swing = hw
        .describe()
        .iter()
        .position(|r| r.name == "swing/effort" && r.kind != ResourceKind::Sensor)
        .unwrap();
    let e = hw.configure(&[], &[swing]).unwrap_err();
    assert!(e.0.contains("is held by a fixed command"), "{}", e.0);
}

#[test]
fn one_actuator_under_both_its_names_is_refused() {
    let mut hw = MujocoRobot::new(PENDULUM, &options(1)).unwrap();
    let find = |hw: &MujocoRobot, n: &str| {
        hw.describe()
            .iter()
            .position(|r| r.name == n && r.kind != ResourceKind::Sensor)
            .unwrap()
    };
    let (a, b) = (find(&hw, "swing/effort"), find(&hw, "actuator/swing"));
    let e = hw.configure(&[], &[a, b]).unwrap_err();
    assert!(
        e.0.contains("`actuator/swing` and `swing/effort` are the same actuator"),
        "{}",
        e.0
    );
}

#[test]
fn the_torso_cannot_be_the_world() {
    let mut o = options(1);
    o.torso = "world".into();
    let e = MujocoRobot::new(PENDULUM, &o).err().unwrap();
    assert!(e.contains("must be a body of the robot"), "{e}");
}
