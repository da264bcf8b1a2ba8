//! A scene is a robot MJCF with a terrain pasted into its `<worldbody>`. A terrain file is a
//! small MJCF document `<mujoco><worldbody> ... </worldbody></mujoco>` whose world-body
//! children (geoms, usually) are inserted, as text, right after the robot's `<worldbody>` tag.
//! The robot file itself has no floor. Both must be self-contained (no `<include>`, no mesh
//! files): the scene is compiled from a string.

/// The robot MJCF with the terrain's world-body content inserted.
pub fn compose(robot_xml: &str, terrain_xml: &str) -> Result<String, String> {
    let inner = world_body(terrain_xml).ok_or(
        "the terrain has no `<worldbody>...</worldbody>` (a terrain file is \
         `<mujoco><worldbody> geoms </worldbody></mujoco>`)",
    )?;
    let open = robot_xml
        .find("<worldbody>")
        .ok_or("the robot MJCF has no `<worldbody>` tag")?;
    let at = open + "<worldbody>".len();
    let mut s = String::with_capacity(robot_xml.len() + inner.len() + 32);
    s.push_str(&robot_xml[..at]);
    s.push_str("\n<!-- terrain -->\n");
    s.push_str(inner);
    s.push_str("\n<!-- robot -->");
    s.push_str(&robot_xml[at..]);
    Ok(s)
}

fn world_body(xml: &str) -> Option<&str> {
    let start = xml.find("<worldbody>")? + "<worldbody>".len();
    let end = xml[start..].find("</worldbody>")? + start;
    Some(&xml[start..end])
}
