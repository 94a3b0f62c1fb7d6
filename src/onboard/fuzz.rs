//! The fuzz harness of the swarm receive path: datagrams from peers into
//! two companions (leader 0 and follower 0 of a small fleet, each on an
//! emulated ArduCopter so that the follower negotiates) through
//! [`Companion::handle_swarm`], and into a bare [`SwarmEndpoint`] of each
//! with the same key, numbering and fleet shape, whose output the harness
//! checks. Shared by the cargo-fuzz target
//! (`fuzz/fuzz_targets/swarm_bytes.rs`) and the stable test
//! `tests/fuzz_swarm.rs`.
//!
//! # Panics
//!
//! The harness panics when an invariant breaks, which is what a fuzzer
//! reports: a byte not counted by the deframer, a frame neither accepted
//! nor refused by the verifier, an accepted frame not counted by what
//! became of it ([`SwarmCounters::accepted_accounted`]), something handed
//! to a drone that a drone of this fleet never sends (a number not finite or
//! out of range, a node or sector past the fleet's), or a datagram a
//! companion sent that a fresh endpoint refuses.

use std::sync::{Arc, OnceLock};
use std::time::Duration;

use mavlink::{MavHeader, MavlinkVersion, Message as _};

use super::swarm::{FleetShape, SwarmCounters, SwarmEndpoint, SwarmIn};
use super::{Companion, Config, Outgoing};
use crate::coalition::protocol::{Addr, Message, Timing, ALL_LEADERS};
use crate::coalition::Instance;
use crate::drone::{Flight, Role};
use crate::emulator::arducopter::ArduCopter;
use crate::emulator::{Boot, Vehicle};
use crate::link::dialect::SwarmMessage;
use crate::link::signing::{Key, Signer, Timestamp};
use crate::link::swarm::{sender, SwarmIds, COMPANION_COMPONENT};
use crate::model::{Mission, Scenario};

/// The fleet: two coalitions of three sectors, four followers (system ids
/// 1-2 leaders, 3-6 followers).
const MISSION: &str = r#"
[mission]
name = "fuzz-swarm"
seed = 7
mission_time_s = 900
runs = 1

[field]
size_m = 1000
origin = { lat = 35.1000, lon = -111.7500, alt_m = 2100 }

[fire]
vertices = 10
mean_radius_m = 300
irregularity = 0.2

[coalitions]
count = 2
sectors = 3
radius_m = 150
min_overlap = 0.5
orbit_radius_m = 30

[[coalitions.tasks]]
properties = { max_altitude_m = 100 }

[leaders]
speed_mps = 12
loiter_radius_m = 80

[followers]
count = 4
speed_mps = [6, 8]
flight_time_s = [1800, 1800]

[[followers.properties]]
name = "max_altitude_m"
range = [100, 400]

[fleet]
leader_autopilot = "arducopter"
follower_autopilot = "arducopter"
"#;

/// Leaders and followers of the harness's fleet.
pub const LEADERS: u16 = 2;
/// Followers of the harness's fleet.
pub const FOLLOWERS: u16 = 4;
/// Sectors of each coalition.
pub const SECTORS: u8 = 3;

/// The nodes fed: leader 0 (system 1) and follower 0 (system 3).
pub const NODES: [Role; 2] = [Role::Leader(0), Role::Follower(0)];

/// Simulated seconds between two datagrams.
pub const STEP_S: f64 = 0.1;
/// Simulated time one input may cover, so that every input runs quickly.
const MAX_SIM_S: f64 = 120.0;
/// Signing timestamp units (10 µs) per second.
const UNITS_PER_S: f64 = 100_000.0;

/// The fleet key every node signs and verifies with.
pub fn key() -> Key {
    Key::new([0x5A; 32])
}

/// The signing timestamp at simulated time 0 (2025-06-15 14:26:40 UTC).
pub fn base() -> Timestamp {
    Timestamp::from_unix(Duration::from_secs(1_750_000_000))
}

/// The signing timestamp at simulated time `t` (may be negative).
pub fn stamp(t: f64) -> Timestamp {
    let units = base().units() as f64 + (t * UNITS_PER_S).round();
    Timestamp::from_units(units.max(0.0) as u64)
}

