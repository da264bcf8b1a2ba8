//! The `spinal` command line, driven in-process with paths relative to the repository root.

use crate::support::cli;

#[test]
fn run_writes_a_csv_trace() {
    let (code, out, err) = cli(&["run", "circuits/bench/so2.circuit", "--steps", "3"]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "step,t,out1");
    assert_eq!(lines.len(), 4);
    assert_eq!(lines[1], "1,0.001,0.09576235953608331");
}

#[test]
fn run_with_set_dt_integrator_and_probes() {
    let (code, out, err) = cli(&[
        "run",
        "circuits/bench/quad4.circuit",
        "--steps",
        "2",
        "--set",
        "legs[0].tau=0.08",
        "--dt",
        "0.002",
        "--integrator",
        "rk4",
        "--probe",
        "legs[0].u_e",
        "--probe",
        "legs[1].y_e",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "step,t,torque_lf,torque_rf,torque_rh,torque_lh,legs[0].u_e,legs[1].y_e"
    );
    assert!(lines[1].starts_with("1,0.002,"), "{}", lines[1]);
    // The default run differs: the flags took effect.
    let (_, default, _) = cli(&["run", "circuits/bench/quad4.circuit", "--steps", "2"]);
    assert_ne!(default.lines().nth(1), lines.get(1).copied());
}

#[test]
fn inputs_from_flags_and_csv() {
    let dir = crate::support::scratch_dir("cli");
    let csv = dir.join("in.csv");
    std::fs::write(&csv, "feed_e\n1.0\n2.0\n").unwrap();
    let m = "circuits/neurons/matsuoka.circuit";
    let (code, a, err) = cli(&[
        "run",
        m,
        "--steps",
        "4",
        "--inputs",
        csv.to_str().unwrap(),
        "--probe",
        "feed_e",
    ]);
    assert_eq!(code, 0, "{err}");
    let fe: Vec<&str> = a
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap())
        .collect();
    assert_eq!(fe, vec!["1.0", "2.0", "2.0", "2.0"], "the last row is held");
    let (code, b, _) = cli(&[
        "run",
        m,
        "--steps",
        "2",
        "--input",
        "feed_e=0.5",
        "--probe",
        "feed_e",
    ]);
    assert_eq!(code, 0);
    assert!(b.lines().nth(1).unwrap().ends_with(",0.5"));
    let out = dir.join("trace.csv");
    let (code, stdout, _) = cli(&["run", m, "--steps", "3", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(stdout.is_empty());
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 4);
}

#[test]
fn unknown_names_list_the_valid_ones() {
    let (code, _, err) = cli(&["run", "circuits/neurons/matsuoka.circuit", "--set", "tua=1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no parameter `tua`") && err.contains("did you mean `tau`?"),
        "{err}"
    );
    let (code, _, err) = cli(&[
        "run",
        "circuits/neurons/matsuoka.circuit",
        "--input",
        "feed=1",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("valid inputs: feed_e, feed_f"), "{err}");
    let (code, _, err) = cli(&[
        "run",
        "circuits/neurons/matsuoka.circuit",
        "--probe",
        "u_ee",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("did you mean `u_e`?"), "{err}");
    let (code, _, err) = cli(&["run", "circuits/neurons/matsuoka.circuit", "--set", "tau"]);
    assert_eq!(code, 2);
    assert!(err.contains("expected NAME=VALUE"), "{err}");
}

#[test]
fn usage_errors_exit_2() {
    let (code, _, err) = cli(&["frobnicate"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, _) = cli(&["run", "circuits/bench/so2.circuit", "--steps", "many"]);
    assert_eq!(code, 2);
    let (code, out, _) = cli(&["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("check") && out.contains("run"));
}

#[test]
fn missing_file_is_a_user_error() {
    let (code, _, err) = cli(&["check", "no/such/file.circuit"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("error[E0209]: cannot read `no/such/file.circuit`"),
        "{err}"
    );
}

#[test]
fn nan_stops_the_run_with_exit_1() {
    let dir = crate::support::scratch_dir("nan");
    let f = dir.join("blow.circuit");
    std::fs::write(
        &f,
        "circuit Blow { state x = 2  x(t+1) = x * x  output o = log(x - 4) }",
    )
    .unwrap();
    let (code, out, err) = cli(&["run", f.to_str().unwrap(), "--steps", "5"]);
    assert_eq!(code, 1);
    // Step 1: x = 4, o = log(0) = -inf.
    assert!(err.contains("`o` became -inf at step 1"), "{err}");
    assert_eq!(out.lines().count(), 1, "only the header was written");
}

#[test]
fn emit_ir_prints_the_dump() {
    let (code, out, _) = cli(&["run", "circuits/bench/so2.circuit", "--emit", "ir"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("circuit So2Bench\n"));
    assert!(
        out.contains("o1(t+1) = tanh(((0.9605670814581051 * o1) + (0.3121071643186969 * o2)))"),
        "{out}"
    );
}

/// Regression (review A8): `--dt -1` was refused but `--set dt=-1` ran backwards in time.
#[test]
fn a_non_positive_dt_is_a_usage_error_however_it_is_given() {
    for args in [
        ["--dt=-1", "--steps=2"],
        ["--dt", "0"],
        ["--set", "dt=-1"],
        ["--set", "dt=0"],
    ] {
        let (code, out, err) = cli(&["run", "circuits/bench/so2.circuit", args[0], args[1]]);
        assert_eq!(code, 2, "{args:?}: {out}");
        assert!(
            err.contains("must be a positive number of seconds"),
            "{err}"
        );
        assert!(out.is_empty(), "{args:?} ran: {out}");
    }
}

#[test]
fn fake_robot_and_drive_refuse_non_finite_or_negative_numbers() {
    let udp = crate::support::root().join("examples/udp.toml");
    let mock = crate::support::root().join("examples/mock.toml");
    let cases = [
        ("fake-robot", "--duration", "inf"),
        ("fake-robot", "--duration", "NaN"),
        ("fake-robot", "--duration", "-1"),
        ("fake-robot", "--duration", "0"),
        ("fake-robot", "--drop-every", "0"),
        ("drive", "--soft-start", "NaN"),
        ("drive", "--soft-start", "-1"),
        ("drive", "--soft-start", "inf"),
        ("drive", "--rate", "inf"),
        ("drive", "--duration", "-0.5"),
    ];
    for (cmd, flag, value) in cases {
        let manifest = if cmd == "drive" { &mock } else { &udp };
        let arg = format!("{flag}={value}");
        let mut args = vec![
            cmd,
            "examples/hip.circuit",
            "--binding",
            manifest.to_str().unwrap(),
            arg.as_str(),
        ];
        if cmd == "drive" {
            args.push("--lockstep");
        } else {
            args.extend(["--listen", "127.0.0.1:0"]);
        }
        if flag != "--duration" {
            args.push("--duration=0.01");
        }
        let (code, out, err) = cli(&args);
        assert_eq!(code, 2, "{cmd} {arg}: {out}{err}");
        assert!(err.contains(flag), "{cmd} {arg}: {err}");
    }
}

/// `import "std/..."` resolves to the library built into the binary, from any folder; imports
/// not found beside the file are searched in the search path; `spinal check` says where each
/// import resolved.
#[test]
fn the_standard_library_and_the_search_path_resolve_imports() {
    use spinal_cli::FsLoader;
    let dir = std::env::temp_dir().join(format!("spinal-std-{}", std::process::id()));
    let lib = dir.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    let f = dir.join("leg.circuit");
    std::fs::write(
        &f,
        "import \"std/neurons/matsuoka\"\nimport \"helper.circuit\"\n\
         circuit Leg { dt = 0.0005  node cpg = Matsuoka()  node h = Helper()  output torque = cpg.torque + h.o }",
    )
    .unwrap();
    std::fs::write(
        lib.join("helper.circuit"),
        "circuit Helper { output o = 0 }",
    )
    .unwrap();
    let run = |args: &[&str], search: Vec<std::path::PathBuf>| {
        let mut argv: Vec<std::ffi::OsString> = vec!["spinal".into()];
        argv.extend(args.iter().map(std::ffi::OsString::from));
        let (mut out, mut err) = (Vec::new(), Vec::new());
        let mut loader = FsLoader { base: None, search };
        let code = spinal_cli::run_with(argv, &mut loader, &mut out, &mut err);
        (
            code,
            String::from_utf8(out).unwrap(),
            String::from_utf8(err).unwrap(),
        )
    };
    let path = f.to_str().unwrap();
    let (code, _, err) = run(&["check", path], Vec::new());
    assert_eq!(code, 1);
    assert!(
        err.contains("cannot import `") && err.contains("helper.circuit"),
        "{err}"
    );
    let (code, out, err) = run(&["check", path], vec![lib.clone()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("  uses std/neurons/matsuoka.circuit (standard library, built into spinal)"),
        "{out}"
    );
    assert!(
        out.contains(&format!("  uses {}", lib.join("helper.circuit").display())),
        "{out}"
    );
    // The built-in copy is the repository's file: same trace as the relative import.
    let (_, via_std, _) = run(&["run", path, "--steps", "50"], vec![lib.clone()]);
    let (_, direct, _) = cli(&["run", "circuits/neurons/matsuoka.circuit", "--steps", "50"]);
    let col = |csv: &str, name: &str| -> Vec<String> {
        let mut lines = csv.lines();
        let k = lines
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == name)
            .unwrap();
        lines
            .map(|l| l.split(',').nth(k).unwrap().to_string())
            .collect()
    };
    assert_eq!(col(&via_std, "torque"), col(&direct, "torque"));
    // A misspelt library path gets the nearest name.
    std::fs::write(
        dir.join("bad.circuit"),
        "import \"std/neurons/matsuka\"\ncircuit B { output o = 1 }",
    )
    .unwrap();
    let (code, _, err) = run(
        &["check", dir.join("bad.circuit").to_str().unwrap()],
        Vec::new(),
    );
    assert_eq!(code, 1);
    assert!(
        err.contains("did you mean `std/neurons/matsuoka.circuit`?"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn array_ports_take_lists_elements_and_csv_columns() {
    let f = "tests/fixtures/ok/array_ports.circuit";
    let run = |extra: &[&str]| {
        let mut args = vec!["run", f, "--steps", "3"];
        args.extend_from_slice(extra);
        cli(&args)
    };
    // The trace has one column per element.
    let (code, out, err) = run(&[]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.lines().next().unwrap(),
        "step,t,torque[0],torque[1],torque[2],torque[3],filtered[0],filtered[1],filtered[2],filtered[3],front,held"
    );
    // A list sets every element in index order, exactly like one flag per element.
    let probes = ["--probe", "hip[0]", "--probe", "hip[3]"];
    let mut a = vec!["--input", "hip=0.1,0.2,0.3,-0.4"];
    a.extend(probes);
    let (code, list, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    assert!(
        list.lines().nth(1).unwrap().ends_with(",0.1,-0.4"),
        "{list}"
    );
    let mut b = vec![
        "--input",
        "hip[3]=-0.4",
        "--input",
        "hip[1]=0.2",
        "--input",
        "hip[0]=0.1",
        "--input",
        "hip[2]=0.3",
    ];
    b.extend(probes);
    let (_, each, _) = run(&b);
    assert_eq!(list, each);
    assert_ne!(list, run(&probes).1, "the inputs changed the run");
    // Count mismatches and lists for one element are usage errors.
    let (code, _, err) = run(&["--input", "hip=0.1,0.2"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("`hip` is an array of 4 inputs (`hip[0]` to `hip[3]`), 2 values given"),
        "{err}"
    );
    let (code, _, err) = run(&["--input", "hip[2]=1,2"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("`hip[2]` is one input; give one value, not 2"),
        "{err}"
    );
    let (code, _, err) = run(&["--input", "hip[4]=1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("`hip` has 4 elements, `hip[0]` to `hip[3]`"),
        "{err}"
    );
    let (code, _, err) = run(&["--input", "hips=1"]);
    assert_eq!(code, 2);
    assert!(err.contains("did you mean `hip`?"), "{err}");
    // Input CSV columns name elements; the last row is held.
    let dir = crate::support::scratch_dir("cli-arrays");
    let csv = dir.join("in.csv");
    std::fs::write(&csv, "step,hip[1],contact[3]\n1,0.5,true\n2,0.7,false\n").unwrap();
    let csv_s = csv.to_str().unwrap();
    let (code, out, err) = run(&[
        "--inputs",
        csv_s,
        "--probe",
        "hip[1]",
        "--probe",
        "contact[3]",
        "--probe",
        "hip[0]",
    ]);
    assert_eq!(code, 0, "{err}");
    let tails: Vec<String> = out
        .lines()
        .skip(1)
        .map(|l| l.rsplitn(4, ',').take(3).collect::<Vec<_>>().join(","))
        .collect();
    // (reversed) hip[0], contact[3], hip[1]
    assert_eq!(tails, ["0.0,1,0.5", "0.0,0,0.7", "0.0,0,0.7"]);
    std::fs::write(&csv, "hip\n1\n").unwrap();
    let (code, _, err) = run(&["--inputs", csv_s]);
    assert_eq!(code, 1);
    assert!(
        err.contains("the input CSV names `hip`, an array of 4 inputs; give each element its own column, `hip[0]` to `hip[3]`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_array_port_examples_of_the_language_reference_work() {
    // The circuit and the manifest under "Array ports" and "Binding a robot" in
    // docs/language.md: the circuit checks, the manifest is read, and its bindings fit.
    let doc = std::fs::read_to_string(crate::support::root().join("docs/language.md")).unwrap();
    let at = doc.find("## Array ports").expect("the section");
    let blocks: Vec<&str> = doc[at..].split("```").collect();
    let dir = crate::support::scratch_dir("doc-arrays");
    let f = dir.join("quad.circuit");
    std::fs::write(&f, blocks[1]).unwrap();
    let (code, out, err) = cli(&["check", f.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("12 inputs, 5 outputs"), "{out}");
    let m = spinal_cli::drive::parse_manifest(blocks[3]).expect("the manifest parses");
    let hw = spinal_cli::drive::backend(&m, 0).expect("a mock robot");
    let layout = spinal_compiler::layout::Layout::new(
        &crate::support::compile(f.to_str().unwrap()).checked,
        &[],
    );
    // The example binds `hip` whole and `torque[0]`; only the ports it leaves out are reported.
    let errors = spinal_runtime::bind::bind(
        &layout.inputs,
        &layout.outputs,
        hw.describe(),
        &spinal_cli::drive::entries(&m),
    )
    .unwrap_err();
    assert_eq!(
        errors,
        [
            "port `contact` (`contact[0]` to `contact[3]`) is not bound to any resource",
            "port `bias` (`bias[0]` to `bias[3]`) is not bound to any resource",
            "port `torque[1]` is not bound to any resource",
            "port `torque[2]` is not bound to any resource",
            "port `torque[3]` is not bound to any resource",
            "port `front` is not bound to any resource",
        ]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Review finding: `std/..` must not escape the standard library onto the disk.
#[test]
fn a_std_path_never_leaves_the_standard_library() {
    let dir = std::env::temp_dir().join(format!("spinal-std-escape-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("std")).unwrap();
    std::fs::write(
        dir.join("secret.circuit"),
        "circuit Secret { output o = 42 }",
    )
    .unwrap();
    let f = dir.join("std").join("main.circuit");
    std::fs::write(
        &f,
        "import \"std/../secret\"\ncircuit M { node s = Secret()  output o = s.o }",
    )
    .unwrap();
    let (code, _, err) = cli(&["check", f.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("outside the standard library"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `spinal graph` draws a reset as an edge from what its condition and value read (labelled
/// with the condition) and a 2-D table with both sizes.
#[test]
fn graph_draws_resets_and_tables() {
    let dir = crate::support::scratch_dir("graph-resets");
    let f = dir.join("r.circuit");
    std::fs::write(
        &f,
        "circuit R {\n    input kick = 0\n    input level = 0\n    state v = 0\n    d(v)/dt = 1 - v\n    on kick > 0.5 {\n        v = level\n    }\n    let c[i in 0..3][j in 0..4] = i * j * v\n    output o = c[2][3]\n}\n",
    )
    .unwrap();
    let (code, dot, err) = cli(&["graph", f.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let id = |label: &str| -> String {
        let at = dot
            .find(&format!("[label=\"{label}\""))
            .unwrap_or_else(|| panic!("no node {label}:\n{dot}"));
        let line_start = dot[..at].rfind('\n').unwrap() + 1;
        dot[line_start..at].trim().to_string()
    };
    let (kick, level, v) = (id("kick"), id("level"), id("v"));
    for from in [&kick, &level] {
        assert!(
            dot.contains(&format!("{from} -> {v} [label=\"on kick > 0.5\"")),
            "{from} -> {v}:\n{dot}"
        );
    }
    id("c[3][4]");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `spinal graph`: DOT on stdout with a node array collapsed to one box with its count, the
/// wiring as edge labels and the imported circuit's file as a cluster; `-o x.svg` writes a
/// self-contained SVG; a circuit with errors is reported, not drawn.
#[test]
fn graph_draws_instances_ports_and_wiring() {
    let (code, dot, err) = cli(&["graph", "circuits/bench/ring1000.circuit"]);
    assert_eq!(code, 0, "{err}");
    assert!(dot.starts_with("digraph \"Ring1000\" {"), "{dot}");
    assert!(dot.contains("osc[N]: Matsuoka ×N"), "{dot}");
    // The ring's coupling: a self-loop labelled with the neighbours each oscillator reads, the
    // wiring in full as its tooltip.
    assert!(
        dot.contains("label=\"osc[(i + N - 1) % N], [(i + 1) % N]\"")
            && dot.contains("tooltip=\"feed_e = w_c * osc[(i + N - 1) % N].y_e"),
        "{dot}"
    );
    assert!(
        dot.contains("subgraph cluster_0") && dot.contains("std/neurons/matsuoka.circuit"),
        "{dot}"
    );
    assert!(dot.contains("torque0"), "{dot}");
    let svg = std::env::temp_dir().join(format!("spinal-graph-{}.svg", std::process::id()));
    let (code, out, err) = cli(&[
        "graph",
        "circuits/robots/kimura_quadruped.circuit",
        "--layout",
        "own",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("nodes") && out.contains("edges"), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    assert!(text.trim_end().ends_with("</svg>"));
    for label in ["legs[4]: Matsuoka ×4", "hip[4]", "torque[4]", "flexor[4]"] {
        assert!(text.contains(label), "{label} missing from the SVG");
    }
    let nodes: usize = out
        .split(" nodes")
        .next()
        .and_then(|s| s.rsplit('(').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no node count in {out}"));
    assert!(nodes >= 20, "{out}");
    assert_eq!(
        text.matches("<rect").count(),
        nodes + 1,
        "one box per node and the background"
    );
    std::fs::remove_file(&svg).ok();
    // Expanded: the elements of a node array, and the ring's neighbour edges between them.
    let (code, dot, err) = cli(&["graph", "circuits/bench/quad4.circuit", "--expand"]);
    assert_eq!(code, 0, "{err}");
    for leg in 0..4 {
        assert!(dot.contains(&format!("label=\"legs[{leg}]\"")), "{dot}");
    }
    assert!(dot.matches(" -> ").count() >= 12, "{dot}");
    let bad = std::env::temp_dir().join(format!("spinal-graph-bad-{}.circuit", std::process::id()));
    std::fs::write(&bad, "circuit A { output o = nope }\n").unwrap();
    let (code, _, err) = cli(&["graph", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("nope"), "{err}");
    std::fs::remove_file(&bad).ok();
}

/// Issue 31, item 5: a delay line is an edge labelled with its length, and a node with its own
/// step or integrator is marked with its inner steps (from the checked circuit: `{ dt = dt }`
/// is not sub-stepped, a node of a 0.5 ms circuit in a 1 ms one is).
#[test]
fn graph_draws_delay_lines_as_edges_and_marks_sub_stepped_nodes() {
    let dir = crate::support::scratch_dir("graph-rates");
    let f = dir.join("sub.circuit");
    std::fs::write(
        &f,
        "import \"std/neurons/matsuoka\"\n\
         circuit Sub {\n    dt = 0.001\n    node fast = Matsuoka()\n    \
         node fine[2] = Matsuoka() { dt = 0.00025, integrator = rk4 }\n    \
         node same = Matsuoka() { dt = dt }\n    \
         delay h[8] = fast.y_e init 0\n    output a = fast.y_e + same.y_e\n    \
         output b = h[7] + fine[0].y_e\n}\n",
    )
    .unwrap();
    let (code, dot, err) = cli(&["graph", f.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        dot.contains("label=\"fast: Matsuoka (2 inner steps)\""),
        "{dot}"
    );
    assert!(
        dot.contains("label=\"fine[2]: Matsuoka ×2 (4 inner steps, rk4)\""),
        "{dot}"
    );
    assert!(dot.contains("label=\"same: Matsuoka\""), "{dot}");
    assert!(dot.contains("[label=\"delay h[8]\"]"), "{dot}");
    // Spinal's own layout prints no two labels over each other (the quadruped's graph).
    let svg = dir.join("k.svg");
    let (code, _, err) = cli(&[
        "graph",
        "circuits/robots/kimura_quadruped.circuit",
        "--layout",
        "own",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    let mut boxes: Vec<(f64, f64, f64, f64)> = Vec::new();
    for t in text.split("<text x=\"").skip(1) {
        let num = |s: &str| s.split('"').next().unwrap().parse::<f64>().unwrap();
        let x = num(t);
        let y = num(t.split("y=\"").nth(1).unwrap());
        if !t.contains("font-size=\"8\" fill=\"#444\"") {
            continue;
        }
        let body = t.split('>').nth(1).unwrap().split('<').next().unwrap();
        let half = body.chars().count() as f64 * 4.4 / 2.0;
        let b = (x - half, y - 8.0, x + half, y + 2.0);
        assert!(
            !boxes
                .iter()
                .any(|a| a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3),
            "overlapping label {body:?}"
        );
        boxes.push(b);
    }
    assert!(boxes.len() >= 3, "some labels are printed: {}", boxes.len());
    // By default an SVG is laid out by Graphviz (scripts/setup.sh installs it).
    let (code, _, err) = cli(&[
        "graph",
        "circuits/robots/kimura_quadruped.circuit",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("Generated by graphviz"),
        "{}",
        &text[..200.min(text.len())]
    );
}

/// `spinal plot`: time series straight from a circuit (SVG, the same bytes twice), a phase
/// portrait as PNG, a gait diagram from a sim-style record, and clear errors for a column that
/// is not there, a gait without contacts, or an output that is neither SVG nor PNG.
#[test]
fn plot_draws_series_portraits_and_gaits() {
    let dir = crate::support::scratch_dir("plot");
    let svg = dir.join("m.svg");
    let svg_s = svg.to_str().unwrap();
    let args = [
        "plot",
        "circuits/neurons/matsuoka.circuit",
        "--steps",
        "4000",
        "-o",
        svg_s,
    ];
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote"), "{out}");
    let first = std::fs::read_to_string(&svg).unwrap();
    assert!(first.starts_with("<svg") && first.contains("y_e") && first.contains("torque"));
    assert!(
        first.contains("<polyline") || first.contains("<path"),
        "no curve drawn"
    );
    let (code, _, _) = cli(&args);
    assert_eq!(code, 0);
    assert_eq!(
        first,
        std::fs::read_to_string(&svg).unwrap(),
        "the same SVG twice"
    );

    let png = dir.join("h.png");
    let (code, _, err) = cli(&[
        "plot",
        "circuits/neurons/hopf.circuit",
        "--steps",
        "2000",
        "--xy",
        "x,y",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");

    let rec = dir.join("rec.csv");
    std::fs::write(
        &rec,
        "t,torso_x,contact_LF,contact_RF\n0.1,0,1,0\n0.2,0,1,1\n0.3,0,0,1\n0.4,0,1,0\n",
    )
    .unwrap();
    let gait = dir.join("g.svg");
    let (code, _, err) = cli(&[
        "plot",
        rec.to_str().unwrap(),
        "--gait",
        "-o",
        gait.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&gait).unwrap();
    assert!(text.contains("LF") && text.contains("RF"), "feet labelled");

    let (code, _, err) = cli(&[
        "plot",
        rec.to_str().unwrap(),
        "--columns",
        "nope",
        "-o",
        gait.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no column `nope`") && err.contains("torso_x"),
        "{err}"
    );
    let plain = dir.join("plain.csv");
    std::fs::write(&plain, "t,a\n0,1\n1,2\n").unwrap();
    let (code, _, err) = cli(&[
        "plot",
        plain.to_str().unwrap(),
        "--gait",
        "-o",
        gait.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("contact_"), "{err}");
    let (code, _, err) = cli(&[
        "plot",
        plain.to_str().unwrap(),
        "-o",
        dir.join("x.jpg").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains(".svg or a .png"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
