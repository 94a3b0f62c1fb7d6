//! An incremental MAVLink 1 + 2 deframer: bytes in, in chunks of any size,
//! good frames out, and counters for everything else.
//!
//! Layout (<https://mavlink.io/en/guide/serialization.html>):
//!
//! ```text
//! MAVLink 1: FE len seq sysid compid msgid          payload[len] crc_lo crc_hi
//! MAVLink 2: FD len incompat compat seq sysid compid msgid[3 LE] payload[len] crc_lo crc_hi [signature 13]
//! ```
//!
//! The CRC is CRC-16/MCRF4XX over every byte after the start marker up to the
//! end of the payload, then the message's CRC_EXTRA byte
//! ([`mavlink::Message::extra_crc`]); a MAVLink 2 signature (incompat flag
//! 0x01) follows the CRC and is not covered by it. MAVLink 2 payloads arrive
//! with their trailing zero bytes cut off; [`mavlink::Message::parse`] pads
//! them back.
//!
//! Every byte pushed ends up in exactly one place: in a frame whose CRC
//! holds (`frame_bytes`, decoded or not), skipped as garbage
//! (`garbage_bytes`), or still buffered ([`Deframer::buffered`]). A candidate
//! frame that fails (unsupported incompat flags, unknown message id, bad CRC,
//! or cut off by [`Deframer::finish`]) is counted once, and the scan resumes at
//! the byte after its start marker: the length byte of a corrupt or truncated
//! frame is not trusted, so a good frame that began inside it is still found.
//! The price is that a start-marker value inside garbage counts as a bad
//! frame of its own.

use std::marker::PhantomData;

use mavlink::error::ParserError;
use mavlink::{MavHeader, MavlinkVersion, Message};

/// Start marker of a MAVLink 1 frame.
pub const STX_V1: u8 = 0xFE;
/// Start marker of a MAVLink 2 frame.
pub const STX_V2: u8 = 0xFD;
/// MAVLink 2 incompat flag: the frame carries a 13-byte signature.
pub const IFLAG_SIGNED: u8 = 0x01;
/// Length of a MAVLink 2 signature: link id, 48-bit timestamp, 48-bit value.
pub const SIGNATURE_LEN: usize = 13;

/// Start marker and header of a MAVLink 1 frame.
const V1_HEADER: usize = 6;
/// Start marker and header of a MAVLink 2 frame.
pub(crate) const V2_HEADER: usize = 10;
/// Length of the CRC after the payload.
pub(crate) const CRC_LEN: usize = 2;
/// Beyond this many consumed bytes at the front, `push` moves the rest down.
const COMPACT_AT: usize = 4096;

/// What a deframer has seen so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DeframeStats {
    /// Bytes pushed.
    pub bytes: u64,
    /// Good frames: CRC valid and payload decoded (returned to the caller).
    pub frames: u64,
    /// Of the good frames, how many were signed (MAVLink 2, incompat flag
    /// 0x01). The signature is skipped and exposed, not verified.
    pub signed: u64,
    /// Bytes in frames whose CRC held (good or undecodable).
    pub frame_bytes: u64,
    /// Bytes skipped outside any frame whose CRC held: noise between frames,
    /// and the bytes of rejected candidates.
    pub garbage_bytes: u64,
    /// Candidates whose CRC did not match.
    pub bad_crc: u64,
    /// Candidates whose message id the dialect does not know (so no
    /// CRC_EXTRA to check them with).
    pub unknown_id: u64,
    /// Frames whose CRC held but whose payload does not decode (e.g. an enum
    /// value the dialect does not define).
    pub undecodable: u64,
    /// MAVLink 2 candidates with an incompat flag other than signing set,
    /// which the spec says to drop.
    pub bad_flags: u64,
    /// Frames cut off by the end of a stream ([`Deframer::finish`]); at most
    /// one per stream end.
    pub truncated: u64,
}

impl DeframeStats {
    /// Bad frames of every kind: bad CRC, unknown id, undecodable,
    /// unsupported flags and truncated.
    pub fn total_bad(&self) -> u64 {
        self.bad_crc + self.unknown_id + self.undecodable + self.bad_flags + self.truncated
    }

