//! The `spinal` command line. [`run`] takes the arguments and two writers and returns the exit
//! code, so tests drive it in-process. Exit codes: 0 ok, 1 user error (a diagnostic, a circuit
//! that produced NaN, unreadable data, a drive that faulted), 2 usage error, 130 a drive or a `run --watch` stopped
//! by Ctrl-C.

pub mod args;
pub mod bench;
pub mod bench_host;
mod circuit_paths;
mod cmd;
pub mod drive;
pub mod drive_dynamixel;
pub mod drive_zenoh;
pub mod fuzzing;
pub mod lsp;
pub mod plot;
pub mod plot_trials;
pub mod reload;
mod zip;

// The experiment engine lives in `spinal-lab`; the command line parses and prints around it.
pub use spinal_lab::{
    FsLoader, apply_sets, model_keys, record, robot_file, sim, stats, std_lib, success, sweep,
    sweep_engine, sweep_lanes, trials, tune,
};

use std::ffi::OsString;
use std::io::Write;
use std::path::Path;

use clap::Parser;
use spinal_compiler::pipeline::{self, Compiled, Options};
use spinal_compiler::sources::Loader;

use args::{Cli, Command};

/// Runs the CLI with `args` (including the program name).
pub fn run(args: Vec<OsString>, stdout: &mut dyn Write, stderr: &mut dyn Write) -> i32 {
    run_with(args, &mut FsLoader::from_env(), stdout, stderr)
}

/// `spinal view`: the window on this (the main) thread, the simulation on another; see
/// `cmd::view`. The `spinal` binary calls this when its first argument is `view`.
#[cfg(feature = "viewer")]
pub fn view_main_thread(args: Vec<OsString>) -> i32 {
    cmd::view::main_thread(args)
}

/// `spinal view` in a build without the `viewer` feature.
#[cfg(not(feature = "viewer"))]
pub fn view_main_thread(_args: Vec<OsString>) -> i32 {
    eprintln!(
        "error: this `spinal` was built without its viewer; build it with `cargo build --release \
         --features viewer --bin spinal` (it needs winit), or film the run: `spinal sim ... \
         --video walk.mp4`"
    );
    1
}

/// The simulation of `spinal view`, on its worker thread.
#[cfg(feature = "viewer")]
pub(crate) fn run_view(args: Vec<OsString>, link: &cmd::view::ViewLink) -> i32 {
    let (mut stdout, mut stderr) = (std::io::stdout(), std::io::stderr());
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = write!(stderr, "{e}");
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    match cli.command {
        Command::View(a) => cmd::sim::sim_cmd_with(
            a,
            &mut FsLoader::from_env(),
            &mut stdout,
            &mut stderr,
            Some(link),
        ),
        _ => 2,
    }
}

