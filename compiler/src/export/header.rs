//! The C header of an ahead-of-time artefact, and the C file of the math functions it imports.
//!
//! ABI (all `extern "C"`, every value a `double`):
//! * `NAME_prepare(NAME_params *p)`: each parameter whose `pinned` byte is 0 gets its default
//!   (defaults may depend on other parameters, evaluated in dependency order); then the
//!   hoisted values after the parameters are computed. Call after any parameter change.
//! * `NAME_init(NAME_state *s, const NAME_params *p)`: the initial state.
//! * `NAME_step(NAME_state *s, const double *inputs, double *outputs, const NAME_params *p)`:
//!   one step of `dt = p->value[0]` seconds.
//! * `NAME_outputs(...)`, same arguments: the outputs of the current state, without a step.
//! * `NAME_run(NAME_state *s, const double *inputs, size_t in_stride, double *trace,
//!   const NAME_params *p, size_t steps)`: `steps` steps in one call (`codegen::run`), step `k`
//!   reading `inputs + k * in_stride` and writing `trace + k * NAME_N_OUTPUTS`; 1 when a step
//!   may have held a non-finite state or output, else 0.

use std::fmt::Write as _;

use spinal_runtime::{CommandMode, PortInfo, PortKind, SafePolicy};

use crate::check::Checked;
use crate::codegen::object::Target;
use crate::layout::Layout;

use super::c_names::{comment, double, identifier, string};

/// What the header describes: an object for one machine, or the portable C of `NAME.c`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    Object(Target),
    PortableC,
}

pub struct HeaderInput<'a> {
    pub checked: &'a Checked,
    pub layout: &'a Layout,
    pub form: Form,
    /// State slots (the layout's, then the object's loop scratch).
    pub n_state: usize,
    /// Values `prepare` computes after the parameters.
    pub n_hoisted: usize,
    /// The `spinal_*` math functions the code calls.
    pub imports: &'a [&'static str],
    pub prefix: &'a str,
    pub source: &'a str,
    pub param_defaults: &'a [f64],
}

