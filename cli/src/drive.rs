//! `spinal drive`: the binding manifest (TOML), backend selection, and a run with a status line,
//! a report and a record file that is complete up to the last tick, whatever ends the run.
//!
//! The record has one line per tick: `tick,t`, the readings received (port units, before the
//! input guard: a NaN that faulted is there) and the frame sent during the tick (port units: the
//! commands, or on a fault tick the safe frame; empty fields while nothing was sent, i.e. before
//! every input had delivered a sample).

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Deserialize;
use spinal_runtime::Circuit;
use std::time::Duration;

use spinal_runtime::CommandMode;
use spinal_runtime::bind::{self, BindEntry};
use spinal_runtime::hal::{Hardware, Resource, ResourceKind};
use spinal_runtime::mock::MockRobot;
use spinal_runtime::replay::ReplayRobot;
use spinal_runtime::run::{Report, RunConfig, Runner, StartError};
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
    pub dynamixel: Option<crate::drive_dynamixel::DynamixelOptions>,
    pub zenoh: Option<crate::drive_zenoh::ZenohOptions>,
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
            mock_check("[udp]", n, self.max_effort)?;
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
                if let Some([lo, hi]) = r.limit
                    && !(lo.is_finite() && hi.is_finite() && lo <= hi)
                {
                    return Err(format!(
                        "resource `{}`: `limit` must be two finite numbers [lo, hi] with lo <= hi, not [{lo}, {hi}]",
                        r.name
                    ));
                }
                Ok(Resource { name: r.name.clone(), kind, unit: r.unit.clone(), limit: r.limit.map(|[a, b]| (a, b)) })
            })
            .collect()
    }
}

/// Mock joints: at least one, and a finite positive effort limit.
fn mock_check(table: &str, joints: usize, max_effort: f64) -> Result<(), String> {
    if joints == 0 {
        return Err(format!("{table}: the mock needs at least one joint"));
    }
    if !(max_effort.is_finite() && max_effort > 0.0) {
        return Err(format!(
            "{table}: `max_effort` must be a finite positive number, not {max_effort}"
        ));
    }
    Ok(())
}

pub use spinal_lab::bind_lines::{BindLine, ResourceField, entries_of};

pub fn parse_manifest(text: &str) -> Result<Manifest, String> {
    toml::from_str(text).map_err(|e| e.to_string())
}

/// The `[[bind]]` lines of a manifest as binding entries.
pub fn entries(m: &Manifest) -> Vec<BindEntry> {
    entries_of(&m.bind)
}