/// [`run`] with an explicit loader for `.circuit` files (tests use a rooted one).
pub fn run_with(
    args: Vec<OsString>,
    loader: &mut dyn Loader,
    stdout: &mut dyn Write,
    stderr: &mut dyn Write,
) -> i32 {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let text = e.render().to_string();
            if code == 0 {
                let _ = write!(stdout, "{text}");
            } else {
                let _ = write!(stderr, "{text}");
            }
            return code;
        }
    };
    match cli.command {
        Command::Check {
            files,
            message_format,
        } => cmd::check::check(&files, message_format, loader, stdout, stderr),
        Command::Run(a) => cmd::run::run_cmd(a, loader, stdout, stderr),
        Command::Bench(a) => cmd::bench::bench_cmd(a, loader, stdout, stderr),
        Command::Test(a) => cmd::test::test_cmd(a, loader, stdout, stderr),
        Command::Drive(a) => cmd::drive::drive_cmd(a, loader, stdout, stderr),
        Command::FakeRobot(a) => cmd::fake_robot::fake_robot_cmd(a, loader, stdout, stderr),
        Command::FakeDynamixel(a) => cmd::fake_dynamixel::fake_dynamixel_cmd(a, stdout, stderr),
        Command::Sim(a) => cmd::sim::sim_cmd(a, loader, stdout, stderr),
        Command::Replay(a) => cmd::replay::replay_cmd(a, stdout, stderr),
        Command::View(_) => {
            let _ = writeln!(
                stderr,
                "error: `spinal view` runs only as the `spinal` executable (its window needs the \
                 process's main thread)"
            );
            1
        }
        Command::Trials(a) => cmd::trials::trials_cmd(a, loader, stdout, stderr),
        Command::Tune(a) => cmd::tune::tune_cmd(a, loader, stdout, stderr),
        Command::Sweep(a) => cmd::sweep::sweep_cmd(a, loader, stdout, stderr),
        Command::Fit(a) => cmd::fit::fit_cmd(a, stdout, stderr),
        Command::Graph(a) => cmd::graph::graph_cmd(a, loader, stdout, stderr),
        Command::Build(a) => cmd::build::build_cmd(a, loader, stdout, stderr),
        Command::ExportFmu(a) => cmd::fmu::export_fmu_cmd(a, loader, stdout, stderr),
        Command::Plot(a) => cmd::plot::plot_cmd(a, loader, stdout, stderr),
        Command::Fmt(a) => cmd::fmt::fmt_cmd(a, stdout, stderr),
        Command::Lsp => {
            let stdin = std::io::stdin();
            match lsp::serve(&mut stdin.lock(), stdout, None) {
                Ok(lsp::Ended::Clean) => 0,
                Ok(lsp::Ended::ExitWithoutShutdown) => 1,
                Err(e) => {
                    let _ = writeln!(stderr, "error: spinal lsp: {e}");
                    1
                }
            }
        }
    }
}

pub(crate) fn compile_or_report(
    path: &Path,
    loader: &mut dyn Loader,
    opts: &Options,
    stderr: &mut dyn Write,
) -> Option<Compiled> {
    match pipeline::compile(path, loader, opts) {
        Ok(c) => Some(c),
        Err(f) => {
            print_diagnostics(stderr, &f.diags, &f.sources);
            let n = f.diags.len();
            let _ = writeln!(stderr, "\n{}: {n} error{} found", path.display(), plural(n));
            None
        }
    }
}

/// Renders diagnostics (`spinal_compiler::render`, the only renderer) to `stderr`.
pub(crate) fn print_diagnostics(
    stderr: &mut dyn Write,
    diags: &[spinal_grammar::Diagnostic],
    sources: &spinal_compiler::sources::SourceMap,
) {
    let _ = write!(
        stderr,
        "{}",
        spinal_compiler::render::render_all(diags, sources)
    );
}

pub(crate) fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// `NAME=VALUE`
pub(crate) fn split_assignment(s: &str, flag: &str) -> Result<(String, f64), String> {
    let Some((name, value)) = s.split_once('=') else {
        return Err(format!("`{flag} {s}`: expected NAME=VALUE"));
    };
    let v: f64 = match value.trim() {
        "true" => 1.0,
        "false" => 0.0,
        t => t
            .parse()
            .map_err(|_| format!("`{flag} {s}`: `{value}` is not a number"))?,
    };
    if !v.is_finite() {
        return Err(format!("`{flag} {s}`: the value must be finite"));
    }
    Ok((name.trim().to_string(), v))
}

/// Why a parameter assignment cannot be made.
pub(crate) enum ParamMiss {
    /// `dt` (index 0) set to zero or less.
    NonPositiveDt,
    /// No parameter of that name; `hint` names the nearest ones.
    Unknown { hint: String },
}

/// The index of parameter `name` among `names` (index 0 is `dt`) for the value `v`.
pub(crate) fn param_index<S: AsRef<str>>(
    name: &str,
    v: f64,
    names: &[S],
) -> Result<usize, ParamMiss> {
    match names.iter().position(|p| p.as_ref() == name) {
        Some(0) if v <= 0.0 => Err(ParamMiss::NonPositiveDt),
        Some(i) => Ok(i),
        None => Err(ParamMiss::Unknown {
            hint: spinal_compiler::suggest::hint(name, "parameters", names).unwrap_or_default(),
        }),
    }
}

