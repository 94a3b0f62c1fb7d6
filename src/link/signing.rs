//! MAVLink 2 message signing for the swarm link
//! (<https://mavlink.io/en/guide/message_signing.html>), pure: the caller
//! supplies the time, nothing here reads a clock or a socket.
//!
//! A signed frame ends with a 13-byte trailer: the link id, a 48-bit
//! timestamp in units of 10 µs since 2015-01-01 00:00:00 UTC, and the first
//! 48 bits of SHA-256 over the fleet key followed by the whole frame up to
//! and including the timestamp (start marker, header, payload, CRC, link id,
//! timestamp). The incompat flag 0x01 says the trailer is there, and is
//! covered by the CRC.
//!
//! - [`Key`]: the fleet key, 32 bytes, from a file of 64 hex characters or
//!   32 raw bytes.
//! - [`Signer`]: writes signed frames with strictly increasing timestamps on
//!   one link id.
//! - [`Verifier`]: accepts a frame only if its signature holds for the
//!   fleet key and its timestamp is newer than the last one accepted on its
//!   stream (source system, source component, link id); a stream not seen
//!   before may start at most [`Verifier::DEFAULT_WINDOW`] behind the
//!   newest timestamp known (the local clock or the newest accepted), as
//!   the spec says. It counts what it drops ([`VerifyStats`]).
//!
//! The SHA-256 is mavlink-core's ([`MAVLinkV2MessageRaw::calculate_signature`]);
//! its `SigningData` is not used because it reads the system clock and
//! answers a bare yes or no.
//!
//! ```
//! use firewatch::link::signing::{Key, Signer, Timestamp, Verifier};
//! use mavlink::dialects::ardupilotmega::{MavMessage, HEARTBEAT_DATA};
//! use mavlink::MavHeader;
//! use std::time::Duration;
//!
//! let key = Key::new([7; 32]);
//! let now = Timestamp::from_unix(Duration::from_secs(1_750_000_000));
//! let mut signer = Signer::new(key.clone(), 0);
//! let header = MavHeader { system_id: 3, component_id: 191, sequence: 0 };
//! let frame = signer
//!     .sign(header, &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()), now)
//!     .unwrap();
//! let mut verifier = Verifier::new(key);
//! assert!(verifier.verify(&frame, now).is_ok());
//! assert!(verifier.verify(&frame, now).is_err()); // a replay
//! assert_eq!(verifier.stats().replayed, 1);
//! ```

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use mavlink::{MAVLinkV2MessageRaw, MavHeader, Message};

use super::deframe::{
    Frame, Signature, CRC_LEN, IFLAG_SIGNED, SIGNATURE_LEN, STX_V1, STX_V2, V2_HEADER,
};
use super::Deframer;

/// Length of a fleet key.
pub const KEY_LEN: usize = 32;

/// Length of the signature value (the truncated SHA-256).
const VALUE_LEN: usize = 6;

/// The fleet's secret signing key.
#[derive(Clone, PartialEq, Eq)]
pub struct Key([u8; KEY_LEN]);

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Key(..)")
    }
}

/// Why a fleet key file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    /// The file could not be read.
    #[error("cannot read the fleet key file {}: {source}", path.display())]
    Read {
        /// The key file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The file holds something other than a key.
    #[error(
        "the fleet key file {} holds {problem}; it must hold 64 hex characters or exactly 32 raw bytes",
        path.display()
    )]
    Format {
        /// The key file.
        path: PathBuf,
        /// What is wrong with its contents.
        problem: KeyFormat,
    },
}

/// What is wrong with the contents of a key file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyFormat {
    /// Nothing (or only white space).
    #[error("nothing")]
    Empty,
    /// Hex digits, but not 64 of them.
    #[error("{0} hex characters")]
    HexLength(usize),
    /// Neither 32 bytes nor text of hex digits.
    #[error("{len} bytes, and byte {byte:#04x} at offset {offset} is not a hex digit")]
    NotHex {
        /// Length of the file, surrounding white space trimmed.
        len: usize,
        /// Offset of the first byte that is not a hex digit (after trimming).
        offset: usize,
        /// That byte.
        byte: u8,
    },
}

impl Key {
    /// A key from its bytes.
    pub fn new(bytes: [u8; KEY_LEN]) -> Key {
        Key(bytes)
    }

    /// The key's bytes.
    pub fn bytes(&self) -> &[u8; KEY_LEN] {
        &self.0
    }