/// The mission and its placed instance, built once.
pub fn fleet() -> &'static (Mission, Arc<Instance>) {
    static FLEET: OnceLock<(Mission, Arc<Instance>)> = OnceLock::new();
    FLEET.get_or_init(|| {
        let m = Mission::parse(MISSION, std::path::Path::new("fuzz-swarm.toml"))
            .expect("the harness's mission parses");
        let sc = Scenario::generate(&m, m.mission.seed);
        let inst = Arc::new(Instance::build(&m, sc));
        (m, inst)
    })
}

/// The companion configuration of `role` in the harness's fleet.
pub fn config(role: Role) -> Config {
    let (m, inst) = fleet();
    Config {
        role,
        instance: inst.clone(),
        timing: Timing::from_section(&m.protocol),
        flight: Flight::from_mission(m),
        key: key(),
        ids: SwarmIds::new(LEADERS),
    }
}

/// What one input did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FeedReport {
    /// Datagrams fed to each node.
    pub datagrams: u64,
    /// Bytes fed to each node.
    pub bytes: u64,
    /// Each node's companion counters ([`NODES`] order).
    pub nodes: [SwarmCounters; 2],
    /// What each node's bare endpoint handed over (negotiation messages,
    /// statuses and rosters), all of it checked.
    pub handed: [u64; 2],
    /// Datagrams the companions sent, every one verified and decoded by a
    /// fresh endpoint.
    pub sent: u64,
    /// Simulated seconds the nodes ran.
    pub sim_s: f64,
}

struct Node {
    companion: Companion,
    vehicle: ArduCopter,
    bare: SwarmEndpoint,
    vseq: u8,
}

impl Node {
    fn new(role: Role) -> Node {
        let cfg = config(role);
        let companion = Companion::new(&cfg, 0.0, stamp(0.0)).expect("a node of the fleet");
        let sysid = companion.sysid();
        let specs = crate::emulate::mission::vehicles(&fleet().0, &fleet().1.scenario);
        let spec = &specs[sysid as usize - 1];
        let vehicle =
            ArduCopter::new(sysid, spec.home, spec.flight_time_s, 0.0).with_boot(Boot::QUICK);
        let bare =
            SwarmEndpoint::new(key(), cfg.ids, sysid).with_shape(FleetShape::of(&cfg.instance));
        Node {
            companion,
            vehicle,
            bare,
            vseq: 0,
        }
    }

    /// The vehicle's frames into the companion, the companion's timers, its
    /// frames to the vehicle; its swarm datagrams go to `out`.
    fn step(&mut self, now: f64, out: &mut SwarmEndpoint, sent: &mut u64) {
        self.vehicle.advance(now);
        while let Some((_, m)) = self.vehicle.next_frame() {
            let h = MavHeader {
                system_id: self.vehicle.sysid() as u32,
                component_id: 1,
                sequence: self.vseq,
            };
            self.vseq = self.vseq.wrapping_add(1);
            self.companion.handle_autopilot(&h, &m, now);
        }
        self.companion.handle_timeout(now);
        self.drain(now, out, sent);
    }

    fn drain(&mut self, now: f64, out: &mut SwarmEndpoint, sent: &mut u64) {
        while let Some(o) = self.companion.poll_transmit() {
            match o {
                Outgoing::Autopilot(h, m) => self.vehicle.on_frame(0, &h, &m, now),
                Outgoing::Swarm(d) => {
                    *sent += 1;
                    out.receive(&d, stamp(now));
                }
            }
        }
    }
}

