//! The command line's grammar (clap): subcommands, flags and their value types.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use spinal_compiler::codegen::{JitOptions, OptLevel};
use spinal_compiler::instance::Backend;

#[derive(Parser, Debug)]
#[command(
    name = "spinal",
    version,
    about = "Neural locomotion controllers: check, run, JIT-compile, test, drive, simulate, sweep, draw and plot .circuit files; fit leg networks"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Check files for errors; exit 0 if all are valid.
    Check {
        /// .circuit files, or folders to check every .circuit file under (recursively)
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// `human`: rendered diagnostics on stderr; `json`: one JSON object per diagnostic
        /// (code, message, file, line, column, labels with spans, hints), then one per file, on
        /// stdout
        #[arg(long, value_enum, default_value = "human")]
        message_format: MessageFormat,
    },
    /// Run a circuit and write its trace as CSV: `step,t,<outputs>,<probes>`.
    Run(RunArgs),
    /// Time stepping (no I/O) on the JIT and the interpreter, against hand-written Rust for the
    /// benchmark circuits; prints ns/step and ratios measured in this process.
    Bench(BenchArgs),
    /// Run the `test` scenarios of .circuit files (files or folders, recursively) and compare
    /// their traces with the snapshots stored beside them.
    Test(TestArgs),
    /// Run a circuit against bound hardware (see `--binding`), with the runner's safety checks;
    /// prints a run report (exit 1 if a fault latched the safe state, 130 if stopped by Ctrl-C).
    Drive(DriveArgs),
    /// Serve the reference robot side of the UDP protocol (mock joints) for a circuit and
    /// binding, e.g. to try `spinal drive` with `backend = "udp"` from another terminal.
    FakeRobot(FakeRobotArgs),
    /// Emulate the Dynamixel servo bus a binding manifest describes (`backend = "dynamixel"`),
    /// on a pseudo-terminal linked from the manifest's `device`: control tables, status
    /// packets, hardware errors, a motor model; `--fault` injects faults. Ctrl-C to stop
    FakeDynamixel(FakeDynamixelArgs),
    /// Run a circuit on a simulated robot (MuJoCo, lockstep) and report how it walked: distance,
    /// speed, posture, falls, duty factors and the swing order (`--json`: one JSON line).
    Sim(SimArgs),
    /// Draw a recorded run again (`spinal sim --record R.csv --record-state`): its poses, frame
    /// by frame, into a video, with no physics run
    Replay(ReplayArgs),
    /// `spinal sim` in real time in MuJoCo's interactive viewer (needs a display): the same
    /// flags; type Enter in the terminal to pause and resume, `s` to step a tick, `q` to end
    View(SimArgs),
    /// Run a controller on many perturbed robots (a trial each: drawn mass, friction, ...) and
    /// report the success rate with its 95 % interval; `--compare` runs the same robots again
    /// with other parameters (a paired test)
    Trials(TrialsArgs),
    /// Tune circuit parameters with CMA-ES: every candidate is scored by a trials campaign (the
    /// same seeds for all: the training set) and an objective over its summary; writes the best
    /// parameters and every candidate
    Tune(TuneArgs),
    /// Run one circuit for many parameter sets on every core and measure each: one CSV row per
    /// instance (the parameters, then the metrics).
    Sweep(SweepArgs),
    /// Fit each leg's 2-8-3 network to its inverse kinematics along the intended foot path
    /// (a leg geometry file such as robots/crab/legs.toml); prints the fit error per leg and
    /// writes the weight files that `load("...csv")` reads.
    Fit(FitArgs),
    /// Draw a circuit: its node instances (node arrays as one box with their count), ports,
    /// values and the wiring between them, as Graphviz DOT (stdout) or SVG (`-o FILE.svg`,
    /// laid out by spinal itself; no Graphviz needed).
    Graph(GraphArgs),
    /// Compile a circuit ahead of time for a robot computer: an object file (`NAME.o`), its C
    /// header (`NAME.h`: state and parameter structs, init/prepare/step, the port table, the
    /// schema hash, parameter defaults) and `spinal_math.c`; link them into a C or C++ program.
    /// `--target c` writes the same functions as portable C (`NAME.c`) for any machine.
    Build(BuildArgs),
    /// Package a circuit as an FMI 3.0 (or, with `--fmi 2`, 2.0) co-simulation unit (FMU) for
    /// Modelica, Simulink, Dymola or fmpy: model description, an x86-64 Linux binary (linked with
    /// the system's `cc`), the portable C sources other platforms build it from, and the
    /// circuit's source. The communication step is a multiple of the circuit's `dt`.
    ExportFmu(ExportFmuArgs),
    /// Plot a trace: time series (one panel per output or output array), a phase portrait
    /// (`--xy a,b`) or a gait diagram of a sim record (`--gait`), as SVG or PNG. SOURCE is the
    /// CSV of `spinal run` or `spinal sim --record`, a `spinal test` snapshot, or a .circuit
    /// (run for `--steps`).
    Plot(PlotArgs),
    /// Serve the Language Server Protocol on stdin/stdout for an editor: diagnostics as you
    /// type, hover, go to definition, document symbols (editors/vscode/ starts it).
    Lsp,
    /// Rewrite .circuit files (files or folders, recursively) in the canonical layout, keeping
    /// every comment; `--check` only reports the files that would change (exit 1 if any).
    Fmt(FmtArgs),
}

