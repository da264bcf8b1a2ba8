//! Binding circuit ports to hardware resources by name, once, at start-up. Every problem is
//! found before anything moves, and reported with the nearest valid names.

use crate::hal::{Resource, ResourceKind};
use crate::port::CommandMode;
use crate::{PortInfo, PortKind};

/// One line of a binding manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct BindEntry {
    pub port: String,
    pub resource: String,
    pub scale: f64,
    pub offset: f64,
    pub invert: bool,
    /// Inputs only: the port reads 1 when the raw value is above this, else 0.
    pub threshold: Option<f64>,
}

impl BindEntry {
    pub fn new(port: &str, resource: &str) -> BindEntry {
        BindEntry {
            port: port.into(),
            resource: resource.into(),
            scale: 1.0,
            offset: 0.0,
            invert: false,
            threshold: None,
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
    s.push_str(&format!("valid: {}", sorted.join(", ")));
    s
}

/// Resolves `entries` against the circuit's ports and the hardware's resources.
pub fn bind(
    inputs: &[PortInfo],
    outputs: &[PortInfo],
    resources: &[Resource],
    entries: &[BindEntry],
) -> Result<Binding, Vec<String>> {
    let mut errors = Vec::new();
    let mut ins: Vec<Option<Bound>> = vec![None; inputs.len()];
    let mut outs: Vec<Option<Bound>> = vec![None; outputs.len()];
    let port_names: Vec<&str> = inputs
        .iter()
        .chain(outputs)
        .map(|p| p.name.as_str())
        .collect();
    let res_names: Vec<&str> = resources.iter().map(|r| r.name.as_str()).collect();
    for e in entries {
        let Some(r) = resources.iter().position(|r| r.name == e.resource) else {
            errors.push(format!(
                "port `{}`: unknown resource `{}`; {}",
                e.port,
                e.resource,
                nearest(&e.resource, &res_names)
            ));
            continue;
        };
        let res = &resources[r];
        let b = Bound {
            resource: r,
            scale: e.scale,
            offset: e.offset,
            invert: e.invert,
            threshold: e.threshold,
        };
        if let Some(i) = inputs.iter().position(|p| p.name == e.port) {
            let p = &inputs[i];
            if res.kind != ResourceKind::Sensor {
                errors.push(format!(
                    "input `{}` is bound to `{}`, which is a command, not a sensor",
                    p.name, res.name
                ));
            }
            if p.kind == PortKind::Bool && e.threshold.is_none() {
                errors.push(format!(
                    "boolean input `{}` needs a `threshold` to turn `{}` into true/false",
                    p.name, res.name
                ));
            }
            unit_check(&mut errors, &p.name, p.meta.unit.as_deref(), res, e);
            if ins[i].replace(b).is_some() {
                errors.push(format!("input `{}` is bound twice", p.name));
            }
        } else if let Some(j) = outputs.iter().position(|p| p.name == e.port) {
            let p = &outputs[j];
            match res.kind {
                ResourceKind::Sensor => errors.push(format!(
                    "output `{}` is bound to `{}`, which is a sensor, not a command",
                    p.name, res.name
                )),
                ResourceKind::Command(m)
                    if p.meta.mode != CommandMode::None && m != p.meta.mode =>
                {
                    errors.push(format!(
                        "output `{}` commands {} but `{}` takes {}",
                        p.name,
                        p.meta.mode.name(),
                        res.name,
                        m.name()
                    ))
                }
                _ => {}
            }
            unit_check(&mut errors, &p.name, p.meta.unit.as_deref(), res, e);
            if let (Some((lo, hi)), Some((alo, ahi))) = (p.meta.limit, res.limit) {
                let (rlo, rhi) = (
                    b.to_raw(lo).min(b.to_raw(hi)),
                    b.to_raw(lo).max(b.to_raw(hi)),
                );
                if rlo < alo || rhi > ahi {
                    errors.push(format!(
                        "output `{}`: its limit {lo}..{hi} maps to {rlo}..{rhi}, wider than `{}`'s limit {alo}..{ahi}",
                        p.name, res.name
                    ));
                }
            }
            if outs[j].replace(b).is_some() {
                errors.push(format!("output `{}` is bound twice", p.name));
            }
        } else {
            errors.push(format!(
                "unknown port `{}`; {}",
                e.port,
                nearest(&e.port, &port_names)
            ));
        }
    }
    for (p, b) in inputs.iter().zip(&ins).chain(outputs.iter().zip(&outs)) {
        if b.is_none() {
            errors.push(format!("port `{}` is not bound to any resource", p.name));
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

fn unit_check(
    errors: &mut Vec<String>,
    port: &str,
    unit: Option<&str>,
    res: &Resource,
    e: &BindEntry,
) {
    // A scale other than 1 converts units on purpose; only an identity mapping must agree.
    if let (Some(u), Some(ru)) = (unit, res.unit.as_deref()) {
        if u != ru && e.scale == 1.0 && e.offset == 0.0 {
            errors.push(format!(
                "port `{port}` is in {u} but `{}` is in {ru}; give a `scale` to convert",
                res.name
            ));
        }
    }
}
