//! Where the samples go: the key expressions of the three topics, as rmw_zenoh (ROS 2 Jazzy)
//! lays out a topic — `<domain>/<fully qualified name without the leading slash>/<DDS type
//! name>/<type hash>` — and the attachment rmw_zenoh puts on every sample.
//!
//! | topic | direction | type |
//! |---|---|---|
//! | `/<ns>/joint_states` | robot → Spinal | `sensor_msgs/msg/JointState` |
//! | `/<ns>/joint_commands` | Spinal → robot | `sensor_msgs/msg/JointState` |
//! | `/<ns>/spinal/diagnostics` | Spinal → anyone | `std_msgs/msg/String` |

/// `sensor_msgs/msg/JointState`: its DDS name and its Jazzy type hash (REP 2016, RIHS01).
pub const JOINT_STATE: (&str, &str) = (
    "sensor_msgs::msg::dds_::JointState_",
    "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
);
/// `std_msgs/msg/String`.
pub const STRING: (&str, &str) = (
    "std_msgs::msg::dds_::String_",
    "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
);

/// The key expression of topic `name` (a ROS name: `/quad/joint_states`, or relative to
/// `namespace`) of type `ty` in ROS domain `domain`.
pub fn key(domain: u32, namespace: &str, name: &str, ty: (&str, &str)) -> String {
    let full = if name.starts_with('/') {
        name.to_string()
    } else {
        let ns = namespace.trim_end_matches('/');
        format!("{ns}/{name}")
    };
    let full = full.trim_start_matches('/');
    format!("{domain}/{full}/{}/{}", ty.0, ty.1)
}

/// Checks a ROS name (namespace or topic): `/`-separated tokens of letters, digits and `_`,
/// none starting with a digit, no empty token except a leading `/`.
pub fn check_name(what: &str, s: &str) -> Result<(), String> {
    let body = s.strip_prefix('/').unwrap_or(s);
    if body.is_empty() {
        return if what == "namespace" {
            Ok(())
        } else {
            Err(format!("the {what} is empty"))
        };
    }
    for token in body.split('/') {
        let ok = !token.is_empty()
            && !token.starts_with(|c: char| c.is_ascii_digit())
            && token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            return Err(format!(
                "the {what} `{s}` is not a ROS name (tokens of letters, digits and `_`, separated by `/`, none starting with a digit)"
            ));
        }
    }
    Ok(())
}

/// The attachment rmw_zenoh (Jazzy) writes on every sample and requires on every sample it
/// takes: the publisher's sequence number (int64), the source timestamp (int64, ns since the
/// Unix epoch), and its 16-byte GID, in zenoh-ext serialization: 8 + 8 bytes little endian,
/// then the array's length as a LEB128 varint (16) and its bytes. 33 bytes.
pub fn attachment(sequence: i64, timestamp_ns: i64, gid: &[u8; 16]) -> [u8; 33] {
    let mut a = [0u8; 33];
    a[..8].copy_from_slice(&sequence.to_le_bytes());
    a[8..16].copy_from_slice(&timestamp_ns.to_le_bytes());
    a[16] = 16;
    a[17..].copy_from_slice(gid);
    a
}

/// The fields of an rmw_zenoh attachment, if `a` is one.
pub fn parse_attachment(a: &[u8]) -> Option<(i64, i64, [u8; 16])> {
    if a.len() != 33 || a[16] != 16 {
        return None;
    }
    let mut s = [0u8; 8];
    s.copy_from_slice(&a[..8]);
    let mut t = [0u8; 8];
    t.copy_from_slice(&a[8..16]);
    let mut g = [0u8; 16];
    g.copy_from_slice(&a[17..]);
    Some((i64::from_le_bytes(s), i64::from_le_bytes(t), g))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_laid_out_as_rmw_zenoh_lays_out_topics() {
        assert_eq!(
            key(0, "", "joint_states", JOINT_STATE),
            "0/joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
        );
        assert!(
            key(2, "/quad", "joint_commands", JOINT_STATE).starts_with("2/quad/joint_commands/")
        );
        assert!(
            key(0, "/quad", "/other/x", STRING)
                .starts_with("0/other/x/std_msgs::msg::dds_::String_/")
        );
        assert!(check_name("namespace", "/quad/front").is_ok());
        assert!(check_name("namespace", "").is_ok());
        for bad in ["/quad//x", "/1quad", "/qu ad", "/quad/*"] {
            assert!(check_name("namespace", bad).is_err(), "{bad}");
        }
        let gid = [7u8; 16];
        let a = attachment(5, -3, &gid);
        assert_eq!(parse_attachment(&a), Some((5, -3, gid)));
        assert_eq!(parse_attachment(&a[..32]), None);
    }
}
