//! `spinal test`: runs the `test` blocks of `.circuit` files, checks their `expect` lines with the
//! [`crate::measure`] helpers, and compares the recorded trace with a snapshot stored beside the
//! file (`snapshots/<file>__<test>.snap`, insta's format, so `cargo insta review` works too).
//!
//! Snapshots compare exactly by default (valid because traces are deterministic); a test may set
//! `tolerance abs X` or `tolerance rel X`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use spinal_grammar::ast::{self, TestSetting};
use spinal_grammar::{Code, Diagnostic, Span};
use spinal_runtime::Circuit;

use crate::expectation::{self, Check, MeasureUnit};
use crate::instance::{Backend, instantiate};
use crate::measure;
use crate::pipeline::CompiledTest;
use crate::trace::{self, InputPlan};

/// How a test's trace is compared with its snapshot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tolerance {
    Exact,
    Abs(f64),
    Rel(f64),
}

/// A test's settings, evaluated.
#[derive(Clone, Debug)]
pub struct Plan {
    pub steps: u64,
    pub every: Option<u64>,
    pub tolerance: Tolerance,
    pub expects: Vec<Expect>,
    pub inputs_csv: Option<PathBuf>,
    /// The harness's time step (its `dt` default): what `s`, `ms` and `Hz` convert with.
    pub dt: f64,
}

#[derive(Clone, Debug)]
pub struct Expect {
    pub measure: String,
    /// `first(rising(c))`: the event whose first step `first` measures.
    pub event: Option<Edge>,
    pub signals: Vec<String>,
    /// Window: steps `from..=to` (1-based). With neither, the second half of the run (the whole
    /// run for `first`); with only `to`, from step 1; with only `from`, to the end.
    pub from: Option<u64>,
    pub to: Option<u64>,
    pub check: Check,
    /// The unit the measure is compared in (a period in s or ms, a frequency in Hz).
    pub unit: Option<MeasureUnit>,
    pub text: String,
}

/// An edge of a signal read as a boolean (true when not 0): `rising` at step k when it is
/// false at step k-1 and true at step k, `falling` the reverse. The first recorded step (step 1)
/// is never an edge: nothing before it is recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edge {
    Rising,
    Falling,
}

impl Edge {
    fn name(self) -> &'static str {
        match self {
            Edge::Rising => "rising",
            Edge::Falling => "falling",
        }
    }
}

/// The measures `expect` knows, with how many signals each takes.
pub const MEASURES: &[(&str, usize)] = &[
    ("period", 1),
    ("frequency", 1),
    ("amplitude", 1),
    ("mean", 1),
    ("min", 1),
    ("max", 1),
    ("final", 1),
    ("exact_period", 1),
    ("lag", 2),
    ("correlation", 2),
    ("value", 1),
    ("first", 1),
];

/// Evaluates a constant setting expression (numbers, `pi` and arithmetic); an error names the
/// part that is not constant.
fn constant(e: &ast::Expr, what: &str) -> Result<f64, Diagnostic> {
    use ast::ExprKind as K;
    let not_constant = |span: Span, label: &str| {
        Diagnostic::error(Code::NotConstant, format!("{what} must be a number"), span)
            .with_label_text(label)
            .with_hint("test settings are numbers built from literals, `pi` and + - * / ^")
    };
    Ok(match &e.kind {
        K::Number(v) => *v,
        K::Unary {
            op: ast::UnaryOp::Neg,
            operand,
        } => -constant(operand, what)?,
        K::Binary { op, lhs, rhs } => {
            let (a, b) = (constant(lhs, what)?, constant(rhs, what)?);
            match op {
                ast::BinaryOp::Add => a + b,
                ast::BinaryOp::Sub => a - b,
                ast::BinaryOp::Mul => a * b,
                ast::BinaryOp::Div => a / b,
                ast::BinaryOp::Pow => a.powf(b),
                _ => return Err(not_constant(e.span, "not arithmetic")),
            }
        }
        K::Path(p) if p.segments.len() == 1 && p.segments[0].name.name == "pi" => {
            std::f64::consts::PI
        }
        K::Path(p) => {
            let name = p
                .segments
                .iter()
                .map(|s| s.name.name.as_str())
                .collect::<Vec<_>>()
                .join(".");
            return Err(Diagnostic::error(
                Code::UnknownName,
                format!("unknown name `{name}` in {what}"),
                e.span,
            )
            .with_label_text("not a number")
            .with_hint("test settings are numbers built from literals, `pi` and + - * / ^"));
        }
        _ => return Err(not_constant(e.span, "not a constant")),
    })
}

