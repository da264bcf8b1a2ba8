//! The meaning of every IR operator, in one place. The constant folder, the static evaluator
//! (parameters, initial values) and the interpreter all call these; the JIT emits the same IEEE
//! operations and calls the same `spinal_runtime::math` functions.

use spinal_runtime::math;

use crate::ir::{BinaryOp, Func, UnaryOp};

#[inline]
pub fn unary(op: UnaryOp, a: f64) -> f64 {
    match op {
        UnaryOp::Neg => -a,
        UnaryOp::Not => math::from_bool(!math::truth(a)),
    }
}

#[inline]
pub fn binary(op: BinaryOp, a: f64, b: f64) -> f64 {
    match op {
        BinaryOp::Add => a + b,
        BinaryOp::Sub => a - b,
        BinaryOp::Mul => a * b,
        BinaryOp::Div => a / b,
        BinaryOp::Rem => math::fmod(a, b),
        BinaryOp::Pow => math::pow(a, b),
        BinaryOp::Eq => math::from_bool(a == b),
        BinaryOp::Ne => math::from_bool(a != b),
        BinaryOp::Lt => math::from_bool(a < b),
        BinaryOp::Le => math::from_bool(a <= b),
        BinaryOp::Gt => math::from_bool(a > b),
        BinaryOp::Ge => math::from_bool(a >= b),
        BinaryOp::And => math::from_bool(math::truth(a) && math::truth(b)),
        BinaryOp::Or => math::from_bool(math::truth(a) || math::truth(b)),
    }
}

#[inline]
pub fn call1(f: Func, x: f64) -> f64 {
    match f {
        Func::Tanh => math::tanh(x),
        Func::Exp => math::exp(x),
        Func::Log => math::log(x),
        Func::Sqrt => math::sqrt(x),
        Func::Abs => math::abs(x),
        Func::Sin => math::sin(x),
        Func::Cos => math::cos(x),
        Func::Sigmoid => math::sigmoid(x),
        Func::Floor => math::floor(x),
        Func::Ceil => math::ceil(x),
        Func::Round => math::round(x),
        Func::Sinh => math::sinh(x),
        Func::Cosh => math::cosh(x),
        Func::Sign => math::sign(x),
        // Two-argument functions never reach here (the lowering checks arity).
        Func::Min | Func::Max | Func::Pow | Func::Atan2 | Func::Gauss => f64::NAN,
    }
}

#[inline]
pub fn call2(f: Func, a: f64, b: f64) -> f64 {
    match f {
        Func::Min => math::min(a, b),
        Func::Max => math::max(a, b),
        Func::Pow => math::pow(a, b),
        Func::Atan2 => math::atan2(a, b),
        Func::Gauss => math::gauss(a, b),
        _ => f64::NAN,
    }
}

#[inline]
pub fn select(c: f64, a: f64, b: f64) -> f64 {
    if math::truth(c) { a } else { b }
}