    /// What was counted since `earlier` (a copy of the same deframer's
    /// stats), field by field.
    pub fn since(&self, earlier: &DeframeStats) -> DeframeStats {
        DeframeStats {
            bytes: self.bytes.saturating_sub(earlier.bytes),
            frames: self.frames.saturating_sub(earlier.frames),
            signed: self.signed.saturating_sub(earlier.signed),
            frame_bytes: self.frame_bytes.saturating_sub(earlier.frame_bytes),
            garbage_bytes: self.garbage_bytes.saturating_sub(earlier.garbage_bytes),
            bad_crc: self.bad_crc.saturating_sub(earlier.bad_crc),
            unknown_id: self.unknown_id.saturating_sub(earlier.unknown_id),
            undecodable: self.undecodable.saturating_sub(earlier.undecodable),
            bad_flags: self.bad_flags.saturating_sub(earlier.bad_flags),
            truncated: self.truncated.saturating_sub(earlier.truncated),
        }
    }
}

/// The signature trailer of a signed MAVLink 2 frame, as received.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signature {
    /// Link id.
    pub link_id: u8,
    /// Timestamp, 48 bits, in units of 10 µs since 2015-01-01 GMT.
    pub timestamp: u64,
    /// First 48 bits of the SHA-256 over key, frame and the fields above.
    pub value: [u8; 6],
}

impl Signature {
    /// Read a signature trailer.
    pub fn from_bytes(b: &[u8; SIGNATURE_LEN]) -> Signature {
        let mut ts = [0u8; 8];
        ts[..6].copy_from_slice(&b[1..7]);
        let mut value = [0u8; 6];
        value.copy_from_slice(&b[7..13]);
        Signature {
            link_id: b[0],
            timestamp: u64::from_le_bytes(ts),
            value,
        }
    }

    /// The trailer as sent.
    pub fn to_bytes(&self) -> [u8; SIGNATURE_LEN] {
        let mut b = [0u8; SIGNATURE_LEN];
        b[0] = self.link_id;
        b[1..7].copy_from_slice(&self.timestamp.to_le_bytes()[..6]);
        b[7..13].copy_from_slice(&self.value);
        b
    }
}

/// A decoded frame: who sent it, in which protocol version, and the message.
pub type Frame<M> = (MavHeader, MavlinkVersion, M);

/// Incremental deframer for dialect `M`: [`push`](Deframer::push) bytes, then
/// take frames with [`Iterator::next`] until it returns `None` (it needs
/// more bytes), or do both with [`feed`](Deframer::feed).
///
/// ```
/// use firewatch::link::Deframer;
/// use mavlink::dialects::ardupilotmega::{MavMessage, HEARTBEAT_DATA};
/// use mavlink::{MavHeader, MavlinkVersion};
///
/// let mut bytes = b"noise".to_vec();
/// let header = MavHeader { system_id: 255, component_id: 190, sequence: 0 };
/// let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
/// mavlink::write_versioned_msg(&mut bytes, MavlinkVersion::V2, header, &msg).unwrap();
///
/// let mut d = Deframer::<MavMessage>::new();
/// d.push(&bytes[..7]);
/// assert!(d.next().is_none()); // half a frame so far
/// d.push(&bytes[7..]);
/// let (h, version, m) = d.next().unwrap();
/// assert_eq!((h, version, m), (header, MavlinkVersion::V2, msg));
/// assert_eq!(d.stats().garbage_bytes, 5);
/// ```
pub struct Deframer<M> {
    buf: Vec<u8>,
    /// First byte of `buf` not yet consumed.
    pos: usize,
    /// Where the stream that [`finish`](Deframer::finish) ended stops in
    /// `buf`, while some of it is still unread.
    eof_at: Option<usize>,
    /// The stream ending at `eof_at` already counted its truncated frame.
    truncated_counted: bool,
    stats: DeframeStats,
    signature: Option<Signature>,
    /// Where the last frame returned lies in `buf`, until the next push.
    last: Option<std::ops::Range<usize>>,
    /// Commands with an id the dialect does not know, oldest first.
    unknown_commands: std::collections::VecDeque<UnknownCommand>,
    _dialect: PhantomData<fn() -> M>,
}

