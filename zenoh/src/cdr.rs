//! ROS 2 messages in CDR, as rmw_zenoh carries them: the 4-byte encapsulation header
//! (`00 01 00 00`: plain CDR, little endian), then the fields with each primitive aligned to its
//! size, counted from the end of the header (XCDR1). Two messages: `sensor_msgs/msg/JointState`
//! (state in, commands out) and `std_msgs/msg/String` (the diagnostics topic).
//!
//! The decoder never trusts a length: every count and string length is checked against the
//! bytes left before anything is allocated.

/// `sensor_msgs/msg/JointState`: a header, then names and the three value arrays (each empty or
/// as long as `name`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointState {
    pub sec: i32,
    pub nanosec: u32,
    pub frame_id: String,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

pub const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Writes CDR after the encapsulation header; alignment counts from `base`.
struct Writer<'a> {
    out: &'a mut Vec<u8>,
    base: usize,
}

impl Writer<'_> {
    fn align(&mut self, n: usize) {
        while !(self.out.len() - self.base).is_multiple_of(n) {
            self.out.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.out.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.out.extend_from_slice(s.as_bytes());
        self.out.push(0);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        if !v.is_empty() {
            self.align(8);
        }
        for x in v {
            self.out.extend_from_slice(&x.to_le_bytes());
        }
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn align(&mut self, n: usize) -> Result<(), String> {
        let pad = (n - self.at % n) % n;
        self.take(pad).map(|_| ())
    }
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        if self.buf.len() - self.at < n {
            return Err(format!(
                "the message ends at byte {} where {n} more were expected",
                self.buf.len() + 4
            ));
        }
        let s = &self.buf[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, String> {
        self.align(4)?;
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn string(&mut self) -> Result<String, String> {
        let n = self.u32()? as usize;
        if n == 0 || n > self.buf.len() - self.at {
            return Err(format!("a string of {n} bytes does not fit the message"));
        }
        let b = self.take(n)?;
        if b[n - 1] != 0 {
            return Err("a string without its terminating NUL".into());
        }
        String::from_utf8(b[..n - 1].to_vec()).map_err(|_| "a string that is not UTF-8".into())
    }
    fn count(&mut self, each: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        if n.saturating_mul(each) > self.buf.len() - self.at {
            return Err(format!(
                "a sequence of {n} elements does not fit the message"
            ));
        }
        Ok(n)
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.count(8)?;
        if n > 0 {
            self.align(8)?;
        }
        let b = self.take(8 * n)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect())
    }
}

fn body(payload: &[u8]) -> Result<&[u8], String> {
    match payload {
        [0x00, 0x01, _, _, rest @ ..] => Ok(rest),
        [a, b, ..] => Err(format!(
            "encapsulation {a:02x} {b:02x}, not plain little-endian CDR (00 01)"
        )),
        _ => Err("a message shorter than its encapsulation header".into()),
    }
}

impl JointState {
    /// The message's bytes (encapsulation header included), appended to `out` after clearing it.
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.clear();
        out.extend_from_slice(&ENCAPSULATION);
        let mut w = Writer { out, base: 4 };
        w.u32(self.sec as u32);
        w.u32(self.nanosec);
        w.string(&self.frame_id);
        w.u32(self.name.len() as u32);
        for n in &self.name {
            w.string(n);
        }
        w.f64s(&self.position);
        w.f64s(&self.velocity);
        w.f64s(&self.effort);
    }

    pub fn decode(payload: &[u8]) -> Result<JointState, String> {
        let mut r = Reader {
            buf: body(payload)?,
            at: 0,
        };
        let sec = r.u32()? as i32;
        let nanosec = r.u32()?;
        let frame_id = r.string()?;
        let n = r.count(5)?;
        let mut name = Vec::with_capacity(n);
        for _ in 0..n {
            name.push(r.string()?);
        }
        let position = r.f64s()?;
        let velocity = r.f64s()?;
        let effort = r.f64s()?;
        for (what, v) in [
            ("position", &position),
            ("velocity", &velocity),
            ("effort", &effort),
        ] {
            if !v.is_empty() && v.len() != name.len() {
                return Err(format!(
                    "{} names but {} {what} values",
                    name.len(),
                    v.len()
                ));
            }
        }
        Ok(JointState {
            sec,
            nanosec,
            frame_id,
            name,
            position,
            velocity,
            effort,
        })
    }
}

/// `std_msgs/msg/String`.
pub fn encode_string(s: &str, out: &mut Vec<u8>) {
    out.clear();
    out.extend_from_slice(&ENCAPSULATION);
    Writer { out, base: 4 }.string(s);
}

pub fn decode_string(payload: &[u8]) -> Result<String, String> {
    Reader {
        buf: body(payload)?,
        at: 0,
    }
    .string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        s.split_whitespace()
            .map(|b| u8::from_str_radix(b, 16).unwrap())
            .collect()
    }

    #[test]
    fn joint_states_match_a_ros_serializer_byte_for_byte() {
        // Bytes from PyPI's `rosbags` (serialize_cdr, ROS 2 Jazzy types): an empty velocity
        // array has no padding; the doubles align to 8 from the end of the header.
        let want = hex(
            "00 01 00 00 01 00 00 00 02 00 00 00 03 00 00 00 61 62 00 00 02 00 00 00 03 00 00 00 \
             6a 30 00 00 04 00 00 00 6a 31 78 00 02 00 00 00 00 00 00 00 00 00 f0 3f 00 00 00 00 \
             00 00 00 40 00 00 00 00 02 00 00 00 00 00 00 00 00 00 08 40 00 00 00 00 00 00 10 40",
        );
        let m = JointState {
            sec: 1,
            nanosec: 2,
            frame_id: "ab".into(),
            name: vec!["j0".into(), "j1x".into()],
            position: vec![1.0, 2.0],
            velocity: vec![],
            effort: vec![3.0, 4.0],
        };
        let mut out = Vec::new();
        m.encode(&mut out);
        assert_eq!(out, want);
        assert_eq!(JointState::decode(&want).unwrap(), m);
        let want = hex(
            "00 01 00 00 01 00 00 00 02 00 00 00 04 00 00 00 61 62 63 00 01 00 00 00 02 00 00 00 \
             6a 00 00 00 00 00 00 00 00 00 00 00 01 00 00 00 00 00 00 00 00 00 14 40",
        );
        let m = JointState {
            sec: 1,
            nanosec: 2,
            frame_id: "abc".into(),
            name: vec!["j".into()],
            effort: vec![5.0],
            ..Default::default()
        };
        m.encode(&mut out);
        assert_eq!(out, want);
        assert_eq!(JointState::decode(&want).unwrap(), m);
    }

    #[test]
    fn a_bad_message_is_an_error_never_a_panic_or_a_huge_allocation() {
        let mut good = Vec::new();
        JointState {
            name: vec!["a".into()],
            position: vec![1.0],
            ..Default::default()
        }
        .encode(&mut good);
        for cut in 0..good.len() {
            assert!(JointState::decode(&good[..cut]).is_err(), "cut at {cut}");
        }
        // A name count of 2^32 - 1.
        let mut huge = good.clone();
        huge[20..24].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = JointState::decode(&huge).unwrap_err();
        assert!(e.contains("does not fit"), "{e}");
        let mut be = good.clone();
        be[1] = 0x00;
        assert!(
            JointState::decode(&be)
                .unwrap_err()
                .contains("encapsulation")
        );
        let mut s = Vec::new();
        encode_string("fault        none", &mut s);
        assert_eq!(decode_string(&s).unwrap(), "fault        none");
    }
}
