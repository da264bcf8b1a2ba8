//! The architecture invariants of `ARCHITECTURE.md`, checked mechanically over the source tree
//! (rust-analyzer's `tidy.rs` is the model). Each check names the invariant it guards; a failure
//! lists every offending file and line.

use std::path::{Path, PathBuf};

use crate::support::root;

/// Source files (`.rs`) of the workspace and the fuzz crate, relative to the root.
fn sources() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                if !matches!(name.as_str(), "target" | "corpus" | "artifacts" | ".git") {
                    walk(&p, out);
                }
            } else if name.ends_with(".rs") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    for d in [
        "grammar", "compiler", "runtime", "sim", "fit", "lab", "cli", "python", "tests", "fuzz",
    ] {
        walk(&root().join(d), &mut out);
    }
    out.sort();
    out.into_iter()
        .map(|p| p.strip_prefix(root()).unwrap().to_path_buf())
        .collect()
}

/// The code lines of a file, with 1-based numbers: string literals blanked (a line at a time,
/// which is enough for this code base), then comments and doc comments dropped.
fn code_lines(text: &str) -> impl Iterator<Item = (usize, String)> + '_ {
    text.lines().enumerate().map(|(i, l)| {
        let mut code = String::new();
        let mut in_str = false;
        let mut prev = ' ';
        for c in l.chars() {
            if c == '"' && prev != '\\' {
                in_str = !in_str;
                code.push('"');
            } else if !in_str {
                code.push(c);
            }
            prev = c;
        }
        let code = code.split("//").next().unwrap_or("").to_string();
        (i + 1, code)
    })
}

fn under(p: &Path, dir: &str) -> bool {
    p.starts_with(dir)
}

/// Reports `(file:line: text)` for every code line of the files `applies` selects that contains
/// one of `needles`, unless `allowed` says the file may.
fn forbid(
    what: &str,
    needles: &[&str],
    applies: impl Fn(&Path) -> bool,
    allowed: impl Fn(&Path) -> bool,
) -> Vec<String> {
    let mut bad = Vec::new();
    for f in sources().iter().filter(|f| applies(f) && !allowed(f)) {
        let text = std::fs::read_to_string(root().join(f)).unwrap();
        for (n, line) in code_lines(&text) {
            if needles.iter().any(|x| line.contains(x)) {
                bad.push(format!("{}:{n}: {what}: {}", f.display(), line.trim()));
            }
        }
    }
    bad
}

fn assert_none(bad: Vec<String>) {
    assert!(bad.is_empty(), "\n{}", bad.join("\n"));
}

#[test]
fn pest_types_only_in_the_parser() {
    assert_none(forbid(
        "pest outside grammar/src/parse",
        &["pest::", "pest_derive", "Rule::", "Pair<", "Pairs<"],
        |_| true,
        |f| under(f, "grammar/src/parse") || f.ends_with("tests/tidy.rs"),
    ));
}

#[test]
fn cranelift_code_generation_only_in_codegen() {
    assert_none(forbid(
        "Cranelift code generation outside compiler/src/codegen",
        &[
            "cranelift_codegen",
            "cranelift_frontend",
            "cranelift_jit",
            "cranelift_module",
            "cranelift_native",
        ],
        |_| true,
        |f| under(f, "compiler/src/codegen") || f.ends_with("tests/tidy.rs"),
    ));
}

#[test]
fn mujoco_only_in_the_simulator_crate() {
    assert_none(forbid(
        "mujoco-rs outside sim/",
        &["mujoco_rs", "mujoco-rs"],
        |_| true,
        |f| under(f, "sim") || f.ends_with("tests/tidy.rs"),
    ));
}

/// Files outside `compiler/src/codegen` that may hold `unsafe`, and why.
const UNSAFE_ALLOWED: &[(&str, &str)] = &[
    (
        "runtime/src/columns.rs",
        "madvise(MADV_HUGEPAGE) on long trace columns (std has no API for it)",
    ),
    (
        "runtime/src/udp.rs",
        "ppoll/poll for a microsecond reply deadline (std has no readiness API)",
    ),
    (
        "runtime/src/dynamixel/serial.rs",
        "termios raw mode, open/read/write/ppoll on a serial device and a pseudo-terminal, SCHED_FIFO for the emulator's thread (std has no serial or pty API)",
    ),
    (
        "cli/src/bench_host.rs",
        "calls the AVX2 build of the hand-written baseline after detecting AVX2 on the CPU",
    ),
    (
        "sim/src/unsafe_model.rs",
        "scaling actuator gains, the one model field mujoco-rs marks unsafe to write",
    ),
    (
        "sim/src/warnings.rs",
        "MuJoCo's warning hook (a C function pointer) and the C string it is given",
    ),
    (
        "tests/runtime/guards.rs",
        "the counting global allocator that proves Runner::tick allocates nothing",
    ),
];

