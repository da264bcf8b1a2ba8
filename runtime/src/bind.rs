//! Binding circuit ports to hardware resources by name, once, at start-up. Every problem is
//! found before anything moves, and reported with the nearest valid names.

use crate::hal::{Resource, ResourceKind};
use crate::port::{CommandMode, SafePolicy};
use crate::{PortInfo, PortKind};

/// One line of a binding manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct BindEntry {
    /// A port (`theta`), one element of an array port (`hip[2]`), or a whole array port
    /// (`hip`, with one resource per element).
    pub port: String,
    pub resource: Resources,
    /// The transform; for a whole array port, of every element.
    pub scale: f64,
    pub offset: f64,
    pub invert: bool,
    /// Inputs only: the port reads 1 when the raw value is above this, else 0.
    pub threshold: Option<f64>,
}

/// The resource side of a [`BindEntry`].
#[derive(Clone, Debug, PartialEq)]
pub enum Resources {
    /// `resource = "j0/effort"`: a port, or one element of an array port.
    One(String),
    /// `resource = ["lf_hip", "rf_hip", ...]`: element `k` of an array port to the `k`-th.
    List(Vec<String>),
}

impl BindEntry {
    pub fn new(port: &str, resource: &str) -> BindEntry {
        BindEntry {
            port: port.into(),
            resource: Resources::One(resource.into()),
            scale: 1.0,
            offset: 0.0,
            invert: false,
            threshold: None,
        }
    }

    /// A whole array port, element `k` to `resources[k]`.
    pub fn array(port: &str, resources: &[&str]) -> BindEntry {
        BindEntry {
            resource: Resources::List(resources.iter().map(|r| r.to_string()).collect()),
            ..BindEntry::new(port, "")
        }
    }
}

/// A port's resolved resource and transform.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    pub resource: usize,
    pub scale: f64,
    pub offset: f64,
    pub invert: bool,
    pub threshold: Option<f64>,
}

impl Bound {
    /// Raw sensor value to port value: `threshold`, else `±(raw*scale + offset)`.
    #[inline]
    pub fn to_port(&self, raw: f64) -> f64 {
        if let Some(th) = self.threshold {
            return if raw > th { 1.0 } else { 0.0 };
        }
        let v = raw * self.scale + self.offset;
        if self.invert { -v } else { v }
    }
    /// Port value to raw command: the inverse direction of the same transform.
    #[inline]
    pub fn to_raw(&self, v: f64) -> f64 {
        let v = if self.invert { -v } else { v };
        v * self.scale + self.offset
    }
}

/// Every port of a circuit, bound. `inputs[i]` serves input port `i`, `outputs[j]` output `j`.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    pub inputs: Vec<Bound>,
    pub outputs: Vec<Bound>,
}

fn nearest(name: &str, names: &[&str]) -> String {
    let mut s = match crate::suggest::closest(name, names.iter().copied()) {
        Some(c) => format!("did you mean `{c}`? "),
        None => String::new(),
    };
    let mut sorted: Vec<&str> = names.to_vec();
    sorted.sort_unstable();
    // A joint's `j/position` may be both a sensor and a command: list a name once.
    sorted.dedup();
    s.push_str(&format!("valid: {}", sorted.join(", ")));
    s
}

/// Resolves `entries` against the circuit's ports and the hardware's resources, then checks
/// the result with [`check`]. Every problem is reported, not just the first.
/// Whether some entry binds port `port`: by its name, or (an element `hip[2]`) by its array's.
pub fn names_port(entries: &[BindEntry], port: &str) -> bool {
    let base = crate::port::array_of(port);
    entries
        .iter()
        .any(|e| e.port == port || Some(e.port.as_str()) == base)
}

