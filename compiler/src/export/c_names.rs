//! Spelling things for C: identifiers, string literals and double literals.

/// `true` for `[A-Za-z_][A-Za-z0-9_]*` that is not a C keyword Spinal could clash with.
pub fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    let Some(first) = chars.next() else {
        return false;
    };
    (first.is_ascii_alphabetic() || first == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !C_KEYWORDS.contains(&s)
}

const C_KEYWORDS: &[&str] = &[
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef",
    "union", "unsigned", "void", "volatile", "while",
];

/// Any name as a C identifier: every character that cannot appear becomes `_`, repeated `_`
/// collapse, a leading digit gets a `_` in front (`legs[2].tau` → `legs_2_tau`).
pub fn identifier(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        let c = if c.is_ascii_alphanumeric() { c } else { '_' };
        if c == '_' && out.ends_with('_') {
            continue;
        }
        out.push(c);
    }
    let trimmed = out.trim_end_matches('_');
    let mut out = trimmed.to_string();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    if C_KEYWORDS.contains(&out.as_str()) {
        out.push('_');
    }
    out
}

/// A C string literal (quotes included).
pub fn string(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\{:03o}", c as u32)),
            // `??` could start a trigraph in old compilers.
            '?' => out.push_str("\\?"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A C double literal that reads back as exactly `x` (shortest round-trip digits).
pub fn double(x: f64) -> String {
    if x.is_nan() {
        "NAN".into()
    } else if x == f64::INFINITY {
        "INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "(-INFINITY)".into()
    } else {
        let s = format!("{x:e}");
        // `1e0` is an integer-free double literal already; keep a sign (also of -0) in
        // parentheses, so that `-` before it never makes `--`.
        if x.is_sign_negative() {
            format!("({s})")
        } else {
            s
        }
    }
}

/// A comment-safe rendering of text (no `*/`).
pub fn comment(s: &str) -> String {
    s.replace("*/", "* /")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_literals_and_negative_zero_are_parenthesised() {
        // `-` in front of a literal must never make `--` (a syntax error in C).
        assert_eq!(double(-0.0), "(-0e0)");
        assert_eq!(double(-1.5), "(-1.5e0)");
        assert_eq!(double(0.0), "0e0");
        assert_eq!(double(f64::NEG_INFINITY), "(-INFINITY)");
    }

    #[test]
    fn identifiers() {
        assert_eq!(identifier("legs[2].tau"), "legs_2_tau");
        assert_eq!(identifier("2x"), "_2x");
        assert_eq!(identifier("int"), "int_");
        assert_eq!(identifier("a..b"), "a_b");
        assert!(is_c_identifier("quad4"));
        assert!(!is_c_identifier("4quad"));
        assert!(!is_c_identifier("static"));
        assert!(!is_c_identifier(""));
    }

    #[test]
    fn literals() {
        assert_eq!(string("a\"b\\c?"), "\"a\\\"b\\\\c\\?\"");
        assert_eq!(double(0.001), "1e-3");
        assert_eq!(double(-2.5), "(-2.5e0)");
        assert_eq!(double(f64::NAN), "NAN");
        for x in [0.1, 1.0 / 3.0, 6.02e23, 5e-324] {
            let back: f64 = double(x).parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits());
        }
    }
}
