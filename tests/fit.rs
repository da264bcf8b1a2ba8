//! `spinal fit`: the crab's leg networks are reproducible from `robots/crab/legs.toml`, fit the
//! inverse kinematics to a stated error, and bad geometry files are errors, not panics.

use crate::support::{cli, root};

fn scratch(name: &str) -> std::path::PathBuf {
    crate::support::scratch_dir(&format!("fit-{name}"))
}

#[test]
fn shipped_crab_weights_are_what_the_fit_writes() {
    let out = scratch("crab");
    let geometry = root().join("robots/crab/legs.toml");
    let (code, stdout, stderr) = cli(&[
        "fit",
        geometry.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--prefix",
        "crab",
    ]);
    assert_eq!(code, 0, "{stderr}");
    for part in ["w1", "b1", "w2", "b2", "dq_dz", "neutral", "path"] {
        let name = format!("crab_{part}.csv");
        let fresh = std::fs::read_to_string(out.join(&name)).unwrap();
        let shipped =
            std::fs::read_to_string(root().join("circuits/robots/weights").join(&name)).unwrap();
        assert!(
            fresh == shipped,
            "{name} differs from a fresh `spinal fit` (rerun the command in the circuit's doc comment)"
        );
    }
    // The error table: every leg within 2.5e-3 rad RMS and 1e-2 rad at worst on its cycle.
    let rows: Vec<Vec<f64>> = stdout
        .lines()
        .filter(|l| l.starts_with("leg") && !l.starts_with("leg "))
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .take(2)
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 6, "{stdout}");
    for r in &rows {
        assert!(r[0] < 2.5e-3 && r[1] < 1e-2, "{stdout}");
    }
    std::fs::remove_dir_all(out).ok();
}

#[test]
fn bad_geometry_files_are_reported() {
    let dir = scratch("bad");
    let text = std::fs::read_to_string(root().join("robots/crab/legs.toml")).unwrap();
    let cases = [
        ("typo", text.replace("stride", "stryde"), "unknown field"),
        (
            "nan",
            text.replace("lift = 0.03", "lift = nan"),
            "`lift` must be a height >= 0",
        ),
        (
            "side",
            text.replacen("side = 1", "side = 0", 1),
            "`side` must be 1 or -1",
        ),
        (
            "twins",
            text.replace("name = \"leg2\"", "name = \"leg1\""),
            "two legs are named `leg1`",
        ),
        (
            "no legs",
            text[..text.find("[[leg]]").unwrap()].to_string(),
            "missing field `leg`",
        ),
        (
            "negative",
            text.replace("tibia = 0.10", "tibia = -0.1"),
            "`tibia` must be a length > 0",
        ),
        (
            "unreachable",
            text.replace(
                "neutral = [0.22, 0.16, -0.08]",
                "neutral = [0.52, 0.16, -0.08]",
            ),
            "leg1 cannot reach",
        ),
    ];
    for (name, body, want) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, body).unwrap();
        let (code, _, stderr) = cli(&["fit", path.to_str().unwrap()]);
        assert_eq!(code, 1, "{name}: {stderr}");
        assert!(stderr.contains(want), "{name}: {stderr}");
    }
    let (code, _, stderr) = cli(&["fit", dir.join("missing.toml").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(stderr.contains("cannot read"), "{stderr}");
    std::fs::remove_dir_all(dir).ok();
}
