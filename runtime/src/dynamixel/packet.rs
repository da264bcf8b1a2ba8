//! Dynamixel Protocol 2.0 packets for both ends of a servo bus: the backend writes instruction
//! packets and reads status packets, the emulator the other way round.
//!
//! A packet is `FF FF FD 00`, the ID, a 2-byte little-endian length (of everything after it:
//! the instruction, the parameters and the CRC), the instruction, the parameters and a CRC-16
//! (polynomial 0x8005, initial value 0, not reflected) over everything before it, header
//! included. Inside the instruction and parameters, every `FF FF FD` is followed by an extra
//! `FD` ("byte stuffing"), so a header never occurs in a packet's body. A status packet's
//! instruction is 0x55 and its first parameter byte is the error field.

/// The four header bytes.
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// The ID every servo obeys (and none answers, except to ping and sync read).
pub const BROADCAST: u8 = 0xFE;
/// The longest packet body this side accepts (bytes after the length field): far beyond any
/// sync read or write of a leg's servos, and a bound on what a garbled length can allocate.
pub const MAX_BODY: usize = 1024;

/// The instructions Spinal uses (Protocol 2.0 numbers).
pub mod inst {
    pub const PING: u8 = 0x01;
    pub const READ: u8 = 0x02;
    pub const WRITE: u8 = 0x03;
    pub const SYNC_READ: u8 = 0x82;
    pub const SYNC_WRITE: u8 = 0x83;
    pub const STATUS: u8 = 0x55;
}

/// The status packet's error field: instruction and range errors, and the alert bit (a
/// hardware error is latched).
pub mod status_error {
    pub const INSTRUCTION: u8 = 0x02;
    pub const DATA_RANGE: u8 = 0x04;
    pub const DATA_LENGTH: u8 = 0x05;
    pub const ACCESS: u8 = 0x07;
    pub const ALERT: u8 = 0x80;
}

