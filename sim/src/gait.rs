//! The gait numbers of a run report, from the body sampled after every tick.
//!
//! Foot contact is debounced: a foot's state changes only once the raw contact has held its new
//! value for a debounce time ([`DEBOUNCE_S`] unless the robot file sets `contact_debounce_s`), and the event is dated at the start of that stretch, so a bouncing
//! foot does not count as a step. A cycle is the time between two lift-offs of the first foot
//! in the robot file (the reference foot).

use crate::body::BodySample;

/// Contact changes shorter than this are chatter (s), unless the robot file says otherwise.
pub const DEBOUNCE_S: f64 = 0.02;

/// What a run did, in the units of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitReport {
    /// Forward (x) displacement of the torso (m).
    pub distance_m: f64,
    /// Sideways (y) displacement of the torso (m).
    pub lateral_m: f64,
    pub mean_speed_mps: f64,
    pub min_torso_height_m: f64,
    pub max_abs_pitch_rad: f64,
    /// Roll and yaw: `None` for a planar robot (it has neither; a flipped planar torso would
    /// otherwise read ±π).
    pub max_abs_roll_rad: Option<f64>,
    /// How much the torso's pitch and roll fluctuate: their standard deviations over the run.
    pub pitch_std_rad: f64,
    pub roll_std_rad: Option<f64>,
    pub yaw_change_rad: Option<f64>,
    /// The robot went down: the torso below the fall height, or tilted (pitch or roll) past the
    /// robot file's `fall_tilt_rad`.
    pub fell: bool,
    /// When it fell (s).
    pub fell_at_s: Option<f64>,
    /// The torso's forward displacement when it fell (m).
    pub distance_at_fall_m: Option<f64>,
    /// Time with the torso (or belly) touching anything outside the robot (s): not a fall by
    /// itself.
    pub body_contact_s: f64,
    /// Fraction of ticks with no foot touching the ground (raw contacts): a walk has none, a
    /// hop or a run has some.
    pub flight_share: f64,
    /// Per foot: the fraction of the run in contact.
    pub duty: Vec<(String, f64)>,
    /// The feet in order of lift-off over the last full cycle.
    pub swing_order: Vec<String>,
    /// Median time between lift-offs of the reference foot over the second half of the run.
    pub period_s: Option<f64>,
    /// The stepping period from the oscillation of the robot file's `rhythm_joint`: the median
    /// time between its upward crossings of its mean (with a hysteresis of a quarter of its
    /// amplitude) over the second half of the run. Unlike `period_s`, a bounce or a shuffle of
    /// the feet does not change it.
    pub joint_period_s: Option<f64>,
    /// Per foot: lift-off phase after the reference foot's, in cycles (0..1), a circular mean
    /// over the second half of the run.
    pub phase: Vec<(String, f64)>,
    pub sim_time_s: f64,
}

/// One foot's debounced contact.
#[derive(Clone, Debug, Default)]
struct Foot {
    state: bool,
    /// The raw value differs from `state` since this time.
    pending_since: Option<f64>,
    contact_time: f64,
    liftoffs: Vec<f64>,
}

/// Accumulates [`BodySample`]s (one per tick) into a [`GaitReport`].
#[derive(Clone, Debug)]
pub struct GaitRecorder {
    feet: Vec<String>,
    fall_height: f64,
    debounce_s: f64,
    first: Option<BodySample>,
    last: BodySample,
    last_t: f64,
    yaw_unwrapped: f64,
    min_z: f64,
    max_pitch: f64,
    max_roll: f64,
    /// Per tick: n, and the sums of pitch, pitch², roll, roll².
    attitude: (f64, [f64; 4]),
    fell_at: Option<f64>,
    distance_at_fall: Option<f64>,
    body_contact_s: f64,
    flight_ticks: u64,
    ticks: u64,
    planar: bool,
    fall_tilt: Option<f64>,
    /// (t, angle) of the rhythm joint, every tick.
    rhythm: Vec<(f64, f64)>,
    state: Vec<Foot>,
}

