//! The sans-IO companion (`firewatch::onboard`) without a socket: two
//! companions and two emulated vehicles stepped together in virtual time,
//! frames handed over as values (autopilot) and bytes (swarm, with a fixed
//! latency); and the swarm receive path under bad input.

use std::collections::VecDeque;
use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use firewatch::coalition::protocol::messages::Assign;
use firewatch::coalition::protocol::{Addr, Message, Timing, Transmit};
use firewatch::coalition::Instance;
use firewatch::drone::{Flight, Phase, Role};
use firewatch::emulate::mission::vehicles;
use firewatch::emulator::arducopter::ArduCopter;
use firewatch::emulator::arduplane::ArduPlane;
use firewatch::emulator::{Boot, Vehicle};
use firewatch::link::signing::{Key, Signer, Timestamp};
use firewatch::link::swarm::{SwarmIds, COMPANION_COMPONENT};
use firewatch::model::{Mission, Scenario, Vec2};
use firewatch::onboard::swarm::{SwarmEndpoint, SwarmIn};
use firewatch::onboard::{Companion, Config, Outgoing};
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavResult};
use mavlink::MavHeader;
use proptest::prelude::*;

/// Swarm latency between the two companions, simulated seconds.
const LATENCY_S: f64 = 0.02;

fn key() -> Key {
    Key::new([42; 32])
}

/// A fixed signing base: 2025-06-15 14:26:40 UTC at simulated time 0.
fn base() -> Timestamp {
    Timestamp::from_unix(Duration::from_secs(1_750_000_000))
}

fn mission() -> Mission {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/onboard_pair.toml");
    Mission::load(&path).expect("the mission file")
}

fn config(mission: &Mission, inst: &Arc<Instance>, role: Role) -> Config {
    Config {
        role,
        instance: inst.clone(),
        timing: Timing::from_section(&mission.protocol),
        flight: Flight::from_mission(mission),
        key: key(),
        ids: SwarmIds::new(mission.coalitions.count as u16),
    }
}

/// One drone: its emulated vehicle and its companion.
struct Drone<V: Vehicle> {
    vehicle: V,
    companion: Companion,
    /// The vehicle's home in the mission's local frame.
    home: Vec2,
    seq: u8,
    /// (time, command, result) of every COMMAND_ACK the vehicle sent.
    acks: Vec<(f64, MavCmd, MavResult)>,
}

impl<V: Vehicle> Drone<V> {
    /// Vehicle frames into the companion; the companion's timers.
    fn step(&mut self, now: f64) {
        self.vehicle.advance(now);
        while let Some((_, m)) = self.vehicle.next_frame() {
            let h = MavHeader {
                system_id: self.vehicle.sysid() as u32,
                component_id: 1,
                sequence: self.seq,
            };
            self.seq = self.seq.wrapping_add(1);
            if let MavMessage::COMMAND_ACK(a) = &m {
                self.acks.push((now, a.command, a.result));
            }
            self.companion.handle_autopilot(&h, &m, now);
        }
        if self.companion.poll_timeout().is_some_and(|t| t <= now) {
            self.companion.handle_timeout(now);
        }
    }

    /// Frames for the vehicle go to it; swarm datagrams are returned.
    fn transmit(&mut self, now: f64) -> Vec<Vec<u8>> {
        let mut out = Vec::new();
        while let Some(o) = self.companion.poll_transmit() {
            match o {
                Outgoing::Autopilot(h, m) => self.vehicle.on_frame(0, &h, &m, now),
                Outgoing::Swarm(d) => out.push(d),
            }
        }
        out
    }

    fn next(&self) -> f64 {
        let c = self.companion.poll_timeout().unwrap_or(f64::INFINITY);
        c.min(self.vehicle.next_wakeup())
    }
}

