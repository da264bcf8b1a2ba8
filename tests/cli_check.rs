//! `spinal check`: files and folders, rendered diagnostics and JSON ones, test blocks.

use crate::support::cli;

#[test]
fn check_accepts_the_library() {
    let files: Vec<String> = crate::support::library()
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let mut args = vec!["check"];
    args.extend(files.iter().map(String::as_str));
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("ok ")).count(),
        files.len()
    );
}

/// A folder is every `.circuit` file under it, as for `test` and `fmt` (issue 34): the library's
/// folder checks the same files as listing them; a folder without circuits is an error.
#[test]
fn check_accepts_folders_like_test_and_fmt() {
    let at = |p: &str| crate::support::root().join(p).display().to_string();
    let (code, out, err) = cli(&["check", &at("circuits")]);
    assert_eq!(code, 0, "{err}");
    let listed = crate::support::library().len();
    assert_eq!(
        out.lines().filter(|l| l.starts_with("ok ")).count(),
        listed,
        "{out}"
    );
    assert!(
        out.contains("circuits/robots/kimura_quadruped.circuit (circuit"),
        "{out}"
    );
    let (code, _, err) = cli(&["check", &at("robots")]);
    assert_eq!(code, 1);
    assert!(
        err.contains("no .circuit file under the given folders"),
        "{err}"
    );
    let (code, _, err) = cli(&["check", &at("tests/fixtures/err")]);
    assert_eq!(code, 1, "the error fixtures fail");
    assert!(err.contains("error[E0201]: unknown name `tua`"), "{err}");
}

/// `--message-format json` (issue 34): one JSON object per diagnostic on stdout, with the code,
/// the place, every label's span and the hints, then one object per file; nothing else there.
#[test]
fn check_reports_diagnostics_as_json_objects() {
    let (code, out, err) = cli(&[
        "check",
        "--message-format",
        "json",
        "tests/fixtures/err/unknown_name.circuit",
        "circuits/bench/so2.circuit",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.is_empty(), "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert_eq!(lines.len(), 4, "{out}");
    let d = &lines[0];
    assert_eq!(d["type"], "diagnostic");
    assert_eq!(d["code"], "E0201");
    assert_eq!(d["message"], "unknown name `tua`");
    assert_eq!(
        (d["line"].as_u64(), d["column"].as_u64()),
        (Some(4), Some(20))
    );
    assert!(
        d["file"]
            .as_str()
            .unwrap()
            .ends_with("unknown_name.circuit")
    );
    let label = &d["labels"][0];
    assert_eq!(
        label["end"].as_u64().unwrap() - label["start"].as_u64().unwrap(),
        3
    );
    assert_eq!(label["primary"], true);
    assert!(
        d["hints"][0]
            .as_str()
            .unwrap()
            .contains("did you mean `tau`?")
    );
    assert!(d["rendered"].as_str().unwrap().contains("error[E0201]"));
    assert_eq!(lines[2]["type"], "file");
    assert_eq!(
        (&lines[2]["ok"], &lines[2]["errors"]),
        (&false.into(), &2.into())
    );
    assert_eq!(
        (&lines[3]["ok"], &lines[3]["errors"]),
        (&true.into(), &0.into())
    );
}

#[test]
fn check_reports_errors_with_exit_1() {
    let (code, _, err) = cli(&[
        "check",
        "circuits/bench/so2.circuit",
        "tests/fixtures/err/unknown_name.circuit",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains(
            "tests/fixtures/err/unknown_name.circuit:4:20: error[E0201]: unknown name `tua`"
        ),
        "{err}"
    );
    assert!(err.contains("4 |     d(x)/dt = -x / tua"), "{err}");
}

/// Regression (review): `spinal check` passed a file whose test said `steps = 2000 +
/// undefined_name`, and `spinal test` then said "must be a number" instead of "unknown name".
#[test]
fn check_checks_test_blocks() {
    let dir = crate::support::scratch_dir("checktests");
    let f = dir.join("t.circuit");
    std::fs::write(
        &f,
        "circuit A { state x = 0  x(t+1) = x + 1  output o = x }
         test grows { node a = A()  output o = a.o  steps = 2000 + undefined_name
           expect final(o) in 0..1e9  snapshot none }
         test wiring { node a = A()  output o = a.nope  snapshot none }",
    )
    .unwrap();
    let (code, out, err) = cli(&["check", f.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(
        err.contains("error[E0201]: unknown name `undefined_name` in `steps`"),
        "{err}"
    );
    assert!(
        err.contains("nope"),
        "the second test's error is reported too: {err}"
    );
    assert!(err.contains("2 errors found in its tests"), "{err}");
    assert!(!out.contains("ok "), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}
