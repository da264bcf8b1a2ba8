//! The one CSV dialect of Spinal, read and written here for traces (`spinal run`), input and
//! replay files and the scenario runner: comma-separated, a header line of names, then one line
//! of numbers per row; blank lines and lines starting with `#` are skipped; `true`/`false` read
//! as 1/0. No quoting in what [`parse`] reads (names are identifiers, values numbers); the
//! trials table's text fields are written with [`text_field`].

/// A parsed CSV file.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    /// The 1-based line number of each row, for messages.
    pub lines: Vec<usize>,
}

/// Parses `text`; `what` names the file in messages ("the input CSV", "replay CSV").
pub fn parse(text: &str, what: &str) -> Result<Table, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(format!("{what} is empty"));
    };
    let header: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let mut table = Table {
        header,
        rows: Vec::new(),
        lines: Vec::new(),
    };
    for (i, line) in lines {
        let n = i + 1;
        let mut row = Vec::with_capacity(table.header.len());
        for f in line.split(',').map(str::trim) {
            row.push(match f {
                "true" => 1.0,
                "false" => 0.0,
                _ => f
                    .parse::<f64>()
                    .map_err(|_| format!("{what} line {n}: `{f}` is not a number"))?,
            });
        }
        if row.len() != table.header.len() {
            return Err(format!(
                "{what} line {n}: {} fields, the header has {}",
                row.len(),
                table.header.len()
            ));
        }
        table.rows.push(row);
        table.lines.push(n);
    }
    if table.rows.is_empty() {
        return Err(format!("{what} has a header but no rows"));
    }
    Ok(table)
}

/// A text field as RFC 4180 writes it: as is, unless it holds a comma, a quote or a line break;
/// then in quotes, with its quotes doubled (what spreadsheets, Python's `csv` and pandas read
/// back). The trials table's replay lines need it: a terrain spec has commas
/// (`--terrain books:count=3,min=0.01`).
pub fn text_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Appends one CSV line (fields joined by commas, then a newline) to `out`.
pub fn push_line<S: AsRef<str>>(out: &mut String, fields: impl IntoIterator<Item = S>) {
    for (k, f) in fields.into_iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        out.push_str(f.as_ref());
    }
    out.push('\n');
}