/// A COMMAND_LONG or COMMAND_INT whose CRC held but whose command id the
/// dialect does not know, so it does not decode (the autopilots answer it
/// COMMAND_ACK UNSUPPORTED): who sent it, the id, its target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownCommand {
    /// The sender.
    pub header: MavHeader,
    /// COMMAND_LONG (76) or COMMAND_INT (75).
    pub msg_id: u32,
    /// The command id.
    pub command: u16,
    /// Target system.
    pub target_system: u8,
    /// Target component.
    pub target_component: u8,
}

/// At most this many unknown commands wait for [`Deframer::take_unknown_command`].
const UNKNOWN_COMMANDS_KEPT: usize = 64;

/// The unknown command in an undecodable payload of message `id`: a
/// COMMAND_INT (75) or COMMAND_LONG (76) that decodes once its command
/// field (bytes 28-29 of both) holds a known command.
fn unknown_command<M: Message>(
    version: MavlinkVersion,
    header: MavHeader,
    id: u32,
    payload: &[u8],
) -> Option<UnknownCommand> {
    let len = match id {
        75 => 35,
        76 => 33,
        _ => return None,
    };
    let mut p = payload.to_vec();
    p.resize(len, 0);
    let command = u16::from_le_bytes([p[28], p[29]]);
    // MAV_CMD_NAV_WAYPOINT (16), which every dialect knows.
    p[28..30].copy_from_slice(&16u16.to_le_bytes());
    M::parse(version, id, &p).ok()?;
    Some(UnknownCommand {
        header,
        msg_id: id,
        command,
        target_system: p[30],
        target_component: p[31],
    })
}

impl<M> std::fmt::Debug for Deframer<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Deframer")
            .field("buffered", &(self.buf.len() - self.pos))
            .field("stats", &self.stats)
            .finish()
    }
}

impl<M: Message> Default for Deframer<M> {
    fn default() -> Self {
        Self::new()
    }
}

/// Why a candidate frame was rejected.
#[derive(Debug, Clone, Copy)]
enum Bad {
    Flags,
    UnknownId,
    Crc,
    Truncated,
}

/// What the bytes at a start marker are.
enum Verdict {
    /// A frame whose CRC holds.
    Frame {
        version: MavlinkVersion,
        id: u32,
        header_len: usize,
        payload_len: usize,
        signed: bool,
    },
    /// Not a frame.
    Bad(Bad),
    /// Cannot tell yet: more bytes needed.
    Incomplete,
}

/// One step of the scan.
enum Step<M> {
    Frame(Frame<M>),
    /// Something was consumed or rejected: scan on.
    Again,
    /// Nothing more without more bytes.
    Wait,
}

impl<M: Message> Deframer<M> {
    /// An empty deframer.
    pub fn new() -> Self {
        Deframer {
            buf: Vec::new(),
            pos: 0,
            eof_at: None,
            truncated_counted: false,
            stats: DeframeStats::default(),
            signature: None,
            last: None,
            unknown_commands: std::collections::VecDeque::new(),
            _dialect: PhantomData,
        }
    }

    /// Append bytes of the stream.
    pub fn push(&mut self, bytes: &[u8]) {
        self.last = None;
        if self.pos > 0 && (self.pos == self.buf.len() || self.pos >= COMPACT_AT) {
            self.buf.drain(..self.pos);
            if let Some(e) = &mut self.eof_at {
                *e = e.saturating_sub(self.pos);
            }
            self.pos = 0;
        }
        self.buf.extend_from_slice(bytes);
        self.stats.bytes += bytes.len() as u64;
    }

    /// The stream ends here (a client closed its connection, a datagram is
    /// over): the next calls of `next` give what is left, and a frame still
    /// incomplete is counted as truncated and dropped. Bytes pushed after
    /// this start a new stream.
    pub fn finish(&mut self) {
        if self.pos < self.buf.len() {
            if self.eof_at.is_none() {
                self.truncated_counted = false;
            }
            self.eof_at = Some(self.buf.len());
        }
    }

    /// Push `bytes` and hand every good frame to `f`.
    pub fn feed(&mut self, bytes: &[u8], mut f: impl FnMut(Frame<M>)) {
        self.push(bytes);
        for frame in self.by_ref() {
            f(frame);
        }
    }