/// Makes the backend a manifest names; `schema` is the circuit's port-table hash.
pub fn backend(m: &Manifest, schema: u64) -> Result<Box<dyn Hardware>, String> {
    match m.backend.as_str() {
        "mock" => {
            mock_check("[mock]", m.mock.joints, m.mock.max_effort)?;
            Ok(Box::new(MockRobot::new(m.mock.joints, m.mock.max_effort)))
        }
        "udp" => {
            let u = m
                .udp
                .as_ref()
                .ok_or("backend `udp` needs a `[udp]` table with `robot = \"host:port\"`")?;
            if u.timeout_us == 0 {
                return Err("[udp]: `timeout_us` must be at least 1".into());
            }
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
        "dynamixel" => {
            let d = m.dynamixel.as_ref().ok_or(
                "backend `dynamixel` needs a `[dynamixel]` table with `device` and `[[dynamixel.servo]]` lines",
            )?;
            Ok(Box::new(d.open()?))
        }
        "zenoh" => m
            .zenoh
            .as_ref()
            .ok_or("backend `zenoh` needs a `[zenoh]` table with `connect` and `[[zenoh.joint]]` lines")?
            .open(),
        other => Err(format!(
            "unknown backend `{other}`; available: mock, udp, replay, dynamixel, zenoh"
        )),
    }
}

/// Runs `circuit` on `hw`; records every tick to `record` (flushed about once a second and at
/// the end, also after a fault; a write error is kept in it, never stops the run). A Ctrl-C (SIGINT) during this call ends the run at the next tick with the safe frame;
/// the report then says `stopped by signal`. A Ctrl-C before or after it has no effect on it.
pub fn drive(
    circuit: &mut dyn Circuit,
    hw: &mut dyn Hardware,
    entries: &[BindEntry],
    cfg: RunConfig,
    record: Option<&mut crate::record::Record<'_>>,
    status: &mut dyn Write,
) -> Result<Report, StartError> {
    drive_with(circuit, hw, entries, cfg, record, status, None)
}

/// [`drive`] with a hook called after every tick with its index (hot reload polls there).
pub fn drive_with(
    circuit: &mut dyn Circuit,
    hw: &mut dyn Hardware,
    entries: &[BindEntry],
    cfg: RunConfig,
    mut record: Option<&mut crate::record::Record<'_>>,
    status: &mut dyn Write,
    mut on_tick: Option<&mut dyn FnMut(u64)>,
) -> Result<Report, StartError> {
    let binding = bind::bind(circuit.inputs(), circuit.outputs(), hw.describe(), entries)
        .map_err(StartError::Binding)?;
    let in_names: Vec<String> = circuit.inputs().iter().map(|p| p.name.clone()).collect();
    let out_names: Vec<String> = circuit.outputs().iter().map(|p| p.name.clone()).collect();
    let rate = cfg.rate_hz;
    // Signals counted from here on stop this run; earlier ones belong to earlier runs.
    let signals = signal_count();
    let baseline = signals.load(Ordering::SeqCst);
    let mut runner = Runner::new(circuit, hw, binding, cfg)?;
    for w in runner.warnings() {
        let _ = writeln!(status, "warning: {w}");
    }
    if let Some(w) = record.as_mut() {
        let mut header = String::from("tick,t");
        for n in in_names.iter().chain(&out_names) {
            header.push(',');
            header.push_str(n);
        }
        w.line(&header);
    }
    let status_every = (rate as u64).max(1);
    let mut line = String::new();
    let n_out = out_names.len();
    let mut report = runner.run(
        &|| signals.load(Ordering::SeqCst) != baseline,
        &mut |tick, t, received, sent| {
            if let Some(f) = on_tick.as_mut() {
                f(tick);
            }
            if let Some(w) = record.as_mut() {
                use std::fmt::Write as _;
                line.clear();
                let _ = write!(line, "{tick},{t:?}");
                for v in received {
                    let _ = write!(line, ",{v:?}");
                }
                match sent {
                    Some(sent) => {
                        for v in sent {
                            let _ = write!(line, ",{v:?}");
                        }
                    }
                    None => line.extend(std::iter::repeat_n(',', n_out)),
                }
                w.line(&line);
            }
            if tick % status_every == status_every - 1 {
                let _ = write!(status, "\rtick {} t {:.2} s", tick + 1, t);
                let _ = status.flush();
            }
        },
    );
    if report.stopped.is_some() {
        report.stopped = Some("signal");
    }
    runner.report_to_backend(&report.to_string());
    let _ = writeln!(status);
    Ok(report)
}

/// Reads a manifest file.
pub fn read_manifest(path: &Path) -> Result<Manifest, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let mut m = parse_manifest(&text).map_err(|e| format!("`{}`: {e}", path.display()))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    if let Some(r) = m.replay.as_mut() {
        r.base = base.clone();
    }
    if let Some(d) = m.dynamixel.as_mut() {
        d.base = base;
    }
    Ok(m)
}

/// The number of SIGINTs (Ctrl-C) this process has received since the handler was installed
/// (at the first call). A run stops when the count moves past the value it saw at its start, so
/// each `drive` (and `fake-robot`) starts unstopped, and concurrent runs in one process do not
/// reset each other.
pub fn signal_count() -> &'static AtomicU64 {
    static SIGNALS: AtomicU64 = AtomicU64::new(0);
    static INSTALLED: std::sync::Once = std::sync::Once::new();
    INSTALLED.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            SIGNALS.fetch_add(1, Ordering::SeqCst);
        });
    });
    &SIGNALS
}