/// The pair: leader 0 on an ArduPlane, follower 0 on an ArduCopter, both
/// with the strict boot (SITL's timeline).
struct Sim {
    now: f64,
    leader: Drone<ArduPlane>,
    follower: Drone<ArduCopter>,
    /// Swarm datagrams in the air: (arrival, to the follower?, bytes).
    air: VecDeque<(f64, bool, Vec<u8>)>,
    /// (time, phase) of the follower at each change.
    phases: Vec<(f64, Phase)>,
    /// When the follower first had a station.
    assigned_at: Option<f64>,
    /// When the copter first armed.
    armed_at: Option<f64>,
    /// (time, local east/north) of the follower every 0.5 s.
    track: Vec<(f64, Vec2)>,
    inst: Arc<Instance>,
}

impl Sim {
    fn new() -> Sim {
        let m = mission();
        let scenario = Scenario::generate(&m, m.mission.seed);
        let specs = vehicles(&m, &scenario);
        let inst = Arc::new(Instance::build(&m, scenario));
        let origin = inst.scenario.origin;
        let local = |g: firewatch::model::GeoOrigin| origin.to_local(g.lat, g.lon);
        let ft = |i: usize| specs[i].flight_time_s;
        let boot = Boot::ARDUPILOT;
        let c = |role| Companion::new(&config(&m, &inst, role), 0.0, base()).unwrap();
        Sim {
            now: 0.0,
            leader: Drone {
                vehicle: ArduPlane::new(1, specs[0].home, ft(0), 0.0).with_boot(boot),
                companion: c(Role::Leader(0)),
                home: local(specs[0].home),
                seq: 0,
                acks: Vec::new(),
            },
            follower: Drone {
                vehicle: ArduCopter::new(2, specs[1].home, ft(1), 0.0).with_boot(boot),
                companion: c(Role::Follower(0)),
                home: local(specs[1].home),
                seq: 0,
                acks: Vec::new(),
            },
            air: VecDeque::new(),
            phases: Vec::new(),
            assigned_at: None,
            armed_at: None,
            track: Vec::new(),
            inst,
        }
    }

