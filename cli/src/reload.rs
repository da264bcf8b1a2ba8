//! Hot reload (`spinal sim --watch`, `spinal drive --watch`): a [`Reloadable`] circuit stands in
//! for the running one; [`Watcher`] recompiles the file when it is saved and, if the port table
//! is unchanged, hands the new instance over with a slot-to-slot map of the states whose paths
//! still exist. The swap happens at the start of the next step — between two ticks, none
//! skipped or doubled — and copies those states across without allocating; new states start at
//! their initial values. An edit that does not compile, or that changes a port, leaves the old
//! circuit running and says why.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::SystemTime;

use spinal_compiler::instance::{Backend, instantiate};
use spinal_compiler::pipeline::{self, Options};
use spinal_compiler::sources::Loader;
use spinal_runtime::{Circuit, PortInfo, StepError};

/// A replacement waiting for the next step: the instance and (new slot, old slot) pairs.
type Pending = Option<(Box<dyn Circuit>, Vec<(usize, usize)>)>;

/// What the running circuit and the watcher share.
#[derive(Default)]
struct Shared {
    pending: Pending,
    /// The instance replaced by the last swap, dropped by the watcher (not inside a step).
    retired: Option<Box<dyn Circuit>>,
    /// Swaps done (the watcher reports them).
    swaps: u64,
}

/// The running circuit, replaceable between steps.
pub struct Reloadable {
    current: Box<dyn Circuit>,
    shared: Rc<RefCell<Shared>>,
}

impl Circuit for Reloadable {
    fn inputs(&self) -> &[PortInfo] {
        self.current.inputs()
    }
    fn outputs(&self) -> &[PortInfo] {
        self.current.outputs()
    }
    fn params(&self) -> &[PortInfo] {
        self.current.params()
    }
    fn param_values(&self) -> &[f64] {
        self.current.param_values()
    }
    fn set_param(&mut self, index: usize, value: f64) {
        self.current.set_param(index, value)
    }
    fn reset(&mut self) {
        self.current.reset()
    }
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        let next = self.shared.borrow_mut().pending.take();
        if let Some((mut new, map)) = next {
            let old = self.current.state_values();
            for &(n, o) in &map {
                new.set_state_value(n, old[o]);
            }
            let old = std::mem::replace(&mut self.current, new);
            let mut sh = self.shared.borrow_mut();
            sh.retired = Some(old);
            sh.swaps += 1;
        }
        self.current.step(inputs, outputs)
    }
    fn check_finite(&self) -> Result<(), StepError> {
        self.current.check_finite()
    }
    fn state_names(&self) -> &spinal_runtime::SlotNames {
        self.current.state_names()
    }
    fn state_values(&self) -> &[f64] {
        self.current.state_values()
    }
    fn set_state_value(&mut self, slot: usize, value: f64) {
        self.current.set_state_value(slot, value)
    }
}

/// Same ports: names, kinds and every attribute (units, limits, modes, safe values).
/// The attributes that differ between two ports' metadata: `limit -5..5 -> -4..4, unit rad -> deg`.
fn meta_changes(
    o: &spinal_runtime::port::PortMeta,
    n: &spinal_runtime::port::PortMeta,
) -> Option<String> {
    fn span(r: Option<(f64, f64)>) -> String {
        r.map_or("none".into(), |(a, b)| format!("{a}..{b}"))
    }
    fn text(v: &Option<String>) -> String {
        v.clone().unwrap_or_else(|| "none".into())
    }
    fn num(v: Option<f64>) -> String {
        v.map_or("none".into(), |x| x.to_string())
    }
    // Every field, so that a new one is a compile error here rather than a change ignored.
    let spinal_runtime::port::PortMeta {
        quantity: _,
        unit: _,
        range: _,
        limit: _,
        mode: _,
        safe: _,
        stale_s: _,
        slew_per_s: _,
        default_on_invalid: _,
    } = o;
    let pairs = [
        ("quantity", text(&o.quantity), text(&n.quantity)),
        ("unit", text(&o.unit), text(&n.unit)),
        ("range", span(o.range), span(n.range)),
        ("limit", span(o.limit), span(n.limit)),
        ("mode", format!("{:?}", o.mode), format!("{:?}", n.mode)),
        ("safe", format!("{:?}", o.safe), format!("{:?}", n.safe)),
        ("stale", num(o.stale_s), num(n.stale_s)),
        ("slew", num(o.slew_per_s), num(n.slew_per_s)),
        (
            "default_on_invalid",
            o.default_on_invalid.to_string(),
            n.default_on_invalid.to_string(),
        ),
    ];
    let d: Vec<String> = pairs
        .into_iter()
        .filter(|(_, a, b)| a != b)
        .map(|(k, a, b)| format!("{k} {a} -> {b}"))
        .collect();
    (!d.is_empty()).then(|| d.join(", "))
}