/// The header text (`NAME.h`).
pub fn header(h: &HeaderInput<'_>) -> String {
    let ir = h.checked.ir();
    let p = h.prefix;
    let up = p.to_uppercase();
    let mut s = String::new();
    let imports = if h.imports.is_empty() {
        "none (no math library needed)".to_string()
    } else {
        h.imports.join(", ")
    };
    let (what, target, build) = match h.form {
        Form::Object(t) => (
            format!("compiled ahead of time for {} Linux", t.name()),
            t.name(),
            format!("Link {p}.o with your program."),
        ),
        Form::PortableC => (
            "as portable C (C99)".to_string(),
            "c",
            format!(
                "Compile {p}.c with your program (any C99 compiler; the file turns floating-point\n \
                 * contraction off and refuses -ffast-math)."
            ),
        ),
    };
    let _ = write!(
        s,
        "/* {p}.h: circuit {name} of {source}, {what} by spinal {ver}.
 * Generated; do not edit. Rebuild with `spinal build {source} --target {target}`.
 *
 * {build} It calls these math functions: {imports}.
 * spinal_math.c defines them over the C library's libm (link with -lm); results can then
 * differ from the interpreter's pinned math in the last bit (docs/deploy.md gives the measured
 * difference). Circuits without these functions match the interpreter bit for bit.
 *
 * Use:
 *     {p}_params p;
 *     {p}_state s;
 *     double in[{up}_N_INPUTS + 1], out[{up}_N_OUTPUTS + 1];
 *     {p}_defaults(&p);              // every parameter at its default
 *     // {p}_set_param(&p, i, v);    // pin parameter i (defaults that depend on it follow)
 *     {p}_init(&s, &p);
 *     for (;;) {{                     // every p.value[0] = dt seconds:
 *         // in[k] = ...;            // inputs, in the order of {p}_input_ports
 *         {p}_step(&s, in, out, &p);
 *         // if ({p}_guard_outputs(out) >= 0) -> send the ports' safe commands instead
 *     }}
 *
 * The step computes commands; enforcing limits and safe states is the calling loop's job
 * ({p}_guard_outputs and the port tables give what it needs). Functions are reentrant: every
 * instance is its own {p}_state; a {p}_params may be shared. The inputs, outputs, state and
 * parameter buffers of one call must not overlap.
 */
#ifndef SPINAL_{up}_H
#define SPINAL_{up}_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#ifdef __cplusplus
extern \"C\" {{
#endif

",
        name = comment(&ir.name),
        source = comment(h.source),
        ver = env!("CARGO_PKG_VERSION"),
    );
    s.push_str(TYPES);
    let hash = spinal_runtime::schema_hash(&h.layout.inputs, &h.layout.outputs);
    let dt = h.param_defaults.first().copied().unwrap_or(f64::NAN);
    let _ = write!(
        s,
        "
/* Port layout hash (spinal_runtime::schema_hash): names, kinds and units of the ports. */
#define {up}_SCHEMA_HASH {hash:#018x}ULL
/* Default step (seconds), parameter 0. */
#define {up}_DT {dt}
#define {up}_N_STATE {ns}
#define {up}_N_PARAMS {np}
#define {up}_N_HOISTED {nh}
#define {up}_N_INPUTS {ni}
#define {up}_N_OUTPUTS {nout}

/* The whole state of one instance (states, delay lines, scratch), opaque to the caller. */
typedef struct {p}_state {{
    double slot[{up}_N_STATE];
}} {p}_state;

/* Parameter values, the values derived from them, and which parameters the caller pinned. */
typedef struct {p}_params {{
    double value[{up}_N_PARAMS + {up}_N_HOISTED];
    unsigned char pinned[{up}_N_PARAMS];
}} {p}_params;

void {p}_prepare({p}_params *p);
void {p}_init({p}_state *s, const {p}_params *p);
void {p}_step({p}_state *s, const double *inputs, double *outputs, const {p}_params *p);
/* The outputs of the current state and inputs, without stepping (as after the last step). */
void {p}_outputs(const {p}_state *s, const double *inputs, double *outputs, const {p}_params *p);
/* `steps` steps in one call: step k reads its inputs at inputs + k * in_stride (in doubles; 0:
 * the same inputs every step) and writes its outputs to trace + k * {up}_N_OUTPUTS. Returns 0
 * when every step's states and outputs were finite. 1 means some step may not have been (a sum
 * of finite values near the top of the double range also gives 1): to find the step, copy the
 * state before the call and step again from the copy with {p}_step, checking each step.
 * `inputs` may be NULL only with in_stride 0 (a circuit without inputs). */
uint32_t {p}_run({p}_state *s, const double *inputs, size_t in_stride, double *trace,
    const {p}_params *p, size_t steps);

/* Every parameter at its default. */
static inline void {p}_defaults({p}_params *p) {{
    memset(p->pinned, 0, sizeof p->pinned);
    {p}_prepare(p);
}}

/* Pins parameter `index` (< {up}_N_PARAMS) to `value`; defaults that depend on it follow. */
static inline void {p}_set_param({p}_params *p, size_t index, double value) {{
    if (index < {up}_N_PARAMS) {{
        p->value[index] = value;
        p->pinned[index] = 1;
        {p}_prepare(p);
    }}
}}
",
        dt = double(dt),
        ns = h.n_state,
        np = ir.params.len(),
        nh = h.n_hoisted,
        ni = h.layout.inputs.len(),
        nout = h.layout.outputs.len(),
    );
    index_macros(&mut s, &up, "IN", &h.layout.inputs);
    index_macros(&mut s, &up, "OUT", &h.layout.outputs);
    index_macros(&mut s, &up, "P", &h.layout.params);
    port_table(&mut s, p, "input_ports", &h.layout.inputs, false);
    port_table(&mut s, p, "output_ports", &h.layout.outputs, true);
    let _ = writeln!(
        s,
        "\n/* Parameters: name, unit (\"\" if none), default. */\nstatic const spinal_param {p}_param_info[] = {{"
    );
    for (k, (_, prm)) in ir.params.iter().enumerate() {
        let _ = writeln!(
            s,
            "    {{{}, {}, {}}},",
            string(&prm.path),
            string(prm.unit.as_deref().unwrap_or("")),
            double(h.param_defaults[k])
        );
    }
    let _ = writeln!(s, "    {{NULL, NULL, 0.0}}\n}};");
    let _ = write!(
        s,
        "
/* The runner's first output guard: -1 if every output is finite, after clamping each to its
 * port's limit; else the index of the first output that is not finite (send every port's safe
 * command then). Slew limits and soft start need the previous commands: the loop's job. */
static inline int {p}_guard_outputs(double *outputs) {{
    for (int k = 0; k < {up}_N_OUTPUTS; k++) {{
        double v = outputs[k];
        const spinal_port *q = &{p}_output_ports[k];
        if (!isfinite(v)) {{
            return k;
        }}
        if (!isnan(q->lo) && v < q->lo) {{
            outputs[k] = q->lo;
        }} else if (!isnan(q->hi) && v > q->hi) {{
            outputs[k] = q->hi;
        }}
    }}
    return -1;
}}

#ifdef __cplusplus
}}
#endif

