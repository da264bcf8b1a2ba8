//! `spinal lsp` end to end: JSON-RPC messages framed as an editor sends them, through
//! `spinal_cli::lsp::serve` (the function `spinal lsp` runs on stdio), and the framed answers.

use serde_json::{Value, json};

fn frame(v: &Value) -> String {
    let body = v.to_string();
    format!("Content-Length: {}\r\n\r\n{body}", body.len())
}

fn unframe(mut bytes: &[u8]) -> Vec<Value> {
    let mut out = Vec::new();
    while !bytes.is_empty() {
        let text = std::str::from_utf8(bytes).unwrap();
        let head_end = text.find("\r\n\r\n").expect("a header");
        let len: usize = text[..head_end]
            .lines()
            .find_map(|l| l.strip_prefix("Content-Length: "))
            .expect("Content-Length")
            .trim()
            .parse()
            .unwrap();
        let start = head_end + 4;
        out.push(serde_json::from_slice(&bytes[start..start + len]).unwrap());
        bytes = &bytes[start + len..];
    }
    out
}

/// Serves `msgs` (framed as an editor frames them) and returns every answer.
fn served(msgs: &[Value]) -> Vec<Value> {
    let input: String = msgs.iter().map(frame).collect();
    let mut out = Vec::new();
    spinal_cli::lsp::serve(
        &mut std::io::Cursor::new(input.into_bytes()),
        &mut out,
        None,
    )
    .unwrap();
    unframe(&out)
}

