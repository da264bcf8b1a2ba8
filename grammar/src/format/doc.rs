//! A small Wadler-style document printer: text, breakable spaces, nesting and groups that
//! print flat when they fit in the line, and operator breaks that only happen when they help.

pub(super) const WIDTH: usize = 100;
pub(super) const INDENT: usize = 4;

#[derive(Clone, Debug)]
pub(super) enum Doc {
    Text(String),
    /// A space, or a newline (then the indentation) when the group does not fit.
    Line,
    /// Nothing, or a newline when the group does not fit.
    Soft,
    Hard,
    Nest(Box<Doc>),
    Group(Box<Doc>),
    Cat(Vec<Doc>),
    /// A binary operator and its right operand: ` op operand` on this line if it fits; else on
    /// a new line `op operand` if the operand fits there; else ` op ` here and the operand
    /// broken inside itself (breaking before the operator would not help).
    Op(String, Box<Doc>),
}

pub(super) fn text(s: impl Into<String>) -> Doc {
    Doc::Text(s.into())
}
pub(super) fn cat(v: Vec<Doc>) -> Doc {
    Doc::Cat(v)
}
pub(super) fn nest(d: Doc) -> Doc {
    Doc::Nest(Box::new(d))
}
pub(super) fn group(d: Doc) -> Doc {
    Doc::Group(Box::new(d))
}

/// Renders with the standard fits-the-rest-of-the-line rule.
pub(super) fn render(d: &Doc, indent: usize) -> String {
    let mut out = String::new();
    let mut col = indent;
    // (indent, flat, doc)
    let mut stack: Vec<(usize, bool, &Doc)> = vec![(indent, false, d)];
    while let Some((i, flat, d)) = stack.pop() {
        match d {
            Doc::Text(s) => {
                out.push_str(s);
                col += s.chars().count();
            }
            Doc::Line | Doc::Soft if flat => {
                if matches!(d, Doc::Line) {
                    out.push(' ');
                    col += 1;
                }
            }
            Doc::Line | Doc::Soft | Doc::Hard => {
                while out.ends_with(' ') {
                    out.pop();
                }
                out.push('\n');
                out.push_str(&" ".repeat(i));
                col = i;
            }
            Doc::Nest(x) => stack.push((i + INDENT, flat, x)),
            Doc::Cat(v) => {
                for x in v.iter().rev() {
                    stack.push((i, flat, x));
                }
            }
            Doc::Group(x) => {
                let fits = flat || fits(x, WIDTH.saturating_sub(col), &stack);
                stack.push((i, fits, x));
            }
            Doc::Op(op, x) => {
                let w = flat_width(x) + op.chars().count() + 2;
                if flat
                    || col + w <= WIDTH
                        && fits(x, WIDTH.saturating_sub(col + w - flat_width(x)), &stack)
                {
                    out.push_str(&format!(" {op} "));
                    col += op.chars().count() + 2;
                    stack.push((i, true, x));
                } else if i + w - 1 <= WIDTH {
                    while out.ends_with(' ') {
                        out.pop();
                    }
                    out.push('\n');
                    out.push_str(&" ".repeat(i));
                    out.push_str(&format!("{op} "));
                    col = i + op.chars().count() + 1;
                    stack.push((i, false, x));
                } else {
                    out.push_str(&format!(" {op} "));
                    col += op.chars().count() + 2;
                    stack.push((i, false, x));
                }
            }
        }
    }
    out
}

/// The width of a document printed flat.
pub(super) fn flat_width(d: &Doc) -> usize {
    match d {
        Doc::Text(s) => s.chars().count(),
        Doc::Line => 1,
        Doc::Soft | Doc::Hard => 0,
        Doc::Nest(x) | Doc::Group(x) => flat_width(x),
        Doc::Cat(v) => v.iter().map(flat_width).sum(),
        Doc::Op(op, x) => op.chars().count() + 2 + flat_width(x),
    }
}

/// Does `d`, flat, and what follows up to the next line break, fit in `room` columns?
fn fits(d: &Doc, room: usize, rest: &[(usize, bool, &Doc)]) -> bool {
    let mut room = room as isize;
    let mut stack: Vec<(bool, &Doc)> = vec![(true, d)];
    let mut rest = rest.iter().rev();
    loop {
        let Some((flat, d)) = stack.pop() else {
            match rest.next() {
                Some((_, f, d)) => {
                    stack.push((*f, d));
                    continue;
                }
                None => return true,
            }
        };
        match d {
            Doc::Text(s) => room -= s.chars().count() as isize,
            Doc::Line if flat => room -= 1,
            Doc::Soft if flat => {}
            Doc::Line | Doc::Soft | Doc::Hard => return room >= 0,
            Doc::Nest(x) | Doc::Group(x) => stack.push((flat, x)),
            Doc::Cat(v) => v.iter().rev().for_each(|x| stack.push((flat, x))),
            // Outside the document being measured an operator may break: stop there.
            Doc::Op(..) if !flat => return room >= 0,
            Doc::Op(op, x) => {
                room -= op.chars().count() as isize + 2;
                stack.push((flat, x));
            }
        }
        if room < 0 {
            return false;
        }
    }
}
