//! `spinal drive`: the binding manifest (TOML), backend selection, and a run with a status line,
//! a report and a record file that is complete up to the last tick, whatever ends the run.

use std::io::Write;
use std::path::Path;

use serde::Deserialize;
use spinal_runtime::Circuit;
use std::time::Duration;

use spinal_runtime::CommandMode;
use spinal_runtime::bind::{self, BindEntry};
use spinal_runtime::hal::{Hardware, Resource, ResourceKind};
use spinal_runtime::mock::MockRobot;
use spinal_runtime::replay::ReplayRobot;
use spinal_runtime::run::{Report, RunConfig, Runner};
use spinal_runtime::udp::UdpRobot;

/// The binding manifest: which backend, and which resource serves each port.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub backend: String,
    #[serde(default)]
    pub mock: MockOptions,
    pub udp: Option<UdpOptions>,
    pub replay: Option<ReplayOptions>,
    #[serde(default)]
    pub bind: Vec<BindLine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MockOptions {
    #[serde(default = "four")]
    pub joints: usize,
    #[serde(default = "five")]
    pub max_effort: f64,
}

impl Default for MockOptions {
    fn default() -> Self {
        MockOptions {
            joints: 4,
            max_effort: 5.0,
        }
    }
}

fn four() -> usize {
    4
}
fn five() -> f64 {
    5.0
}
fn one() -> f64 {
    1.0
}

/// `[replay]`: a sensor CSV to play (relative to the manifest) and the command resources.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplayOptions {
    pub sensors: String,
    #[serde(default)]
    pub commands: Vec<String>,
    /// Command mode of every command resource.
    #[serde(default = "effort")]
    pub mode: String,
    /// Set by `read_manifest`: the folder of the manifest.
    #[serde(skip)]
    pub base: std::path::PathBuf,
}

fn effort() -> String {
    "effort".into()
}

/// `[udp]`: where the robot is, and what it offers (UDP has no discovery).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UdpOptions {
    pub robot: String,
    #[serde(default = "any_local")]
    pub local: String,
    #[serde(default = "timeout_us")]
    pub timeout_us: u64,
    #[serde(default = "twenty")]
    pub max_consecutive_timeouts: u32,
    /// The robot offers the resources of a mock robot with this many joints (the fake robot).
    pub mock_joints: Option<usize>,
    #[serde(default = "five")]
    pub max_effort: f64,
    #[serde(default)]
    pub resource: Vec<ResourceLine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResourceLine {
    pub name: String,
    /// `sensor`, `position`, `velocity` or `effort`
    pub kind: String,
    pub unit: Option<String>,
    pub limit: Option<[f64; 2]>,
}

fn any_local() -> String {
    "127.0.0.1:0".into()
}
fn timeout_us() -> u64 {
    900
}
fn twenty() -> u32 {
    20
}

