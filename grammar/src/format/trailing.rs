//! Trailing comments: a column where the source set them apart, one space otherwise. The
//! printer marks the space before each trailing comment ([`ALIGNED`] or [`SINGLE`]); after
//! rendering, [`align_trailing_comments`] turns the marks into spaces, run by run.

/// Marks the space before a trailing comment (one column wide, as the space it becomes).
pub(super) const ALIGNED: &str = "\u{1}";
pub(super) const SINGLE: &str = "\u{2}";
const MARKS: [char; 2] = ['\u{1}', '\u{2}'];

/// Trailing comments on consecutive lines form a column when any of them was set apart in the
/// source: each is padded to one space after the longest code of the run. Otherwise a trailing
/// comment follows its code after one space.
pub(super) fn align_trailing_comments(lines: &[&str]) -> Vec<String> {
    let mark = |l: &str| l.find(MARKS);
    let mut out: Vec<String> = Vec::with_capacity(lines.len());
    let mut k = 0;
    while k < lines.len() {
        let mut run = k;
        while run < lines.len() && mark(lines[run]).is_some() {
            run += 1;
        }
        if run == k {
            out.push(lines[k].to_string());
            k += 1;
            continue;
        }
        let group = &lines[k..run];
        let aligned = group.iter().any(|l| l.contains(ALIGNED));
        let width = |l: &str| l[..mark(l).unwrap_or(l.len())].trim_end().chars().count();
        let column = group.iter().map(|l| width(l)).max().unwrap_or(0) + 1;
        for l in group {
            let at = mark(l).unwrap_or(l.len());
            let code = l[..at].trim_end();
            let comment = &l[at + 1..];
            let pad = if aligned {
                column - code.chars().count()
            } else {
                1
            };
            out.push(format!("{code}{}{comment}", " ".repeat(pad)));
        }
        k = run;
    }
    out
}