#endif /* SPINAL_{up}_H */
"
    );
    s
}

const TYPES: &str = "#ifndef SPINAL_PORT_TYPES
#define SPINAL_PORT_TYPES
/* A port: a table ends with a NULL name. */
typedef struct spinal_port {
    const char *name;
    int is_bool;           /* 1: the value is 0.0 or 1.0 */
    const char *unit;      /* \"\" if none */
    const char *quantity;  /* \"\" if none */
    double default_value;  /* inputs: the value before the first reading */
    double lo, hi;         /* inputs: plausible range; outputs: command limit; NAN if none */
    const char *mode;      /* \"none\", \"position\", \"velocity\" or \"effort\" */
    const char *safe;      /* outputs: \"hold\", \"limp\" or \"value\" (send safe_value) */
    double safe_value;
    double stale_s;        /* inputs: a reading older than this is a fault; NAN if none */
    double slew_per_s;     /* outputs: largest change per second; NAN if none */
} spinal_port;

typedef struct spinal_param {
    const char *name;
    const char *unit;
    double default_value;
} spinal_param;
#endif
";

/// `#define NAME_IN_HIP_2 3` for every port or parameter (skipping names that would collide).
fn index_macros(s: &mut String, up: &str, kind: &str, ports: &[PortInfo]) {
    let names: Vec<String> = ports
        .iter()
        .map(|p| identifier(&p.name).to_uppercase())
        .collect();
    let _ = writeln!(s);
    for (k, n) in names.iter().enumerate() {
        if names.iter().filter(|m| *m == n).count() == 1 {
            let _ = writeln!(s, "#define {up}_{kind}_{n} {k}");
        }
    }
}

fn port_table(s: &mut String, p: &str, which: &str, ports: &[PortInfo], outputs: bool) {
    let _ = writeln!(s, "\nstatic const spinal_port {p}_{which}[] = {{");
    for port in ports {
        let m = &port.meta;
        let (lo, hi) = if outputs { m.limit } else { m.range }.unwrap_or((f64::NAN, f64::NAN));
        let (safe, safe_value) = match m.safe {
            SafePolicy::Hold => ("hold", 0.0),
            SafePolicy::Limp => ("limp", 0.0),
            SafePolicy::Value(v) => ("value", v),
        };
        let mode = match m.mode {
            CommandMode::None => "none",
            other => other.name(),
        };
        let _ = writeln!(
            s,
            "    {{{}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}}},",
            string(&port.name),
            i32::from(port.kind == PortKind::Bool),
            string(m.unit.as_deref().unwrap_or("")),
            string(m.quantity.as_deref().unwrap_or("")),
            double(port.default),
            double(lo),
            double(hi),
            string(mode),
            string(if outputs { safe } else { "" }),
            double(safe_value),
            double(m.stale_s.unwrap_or(f64::NAN)),
            double(m.slew_per_s.unwrap_or(f64::NAN)),
        );
    }
    let _ = writeln!(
        s,
        "    {{NULL, 0, NULL, NULL, 0.0, NAN, NAN, NULL, NULL, 0.0, NAN, NAN}}\n}};"
    );
}