    /// Read a key file: 64 hex characters (white space around them is
    /// ignored), or exactly 32 raw bytes. A file of 32 hex digits is refused
    /// rather than taken as raw bytes: it is a 16-byte key written in hex.
    pub fn load(path: impl AsRef<Path>) -> Result<Key, KeyError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| KeyError::Read {
            path: path.to_owned(),
            source,
        })?;
        Key::parse(&bytes).map_err(|problem| KeyError::Format {
            path: path.to_owned(),
            problem,
        })
    }

    /// A key from the contents of a key file (see [`Key::load`]).
    pub fn parse(contents: &[u8]) -> Result<Key, KeyFormat> {
        let all_hex = |b: &[u8]| b.iter().all(u8::is_ascii_hexdigit);
        if contents.len() == KEY_LEN && !all_hex(contents) {
            let mut k = [0u8; KEY_LEN];
            k.copy_from_slice(contents);
            return Ok(Key(k));
        }
        let text = contents.trim_ascii();
        if let Some(offset) = text.iter().position(|b| !b.is_ascii_hexdigit()) {
            return Err(KeyFormat::NotHex {
                len: text.len(),
                offset,
                byte: text[offset],
            });
        }
        match text.len() {
            0 => Err(KeyFormat::Empty),
            n if n == 2 * KEY_LEN => {
                let mut k = [0u8; KEY_LEN];
                for (slot, pair) in k.iter_mut().zip(text.chunks(2)) {
                    *slot = (hex_digit(pair[0]) << 4) | hex_digit(pair[1]);
                }
                Ok(Key(k))
            }
            n => Err(KeyFormat::HexLength(n)),
        }
    }

    /// The key as 64 lower-case hex characters (the key file format).
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }
}

fn hex_digit(c: u8) -> u8 {
    match c {
        b'0'..=b'9' => c - b'0',
        b'a'..=b'f' => c - b'a' + 10,
        _ => c - b'A' + 10,
    }
}

/// A signature timestamp: 48 bits, in units of 10 µs since
/// 2015-01-01 00:00:00 UTC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Timestamp(u64);

impl Timestamp {
    /// 2015-01-01 00:00:00 UTC in seconds since the Unix epoch.
    pub const EPOCH_UNIX_SECS: u64 = 1_420_070_400;
    /// The largest timestamp 48 bits hold (in the year 2104).
    pub const MAX: Timestamp = Timestamp((1 << 48) - 1);

    /// From a count of 10 µs units, saturating at [`Timestamp::MAX`].
    pub fn from_units(units: u64) -> Timestamp {
        Timestamp(units.min(Self::MAX.0))
    }

    /// The count of 10 µs units since 2015-01-01.
    pub fn units(self) -> u64 {
        self.0
    }

    /// From a time since the Unix epoch; 0 before 2015.
    pub fn from_unix(since_epoch: Duration) -> Timestamp {
        let us = since_epoch
            .as_micros()
            .saturating_sub(Self::EPOCH_UNIX_SECS as u128 * 1_000_000);
        Timestamp::from_units(u64::try_from(us / 10).unwrap_or(u64::MAX))
    }

    /// From a wall-clock time the caller read (e.g. `SystemTime::now()`).
    pub fn from_system_time(t: SystemTime) -> Timestamp {
        Timestamp::from_unix(t.duration_since(SystemTime::UNIX_EPOCH).unwrap_or_default())
    }
}

impl std::ops::Add<Duration> for Timestamp {
    type Output = Timestamp;

    /// Later by `d` (to the 10 µs unit below), saturating.
    fn add(self, d: Duration) -> Timestamp {
        Timestamp::from_units(self.0.saturating_add(units_of(d)))
    }
}

fn units_of(d: Duration) -> u64 {
    u64::try_from(d.as_micros() / 10).unwrap_or(u64::MAX)
}

/// Why a frame could not be signed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SignError {
    /// The swarm link uses 8-bit system ids.
    #[error("system id {0} does not fit a MAVLink 2 header's 8 bits")]
    SystemId(u32),
    /// The signer already used the last 48-bit timestamp.
    #[error("the signing timestamp reached its 48-bit maximum")]
    TimestampExhausted,
}

/// Writes signed MAVLink 2 frames on one link.
#[derive(Debug, Clone)]
pub struct Signer {
    key: Key,
    link_id: u8,
    last: Option<Timestamp>,
}

