//! `spinal drive`: the binding manifest (TOML), backend selection, and a run with a status line,
//! a report and a record file that is complete up to the last tick, whatever ends the run.

use std::io::Write;
use std::path::Path;

use serde::Deserialize;
use spinal_runtime::Circuit;
use spinal_runtime::bind::{self, BindEntry};
use spinal_runtime::hal::Hardware;
use spinal_runtime::mock::MockRobot;
use spinal_runtime::run::{Report, RunConfig, Runner};

/// The binding manifest: which backend, and which resource serves each port.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub backend: String,
    #[serde(default)]
    pub mock: MockOptions,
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

/// Makes the backend a manifest names.
pub fn backend(m: &Manifest) -> Result<Box<dyn Hardware>, String> {
    match m.backend.as_str() {
        "mock" => Ok(Box::new(MockRobot::new(m.mock.joints, m.mock.max_effort))),
        other => Err(format!("unknown backend `{other}`; available: mock")),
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
    let report = runner.run(&|| false, &mut |tick, t, inputs, commands| {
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
    });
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
    parse_manifest(&text).map_err(|e| format!("`{}`: {e}", path.display()))
}
