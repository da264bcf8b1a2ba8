//! The weight files of a fit, in the format `load("…csv")` reads: one row per neuron, numbers
//! printed with Rust's shortest round-trip formatting (the file holds exactly the fitted f64),
//! `#` comments naming the leg of each block.

use crate::net::{HIDDEN, OUTPUTS};
use crate::{Geometry, LegFit};

/// `(file name, contents)` for W1 (legs × 8 × 2), b1 (legs × 8), W2 (legs × 3 × 8), b2 (legs × 3),
/// dq_dz (legs × 3), the neutral foot points (legs × 3) and the foot path (stride, lift), named
/// `<prefix>_w1.csv` and so on.
pub fn weight_files(
    prefix: &str,
    g: &Geometry,
    fits: &[LegFit],
    header: &str,
) -> Vec<(String, String)> {
    let block = |what: &str, rows: &dyn Fn(&LegFit) -> Vec<Vec<f64>>| {
        let mut s = format!("# {header}\n# {what}\n");
        for f in fits {
            s.push_str(&format!("# {}\n", f.name));
            for row in rows(f) {
                let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
                s.push_str(&cells.join(", "));
                s.push('\n');
            }
        }
        s
    };
    let path = format!(
        "# {header}\n# path: the foot path's stride and lift (m), as in the geometry file\n{:?}, {:?}\n",
        g.stride, g.lift
    );
    vec![
        (format!("{prefix}_path.csv"), path),
        (
            format!("{prefix}_w1.csv"),
            block(
                &format!("W1: {HIDDEN} rows (hidden neurons) of [w_x, w_y] per leg"),
                &|f| f.net.w1.iter().map(|r| r.to_vec()).collect(),
            ),
        ),
        (
            format!("{prefix}_b1.csv"),
            block(
                &format!("b1: one row of {HIDDEN} hidden biases per leg"),
                &|f| vec![f.net.b1.to_vec()],
            ),
        ),
        (
            format!("{prefix}_w2.csv"),
            block(
                &format!("W2: {OUTPUTS} rows (coxa, femur, tibia) of {HIDDEN} weights per leg"),
                &|f| f.net.w2.iter().map(|r| r.to_vec()).collect(),
            ),
        ),
        (
            format!("{prefix}_b2.csv"),
            block(
                "b2: one row of (coxa, femur, tibia) biases (rad) per leg",
                &|f| vec![f.net.b2.to_vec()],
            ),
        ),
        (
            format!("{prefix}_dq_dz.csv"),
            block(
                "dq_dz: joint change (coxa, femur, tibia) per metre of foot height at the neutral point (rad/m), per leg",
                &|f| vec![f.dq_dz.to_vec()],
            ),
        ),
        (
            format!("{prefix}_neutral.csv"),
            block(
                "neutral: each foot's neutral point (x, y, z), torso frame (m), as in the geometry file",
                &|f| vec![f.neutral.to_vec()],
            ),
        ),
    ]
}