pub fn bind(
    inputs: &[PortInfo],
    outputs: &[PortInfo],
    resources: &[Resource],
    entries: &[BindEntry],
) -> Result<Binding, Vec<String>> {
    let mut errors = Vec::new();
    let mut ins: Vec<Option<Bound>> = vec![None; inputs.len()];
    let mut outs: Vec<Option<Bound>> = vec![None; outputs.len()];
    let res_names: Vec<&str> = resources.iter().map(|r| r.name.as_str()).collect();
    for e in entries {
        let Some(targets) = targets(&mut errors, inputs, outputs, e) else {
            continue;
        };
        for (is_input, i, res) in targets {
            let port = if is_input { &inputs[i] } else { &outputs[i] };
            // A joint offers `j/position` both as a sensor and (position-controlled) as a
            // command: an input takes the sensor, an output the command of that name.
            let fits = |r: &Resource| (r.kind == ResourceKind::Sensor) == is_input;
            let named = || resources.iter().position(|r| r.name == res);
            let found = resources
                .iter()
                .position(|r| r.name == res && fits(r))
                .or_else(named);
            let Some(r) = found else {
                errors.push(format!(
                    "port `{}`: unknown resource `{res}`; {}",
                    port.name,
                    nearest(res, &res_names)
                ));
                continue;
            };
            let b = Bound {
                resource: r,
                scale: e.scale,
                offset: e.offset,
                invert: e.invert,
                threshold: e.threshold,
            };
            if is_input {
                check_input(&mut errors, port, &resources[r], &b);
                if ins[i].replace(b).is_some() {
                    errors.push(format!("input `{}` is bound twice", port.name));
                }
            } else {
                check_output(&mut errors, port, &resources[r], &b);
                if outs[i].replace(b).is_some() {
                    errors.push(format!("output `{}` is bound twice", port.name));
                }
            }
        }
    }
    shared_actuators(&mut errors, outputs, resources, &outs);
    for (ports, bound) in [(inputs, &ins), (outputs, &outs)] {
        for (p, b) in ports.iter().zip(bound) {
            if b.is_some() {
                continue;
            }
            // An array port none of whose elements is bound is reported once, at element 0.
            let array = crate::port::array_of(&p.name)
                .map(|base| (base, crate::port::array_elements(ports, base)))
                .filter(|(_, els)| els.len() > 1 && els.iter().all(|&k| bound[k].is_none()));
            match array {
                Some((base, els)) if crate::port::element_of(&p.name, base) == Some(0) => errors
                    .push(format!(
                        "port `{base}` (`{base}[0]` to `{base}[{}]`) is not bound to any resource",
                        els.len() - 1
                    )),
                Some(_) => {}
                None => errors.push(format!("port `{}` is not bound to any resource", p.name)),
            }
        }
    }
    if errors.is_empty() {
        Ok(Binding {
            inputs: ins.into_iter().flatten().collect(),
            outputs: outs.into_iter().flatten().collect(),
        })
    } else {
        Err(errors)
    }
}

/// The ports one entry binds, each with its resource: `(is_input, index, resource)`. A port or
/// an element takes one resource; a whole array port a list with one per element, in index
/// order. `None` (and an error) if the entry fits no port.
fn targets<'e>(
    errors: &mut Vec<String>,
    inputs: &[PortInfo],
    outputs: &[PortInfo],
    e: &'e BindEntry,
) -> Option<Vec<(bool, usize, &'e str)>> {
    let name = e.port.as_str();
    let exact = match inputs.iter().position(|p| p.name == name) {
        Some(i) => Some((true, i)),
        None => outputs
            .iter()
            .position(|p| p.name == name)
            .map(|j| (false, j)),
    };
    if let Some((is_input, i)) = exact {
        return match &e.resource {
            Resources::One(r) => Some(vec![(is_input, i, r.as_str())]),
            Resources::List(rs) => {
                let what = if crate::port::array_of(name).is_some() {
                    "one element of an array port"
                } else {
                    "a single port"
                };
                errors.push(format!(
                    "port `{name}` is {what}; `resource` must be one name, not a list of {}",
                    rs.len()
                ));
                None
            }
        };
    }
    let (is_input, elements) = match crate::port::array_elements(inputs, name) {
        els if !els.is_empty() => (true, els),
        _ => (false, crate::port::array_elements(outputs, name)),
    };
    let n = elements.len();
    if n == 0 {
        errors.push(format!(
            "unknown port `{name}`; {}",
            nearest_port(name, inputs, outputs)
        ));
        return None;
    }
    let dir = if is_input { "input" } else { "output" };
    match &e.resource {
        Resources::List(rs) if rs.len() == n => Some(
            elements
                .into_iter()
                .zip(rs)
                .map(|(i, r)| (is_input, i, r.as_str()))
                .collect(),
        ),
        Resources::List(rs) => {
            errors.push(format!(
                "{dir} `{name}` has {n} elements (`{name}[0]` to `{name}[{}]`) but `resource` lists {}: give one resource per element, in index order",
                n - 1,
                rs.len()
            ));
            None
        }
        Resources::One(r) => {
            errors.push(format!(
                "{dir} `{name}` is an array of {n} ports (`{name}[0]` to `{name}[{}]`); bind it to a list of {n} resources (`resource = [\"{r}\", ...]`) or bind each element (`port = \"{name}[0]\"`)",
                n - 1
            ));
            None
        }
    }
}

