//! The pinned math functions the generated code imports: names, arities, host addresses.

use std::collections::HashMap;

use cranelift_codegen::ir::{self};

use crate::ir::{BinaryOp, ExprKind, FlatCircuit, Func};

/// Imported math functions, in the order of [`MATH_IMPORTS`].
pub(super) struct MathRefs {
    pub refs: HashMap<&'static str, ir::FuncRef>,
}

/// Symbol name, arity and address of every pinned math function the generated code may call.
pub(super) const MATH_IMPORTS: &[(&str, usize)] = &[
    ("spinal_tanh", 1),
    ("spinal_exp", 1),
    ("spinal_log", 1),
    ("spinal_sin", 1),
    ("spinal_cos", 1),
    ("spinal_sigmoid", 1),
    ("spinal_round", 1),
    ("spinal_sinh", 1),
    ("spinal_cosh", 1),
    ("spinal_sign", 1),
    ("spinal_pow", 2),
    ("spinal_atan2", 2),
    ("spinal_fmod", 2),
    ("spinal_gauss", 2),
];

pub(super) fn math_address(name: &str) -> *const u8 {
    use spinal_runtime::math as m;
    match name {
        "spinal_tanh" => m::tanh as *const u8,
        "spinal_exp" => m::exp as *const u8,
        "spinal_log" => m::log as *const u8,
        "spinal_sin" => m::sin as *const u8,
        "spinal_cos" => m::cos as *const u8,
        "spinal_sigmoid" => m::sigmoid as *const u8,
        "spinal_round" => m::round as *const u8,
        "spinal_sinh" => m::sinh as *const u8,
        "spinal_cosh" => m::cosh as *const u8,
        "spinal_sign" => m::sign as *const u8,
        "spinal_atan2" => m::atan2 as *const u8,
        "spinal_pow" => m::pow as *const u8,
        "spinal_fmod" => m::fmod as *const u8,
        "spinal_gauss" => m::gauss as *const u8,
        other => unreachable!("`{other}` is not in MATH_IMPORTS"),
    }
}

/// The math imports the circuit's expressions call.
pub(crate) fn used_math(ir: &FlatCircuit) -> Vec<&'static str> {
    let mut used = Vec::new();
    for x in ir.exprs.values() {
        let name = match x.kind {
            ExprKind::Call1 { func, .. } => match func {
                Func::Tanh => "spinal_tanh",
                Func::Exp => "spinal_exp",
                Func::Log => "spinal_log",
                Func::Sin => "spinal_sin",
                Func::Cos => "spinal_cos",
                Func::Sigmoid => "spinal_sigmoid",
                Func::Round => "spinal_round",
                Func::Sinh => "spinal_sinh",
                Func::Cosh => "spinal_cosh",
                Func::Sign => "spinal_sign",
                _ => continue,
            },
            ExprKind::Call2 {
                func: Func::Atan2, ..
            } => "spinal_atan2",
            ExprKind::Call2 {
                func: Func::Gauss, ..
            } => "spinal_gauss",
            ExprKind::Call2 {
                func: Func::Pow, ..
            }
            | ExprKind::Binary {
                op: BinaryOp::Pow, ..
            } => "spinal_pow",
            ExprKind::Binary {
                op: BinaryOp::Rem, ..
            } => "spinal_fmod",
            _ => continue,
        };
        if !used.contains(&name) {
            used.push(name);
        }
    }
    used
}