/// `--set NAME=VALUE` flags against the parameter names (index 0 is `dt`).
pub(crate) fn param_sets<S: AsRef<str>>(
    sets: &[String],
    names: &[S],
) -> Result<Vec<(usize, f64)>, String> {
    let mut out = Vec::new();
    for s in sets {
        let (name, v) = split_assignment(s, "--set")?;
        match param_index(&name, v, names) {
            Ok(i) => out.push((i, v)),
            Err(ParamMiss::NonPositiveDt) => {
                return Err(format!(
                    "`--set {s}`: `dt` must be a positive number of seconds"
                ));
            }
            Err(ParamMiss::Unknown { hint }) => {
                return Err(format!("`--set {s}`: no parameter `{name}`; {hint}"));
            }
        }
    }
    Ok(out)
}

/// The circuit on a backend, or the error printed and `None`.
pub(crate) fn instantiate_or_report(
    compiled: &Compiled,
    backend: spinal_compiler::instance::Backend,
    stderr: &mut dyn Write,
) -> Option<Box<dyn spinal_runtime::Circuit>> {
    match spinal_compiler::instance::instantiate(&compiled.sources, &compiled.checked, &[], backend)
    {
        Ok(c) => Some(c),
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            None
        }
    }
}

/// `--record FILE`: the file, buffered, or the error printed and `Err(())`.
pub(crate) fn record_file(
    path: Option<&Path>,
    stderr: &mut dyn Write,
) -> Result<Option<std::io::BufWriter<std::fs::File>>, ()> {
    let Some(p) = path else {
        return Ok(None);
    };
    match std::fs::File::create(p) {
        Ok(f) => Ok(Some(std::io::BufWriter::new(f))),
        Err(e) => {
            let _ = writeln!(stderr, "error: cannot create `{}`: {e}", p.display());
            Err(())
        }
    }
}

/// Closes a `--record` file after a run ([`record::close_file`]); `Ok` when there was none.
pub(crate) fn record_closed(
    finished: Option<Result<u64, String>>,
    file: Option<&std::io::BufWriter<std::fs::File>>,
    path: Option<&Path>,
) -> Result<(), String> {
    match (finished, file, path) {
        (Some(r), Some(f), Some(p)) => record::close_file(r, f, p),
        _ => Ok(()),
    }
}

/// The exit code of a run whose record ended as `recorded`: the run's own `code`, or 1 with the
/// record's error on stderr when the run itself succeeded but its record is incomplete.
pub(crate) fn record_outcome(
    recorded: Result<(), String>,
    code: i32,
    stderr: &mut dyn Write,
) -> i32 {
    match recorded {
        Ok(()) => code,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            if code == 0 { 1 } else { code }
        }
    }
}

/// The robot file, the terrain (the file's default unless given) and the compiled circuit of a
/// robot run (`spinal sim`, `spinal trials`); `None` after reporting why not.
pub(crate) fn load_robot_run(
    run: &args::RobotRunArgs,
    loader: &mut dyn Loader,
    stderr: &mut dyn Write,
) -> Option<(robot_file::RobotFile, String, Compiled)> {
    let robot = match robot_file::read(&run.robot) {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e}");
            return None;
        }
    };
    let terrain = run.terrain.clone().unwrap_or_else(|| robot.terrain.clone());
    let opts = Options {
        circuit: run.circuit.clone(),
        ..Options::default()
    };
    let compiled = compile_or_report(&run.file, loader, &opts, stderr)?;
    Some((robot, terrain, compiled))
}

pub(crate) fn usage(stderr: &mut dyn Write, msg: &str) -> i32 {
    let _ = writeln!(stderr, "error: {msg}");
    2
}
