//! The one diagnostic type used by every stage, and the catalogue of stable error codes.

use crate::span::Span;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Error,
    Warning,
}

/// A labelled source range inside a diagnostic.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub span: Span,
    pub message: String,
    /// The primary label is the one the `file:line:col` header points to.
    pub primary: bool,
}

/// A user-facing problem: a stable code, a message, labelled spans, and optional hints.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub code: Code,
    pub message: String,
    pub labels: Vec<Label>,
    /// Free-text hints, rendered as `help: ...` lines.
    pub hints: Vec<String>,
}

impl Diagnostic {
    pub fn error(code: Code, message: impl Into<String>, span: Span) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            code,
            message: message.into(),
            labels: vec![Label {
                span,
                message: String::new(),
                primary: true,
            }],
            hints: Vec::new(),
        }
    }

    /// Sets the text of the primary label.
    pub fn with_label_text(mut self, text: impl Into<String>) -> Diagnostic {
        if let Some(l) = self.labels.iter_mut().find(|l| l.primary) {
            l.message = text.into();
        }
        self
    }

    pub fn with_secondary(mut self, span: Span, text: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            span,
            message: text.into(),
            primary: false,
        });
        self
    }

    pub fn with_hint(mut self, hint: impl Into<String>) -> Diagnostic {
        self.hints.push(hint.into());
        self
    }

    pub fn primary_span(&self) -> Span {
        self.labels
            .iter()
            .find(|l| l.primary)
            .map(|l| l.span)
            .unwrap_or_default()
    }
}

macro_rules! codes {
    ($($name:ident = $code:literal: $what:literal,)*) => {
        /// Stable diagnostic codes. Tests and docs refer to codes, not to message wording.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Code { $($name,)* }
        impl Code {
            pub fn as_str(self) -> &'static str { match self { $(Code::$name => $code,)* } }
            /// One line saying what the code means (used by `docs/diagnostics.md`).
            pub fn summary(self) -> &'static str { match self { $(Code::$name => $what,)* } }
            pub const ALL: &'static [Code] = &[$(Code::$name,)*];
        }
    };
}

codes! {
    // E01xx: reading and parsing
    Syntax = "E0101": "syntax error",
    TooDeep = "E0102": "brackets or expressions nested too deeply",
    TooLarge = "E0103": "source file too large",
    NotUtf8 = "E0104": "source file is not UTF-8 text",
    BadNumber = "E0105": "number literal out of range",
    // E02xx: names, imports and structure
    UnknownName = "E0201": "unknown name",
    DuplicateName = "E0202": "name declared twice",
    UnknownFunction = "E0203": "unknown function",
    Arity = "E0204": "wrong number of arguments",
    UnknownCircuit = "E0205": "unknown circuit",
    UnknownPort = "E0206": "node has no such port",
    WiredTwice = "E0207": "input wired twice",
    NotAnInput = "E0208": "wiring target is not a node input",
    MissingImport = "E0209": "imported file not found",
    RecursiveInstance = "E0210": "circuit instantiates itself",
    UnknownParam = "E0211": "node has no such parameter",
    NoCircuit = "E0212": "no circuit to run",
    ReservedName = "E0213": "reserved name",
    DeclInLoop = "E0214": "declaration inside a `for`, `if` or `then` block",
    RecursiveFunction = "E0215": "function calls itself",
    ImpureFunction = "E0216": "function body keeps a memory or reads the time",
    // E03xx: checks
    TypeMismatch = "E0301": "type mismatch (number vs boolean)",
    AlgebraicLoop = "E0302": "algebraic loop",
    NotConstant = "E0303": "value must be known at compile time",
    NotStatic = "E0304": "value must not depend on run-time signals",
    BadIndex = "E0305": "index out of range or not an integer",
    NotIndexable = "E0306": "wrong use of indexing",
    UpdatedTwice = "E0307": "state updated more than once per step",
    NotAState = "E0308": "update target is not a state",
    BadDelay = "E0309": "bad delay line",
    BadSetting = "E0310": "bad time-step or integrator setting",
    BadArray = "E0311": "array literal does not match the declared shape",
    LoadFailed = "E0312": "cannot load parameter file",
    TooBig = "E0313": "circuit too large",
    BadPortMeta = "E0314": "bad port attribute",
    SafeOutsideLimit = "E0315": "safe value outside the port's limit",
    NodeSetting = "E0316": "a node's time step cannot run inside the root's (larger, not a divisor, or a rate inside a rate)",
    UnitMismatch = "E0330": "unit mismatch",
    EventContext = "E0331": "an edge or derivative read where it cannot be seen",
}