impl Signer {
    /// A signer for link `link_id` (one per link of the sending system).
    pub fn new(key: Key, link_id: u8) -> Signer {
        Signer {
            key,
            link_id,
            last: None,
        }
    }

    /// The link id it signs with.
    pub fn link_id(&self) -> u8 {
        self.link_id
    }

    /// The timestamp of the last frame signed.
    pub fn last_timestamp(&self) -> Option<Timestamp> {
        self.last
    }

    /// One signed MAVLink 2 frame of `msg` from `header`, stamped `now`,
    /// or one unit after the previous frame when `now` is not later (the
    /// spec's strictly increasing timestamps, whatever the clock does).
    pub fn sign<M: Message>(
        &mut self,
        header: MavHeader,
        msg: &M,
        now: Timestamp,
    ) -> Result<Vec<u8>, SignError> {
        if header.system_id > u8::MAX as u32 {
            return Err(SignError::SystemId(header.system_id));
        }
        let ts = match self.last {
            Some(Timestamp::MAX) => return Err(SignError::TimestampExhausted),
            Some(last) if now <= last => Timestamp(last.0 + 1),
            _ => now,
        };
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message_for_signing(header, msg);
        *raw.signature_link_id_mut() = self.link_id;
        raw.signature_timestamp_bytes_mut()
            .copy_from_slice(&ts.0.to_le_bytes()[..6]);
        let mut value = [0u8; VALUE_LEN];
        raw.calculate_signature(self.key.bytes(), &mut value);
        raw.signature_value_mut().copy_from_slice(&value);
        self.last = Some(ts);
        Ok(raw.raw_bytes().to_vec())
    }
}

/// Bytes of one signed MAVLink 2 frame of `msg` on the air: start byte
/// and header (10), the payload without its trailing zero bytes, checksum
/// (2) and signature (13). What the radio medium charges airtime for.
pub fn signed_len<M: Message>(msg: &M) -> usize {
    let mut raw = MAVLinkV2MessageRaw::new();
    let header = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    raw.serialize_message_for_signing(header, msg);
    raw.raw_bytes().len()
}

/// Why a frame was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Rejected {
    /// MAVLink 1, or MAVLink 2 without a signature.
    #[error("unsigned frame")]
    Unsigned,
    /// Not one whole MAVLink 2 frame (or one with 32-bit system ids).
    #[error("not a whole MAVLink 2 frame")]
    Malformed,
    /// The signature does not hold for the fleet key: forged, altered, or
    /// signed with another key.
    #[error("bad signature")]
    BadSignature,
    /// A good signature, but a timestamp not newer than the stream's last
    /// one (a replay), or a new stream too far in the past.
    #[error("timestamp {} not newer than {}", timestamp.units(), newest.units())]
    Replayed {
        /// The frame's timestamp.
        timestamp: Timestamp,
        /// What it had to be newer than (the stream's last timestamp, or
        /// the window's start for a new stream).
        newest: Timestamp,
    },
}

/// What a verifier has seen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VerifyStats {
    /// Frames accepted.
    pub accepted: u64,
    /// Dropped: unsigned (MAVLink 1, or MAVLink 2 without signature).
    pub unsigned: u64,
    /// Dropped: the signature does not hold (forged, altered, other key).
    pub bad_signature: u64,
    /// Dropped: validly signed but replayed or too old.
    pub replayed: u64,
    /// Dropped: not a whole MAVLink 2 frame.
    pub malformed: u64,
}

impl VerifyStats {
    /// Every frame dropped.
    pub fn dropped(&self) -> u64 {
        self.unsigned + self.bad_signature + self.replayed + self.malformed
    }
}

/// A signature stream: source system, source component, link id.
type Stream = (u8, u8, u8);

/// Accepts only frames signed with the fleet key, each newer than the last
/// of its stream.
#[derive(Debug, Clone)]
pub struct Verifier {
    key: Key,
    window: u64,
    newest: Timestamp,
    streams: HashMap<Stream, Timestamp>,
    stats: VerifyStats,
}

impl Verifier {
    /// How far behind the newest known timestamp a new stream may start:
    /// one minute, as the spec and pymavlink have it.
    pub const DEFAULT_WINDOW: Duration = Duration::from_secs(60);

    /// A verifier for the fleet key, with the default window.
    pub fn new(key: Key) -> Verifier {
        Verifier::with_window(key, Self::DEFAULT_WINDOW)
    }

