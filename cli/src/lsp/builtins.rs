//! The built-in functions as the editor shows them: the completion list and the hover text of
//! each (its signature and what it computes, as docs/language.md defines it).

/// (name, signature, what it computes).
const BUILTINS: &[(&str, &str, &str)] = &[
    ("tanh", "tanh(x)", "hyperbolic tangent"),
    ("exp", "exp(x)", "e to the power x"),
    ("log", "log(x)", "natural logarithm (NaN below 0)"),
    ("sqrt", "sqrt(x)", "square root (NaN below 0)"),
    ("abs", "abs(x)", "absolute value"),
    ("sin", "sin(x)", "sine of x radians"),
    ("cos", "cos(x)", "cosine of x radians"),
    ("sigmoid", "sigmoid(x)", "1 / (1 + exp(-x))"),
    ("floor", "floor(x)", "largest integer ≤ x"),
    ("ceil", "ceil(x)", "smallest integer ≥ x"),
    (
        "round",
        "round(x)",
        "nearest integer, halves away from zero",
    ),
    ("sinh", "sinh(x)", "hyperbolic sine"),
    ("cosh", "cosh(x)", "hyperbolic cosine"),
    (
        "sign",
        "sign(x)",
        "1 or -1 by the sign of x; a zero (of either sign) or NaN as it is",
    ),
    (
        "atan2",
        "atan2(y, x)",
        "the angle of the point (x, y), in (-π, π]",
    ),
    ("min", "min(a, b)", "if a < b then a else b"),
    ("max", "max(a, b)", "if a > b then a else b"),
    ("pow", "pow(a, b)", "a to the power b (also `a ^ b`)"),
    ("clamp", "clamp(x, lo, hi)", "min(max(x, lo), hi)"),
    (
        "sum",
        "sum(j in 0..N: expr)",
        "the terms for j = 0 .. N-1, added left to right",
    ),
    (
        "rising",
        "rising(c)",
        "true in the step in which c is true and was false one step earlier (an output sees an input's edge in the tick it arrives)",
    ),
    (
        "falling",
        "falling(c)",
        "true in the step in which c is false and was true one step earlier",
    ),
    (
        "latch",
        "latch(set, reset)",
        "a flip-flop: true from a step `set` holds until one `reset` holds; `set` wins when both do",
    ),
    (
        "since",
        "since(c)",
        "seconds since c was last true (0 while it holds)",
    ),
    (
        "pulse",
        "pulse(c, T)",
        "true for max(1, round(T / dt)) steps from a rising edge of c (not re-triggered while it runs); T in seconds, from constants and parameters",
    ),
    (
        "deriv",
        "deriv(x)",
        "the backward difference (x - x one step earlier) / dt, 0 in the first step; x's unit per second",
    ),
    (
        "noise",
        "noise(sigma)",
        "a Gaussian sample of standard deviation sigma each step, from the root parameter `noise_seed`",
    ),
    (
        "ou",
        "ou(tau, sigma)",
        "an Ornstein–Uhlenbeck process of time constant tau (s) and stationary deviation sigma, discretised exactly",
    ),
    (
        "load",
        "load(\"w.csv\")",
        "a parameter array's values read at compile time from a file (numbers separated by commas or whitespace, `#` comments), relative to the circuit",
    ),
];

/// Every built-in's name, for completion.
pub(super) fn names() -> impl Iterator<Item = &'static str> {
    BUILTINS.iter().map(|b| b.0)
}

/// The hover text of built-in `name`: its signature, then what it computes.
pub(super) fn hover(name: &str) -> Option<String> {
    let (_, sig, what) = BUILTINS.iter().find(|b| b.0 == name)?;
    Some(format!("```spinal\n{sig}\n```\n(built-in) {what}"))
}