#[derive(clap::Args, Debug)]
pub struct FmtArgs {
    /// .circuit files or folders
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Change nothing; list the files that are not formatted and exit 1 if there are any
    #[arg(long)]
    pub check: bool,
}

#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// A CSV trace, a .snap file, or a .circuit to run
    pub source: PathBuf,
    /// The picture: FILE.svg or FILE.png
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// Panels: columns separated by commas share a panel, panels by `;` (default: one panel per
    /// output or output array)
    #[arg(long)]
    pub columns: Option<String>,
    /// A phase portrait: the second column against the first
    #[arg(long, value_name = "X,Y", conflicts_with_all = ["columns", "gait"])]
    pub xy: Option<String>,
    /// A gait diagram: the `contact_<foot>` columns of a `spinal sim --record` file
    #[arg(long)]
    pub gait: bool,
    /// For a .circuit: how many steps to run
    #[arg(long, default_value_t = 2000)]
    pub steps: u64,
    /// For a .circuit: a parameter value (repeatable)
    #[arg(long = "set", value_name = "P=V")]
    pub sets: Vec<String>,
}

#[derive(clap::Args, Debug)]
pub struct GraphArgs {
    /// The .circuit file
    pub file: PathBuf,
    /// Which circuit of the file (default: the last one)
    #[arg(long)]
    pub circuit: Option<String>,
    /// Write here instead of stdout; `.svg` writes SVG, anything else DOT
    #[arg(short = 'o', long = "out")]
    pub out: Option<PathBuf>,
    /// Every element of every node array as its own node (from the flattened circuit)
    #[arg(long)]
    pub expand: bool,
    /// For an SVG: `auto` lays out with Graphviz's `dot` when it is installed (tidier), else
    /// with spinal's own layout and a note; `own` always uses spinal's own
    #[arg(long, value_enum, default_value_t = GraphLayout::Auto)]
    pub layout: GraphLayout,
    /// The same as `--layout auto` (kept for scripts)
    #[arg(long, hide = true)]
    pub dot: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GraphLayout {
    Auto,
    Own,
}

#[derive(clap::Args, Debug)]
pub struct BuildArgs {
    /// The .circuit file
    pub file: PathBuf,
    /// Which circuit of the file (default: the last one)
    #[arg(long)]
    pub circuit: Option<String>,
    /// The machine the artefact runs on
    #[arg(long, value_enum, default_value = "x86_64")]
    pub target: TargetArg,
    /// Write the files into this folder (created if missing)
    #[arg(short = 'o', long = "out", default_value = ".")]
    pub out: PathBuf,
    /// Symbol prefix and file stem (a C identifier; default: the circuit's name in snake case, `KimuraQuadruped` → `kimura_quadruped`)
    #[arg(long)]
    pub name: Option<String>,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TargetArg {
    #[value(name = "x86_64", alias = "x86-64")]
    X86_64,
    #[value(name = "aarch64", alias = "arm64")]
    Aarch64,
    /// Portable C (C99): `NAME.c` instead of an object, for any machine and compiler
    #[value(name = "c")]
    C,
}

#[derive(clap::Args, Debug)]
pub struct ExportFmuArgs {
    /// The .circuit file
    pub file: PathBuf,
    /// Which circuit of the file (default: the last one)
    #[arg(long)]
    pub circuit: Option<String>,
    /// The FMU to write (default: NAME.fmu in the current folder)
    #[arg(short = 'o', long = "out")]
    pub out: Option<PathBuf>,
    /// Model identifier (a C identifier; default: the circuit's name in snake case, `KimuraQuadruped` → `kimura_quadruped`)
    #[arg(long)]
    pub name: Option<String>,
    /// The C compiler that links the FMU's shared library (default: `$CC`, else `cc`)
    #[arg(long)]
    pub cc: Option<String>,
    /// The FMI version: 3 (FMI 3.0) or 2 (FMI 2.0, which most installed tools load)
    #[arg(long, value_enum, default_value = "3")]
    pub fmi: FmiArg,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiArg {
    #[value(name = "2", alias = "2.0")]
    V2,
    #[value(name = "3", alias = "3.0")]
    V3,
}

#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// The leg geometry file (TOML): link lengths, mounts, neutral foot points, stride and lift
    pub geometry: PathBuf,
    /// Write the weight files into this folder (without it, only the errors are printed)
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// File name prefix: PREFIX_w1.csv, PREFIX_b1.csv, PREFIX_w2.csv, PREFIX_b2.csv, PREFIX_dq_dz.csv,
    /// PREFIX_neutral.csv, PREFIX_path.csv
    #[arg(long, default_value = "legs")]
    pub prefix: String,
    /// Samples per limit cycle
    #[arg(long, default_value_t = 120)]
    pub samples: usize,
    /// Independent seeded starts per leg (the best is kept)
    #[arg(long, default_value_t = 4)]
    pub starts: u64,
    /// Levenberg-Marquardt iterations per start
    #[arg(long, default_value_t = 200)]
    pub iterations: usize,
}

#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// The .circuit file
    pub file: PathBuf,
    /// Which circuit of the file to run (default: the last one)
    #[arg(long)]
    pub circuit: Option<String>,
    /// A swept parameter: NAME=V, NAME=A:B:N (N values from A to B) or NAME=V1,V2,...;
    /// several span their product (repeatable)
    #[arg(long = "set", value_name = "P=A:B:N")]
    pub sets: Vec<String>,
    /// Steps per instance
    #[arg(long, default_value_t = 1000)]
    pub steps: u64,
    /// A measure of each run, as in `expect`: period(x), frequency(x), amplitude(x), mean(x),
    /// max(x), min(x), final(x), correlation(a, b), phase_lag(a, b), each optionally followed
    /// by `from STEP` and `to STEP` (repeatable)
    #[arg(long = "metric", value_name = "EXPR")]
    pub metrics: Vec<String>,
    /// Worker threads (default: every core)
    #[arg(long)]
    pub threads: Option<usize>,
    /// Parameter sets per compiled kernel: the lanes of one vector loop (1: one instance per
    /// kernel)
    #[arg(long, default_value_t = crate::sweep_lanes::DEFAULT_LANES)]
    pub lanes: usize,
    /// Write the CSV here instead of stdout
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Execution backend of the circuit
    #[arg(long, value_enum, default_value_t = BackendArg::Jit)]
    pub backend: BackendArg,
}

/// A circuit on a simulated robot: what `spinal sim` and every trial of `spinal trials` run.
#[derive(clap::Args, Debug)]
pub struct RobotRunArgs {
    /// The .circuit file (the controller)
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Which circuit of the file (default: the last one)
    #[arg(long, value_name = "NAME")]
    pub circuit: Option<String>,
    /// The robot file (TOML): MJCF model, rates, feet, terrains and the binding
    #[arg(long)]
    pub robot: PathBuf,
    /// Simulated seconds (of each run)
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// A terrain of the robot file (default: its `terrain`), or a procedural one:
    /// rough:rms=M,corr=M | steps:height=M,spacing=M | slope:deg=D |
    /// books:count=N,min=M,max=M | pit:min=M,max=M,width=M | trap:x=M,y=M (drawn from the run's
    /// seed)
    #[arg(long)]
    pub terrain: Option<String>,
    /// Set a parameter of the circuit: NAME=VALUE (repeatable; overrides the robot file's
    /// `[params]`)
    #[arg(long = "set", value_name = "P=V")]
    pub sets: Vec<String>,
    /// Perturb the robot, never its files: KEY=VALUE (repeatable; overrides the robot file's
    /// `[model]`). Keys: mass, friction, strength, damping (factors), pitch0, roll0 (rad),
    /// height0 (m), push (`N@T[:DURATION]`), sensor_noise (factor; 0: ideal sensors), seed
    #[arg(long = "model", value_name = "KEY=V")]
    pub model: Vec<String>,
    /// Hold a command the circuit does not drive, e.g. a treadmill's belt speed:
    /// RESOURCE=VALUE (repeatable; overrides the robot file's `[fixed]`)
    #[arg(long = "fixed", value_name = "RESOURCE=V")]
    pub fixed: Vec<String>,
    /// Hold an input at a value from time T on (port units): PORT=VALUE@T (repeatable)
    #[arg(long = "sensor-fault", value_name = "PORT=VALUE@T")]
    pub sensor_faults: Vec<String>,
}

impl RobotRunArgs {
    /// `--fixed RESOURCE=V`, parsed.
    pub fn fixed_commands(&self) -> Result<Vec<(String, f64)>, String> {
        self.fixed
            .iter()
            .map(|f| crate::split_assignment(f, "--fixed"))
            .collect()
    }

