//! Human wording for grammar rules, so that "expected ..." lists never show rule identifiers.

use super::Rule;

/// Rules that can begin an expression; several of them together read as "an expression".
fn starts_expression(r: Rule) -> bool {
    matches!(
        r,
        Rule::expr
            | Rule::cond_expr
            | Rule::or_expr
            | Rule::and_expr
            | Rule::not_expr
            | Rule::not_op
            | Rule::cmp_expr
            | Rule::sum
            | Rule::product
            | Rule::unary
            | Rule::neg_op
            | Rule::power
            | Rule::paren
            | Rule::call
            | Rule::call_name
            | Rule::sum_call
            | Rule::bool_lit
            | Rule::number
            | Rule::path
            | Rule::kw_if
            | Rule::kw_not
            | Rule::kw_true
            | Rule::kw_false
            | Rule::kw_sum
    )
}

/// Rules that can begin a statement inside a circuit body.
fn starts_statement(r: Rule) -> bool {
    matches!(
        r,
        Rule::stmt
            | Rule::doc
            | Rule::param_decl
            | Rule::const_decl
            | Rule::input_decl
            | Rule::output_decl
            | Rule::state_decl
            | Rule::let_decl
            | Rule::node_decl
            | Rule::delay_decl
            | Rule::enum_decl
            | Rule::kw_enum
            | Rule::dt_setting
            | Rule::integrator_setting
            | Rule::for_stmt
            | Rule::then_block
            | Rule::ode_eq
            | Rule::ode_coef
            | Rule::next_eq
            | Rule::wire_stmt
            | Rule::kw_param
            | Rule::kw_const
            | Rule::kw_input
            | Rule::kw_output
            | Rule::kw_state
            | Rule::kw_let
            | Rule::kw_node
            | Rule::kw_delay
            | Rule::kw_dt
            | Rule::kw_d
            | Rule::kw_integrator
            | Rule::kw_for
            | Rule::kw_then
    )
}

pub(super) fn is_keyword(r: Rule) -> bool {
    keyword_text(r).is_some()
}

fn keyword_text(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::kw_import => "import",
        Rule::kw_circuit => "circuit",
        Rule::kw_param => "param",
        Rule::kw_const => "const",
        Rule::kw_input => "input",
        Rule::kw_output => "output",
        Rule::kw_state => "state",
        Rule::kw_let => "let",
        Rule::kw_node => "node",
        Rule::kw_delay => "delay",
        Rule::kw_init => "init",
        Rule::kw_dt => "dt",
        Rule::kw_d => "d",
        Rule::kw_t => "t",
        Rule::kw_integrator => "integrator",
        Rule::kw_for => "for",
        Rule::kw_in => "in",
        Rule::kw_then => "then",
        Rule::kw_if => "if",
        Rule::kw_else => "else",
        Rule::kw_and => "and",
        Rule::kw_or => "or",
        Rule::kw_not => "not",
        Rule::kw_true => "true",
        Rule::kw_false => "false",
        Rule::kw_load => "load",
        Rule::kw_bool => "bool",
        Rule::kw_num => "num",
        Rule::kw_sum => "sum",
        Rule::kw_enum => "enum",
        Rule::kw_test => "test",
        Rule::kw_expect => "expect",
        Rule::kw_fn => "fn",
        Rule::kw_on => "on",
        Rule::kw_steps => "steps",
        Rule::kw_snapshot => "snapshot",
        Rule::kw_every => "every",
        Rule::kw_none => "none",
        Rule::kw_tolerance => "tolerance",
        Rule::kw_inputs => "inputs",
        Rule::kw_from => "from",
        Rule::kw_to => "to",
        Rule::kw_at => "at",
        _ => return None,
    })
}

fn words(r: Rule) -> String {
    if let Some(k) = keyword_text(r) {
        return format!("`{k}`");
    }
    match r {
        Rule::EOI => "end of file",
        Rule::ident => "a name",
        Rule::signal => "an output name (`o1`, `torque[2]`)",
        Rule::number => "a number",
        Rule::string | Rule::string_inner => "a file path in double quotes",
        Rule::import | Rule::circuit | Rule::test_block | Rule::file_const | Rule::fn_decl => {
            "`circuit`, `test`, `import`, `const` or `fn`"
        }
        Rule::test_setting
        | Rule::steps_setting
        | Rule::expect_stmt
        | Rule::expect_event
        | Rule::expect_window
        | Rule::snapshot_setting
        | Rule::tolerance_setting
        | Rule::inputs_setting => {
            "a test setting (`steps`, `expect`, `snapshot`, `tolerance`, `inputs`)"
        }
        Rule::lbrace => "`{`",
        Rule::rbrace => "`}`",
        Rule::lparen => "`(`",
        Rule::rparen => "`)`",
        Rule::lbracket => "`[`",
        Rule::rbracket => "`]`",
        Rule::comma => "`,`",
        Rule::dotdot => "`..` (a range)",
        Rule::dot => "`.`",
        Rule::colon => "`:`",
        Rule::semicolon => "`;`",
        Rule::assign => "`=`",
        Rule::cmp_op => "a comparison",
        Rule::add_op => "`+` or `-`",
        Rule::mul_op => "`*`, `/` or `%`",
        Rule::ty | Rule::ty_annot => "a type (`num` or `bool`)",
        Rule::index | Rule::index_dim | Rule::index_dims | Rule::dims => "an index in `[...]`",
        Rule::arg => "a parameter override `name = value`",
        Rule::node_settings => "node settings `{ dt = 0.0005, integrator = rk4 }`",
        Rule::port_meta | Rule::meta_item => "port attributes `{ unit \"rad\", range -1..1 }`",
        Rule::range => "a range `start..end`",
        Rule::array_lit => "an array `[...]`",
        Rule::load_call => "`load(\"file.csv\")`",
        Rule::time_unit | Rule::delay_time => "a time unit (`s` or `ms`)",
        r if starts_expression(r) => "an expression",
        r if starts_statement(r) => "a declaration or an equation",
        _ => "something else",
    }
    .to_string()
}

