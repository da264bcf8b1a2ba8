//! Fitting leg networks (S1 §2.4, docs/models.md §2.4): a 2–8–3 feed-forward network maps a leg
//! oscillator's (x, y) to the leg's three joint angles. [`legs`] reads the leg geometry and the
//! intended foot path and computes the inverse kinematics; [`net`] is the network and its
//! Levenberg–Marquardt fit; [`fit_all`] samples each leg's path against the oscillator's limit
//! cycle and fits one network per leg. Deterministic (fixed seeds, fixed summation order) and
//! free of IO: the `spinal fit` command reads the geometry and writes [`csv`] files.

pub mod csv;
pub mod legs;
pub mod net;

pub use legs::{Geometry, GeometryError, Leg};
pub use net::{FitReport, Net, Sample};

/// How densely the limit cycle is sampled and how hard the optimiser tries.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// Samples per cycle (uniform in the oscillator's phase angle).
    pub samples: usize,
    /// Radii around the unit limit cycle at which the same targets are asked for, so that the
    /// network is insensitive to the small amplitude changes coupling causes.
    pub radii: Vec<f64>,
    /// Independent starts (seeds 1..=starts); the best is kept.
    pub starts: u64,
    /// Levenberg–Marquardt iterations per start.
    pub iterations: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            samples: 120,
            radii: vec![0.9, 1.0, 1.1],
            starts: 4,
            iterations: 200,
        }
    }
}

/// One leg's fitted network and how well it reproduces the inverse kinematics.
#[derive(Clone, Debug)]
pub struct LegFit {
    pub name: String,
    pub net: Net,
    /// Joint-angle change per metre of foot height at the neutral point (rad/m), for the
    /// reflexes' height levels (the controller adds `level * dq_dz` to the network's output).
    pub dq_dz: [f64; 3],
    /// The foot's neutral point, torso frame (m): where the levels are measured.
    pub neutral: [f64; 3],
    pub report: FitReport,
}

/// Fits every leg of `g` (deterministic on every platform: the trigonometry is `libm`'s, the
/// linear algebra plain scalar code in a fixed order). The error is measured on the unit cycle at ten times the training
/// density (phases between the training samples).
pub fn fit_all(g: &Geometry, opt: &FitOptions) -> Result<Vec<LegFit>, GeometryError> {
    let radii_ok = !opt.radii.is_empty() && opt.radii.iter().all(|r| r.is_finite() && *r > 0.0);
    if opt.samples < 8
        || opt.samples > 10_000
        || !radii_ok
        || opt.starts == 0
        || opt.iterations == 0
    {
        return Err(GeometryError::Invalid(
            "fit options: 8..=10000 samples, at least one positive radius, starts and iterations >= 1"
                .into(),
        ));
    }
    g.legs
        .iter()
        .map(|leg| fit_leg(g, leg, opt))
        .collect::<Result<Vec<_>, _>>()
}

fn fit_leg(g: &Geometry, leg: &Leg, opt: &FitOptions) -> Result<LegFit, GeometryError> {
    let cycle = |n: usize| -> Result<Vec<Sample>, GeometryError> {
        (0..n)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / n as f64;
                let (s, c) = (libm::sin(th), libm::cos(th));
                Ok(([c, s], g.joint_targets(leg, c, s)?))
            })
            .collect()
    };
    let on_cycle = cycle(opt.samples)?;
    let mut train = Vec::with_capacity(on_cycle.len() * opt.radii.len());
    for &r in &opt.radii {
        for (xy, q) in &on_cycle {
            train.push(([r * xy[0], r * xy[1]], *q));
        }
    }
    let net = net::fit(&train, opt.starts, opt.iterations);
    let report = net.report(&cycle(opt.samples * 10)?);
    let dq_dz = g.height_jacobian(leg)?;
    Ok(LegFit {
        name: leg.name.clone(),
        net,
        dq_dz,
        neutral: leg.neutral,
        report,
    })
}