    /// The oldest command seen so far with an id the dialect does not
    /// know (counted as undecodable), to be answered UNSUPPORTED.
    pub fn take_unknown_command(&mut self) -> Option<UnknownCommand> {
        self.unknown_commands.pop_front()
    }

    /// Counters so far.
    pub fn stats(&self) -> DeframeStats {
        self.stats
    }

    /// The signature of the last frame returned, when it was signed.
    pub fn signature(&self) -> Option<Signature> {
        self.signature
    }

    /// The bytes of the last frame returned, as received (start marker to
    /// signature), until the next [`push`](Deframer::push): what a
    /// signature check ([`super::signing::Verifier`]) reads.
    pub fn frame_bytes(&self) -> Option<&[u8]> {
        self.last.clone().map(|r| &self.buf[r])
    }

    /// Bytes held while waiting for the rest of a frame.
    pub fn buffered(&self) -> usize {
        self.buf.len() - self.pos
    }

    fn step(&mut self) -> Step<M> {
        let rest = &self.buf[self.pos..];
        let skip = rest
            .iter()
            .position(|&b| b == STX_V1 || b == STX_V2)
            .unwrap_or(rest.len());
        self.stats.garbage_bytes += skip as u64;
        self.pos += skip;
        if self.eof_at.is_some_and(|e| self.pos >= e) {
            self.eof_at = None;
        }
        if self.pos == self.buf.len() {
            return Step::Wait;
        }
        let end = self.eof_at.unwrap_or(self.buf.len());
        let start = self.pos;
        match judge::<M>(&self.buf[start..end]) {
            Verdict::Incomplete if self.eof_at.is_some() => self.reject(Bad::Truncated),
            Verdict::Incomplete => Step::Wait,
            Verdict::Bad(why) => self.reject(why),
            Verdict::Frame {
                version,
                id,
                header_len,
                payload_len,
                signed,
            } => {
                let f = &self.buf[start..end];
                let crc_end = header_len + payload_len + CRC_LEN;
                let total = crc_end + if signed { SIGNATURE_LEN } else { 0 };
                let header = match version {
                    MavlinkVersion::V1 => MavHeader {
                        sequence: f[2],
                        system_id: f[3] as u32,
                        component_id: f[4],
                    },
                    MavlinkVersion::V2 => MavHeader {
                        sequence: f[4],
                        system_id: f[5] as u32,
                        component_id: f[6],
                    },
                };
                let signature = signed.then(|| {
                    let mut s = [0u8; SIGNATURE_LEN];
                    s.copy_from_slice(&f[crc_end..total]);
                    Signature::from_bytes(&s)
                });
                let parsed = M::parse(version, id, &f[header_len..header_len + payload_len]);
                self.pos += total;
                self.stats.frame_bytes += total as u64;
                match parsed {
                    Ok(msg) => {
                        self.stats.frames += 1;
                        self.stats.signed += signed as u64;
                        self.signature = signature;
                        self.last = Some(start..start + total);
                        Step::Frame((header, version, msg))
                    }
                    // A dialect whose CRC_EXTRA table knows an id its parser does not.
                    Err(ParserError::UnknownMessage { .. }) => {
                        self.stats.unknown_id += 1;
                        Step::Again
                    }
                    Err(_) => {
                        self.stats.undecodable += 1;
                        let payload = &f[header_len..header_len + payload_len];
                        if let Some(u) = unknown_command::<M>(version, header, id, payload) {
                            if self.unknown_commands.len() < UNKNOWN_COMMANDS_KEPT {
                                self.unknown_commands.push_back(u);
                            }
                        }
                        Step::Again
                    }
                }
            }
        }
    }

    /// Count a rejected candidate and resume at the byte after its marker.
    fn reject(&mut self, why: Bad) -> Step<M> {
        let s = &mut self.stats;
        match why {
            Bad::Flags => s.bad_flags += 1,
            Bad::UnknownId => s.unknown_id += 1,
            Bad::Crc => s.bad_crc += 1,
            Bad::Truncated if !self.truncated_counted => {
                s.truncated += 1;
                self.truncated_counted = true;
            }
            // The rest of a stream already cut off: further markers in it
            // are noise, not more truncated frames.
            Bad::Truncated => {}
        }
        s.garbage_bytes += 1;
        self.pos += 1;
        Step::Again
    }
}

