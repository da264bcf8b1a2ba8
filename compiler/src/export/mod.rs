//! Artefacts for running a circuit without Spinal: an ahead-of-time object with its C header
//! (`spinal build`), the same functions as portable C (`spinal build --target c`, and the
//! `sources/` of an FMU), and the text of FMI 2.0 and 3.0 co-simulation units
//! (`spinal export-fmu`).
//!
//! Everything here is bytes and text; writing files, calling the C compiler and zipping live
//! in the CLI. The object comes from [`crate::codegen::object`], the one lowering the JIT uses.

pub mod c_names;
pub mod c_source;
pub mod fmi;
pub mod header;

use crate::check::Checked;
use crate::codegen::CodegenError;
use crate::codegen::object::{ObjectCode, Target, compile_object};
use crate::layout::Layout;

/// An object file, the C header that describes it, and the C file of the math functions it
/// imports.
pub struct Artefact {
    /// The symbol prefix and file stem (`quad4` → `quad4.o`, `quad4.h`, `quad4_step`).
    pub prefix: String,
    pub target: Target,
    pub object: ObjectCode,
    pub header: String,
    /// `spinal_math.c`: the imported `spinal_*` functions over the C library's libm.
    pub math_c: String,
    pub layout: Layout,
    pub param_defaults: Vec<f64>,
    /// Sub-stepped nodes with their own step: (index of the node's `dt` parameter, inner steps
    /// per step, path). The FMU refuses parameter values that change a node's step count.
    pub rates: Vec<(u32, u32, String)>,
    /// Every delay line's (head slot, length): a deserialised FMU state is checked against them.
    pub delays: Vec<(u32, u32)>,
    /// Delay lines declared as durations: (index of the `dt` parameter they count, seconds,
    /// length in steps, path). The FMU refuses a `dt` that changes a length.
    pub timed: Vec<(u32, f64, u32, String)>,
}

/// Compiles `checked` for `target`. `prefix` must be a C identifier ([`c_names::is_c_identifier`]);
/// `source` names the circuit's file in the header's comment.
pub fn build(
    checked: &Checked,
    target: Target,
    prefix: &str,
    source: &str,
) -> Result<Artefact, CodegenError> {
    if !c_names::is_c_identifier(prefix) {
        return Err(CodegenError(format!(
            "`{prefix}` is not a C identifier (letters, digits and `_`, not starting with a digit)"
        )));
    }
    let layout = Layout::new(checked, &[]);
    let object = compile_object(checked, &layout, target, prefix)?;
    let param_defaults = defaults(checked);
    let header = header::header(&header::HeaderInput {
        checked,
        layout: &layout,
        form: header::Form::Object(target),
        n_state: object.n_state,
        n_hoisted: object.n_hoisted,
        imports: &object.imports,
        prefix,
        source,
        param_defaults: &param_defaults,
    });
    let math_c = header::math_source(&object.imports);
    use cranelift_entity::EntityRef;
    let ir = checked.ir();
    let rates = ir
        .rates
        .iter()
        .filter(|r| r.dt.index() != 0)
        .map(|r| (r.dt.index() as u32, r.substeps, r.path.clone()))
        .collect();
    let delays = ir
        .delays
        .iter()
        .map(|(d, dl)| (layout.delay_head[d], dl.len))
        .collect();
    let timed = ir
        .delays
        .iter()
        .filter_map(|(d, dl)| {
            let (param, seconds) = crate::params::timed_delay(ir, d)?;
            Some((param as u32, seconds, dl.len, dl.path.clone()))
        })
        .collect();
    Ok(Artefact {
        rates,
        delays,
        timed,
        prefix: prefix.to_string(),
        target,
        object,
        header,
        math_c,
        layout,
        param_defaults,
    })
}

/// The portable C form of an artefact: `NAME.c`, its header `NAME.h` (the object's ABI, no
/// hoisted values) and `spinal_math.c`.
pub struct PortableC {
    pub prefix: String,
    pub c: String,
    pub header: String,
    pub math_c: String,
}

/// Writes `checked` as portable C. `prefix` must be a C identifier; `source` names the
/// circuit's file in the comments.
pub fn portable_c(
    checked: &Checked,
    prefix: &str,
    source: &str,
) -> Result<PortableC, CodegenError> {
    if !c_names::is_c_identifier(prefix) {
        return Err(CodegenError(format!(
            "`{prefix}` is not a C identifier (letters, digits and `_`, not starting with a digit)"
        )));
    }
    let layout = Layout::new(checked, &[]);
    let imports = crate::codegen::math::used_math(checked.ir());
    let param_defaults = defaults(checked);
    let header = header::header(&header::HeaderInput {
        checked,
        layout: &layout,
        form: header::Form::PortableC,
        n_state: layout.n_state,
        n_hoisted: 0,
        imports: &imports,
        prefix,
        source,
        param_defaults: &param_defaults,
    });
    Ok(PortableC {
        prefix: prefix.to_string(),
        c: c_source::c_source(checked, &layout, prefix, source),
        header,
        math_c: header::math_source(&imports),
    })
}

/// Every parameter's default value.
pub fn defaults(checked: &Checked) -> Vec<f64> {
    let n = checked.ir().params.len();
    let mut out = vec![0.0; n];
    crate::params::compute(checked, &vec![None; n], &mut out, &mut Vec::new());
    out
}

/// A C identifier from a circuit name, in snake case: `Quad4` → `quad4`, `KimuraQuadruped` →
/// `kimura_quadruped`, `AdaptiveSo2` → `adaptive_so2`, `SO2` → `so2`.
pub fn default_prefix(circuit_name: &str) -> String {
    let mut snake = String::new();
    let mut prev: Option<char> = None;
    for c in circuit_name.chars() {
        if c.is_ascii_uppercase()
            && prev.is_some_and(|p| p.is_ascii_lowercase() || p.is_ascii_digit())
        {
            snake.push('_');
        }
        snake.push(c.to_ascii_lowercase());
        prev = Some(c);
    }
    c_names::identifier(&snake)
}

#[cfg(test)]
mod tests {
    #[test]
    fn prefixes_are_snake_case() {
        assert_eq!(super::default_prefix("Quad4"), "quad4");
        assert_eq!(super::default_prefix("KimuraQuadruped"), "kimura_quadruped");
        assert_eq!(super::default_prefix("AdaptiveSo2"), "adaptive_so2");
        assert_eq!(super::default_prefix("SO2"), "so2");
        assert_eq!(super::default_prefix("Ring1000"), "ring1000");
    }
}