    /// One pass at the next time anything is due.
    fn step(&mut self) {
        let next = [
            self.leader.next(),
            self.follower.next(),
            self.air.front().map_or(f64::INFINITY, |a| a.0),
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        // What is due now was handled in the last pass.
        self.now = next.max(self.now + 1e-3);
        let now = self.now;
        self.leader.step(now);
        self.follower.step(now);
        while self.air.front().is_some_and(|a| a.0 <= now) {
            let (_, to_follower, d) = self.air.pop_front().unwrap();
            let to = if to_follower {
                &mut self.follower.companion
            } else {
                &mut self.leader.companion
            };
            to.handle_swarm(&d, now);
        }
        for d in self.leader.transmit(now) {
            self.air.push_back((now + LATENCY_S, true, d));
        }
        for d in self.follower.transmit(now) {
            self.air.push_back((now + LATENCY_S, false, d));
        }
        let f = self.follower.companion.drone();
        if self.phases.last().is_none_or(|p| p.1 != f.phase()) {
            self.phases.push((now, f.phase()));
        }
        if self.assigned_at.is_none() && f.station().is_some() {
            self.assigned_at = Some(now);
        }
        if self.armed_at.is_none() && self.follower.vehicle.armed() {
            self.armed_at = Some(now);
        }
        if self.track.last().is_none_or(|t| now - t.0 >= 0.5) {
            let p = self.follower.vehicle.position();
            self.track
                .push((now, self.follower.home + Vec2::new(p.x, p.y)));
        }
    }

    fn run_until(&mut self, end: f64) {
        while self.now < end {
            self.step();
        }
    }

    fn first(&self, phase: Phase) -> Option<f64> {
        self.phases.iter().find(|p| p.1 == phase).map(|p| p.0)
    }
}

#[test]
fn a_follower_and_its_leader_fly_their_mission_in_virtual_time() {
    let mut sim = Sim::new();
    sim.run_until(600.0);
    let sector = sim.inst.coalitions[0].sectors[0].pos;
    let r_orbit = sim.inst.orbit_radius_m;

    // Assigned by its leader once the leader proposed (5 s after start).
    let assigned = sim.assigned_at.expect("the follower is assigned");
    assert!((5.0..30.0).contains(&assigned), "assigned at {assigned} s");
    let (_, _, station) = sim.follower.companion.drone().station().unwrap();
    assert!((station - sector).norm() < 0.01, "{station} vs {sector}");

    // Strict boot: refused until the position estimate (38 s after boot),
    // then armed and off.
    let position_s = Boot::ARDUPILOT.position_s;
    let refusals: Vec<_> = sim
        .follower
        .acks
        .iter()
        .filter(|a| a.2 != MavResult::MAV_RESULT_ACCEPTED)
        .collect();
    assert!(
        !refusals.is_empty(),
        "no refusal before the position estimate"
    );
    assert!(
        refusals.iter().all(|a| a.0 < position_s + 0.5),
        "refused after the position estimate: {refusals:?}"
    );
    let armed = sim.armed_at.expect("the copter arms");
    assert!(
        armed >= position_s && armed < position_s + 15.0,
        "armed at {armed} s (position estimate at {position_s} s)"
    );

    // Transit, then orbit.
    let transit = sim.first(Phase::Transit).expect("transit");
    let orbiting = sim.first(Phase::Orbiting).expect("the follower orbits");
    assert!(transit <= armed && orbiting > armed, "{:?}", sim.phases);
    let (pad, speed) = {
        let f = &sim.inst.scenario.followers[0];
        (f.pos, f.speed_mps)
    };
    let flight_s = (sector - pad).norm() / speed;
    assert!(
        orbiting < armed + flight_s + 60.0,
        "orbiting at {orbiting} s, armed at {armed} s, {flight_s:.0} s of flight"
    );
    assert!(orbiting < 500.0, "{orbiting}");
    assert_eq!(
        sim.phases.last().unwrap().1,
        Phase::Orbiting,
        "{:?}",
        sim.phases
    );

    // On the orbit: the radius, and clockwise (the bearing from the sector
    // point decreases counter-clockwise from east), lap after lap.
    let on_orbit: Vec<_> = sim
        .track
        .iter()
        .filter(|t| t.0 > orbiting + 20.0)
        .map(|t| t.1 - sector)
        .collect();
    assert!(on_orbit.len() > 100, "{} samples", on_orbit.len());
    for d in &on_orbit {
        assert!(
            (d.norm() - r_orbit).abs() < 5.0,
            "{:.1} m from the sector point, orbit radius {r_orbit} m",
            d.norm()
        );
    }
    let mut swept = 0.0;
    for w in on_orbit.windows(2) {
        let mut da = w[1].y.atan2(w[1].x) - w[0].y.atan2(w[0].x);
        if da > PI {
            da -= 2.0 * PI;
        } else if da < -PI {
            da += 2.0 * PI;
        }
        assert!(da < 0.01, "counter-clockwise by {da} rad");
        swept += da;
    }
    let seconds = on_orbit.len() as f64 * 0.5;
    let laps = -swept / (2.0 * PI);
    // At the orbit speed, a lap is 2 pi r / v.
    let expected = seconds * mission().fleet.orbit_speed_mps / (2.0 * PI * r_orbit);
    assert!(
        laps > 0.8 * expected && laps < 1.2 * expected && laps > 3.0,
        "{laps:.2} clockwise laps in {seconds} s, {expected:.2} expected"
    );

    println!(
        "assigned {assigned:.1} s, {} refusals until {:.1} s, armed {armed:.1} s, \
         orbiting {orbiting:.1} s, {laps:.2} clockwise laps in {seconds} s",
        refusals.len(),
        refusals.last().unwrap().0
    );

    // The leader loiters over the coalition centre.
    let centre = sim.inst.coalitions[0].centre;
    let p = sim.leader.vehicle.position();
    let d = (sim.leader.home + Vec2::new(p.x, p.y) - centre).norm();
    assert_eq!(sim.leader.companion.drone().phase(), Phase::Loitering);
    assert!(
        (40.0..150.0).contains(&d),
        "leader {d:.0} m from the centre"
    );
    println!("leader {d:.0} m from the centre at {:.0} s", sim.now);

    // Each companion fenced its vehicle in: the field and its home, with
    // the margin, as crate::drone::fence draws it.
    for (name, items, home) in [
        (
            "follower",
            sim.follower.vehicle.fence().items(),
            sim.follower.home,
        ),
        (
            "leader",
            sim.leader.vehicle.fence().items(),
            sim.leader.home,
        ),
    ] {
        let sc = &sim.inst.scenario;
        let want = firewatch::drone::fence::mission_fence(
            &sc.origin,
            sc.field_m,
            home,
            mission().fleet.leader_alt_m,
        );
        let got: Vec<(f64, f64)> = items
            .iter()
            .map(|i| (i.lat as f64 * 1e-7, i.lon as f64 * 1e-7))
            .collect();
        assert_eq!(got.len(), 4, "{name}: fence {got:?}");
        for (g, w) in got.iter().zip(&want.inclusion) {
            assert!(
                (g.0 - w.0).abs() < 2e-7 && (g.1 - w.1).abs() < 2e-7,
                "{name}: fence vertex {g:?}, expected {w:?}"
            );
        }
    }

    // Every frame on the swarm verified: nothing rejected either way.
    for c in [&sim.leader.companion, &sim.follower.companion] {
        let k = c.counters();
        assert_eq!(k.rejected(), 0, "{k:?}");
        assert!(k.received > 0 && k.sent > 0, "{k:?}");
    }
}

#[test]
fn the_same_inputs_fly_the_same_mission() {
    let run = || {
        let mut sim = Sim::new();
        sim.run_until(150.0);
        let k = sim.follower.companion.counters();
        (sim.track, sim.phases, k, sim.follower.acks)
    };
    let (a, b) = (run(), run());
    assert!(a.0.len() > 200);
    assert_eq!(a, b);
}

/// A companion of follower 0 in the pair's fleet.
fn follower() -> Companion {
    let m = mission();
    let inst = Arc::new(Instance::build(&m, Scenario::generate(&m, m.mission.seed)));
    Companion::new(&config(&m, &inst, Role::Follower(0)), 0.0, base()).unwrap()
}

/// Genuine swarm datagrams (computed once): a leader companion's first 12 s on its own
/// (FW_STATUS every second, its proposals from 5 s), and an Assign.
fn genuine() -> &'static [Vec<u8>] {
    static GENUINE: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    GENUINE.get_or_init(leader_datagrams)
}