impl<M: Message> Iterator for Deframer<M> {
    type Item = Frame<M>;

    /// The next good frame among the bytes pushed so far, or `None` when
    /// more bytes are needed.
    fn next(&mut self) -> Option<Frame<M>> {
        loop {
            match self.step() {
                Step::Frame(f) => return Some(f),
                Step::Again => continue,
                Step::Wait => return None,
            }
        }
    }
}

/// Judge the bytes `f` that start at a start marker (and stop at the end of
/// what is buffered or of the stream).
fn judge<M: Message>(f: &[u8]) -> Verdict {
    let v2 = f[0] == STX_V2;
    if v2 && f.get(2).is_some_and(|flags| flags & !IFLAG_SIGNED != 0) {
        return Verdict::Bad(Bad::Flags);
    }
    let header_len = if v2 { V2_HEADER } else { V1_HEADER };
    if f.len() < header_len {
        return Verdict::Incomplete;
    }
    let payload_len = f[1] as usize;
    let (version, id, signed) = if v2 {
        (
            MavlinkVersion::V2,
            u32::from_le_bytes([f[7], f[8], f[9], 0]),
            f[2] & IFLAG_SIGNED != 0,
        )
    } else {
        (MavlinkVersion::V1, f[5] as u32, false)
    };
    // Generated dialects answer 0 for an id they do not know; 0 is also a
    // possible CRC_EXTRA, so ask for the message itself only then.
    let extra = M::extra_crc(id);
    if extra == 0 && M::default_message_from_id(id).is_none() {
        return Verdict::Bad(Bad::UnknownId);
    }
    let crc_at = header_len + payload_len;
    let total = crc_at + CRC_LEN + if signed { SIGNATURE_LEN } else { 0 };
    if f.len() < total {
        return Verdict::Incomplete;
    }
    let sent = u16::from_le_bytes([f[crc_at], f[crc_at + 1]]);
    if crc16(&f[1..crc_at], extra) != sent {
        return Verdict::Bad(Bad::Crc);
    }
    Verdict::Frame {
        version,
        id,
        header_len,
        payload_len,
        signed,
    }
}

/// The MAVLink CRC: CRC-16/MCRF4XX (the X.25 accumulation of the MAVLink
/// spec: polynomial 0x1021 reflected, initial 0xFFFF, no final XOR), from a
/// table sliced 16 bytes at a time.
const MAVLINK_CRC: crc::Crc<u16, crc::Table<16>> =
    crc::Crc::<u16, crc::Table<16>>::new(&crc::CRC_16_MCRF4XX);