/// Checks and evaluates a test's settings against the harness's outputs.
pub fn plan(t: &CompiledTest, file: &Path) -> Result<Plan, Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let outputs: Vec<String> = t
        .compiled
        .checked
        .ir()
        .outputs
        .values()
        .map(|o| o.name.clone())
        .collect();
    let dt = {
        let ir = t.compiled.checked.ir();
        let mut params = vec![0.0; ir.params.len()];
        let mut scratch = vec![0.0; ir.exprs.len()];
        crate::params::compute(&t.compiled.checked, &[], &mut params, &mut scratch);
        params[0]
    };
    let mut plan = Plan {
        steps: 1000,
        every: None,
        tolerance: Tolerance::Exact,
        expects: Vec::new(),
        inputs_csv: None,
        dt,
    };
    let num = |e: &ast::Expr, what: &str, diags: &mut Vec<Diagnostic>| -> Option<f64> {
        match constant(e, what) {
            Ok(v) if v.is_finite() => Some(v),
            Ok(v) => {
                diags.push(
                    Diagnostic::error(Code::NotConstant, format!("{what} must be finite"), e.span)
                        .with_label_text(format!("is {v}")),
                );
                None
            }
            Err(d) => {
                diags.push(d);
                None
            }
        }
    };
    let count = |e: &ast::Expr, what: &str, diags: &mut Vec<Diagnostic>| -> Option<u64> {
        let v = num(e, what, diags)?;
        if v.fract() != 0.0 || !(1.0..=1e9).contains(&v) {
            diags.push(
                Diagnostic::error(
                    Code::BadIndex,
                    format!("{what} must be a whole number from 1 to 1e9"),
                    e.span,
                )
                .with_label_text("out of range"),
            );
            return None;
        }
        Some(v as u64)
    };
    for s in &t.test.settings {
        match s {
            TestSetting::Steps(e) => {
                plan.steps = count(e, "`steps`", &mut diags).unwrap_or(plan.steps)
            }
            TestSetting::Snapshot(Some(e), _) => {
                plan.every = count(e, "`snapshot every`", &mut diags)
            }
            TestSetting::Snapshot(None, _) => plan.every = Some(0),
            TestSetting::Tolerance { kind, value } => {
                let v = num(value, "a tolerance", &mut diags).unwrap_or(0.0);
                plan.tolerance = match kind.name.as_str() {
                    "abs" => Tolerance::Abs(v),
                    "rel" => Tolerance::Rel(v),
                    "exact" => Tolerance::Exact,
                    other => {
                        diags.push(
                            Diagnostic::error(
                                Code::BadSetting,
                                format!("unknown tolerance `{other}`"),
                                kind.span,
                            )
                            .with_hint("write `tolerance abs 1e-9` or `tolerance rel 1e-6`"),
                        );
                        Tolerance::Exact
                    }
                };
            }
            TestSetting::Inputs { path, .. } => {
                plan.inputs_csv = Some(crate::sources::relative_to(file, path))
            }
            TestSetting::Expect {
                measure,
                event,
                signals,
                from,
                to,
                at,
                range,
                range_units,
                equals,
                span,
            } => {
                let Some(&(_, arity)) = MEASURES.iter().find(|(m, _)| *m == measure.name) else {
                    let names: Vec<String> = MEASURES.iter().map(|(m, _)| m.to_string()).collect();
                    let mut d = Diagnostic::error(
                        Code::UnknownFunction,
                        format!("unknown measure `{}`", measure.name),
                        measure.span,
                    )
                    .with_label_text("not a measure");
                    if let Some(h) = crate::suggest::hint(&measure.name, "measures", &names) {
                        d = d.with_hint(h);
                    }
                    diags.push(d);
                    continue;
                };
                if signals.len() != arity {
                    diags.push(Diagnostic::error(
                        Code::Arity,
                        format!("`{}` takes {arity} signal(s)", measure.name),
                        *span,
                    ));
                    continue;
                }
                let other_signals = equals
                    .as_ref()
                    .and_then(|q| q.other.as_ref())
                    .map(|(_, sigs)| &sigs[..])
                    .unwrap_or(&[]);
                for sig in signals.iter().chain(other_signals) {
                    if !outputs.contains(&sig.name) {
                        let elements = outputs
                            .iter()
                            .filter(|o| spinal_runtime::port::element_of(o, &sig.name).is_some())
                            .count();
                        let mut d = Diagnostic::error(
                            Code::UnknownName,
                            format!("`{}` is not an output of the test", sig.name),
                            sig.span,
                        )
                        .with_label_text("not recorded");
                        if elements > 0 {
                            d = d.with_hint(format!(
                                "`{0}` is an array of {elements} outputs; measure one element, `{0}[0]` to `{0}[{1}]`",
                                sig.name,
                                elements - 1
                            ));
                        } else if let Some(h) = crate::suggest::hint(&sig.name, "outputs", &outputs)
                        {
                            d = d.with_hint(h);
                        }
                        diags.push(d.with_hint("expectations measure the test's `output`s"));
                    }
                }
                let edge = match event.as_ref().map(|e| e.name.as_str()) {
                    None => None,
                    Some("rising") => Some(Edge::Rising),
                    Some("falling") => Some(Edge::Falling),
                    Some(other) => {
                        let ev = event.as_ref().map_or(*span, |e| e.span);
                        diags.push(
                            Diagnostic::error(
                                Code::UnknownFunction,
                                format!("unknown event `{other}`"),
                                ev,
                            )
                            .with_label_text("not an event")
                            .with_hint("events are `rising(signal)` and `falling(signal)`"),
                        );
                        continue;
                    }
                };
                if (measure.name == "first") != edge.is_some() {
                    let msg = if edge.is_some() {
                        format!(
                            "`{}` measures a signal, not an event; only `first` takes `rising(...)` or `falling(...)`",
                            measure.name
                        )
                    } else {
                        "`first` measures an event: write `first(rising(signal))` or `first(falling(signal))`".to_string()
                    };
                    diags.push(Diagnostic::error(Code::Arity, msg, *span));
                    continue;
                }
                let Some((check, unit, rhs_text)) = expect_check(
                    &measure.name,
                    range,
                    range_units,
                    equals,
                    arity,
                    &mut diags,
                    &num,
                ) else {
                    continue;
                };
                let mut from = from.as_ref().and_then(|e| count(e, "`from`", &mut diags));
                let mut to = to.as_ref().and_then(|e| count(e, "`to`", &mut diags));
                if let Some(s) = at.as_ref().and_then(|e| count(e, "`at`", &mut diags)) {
                    (from, to) = (Some(s), Some(s));
                }
                if measure.name == "value" && (at.is_none() && (from.is_none() || from != to)) {
                    diags.push(
                        Diagnostic::error(
                            Code::Arity,
                            "`value` reads one step: write `value(x) at STEP`",
                            *span,
                        )
                        .with_hint("for the last step write `final(x)`"),
                    );
                    continue;
                }
                if let (Some(f), Some(t)) = (from, to)
                    && t < f
                {
                    diags.push(Diagnostic::error(
                        Code::BadIndex,
                        format!("the window ends (step {t}) before it starts (step {f})"),
                        *span,
                    ));
                    continue;
                }
                let sigs: Vec<String> = signals.iter().map(|s| s.name.clone()).collect();
                let args = match edge {
                    Some(e) => format!("{}({})", e.name(), sigs.join(", ")),
                    None => sigs.join(", "),
                };
                let window = match (at.is_some(), from, to) {
                    (true, Some(s), _) => format!(" at {s}"),
                    (_, f, t) => format!(
                        "{}{}",
                        f.map(|f| format!(" from {f}")).unwrap_or_default(),
                        t.map(|t| format!(" to {t}")).unwrap_or_default()
                    ),
                };
                let text = format!("{}({args}){window} {rhs_text}", measure.name);
                plan.expects.push(Expect {
                    measure: measure.name.clone(),
                    event: edge,
                    signals: sigs,
                    from,
                    to,
                    check,
                    unit,
                    text,
                });
            }
        }
    }
    if diags.is_empty() {
        Ok(plan)
    } else {
        Err(diags)
    }
}