/// Feed `datagrams` to leader 0's and follower 0's companions and bare
/// endpoints, one every [`STEP_S`] simulated seconds (at most two
/// minutes in all), the vehicles and timers stepped between them, and
/// check every invariant (see the module's Panics).
pub fn feed_swarm<D: AsRef<[u8]>>(datagrams: &[D]) -> FeedReport {
    let mut nodes = NODES.map(Node::new);
    // A bystander (system 250, outside the fleet) hears what each node
    // sends: one per node, since the nodes do not hear each other (a
    // follower that hears nothing of its coalition's leader takes the
    // coalition over, src/drone/orphan.rs; a bystander that heard the
    // leader's newer roster rightly refuses its frames).
    let mut air = [0, 1].map(|_| {
        SwarmEndpoint::new(key(), SwarmIds::new(LEADERS), 250)
            .with_shape(FleetShape::of(&fleet().1))
    });
    let mut report = FeedReport::default();
    let mut now = 0.0f64;
    for d in datagrams {
        let d = d.as_ref();
        now = (now + STEP_S).min(MAX_SIM_S);
        report.datagrams += 1;
        report.bytes += d.len() as u64;
        for (i, n) in nodes.iter_mut().enumerate() {
            n.step(now, &mut air[i], &mut report.sent);
            for item in n.bare.receive(d, stamp(now)) {
                assert_fleet_sends(&item);
                report.handed[i] += 1;
            }
            n.companion.handle_swarm(d, now);
            n.drain(now, &mut air[i], &mut report.sent);
            check_counts(&n.companion.counters(), report.bytes, "companion");
            let b = n.bare.counters();
            check_counts(&b, report.bytes, "endpoint");
            assert_eq!(
                b.received + b.statuses + b.rosters,
                report.handed[i],
                "what the endpoint handed over is counted: {b:?}"
            );
        }
    }
    let end = now + 2.0;
    for (n, a) in nodes.iter_mut().zip(&mut air) {
        n.step(end, a, &mut report.sent);
    }
    for (i, n) in nodes.iter().enumerate() {
        report.nodes[i] = n.companion.counters();
    }
    report.sim_s = end;
    let c = air.map(|a| a.counters());
    assert_eq!(
        (
            c.iter().map(|a| a.verify.accepted).sum::<u64>(),
            c.iter().map(|a| a.deframe.total_bad()).sum::<u64>(),
            c.iter().map(|a| a.deframe.garbage_bytes).sum::<u64>()
        ),
        (report.sent, 0, 0),
        "every datagram a companion sent is one genuine frame: {c:?}"
    );
    for a in &c {
        assert_eq!(
            (a.undecodable, a.out_of_range),
            (0, 0),
            "what a companion sends is in range: {a:?}"
        );
    }
    report
}

/// Every byte and frame of `c` accounted for, after `bytes` bytes.
fn check_counts(c: &SwarmCounters, bytes: u64, who: &str) {
    let d = &c.deframe;
    assert_eq!(d.bytes, bytes, "{who}: every byte pushed is counted: {c:?}");
    assert_eq!(
        d.frames,
        c.verify.accepted + c.verify.dropped(),
        "{who}: every frame is accepted or refused by the verifier: {c:?}"
    );
    assert_eq!(
        c.verify.accepted,
        c.accepted_accounted(),
        "{who}: every accepted frame is counted by what became of it: {c:?}"
    );
}