/// CRC-16/MCRF4XX of `data` followed by `extra`, the value
/// [`mavlink::calculate_crc`] gives (a test holds them equal), from the
/// `crc` crate's sliced table: every frame of a simulated mission is
/// checked here, and the byte-at-a-time CRC was a tenth of its time
/// (docs/benchmarks.md).
pub fn crc16(data: &[u8], extra: u8) -> u16 {
    let mut digest = MAVLINK_CRC.digest();
    digest.update(data);
    digest.update(&[extra]);
    digest.finalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavMessage};
    use rand::{RngExt, SeedableRng};

    const GCS: MavHeader = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };

    fn header(seq: u8) -> MavHeader {
        MavHeader {
            sequence: seq,
            ..GCS
        }
    }

    fn encode(version: MavlinkVersion, seq: u8, msg: &MavMessage) -> Vec<u8> {
        let mut v = Vec::new();
        mavlink::write_versioned_msg(&mut v, version, header(seq), msg).unwrap();
        v
    }

    /// A MAVLink 2 frame built by hand, its CRC by the mavlink crate.
    fn raw_v2(incompat: u8, id: u32, payload: &[u8], extra: u8, sig: &[u8]) -> Vec<u8> {
        let mut f = vec![STX_V2, payload.len() as u8, incompat, 0, 7, 255, 190];
        f.extend_from_slice(&id.to_le_bytes()[..3]);
        f.extend_from_slice(payload);
        let crc = mavlink::calculate_crc(&f[1..], extra);
        f.extend_from_slice(&crc.to_le_bytes());
        f.extend_from_slice(sig);
        f
    }

    fn messages() -> Vec<MavMessage> {
        vec![
            MavMessage::HEARTBEAT(apm::HEARTBEAT_DATA {
                custom_mode: 4,
                mavtype: apm::MavType::MAV_TYPE_GCS,
                autopilot: apm::MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: apm::MavModeFlag::empty(),
                system_status: apm::MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }),
            crate::emulator::command_long(
                1,
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                [0.0, 0.0, 0.0, -1e30, 0.0, 0.0, 20.0],
            ),
            MavMessage::PARAM_SET(apm::PARAM_SET_DATA {
                param_value: 1500.0,
                target_system: 1,
                target_component: 1,
                param_id: "RTL_ALT".into(),
                param_type: apm::MavParamType::MAV_PARAM_TYPE_INT32,
            }),
            // Mostly zeros: MAVLink 2 truncates them away.
            MavMessage::PARAM_REQUEST_LIST(apm::PARAM_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 0,
            }),
            MavMessage::GLOBAL_POSITION_INT(apm::GLOBAL_POSITION_INT_DATA {
                time_boot_ms: 123_456,
                lat: 351_000_000,
                lon: -1_117_500_000,
                alt: 2_100_000,
                relative_alt: 19_000,
                vx: -3,
                vy: 250,
                vz: 0,
                hdg: 9000,
            }),
            MavMessage::STATUSTEXT(apm::STATUSTEXT_DATA {
                severity: apm::MavSeverity::MAV_SEVERITY_INFO,
                text: "EKF3 IMU0 is using GPS".into(),
                id: 0,
                chunk_seq: 0,
            }),
        ]
    }

    /// Every message in both versions, back to back, and what they decode to.
    fn stream() -> (Vec<u8>, Vec<Frame<MavMessage>>) {
        let mut bytes = Vec::new();
        let mut want = Vec::new();
        let mut seq = 0u8;
        for v in [MavlinkVersion::V1, MavlinkVersion::V2] {
            for m in messages() {
                bytes.extend(encode(v, seq, &m));
                want.push((header(seq), v, m));
                seq += 1;
            }
        }
        (bytes, want)
    }

    fn decode_all(chunks: &[&[u8]]) -> (Vec<Frame<MavMessage>>, DeframeStats) {
        let mut d = Deframer::<MavMessage>::new();
        let mut got = Vec::new();
        for c in chunks {
            d.feed(c, |f| got.push(f));
        }
        d.finish();
        got.extend(d.by_ref());
        assert_eq!(d.buffered(), 0);
        (got, d.stats())
    }

    /// Every byte is in a frame or garbage once the stream is finished.
    fn assert_accounted(s: &DeframeStats) {
        assert_eq!(s.bytes, s.frame_bytes + s.garbage_bytes, "{s:?}");
    }

    #[test]
    fn crc_is_mcrf4xx_with_the_extra_byte_last() {
        // The CRC-16/MCRF4XX check value: "123456789" gives 0x6F91.
        assert_eq!(crc16(b"12345678", b'9'), 0x6F91);
        // A HEARTBEAT's CRC_EXTRA is 50.
        assert_eq!(crc16(&[], 50), 0x1D16);
    }

    #[test]
    fn crc_equals_the_mavlink_crates_for_every_length_and_extra() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
        let data: Vec<u8> = (0..300).map(|_| rng.random()).collect();
        for len in 0..data.len() {
            let extra = len as u8;
            assert_eq!(
                crc16(&data[..len], extra),
                mavlink::calculate_crc(&data[..len], extra),
                "{len} bytes"
            );
        }
    }

    #[test]
    fn round_trip_split_at_every_byte() {
        let (bytes, want) = stream();
        for cut in 0..=bytes.len() {
            let (got, s) = decode_all(&[&bytes[..cut], &bytes[cut..]]);
            assert_eq!(got, want, "split at {cut}");
            assert_eq!(s.frames, want.len() as u64);
            assert_eq!((s.garbage_bytes, s.total_bad()), (0, 0), "split at {cut}");
            assert_accounted(&s);
        }
        let singles: Vec<&[u8]> = bytes.chunks(1).collect();
        assert_eq!(decode_all(&singles).0, want);
    }

    #[test]
    fn a_flipped_crc_byte_drops_one_frame_and_the_next_decodes() {
        let ms = messages();
        for v in [MavlinkVersion::V1, MavlinkVersion::V2] {
            let a = encode(v, 1, &ms[0]);
            let mut b = encode(v, 2, &ms[2]);
            let c = encode(v, 3, &ms[4]);
            let n = b.len();
            b[n - 1] ^= 0x5A;
            let (got, s) = decode_all(&[&[a.clone(), b.clone(), c].concat()]);
            assert_eq!(got.len(), 2, "{v:?}");
            assert_eq!(got[0].2, ms[0]);
            assert_eq!(got[1].2, ms[4]);
            assert_eq!(s.bad_crc, 1, "{v:?} {s:?}");
            assert_eq!(s.total_bad(), 1);
            assert_eq!(s.garbage_bytes, b.len() as u64);
            assert_accounted(&s);
        }
    }

    #[test]
    fn garbage_between_frames_is_counted() {
        let (bytes, want) = stream();
        let noise = b"\x00\x01hello, vehicle\r\n\xFF\x7F";
        let mid = encode(MavlinkVersion::V1, 0, &messages()[0]).len();
        let input = [noise, &bytes[..mid], noise, &bytes[mid..], noise].concat();
        let (got, s) = decode_all(&[&input]);
        assert_eq!(got, want);
        assert_eq!(s.garbage_bytes, 3 * noise.len() as u64);
        assert_eq!(s.total_bad(), 0);
        assert_accounted(&s);
    }

    #[test]
    fn a_truncated_tail_is_counted_at_the_end_of_the_stream() {
        let ms = messages();
        let a = encode(MavlinkVersion::V2, 1, &ms[1]);
        let b = encode(MavlinkVersion::V2, 2, &ms[2]);
        let cut = &b[..b.len() / 2];
        let mut d = Deframer::<MavMessage>::new();
        d.push(&[a.as_slice(), cut].concat());
        assert_eq!(d.by_ref().count(), 1);
        assert_eq!(d.buffered(), cut.len());
        assert_eq!(d.stats().truncated, 0, "the rest may still come");
        d.finish();
        assert_eq!(d.by_ref().count(), 0);
        let s = d.stats();
        assert_eq!((s.truncated, s.total_bad()), (1, 1));
        assert_eq!(s.garbage_bytes, cut.len() as u64);
        assert_accounted(&s);
        // The next stream starts clean.
        d.push(&b);
        assert_eq!(d.next().map(|f| f.2), Some(ms[2].clone()));
    }

    #[test]
    fn a_frame_cut_off_in_mid_stream_fails_its_crc_and_the_next_decodes() {
        let ms = messages();
        let a = encode(MavlinkVersion::V2, 1, &ms[2]);
        let b = encode(MavlinkVersion::V2, 2, &ms[1]);
        let (got, s) = decode_all(&[&[&a[..a.len() - 5], b.as_slice()].concat()]);
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].2, ms[1]);
        assert_eq!((s.bad_crc, s.total_bad()), (1, 1));
    }

    #[test]
    fn a_signed_frame_decodes_and_exposes_its_signature() {
        let msg = &messages()[1];
        let plain = encode(MavlinkVersion::V2, 7, msg);
        let id = u32::from_le_bytes([plain[7], plain[8], plain[9], 0]);
        let payload = &plain[10..plain.len() - 2];
        let sig = Signature {
            link_id: 3,
            timestamp: 0x0000_1234_5678_9ABC,
            value: [0xFD, 0xFE, 1, 2, 3, 4],
        };
        let signed = raw_v2(
            IFLAG_SIGNED,
            id,
            payload,
            MavMessage::extra_crc(id),
            &sig.to_bytes(),
        );
        let after = encode(MavlinkVersion::V2, 8, &messages()[0]);
        let mut d = Deframer::<MavMessage>::new();
        d.push(&[signed.as_slice(), after.as_slice()].concat());
        let (h, v, m) = d.next().expect("the signed frame");
        assert_eq!((h.sequence, v, &m), (7, MavlinkVersion::V2, msg));
        assert_eq!(d.signature(), Some(sig));
        assert_eq!(d.frame_bytes(), Some(signed.as_slice()));
        assert_eq!(d.next().map(|f| f.2), Some(messages()[0].clone()));
        assert_eq!(d.signature(), None);
        assert_eq!(d.frame_bytes(), Some(after.as_slice()));
        assert_eq!(d.next(), None);
        assert_eq!(d.frame_bytes(), Some(after.as_slice()));
        d.push(&[]);
        assert_eq!(d.frame_bytes(), None);
        let s = d.stats();
        assert_eq!(
            (s.frames, s.signed, s.garbage_bytes, s.total_bad()),
            (2, 1, 0, 0)
        );
    }

    #[test]
    fn unknown_ids_undecodable_payloads_and_foreign_flags_are_counted() {
        let good = encode(MavlinkVersion::V2, 9, &messages()[0]);
        // An id no dialect here defines.
        let unknown = raw_v2(0, 0x7A_BCDE, &[1, 2, 3], 0, &[]);
        // COMMAND_LONG with a command number MAV_CMD does not define.
        let mut cmd = encode(MavlinkVersion::V2, 1, &messages()[1]);
        let id = u32::from_le_bytes([cmd[7], cmd[8], cmd[9], 0]);
        let mut payload = cmd[10..cmd.len() - 2].to_vec();
        payload.resize(33, 0);
        payload[28..30].copy_from_slice(&64_999u16.to_le_bytes());
        cmd = raw_v2(0, id, &payload, MavMessage::extra_crc(id), &[]);
        // Incompat flag 0x04: not understood, so dropped.
        let foreign = raw_v2(0x04, 0, &good[10..good.len() - 2], 50, &[]);
        let input = [unknown, good.clone(), cmd.clone(), foreign, good].concat();
        let (got, s) = decode_all(&[&input]);
        assert_eq!(got.len(), 2);
        assert_eq!(
            (s.unknown_id, s.undecodable, s.bad_flags),
            (1, 1, 1),
            "{s:?}"
        );
        assert_eq!(s.total_bad(), 3);
        assert_eq!(s.frame_bytes, (2 * 21 + cmd.len()) as u64);
        assert_accounted(&s);
        // The command is kept aside to be answered UNSUPPORTED; the other
        // undecodable frames are not commands.
        let mut d = Deframer::<MavMessage>::new();
        d.push(&input);
        assert_eq!(d.by_ref().count(), 2);
        let u = d.take_unknown_command().expect("the unknown command");
        assert_eq!(
            (
                u.msg_id,
                u.command,
                u.header.system_id,
                u.header.component_id
            ),
            (76, 64_999, 255, 190)
        );
        assert_eq!(d.take_unknown_command(), None);
    }

    #[test]
    fn random_bytes_never_panic_and_every_byte_is_accounted() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
        let (good, _) = stream();
        for round in 0..3000 {
            let n = rng.random_range(0..600);
            let mut input = vec![0u8; n];
            rng.fill(&mut input[..]);
            // Plenty of start markers, and pieces of real frames.
            for b in input.iter_mut() {
                match rng.random_range(0..16) {
                    0 => *b = STX_V2,
                    1 => *b = STX_V1,
                    _ => {}
                }
            }
            if round % 2 == 0 && n > 0 {
                let at = rng.random_range(0..n);
                let from = rng.random_range(0..good.len());
                let len = rng.random_range(0..good.len() - from);
                input.splice(at..at, good[from..from + len].iter().copied());
            }
            let mut chunks = Vec::new();
            let mut rest = &input[..];
            while !rest.is_empty() {
                let k = rng.random_range(1..=rest.len().min(80));
                chunks.push(&rest[..k]);
                rest = &rest[k..];
            }
            let (got, s) = decode_all(&chunks);
            assert_eq!(s.frames, got.len() as u64);
            assert!(s.truncated <= 1);
            assert_accounted(&s);
        }
    }
}