/// Evaluates a setting's number, or pushes the diagnostic that says why it cannot.
type NumberOf = dyn Fn(&ast::Expr, &str, &mut Vec<Diagnostic>) -> Option<f64>;

/// The check of one `expect` line, its unit, and how it reads (`in 0.9s..1.1s`,
/// `== period(b) within 1%`); `None` after a diagnostic.
fn expect_check(
    measure: &str,
    range: &Option<ast::Range>,
    units: &[Option<ast::Ident>; 2],
    equals: &Option<ast::ExpectEquals>,
    arity: usize,
    diags: &mut Vec<Diagnostic>,
    num: &NumberOf,
) -> Option<(Check, Option<MeasureUnit>, String)> {
    let unit_of = |u: &Option<ast::Ident>, diags: &mut Vec<Diagnostic>| match u {
        None => Some(None),
        Some(u) => match MeasureUnit::parse(measure, u) {
            Ok(m) => Some(Some(m)),
            Err(d) => {
                diags.push(d);
                None
            }
        },
    };
    let u_name = |u: Option<MeasureUnit>| u.map_or("", MeasureUnit::name);
    if let Some(r) = range {
        let lo = num(&r.start, "a bound", diags).unwrap_or(0.0);
        let hi = num(&r.end, "a bound", diags).unwrap_or(0.0);
        let (a, b) = (unit_of(&units[0], diags)?, unit_of(&units[1], diags)?);
        if let (Some(x), Some(y)) = (a, b)
            && x != y
        {
            diags.push(
                Diagnostic::error(
                    Code::UnitMismatch,
                    format!("the bounds are in `{}` and `{}`", x.name(), y.name()),
                    r.span,
                )
                .with_label_text("two units")
                .with_hint("write both bounds in one unit"),
            );
            return None;
        }
        let unit = a.or(b);
        let text = format!("in {lo:?}{0}..{hi:?}{0}", u_name(unit));
        return Some((Check::Range { lo, hi }, unit, text));
    }
    let q = equals.as_ref()?;
    let tol = num(&q.within, "a tolerance", diags)?;
    if tol < 0.0 {
        diags.push(
            Diagnostic::error(
                Code::NotConstant,
                "a tolerance is never negative",
                q.within.span,
            )
            .with_label_text(format!("is {tol}")),
        );
        return None;
    }
    let pct = if q.percent { "%" } else { "" };
    if let Some((m, sigs)) = &q.other {
        if m.name != measure || sigs.len() != arity {
            diags.push(
                Diagnostic::error(
                    Code::Arity,
                    format!(
                        "`{measure}` can be compared with another `{measure}`, not with `{}`",
                        m.name
                    ),
                    m.span,
                )
                .with_label_text("another measure")
                .with_hint(format!(
                    "e.g. `expect {measure}(a) == {measure}(b) within 1%`"
                )),
            );
            return None;
        }
        let names: Vec<String> = sigs.iter().map(|s| s.name.clone()).collect();
        let text = format!("== {}({}) within {tol:?}{pct}", m.name, names.join(", "));
        let check = Check::Equals {
            other: Some(names),
            value: 0.0,
            tol,
            percent: q.percent,
        };
        return Some((check, None, text));
    }
    let (e, u) = q.value.as_ref()?;
    let value = num(e, "a value", diags)?;
    let unit = unit_of(u, diags)?;
    let text = format!("== {value:?}{} within {tol:?}{pct}", u_name(unit));
    let check = Check::Equals {
        other: None,
        value,
        tol,
        percent: q.percent,
    };
    Some((check, unit, text))
}