/// Panics unless a drone of the harness's fleet could have sent `item`:
/// the harness's own check of what an endpoint hands over, independent of
/// the endpoint's.
pub fn assert_fleet_sends(item: &SwarmIn) {
    let sectors = SECTORS as usize;
    let leader = |k: u16| k < LEADERS;
    let follower = |j: u16| j < FOLLOWERS;
    let node = |a: Addr| match a {
        Addr::Leader(k) => leader(k),
        Addr::Follower(j) => follower(j),
        Addr::Followers | Addr::Leaders => false,
    };
    let fin = |v: f32| v.is_finite();
    let pos = |v: f32| v.is_finite() && v > 0.0;
    let ok = match item {
        SwarmIn::Negotiation(r) => {
            node(r.from)
                && sender(&r.msg) == r.from
                && match r.msg {
                    Message::Proposal(p) => {
                        leader(p.leader)
                            && (1..=sectors).contains(&(p.sectors as usize))
                            && fin(p.centre_x_m)
                            && fin(p.centre_y_m)
                            && pos(p.radius_m)
                            && fin(p.mission_time_s)
                            && p.mission_time_s >= 0.0
                            && p.required_properties.iter().all(|v| fin(*v))
                            && p.required_resources.iter().all(|v| fin(*v))
                    }
                    Message::Response(m) => {
                        follower(m.follower)
                            && (leader(m.leader) || m.leader == ALL_LEADERS)
                            && fin(m.x_m)
                            && fin(m.y_m)
                            && pos(m.speed_mps)
                            && fin(m.flight_time_s)
                            && m.flight_time_s >= 0.0
                            && m.properties.iter().chain(&m.resources).all(|v| fin(*v))
                            && !m.price.is_nan()
                    }
                    Message::Bid(m) => {
                        leader(m.leader)
                            && follower(m.follower)
                            && (m.sector as usize) < sectors
                            && m.amount.is_finite()
                    }
                    Message::Answer(m) => {
                        leader(m.leader) && follower(m.follower) && !m.price.is_nan()
                    }
                    Message::Outbid(m) => {
                        leader(m.leader)
                            && follower(m.follower)
                            && (m.sector as usize) < sectors
                            && !m.price.is_nan()
                    }
                    Message::OutbidAck(m) => leader(m.leader) && follower(m.follower),
                    Message::Assign(m) => {
                        leader(m.leader)
                            && follower(m.follower)
                            && (m.sector as usize) < sectors
                            && fin(m.x_m)
                            && fin(m.y_m)
                            && pos(m.orbit_radius_m)
                    }
                    Message::AssignAck(m) => {
                        leader(m.leader)
                            && follower(m.follower)
                            && (m.sector as usize) < sectors
                            && !m.price.is_nan()
                    }
                }
        }
        SwarmIn::Status {
            from,
            battery_s,
            position,
            point,
            ..
        } => {
            let geo = |lat: f64, lon: f64| lat.abs() <= 90.0 && lon.abs() <= 180.0;
            node(*from)
                && battery_s.is_none_or(|b| b.is_finite() && b >= 0.0)
                && position.is_none_or(|(lat, lon, alt)| geo(lat, lon) && alt.is_finite())
                && point.is_none_or(|(lat, lon)| geo(lat, lon))
        }
        SwarmIn::Roster { from, roster } => {
            leader(roster.coalition as u16)
                && *from == Addr::Leader(roster.coalition as u16)
                && roster.members.len() <= 16
                && roster
                    .members
                    .iter()
                    .all(|m| m.follower < FOLLOWERS as usize && m.sector < sectors)
        }
        SwarmIn::Perimeter { perimeter, .. } => {
            use geo::CoordsIter;
            !perimeter.0.is_empty()
                && perimeter
                    .coords_iter()
                    .all(|c| c.x.abs() <= 180.0 && c.y.abs() <= 90.0)
        }
    };
    assert!(
        ok,
        "handed to a drone, but no drone of the fleet sends it: {item:?}"
    );
}

/// The swarm message ids a scripted frame picks from.
const SWARM_IDS: std::ops::RangeInclusive<u32> = 44000..=44009;

/// Turn a script into datagrams of validly signed swarm frames, so that a
/// fuzzer gets past the signature to the decoders. Each record is
/// `[sel, dt, mode, len, payload[len]]`:
///
/// - `sel`: the message (low 4 bits, modulo the 10 swarm messages); the
///   source system (bits 4-6: 0-6 as given, 7 the system the message's own
///   sender field names); bit 7 starts a new datagram (else the frame joins
///   the current one).
/// - `dt`: the signing timestamp moves by `dt` (signed) tenths of a second
///   from the previous frame's: 0 or less is a replay or an old frame.
/// - `mode`: bits 0-1 what is done to the frame (0 nothing, 1 cut to
///   `mode >> 3` 32nds of its length, 2 the previous frame's bytes again,
///   3 signed with another key); bit 2 folds the indices into (and just
///   past) the fleet: leaders mod 3, followers mod 5, sectors mod 4, roster
///   members mod 8.
/// - the payload (cut to what is left of the script), decoded as MAVLink 2
///   decodes a zero-trimmed payload; one that does not decode (an enum
///   value the dialect lacks) is the message's default.
pub fn script_datagrams(script: &[u8]) -> Vec<Vec<u8>> {
    let mut out: Vec<Vec<u8>> = Vec::new();
    let mut rest = script;
    let mut t = 1.0f64;
    let mut prev: Vec<u8> = Vec::new();
    let ids = SwarmIds::new(LEADERS);
    let mut seq = 0u8;
    while !rest.is_empty() {
        let mut head = [0u8; 4];
        let n = rest.len().min(4);
        head[..n].copy_from_slice(&rest[..n]);
        rest = &rest[n..];
        let [sel, dt, mode, len] = head;
        let len = (len as usize).min(rest.len());
        let (payload, tail) = rest.split_at(len);
        rest = tail;

        let span = SWARM_IDS.end() - SWARM_IDS.start() + 1;
        let id = SWARM_IDS.start() + (sel & 0x0F) as u32 % span;
        let mut msg = SwarmMessage::parse(MavlinkVersion::V2, id, payload)
            .or_else(|_| SwarmMessage::default_message_from_id(id).ok_or(()))
            .expect("a swarm message id");
        if mode & 0x04 != 0 {
            fold(&mut msg);
        }
        let source = match (sel >> 4) & 0x07 {
            7 => crate::link::swarm::from_swarm(&msg)
                .ok()
                .flatten()
                .and_then(|m| ids.source_system(&m).ok())
                .unwrap_or(0),
            s => s,
        };
        t += (dt as i8) as f64 / 10.0;
        let header = MavHeader {
            system_id: source as u32,
            component_id: COMPANION_COMPONENT,
            sequence: seq,
        };
        seq = seq.wrapping_add(1);
        let signing_key = if mode & 0x03 == 3 {
            Key::new([0xA5; 32])
        } else {
            key()
        };
        // A signer of its own for each frame: its timestamp as scripted.
        let mut frame = Signer::new(signing_key, source)
            .sign(header, &msg, stamp(t))
            .expect("a swarm message signs");
        match mode & 0x03 {
            1 => frame.truncate(frame.len() * (mode >> 3) as usize / 32),
            2 if !prev.is_empty() => frame = prev.clone(),
            _ => {}
        }
        prev = frame.clone();
        match out.last_mut() {
            Some(d) if sel & 0x80 == 0 => d.extend_from_slice(&frame),
            _ => out.push(frame),
        }
    }
    out
}

