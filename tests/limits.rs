//! Resource limits of the front end and the layout (code review 2, R2 and R3): a circuit's
//! state buffer holds at most `layout::MAX_SLOTS` slots, counted from the IR before anything is
//! allocated, so no file can make generated code address beyond an `i32` displacement or ask
//! for gigabytes.

use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::layout::{Layout, MAX_SLOTS, state_slot_count};
use spinal_compiler::pipeline::{Options, compile_str};
use spinal_compiler::render::render_all;

/// `Cells` delay lines of `len` cells in a node array, plus one line of `extra` cells at the
/// root: 1 (tick) + n·(len + 1) + (extra + 1) slots.
fn delays(n: u32, len: u32, extra: u32) -> String {
    format!(
        "circuit D {{ input u = 0  delay h[{len}] = u init 0  output o = h[{len}] }}\n\
         circuit Big {{\n    node c[i in 0..{n}] = D()\n    delay g[{extra}] = c[0].o init 0\n    output last = g[{extra}]\n}}\n"
    )
}

#[test]
fn a_layout_at_the_slot_limit_compiles_and_runs_on_both_backends() {
    // 1 + 16 · 1,000,001 + 777,199 = 2^24.
    let src = delays(16, 1_000_000, 777_198);
    let c = compile_str("big.circuit", &src, &Options::default())
        .unwrap_or_else(|f| panic!("{}", render_all(&f.diags, &f.sources)));
    assert_eq!(state_slot_count(c.checked.ir()), MAX_SLOTS as u64);
    let layout = Layout::new(&c.checked, &[]);
    assert_eq!(layout.n_state, MAX_SLOTS);
    assert_eq!(layout.slot_names.name(MAX_SLOTS - 1), "c[15].h<buf999999>");
    for backend in [Backend::Jit(Default::default()), Backend::Interp] {
        let mut k = instantiate(&c.sources, &c.checked, &[], backend).expect("instantiates");
        let mut out = [f64::NAN];
        for _ in 0..3 {
            k.step(&[], &mut out);
        }
        assert_eq!(out, [0.0]);
        assert_eq!(k.state_values().len(), MAX_SLOTS);
    }
}

#[test]
fn one_slot_past_the_limit_is_refused_naming_the_largest_contributors() {
    let src = delays(16, 1_000_000, 777_199);
    let Err(f) = compile_str("big.circuit", &src, &Options::default()) else {
        panic!("one slot past the limit was accepted");
    };
    let text = render_all(&f.diags, &f.sources);
    assert_eq!(f.diags.len(), 1, "{text}");
    assert_eq!(f.diags[0].code.as_str(), "E0313", "{text}");
    assert!(
        text.contains("needs 16777217 state slots, more than the limit of 16777216"),
        "{text}"
    );
    assert!(
        text.contains("`c[*].h`: 16 delay lines, 16000016 slots"),
        "{text}"
    );
    assert!(text.contains("`g`: 1 delay line, 777200 slots"), "{text}");
}

/// The review's file: 300 delay lines of 10^6 cells from ten lines of text. It used to pass
/// `spinal check`, then take ~42 GB to lay out and store out of bounds through wrapped
/// displacements; now lowering refuses it from the counts, before any slot exists.
#[test]
fn a_small_file_cannot_ask_for_a_huge_layout() {
    let src = "circuit D { state x = 0  x(t+1) = x + 1  delay h[1000000] = x init 0  output o = h[999999] }\n\
               circuit Huge { node c[i in 0..300] = D()  output first = c[0].o  output last = c[299].o }\n";
    let Err(f) = compile_str("huge.circuit", src, &Options::default()) else {
        panic!("accepted");
    };
    assert_eq!(f.diags[0].code.as_str(), "E0313");
    let text = render_all(&f.diags, &f.sources);
    assert!(text.contains("300000601 state slots"), "{text}");
    assert!(
        text.contains("`c[*].h`: 300 delay lines, 300000300 slots"),
        "{text}"
    );
}

/// The count lowering checks is the layout's size, hidden lines of edges included, for every
/// library circuit (so the check refuses exactly what would not fit).
#[test]
fn the_counted_slots_are_the_layouts_slots() {
    let mut with_edges = 0;
    for path in crate::support::library() {
        let c = crate::support::compile(&crate::support::rel(&path).to_string_lossy());
        let ir = c.checked.ir();
        with_edges += ir.delays.values().filter(|d| d.edge.is_some()).count();
        let layout = Layout::new(&c.checked, &[]);
        assert_eq!(state_slot_count(ir), layout.n_state as u64, "{path:?}");
        assert_eq!(layout.slot_names.len(), layout.n_state, "{path:?}");
    }
    assert!(with_edges > 0, "no library circuit has an edge memory");
}

/// Compiles `src` (written to a scratch folder as `main.circuit`) through the CLI's loader on a
/// thread of its own; a read that blocks fails the test instead of hanging it.
fn check_in_dir(dir: &std::path::Path, src: &str) -> (Vec<String>, String) {
    std::fs::write(dir.join("main.circuit"), src).unwrap();
    let dir = dir.to_path_buf();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let r = spinal_compiler::pipeline::compile(
            std::path::Path::new("main.circuit"),
            &mut spinal_cli::FsLoader::rooted(dir),
            &Options::default(),
        );
        let _ = tx.send(match r {
            Ok(_) => (Vec::new(), String::new()),
            Err(f) => (
                f.diags
                    .iter()
                    .map(|d| d.code.as_str().to_string())
                    .collect(),
                render_all(&f.diags, &f.sources),
            ),
        });
    });
    rx.recv_timeout(std::time::Duration::from_secs(60))
        .expect("the loader blocked on a file that is not a regular file")
}

/// Code review 2, R4: the loader reads regular files only, at most 4 MiB; devices, FIFOs and
/// oversized files are diagnostics, never a read that blocks or never ends.
#[test]
fn the_loader_reads_only_regular_files_of_bounded_size() {
    let dir = crate::support::scratch_dir("loader");
    let (codes, text) = check_in_dir(&dir, "import \"/dev/zero\"\ncircuit A { output o = 1 }\n");
    assert_eq!(codes, ["E0209"], "{text}");
    assert!(
        text.contains("cannot import `/dev/zero`: is a device; only regular files are read"),
        "{text}"
    );

    let fifo = dir.join("pipe.circuit");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let (codes, text) = check_in_dir(
        &dir,
        "import \"pipe.circuit\"\ncircuit A { output o = 1 }\n",
    );
    assert_eq!(codes, ["E0209"], "{text}");
    assert!(text.contains("is a FIFO (named pipe)"), "{text}");

    let (codes, text) = check_in_dir(
        &dir,
        "circuit A { param w[3] = load(\"/dev/zero\")  output o = w[0] }\n",
    );
    assert_eq!(codes, ["E0312"], "{text}");
    assert!(text.contains("is a device"), "{text}");

    let big = dir.join("big.csv");
    std::fs::write(&big, "1,".repeat(2_200_000)).unwrap();
    let (codes, text) = check_in_dir(
        &dir,
        "circuit A { param w[3] = load(\"big.csv\")  output o = w[0] }\n",
    );
    assert_eq!(codes, ["E0312"], "{text}");
    assert!(text.contains("larger than 4 MiB"), "{text}");
    std::fs::write(dir.join("big.circuit"), "//".repeat(2_200_000)).unwrap();
    let (codes, text) = check_in_dir(&dir, "import \"big.circuit\"\ncircuit A { output o = 1 }\n");
    assert_eq!(codes, ["E0103"], "{text}");
    assert!(
        text.contains("cannot import `big.circuit`: larger than 4 MiB"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