/// The result of one test.
#[derive(Debug, Default)]
pub struct Outcome {
    pub failures: Vec<String>,
    pub notes: Vec<String>,
}

/// Measures an expectation on the recorded columns (samples from `from`, default: the second
/// half of the run; `final` is the last sample). An error says why the measure is undefined,
/// naming the signal.
fn measure_value(e: &Expect, names: &[String], rows: &[Vec<f64>]) -> Result<f64, String> {
    let col = |name: &str| -> Vec<f64> {
        let k = names.iter().position(|n| n == name).unwrap_or(0);
        rows.iter().map(|r| r[k]).collect()
    };
    let start = match (e.from, e.to) {
        (Some(f), _) => (f as usize).saturating_sub(1),
        (None, Some(_)) => 0,
        (None, None) if e.measure == "first" => 0,
        (None, None) => rows.len() / 2,
    }
    .min(rows.len());
    let end = e.to.map_or(rows.len(), |t| (t as usize).min(rows.len()));
    if start >= end {
        return Err(format!(
            "no samples in the window (steps {}..={}; the run has {} steps)",
            start + 1,
            e.to.unwrap_or(rows.len() as u64),
            rows.len()
        ));
    }
    let full = col(&e.signals[0]);
    let a = &full[start..end];
    let named = |r: Result<f64, measure::MeasureError>| {
        r.map_err(|err| match &err {
            measure::MeasureError::Constant { signal, .. }
            | measure::MeasureError::TooFewCycles { signal, .. } => {
                format!("`{}`: {err}", e.signals[*signal])
            }
            _ => err.to_string(),
        })
    };
    Ok(match e.measure.as_str() {
        "period" => named(measure::period(a))?,
        "frequency" => named(measure::frequency(a))?,
        "amplitude" => measure::amplitude(a),
        "mean" => measure::mean(a),
        "min" => a.iter().copied().fold(f64::INFINITY, f64::min),
        "max" => a.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        "final" | "value" => a[a.len() - 1],
        "first" => {
            let edge = e.event.unwrap_or(Edge::Rising);
            let truth = |k: usize| full[k] != 0.0;
            let step = (start.max(1)..end).find(|&k| match edge {
                Edge::Rising => !truth(k - 1) && truth(k),
                Edge::Falling => truth(k - 1) && !truth(k),
            });
            match step {
                Some(k) => (k + 1) as f64,
                None => {
                    return Err(format!(
                        "`{}` never {} in steps {}..={end}",
                        e.signals[0],
                        if edge == Edge::Rising {
                            "rises"
                        } else {
                            "falls"
                        },
                        start + 1
                    ));
                }
            }
        }
        "exact_period" => measure::exact_period(a, 400.min(a.len() / 2), a.len() / 2, 1e-9)
            .ok_or_else(|| "no exact period up to 400 steps".to_string())?
            as f64,
        "lag" | "correlation" => {
            let b = col(&e.signals[1]);
            let b = &b[start..end];
            if e.measure == "lag" {
                // On the circle, read in (−0.5, 0.5]: a lag of −0.01 is not 0.99.
                let l = named(measure::phase_lag(a, b))?;
                if l > 0.5 { l - 1.0 } else { l }
            } else {
                named(measure::correlation(a, b))?
            }
        }
        other => return Err(format!("unknown measure `{other}`")),
    })
}