    /// A verifier whose new streams may start up to `window` in the past.
    pub fn with_window(key: Key, window: Duration) -> Verifier {
        Verifier {
            key,
            window: units_of(window),
            newest: Timestamp(0),
            streams: HashMap::new(),
            stats: VerifyStats::default(),
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> VerifyStats {
        self.stats
    }

    /// Check one whole frame (start marker to signature) at local time
    /// `now`; the frame's CRC is not checked here (the deframer does).
    /// The signature is checked before the timestamp, so forged frames
    /// count as bad signatures and never move a stream's timestamp.
    pub fn verify(&mut self, frame: &[u8], now: Timestamp) -> Result<Signature, Rejected> {
        let verdict = self.judge(frame, now);
        let s = &mut self.stats;
        match verdict {
            Ok(_) => s.accepted += 1,
            Err(Rejected::Unsigned) => s.unsigned += 1,
            Err(Rejected::Malformed) => s.malformed += 1,
            Err(Rejected::BadSignature) => s.bad_signature += 1,
            Err(Rejected::Replayed { .. }) => s.replayed += 1,
        }
        verdict
    }

    fn judge(&mut self, frame: &[u8], now: Timestamp) -> Result<Signature, Rejected> {
        match frame.first() {
            Some(&STX_V1) => return Err(Rejected::Unsigned),
            Some(&STX_V2) if frame.len() >= V2_HEADER => {}
            _ => return Err(Rejected::Malformed),
        }
        let flags = frame[2];
        if flags & IFLAG_SIGNED == 0 {
            return Err(Rejected::Unsigned);
        }
        let total = V2_HEADER + frame[1] as usize + CRC_LEN + SIGNATURE_LEN;
        if flags != IFLAG_SIGNED || frame.len() != total {
            return Err(Rejected::Malformed);
        }
        let mut trailer = [0u8; SIGNATURE_LEN];
        trailer.copy_from_slice(&frame[total - SIGNATURE_LEN..]);
        let sig = Signature::from_bytes(&trailer);

        let mut buf = [0u8; mavlink::consts::MAX_FRAME_SIZE];
        buf[..total].copy_from_slice(frame);
        let raw = MAVLinkV2MessageRaw::from_bytes_unparsed(buf);
        let mut value = [0u8; VALUE_LEN];
        raw.calculate_signature(self.key.bytes(), &mut value);
        if value != sig.value {
            return Err(Rejected::BadSignature);
        }

        let ts = Timestamp(sig.timestamp);
        let stream = (frame[5], frame[6], sig.link_id);
        let floor = match self.streams.get(&stream) {
            Some(&last) if ts <= last => {
                return Err(Rejected::Replayed {
                    timestamp: ts,
                    newest: last,
                })
            }
            Some(_) => None,
            None => Some(Timestamp(
                self.newest.max(now).0.saturating_sub(self.window),
            )),
        };
        if let Some(floor) = floor.filter(|f| ts < *f) {
            return Err(Rejected::Replayed {
                timestamp: ts,
                newest: floor,
            });
        }
        self.streams.insert(stream, ts);
        self.newest = self.newest.max(ts);
        Ok(sig)
    }

    /// Push one datagram into `deframer` and hand every frame whose
    /// signature holds to `f`; the deframer counts what is not a frame, this
    /// verifier what is not signed right. A datagram is whole: a frame it
    /// leaves incomplete is counted as truncated and dropped, so that it
    /// cannot hold back the frames of the next one.
    pub fn feed<M: Message>(
        &mut self,
        deframer: &mut Deframer<M>,
        bytes: &[u8],
        now: Timestamp,
        mut f: impl FnMut(Frame<M>, Signature),
    ) {
        deframer.push(bytes);
        deframer.finish();
        while let Some(frame) = deframer.next() {
            let raw = deframer.frame_bytes().expect("the frame just returned");
            if let Ok(sig) = self.verify(raw, now) {
                f(frame, sig);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::deframe::crc16;
    use crate::link::dialect::{FwPhase, FwRole, SwarmMessage, FW_BID_DATA, FW_STATUS_DATA};
    use crate::link::swarm::COMPANION_COMPONENT;
    use mavlink::dialects::ardupilotmega::MavMessage;
    use mavlink::MessageData;

    fn key(b: u8) -> Key {
        Key::new([b; KEY_LEN])
    }

    /// 2025-06-15 14:26:40 UTC.
    fn t0() -> Timestamp {
        Timestamp::from_unix(Duration::from_secs(1_750_000_000))
    }

    fn header(system_id: u32) -> MavHeader {
        MavHeader {
            system_id,
            component_id: COMPANION_COMPONENT,
            sequence: 42,
        }
    }

    fn status() -> SwarmMessage {
        SwarmMessage::FW_STATUS(FW_STATUS_DATA {
            time_boot_ms: 123_456,
            lat: -353_632_610,
            lon: 1_491_652_300,
            relative_alt: 30_000,
            sector_lat: -353_630_000,
            sector_lon: 1_491_650_000,
            orbit_radius: 40.0,
            battery_remaining: 1_500,
            role: FwRole::FW_ROLE_FOLLOWER,
            coalition: 1,
            sector: 3,
            phase: FwPhase::FW_PHASE_ORBITING,
            leader_system: 2,
            ..Default::default()
        })
    }

    fn bid() -> SwarmMessage {
        SwarmMessage::FW_BID(FW_BID_DATA {
            amount: 12.5,
            leader: 1,
            follower: 4,
            seq: 7,
            target_system: 8,
            target_component: COMPANION_COMPONENT,
            sector: 2,
        })
    }

    /// The payload range of an unsigned-header MAVLink 2 frame.
    fn payload(frame: &[u8]) -> std::ops::Range<usize> {
        V2_HEADER..V2_HEADER + frame[1] as usize
    }

    /// Recompute a frame's CRC after tampering, as a forger would.
    fn fix_crc(frame: &mut [u8], extra: u8) {
        let end = V2_HEADER + frame[1] as usize;
        let crc = crc16(&frame[1..end], extra);
        frame[end..end + 2].copy_from_slice(&crc.to_le_bytes());
    }

    #[test]
    fn a_good_frame_is_accepted_and_decodes() {
        let mut s = Signer::new(key(1), 3);
        let frame = s.sign(header(5), &status(), t0()).unwrap();
        assert_eq!(frame[2], IFLAG_SIGNED);
        let mut v = Verifier::new(key(1));
        let sig = v.verify(&frame, t0()).unwrap();
        assert_eq!((sig.link_id, sig.timestamp), (3, t0().units()));
        assert_eq!(v.stats().accepted, 1);
        // The deframer reads it like any signed frame.
        let mut d = Deframer::<SwarmMessage>::new();
        d.push(&frame);
        let (h, _, m) = d.next().unwrap();
        assert_eq!((h, m), (header(5), status()));
        assert_eq!(d.signature(), Some(sig));
    }

    #[test]
    fn what_is_not_signed_right_is_dropped_and_counted() {
        let mut s = Signer::new(key(1), 0);
        let mut v = Verifier::new(key(1));
        let mut now = t0();
        let mut next = |s: &mut Signer, m: &SwarmMessage| {
            now = now + Duration::from_millis(10);
            (s.sign(header(5), m, now).unwrap(), now)
        };

        let (good, at) = next(&mut s, &bid());
        assert!(v.verify(&good, at).is_ok());

        let mut unsigned = Vec::new();
        mavlink::write_v2_msg(&mut unsigned, header(5), &bid()).unwrap();
        assert_eq!(v.verify(&unsigned, at), Err(Rejected::Unsigned));
        let mut v1 = Vec::new();
        let heartbeat = MavMessage::HEARTBEAT(Default::default());
        mavlink::write_v1_msg(&mut v1, header(5), &heartbeat).unwrap();
        assert_eq!(v.verify(&v1, at), Err(Rejected::Unsigned));

        let (other, at) = next(&mut Signer::new(key(2), 0), &bid());
        assert_eq!(v.verify(&other, at), Err(Rejected::BadSignature));

        let (mut flipped, at) = next(&mut s, &bid());
        let p = payload(&flipped);
        flipped[p.start + 3] ^= 0x01;
        assert_eq!(v.verify(&flipped, at), Err(Rejected::BadSignature));

        assert_eq!(
            v.verify(&good, at),
            Err(Rejected::Replayed {
                timestamp: t0() + Duration::from_millis(10),
                newest: t0() + Duration::from_millis(10),
            })
        );
        let st = v.stats();
        assert_eq!(
            (st.accepted, st.unsigned, st.bad_signature, st.replayed),
            (1, 2, 2, 1),
            "{st:?}"
        );
        assert_eq!(st.dropped(), st.unsigned + 3);
        // The signer's frames still pass after all that.
        let (fresh, at) = next(&mut s, &bid());
        assert!(v.verify(&fresh, at).is_ok());
    }

    #[test]
    fn a_tampered_frame_with_a_fixed_crc_passes_the_deframer_and_fails_the_signature() {
        let mut s = Signer::new(key(1), 0);
        let mut frame = s.sign(header(5), &bid(), t0()).unwrap();
        let p = payload(&frame);
        frame[p.start] ^= 0xFF; // the bid's amount
        fix_crc(&mut frame, FW_BID_DATA::EXTRA_CRC);
        let good = s.sign(header(5), &bid(), t0()).unwrap();
        let mut d = Deframer::<SwarmMessage>::new();
        let mut v = Verifier::new(key(1));
        let mut got = Vec::new();
        v.feed(&mut d, &[frame, good].concat(), t0(), |f, _| got.push(f.2));
        assert_eq!(got, vec![bid()]);
        assert_eq!(d.stats().frames, 2, "both frames' CRC held");
        assert_eq!((v.stats().accepted, v.stats().bad_signature), (1, 1));
    }

    #[test]
    fn a_frame_cut_at_the_end_of_a_datagram_does_not_hold_back_the_next_datagram() {
        let mut s = Signer::new(key(1), 0);
        let cut = s.sign(header(5), &status(), t0()).unwrap();
        let next = s.sign(header(5), &bid(), t0()).unwrap();
        // The cut frame's header promises more bytes than the next datagram
        // has: a stream deframer would wait for them.
        let kept = 12;
        assert!(cut.len() - kept > next.len());
        let mut d = Deframer::<SwarmMessage>::new();
        let mut v = Verifier::new(key(1));
        let mut got = Vec::new();
        v.feed(&mut d, &cut[..kept], t0(), |f, _| got.push(f.2));
        assert!(got.is_empty());
        v.feed(&mut d, &next, t0(), |f, _| got.push(f.2));
        assert_eq!(got, vec![bid()], "{:?}", d.stats());
        assert_eq!(d.stats().truncated, 1, "{:?}", d.stats());
        assert_eq!(v.stats().accepted, 1);
    }

    #[test]
    fn timestamps_strictly_increase_whatever_the_clock_says() {
        let mut s = Signer::new(key(1), 0);
        let mut last = None;
        for now in [
            t0(),
            t0(),
            Timestamp::from_units(5),
            (t0() + Duration::from_secs(1)),
        ] {
            let f = s.sign(header(5), &status(), now).unwrap();
            let mut trailer = [0u8; SIGNATURE_LEN];
            trailer.copy_from_slice(&f[f.len() - SIGNATURE_LEN..]);
            let ts = Signature::from_bytes(&trailer).timestamp;
            assert!(last.is_none_or(|l| ts > l), "{ts} after {last:?}");
            last = Some(ts);
        }
        assert_eq!(last, Some((t0() + Duration::from_secs(1)).units()));
        s.last = Some(Timestamp::MAX);
        assert_eq!(
            s.sign(header(5), &status(), t0()),
            Err(SignError::TimestampExhausted)
        );
        assert_eq!(
            Signer::new(key(1), 0).sign(header(300), &status(), t0()),
            Err(SignError::SystemId(300))
        );
    }

    #[test]
    fn streams_are_per_system_component_and_link() {
        let mut v = Verifier::new(key(1));
        let sign =
            |h: MavHeader, link: u8| Signer::new(key(1), link).sign(h, &status(), t0()).unwrap();
        // The same timestamp on four streams.
        let first = sign(header(5), 0);
        let streams = [
            first.clone(),
            sign(header(5), 1),
            sign(header(6), 0),
            sign(
                MavHeader {
                    component_id: 1,
                    ..header(5)
                },
                0,
            ),
        ];
        for f in &streams {
            assert!(v.verify(f, t0()).is_ok());
        }
        assert!(matches!(
            v.verify(&first, t0()),
            Err(Rejected::Replayed { .. })
        ));
        assert_eq!((v.stats().accepted, v.stats().replayed), (4, 1));
    }

    #[test]
    fn a_new_stream_may_start_at_most_a_window_in_the_past() {
        let mut v = Verifier::new(key(1));
        let now = t0();
        let old = now.units() - units_of(Duration::from_secs(61));
        let recent = now.units() - units_of(Duration::from_secs(59));
        let f_old = Signer::new(key(1), 0)
            .sign(header(5), &status(), Timestamp::from_units(old))
            .unwrap();
        let f_recent = Signer::new(key(1), 0)
            .sign(header(6), &status(), Timestamp::from_units(recent))
            .unwrap();
        assert!(matches!(
            v.verify(&f_old, now),
            Err(Rejected::Replayed { .. })
        ));
        assert!(v.verify(&f_recent, now).is_ok());
        // A stream already known only has to beat its own last timestamp.
        let later = Signer::new(key(1), 0)
            .sign(header(6), &status(), Timestamp::from_units(recent + 1))
            .unwrap();
        assert!(v.verify(&later, now + Duration::from_secs(3600)).is_ok());
    }

    #[test]
    fn truncated_or_padded_frames_are_malformed() {
        let frame = Signer::new(key(1), 0)
            .sign(header(5), &bid(), t0())
            .unwrap();
        let mut v = Verifier::new(key(1));
        assert_eq!(
            v.verify(&frame[..frame.len() - 1], t0()),
            Err(Rejected::Malformed)
        );
        assert_eq!(
            v.verify(&[frame.as_slice(), &[0]].concat(), t0()),
            Err(Rejected::Malformed)
        );
        assert_eq!(v.verify(&[], t0()), Err(Rejected::Malformed));
        assert_eq!(v.verify(b"hello", t0()), Err(Rejected::Malformed));
        assert_eq!(v.stats().malformed, 4);
        assert!(v.verify(&frame, t0()).is_ok());
    }

    #[test]
    fn key_files() {
        let dir = std::env::temp_dir().join(format!("firewatch-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, b: &[u8]| {
            let p = dir.join(name);
            std::fs::write(&p, b).unwrap();
            p
        };
        let k: [u8; 32] = std::array::from_fn(|i| (i * 37 + 11) as u8);
        let hex: String = k.iter().map(|b| format!("{b:02X}")).collect();
        assert_eq!(Key::load(write("raw", &k)).unwrap(), Key::new(k));
        let text = format!("  {hex}\n");
        assert_eq!(
            Key::load(write("hex", text.as_bytes())).unwrap(),
            Key::new(k)
        );
        assert_eq!(Key::new(k).to_hex(), hex.to_lowercase());

        let e = Key::load(write("short", &hex.as_bytes()[..32])).unwrap_err();
        assert!(matches!(
            e,
            KeyError::Format {
                problem: KeyFormat::HexLength(32),
                ..
            }
        ));
        let msg = e.to_string();
        assert!(
            msg.contains("short") && msg.contains("32 hex characters"),
            "{msg}"
        );

        let e = Key::load(write("bad", format!("{}zz", &hex[..62]).as_bytes())).unwrap_err();
        assert!(
            matches!(
                e,
                KeyError::Format {
                    problem: KeyFormat::NotHex {
                        offset: 62,
                        byte: b'z',
                        ..
                    },
                    ..
                }
            ),
            "{e}"
        );
        let e = Key::load(write("empty", b"\n")).unwrap_err();
        assert!(matches!(
            e,
            KeyError::Format {
                problem: KeyFormat::Empty,
                ..
            }
        ));

        let missing = dir.join("missing");
        let e = Key::load(&missing).unwrap_err();
        assert!(matches!(e, KeyError::Read { .. }));
        assert!(e.to_string().contains("missing"), "{e}");
        assert_eq!(format!("{:?}", Key::new(k)), "Key(..)");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn timestamps_count_10_us_since_2015() {
        assert_eq!(
            Timestamp::from_unix(Duration::from_secs(Timestamp::EPOCH_UNIX_SECS)),
            Timestamp::from_units(0)
        );
        assert_eq!(
            Timestamp::from_unix(Duration::from_secs(Timestamp::EPOCH_UNIX_SECS + 1)).units(),
            100_000
        );
        assert_eq!(Timestamp::from_unix(Duration::ZERO).units(), 0);
        assert_eq!(Timestamp::from_units(u64::MAX), Timestamp::MAX);
        let t = SystemTime::UNIX_EPOCH + Duration::from_micros(1_750_000_000_000_123);
        assert_eq!(
            Timestamp::from_system_time(t).units(),
            (1_750_000_000_000_123 - 1_420_070_400_000_000) / 10
        );
    }
}