fn leader_datagrams() -> Vec<Vec<u8>> {
    let m = mission();
    let inst = Arc::new(Instance::build(&m, Scenario::generate(&m, m.mission.seed)));
    let mut leader = Companion::new(&config(&m, &inst, Role::Leader(0)), 0.0, base()).unwrap();
    let mut out = Vec::new();
    let mut now = 0.0;
    while now < 12.0 {
        leader.handle_timeout(now);
        while let Some(o) = leader.poll_transmit() {
            if let Outgoing::Swarm(d) = o {
                out.push(d);
            }
        }
        now = leader.poll_timeout().unwrap().max(now + 1e-3);
    }
    out.push(assign_frame(
        &mut Signer::new(key(), 1),
        7,
        base() + Duration::from_secs(13),
    ));
    out
}

/// An Assign from leader 0 (system 1) to follower 0 (system 2), signed.
fn assign_frame(signer: &mut Signer, seq: u8, ts: Timestamp) -> Vec<u8> {
    let ids = SwarmIds::new(1);
    let msg = ids
        .encode(&Transmit {
            to: Addr::Follower(0),
            msg: Message::Assign(Assign {
                leader: 0,
                follower: 0,
                seq: seq as u16,
                sector: 0,
                x_m: 100.0,
                y_m: 200.0,
                orbit_radius_m: 30.0,
            }),
        })
        .unwrap();
    let header = MavHeader {
        system_id: 1,
        component_id: COMPANION_COMPONENT as _,
        sequence: seq,
    };
    signer.sign(header, &msg, ts).unwrap()
}