#[test]
fn diagnostics_as_you_type_hover_definition_and_symbols() {
    let dir = crate::support::scratch_dir("lsp");
    let path = dir.join("osc.circuit");
    let uri = format!("file://{}", path.display());
    let broken = "import \"std/neurons/matsuoka\"\ncircuit Osc {\n    /// Mutual inhibition gain.\n    param w = -2.0\n    node m = Matsuoka()\n    m.feed_e = w * m.y_f\n    output torque = m.torqeu\n}\n";
    let fixed = broken.replace("m.torqeu", "m.torque");
    let msgs = [
        json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}}),
        json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri, "languageId": "spinal", "version": 1, "text": broken}}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": fixed}]}}),
        json!({"jsonrpc": "2.0", "id": 2, "method": "textDocument/hover", "params": {"textDocument": {"uri": uri}, "position": {"line": 5, "character": 16}}}),
        json!({"jsonrpc": "2.0", "id": 3, "method": "textDocument/definition", "params": {"textDocument": {"uri": uri}, "position": {"line": 4, "character": 15}}}),
        json!({"jsonrpc": "2.0", "id": 4, "method": "textDocument/documentSymbol", "params": {"textDocument": {"uri": uri}}}),
        json!({"jsonrpc": "2.0", "id": 5, "method": "textDocument/rename", "params": {}}),
        json!({"jsonrpc": "2.0", "id": 7, "method": "textDocument/completion", "params": {"textDocument": {"uri": uri}, "position": {"line": 5, "character": 6}}}),
        json!({"jsonrpc": "2.0", "id": 8, "method": "textDocument/completion", "params": {"textDocument": {"uri": uri}, "position": {"line": 0, "character": 8}}}),
        json!({"jsonrpc": "2.0", "id": 9, "method": "textDocument/completion", "params": {"textDocument": {"uri": uri}, "position": {"line": 6, "character": 20}}}),
        json!({"jsonrpc": "2.0", "id": 10, "method": "textDocument/references", "params": {"textDocument": {"uri": uri}, "position": {"line": 3, "character": 10}, "context": {"includeDeclaration": true}}}),
        json!({"jsonrpc": "2.0", "id": 11, "method": "textDocument/formatting", "params": {"textDocument": {"uri": uri}, "options": {"tabSize": 4, "insertSpaces": true}}}),
        json!({"jsonrpc": "2.0", "id": 6, "method": "shutdown"}),
        json!({"jsonrpc": "2.0", "method": "exit"}),
    ];
    let replies = served(&msgs);
    let by_id = |id: i64| {
        replies
            .iter()
            .find(|m| m["id"] == id)
            .unwrap_or_else(|| panic!("no reply {id}: {replies:?}"))
    };
    assert_eq!(by_id(1)["result"]["capabilities"]["hoverProvider"], true);
    let published: Vec<&Value> = replies
        .iter()
        .filter(|m| m["method"] == "textDocument/publishDiagnostics")
        .collect();
    assert_eq!(published.len(), 2, "{replies:?}");
    // The broken file: an error with its code, on the misspelt port, with a hint.
    let d = &published[0]["params"]["diagnostics"][0];
    assert!(d["code"].as_str().unwrap().starts_with('E'), "{d}");
    assert_eq!(d["range"]["start"]["line"], 6, "{d}");
    assert!(d["message"].as_str().unwrap().contains("torqeu"), "{d}");
    // Fixed: no diagnostics left.
    assert_eq!(
        published[1]["params"]["diagnostics"],
        json!([]),
        "{:?}",
        published[1]
    );
    // Hover on `w` in line 5: its doc comment and its declaration.
    let hover = by_id(2)["result"]["contents"]["value"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        hover.contains("Mutual inhibition gain.") && hover.contains("param w = -2.0"),
        "{hover}"
    );
    // Definition of `Matsuoka`: the standard library's file.
    let def = &by_id(3)["result"];
    assert!(
        def["uri"]
            .as_str()
            .unwrap()
            .ends_with("neurons/matsuoka.circuit"),
        "{def}"
    );
    // Symbols: the circuit with its declarations.
    let syms = &by_id(4)["result"][0];
    assert_eq!(syms["name"], "Osc");
    let names: Vec<&str> = syms["children"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["w", "m", "torque"]);
    // An unknown request is an error reply, not a crash.
    assert!(
        by_id(5)["error"]["message"]
            .as_str()
            .unwrap()
            .contains("rename")
    );
    let labels = |id: i64| -> Vec<String> {
        by_id(id)["result"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["label"].as_str().unwrap().to_string())
            .collect()
    };
    // After `m.`: the Matsuoka node's ports.
    let ports = labels(7);
    for p in ["feed_e", "feed_f", "y_e", "y_f", "torque"] {
        assert!(ports.iter().any(|l| l == p), "{p} missing from {ports:?}");
    }
    assert!(!ports.iter().any(|l| l == "w"), "{ports:?}");
    // In `import "`: the standard library.
    assert!(
        labels(8).iter().any(|l| l == "std/neurons/hopf"),
        "{:?}",
        labels(8)
    );
    // Elsewhere: names in scope, circuits, built-ins.
    let scope = labels(9);
    for n in ["w", "m", "Matsuoka", "tanh", "param"] {
        assert!(scope.iter().any(|l| l == n), "{n} missing from {scope:?}");
    }
    // References of `w`: its declaration and its use, not the `w` inside comments.
    let refs = by_id(10)["result"].as_array().unwrap();
    let lines: Vec<i64> = refs
        .iter()
        .filter(|r| r["uri"] == uri)
        .map(|r| r["range"]["start"]["line"].as_i64().unwrap())
        .collect();
    assert_eq!(lines, [3, 5], "{refs:?}");
    // Formatting: the fixed document is already in the canonical layout except the import's
    // spacing; the edit replaces the whole text with `spinal fmt`'s.
    let edits = by_id(11)["result"].as_array().unwrap().clone();
    let formatted = spinal_grammar::format::format(&fixed).unwrap();
    if formatted == fixed {
        assert!(edits.is_empty());
    } else {
        assert_eq!(edits[0]["newText"], formatted);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Hover on a state shows its update equation; a request before `initialize` is refused, one
/// before the document is open is a null result; a cursor beside non-ASCII text is fine.
#[test]
fn hover_shows_a_states_equation() {
    let dir = crate::support::scratch_dir("lsp-state");
    let uri = format!("file://{}", dir.join("c.circuit").display());
    let text = "circuit C {\n    /// a counter\n    state x = 0 // µs 🙂\n    x(t+1) = x + 1\n    output o = x\n}\n";
    let msgs = [
        json!({"jsonrpc": "2.0", "id": 0, "method": "textDocument/hover", "params": {"textDocument": {"uri": uri}, "position": {"line": 2, "character": 10}}}),
        json!({"jsonrpc": "2.0", "id": 9, "method": "initialize", "params": {"capabilities": {}}}),
        json!({"jsonrpc": "2.0", "id": 1, "method": "textDocument/hover", "params": {"textDocument": {"uri": uri}, "position": {"line": 2, "character": 10}}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri, "languageId": "spinal", "version": 1, "text": text}}}),
        json!({"jsonrpc": "2.0", "id": 2, "method": "textDocument/hover", "params": {"textDocument": {"uri": uri}, "position": {"line": 4, "character": 15}}}),
        json!({"jsonrpc": "2.0", "id": 3, "method": "textDocument/hover", "params": {"textDocument": {"uri": uri}, "position": {"line": 2, "character": 20}}}),
        json!({"jsonrpc": "2.0", "id": 4, "method": "textDocument/definition", "params": {"textDocument": {"uri": uri}, "position": {"line": 2, "character": 9999}}}),
        json!({"jsonrpc": "2.0", "method": "exit"}),
    ];
    let replies = served(&msgs);
    let by_id = |id: i64| replies.iter().find(|m| m["id"] == id).unwrap();
    assert_eq!(by_id(0)["error"]["code"], -32002, "{:?}", by_id(0));
    assert_eq!(by_id(1)["result"], Value::Null);
    let hover = by_id(2)["result"]["contents"]["value"].as_str().unwrap();
    assert!(
        hover.contains("state x = 0")
            && hover.contains("x(t+1) = x + 1")
            && hover.contains("a counter"),
        "{hover}"
    );
    // Beside the non-ASCII comment: answered (no name there), no panic.
    assert!(replies.iter().any(|m| m["id"] == 3) && replies.iter().any(|m| m["id"] == 4));
    std::fs::remove_dir_all(&dir).ok();
}