/// What differs between two port tables (`kind` names them: "input", "output"), one phrase
/// per port: removed, added, moved, or a changed attribute, naming the port. Empty when the
/// tables are the same.
fn port_changes(kind: &str, old: &[PortInfo], new: &[PortInfo]) -> Vec<String> {
    let mut out = Vec::new();
    for (i, o) in old.iter().enumerate() {
        match new.iter().position(|n| n.name == o.name) {
            None => out.push(format!("{kind} `{}` removed", o.name)),
            Some(j) => {
                let n = &new[j];
                if n.kind != o.kind {
                    out.push(format!(
                        "{kind} `{}` changed from {:?} to {:?}",
                        o.name, o.kind, n.kind
                    ));
                } else if let Some(d) = meta_changes(&o.meta, &n.meta) {
                    out.push(format!("{kind} `{}` {d}", o.name));
                } else if i != j {
                    out.push(format!("{kind} `{}` moved from #{i} to #{j}", o.name));
                }
            }
        }
    }
    for n in new {
        if !old.iter().any(|o| o.name == n.name) {
            out.push(format!("{kind} `{}` added", n.name));
        }
    }
    out
}

/// Watches a circuit file and prepares replacements for a [`Reloadable`].
pub struct Watcher {
    path: PathBuf,
    /// The circuit of the file to compile (`--circuit`; default: its last).
    circuit: Option<String>,
    backend: Backend,
    sets: Vec<(String, f64)>,
    modified: Option<SystemTime>,
    shared: Rc<RefCell<Shared>>,
    /// The state names and parameter values of the instance running (or about to).
    names: Vec<String>,
    params: Vec<(String, f64)>,
    inputs: Vec<PortInfo>,
    outputs: Vec<PortInfo>,
}