#[test]
fn unsafe_only_in_codegen_and_every_block_says_why() {
    let mut bad = forbid(
        "`unsafe` outside compiler/src/codegen",
        &["unsafe {", "unsafe impl", "unsafe fn", "unsafe extern"],
        |_| true,
        |f| {
            under(f, "compiler/src/codegen")
                || f.ends_with("tests/tidy.rs")
                || UNSAFE_ALLOWED.iter().any(|(p, _)| f == Path::new(p))
        },
    );
    for f in sources().iter().filter(|f| !f.ends_with("tests/tidy.rs")) {
        let text = std::fs::read_to_string(root().join(f)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (n, line) in code_lines(&text) {
            if line.contains("unsafe {") || line.contains("unsafe impl") {
                let from = n.saturating_sub(6);
                let said = lines[from..n].iter().any(|l| l.contains("// SAFETY:"));
                if !said {
                    bad.push(format!(
                        "{}:{n}: `unsafe` without a `// SAFETY:` comment just above",
                        f.display()
                    ));
                }
            }
        }
    }
    assert_none(bad);
}

#[test]
fn the_compiler_library_does_no_io() {
    assert_none(forbid(
        "IO in the compiler library",
        &[
            "std::fs",
            "std::process",
            "std::env",
            "std::net",
            "File::",
            "print!(",
            "println!(",
            "eprint!(",
            "eprintln!(",
            "dbg!(",
        ],
        |f| under(f, "compiler/src") || under(f, "grammar/src"),
        |_| false,
    ));
    let manifest = std::fs::read_to_string(root().join("compiler/Cargo.toml")).unwrap();
    for dep in ["clap", "toml", "ctrlc", "serde"] {
        assert!(
            !manifest.lines().any(|l| l.starts_with(&dep.to_string())),
            "compiler/Cargo.toml depends on `{dep}`"
        );
    }
}

#[test]
fn the_runtime_depends_on_no_workspace_crate() {
    let manifest = std::fs::read_to_string(root().join("runtime/Cargo.toml")).unwrap();
    let deps = manifest
        .split("[dependencies]")
        .nth(1)
        .unwrap_or("")
        .split("\n[")
        .next()
        .unwrap_or("");
    let workspace: Vec<&str> = deps
        .lines()
        .filter(|l| l.trim_start().starts_with("spinal"))
        .collect();
    assert!(workspace.is_empty(), "runtime depends on {workspace:?}");
}

/// The experiment engine (`lab/`) is one home for sim runs, sweeps and trials: the command line
/// and the Python package both call it, and neither it nor the Python package reaches into the
/// command line's crate.
#[test]
fn the_engine_and_python_do_not_depend_on_the_cli() {
    for krate in ["lab", "python"] {
        let manifest = std::fs::read_to_string(root().join(krate).join("Cargo.toml")).unwrap();
        assert!(
            !manifest.contains("spinal-cli"),
            "{krate}/Cargo.toml depends on spinal-cli"
        );
        assert!(
            manifest.contains("spinal-lab") || krate == "lab",
            "{krate} does not use the engine"
        );
    }
    let cli = std::fs::read_to_string(root().join("cli/Cargo.toml")).unwrap();
    assert!(cli.contains("spinal-lab"));
}

/// Files allowed over [`MAX_LINES`], and why.
const LONG_FILES: &[(&str, &str)] = &[(
    "grammar/src/parse/mod.rs",
    "one AST builder per grammar rule, read top to bottom beside circuit.pest",
)];

const MAX_LINES: usize = 800;

/// Build outputs (a Python extension module, an object file) do not belong in the repository:
/// no tracked file is larger than 2 MB.
#[test]
fn no_large_file_is_tracked() {
    let out = std::process::Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root())
        .output()
        .expect("git runs (the tests run in a checkout)");
    assert!(out.status.success(), "git ls-files failed");
    let mut bad = Vec::new();
    for f in out.stdout.split(|&b| b == 0).filter(|f| !f.is_empty()) {
        let f = String::from_utf8_lossy(f).into_owned();
        let Ok(m) = std::fs::metadata(root().join(&f)) else {
            continue;
        };
        if m.len() > 2_000_000 {
            bad.push(format!("{f}: {} bytes (limit 2 MB)", m.len()));
        }
    }
    assert_none(bad);
}

#[test]
fn no_source_file_is_too_long() {
    let mut bad = Vec::new();
    for f in sources() {
        let n = std::fs::read_to_string(root().join(&f))
            .unwrap()
            .lines()
            .count();
        let listed = LONG_FILES.iter().any(|(p, _)| f == Path::new(p));
        if n > MAX_LINES && !listed {
            bad.push(format!("{}: {n} lines (limit {MAX_LINES})", f.display()));
        }
    }
    assert_none(bad);
}

#[test]
fn every_subcommand_is_documented() {
    let (_, help, _) = crate::support::cli(&["--help"]);
    let commands: Vec<String> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect();
    assert!(commands.len() >= 6, "{help}");
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let mut docs = String::new();
    for e in std::fs::read_dir(root().join("docs")).unwrap().flatten() {
        docs.push_str(&std::fs::read_to_string(e.path()).unwrap_or_default());
    }
    let mut bad = Vec::new();
    for c in &commands {
        let needle = format!("spinal {c}");
        if !readme.contains(&needle) {
            bad.push(format!("README.md does not mention `{needle}`"));
        }
        if !docs.contains(&needle) {
            bad.push(format!("no page in docs/ mentions `{needle}`"));
        }
    }
    assert_none(bad);
}

/// Library circuits that use another library circuit import it by its standard-library name,
/// and their physical ports say their unit (issue 10: every port of the library).
#[test]
fn library_circuits_import_by_std_name_and_ports_carry_units() {
    let mut bad = Vec::new();
    for f in crate::support::library() {
        let text = std::fs::read_to_string(crate::support::root().join(&f)).unwrap();
        for (n, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("import ") && !line.contains("\"std/") {
                bad.push(format!("{}:{}: {line}", f.display(), n + 1));
            }
        }
        let c = crate::support::compile(f.to_str().unwrap());
        let layout = spinal_compiler::layout::Layout::new(&c.checked, &[]);
        for p in layout.inputs.iter().chain(&layout.outputs) {
            let physical = ["torque", "hip", "knee", "v_h", "v_k", "piezo"]
                .iter()
                .any(|k| p.name.starts_with(k));
            if physical && p.meta.unit.is_none() {
                bad.push(format!("{}: port `{}` has no unit", f.display(), p.name));
            }
        }
    }
    assert_none(bad);
}