/// The binary itself over stdio: `spinal lsp` started as an editor starts it, a broken file
/// opened and fixed, then shut down (the binary cargo builds beside this test).
#[test]
fn the_binary_serves_over_stdio() {
    use std::io::{Read, Write};
    // This test's own executable is target/<profile>/deps/…; build the binary beside it (a
    // no-op when it is up to date) so the test never runs a stale one.
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(|d| d.parent()).unwrap().to_path_buf();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut build = std::process::Command::new(cargo);
    build.args(["build", "-q", "-p", "spinal-cli", "--bin", "spinal"]);
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        build.arg("--release");
    }
    let status = build.current_dir(crate::support::root()).status().unwrap();
    assert!(status.success(), "building the spinal binary failed");
    let bin = profile_dir.join("spinal");
    assert!(bin.exists(), "no `spinal` binary at {}", bin.display());
    let mut child = std::process::Command::new(&bin)
        .arg("lsp")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let uri = "file:///nonexistent/dir/a.circuit";
    let msgs = [
        json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri, "languageId": "spinal", "version": 1, "text": "circuit A {\n    output o = nope\n}\n"}}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": "circuit A {\n    output o = 1\n}\n"}]}}),
        json!({"jsonrpc": "2.0", "id": 2, "method": "shutdown"}),
        json!({"jsonrpc": "2.0", "method": "exit"}),
    ];
    let mut stdin = child.stdin.take().unwrap();
    for m in &msgs {
        stdin.write_all(frame(m).as_bytes()).unwrap();
    }
    drop(stdin);
    let mut out = Vec::new();
    child.stdout.take().unwrap().read_to_end(&mut out).unwrap();
    assert!(child.wait().unwrap().success());
    let replies = unframe(&out);
    let diags: Vec<&Value> = replies
        .iter()
        .filter(|m| m["method"] == "textDocument/publishDiagnostics")
        .collect();
    assert_eq!(diags.len(), 2, "{replies:?}");
    assert_eq!(
        diags[0]["params"]["diagnostics"][0]["code"], "E0201",
        "{:?}",
        diags[0]
    );
    assert_eq!(diags[1]["params"]["diagnostics"], json!([]));
    assert!(replies.iter().any(|m| m["id"] == 2), "no reply to shutdown");
}

