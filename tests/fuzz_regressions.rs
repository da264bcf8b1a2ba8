//! Every input the fuzzers ever kept (`fuzz/regressions/TARGET/`), replayed through the same
//! bodies the fuzz targets run (`spinal_compiler::fuzzing`), plus the fixture circuits through
//! the circuit targets. A body panics exactly when it finds a bug.

use std::path::Path;

use crate::support::root;

type Body = fn(&[u8]);

fn replay(target: &str, body: Body) -> usize {
    let dir = root().join("fuzz/regressions").join(target);
    let mut n = 0;
    if let Ok(rd) = std::fs::read_dir(&dir) {
        let mut files: Vec<_> = rd.flatten().map(|e| e.path()).collect();
        files.sort();
        for f in files {
            let data = std::fs::read(&f).unwrap();
            let caught = std::panic::catch_unwind(|| body(&data));
            assert!(caught.is_ok(), "{target}: {} fails again", f.display());
            n += 1;
        }
    }
    n
}

fn fixtures() -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for sub in ["tests/fixtures/err", "tests/fixtures/ok"] {
        for e in std::fs::read_dir(root().join(sub)).unwrap().flatten() {
            if e.path().extension().is_some_and(|x| x == "circuit") {
                out.push(std::fs::read(e.path()).unwrap());
            }
        }
    }
    out
}

#[test]
fn fuzz_regressions_stay_fixed() {
    use spinal_compiler::fuzzing as f;
    let targets: [(&str, Body); 6] = [
        ("parse", f::parse),
        ("front_end", f::front_end),
        ("jit_vs_interp", f::jit_vs_interp),
        ("instantiate", f::instantiate),
        ("udp_frame", f::udp_frame),
        ("manifest", spinal_cli::fuzzing::manifest),
    ];
    for (name, body) in targets {
        replay(name, body);
        assert!(
            Path::new(&root().join("fuzz/fuzz_targets").join(format!("{name}.rs"))).exists(),
            "no fuzz target `{name}`"
        );
    }
}

#[test]
fn fuzz_bodies_accept_the_fixtures() {
    for data in fixtures() {
        spinal_compiler::fuzzing::parse(&data);
        spinal_compiler::fuzzing::front_end(&data);
        spinal_compiler::fuzzing::jit_vs_interp(&data);
        spinal_compiler::fuzzing::instantiate(&data);
    }
    for seed in std::fs::read_dir(root().join("fuzz/seeds/udp_frame"))
        .unwrap()
        .flatten()
    {
        spinal_compiler::fuzzing::udp_frame(&std::fs::read(seed.path()).unwrap());
    }
    for example in [
        "examples/mock.toml",
        "examples/udp.toml",
        "examples/quad.toml",
    ] {
        spinal_cli::fuzzing::manifest(&std::fs::read(root().join(example)).unwrap());
    }
    // Not UTF-8: dropped, not a panic.
    spinal_compiler::fuzzing::front_end(&[0xff, 0xfe, 0x00]);
}