/// Rules that continue an expression after an operand.
fn continues_expression(r: Rule) -> bool {
    matches!(
        r,
        Rule::cmp_op
            | Rule::add_op
            | Rule::mul_op
            | Rule::kw_and
            | Rule::kw_or
            | Rule::kw_then
            | Rule::kw_else
    )
}

/// "a, b or c", deduplicated, in a stable order.
pub(super) fn expected_list(rules: &[Rule]) -> String {
    let mut items: Vec<String> = Vec::new();
    let n_stmt = rules.iter().filter(|r| starts_statement(**r)).count();
    let operators = rules
        .iter()
        .any(|r| matches!(r, Rule::cmp_op | Rule::add_op | Rule::mul_op));
    for &r in rules {
        let w = if n_stmt >= 2 && starts_statement(r) {
            "a new statement".to_string()
        } else if operators
            && (continues_expression(r) || matches!(r, Rule::lparen | Rule::lbracket | Rule::dot))
        {
            "an operator".to_string()
        } else if operators && r == Rule::semicolon {
            continue;
        } else {
            words(r)
        };
        if !items.contains(&w) {
            items.push(w);
        }
    }
    match items.len() {
        0 => String::new(),
        1 => items.remove(0),
        n => format!("{} or {}", items[..n - 1].join(", "), items[n - 1]),
    }
}

/// A hint for common mistakes, looking at what was expected and what is written there.
/// The words `ident` refuses (the `keyword` rule of `circuit.pest`; `tests/diagnostics.rs`
/// checks that each of them is refused as a name).
pub const RESERVED: &[&str] = &[
    "import",
    "circuit",
    "param",
    "const",
    "input",
    "output",
    "state",
    "let",
    "node",
    "delay",
    "init",
    "integrator",
    "for",
    "in",
    "then",
    "if",
    "else",
    "and",
    "or",
    "not",
    "true",
    "false",
    "load",
    "bool",
    "num",
    "sum",
    "enum",
    "test",
    "expect",
    "fn",
];

pub(super) fn hint_for(rules: &[Rule], text: &str, at: usize) -> Option<String> {
    let rest = text.get(at..).unwrap_or("");
    let word: String = rest
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    if rules.contains(&Rule::ident) && RESERVED.contains(&word.as_str()) {
        return Some(format!(
            "`{word}` is a reserved word of the language, not a name; choose another (e.g. \
             `{word}_value`). Reserved: {}",
            RESERVED.join(", ")
        ));
    }
    if rest.starts_with("**") {
        return Some("write powers as `x^2` or `pow(x, 2)`".into());
    }
    if rest.starts_with("&&")
        || rest.starts_with("||")
        || (rest.starts_with('!') && !rest.starts_with("!="))
    {
        return Some("logical operators are the words `and`, `or` and `not`".into());
    }
    if rest.starts_with('?') {
        return Some("conditionals are written `if c then a else b`".into());
    }
    if rest.trim().is_empty() && rules.contains(&Rule::rbrace) {
        return Some("a `{` is not closed: check that every `{` has its `}`".into());
    }
    let word_at: String = rest
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    let before = text.get(..at).unwrap_or("").trim_end();
    let word_before: String = {
        let rev: String = before
            .chars()
            .rev()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        rev.chars().rev().collect()
    };
    let foreign = |w: &str| {
        matches!(
            w,
            "var" | "val" | "parameter" | "fn" | "def" | "neuron" | "module" | "float" | "double"
        )
    };
    if foreign(&word_at) || foreign(&word_before) {
        return Some(
            "a circuit body holds `param`, `const`, `input`, `output`, `state`, `let`, `node`, `delay`, `for`, `then`, equations `d(x)/dt = ...` / `x(t+1) = ...` and wirings `node.input = ...`".into(),
        );
    }
    None
}