    /// `--sensor-fault PORT=VALUE@T`, parsed.
    pub fn sensor_holds(&self) -> Result<Vec<spinal_runtime::run::SensorHold>, String> {
        self.sensor_faults
            .iter()
            .map(|s| spinal_runtime::run::SensorHold::parse(s))
            .collect()
    }
}

#[derive(clap::Args, Debug)]
pub struct TrialsArgs {
    #[command(flatten)]
    pub run: RobotRunArgs,
    /// Number of trials (default 20; with `--grid`, one per grid point, or a multiple of them)
    #[arg(long)]
    pub trials: Option<usize>,
    /// The campaign's seed: trial k's seed follows from it and k
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Draw KEY uniformly from LO..HI in every trial (a model key or a circuit parameter;
    /// repeatable)
    #[arg(long = "vary", value_name = "KEY=LO..HI")]
    pub vary: Vec<String>,
    /// Run a full grid over KEY instead of random draws: KEY=A:B:N (N values from A to B) or
    /// KEY=V1,V2,...; several span their product, the first varying slowest (repeatable)
    #[arg(long = "grid", value_name = "KEY=A:B:N")]
    pub grid: Vec<String>,
    /// What counts as a success, over the report's fields
    #[arg(long, default_value = "!fell")]
    pub success: String,
    /// Add a column to the `--out` table: an expression over the report's fields, as in
    /// `--success` (`roll_std_rad`, `phase_L2`, `distance_m / sim_time_s`); repeatable
    #[arg(long = "column", value_name = "EXPR")]
    pub columns: Vec<String>,
    /// Run the same trials again with these parameters: P=V[,P=V] (a paired comparison)
    #[arg(long, value_name = "P=V[,P=V]")]
    pub compare: Option<String>,
    /// Worker threads (default: every core)
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write one row per trial (seed, drawn values, outcome, replay command line) to this CSV
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// End with the summary as one JSON object on the last line of stdout
    #[arg(long)]
    pub json: bool,
    /// Execution backend of the circuit
    #[arg(long, value_enum, default_value_t = BackendArg::Jit)]
    pub backend: BackendArg,
}

#[derive(clap::Args, Debug)]
pub struct TuneArgs {
    #[command(flatten)]
    pub campaign: TrialsArgs,
    /// A parameter to tune and its range: NAME=LO..HI (repeatable)
    #[arg(long = "param", value_name = "NAME=LO..HI", required = true)]
    pub params: Vec<String>,
    /// What to maximise, over a candidate's campaign summary: `rate`, `ci_low`, `ci_high`,
    /// `median_distance_m`, `q1_distance_m`, `median_speed_mps`, ..., e.g.
    /// `ci_low + median_distance_m / 100`
    #[arg(long)]
    pub objective: String,
    /// Generations of the search
    #[arg(long, default_value_t = 8)]
    pub generations: usize,
    /// Candidates per generation [default: 4 + 3 ln(number of parameters)]
    #[arg(long)]
    pub population: Option<usize>,
    /// The search's own seed (`--seed` is the campaign's: the training seeds)
    #[arg(long, default_value_t = 0)]
    pub tune_seed: u64,
    /// The search's first step, as a fraction of each `--param` range (smaller refines a
    /// controller that already works)
    #[arg(long, default_value_t = spinal_lab::tune::DEFAULT_STEP)]
    pub step: f64,
    /// Write the best parameters here, as a robot file's `[params]` table (TOML)
    #[arg(long)]
    pub best: Option<PathBuf>,
    /// Go on from the CSV an earlier run of the same search wrote (`--out`, written after every
    /// generation): its candidates are taken as scored, the rest are run
    #[arg(long, value_name = "CSV")]
    pub resume: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct SimArgs {
    #[command(flatten)]
    pub run: RobotRunArgs,
    /// Hold an input at a value for the whole run, as `spinal run --input` does: an input the
    /// robot file binds reads it instead of its sensor, an unbound one (a command such as a
    /// speed or a gait) reads it from the start: `--input speed=0.3`, `--input hip[2]=0.1`,
    /// `--input hip=0.1,0.2,0.3,0.4`
    #[arg(long = "input", value_name = "NAME=VALUE")]
    pub input_values: Vec<String>,
    /// Write every tick (torso pose, foot contacts, bound ports) to this CSV
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Also record MuJoCo's `qpos[k]` and `qvel[k]` every tick (what `spinal replay` draws)
    #[arg(long, requires = "record")]
    pub record_state: bool,
    /// Print the report as one JSON line on stdout and nothing else there (the human report
    /// goes to stderr; the wall-clock figures are its `timing` object)
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub video: VideoArgs,
    #[command(flatten)]
    pub reload: ReloadArgs,
    /// Execution backend of the circuit
    #[arg(long, value_enum, default_value_t = BackendArg::Jit)]
    pub backend: BackendArg,
}

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The record: a `spinal sim --record FILE --record-state` CSV
    pub record: PathBuf,
    /// The robot file the run used
    #[arg(long)]
    pub robot: PathBuf,
    /// The terrain the run used (default: the robot file's)
    #[arg(long)]
    pub terrain: Option<String>,
    /// The seed a procedural terrain was drawn with (`--model seed=N`; default 0)
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub video: VideoArgs,
}

/// `spinal sim --video`: a clip of the run, rendered headless while it runs.
#[derive(clap::Args, Debug)]
pub struct VideoArgs {
    /// Film the run into FILE.mp4 (H.264, by ffmpeg) or FILE.gif
    #[arg(long, value_name = "FILE")]
    pub video: Option<PathBuf>,
    /// Frame size in pixels
    #[arg(long, value_name = "WxH", default_value = "480x360")]
    pub video_size: String,
    /// Frames per second of simulated time [default: 30 for an MP4, 25 for a GIF]
    #[arg(long)]
    pub fps: Option<f64>,
    /// Where the picture is taken from: `track` (follows the torso), `side` (stands beside the
    /// start), `top`, or the name of a camera in the model
    #[arg(long, default_value = "track")]
    pub camera: String,
    /// The clip starts at this simulated time (s)
    #[arg(long, value_name = "T", default_value_t = 0.0)]
    pub video_from: f64,
    /// The clip ends at this simulated time (s) [default: the run's end]
    #[arg(long, value_name = "T")]
    pub video_to: Option<f64>,
    /// No strip with the time and the feet's contacts along the bottom
    #[arg(long)]
    pub no_overlay: bool,
}

/// Hot reload, shared by `spinal drive` and `spinal sim`.
#[derive(clap::Args, Debug)]
pub struct ReloadArgs {
    /// Hot reload: recompile the circuit when its file is saved and swap it in between two
    /// ticks, keeping every state whose path still exists (the ports must stay the same)
    #[arg(long)]
    pub watch: bool,
    /// A scripted hot swap: at tick T, swap in the circuit of FILE (as `--watch` would on a
    /// save; repeatable)
    #[arg(long = "swap-to", value_name = "FILE@T")]
    pub swap_to: Vec<String>,
}

#[derive(clap::Args, Debug)]
pub struct FakeRobotArgs {
    /// The .circuit file the controller will run (for the schema hash)
    pub circuit: PathBuf,
    /// The binding manifest the controller will use (`[udp] mock_joints = N`)
    #[arg(long)]
    pub binding: PathBuf,
    /// Address to listen on
    #[arg(long, default_value = "127.0.0.1:9870")]
    pub listen: String,
    /// Serve for this many seconds (wall clock)
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Do not answer every N-th command (fault injection; N >= 1)
    #[arg(long)]
    pub drop_every: Option<u64>,
}

#[derive(clap::Args, Debug)]
pub struct FakeDynamixelArgs {
    /// The binding manifest (`backend = "dynamixel"`) whose servos to emulate
    #[arg(long)]
    pub binding: PathBuf,
    /// Where to link the pseudo-terminal from (default: the manifest's `device`)
    #[arg(long)]
    pub link: Option<PathBuf>,
    /// Serve for this many seconds (default: until Ctrl-C)
    #[arg(long)]
    pub duration: Option<f64>,
    /// Inject a fault: ID:KIND@SECONDS after the first packet, KIND one of silent, bad-crc,
    /// position=RAD, voltage, overheating, encoder, shock, overload (repeatable)
    #[arg(long = "fault")]
    pub faults: Vec<String>,
    /// Every servo's Return Delay Time at power-on (the factory setting is 500 us)
    #[arg(long, default_value_t = 500)]
    pub return_delay_us: u32,
}

#[derive(clap::Args, Debug)]
pub struct DriveArgs {
    /// The .circuit file
    pub circuit: PathBuf,
    /// Binding manifest (TOML): backend and port-to-resource map
    #[arg(long)]
    pub binding: PathBuf,
    /// Control rate
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Run time in seconds: wall-clock time, or simulated time with `--lockstep`
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Write every tick (inputs and commands) to this CSV
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Run without a wall clock (simulators): as fast as possible, time advances by 1/rate
    #[arg(long)]
    pub lockstep: bool,
    /// Ramp commands up over this many seconds
    #[arg(long, default_value_t = 0.0)]
    pub soft_start: f64,
    #[command(flatten)]
    pub reload: ReloadArgs,
    /// Execution backend of the circuit
    #[arg(long, value_enum, default_value_t = BackendArg::Jit)]
    pub backend: BackendArg,
}

#[derive(clap::Args, Debug)]
pub struct TestArgs {
    /// Files or folders (default: the current folder)
    pub paths: Vec<PathBuf>,
    /// Write new or changed snapshots instead of failing on them
    #[arg(long)]
    pub accept: bool,
    /// Only run tests whose `file::name` contains this text
    #[arg(long)]
    pub filter: Option<String>,
    /// Execution backend
    #[arg(long, value_enum, default_value_t = BackendArg::Jit)]
    pub backend: BackendArg,
}

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// The .circuit file
    pub file: PathBuf,
    /// Steps per timed run (default: chosen per circuit)
    #[arg(long)]
    pub steps: Option<u64>,
    /// Rounds, each timing every backend once, back to back (ratios are taken within a round); the median is reported
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Fresh processes to run the benchmark in, one after another; their median and worst are
    /// reported (1: this process only, with every figure)
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub processes: u32,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
    /// Cranelift optimisation level
    #[arg(long, value_enum, default_value_t = OptArg::Speed)]
    pub opt_level: OptArg,
    /// Also run the peers (gcc, numba, JAX: scripts/peers/peers.py, or this path) for quad4 and
    /// the ring, with $SPINAL_PYTHON or python3, beside the JIT's many-steps figure
    #[arg(long, value_name = "SCRIPT", num_args = 0..=1, default_missing_value = "scripts/peers/peers.py")]
    pub peers: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The .circuit file
    pub file: PathBuf,
    /// Which circuit of the file to run (default: the last one)
    #[arg(long)]
    pub circuit: Option<String>,
    /// Number of steps
    #[arg(long, default_value_t = 1000)]
    pub steps: u64,
    /// Time step in seconds (overrides the file's `dt`)
    #[arg(long)]
    pub dt: Option<f64>,
    /// Integration method (overrides the file's `integrator`)
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorArg>,
    /// Set a parameter: `--set tau=0.05`, `--set legs[2].tau=0.05`
    #[arg(long = "set", value_name = "PARAM=VALUE")]
    pub sets: Vec<String>,
    /// Hold an input at a constant value: `--input feed_e=0.2`; an array port takes one value
    /// per element (`--input hip=0.1,0.2,0.3,0.4`) or one element (`--input hip[2]=0.5`)
    #[arg(long = "input", value_name = "NAME=VALUE")]
    pub input_values: Vec<String>,
    /// CSV of inputs: a header naming input ports (array elements as `hip[0]`), one row per step
    /// (the last row is held)
    #[arg(long = "inputs", value_name = "CSV")]
    pub inputs_csv: Option<PathBuf>,
    /// Also record an internal state or value: `--probe legs[0].u_e`
    #[arg(long = "probe", value_name = "PATH")]
    pub probes: Vec<String>,
    /// Where to write the trace (`-` for standard output)
    #[arg(long, default_value = "-")]
    pub out: String,
    /// Print an intermediate representation instead of running
    #[arg(long, value_enum)]
    pub emit: Option<Emit>,
    /// Execution backend
    #[arg(long, value_enum, default_value_t = BackendArg::Jit)]
    pub backend: BackendArg,
    /// Cranelift optimisation level (JIT only)
    #[arg(long, value_enum, default_value_t = OptArg::Speed)]
    pub opt_level: OptArg,
    /// Fold the parameter values into the JIT code as constants (the fastest step for one
    /// parameter set; a parameter change recompiles, in milliseconds)
    #[arg(long)]
    pub specialize: bool,
    /// Run again each time the file or a file it imports is saved (the trace rewritten, or the
    /// diagnostics printed), until Ctrl-C
    #[arg(long)]
    pub watch: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// Cranelift JIT: native code
    Jit,
    /// The reference interpreter
    Interp,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OptArg {
    None,
    Speed,
    SpeedAndSize,
}

pub fn jit_options(o: OptArg) -> JitOptions {
    let opt_level = match o {
        OptArg::None => OptLevel::None,
        OptArg::Speed => OptLevel::Speed,
        OptArg::SpeedAndSize => OptLevel::SpeedAndSize,
    };
    JitOptions {
        opt_level,
        ..JitOptions::default()
    }
}

pub fn backend_of(b: BackendArg, o: OptArg) -> Backend {
    match b {
        BackendArg::Interp => Backend::Interp,
        BackendArg::Jit => Backend::Jit(jit_options(o)),
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum IntegratorArg {
    Euler,
    Rk4,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Emit {
    /// The checked, flattened IR
    Ir,
    /// The generated Cranelift IR, annotated with source names
    Clif,
    /// The generated machine code
    Asm,
    /// The port table (units, ranges, limits, modes, safe policies) and its schema hash
    Ports,
}

/// How `check` reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MessageFormat {
    /// Rendered diagnostics on stderr, `ok FILE (...)` lines on stdout.
    Human,
    /// One JSON object per line on stdout: `"type": "diagnostic"` (code, severity, message,
    /// file, line, column, labels with their spans, hints, the rendered text), then
    /// `"type": "file"` (file, ok, errors) for every file.
    Json,
}
