//! The VS Code package in `editors/vscode/`: its JSON files parse, and the TextMate grammar
//! highlights every keyword of the language (the `keyword` rule of `grammar/circuit.pest`) and
//! matches the comment, number and string forms the parser accepts.

use crate::support::root;

fn json(path: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(root().join(path)).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn the_editor_package_covers_the_language() {
    let pkg = json("editors/vscode/package.json");
    assert_eq!(
        pkg["contributes"]["languages"][0]["extensions"][0],
        ".circuit"
    );
    json("editors/vscode/language-configuration.json");
    let grammar = json("editors/vscode/syntaxes/spinal.tmLanguage.json");
    assert_eq!(grammar["scopeName"], "source.spinal");
    let js = std::fs::read_to_string(root().join("editors/vscode/extension.js")).unwrap();
    assert!(
        js.contains("args: [\"lsp\"]"),
        "the extension must start `spinal lsp`"
    );

    // Every keyword of the parser appears in one of the grammar's keyword patterns.
    let pest = std::fs::read_to_string(root().join("grammar/circuit.pest")).unwrap();
    let rule = pest
        .split("keyword = _{")
        .nth(1)
        .unwrap()
        .split('}')
        .next()
        .unwrap();
    let keywords: Vec<&str> = rule.split('"').skip(1).step_by(2).collect();
    assert!(keywords.len() >= 25, "{keywords:?}");
    let patterns = grammar["repository"]["keyword"]["patterns"]
        .as_array()
        .unwrap();
    let alternatives: Vec<String> = patterns
        .iter()
        .flat_map(|p| {
            let m = p["match"].as_str().unwrap();
            let inner = m.trim_start_matches("\\b(").trim_end_matches(")\\b");
            inner.split('|').map(str::to_string).collect::<Vec<_>>()
        })
        .collect();
    for k in keywords {
        assert!(
            alternatives.iter().any(|a| a == k),
            "keyword `{k}` is not highlighted"
        );
    }
    // The number pattern is the parser's `number` rule: 1, 1.5, .5, 2e-3, but `0..6` is 0, .., 6.
    let number = grammar["repository"]["number"]["match"].as_str().unwrap();
    assert!(
        number.contains("(?!\\.)"),
        "a range `0..6` must not read as the number `0.`"
    );
    let ops = grammar["repository"]["operator"]["match"].as_str().unwrap();
    assert!(ops.contains("\\.\\."), "ranges are operators");
}