/// Code review 2, R5: garbage between valid requests is answered with JSON-RPC errors and the
/// server goes on; a huge `Content-Length` is refused without allocating it; an open document
/// importing `/dev/stdin` does not swallow the server's own input (R4); `exit` without
/// `shutdown` ends with code 1; a second `initialize` is refused.
#[test]
fn the_server_survives_malformed_frames_and_hostile_documents() {
    let dir = crate::support::scratch_dir("lsp-garbage");
    let uri = format!("file://{}", dir.join("a.circuit").display());
    let text = "import \"/dev/stdin\"\ncircuit A { output o = 1 }\n";
    let init =
        json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}});
    let symbols = |id: i64| json!({"jsonrpc": "2.0", "id": id, "method": "textDocument/documentSymbol", "params": {"textDocument": {"uri": uri}}});
    let mut input = frame(&init);
    input.push_str("Content-Length: 5\r\n\r\n{bad}");
    input.push_str(&frame(&symbols(2)));
    input.push_str("Content-Length: 12\r\n\r\n[1, 2, 3]   ");
    input.push_str("Content-Type: x\r\n\r\n");
    input.push_str(&frame(&json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri, "languageId": "spinal", "version": 1, "text": text}}})));
    input.push_str(&frame(&symbols(3)));
    input.push_str(&frame(
        &json!({"jsonrpc": "2.0", "id": 4, "method": "initialize", "params": {"capabilities": {}}}),
    ));
    input.push_str(&frame(&json!({"jsonrpc": "2.0", "method": "exit"})));
    let mut out = Vec::new();
    let ended = spinal_cli::lsp::serve(
        &mut std::io::Cursor::new(input.into_bytes()),
        &mut out,
        None,
    )
    .expect("the streams are fine");
    assert_eq!(ended, spinal_cli::lsp::Ended::ExitWithoutShutdown);
    let replies = unframe(&out);
    let errors: Vec<i64> = replies
        .iter()
        .filter(|m| m["id"].is_null() && m.get("error").is_some())
        .map(|m| m["error"]["code"].as_i64().unwrap())
        .collect();
    assert_eq!(errors, [-32700, -32600, -32600], "{replies:#?}");
    let by_id = |id: i64| {
        replies
            .iter()
            .find(|m| m["id"] == id)
            .unwrap_or_else(|| panic!("no reply {id}: {replies:#?}"))
    };
    assert!(by_id(1)["result"]["capabilities"].is_object());
    assert!(by_id(2).get("result").is_some());
    assert_eq!(by_id(3)["result"][0]["name"], "A", "{:?}", by_id(3));
    assert_eq!(by_id(4)["error"]["code"], -32600);
    let diags = replies
        .iter()
        .find(|m| m["method"] == "textDocument/publishDiagnostics")
        .expect("diagnostics for the opened document");
    let msg = diags["params"]["diagnostics"][0]["message"]
        .as_str()
        .unwrap();
    assert!(
        msg.contains("cannot import `/dev/stdin`") && msg.contains("only regular files are read"),
        "{msg}"
    );

    // A length of 93 GiB: refused (the body is skipped, never allocated) and answered.
    let mut input = frame(&init);
    input.push_str("Content-Length: 99999999999\r\n\r\n{}");
    let mut out = Vec::new();
    let ended = spinal_cli::lsp::serve(
        &mut std::io::Cursor::new(input.into_bytes()),
        &mut out,
        None,
    )
    .unwrap();
    assert_eq!(ended, spinal_cli::lsp::Ended::Clean);
    let replies = unframe(&out);
    let last = replies.last().unwrap();
    assert_eq!(last["error"]["code"], -32600);
    assert!(
        last["error"]["message"]
            .as_str()
            .unwrap()
            .contains("longer than the 64 MiB limit"),
        "{last}"
    );
}

