//! TAK Protocol version 1: a CoT event as a protocol-buffers `TakMessage`
//! (package `atakmap.commoncommo.protobuf.v1`, the `.proto` files
//! `takproto` and ATAK's commoncommo ship), written by a small encoder of
//! the few fields it has rather than by a protobuf crate and its
//! code generator (docs/operating-picture.md says why).
//!
//! Framing: on a mesh (UDP) each datagram is `0xbf`, the protocol version
//! as a varint (1), `0xbf`, then the message ([`mesh`]); on a stream
//! (TCP) each message is `0xbf`, its length as a varint, then the message
//! ([`stream`]).
//!
//! The messages, field numbers and wire types used:
//!
//! ```text
//! TakMessage { CotEvent cotEvent = 2; }
//! CotEvent   { string type = 1; string uid = 5; uint64 sendTime = 6;
//!              uint64 startTime = 7; uint64 staleTime = 8; string how = 9;
//!              double lat = 10; double lon = 11; double hae = 12;
//!              double ce = 13; double le = 14; Detail detail = 15; }
//! Detail     { string xmlDetail = 1; Contact contact = 2;
//!              Status status = 5; Track track = 7; }
//! Contact    { string callsign = 2; }
//! Status     { uint32 battery = 1; }
//! Track      { double speed = 1; double course = 2; }
//! ```

use super::event::Event;

/// The magic byte of every TAK Protocol header.
pub const MAGIC: u8 = 0xbf;
/// The protocol version this module writes.
pub const VERSION: u64 = 1;

/// Protocol-buffers wire types.
const VARINT: u8 = 0;
const FIXED64: u8 = 1;
const LEN: u8 = 2;

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8 & 0x7f) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(out: &mut Vec<u8>, field: u32, wire: u8) {
    varint(out, (u64::from(field) << 3) | u64::from(wire));
}

fn uint(out: &mut Vec<u8>, field: u32, v: u64) {
    // proto3: a zero scalar is not written.
    if v != 0 {
        key(out, field, VARINT);
        varint(out, v);
    }
}

fn double(out: &mut Vec<u8>, field: u32, v: f64) {
    if v != 0.0 {
        key(out, field, FIXED64);
        out.extend_from_slice(&v.to_le_bytes());
    }
}

fn bytes(out: &mut Vec<u8>, field: u32, b: &[u8]) {
    if !b.is_empty() {
        key(out, field, LEN);
        varint(out, b.len() as u64);
        out.extend_from_slice(b);
    }
}

fn message(out: &mut Vec<u8>, field: u32, inner: &[u8]) {
    // An empty sub-message is still present (it says the field is set).
    key(out, field, LEN);
    varint(out, inner.len() as u64);
    out.extend_from_slice(inner);
}

/// The `TakMessage` of `e`, without a header.
pub fn tak_message(e: &Event) -> Vec<u8> {
    let mut detail = Vec::new();
    bytes(&mut detail, 1, e.detail.xml.as_bytes());
    if let Some(c) = &e.detail.callsign {
        let mut contact = Vec::new();
        bytes(&mut contact, 2, c.as_bytes());
        message(&mut detail, 2, &contact);
    }
    if let Some(b) = e.detail.battery {
        let mut status = Vec::new();
        uint(&mut status, 1, u64::from(b));
        message(&mut detail, 5, &status);
    }
    if let Some((speed, course)) = e.detail.track {
        let mut track = Vec::new();
        double(&mut track, 1, speed);
        double(&mut track, 2, course);
        message(&mut detail, 7, &track);
    }
    let mut ev = Vec::with_capacity(128 + detail.len());
    bytes(&mut ev, 1, e.kind.as_bytes());
    bytes(&mut ev, 5, e.uid.as_bytes());
    uint(&mut ev, 6, e.time_ms);
    uint(&mut ev, 7, e.start_ms);
    uint(&mut ev, 8, e.stale_ms);
    bytes(&mut ev, 9, e.how.as_bytes());
    double(&mut ev, 10, e.lat);
    double(&mut ev, 11, e.lon);
    double(&mut ev, 12, e.hae);
    double(&mut ev, 13, e.ce);
    double(&mut ev, 14, e.le);
    message(&mut ev, 15, &detail);
    let mut tak = Vec::with_capacity(ev.len() + 4);
    message(&mut tak, 2, &ev);
    tak
}

/// A mesh (UDP) datagram: `0xbf 0x01 0xbf` and the message.
pub fn mesh(e: &Event) -> Vec<u8> {
    let mut out = vec![MAGIC];
    varint(&mut out, VERSION);
    out.push(MAGIC);
    out.extend_from_slice(&tak_message(e));
    out
}

/// A stream (TCP) message: `0xbf`, the length as a varint, the message.
pub fn stream(e: &Event) -> Vec<u8> {
    let m = tak_message(e);
    let mut out = vec![MAGIC];
    varint(&mut out, m.len() as u64);
    out.extend_from_slice(&m);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cot::event::Detail;

    fn event() -> Event {
        Event {
            uid: "firewatch.uav.4".into(),
            kind: "a-f-A-M-H-Q".into(),
            how: "m-g",
            time_ms: 1_700_000_000_000,
            start_ms: 1_700_000_000_000,
            stale_ms: 1_700_000_005_000,
            lat: 35.1,
            lon: -111.75,
            hae: 2200.0,
            ce: 6.0,
            le: 10.0,
            detail: Detail {
                callsign: Some("OBS-A1 (4)".into()),
                track: Some((12.5, 270.0)),
                battery: Some(80),
                xml: "<remarks>r</remarks>".into(),
            },
        }
    }

    #[test]
    fn varints_are_little_endian_base_128() {
        let mut v = Vec::new();
        varint(&mut v, 1);
        varint(&mut v, 300);
        varint(&mut v, 1_700_000_000_000);
        assert_eq!(&v[..3], &[0x01, 0xac, 0x02]);
        // 1.7e12 needs 41 bits: six bytes.
        assert_eq!(v.len(), 3 + 6);
    }

    #[test]
    fn a_mesh_datagram_has_the_header_then_the_cot_event_field() {
        let m = mesh(&event());
        assert_eq!(&m[..3], &[0xbf, 0x01, 0xbf]);
        // TakMessage field 2, length-delimited.
        assert_eq!(m[3], (2 << 3) | 2);
        // CotEvent field 1 (type) first.
        let len_bytes = if m[4] & 0x80 != 0 { 2 } else { 1 };
        assert_eq!(m[4 + len_bytes], (1 << 3) | 2);
        assert_eq!(m[5 + len_bytes] as usize, "a-f-A-M-H-Q".len());
        let s = String::from_utf8_lossy(&m);
        assert!(s.contains("OBS-A1 (4)") && s.contains("firewatch.uav.4"));
        // The latitude as a little-endian double after its key (field 10,
        // fixed64).
        let lat = [&[(10u8 << 3) | 1][..], &35.1f64.to_le_bytes()].concat();
        assert!(m.windows(9).any(|w| w == lat.as_slice()));
    }

    #[test]
    fn a_stream_message_says_its_length() {
        let s = stream(&event());
        let m = tak_message(&event());
        assert_eq!(s[0], 0xbf);
        let mut n = 0usize;
        let mut i = 1;
        let mut shift = 0;
        loop {
            n |= ((s[i] & 0x7f) as usize) << shift;
            shift += 7;
            i += 1;
            if s[i - 1] & 0x80 == 0 {
                break;
            }
        }
        assert_eq!(n, m.len());
        assert_eq!(&s[i..], m.as_slice());
    }
}
