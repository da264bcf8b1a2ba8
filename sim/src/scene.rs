//! A scene is a robot MJCF with a terrain pasted into its `<worldbody>`. A terrain file is a
//! small MJCF document `<mujoco><worldbody> ... </worldbody></mujoco>` whose world-body
//! children (geoms, usually) are inserted, as text, right after the robot's `<worldbody ...>`
//! tag. XML comments are skipped when looking for the tags. The robot file itself has no floor.
//! Both must be self-contained (no `<include>`, no mesh files): the scene is compiled from a
//! string. A terrain may bring one `<asset>` section (a heightfield of a procedural terrain,
//! [`crate::terrain_gen`]), put in before the robot's `<worldbody>`; anything else outside its
//! `<worldbody>` (defaults, options) is an error, not silently dropped.

/// The robot MJCF with the terrain's world-body content inserted.
pub fn compose(robot_xml: &str, terrain_xml: &str) -> Result<String, String> {
    let (t_open, t_start) = open_tag(terrain_xml, "worldbody").ok_or(
        "the terrain has no `<worldbody>` (a terrain file is \
         `<mujoco><worldbody> geoms </worldbody></mujoco>`)",
    )?;
    let t_end = find_outside_comments(terrain_xml, "</worldbody>", t_start)
        .ok_or("the terrain's `<worldbody>` is not closed")?;
    let mut before = strip_comments(&terrain_xml[..t_open]);
    // A terrain may bring an `<asset>` (a heightfield): it goes in before the robot's world.
    let mut asset = String::new();
    if let (Some(a0), Some(a1)) = (before.find("<asset>"), before.find("</asset>"))
        && a1 > a0
    {
        asset = before[a0..a1 + "</asset>".len()].to_string();
        before.replace_range(a0..a1 + "</asset>".len(), "");
    }
    let outside = format!(
        "{before}{}",
        strip_comments(&terrain_xml[t_end + "</worldbody>".len()..])
    );
    let extra: String = outside
        .replace("<mujoco>", "")
        .replace("</mujoco>", "")
        .split_whitespace()
        .collect();
    if !(extra.is_empty()
        || extra.starts_with("<mujoco") && extra.ends_with('>') && !extra[1..].contains('<'))
    {
        return Err(
            "the terrain has content outside its `<worldbody>` (assets, defaults): a terrain \
             brings world-body geoms only"
                .into(),
        );
    }
    let inner = &terrain_xml[t_start..t_end];
    let (open, at) =
        open_tag(robot_xml, "worldbody").ok_or("the robot MJCF has no `<worldbody>` tag")?;
    let mut s = String::with_capacity(robot_xml.len() + inner.len() + asset.len() + 32);
    s.push_str(&robot_xml[..open]);
    if !asset.is_empty() {
        s.push_str("<!-- terrain assets -->\n");
        s.push_str(&asset);
        s.push('\n');
    }
    s.push_str(&robot_xml[open..at]);
    s.push_str("\n<!-- terrain -->\n");
    s.push_str(inner);
    s.push_str("\n<!-- robot -->");
    s.push_str(&robot_xml[at..]);
    Ok(s)
}

/// `(start of the tag, just after its `>`)` of the first `<name>` or `<name attr="...">` outside
/// comments.
fn open_tag(xml: &str, name: &str) -> Option<(usize, usize)> {
    let pat = format!("<{name}");
    let mut from = 0;
    while let Some(i) = find_outside_comments(xml, &pat, from) {
        let after = i + pat.len();
        match xml[after..].chars().next() {
            Some('>') => return Some((i, after + 1)),
            Some(c) if c.is_whitespace() => {
                let close = xml[after..].find('>')? + after;
                if xml[..close].ends_with('/') {
                    return None; // `<worldbody/>`: nothing to paste into
                }
                return Some((i, close + 1));
            }
            _ => from = after,
        }
    }
    None
}

/// The first `pat` at or after `from` that is not inside an XML comment.
fn find_outside_comments(xml: &str, pat: &str, from: usize) -> Option<usize> {
    let mut i = from;
    loop {
        let next = xml[i..].find(pat).map(|k| k + i)?;
        // Is `next` inside a comment that started before it?
        let before = &xml[..next];
        match (before.rfind("<!--"), before.rfind("-->")) {
            (Some(o), c) if c.is_none_or(|c| c < o) => {
                let end = xml[o..].find("-->")? + o + 3;
                i = end.max(next + 1);
            }
            _ => return Some(next),
        }
    }
}

fn strip_comments(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some(o) = rest.find("<!--") {
        out.push_str(&rest[..o]);
        match rest[o..].find("-->") {
            Some(c) => rest = &rest[o + c + 3..],
            None => return out,
        }
    }
    out.push_str(rest);
    out
}