impl GaitRecorder {
    /// `debounce_s`: how long a contact change must last to count ([`DEBOUNCE_S`] by default).
    pub fn new(feet: &[String], fall_height: f64, debounce_s: f64) -> GaitRecorder {
        GaitRecorder {
            feet: feet.to_vec(),
            fall_height,
            debounce_s,
            first: None,
            last: BodySample::default(),
            last_t: 0.0,
            yaw_unwrapped: 0.0,
            min_z: f64::INFINITY,
            max_pitch: 0.0,
            max_roll: 0.0,
            attitude: (0.0, [0.0; 4]),
            fell_at: None,
            distance_at_fall: None,
            body_contact_s: 0.0,
            flight_ticks: 0,
            ticks: 0,
            planar: false,
            fall_tilt: None,
            rhythm: Vec::new(),
            state: vec![Foot::default(); feet.len()],
        }
    }

    /// A planar robot: roll and yaw are not reported.
    pub fn planar(mut self, planar: bool) -> GaitRecorder {
        self.planar = planar;
        self
    }

    /// A fall is also a pitch or roll past `tilt` rad.
    pub fn fall_tilt(mut self, tilt: Option<f64>) -> GaitRecorder {
        self.fall_tilt = tilt;
        self
    }

    pub fn push(&mut self, s: &BodySample) {
        let dt = match &self.first {
            None => {
                self.first = Some(s.clone());
                for (f, &c) in self.state.iter_mut().zip(&s.contact) {
                    f.state = c;
                }
                self.last = s.clone();
                self.last_t = s.t;
                0.0
            }
            Some(_) => s.t - self.last_t,
        };
        let mut dyaw = s.rpy[2] - self.last.rpy[2];
        if dyaw > std::f64::consts::PI {
            dyaw -= std::f64::consts::TAU;
        } else if dyaw < -std::f64::consts::PI {
            dyaw += std::f64::consts::TAU;
        }
        self.yaw_unwrapped += dyaw;
        self.min_z = self.min_z.min(s.pos[2]);
        self.max_pitch = self.max_pitch.max(s.rpy[1].abs());
        self.max_roll = self.max_roll.max(s.rpy[0].abs());
        let (n, sums) = &mut self.attitude;
        *n += 1.0;
        let (pitch, roll) = (s.rpy[1], s.rpy[0]);
        for (acc, v) in sums
            .iter_mut()
            .zip([pitch, pitch * pitch, roll, roll * roll])
        {
            *acc += v;
        }
        let tilted = self
            .fall_tilt
            .is_some_and(|lim| s.rpy[1].abs() > lim || (!self.planar && s.rpy[0].abs() > lim));
        if self.fell_at.is_none() && (s.pos[2] < self.fall_height || tilted) {
            self.fell_at = Some(s.t);
            let x0 = self.first.as_ref().map_or(s.pos[0], |f| f.pos[0]);
            self.distance_at_fall = Some(s.pos[0] - x0);
        }
        if s.torso_contact {
            self.body_contact_s += dt;
        }
        if let Some(q) = s.rhythm {
            self.rhythm.push((s.t, q));
        }
        if dt > 0.0 {
            self.ticks += 1;
            if !s.contact.is_empty() && s.contact.iter().all(|&c| !c) {
                self.flight_ticks += 1;
            }
        }
        for (f, &raw) in self.state.iter_mut().zip(&s.contact) {
            if f.state {
                f.contact_time += dt;
            }
            if raw == f.state {
                f.pending_since = None;
                continue;
            }
            let since = *f.pending_since.get_or_insert(s.t);
            if s.t - since >= self.debounce_s {
                if f.state {
                    f.liftoffs.push(since);
                }
                f.state = raw;
                f.pending_since = None;
            }
        }
        self.last = s.clone();
        self.last_t = s.t;
    }