/// "did you mean" and the valid port names; an array port is listed once, as `hip[0..4]`.
fn nearest_port(name: &str, inputs: &[PortInfo], outputs: &[PortInfo]) -> String {
    let mut candidates: Vec<&str> = Vec::new();
    let mut valid: Vec<String> = Vec::new();
    for p in inputs.iter().chain(outputs) {
        candidates.push(&p.name);
        match crate::port::array_of(&p.name) {
            Some(base) if !candidates.contains(&base) => {
                candidates.push(base);
                let n = crate::port::array_elements(inputs, base)
                    .len()
                    .max(crate::port::array_elements(outputs, base).len());
                valid.push(format!("{base}[0..{n}]"));
            }
            Some(_) => {}
            None => valid.push(p.name.clone()),
        }
    }
    let mut s = match crate::suggest::closest(name, candidates) {
        Some(c) => format!("did you mean `{c}`? "),
        None => String::new(),
    };
    valid.sort_unstable();
    s.push_str(&format!("valid: {}", valid.join(", ")));
    s
}

/// The rules every binding obeys, however it was made (by [`bind`] or by hand): one bound
/// resource per port, of the right kind; finite transforms (`scale` finite and non-zero,
/// `offset` and `threshold` finite); units that agree; a port limit inside the actuator's; a
/// constant safe value inside the port's limit and, after the transform, inside the actuator's;
/// no actuator commanded by two outputs. [`crate::run::Runner::new`] refuses a binding that
/// breaks one.
pub fn check(
    inputs: &[PortInfo],
    outputs: &[PortInfo],
    resources: &[Resource],
    binding: &Binding,
) -> Vec<String> {
    let mut errors = Vec::new();
    if binding.inputs.len() != inputs.len() || binding.outputs.len() != outputs.len() {
        errors.push(format!(
            "the binding has {} inputs and {} outputs, the circuit {} and {}",
            binding.inputs.len(),
            binding.outputs.len(),
            inputs.len(),
            outputs.len()
        ));
        return errors;
    }
    let res = |b: &Bound| resources.get(b.resource);
    for (p, b) in inputs.iter().zip(&binding.inputs) {
        match res(b) {
            Some(r) => check_input(&mut errors, p, r, b),
            None => errors.push(format!("input `{}`: no resource {}", p.name, b.resource)),
        }
    }
    for (p, b) in outputs.iter().zip(&binding.outputs) {
        match res(b) {
            Some(r) => check_output(&mut errors, p, r, b),
            None => errors.push(format!("output `{}`: no resource {}", p.name, b.resource)),
        }
    }
    let outs: Vec<Option<Bound>> = binding.outputs.iter().cloned().map(Some).collect();
    shared_actuators(&mut errors, outputs, resources, &outs);
    errors
}

fn check_input(errors: &mut Vec<String>, p: &PortInfo, res: &Resource, b: &Bound) {
    if res.kind != ResourceKind::Sensor {
        errors.push(format!(
            "input `{}` is bound to `{}`, which is a command, not a sensor",
            p.name, res.name
        ));
    }
    if p.kind == PortKind::Bool && b.threshold.is_none() {
        errors.push(format!(
            "boolean input `{}` needs a `threshold` to turn `{}` into true/false",
            p.name, res.name
        ));
    }
    let finite = transform_check(errors, "input", &p.name, b);
    if let Some(th) = b.threshold.filter(|th| !th.is_finite()) {
        errors.push(format!(
            "input `{}`: `threshold` is {th}; it must be finite",
            p.name
        ));
    }
    if finite {
        unit_check(errors, &p.name, p.meta.unit.as_deref(), res, b);
    }
}