/// Where the snapshot of test `name` of `file` lives.
pub fn snapshot_path(file: &Path, name: &str) -> PathBuf {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    file.parent()
        .unwrap_or(Path::new(""))
        .join("snapshots")
        .join(format!("{stem}__{name}.snap"))
}

/// The text of a snapshot file (an insta-format header, then the body).
pub fn snapshot_text(file: &Path, name: &str, body: &str) -> String {
    format!(
        "---\nsource: {}\nexpression: \"test {name}\"\nsnapshot_kind: text\n---\n{body}",
        file.display()
    )
}

/// The body of a stored snapshot (after insta's header).
fn snapshot_body(text: &str) -> &str {
    match text
        .strip_prefix("---\n")
        .and_then(|r| r.find("\n---\n").map(|i| &r[i + 5..]))
    {
        Some(b) => b,
        None => text,
    }
}

/// First difference between two CSV traces, in words.
pub fn diff(expected: &str, actual: &str, tol: Tolerance) -> Option<String> {
    let (e, a): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), actual.lines().collect());
    if e.first() != a.first() {
        return Some(format!(
            "the columns differ: expected `{}`, actual `{}`",
            e.first().unwrap_or(&""),
            a.first().unwrap_or(&"")
        ));
    }
    let header: Vec<&str> = e
        .first()
        .map(|h| h.split(',').collect())
        .unwrap_or_default();
    for (i, (le, la)) in e.iter().zip(&a).enumerate().skip(1) {
        if le == la {
            continue;
        }
        let (fe, fa): (Vec<&str>, Vec<&str>) = (le.split(',').collect(), la.split(',').collect());
        for (k, (ve, va)) in fe.iter().zip(&fa).enumerate() {
            if ve == va {
                continue;
            }
            let close = match (tol, ve.parse::<f64>(), va.parse::<f64>()) {
                (Tolerance::Abs(t), Ok(x), Ok(y)) => (x - y).abs() <= t,
                (Tolerance::Rel(t), Ok(x), Ok(y)) => (x - y).abs() <= t * x.abs().max(y.abs()),
                _ => false,
            };
            if !close {
                let step = fe.first().unwrap_or(&"?");
                let col = header.get(k).unwrap_or(&"?");
                return Some(format!(
                    "first difference at step {step} (line {}), column `{col}`: expected {ve}, actual {va}",
                    i + 1
                ));
            }
        }
    }
    if e.len() != a.len() {
        return Some(format!(
            "expected {} rows, actual {}",
            e.len() - 1,
            a.len() - 1
        ));
    }
    None
}

/// What running a test produced: the expectation results and the snapshot body it records.
#[derive(Debug, Default)]
pub struct Ran {
    pub outcome: Outcome,
    /// The trace rows the snapshot keeps (`None` with `snapshot none` or when the run failed).
    pub snapshot: Option<String>,
}