/// `spinal_math.c`: every function an artefact may import, over the C library's libm, in the
/// formulas of `spinal_runtime::math` (weak, so several artefacts — and several copies of this
/// file — link into one program). `imports` are the ones this artefact calls (a comment).
pub fn math_source(imports: &[&str]) -> String {
    let mut s = String::from(
        "/* spinal_math.c: the math functions Spinal artefacts call, over the C library's libm.
 * Generated by spinal; link with -lm. Spinal's interpreter and JIT use the pure-Rust libm
 * crate instead; the last bit of a result can differ (see docs/deploy.md). The formulas are
 * those of spinal_runtime::math. Compile without -ffast-math. Every function is here (weak
 * symbols), whichever artefact this copy came with. */
#include <math.h>
#include <stdint.h>
#include <string.h>

/* Weak, so several artefacts (and copies of this file) link into one program; MSVC has no weak
 * symbols: link one copy there. */
#if defined(_MSC_VER)
#define SPINAL_MATH
#else
#define SPINAL_MATH __attribute__((weak))
#endif

",
    );
    if imports.is_empty() {
        s.push_str("/* The artefact built with this file calls no math function. */\n");
    } else {
        let _ = writeln!(
            s,
            "/* The artefact built with this file calls: {}. */",
            imports.join(", ")
        );
    }
    for body in [
        "double spinal_tanh(double x) { return tanh(x); }",
        "double spinal_exp(double x) { return exp(x); }",
        "double spinal_log(double x) { return log(x); }",
        "double spinal_sin(double x) { return sin(x); }",
        "double spinal_cos(double x) { return cos(x); }",
        "double spinal_sigmoid(double x) { return 1.0 / (1.0 + exp(-x)); }",
        // C's round() rounds half away from zero, like spinal_runtime::math::round.
        "double spinal_round(double x) { return round(x); }",
        "double spinal_pow(double x, double y) { return pow(x, y); }",
        "double spinal_sinh(double x) { return sinh(x); }",
        "double spinal_cosh(double x) { return cosh(x); }",
        "double spinal_atan2(double y, double x) { return atan2(y, x); }",
        // Comparisons only: exact everywhere. A zero keeps its sign, NaN stays NaN.
        "double spinal_sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : x); }",
        // fmod is exact in IEEE arithmetic: no library can differ.
        "double spinal_fmod(double a, double b) { return fmod(a, b); }",
        // The noise generator (spinal_runtime::math::gauss): the hash is integer arithmetic,
        // identical everywhere; only log and cos come from the C library.
        "uint64_t spinal_splitmix64(uint64_t z) { z += 0x9E3779B97F4A7C15ULL; z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL; z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL; return z ^ (z >> 31); }",
        "double spinal_gauss(double stream, double key) { uint64_t a, b; memcpy(&a, &stream, 8); memcpy(&b, &key, 8); uint64_t h1 = spinal_splitmix64(a ^ spinal_splitmix64(b)); uint64_t h2 = spinal_splitmix64(h1 ^ 0xD1B54A32D192ED03ULL); double s = 1.0 / 9007199254740992.0; double u1 = ((double)(h1 >> 11) + 1.0) * s; double u2 = (double)(h2 >> 11) * s; return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2); }",
    ] {
        let _ = writeln!(s, "SPINAL_MATH {body}");
    }
    s
}