/// CRC-16 of Protocol 2.0: polynomial 0x8005, initial value 0, no reflection, no final XOR.
pub fn crc16(data: &[u8]) -> u16 {
    let mut crc: u16 = 0;
    for &b in data {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x8005
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// One packet, its body unstuffed. For a status packet `instruction` is [`inst::STATUS`] and
/// `params[0]` is the error field.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Packet {
    pub id: u8,
    pub instruction: u8,
    pub params: Vec<u8>,
}

impl Packet {
    pub fn new(id: u8, instruction: u8, params: Vec<u8>) -> Packet {
        Packet {
            id,
            instruction,
            params,
        }
    }

    /// A status packet: `error` (the error field), then `data`.
    pub fn status(id: u8, error: u8, data: &[u8]) -> Packet {
        let mut params = Vec::with_capacity(data.len() + 1);
        params.push(error);
        params.extend_from_slice(data);
        Packet::new(id, inst::STATUS, params)
    }

    /// A status packet's error field and data; `None` for an instruction packet or an empty one.
    pub fn status_parts(&self) -> Option<(u8, &[u8])> {
        (self.instruction == inst::STATUS && !self.params.is_empty())
            .then(|| (self.params[0], &self.params[1..]))
    }

    /// The bytes on the wire.
    pub fn encode(&self) -> Vec<u8> {
        let mut body = Vec::with_capacity(self.params.len() + 4);
        body.push(self.instruction);
        stuff(&self.params, &mut body);
        let len = body.len() + 2;
        let mut out = Vec::with_capacity(7 + len);
        out.extend_from_slice(&HEADER);
        out.push(self.id);
        out.extend_from_slice(&(len as u16).to_le_bytes());
        out.extend_from_slice(&body);
        let crc = crc16(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }
}

/// Appends `data` to `out` with an `FD` after every `FF FF FD`, looking back into `out` (the
/// instruction byte before the parameters counts).
fn stuff(data: &[u8], out: &mut Vec<u8>) {
    for &b in data {
        out.push(b);
        let n = out.len();
        if n >= 3 && out[n - 3..] == [0xFF, 0xFF, 0xFD] {
            out.push(0xFD);
        }
    }
}

/// The inverse of [`stuff`] over a whole body: the `FD` after each `FF FF FD` of the wire is
/// dropped (the pattern is matched on the wire bytes, so a sent `FF FF FD FD` survives).
fn unstuff(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len());
    let mut i = 0;
    while i < body.len() {
        out.push(body[i]);
        if i >= 2 && body[i - 2..=i] == [0xFF, 0xFF, 0xFD] && body.get(i + 1) == Some(&0xFD) {
            i += 1;
        }
        i += 1;
    }
    out
}

/// What [`decode`] found at the front of a byte stream.
#[derive(Debug, PartialEq, Eq)]
pub enum Decoded {
    /// A whole, valid packet, and how many bytes it (and any garbage before it) took.
    Packet(Packet, usize),
    /// Not enough bytes yet: read more and call again.
    Incomplete,
    /// A header whose packet is bad (`why`); skip `skip` bytes and call again.
    Bad { skip: usize, why: String },
}

/// The first packet in `buf`: garbage before a header is skipped, a packet whose length is
/// implausible or whose CRC does not match is reported as `Bad`.
pub fn decode(buf: &[u8]) -> Decoded {
    let Some(start) = buf.windows(4).position(|w| w == HEADER) else {
        // Keep up to three trailing bytes: they may begin a header.
        return if buf.len() > 3 {
            Decoded::Bad {
                skip: buf.len() - 3,
                why: "no packet header".into(),
            }
        } else {
            Decoded::Incomplete
        };
    };
    let p = &buf[start..];
    if p.len() < 7 {
        return Decoded::Incomplete;
    }
    let len = usize::from(u16::from_le_bytes([p[5], p[6]]));
    if !(3..=MAX_BODY).contains(&len) {
        return Decoded::Bad {
            skip: start + 4,
            why: format!("a packet length of {len} bytes"),
        };
    }
    if p.len() < 7 + len {
        return Decoded::Incomplete;
    }
    let crc_at = 7 + len - 2;
    let want = crc16(&p[..crc_at]);
    let got = u16::from_le_bytes([p[crc_at], p[crc_at + 1]]);
    if want != got {
        return Decoded::Bad {
            skip: start + 4,
            why: format!("a CRC of {got:#06x} where the bytes give {want:#06x}"),
        };
    }
    let body = unstuff(&p[7..crc_at]);
    Decoded::Packet(
        Packet::new(p[4], body[0], body[1..].to_vec()),
        start + 7 + len,
    )
}

/// A status packet's error field, as the protocol names it.
pub fn error_name(e: u8) -> String {
    let what = match e & 0x7F {
        0 => "no error",
        1 => "a result fail",
        2 => "an instruction error",
        3 => "a CRC error (the servo received a corrupt packet)",
        4 => "a data range error",
        5 => "a data length error",
        6 => "a data limit error",
        7 => "an access error",
        _ => "an unknown error",
    };
    format!("{what} (error field {e:#04x})")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_crc_is_the_protocols() {
        // CRC-16/BUYPASS check value, and the ping of ID 1 and its status packet (model 1030,
        // firmware 0x26) as the protocol's documentation prints them.
        assert_eq!(crc16(b"123456789"), 0xFEE8);
        let ping = Packet::new(1, inst::PING, vec![]).encode();
        assert_eq!(
            ping,
            [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E]
        );
        let status = Packet::status(1, 0, &[0x06, 0x04, 0x26]).encode();
        assert_eq!(
            status,
            [
                0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x55, 0x00, 0x06, 0x04, 0x26, 0x65, 0x5D
            ]
        );
    }

    #[test]
    fn packets_round_trip_through_stuffing_and_garbage() {
        let p = Packet::new(3, inst::WRITE, vec![0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x01]);
        let wire = p.encode();
        assert!(
            wire[8..].windows(4).any(|w| w == [0xFF, 0xFF, 0xFD, 0xFD]),
            "stuffed: {wire:02X?}"
        );
        let mut stream = vec![0x00, 0x12, 0xFF];
        stream.extend_from_slice(&wire);
        stream.extend_from_slice(&[0xFF, 0xFF]);
        match decode(&stream) {
            Decoded::Packet(q, used) => {
                assert_eq!(q, p);
                assert_eq!(used, 3 + wire.len());
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(decode(&wire[..wire.len() - 1]), Decoded::Incomplete);
        for params in [
            vec![0xFF, 0xFF, 0xFD, 0xFD],
            vec![0xFF, 0xFF, 0xFD, 0xFF, 0xFF, 0xFD, 0xFD, 0x00],
            vec![0xFD; 5],
        ] {
            let p = Packet::new(9, inst::SYNC_WRITE, params);
            match decode(&p.encode()) {
                Decoded::Packet(q, _) => assert_eq!(q, p),
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(decode(&[0xFF, 0xFF]), Decoded::Incomplete);
    }

    #[test]
    fn a_bad_crc_or_length_is_reported_not_trusted() {
        let mut wire = Packet::status(2, 0, &[1, 2, 3, 4]).encode();
        let n = wire.len();
        wire[n - 1] ^= 0x40;
        match decode(&wire) {
            Decoded::Bad { skip, why } => {
                assert_eq!(skip, 4);
                assert!(why.contains("CRC"), "{why}");
            }
            other => panic!("{other:?}"),
        }
        let huge = [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xFF, 0xFF, 0x55];
        assert!(matches!(decode(&huge), Decoded::Bad { .. }));
        assert!(matches!(decode(&[7; 40]), Decoded::Bad { skip: 37, .. }));
    }
}