fn check_output(errors: &mut Vec<String>, p: &PortInfo, res: &Resource, b: &Bound) {
    match res.kind {
        ResourceKind::Sensor => errors.push(format!(
            "output `{}` is bound to `{}`, which is a sensor, not a command",
            p.name, res.name
        )),
        ResourceKind::Command(m) if p.meta.mode != CommandMode::None && m != p.meta.mode => errors
            .push(format!(
                "output `{}` commands {} but `{}` takes {}",
                p.name,
                p.meta.mode.name(),
                res.name,
                m.name()
            )),
        _ => {}
    }
    if b.threshold.is_some() {
        errors.push(format!(
            "output `{}`: `threshold` applies to inputs only",
            p.name
        ));
    }
    if !transform_check(errors, "output", &p.name, b) {
        return;
    }
    unit_check(errors, &p.name, p.meta.unit.as_deref(), res, b);
    let raw_range = |lo: f64, hi: f64| {
        let (a, c) = (b.to_raw(lo), b.to_raw(hi));
        (a.min(c), a.max(c))
    };
    if let (Some((lo, hi)), Some((alo, ahi))) = (p.meta.limit, res.limit) {
        let (rlo, rhi) = raw_range(lo, hi);
        if rlo < alo || rhi > ahi {
            errors.push(format!(
                "output `{}`: its limit {lo}..{hi} maps to {rlo}..{rhi}, wider than `{}`'s limit {alo}..{ahi}",
                p.name, res.name
            ));
        }
    }
    if let Some(v) = p.meta.safe.constant(p.meta.mode) {
        let what = match p.meta.safe {
            SafePolicy::Limp => format!("{v} (`safe limp`)"),
            _ => format!("{v}"),
        };
        if !v.is_finite() {
            errors.push(format!(
                "output `{}`: its safe value {what} is not finite",
                p.name
            ));
            return;
        }
        if let Some((lo, hi)) = p.meta.limit.filter(|&(lo, hi)| v < lo || v > hi) {
            errors.push(format!(
                "output `{}`: its safe value {what} is outside its limit {lo}..{hi}",
                p.name
            ));
        }
        let raw = b.to_raw(v);
        if !raw.is_finite() {
            errors.push(format!(
                "output `{}`: its safe value {what} maps to {raw}",
                p.name
            ));
        } else if let Some((alo, ahi)) = res.limit.filter(|&(lo, hi)| raw < lo || raw > hi) {
            errors.push(format!(
                "output `{}`: its safe value {what} maps to {raw}, outside `{}`'s limit {alo}..{ahi}",
                p.name, res.name
            ));
        }
    }
}

/// `scale` finite and non-zero, `offset` finite; false (and an error naming the port and the
/// field) otherwise.
fn transform_check(errors: &mut Vec<String>, dir: &str, port: &str, b: &Bound) -> bool {
    let mut ok = true;
    if !(b.scale.is_finite() && b.scale != 0.0) {
        errors.push(format!(
            "{dir} `{port}`: `scale` is {}; it must be finite and non-zero",
            b.scale
        ));
        ok = false;
    }
    if !b.offset.is_finite() {
        errors.push(format!(
            "{dir} `{port}`: `offset` is {}; it must be finite",
            b.offset
        ));
        ok = false;
    }
    ok
}

/// An actuator takes commands from one output port only.
fn shared_actuators(
    errors: &mut Vec<String>,
    outputs: &[PortInfo],
    resources: &[Resource],
    outs: &[Option<Bound>],
) {
    for (j, b) in outs.iter().enumerate() {
        let Some(b) = b else { continue };
        if let Some(first) = outs[..j]
            .iter()
            .position(|o| o.as_ref().is_some_and(|o| o.resource == b.resource))
        {
            let name = resources.get(b.resource).map_or("?", |r| r.name.as_str());
            errors.push(format!(
                "outputs `{}` and `{}` are both bound to `{name}`; an actuator takes commands from one port",
                outputs[first].name, outputs[j].name
            ));
        }
    }
}

fn unit_check(errors: &mut Vec<String>, port: &str, unit: Option<&str>, res: &Resource, b: &Bound) {
    // A scale other than 1 converts units on purpose; only an identity mapping must agree.
    if let (Some(u), Some(ru)) = (unit, res.unit.as_deref())
        && u != ru
        && b.scale == 1.0
        && b.offset == 0.0
    {
        errors.push(format!(
            "port `{port}` is in {u} but `{}` is in {ru}; give a `scale` to convert",
            res.name
        ));
    }
}