#[test]
fn a_truncated_frame_at_the_end_of_a_datagram_does_not_hold_back_the_next() {
    let mut signer = Signer::new(key(), 1);
    let t = |s| base() + Duration::from_secs(s);
    let (a, c, d) = (
        assign_frame(&mut signer, 1, t(1)),
        assign_frame(&mut signer, 3, t(3)),
        assign_frame(&mut signer, 4, t(4)),
    );
    // One genuine frame and the start of a longer one (its header says
    // more bytes follow than the next datagram holds), then two genuine.
    let long = genuine().iter().max_by_key(|g| g.len()).unwrap();
    assert!(long.len() - 12 > c.len() + d.len(), "{} bytes", long.len());
    let mut first = a.clone();
    first.extend_from_slice(&long[..12]);
    let mut second = c.clone();
    second.extend_from_slice(&d);

    // The endpoint hands over the next datagram's frames at once.
    let mut ep = SwarmEndpoint::new(key(), SwarmIds::new(1), 2);
    let got = ep.receive(&first, t(5));
    assert_eq!(got.len(), 1, "{got:?}");
    let got = ep.receive(&second, t(5));
    let seqs: Vec<u16> = got
        .iter()
        .map(|g| match g {
            SwarmIn::Negotiation(r) => match r.msg {
                Message::Assign(a) => a.seq,
                other => panic!("{other:?}"),
            },
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(seqs, [3, 4]);
    let k = ep.counters();
    assert_eq!(
        (k.deframe.truncated, k.received, k.rejected()),
        (1, 3, 1),
        "{k:?}"
    );

    // The companion counts the same through `handle_swarm`.
    let mut f = follower();
    f.handle_swarm(&first, 1.0);
    f.handle_swarm(&second, 1.0);
    let k = f.counters();
    assert_eq!(
        (k.deframe.truncated, k.received, k.rejected()),
        (1, 3, 1),
        "{k:?}"
    );
}

/// What is done to a genuine datagram.
#[derive(Debug, Clone)]
enum Damage {
    /// Random bytes, no frame at all.
    Noise(Vec<u8>),
    /// The first `len` bytes of genuine datagram `which`.
    Truncate { which: usize, len: usize },
    /// Genuine datagram `which` with byte `at` xor `mask` (not 0).
    Flip { which: usize, at: usize, mask: u8 },
    /// Genuine datagram `which` with random bytes before and after.
    Wrap {
        which: usize,
        before: Vec<u8>,
        after: Vec<u8>,
    },
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..300).prop_map(Damage::Noise),
        (any::<usize>(), any::<usize>()).prop_map(|(which, len)| Damage::Truncate { which, len }),
        (any::<usize>(), any::<usize>(), 1u8..=255).prop_map(|(which, at, mask)| Damage::Flip {
            which,
            at,
            mask
        }),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 0..40),
            proptest::collection::vec(any::<u8>(), 0..40)
        )
            .prop_map(|(which, before, after)| Damage::Wrap {
                which,
                before,
                after
            }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Random bytes and damaged genuine datagrams into `handle_swarm`:
    /// never a panic, every byte accounted, nothing damaged accepted, and
    /// every damaged frame counted.
    #[test]
    fn bad_datagrams_never_panic_and_are_counted(ops in proptest::collection::vec(damage(), 1..8)) {
        let genuine = genuine();
        let mut c = follower();
        let mut now = 0.5;
        for op in ops {
            let pick = |w: usize| &genuine[w % genuine.len()];
            let (bytes, damaged) = match &op {
                Damage::Noise(b) => (b.clone(), false),
                Damage::Truncate { which, len } => {
                    let g = pick(*which);
                    (g[..len % g.len()].to_vec(), true)
                }
                Damage::Flip { which, at, mask } => {
                    let mut g = pick(*which).clone();
                    let i = at % g.len();
                    g[i] ^= mask;
                    (g, true)
                }
                Damage::Wrap { which, before, after } => {
                    let mut g = before.clone();
                    g.extend_from_slice(pick(*which));
                    g.extend_from_slice(after);
                    (g, false)
                }
            };
            let before = c.counters();
            c.handle_swarm(&bytes, now);
            c.handle_timeout(now);
            let after = c.counters();
            prop_assert_eq!(after.deframe.bytes - before.deframe.bytes, bytes.len() as u64);
            if damaged {
                prop_assert_eq!(after.verify.accepted, before.verify.accepted, "{:?}", op);
                let counted = (after.rejected() + after.deframe.garbage_bytes)
                    - (before.rejected() + before.deframe.garbage_bytes);
                prop_assert!(bytes.is_empty() || counted > 0, "{:?}: {:?}", op, after);
            }
            now += 0.5;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Validly signed swarm messages with arbitrary field values, from any
    /// system (a peer holding the fleet key but sending nonsense), into a
    /// leader's and a follower's companion, with timers running between
    /// them: never a panic, and each is decoded or counted.
    #[test]
    fn signed_nonsense_never_panics(
        frames in proptest::collection::vec(
            (44000u32..=44009, 0u8..=4, proptest::collection::vec(any::<u8>(), 0..=255)),
            1..10,
        )
    ) {
        use mavlink::Message as _;
        let m = mission();
        let inst = Arc::new(Instance::build(&m, Scenario::generate(&m, m.mission.seed)));
        let mut nodes = [
            Companion::new(&config(&m, &inst, Role::Leader(0)), 0.0, base()).unwrap(),
            Companion::new(&config(&m, &inst, Role::Follower(0)), 0.0, base()).unwrap(),
        ];
        let mut signers: Vec<Signer> = (0..=4).map(|s| Signer::new(key(), s)).collect();
        let mut now = 0.0;
        for (i, (id, sysid, payload)) in frames.into_iter().enumerate() {
            let Ok(msg) = firewatch::link::dialect::SwarmMessage::parse(
                mavlink::MavlinkVersion::V2,
                id,
                &payload,
            ) else {
                continue;
            };
            let header = MavHeader {
                system_id: sysid as u32,
                component_id: COMPANION_COMPONENT as _,
                sequence: i as u8,
            };
            now += 3.0;
            let ts = base() + Duration::from_secs_f64(now);
            let frame = signers[sysid as usize].sign(header, &msg, ts).unwrap();
            for c in &mut nodes {
                let before = c.counters();
                c.handle_swarm(&frame, now);
                c.handle_timeout(now + 1.0);
                while c.poll_transmit().is_some() {}
                let after = c.counters();
                prop_assert_eq!(after.verify.accepted, before.verify.accepted + 1, "{:?}", msg);
            }
        }
    }
}

#[test]
fn swarm_timestamps_follow_the_given_base_and_never_go_back() {
    let mut c = follower();
    // The signature trailer: link id, 48-bit timestamp, 6 bytes of value.
    let stamps_at = |c: &mut Companion, now: f64| {
        c.handle_timeout(now);
        let mut ts = Vec::new();
        while let Some(o) = c.poll_transmit() {
            if let Outgoing::Swarm(d) = o {
                let mut b = [0u8; 8];
                b[..6].copy_from_slice(&d[d.len() - 12..d.len() - 6]);
                ts.push(u64::from_le_bytes(b));
            }
        }
        ts
    };
    let unit = |s: u64| (base() + Duration::from_secs(s)).units();
    // FW_STATUS once a second, stamped base + simulated time.
    assert_eq!(stamps_at(&mut c, 0.0), [unit(0)]);
    assert_eq!(stamps_at(&mut c, 1.0), [unit(1)]);
    // The driver's clock stepped back: still later than the last frame.
    c.sync_clock(2.0, base());
    assert_eq!(stamps_at(&mut c, 2.0), [unit(1) + 1]);
    // And forward: the new base.
    c.sync_clock(3.0, base() + Duration::from_secs(100));
    assert_eq!(stamps_at(&mut c, 3.0), [unit(100)]);
}