impl UdpOptions {
    pub fn resources(&self) -> Result<Vec<Resource>, String> {
        if let Some(n) = self.mock_joints {
            return Ok(MockRobot::new(n, self.max_effort).describe().to_vec());
        }
        self.resource
            .iter()
            .map(|r| {
                let kind = match r.kind.as_str() {
                    "sensor" => ResourceKind::Sensor,
                    other => ResourceKind::Command(
                        CommandMode::parse(other).ok_or_else(|| format!("resource `{}`: unknown kind `{other}` (sensor, position, velocity, effort)", r.name))?,
                    ),
                };
                Ok(Resource { name: r.name.clone(), kind, unit: r.unit.clone(), limit: r.limit.map(|[a, b]| (a, b)) })
            })
            .collect()
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BindLine {
    pub port: String,
    pub resource: String,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub offset: f64,
    #[serde(default)]
    pub invert: bool,
    pub threshold: Option<f64>,
}

pub fn parse_manifest(text: &str) -> Result<Manifest, String> {
    toml::from_str(text).map_err(|e| e.to_string())
}

pub fn entries(m: &Manifest) -> Vec<BindEntry> {
    m.bind
        .iter()
        .map(|b| BindEntry {
            port: b.port.clone(),
            resource: b.resource.clone(),
            scale: b.scale,
            offset: b.offset,
            invert: b.invert,
            threshold: b.threshold,
        })
        .collect()
}

/// Makes the backend a manifest names; `schema` is the circuit's port-table hash.
pub fn backend(m: &Manifest, schema: u64) -> Result<Box<dyn Hardware>, String> {
    match m.backend.as_str() {
        "mock" => Ok(Box::new(MockRobot::new(m.mock.joints, m.mock.max_effort))),
        "udp" => {
            let u = m
                .udp
                .as_ref()
                .ok_or("backend `udp` needs a `[udp]` table with `robot = \"host:port\"`")?;
            let robot = UdpRobot::new(
                u.resources()?,
                &u.local,
                &u.robot,
                schema,
                Duration::from_micros(u.timeout_us),
            )
            .map_err(|e| e.0)?;
            Ok(Box::new(
                robot.with_max_consecutive_timeouts(u.max_consecutive_timeouts),
            ))
        }
        "replay" => {
            let r = m
                .replay
                .as_ref()
                .ok_or("backend `replay` needs a `[replay]` table with `sensors = \"file.csv\"`")?;
            let path = r.base.join(&r.sensors);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
            let mode = CommandMode::parse(&r.mode)
                .ok_or_else(|| format!("unknown command mode `{}`", r.mode))?;
            let cmds: Vec<(String, CommandMode)> =
                r.commands.iter().map(|c| (c.clone(), mode)).collect();
            Ok(Box::new(
                ReplayRobot::from_csv(&text, &cmds).map_err(|e| e.0)?,
            ))
        }
        other => Err(format!(
            "unknown backend `{other}`; available: mock, udp, replay"
        )),
    }
}

/// Runs `circuit` on `hw`; records `t`, inputs and commands to `record` (flushed at the end,
/// also after a fault).
pub fn drive(
    circuit: &mut dyn Circuit,
    hw: &mut dyn Hardware,
    entries: &[BindEntry],
    cfg: RunConfig,
    mut record: Option<&mut dyn Write>,
    status: &mut dyn Write,
) -> Result<Report, Vec<String>> {
    let binding = bind::bind(circuit.inputs(), circuit.outputs(), hw.describe(), entries)?;
    let in_names: Vec<String> = circuit.inputs().iter().map(|p| p.name.clone()).collect();
    let out_names: Vec<String> = circuit.outputs().iter().map(|p| p.name.clone()).collect();
    let rate = cfg.rate_hz;
    let mut runner = Runner::new(circuit, hw, binding, cfg).map_err(|e| vec![e.0])?;
    let stop = stop_flag();
    if let Some(w) = record.as_mut() {
        let mut header = String::from("tick,t");
        for n in in_names.iter().chain(&out_names) {
            header.push(',');
            header.push_str(n);
        }
        let _ = writeln!(w, "{header}");
    }
    let status_every = (rate as u64).max(1);
    let mut line = String::new();
    let report = runner.run(
        &|| stop.load(std::sync::atomic::Ordering::Relaxed),
        &mut |tick, t, inputs, commands| {
            if let Some(w) = record.as_mut() {
                use std::fmt::Write as _;
                line.clear();
                let _ = write!(line, "{tick},{t:?}");
                for v in inputs.iter().chain(commands) {
                    let _ = write!(line, ",{v:?}");
                }
                let _ = writeln!(w, "{line}");
            }
            if tick % status_every == status_every - 1 {
                let _ = write!(status, "\rtick {} t {:.2} s", tick + 1, t);
                let _ = status.flush();
            }
        },
    );
    if let Some(w) = record.as_mut() {
        let _ = w.flush();
    }
    let _ = writeln!(status);
    Ok(report)
}

/// Reads a manifest file.
pub fn read_manifest(path: &Path) -> Result<Manifest, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let mut m = parse_manifest(&text).map_err(|e| format!("`{}`: {e}", path.display()))?;
    if let Some(r) = m.replay.as_mut() {
        r.base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    }
    Ok(m)
}

/// Set by Ctrl-C: the run ends at the next tick, enters the safe state and writes its report
/// and record as usual.
pub fn stop_flag() -> &'static std::sync::atomic::AtomicBool {
    static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    static INSTALLED: std::sync::Once = std::sync::Once::new();
    INSTALLED.call_once(|| {
        let _ = ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::Relaxed));
    });
    &STOP
}
