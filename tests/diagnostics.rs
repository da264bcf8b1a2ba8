//! Rendered diagnostics for a folder of bad inputs: every file must fail, and the full rendered
//! text (code, message, spans, hints) is snapshotted.

use std::path::Path;

use spinal_cli::FsLoader;
use spinal_compiler::pipeline::{self, Options};

use crate::support::{rel, root};

pub fn render_file(path: &Path) -> (usize, String) {
    let rel = rel(path);
    match pipeline::compile(&rel, &mut FsLoader::rooted(root()), &Options::default()) {
        Ok(_) => panic!("{} compiled, but it is in the error folder", rel.display()),
        Err(f) => (
            f.diags.len(),
            spinal_compiler::render::render_all(&f.diags, &f.sources),
        ),
    }
}

#[test]
fn bad_inputs() {
    insta::glob!("fixtures/err/*.circuit", |path| {
        let (n, text) = render_file(path);
        assert!(n > 0);
        // Every diagnostic has a code and a located header.
        assert_eq!(text.matches("error[E0").count(), n, "{text}");
        assert!(
            !text.contains("Rule::") && !text.contains("kw_"),
            "rule names leaked: {text}"
        );
        insta::assert_snapshot!(text);
    });
}

/// Every reserved word is refused as a name, with a hint that says it is reserved.
#[test]
fn a_reserved_word_as_a_name_says_so() {
    for word in spinal_grammar::RESERVED {
        let src = format!("circuit A {{\n    param {word} = 1\n    output y = 2\n}}\n");
        let e = spinal_grammar::parse(0, &src).expect_err(&format!("`{word}` was taken as a name"));
        let hint = e.hints.join(" ");
        assert!(
            hint.contains(&format!("`{word}` is a reserved word")),
            "{word}: {e:?}"
        );
    }
    // A word that is not reserved is a name.
    let ok = "circuit A {\n    param initial = 1\n    output y = initial\n}\n";
    assert!(spinal_grammar::parse(0, ok).is_ok());
}

#[test]
fn checking_reports_all_errors_of_a_file() {
    let (n, _) = render_file(&root().join("tests/fixtures/err/type_errors.circuit"));
    assert_eq!(n, 4);
    let (n, _) = render_file(&root().join("tests/fixtures/err/bad_index.circuit"));
    assert_eq!(n, 5);
}

#[test]
fn codes_are_unique_and_documented() {
    let mut seen = std::collections::HashSet::new();
    let doc =
        std::fs::read_to_string(root().join("docs/diagnostics.md")).expect("docs/diagnostics.md");
    for c in spinal_grammar::Code::ALL {
        assert!(seen.insert(c.as_str()), "duplicate code {}", c.as_str());
        assert!(
            doc.contains(c.as_str()),
            "{} is not documented in docs/diagnostics.md",
            c.as_str()
        );
    }
}

/// An import that names a file without its extension points at the path and says so.
#[test]
fn an_import_without_its_extension_is_named_with_it() {
    use spinal_compiler::pipeline::{Options, compile};
    use spinal_compiler::sources::MemLoader;
    let mut loader = MemLoader::default()
        .with(
            "a.circuit",
            "/// docs\nimport \"b\"\ncircuit A { output y = 1 }\n",
        )
        .with("b.circuit", "circuit B { output y = 2 }\n");
    let f = compile(
        std::path::Path::new("a.circuit"),
        &mut loader,
        &Options::default(),
    )
    .unwrap_err();
    let d = &f.diags[0];
    assert_eq!(d.code, spinal_grammar::Code::MissingImport);
    let span = d.primary_span();
    assert_eq!(
        &f.sources.files[0].text[span.start as usize..span.end as usize],
        "\"b\""
    );
    assert!(
        d.hints
            .iter()
            .any(|h| h.contains("b.circuit") && h.contains("add `.circuit`")),
        "{:?}",
        d.hints
    );
}