    pub fn finish(&self) -> GaitReport {
        let first = self.first.clone().unwrap_or_default();
        let t = self.last.t - first.t;
        let distance = self.last.pos[0] - first.pos[0];
        let duty = self
            .feet
            .iter()
            .zip(&self.state)
            .map(|(n, f)| (n.clone(), if t > 0.0 { f.contact_time / t } else { 0.0 }))
            .collect();
        let (period, phase, order) = self.cycles(first.t + t / 2.0);
        let (n, [p1, p2, r1, r2]) = self.attitude;
        let std = |s1: f64, s2: f64| {
            if n > 0.0 {
                (s2 / n - (s1 / n) * (s1 / n)).max(0.0).sqrt()
            } else {
                0.0
            }
        };
        GaitReport {
            distance_m: distance,
            lateral_m: self.last.pos[1] - first.pos[1],
            mean_speed_mps: if t > 0.0 { distance / t } else { 0.0 },
            min_torso_height_m: if self.min_z.is_finite() {
                self.min_z
            } else {
                0.0
            },
            max_abs_pitch_rad: self.max_pitch,
            max_abs_roll_rad: (!self.planar).then_some(self.max_roll),
            pitch_std_rad: std(p1, p2),
            roll_std_rad: (!self.planar).then(|| std(r1, r2)),
            yaw_change_rad: (!self.planar).then_some(self.yaw_unwrapped),
            fell: self.fell_at.is_some(),
            fell_at_s: self.fell_at,
            distance_at_fall_m: self.distance_at_fall,
            body_contact_s: self.body_contact_s,
            flight_share: if self.ticks > 0 {
                self.flight_ticks as f64 / self.ticks as f64
            } else {
                0.0
            },
            duty,
            swing_order: order,
            period_s: period,
            joint_period_s: joint_period(&self.rhythm, first.t + t / 2.0),
            phase,
            sim_time_s: t,
        }
    }

    /// Period, phases (both from lift-offs after `from`) and the last cycle's lift-off order.
    fn cycles(&self, from: f64) -> (Option<f64>, Vec<(String, f64)>, Vec<String>) {
        let Some(reference) = self.state.first() else {
            return (None, Vec::new(), Vec::new());
        };
        let refs: Vec<f64> = reference
            .liftoffs
            .iter()
            .copied()
            .filter(|&x| x >= from)
            .collect();
        let mut gaps: Vec<f64> = refs.windows(2).map(|w| w[1] - w[0]).collect();
        if gaps.is_empty() {
            return (None, Vec::new(), Vec::new());
        }
        gaps.sort_by(f64::total_cmp);
        let period = gaps[gaps.len() / 2];
        let mut phase = Vec::new();
        for (name, f) in self.feet.iter().zip(&self.state) {
            let (mut s, mut c, mut n) = (0.0, 0.0, 0);
            for &x in f.liftoffs.iter().filter(|&&x| x >= from) {
                // The reference lift-off at or before x.
                let Some(&r) = refs.iter().rev().find(|&&r| r <= x) else {
                    continue;
                };
                let a = std::f64::consts::TAU * (x - r) / period;
                s += a.sin();
                c += a.cos();
                n += 1;
            }
            if n > 0 {
                let p = s.atan2(c) / std::f64::consts::TAU;
                phase.push((name.clone(), p.rem_euclid(1.0)));
            }
        }
        let (a, b) = (refs[refs.len() - 2], refs[refs.len() - 1]);
        let mut last: Vec<(f64, &String)> = Vec::new();
        for (name, f) in self.feet.iter().zip(&self.state) {
            for &x in f.liftoffs.iter().filter(|&&x| x >= a && x < b) {
                last.push((x, name));
            }
        }
        last.sort_by(|p, q| p.0.total_cmp(&q.0));
        (
            Some(period),
            phase,
            last.into_iter().map(|(_, n)| n.clone()).collect(),
        )
    }
}

/// The median time between upward crossings of `samples` (t, q) after `from`, with a hysteresis
/// of a quarter of the half-range around their mean; `None` for fewer than two crossings.
fn joint_period(samples: &[(f64, f64)], from: f64) -> Option<f64> {
    let half: Vec<(f64, f64)> = samples
        .iter()
        .copied()
        .filter(|&(t, _)| t >= from)
        .collect();
    if half.len() < 4 {
        return None;
    }
    let n = half.len() as f64;
    let mean = half.iter().map(|p| p.1).sum::<f64>() / n;
    let lo = half.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = half.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let band = 0.25 * (hi - lo) / 2.0;
    if band.partial_cmp(&1e-9) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let mut below = false;
    let mut ups = Vec::new();
    for &(t, q) in &half {
        if q < mean - band {
            below = true;
        } else if below && q > mean + band {
            ups.push(t);
            below = false;
        }
    }
    let mut gaps: Vec<f64> = ups.windows(2).map(|w| w[1] - w[0]).collect();
    if gaps.is_empty() {
        return None;
    }
    gaps.sort_by(f64::total_cmp);
    Some(gaps[gaps.len() / 2])
}