/// Indices folded into the fleet and just past it.
fn fold(msg: &mut SwarmMessage) {
    let l = |v: &mut u16| *v %= LEADERS + 1;
    let f = |v: &mut u16| *v %= FOLLOWERS + 1;
    let s = |v: &mut u8| *v %= SECTORS + 1;
    match msg {
        SwarmMessage::FW_PROPOSAL(m) => {
            l(&mut m.leader);
            s(&mut m.sectors);
        }
        SwarmMessage::FW_RESPONSE(m) => {
            f(&mut m.follower);
            if m.leader != ALL_LEADERS {
                l(&mut m.leader);
            }
        }
        SwarmMessage::FW_BID(m) => {
            l(&mut m.leader);
            f(&mut m.follower);
            s(&mut m.sector);
        }
        SwarmMessage::FW_ANSWER(m) => {
            l(&mut m.leader);
            f(&mut m.follower);
            m.accept %= 3;
        }
        SwarmMessage::FW_OUTBID(m) => {
            l(&mut m.leader);
            f(&mut m.follower);
            s(&mut m.sector);
        }
        SwarmMessage::FW_OUTBID_ACK(m) => {
            l(&mut m.leader);
            f(&mut m.follower);
        }
        SwarmMessage::FW_ASSIGN(m) => {
            l(&mut m.leader);
            f(&mut m.follower);
            s(&mut m.sector);
        }
        SwarmMessage::FW_ASSIGN_ACK(m) => {
            l(&mut m.leader);
            f(&mut m.follower);
            s(&mut m.sector);
            m.accept %= 3;
        }
        SwarmMessage::FW_STATUS(m) => {
            m.coalition %= LEADERS as u8 + 1;
            s(&mut m.sector);
        }
        SwarmMessage::FW_ROSTER(m) => {
            m.coalition %= LEADERS as u8 + 1;
            m.count %= 17;
            m.members.iter_mut().for_each(|v| *v %= 8);
            m.sectors.iter_mut().for_each(s);
        }
        SwarmMessage::FW_PERIMETER(m) => {
            m.chunk_count %= 4;
            m.chunk %= 5;
            m.vertex_count %= 32;
            m.polygon %= 2;
            m.ring %= 2;
        }
        SwarmMessage::FW_PERIMETER_ACK(m) => {
            m.target_system %= 8;
        }
    }
}

/// What the cargo-fuzz target runs on each input: the first byte picks raw
/// bytes (bit 0 clear), cut into datagrams of `1 + 4 * (first >> 1)`
/// bytes, or a script of signed frames ([`script_datagrams`], bit 0 set);
/// the rest is the input.
pub fn fuzz_input(data: &[u8]) -> FeedReport {
    let Some((&first, rest)) = data.split_first() else {
        return feed_swarm::<&[u8]>(&[]);
    };
    if first & 1 == 0 {
        let size = 1 + 4 * (first >> 1) as usize;
        let datagrams: Vec<&[u8]> = rest.chunks(size).collect();
        feed_swarm(&datagrams)
    } else {
        feed_swarm(&script_datagrams(rest))
    }
}