/// While the document is being typed (it does not parse): completion after `m.` and
/// `legs[1].` still lists the node's ports. Hover on a built-in shows its signature; file-level
/// constants and functions have hover, definition and symbols; go to definition into the
/// standard library answers a real file on disk.
#[test]
fn editing_a_file_that_does_not_parse_yet() {
    let dir = crate::support::scratch_dir("lsp-typing");
    let uri = format!("file://{}", dir.join("c.circuit").display());
    let good = "import \"std/neurons/matsuoka\"\n/// the gain\nconst K = 2.0\nfn sq(x) = x * x\ncircuit C {\n    node m = Matsuoka()\n    node legs[2] = Matsuoka()\n    output y = tanh(sq(K) * m.y_e)\n}\n";
    let typing = good.replace(
        "    output y = tanh",
        "    output z = m.\n    output w = legs[1].\n    output y = tanh",
    );
    let one_broken = good.replace(
        "    output y = tanh",
        "    output z = m.\n    output y = tanh",
    );
    let uri2 = format!("file://{}", dir.join("d.circuit").display());
    let msgs = [
        json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri, "languageId": "spinal", "version": 1, "text": good}}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": typing}]}}),
        json!({"jsonrpc": "2.0", "id": 2, "method": "textDocument/completion", "params": {"textDocument": {"uri": uri}, "position": {"line": 7, "character": 17}}}),
        json!({"jsonrpc": "2.0", "id": 3, "method": "textDocument/completion", "params": {"textDocument": {"uri": uri}, "position": {"line": 8, "character": 23}}}),
        // One broken line, in a file opened as such (no earlier text that parsed: the
        // cursor's line is blanked).
        json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri2, "languageId": "spinal", "version": 1, "text": one_broken}}}),
        json!({"jsonrpc": "2.0", "id": 10, "method": "textDocument/completion", "params": {"textDocument": {"uri": uri2}, "position": {"line": 7, "character": 17}}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {"textDocument": {"uri": uri, "version": 3}, "contentChanges": [{"text": good}]}}),
        json!({"jsonrpc": "2.0", "id": 4, "method": "textDocument/hover", "params": {"textDocument": {"uri": uri}, "position": {"line": 7, "character": 17}}}),
        json!({"jsonrpc": "2.0", "id": 5, "method": "textDocument/hover", "params": {"textDocument": {"uri": uri}, "position": {"line": 7, "character": 21}}}),
        json!({"jsonrpc": "2.0", "id": 6, "method": "textDocument/definition", "params": {"textDocument": {"uri": uri}, "position": {"line": 7, "character": 23}}}),
        json!({"jsonrpc": "2.0", "id": 7, "method": "textDocument/definition", "params": {"textDocument": {"uri": uri}, "position": {"line": 5, "character": 15}}}),
        json!({"jsonrpc": "2.0", "id": 8, "method": "textDocument/documentSymbol", "params": {"textDocument": {"uri": uri}}}),
        json!({"jsonrpc": "2.0", "id": 9, "method": "textDocument/hover", "params": {"textDocument": {"uri": uri}, "position": {"line": 7, "character": 23}}}),
        json!({"jsonrpc": "2.0", "method": "exit"}),
    ];
    let replies = served(&msgs);
    let by_id = |id: i64| {
        replies
            .iter()
            .find(|m| m["id"] == id)
            .unwrap_or_else(|| panic!("no reply {id}: {replies:?}"))
    };
    let labels = |id: i64| -> Vec<String> {
        by_id(id)["result"]
            .as_array()
            .unwrap_or_else(|| panic!("{:?}", by_id(id)))
            .iter()
            .map(|c| c["label"].as_str().unwrap().to_string())
            .collect()
    };
    for id in [2, 3, 10] {
        let ports = labels(id);
        for p in ["feed_e", "y_e", "torque"] {
            assert!(
                ports.iter().any(|l| l == p),
                "{id}: {p} missing from {ports:?}"
            );
        }
    }
    let hover = |id: i64| {
        by_id(id)["result"]["contents"]["value"]
            .as_str()
            .unwrap()
            .to_string()
    };
    assert!(
        hover(4).contains("tanh(x)") && hover(4).contains("built-in"),
        "{}",
        hover(4)
    );
    assert!(hover(5).contains("fn sq(x) = x * x"), "{}", hover(5));
    assert!(
        hover(9).contains("const K = 2.0") && hover(9).contains("the gain"),
        "{}",
        hover(9)
    );
    assert_eq!(
        by_id(6)["result"]["range"]["start"]["line"],
        2,
        "{:?}",
        by_id(6)
    );
    let std_uri = by_id(7)["result"]["uri"].as_str().unwrap();
    let std_path = std_uri.strip_prefix("file://").unwrap();
    assert!(std_path.starts_with('/'), "{std_uri}");
    let text = std::fs::read_to_string(std_path).unwrap();
    assert!(text.contains("circuit Matsuoka"), "{std_path}");
    let line = by_id(7)["result"]["range"]["start"]["line"]
        .as_u64()
        .unwrap() as usize;
    assert!(
        text.lines().nth(line).unwrap().contains("Matsuoka"),
        "{std_path}:{line}"
    );
    let names: Vec<&str> = by_id(8)["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    for n in ["C", "K", "sq"] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