/// Runs one compiled test with its plan; `input_rows` are the parsed rows of the plan's input
/// CSV (read by the caller, see [`trace::parse_inputs_csv`]). Compares nothing with files: the
/// caller holds the stored snapshot (see [`compare_snapshot`]).
pub fn run(
    t: &CompiledTest,
    plan: &Plan,
    backend: Backend,
    input_rows: Option<Vec<Vec<(usize, f64)>>>,
) -> Ran {
    let mut out = Outcome::default();
    let mut c: Box<dyn Circuit> =
        match instantiate(&t.compiled.sources, &t.compiled.checked, &[], backend) {
            Ok(c) => c,
            Err(e) => {
                out.failures.push(e.to_string());
                return Ran {
                    outcome: out,
                    snapshot: None,
                };
            }
        };
    let mut plan_inputs = InputPlan::defaults(c.as_ref());
    if let Some(rows) = input_rows {
        plan_inputs.rows = rows;
    }
    let mut buf = Vec::new();
    if let Err(e) = trace::run(c.as_mut(), plan.steps, &plan_inputs, &mut buf) {
        out.failures.push(e.to_string());
        return Ran {
            outcome: out,
            snapshot: None,
        };
    }
    let csv = String::from_utf8_lossy(&buf).into_owned();
    let table = match spinal_runtime::csv::parse(&csv, "trace") {
        Ok(t) => t,
        Err(e) => {
            out.failures.push(e);
            return Ran {
                outcome: out,
                snapshot: None,
            };
        }
    };
    let names: Vec<String> = table.header.iter().skip(2).cloned().collect();
    let rows: Vec<Vec<f64>> = table.rows.iter().map(|r| r[2..].to_vec()).collect();
    for e in &plan.expects {
        let in_unit = |v: f64| e.unit.map_or(v, |u| u.from_steps(v, plan.dt));
        let measured = measure_value(e, &names, &rows).map(in_unit);
        let other = match &e.check {
            Check::Equals {
                other: Some(sigs), ..
            } => {
                let o = Expect {
                    signals: sigs.clone(),
                    ..e.clone()
                };
                Some(measure_value(&o, &names, &rows).map(in_unit))
            }
            _ => None,
        };
        let show = expectation::show;
        match (measured, other) {
            (Err(why), _) | (_, Some(Err(why))) => out
                .failures
                .push(format!("expect {}: cannot be measured: {why}", e.text)),
            (Ok(v), rhs) => {
                let rhs = rhs.and_then(Result::ok);
                let against = rhs
                    .map(|r| format!(" against {}", show(r)))
                    .unwrap_or_default();
                if expectation::passes(&e.check, &e.measure, v, rhs) {
                    out.notes.push(format!("{} = {}{against}", e.text, show(v)));
                } else {
                    out.failures
                        .push(format!("expect {}: measured {}{against}", e.text, show(v)));
                }
            }
        }
    }
    let every = plan.every.unwrap_or_else(|| (plan.steps / 100).max(1));
    if every == 0 {
        return Ran {
            outcome: out,
            snapshot: None,
        };
    }
    let mut body = String::new();
    for (i, l) in csv.lines().enumerate() {
        if i == 0 || (i as u64).is_multiple_of(every) || i as u64 == plan.steps {
            let _ = writeln!(body, "{l}");
        }
    }
    Ran {
        outcome: out,
        snapshot: Some(body),
    }
}

/// How a recorded snapshot body compares with the stored snapshot file's text.
#[derive(Debug, PartialEq)]
pub enum SnapshotVerdict {
    /// Equal within the test's tolerance.
    Same,
    /// No stored snapshot.
    Missing,
    /// Different: a readable description of the first difference.
    Differs(String),
}

/// Compares a recorded body with the stored file text (insta format, header included).
pub fn compare_snapshot(stored: Option<&str>, body: &str, tol: Tolerance) -> SnapshotVerdict {
    match stored {
        None => SnapshotVerdict::Missing,
        Some(s) => match diff(snapshot_body(s), body, tol) {
            None => SnapshotVerdict::Same,
            Some(d) => SnapshotVerdict::Differs(d),
        },
    }
}

/// Whether a stored snapshot file holds exactly `body` (`--accept` rewrites only changed files).
pub fn snapshot_unchanged(stored: Option<&str>, body: &str) -> bool {
    stored.map(snapshot_body) == Some(body)
}
