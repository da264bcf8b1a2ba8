//! The gait numbers of the report from synthetic bodies with a known answer.

use spinal_sim::BodySample;
use spinal_sim::gait::GaitRecorder;

/// A walk sampled every `dt`: foot `k` is down while `(t / period - phase[k]) mod 1 < duty`,
/// the torso moves at `speed`; `bounce` adds a 10 ms lift in every stance (chatter).
fn walk(
    period: f64,
    phase: &[f64],
    duty: f64,
    speed: f64,
    seconds: f64,
    bounce: bool,
) -> GaitRecorder {
    let dt = 0.001;
    let feet: Vec<String> = (0..phase.len()).map(|k| format!("f{k}")).collect();
    let mut g = GaitRecorder::new(&feet, 0.05, 0.02);
    let n = (seconds / dt).round() as usize;
    for i in 0..=n {
        let t = i as f64 * dt;
        let contact = phase
            .iter()
            .map(|&p| {
                let c = (t / period - p).rem_euclid(1.0);
                let down = c < duty;
                let chatter = bounce && (c - duty / 2.0).abs() * period < 0.005;
                down && !chatter
            })
            .collect();
        g.push(&BodySample {
            t,
            pos: [speed * t, 0.0, 0.2],
            rpy: [0.0, 0.01 * (t * 7.0).sin(), 0.0],
            contact,
            torso_contact: false,
            feet: Vec::new(),
            rhythm: None,
            qpos: Vec::new(),
            qvel: Vec::new(),
            vel: [0.0; 3],
        });
    }
    g
}

#[test]
fn a_trot_gives_its_period_phases_duty_and_swing_order() {
    let r = walk(0.8, &[0.0, 0.5, 0.5, 0.0], 0.6, 0.5, 20.0, false).finish();
    assert!((r.period_s.unwrap() - 0.8).abs() < 1e-9, "{r:?}");
    let ph: Vec<f64> = r.phase.iter().map(|(_, p)| *p).collect();
    for (got, want) in ph.iter().zip([0.0, 0.5, 0.5, 0.0]) {
        let d = (got - want).rem_euclid(1.0);
        assert!(d.min(1.0 - d) < 0.01, "phases {ph:?}");
    }
    for (_, d) in &r.duty {
        assert!((d - 0.6).abs() < 0.01, "{:?}", r.duty);
    }
    assert!(
        (r.distance_m - 10.0).abs() < 1e-9 && (r.mean_speed_mps - 0.5).abs() < 1e-9,
        "{r:?}"
    );
    assert!(!r.fell);
    // Lift-offs between two of f0's: f0 and f3 together, then f1 and f2 half a cycle later.
    assert_eq!(r.swing_order.len(), 4, "{:?}", r.swing_order);
    assert!(
        r.swing_order[..2].contains(&"f0".to_string())
            && r.swing_order[..2].contains(&"f3".to_string())
    );
}

#[test]
fn a_short_bounce_in_stance_is_not_a_step() {
    let clean = walk(0.8, &[0.0, 0.5], 0.6, 0.3, 10.0, false).finish();
    let bouncy = walk(0.8, &[0.0, 0.5], 0.6, 0.3, 10.0, true).finish();
    assert_eq!(clean.period_s, bouncy.period_s);
    assert_eq!(clean.swing_order, bouncy.swing_order);
}

fn sample(t: f64, x: f64, z: f64, pitch: f64, feet_down: bool, torso: bool) -> BodySample {
    BodySample {
        t,
        pos: [x, 0.0, z],
        rpy: [0.0, pitch, 0.0],
        contact: vec![feet_down],
        torso_contact: torso,
        feet: Vec::new(),
        rhythm: None,
        qpos: Vec::new(),
        qvel: Vec::new(),
        vel: [0.0; 3],
    }
}

/// A fall is the robot going down: the torso below the fall height (with the distance it had
/// then) or tilted past the robot file's limit. A torso or belly touching something is counted
/// apart (`body_contact_s`), not as a fall.
#[test]
fn a_low_or_tilted_torso_is_a_fall_and_a_touching_belly_is_counted_apart() {
    let feet = vec!["f".to_string()];
    let mut g = GaitRecorder::new(&feet, 0.1, 0.02);
    for (i, z) in [0.3, 0.2, 0.09, 0.3].iter().enumerate() {
        g.push(&sample(
            i as f64 * 0.01,
            0.5 * i as f64,
            *z,
            0.0,
            true,
            false,
        ));
    }
    let r = g.finish();
    assert!(r.fell && r.fell_at_s == Some(0.02), "{r:?}");
    assert_eq!(r.distance_at_fall_m, Some(1.0));
    let mut g = GaitRecorder::new(&feet, 0.0, 0.02).fall_tilt(Some(1.0));
    g.push(&sample(0.0, 0.0, 0.3, 0.0, true, false));
    g.push(&sample(0.5, 0.0, 0.3, 0.2, true, true));
    g.push(&sample(1.0, 0.0, 0.3, 0.3, true, true));
    let r = g.finish();
    assert!(!r.fell, "a belly on a book is not a fall: {r:?}");
    assert_eq!(r.body_contact_s, 1.0);
    g.push(&sample(1.5, 0.0, 0.3, -1.2, true, false));
    assert_eq!(g.finish().fell_at_s, Some(1.5), "tilted past 1 rad");
}

/// `flight_share` counts ticks with no foot down; a planar robot reports no roll or yaw.
#[test]
fn flight_share_and_planar_attitude() {
    let feet = vec!["f".to_string()];
    let mut g = GaitRecorder::new(&feet, 0.0, 0.02).planar(true);
    for i in 0..10 {
        g.push(&sample(i as f64 * 0.01, 0.0, 0.3, 0.0, i % 5 != 1, false));
    }
    let r = g.finish();
    // Ticks 1..9 (the first sample starts the run): ticks 1 and 6 airborne.
    assert!(
        (r.flight_share - 2.0 / 9.0).abs() < 1e-12,
        "{}",
        r.flight_share
    );
    assert_eq!(
        (r.max_abs_roll_rad, r.roll_std_rad, r.yaw_change_rad),
        (None, None, None)
    );
    let r = GaitRecorder::new(&feet, 0.0, 0.02).finish();
    assert!(r.max_abs_roll_rad.is_some());
}

#[test]
fn a_standing_robot_has_no_cycle() {
    let r = walk(0.8, &[0.0, 0.5], 1.1, 0.0, 5.0, false).finish();
    assert_eq!(r.period_s, None);
    assert!(r.swing_order.is_empty() && r.phase.is_empty());
}

/// The stepping period from a joint's oscillation: a sine of period 0.8 s (with noise well
/// inside the hysteresis) gives 0.8 s.
#[test]
fn the_joint_period_is_the_oscillations() {
    let feet = vec!["f".to_string()];
    let mut g = GaitRecorder::new(&feet, 0.0, 0.02);
    for k in 0..10_000 {
        let t = k as f64 * 0.001;
        let noise = 0.02 * ((k * 7919) % 13) as f64 / 13.0;
        let mut s = sample(t, 0.0, 0.3, 0.0, true, false);
        s.rhythm = Some((std::f64::consts::TAU * t / 0.8).sin() + noise);
        g.push(&s);
    }
    let p = g.finish().joint_period_s.unwrap();
    assert!((p - 0.8).abs() < 0.003, "{p}");
}