fn mtime(p: &std::path::Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

fn params_of(c: &dyn Circuit) -> Vec<(String, f64)> {
    c.params()
        .iter()
        .map(|p| p.name.clone())
        .zip(c.param_values().iter().copied())
        .collect()
}

impl Watcher {
    /// Wraps `circuit` (compiled from `path`; `sets` are the `--set` values, applied again to
    /// every new instance) into a [`Reloadable`] and its watcher.
    pub fn new(
        path: PathBuf,
        circuit: Box<dyn Circuit>,
        backend: Backend,
        sets: Vec<(String, f64)>,
    ) -> (Reloadable, Watcher) {
        let shared = Rc::new(RefCell::new(Shared::default()));
        let w = Watcher {
            modified: mtime(&path),
            names: circuit
                .state_names()
                .iter()
                .map(|n| n.into_owned())
                .collect(),
            params: params_of(circuit.as_ref()),
            inputs: circuit.inputs().to_vec(),
            outputs: circuit.outputs().to_vec(),
            path,
            circuit: None,
            backend,
            sets,
            shared: Rc::clone(&shared),
        };
        (
            Reloadable {
                current: circuit,
                shared,
            },
            w,
        )
    }

    /// Recompiles circuit `name` of the file (not its last).
    pub fn set_circuit(&mut self, name: Option<String>) {
        self.circuit = name;
    }

    /// Swaps done so far.
    pub fn swaps(&self) -> u64 {
        self.shared.borrow().swaps
    }

    /// If the file changed since the last look, recompiles it and, when the ports are the
    /// same, queues the new instance for the next step. Returns what happened, if anything.
    pub fn poll(&mut self, tick: u64, loader: &mut dyn Loader) -> Option<String> {
        self.shared.borrow_mut().retired = None;
        let now = mtime(&self.path);
        if now == self.modified {
            return None;
        }
        self.modified = now;
        Some(self.reload(tick, loader))
    }

    /// From now on watches `path` instead, and reloads it at once (a scripted swap).
    pub fn swap_to(&mut self, path: PathBuf, tick: u64, loader: &mut dyn Loader) -> String {
        self.modified = mtime(&path);
        self.path = path;
        self.reload(tick, loader)
    }

    /// Recompiles now (whatever the file's time) and queues the result; the message says
    /// what changed or why nothing did.
    pub fn reload(&mut self, tick: u64, loader: &mut dyn Loader) -> String {
        let shown = self.path.display();
        let opts = Options {
            circuit: self.circuit.clone(),
            ..Options::default()
        };
        let c = match pipeline::compile(&self.path, loader, &opts) {
            Ok(c) => c,
            Err(f) => {
                return format!(
                    "tick {tick}: {shown} does not compile; the running circuit stays:\n{}",
                    spinal_compiler::render::render_all(&f.diags, &f.sources)
                );
            }
        };
        let mut new = match instantiate(&c.sources, &c.checked, &[], self.backend) {
            Ok(n) => n,
            Err(e) => return format!("tick {tick}: {shown}: {e}; the running circuit stays"),
        };
        let mut changes = port_changes("input", &self.inputs, new.inputs());
        changes.extend(port_changes("output", &self.outputs, new.outputs()));
        if !changes.is_empty() {
            return format!(
                "tick {tick}: {shown} changed its ports: {}; a hot reload keeps the port table, so the running circuit stays (restart to take the new ports)",
                changes.join(", ")
            );
        }
        for (name, v) in &self.sets {
            if let Some(i) = new.params().iter().position(|p| &p.name == name) {
                new.set_param(i, *v);
            }
        }
        new.reset();
        let new_names: Vec<String> = new.state_names().iter().map(|n| n.into_owned()).collect();
        let old_at: HashMap<&str, usize> = self
            .names
            .iter()
            .enumerate()
            .map(|(o, name)| (name.as_str(), o))
            .collect();
        let map: Vec<(usize, usize)> = new_names
            .iter()
            .enumerate()
            .filter_map(|(n, name)| old_at.get(name.as_str()).map(|&o| (n, o)))
            .collect();
        let kept = map.len();
        let fresh = new_names.len() - kept;
        let gone = self.names.len() - kept;
        let new_params = params_of(new.as_ref());
        let mut changed = Vec::new();
        for (name, v) in &new_params {
            match self.params.iter().find(|(n, _)| n == name) {
                Some((_, old)) if old.to_bits() != v.to_bits() => {
                    changed.push(format!("{name} {old} -> {v}"))
                }
                None => changed.push(format!("{name} = {v} (new)")),
                _ => {}
            }
        }
        self.names = new_names;
        self.params = new_params;
        self.shared.borrow_mut().pending = Some((new, map));
        let mut msg = format!(
            "tick {tick}: reloaded {shown}: {kept} state slots kept, {fresh} new (at their initial values), {gone} gone"
        );
        if !changed.is_empty() {
            msg.push_str(&format!("; parameters: {}", changed.join(", ")));
        }
        msg
    }
}

/// `--swap-to FILE@T` values: the file must exist and T be at least 1 (a swap happens between
/// two ticks).
pub fn parse_swaps(v: &[String]) -> Result<Vec<(PathBuf, u64)>, String> {
    v.iter()
        .map(|s| {
            let (f, t) = s
                .rsplit_once('@')
                .and_then(|(f, t)| Some((PathBuf::from(f), t.parse::<u64>().ok()?)))
                .ok_or_else(|| {
                    format!("`--swap-to {s}`: write FILE@TICK, e.g. `--swap-to new.circuit@5000`")
                })?;
            if t == 0 {
                return Err(format!(
                    "`--swap-to {s}`: a swap happens between two ticks, so at tick 1 or later"
                ));
            }
            if !f.is_file() {
                return Err(format!("`--swap-to {s}`: no file {}", f.display()));
            }
            Ok((f, t))
        })
        .collect()
}

/// A run's hot reload: the watcher, the scripted swaps, and what happened (also printed to
/// stderr as it happens).
pub struct Session {
    watcher: Watcher,
    swaps: Vec<(PathBuf, u64)>,
    watch: bool,
    last_look: std::time::Instant,
    pub log: Vec<String>,
}

impl Session {
    /// Prints what the session did to `out`, one `reload` line each: every reload, then the
    /// scripted swaps a run of `ticks` ticks (if it started) ended before. The tail that
    /// `spinal drive` and `spinal sim` share.
    pub fn print_log(session: Option<&Session>, ticks: Option<u64>, out: &mut dyn std::io::Write) {
        let Some(s) = session else {
            return;
        };
        for m in &s.log {
            let _ = writeln!(out, "reload       {}", m.lines().next().unwrap_or(""));
        }
        if let Some(ticks) = ticks {
            for m in s.not_reached(ticks) {
                let _ = writeln!(out, "reload       {m}");
            }
        }
    }

    /// Scripted swaps the run ended before, as messages.
    pub fn not_reached(&self, ticks: u64) -> Vec<String> {
        self.swaps
            .iter()
            .filter(|(_, at)| *at >= ticks)
            .map(|(f, at)| {
                format!(
                    "--swap-to {}@{at}: not reached (the run ended after {ticks} ticks)",
                    f.display()
                )
            })
            .collect()
    }

    pub fn new(watcher: Watcher, swaps: Vec<(PathBuf, u64)>, watch: bool) -> Session {
        Session {
            watcher,
            swaps,
            watch,
            last_look: std::time::Instant::now(),
            log: Vec::new(),
        }
    }

    /// After tick `tick`: a scripted swap due at the next tick, or (with `--watch`, every 0.2 s
    /// of wall time) a saved file, is queued for the next step.
    pub fn after_tick(&mut self, tick: u64, loader: &mut dyn Loader) {
        let next = tick + 1;
        let mut msgs = Vec::new();
        for (f, at) in &self.swaps {
            if *at == next {
                msgs.push(self.watcher.swap_to(f.clone(), next, loader));
            }
        }
        if self.watch && self.last_look.elapsed().as_secs_f64() >= 0.2 {
            self.last_look = std::time::Instant::now();
            msgs.extend(self.watcher.poll(next, loader));
        }
        for m in msgs {
            eprintln!("{m}");
            self.log.push(m);
        }
    }
}
