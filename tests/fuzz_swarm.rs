//! The swarm fuzz harness on stable: deterministic pseudo-random bytes,
//! scripts of validly signed swarm frames, bit flips of a real negotiation's
//! datagrams, and signed frames laced with NaN, infinities, huge and
//! negative numbers, speed 0, indices past the fleet, replays and
//! truncations go into a leader's and a follower's companion as datagrams
//! from peers (`firewatch::onboard::fuzz`). No input panics, every byte and
//! datagram is accounted for in the endpoint's counters (the harness asserts
//! it), every genuine frame no flip hit still gets through, and what no drone
//! of the fleet sends is refused and counted, never handed to a drone.

use std::collections::VecDeque;

use firewatch::coalition::protocol::messages::{Assign, Bid, Proposal, Response};
use firewatch::coalition::protocol::{Addr, Message, Transmit, ALL_LEADERS};
use firewatch::drone::Role;
use firewatch::emulate::mission::vehicles;
use firewatch::emulator::arducopter::ArduCopter;
use firewatch::emulator::{Boot, Vehicle};
use firewatch::link::dialect::{SwarmMessage, FW_ROSTER_DATA, FW_STATUS_DATA};
use firewatch::link::signing::Signer;
use firewatch::link::swarm::{Received, SwarmIds, COMPANION_COMPONENT};
use firewatch::onboard::fuzz::{
    assert_fleet_sends, config, feed_swarm, fleet, fuzz_input, script_datagrams, stamp, FeedReport,
    FOLLOWERS, LEADERS,
};
use firewatch::onboard::swarm::SwarmIn;
use firewatch::onboard::{Companion, Outgoing};
use mavlink::MavHeader;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

/// The whole fleet of the harness (two leaders, four followers, each on an
/// emulated ArduCopter) negotiating for `secs` simulated seconds over a
/// lossless broadcast medium: every swarm datagram sent, in order.
fn negotiation(secs: f64) -> Vec<Vec<u8>> {
    let (m, inst) = fleet();
    let specs = vehicles(m, &inst.scenario);
    let roles: Vec<Role> = (0..LEADERS as usize)
        .map(Role::Leader)
        .chain((0..FOLLOWERS as usize).map(Role::Follower))
        .collect();
    let mut nodes: Vec<(Companion, ArduCopter, u8)> = roles
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let c = Companion::new(&config(*r), 0.0, stamp(0.0)).unwrap();
            let v = ArduCopter::new(i as u8 + 1, specs[i].home, specs[i].flight_time_s, 0.0)
                .with_boot(Boot::QUICK);
            (c, v, 0)
        })
        .collect();
    let mut air: VecDeque<(usize, Vec<u8>)> = VecDeque::new();
    let mut sent = Vec::new();
    let mut now = 0.0;
    while now < secs {
        now += 0.05;
        for (c, v, seq) in nodes.iter_mut() {
            v.advance(now);
            while let Some((_, msg)) = v.next_frame() {
                let h = MavHeader {
                    system_id: v.sysid() as u32,
                    component_id: 1,
                    sequence: *seq,
                };
                *seq = seq.wrapping_add(1);
                c.handle_autopilot(&h, &msg, now);
            }
            c.handle_timeout(now);
        }
        while let Some((from, d)) = air.pop_front() {
            for (i, (c, _, _)) in nodes.iter_mut().enumerate() {
                if i != from {
                    c.handle_swarm(&d, now);
                }
            }
            sent.push(d);
        }
        for (i, (c, v, _)) in nodes.iter_mut().enumerate() {
            while let Some(o) = c.poll_transmit() {
                match o {
                    Outgoing::Autopilot(h, msg) => v.on_frame(0, &h, &msg, now),
                    Outgoing::Swarm(d) => air.push_back((i, d)),
                }
            }
        }
    }
    // Every follower took a sector: a whole negotiation.
    for (c, _, _) in &nodes[LEADERS as usize..] {
        assert!(c.drone().station().is_some(), "{:?}", c.status());
    }
    sent
}

fn genuine() -> &'static [Vec<u8>] {
    static G: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    G.get_or_init(|| negotiation(30.0))
}

#[test]
fn a_real_negotiation_gets_through_the_harness() {
    let g = genuine();
    let r = feed_swarm(g);
    println!("{} datagrams: {r:?}", g.len());
    for (i, k) in r.nodes.iter().enumerate() {
        // Each node's own frames are counted as its own; every other
        // genuine frame is handed to its drone.
        assert_eq!(k.verify.accepted, g.len() as u64, "{k:?}");
        assert_eq!(k.rejected(), k.own, "{k:?}");
        assert_eq!(k.stale, 0, "{k:?}");
        assert_eq!(r.handed[i] + k.own, g.len() as u64, "{k:?}");
        assert!(k.received > 20 && k.statuses > 20, "{k:?}");
    }
    assert!(r.nodes[0].rosters > 0 || r.nodes[1].rosters > 0, "{r:?}");
}

#[test]
fn bit_flips_of_a_real_negotiation_never_break_a_companion() {
    let clean = genuine();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5A_F1);
    let mut totals = FeedReport::default().nodes[0];
    let rounds = 120;
    for _ in 0..rounds {
        let mut d = clean.to_vec();
        let mut hit = vec![false; d.len()];
        for _ in 0..rng.random_range(1..=12) {
            let w = rng.random_range(0..d.len());
            let at = rng.random_range(0..d[w].len());
            d[w][at] ^= 1 << rng.random_range(0..8);
            hit[w] = true;
        }
        let untouched = hit.iter().filter(|h| !**h).count() as u64;
        let r = feed_swarm(&d);
        for (i, k) in r.nodes.iter().enumerate() {
            // A flipped frame never passes the signature: exactly the
            // untouched ones are accepted, and each is handed to the drone
            // (or is the node's own).
            assert_eq!(k.verify.accepted, untouched, "{k:?}");
            assert_eq!((k.undecodable, k.out_of_range, k.stale), (0, 0, 0), "{k:?}");
            assert_eq!(r.handed[i] + k.own, untouched, "{k:?}");
            assert!(k.rejected() - k.own >= (d.len() as u64 - untouched).min(1));
        }
        let k = r.nodes[1];
        totals.verify.accepted += k.verify.accepted;
        totals.verify.bad_signature += k.verify.bad_signature;
        totals.verify.unsigned += k.verify.unsigned;
        totals.verify.malformed += k.verify.malformed;
        totals.deframe.bad_crc += k.deframe.bad_crc;
        totals.deframe.undecodable += k.deframe.undecodable;
        totals.deframe.unknown_id += k.deframe.unknown_id;
    }
    println!(
        "{rounds} flipped negotiations of {} datagrams: {totals:?}",
        clean.len()
    );
    assert!(totals.deframe.bad_crc > 0 && totals.verify.accepted > 0);
}

#[test]
fn random_bytes_and_random_scripts_never_panic_and_counts_add_up() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let (mut raw, mut scripted) = (FeedReport::default(), FeedReport::default());
    let add = |t: &mut FeedReport, r: &FeedReport| {
        t.datagrams += r.datagrams;
        for i in 0..2 {
            t.handed[i] += r.handed[i];
            let (a, b) = (&mut t.nodes[i], &r.nodes[i]);
            a.verify.accepted += b.verify.accepted;
            a.verify.replayed += b.verify.replayed;
            a.verify.bad_signature += b.verify.bad_signature;
            a.out_of_range += b.out_of_range;
            a.undecodable += b.undecodable;
            a.stale += b.stale;
            a.deframe.truncated += b.deframe.truncated;
        }
    };
    for round in 0..2000 {
        let n = rng.random_range(0..600);
        let mut data = vec![0u8; n];
        rng.fill(&mut data[..]);
        if round % 4 == 0 && n > 0 {
            // Many start markers, as a fuzzer soon finds out.
            for b in data.iter_mut().skip(1).step_by(9) {
                *b = 0xFD;
            }
        }
        let r = fuzz_input(&data);
        match data.first() {
            Some(first) if first & 1 == 1 => add(&mut scripted, &r),
            _ => add(&mut raw, &r),
        }
    }
    println!("raw: {raw:?}\nscripted: {scripted:?}");
    // The scripts get past the signature to the decoders and beyond.
    for i in 0..2 {
        let k = &scripted.nodes[i];
        assert!(k.verify.accepted > 100 && scripted.handed[i] > 10, "{k:?}");
        assert!(k.out_of_range > 10 && k.undecodable > 10, "{k:?}");
        assert!(
            k.verify.replayed > 10 && k.verify.bad_signature > 10,
            "{k:?}"
        );
        assert!(k.deframe.truncated > 10, "{k:?}");
    }
}

/// A frame of `msg` to `to`, signed by system `source` at simulated `t`.
fn signed(source: u8, to: Addr, msg: Message, t: f64) -> Vec<u8> {
    let wire = SwarmIds::new(LEADERS)
        .encode(&Transmit { to, msg })
        .unwrap();
    raw(source, &wire, t)
}

fn raw(source: u8, wire: &SwarmMessage, t: f64) -> Vec<u8> {
    let header = MavHeader {
        system_id: source as u32,
        component_id: COMPANION_COMPONENT,
        sequence: 0,
    };
    Signer::new(firewatch::onboard::fuzz::key(), source)
        .sign(header, wire, stamp(t))
        .unwrap()
}

fn response(speed: f32, x: f32, flight_time: f32, price: f64) -> Message {
    Message::Response(Response {
        follower: 1,
        leader: 0,
        x_m: x,
        y_m: 10.0,
        speed_mps: speed,
        flight_time_s: flight_time,
        properties: [150.0; 8],
        resources: [0.0; 8],
        price,
    })
}

fn assign(follower: u16, sector: u8, x: f32, radius: f32) -> Message {
    Message::Assign(Assign {
        leader: 0,
        follower,
        seq: 1,
        sector,
        x_m: x,
        y_m: 20.0,
        orbit_radius_m: radius,
    })
}

#[test]
fn what_no_drone_of_the_fleet_sends_is_refused_and_counted_not_acted_on() {
    let (nan, inf, huge) = (f32::NAN, f32::INFINITY, f32::MAX);
    // Follower 1 is system 4, leader 0 system 1; follower 0 system 3.
    let to_leader = Addr::Leader(0);
    let to_f0 = Addr::Follower(0);
    let roster = |members: [u8; 2], sectors: [u8; 2], count: u8| {
        let mut w = FW_ROSTER_DATA {
            epoch: 9,
            coalition: 0,
            count,
            ..Default::default()
        };
        w.members[..2].copy_from_slice(&members);
        w.sectors[..2].copy_from_slice(&sectors);
        w
    };
    let mut refused: Vec<(&str, Vec<u8>)> = vec![
        (
            "speed 0",
            signed(4, to_leader, response(0.0, 5.0, 900.0, 0.0), 1.0),
        ),
        (
            "speed NaN",
            signed(4, to_leader, response(nan, 5.0, 900.0, 0.0), 1.1),
        ),
        (
            "negative speed",
            signed(4, to_leader, response(-huge, 5.0, 900.0, 0.0), 1.2),
        ),
        (
            "NaN position",
            signed(4, to_leader, response(6.0, nan, 900.0, 0.0), 1.3),
        ),
        (
            "infinite position",
            signed(4, to_leader, response(6.0, -inf, 900.0, 0.0), 1.4),
        ),
        (
            "negative flight time",
            signed(4, to_leader, response(6.0, 5.0, -1.0, 0.0), 1.5),
        ),
        (
            "NaN price",
            signed(4, to_leader, response(6.0, 5.0, 900.0, f64::NAN), 1.6),
        ),
        (
            "response to leader 7",
            signed(
                4,
                to_leader,
                match response(6.0, 5.0, 900.0, 0.0) {
                    Message::Response(mut r) => {
                        r.leader = 7;
                        Message::Response(r)
                    }
                    _ => unreachable!(),
                },
                1.7,
            ),
        ),
        (
            "assign sector 200",
            signed(1, to_f0, assign(0, 200, 5.0, 30.0), 2.0),
        ),
        (
            "assign sector 3",
            signed(1, to_f0, assign(0, 3, 5.0, 30.0), 2.1),
        ),
        (
            "assign follower 9",
            signed(1, to_f0, assign(9, 0, 5.0, 30.0), 2.2),
        ),
        (
            "assign NaN x",
            signed(1, to_f0, assign(0, 0, nan, 30.0), 2.3),
        ),
        (
            "assign radius 0",
            signed(1, to_f0, assign(0, 0, 5.0, 0.0), 2.4),
        ),
        (
            "assign huge negative radius",
            signed(1, to_f0, assign(0, 0, 5.0, -huge), 2.5),
        ),
        (
            "bid sector 250",
            signed(
                1,
                to_f0,
                Message::Bid(Bid {
                    leader: 0,
                    follower: 0,
                    seq: 2,
                    sector: 250,
                    amount: 1.0,
                }),
                2.6,
            ),
        ),
        (
            "bid infinite amount",
            signed(
                1,
                to_f0,
                Message::Bid(Bid {
                    leader: 0,
                    follower: 0,
                    seq: 3,
                    sector: 0,
                    amount: f64::NEG_INFINITY,
                }),
                2.7,
            ),
        ),
        (
            "proposal of 0 sectors",
            signed(1, Addr::Followers, proposal(0, 150.0), 2.8),
        ),
        (
            "proposal of 200 sectors",
            signed(1, Addr::Followers, proposal(200, 150.0), 2.9),
        ),
        (
            "proposal radius NaN",
            signed(1, Addr::Followers, proposal(3, nan), 3.0),
        ),
        (
            "a follower past the fleet (system 7)",
            signed(
                7,
                to_leader,
                match response(6.0, 5.0, 900.0, 0.0) {
                    Message::Response(mut r) => {
                        r.follower = 4;
                        Message::Response(r)
                    }
                    _ => unreachable!(),
                },
                3.1,
            ),
        ),
        (
            "a status from system 7",
            raw(
                7,
                &SwarmMessage::FW_STATUS(FW_STATUS_DATA {
                    battery_remaining: 100,
                    ..Default::default()
                }),
                3.2,
            ),
        ),
        (
            "roster member past the fleet",
            raw(
                1,
                &SwarmMessage::FW_ROSTER(roster([3, 200], [0, 1], 2)),
                3.3,
            ),
        ),
        (
            "roster member a leader",
            raw(1, &SwarmMessage::FW_ROSTER(roster([3, 2], [0, 1], 2)), 3.4),
        ),
        (
            "roster sector 200",
            raw(
                1,
                &SwarmMessage::FW_ROSTER(roster([3, 4], [0, 200], 2)),
                3.5,
            ),
        ),
        (
            "roster of 40 members",
            raw(1, &SwarmMessage::FW_ROSTER(roster([3, 4], [0, 1], 40)), 3.6),
        ),
        (
            "roster of coalition 5",
            raw(
                1,
                &SwarmMessage::FW_ROSTER(FW_ROSTER_DATA {
                    coalition: 5,
                    epoch: 9,
                    ..Default::default()
                }),
                3.7,
            ),
        ),
    ];
    // Leader 1 (system 2) sends coalition 0's roster: not its own.
    let other = raw(2, &SwarmMessage::FW_ROSTER(roster([3, 4], [0, 1], 2)), 3.8);
    let r = feed_swarm(&[other]);
    for (i, k) in r.nodes.iter().enumerate() {
        assert_eq!((k.undecodable, r.handed[i]), (1, 0), "{k:?}");
    }
    // Each is refused by a leader's and a follower's companion alike, none
    // handed to a drone.
    for (name, d) in &refused {
        let r = feed_swarm(&[d]);
        // Leader 0's frames are the leader node's own: the follower node
        // (system 3) judges them.
        assert_eq!(r.nodes[1].own, 0);
        for (i, k) in r.nodes.iter().enumerate().filter(|(_, k)| k.own == 0) {
            assert_eq!(
                (k.verify.accepted, k.out_of_range, r.handed[i]),
                (1, 1, 0),
                "{name}: {k:?}"
            );
        }
    }
    // In range, the same messages are handed over.
    let fine = [
        signed(4, to_leader, response(6.0, 5.0, 900.0, f64::INFINITY), 1.0),
        signed(
            4,
            Addr::Leaders,
            match response(6.0, 5.0, 900.0, 0.0) {
                Message::Response(mut r) => {
                    r.leader = ALL_LEADERS;
                    Message::Response(r)
                }
                _ => unreachable!(),
            },
            1.1,
        ),
        signed(1, to_f0, assign(0, 2, 5.0, 30.0), 2.0),
        signed(1, Addr::Followers, proposal(3, 150.0), 2.1),
        signed(1, Addr::Followers, proposal(1, 150.0), 2.2),
        raw(1, &SwarmMessage::FW_ROSTER(roster([3, 6], [0, 2], 2)), 3.0),
    ];
    let r = feed_swarm(&fine);
    assert_eq!(r.nodes[1].out_of_range, 0, "{r:?}");
    // The leader node counts leader 0's frames as its own.
    assert_eq!((r.handed[1], r.handed[0]), (6, 2), "{r:?}");

    // Replays and truncations of a genuine frame: counted, not handed over.
    let a = signed(1, to_f0, assign(0, 1, 5.0, 30.0), 5.0);
    let older = signed(1, to_f0, assign(0, 2, 5.0, 30.0), 4.0);
    refused.clear();
    let mut cut = a.clone();
    cut.truncate(a.len() - 5);
    let r = feed_swarm(&[a.clone(), a.clone(), older, cut, a[1..].to_vec()]);
    let k = r.nodes[1];
    assert_eq!(
        (k.verify.accepted, k.verify.replayed, r.handed[1]),
        (1, 2, 1),
        "{k:?}"
    );
    assert_eq!(k.deframe.truncated, 1, "{k:?}");
    assert!(k.deframe.garbage_bytes >= a.len() as u64 - 1, "{k:?}");
}

fn proposal(sectors: u8, radius: f32) -> Message {
    Message::Proposal(Proposal {
        leader: 0,
        sectors,
        priority: 50,
        centre_x_m: 400.0,
        centre_y_m: 500.0,
        radius_m: radius,
        mission_time_s: 900.0,
        required_properties: [100.0; 8],
        required_resources: [0.0; 8],
    })
}

/// The harness would catch a peer's speed of 0 handed to a drone (the
/// paper leader's assignment once divided by it): its own check refuses it.
#[test]
#[should_panic(expected = "no drone of the fleet sends it")]
fn the_harness_catches_a_speed_of_0_handed_to_a_drone() {
    let Message::Response(r) = response(0.0, 5.0, 900.0, 0.0) else {
        unreachable!()
    };
    assert_fleet_sends(&SwarmIn::Negotiation(Received {
        from: Addr::Follower(1),
        to: Addr::Leader(0),
        msg: Message::Response(r),
    }));
}

#[test]
fn a_script_with_another_key_is_refused_and_the_same_script_replays_the_same() {
    // One record per message, each in a datagram of its own, the indices
    // folded into the fleet; then every frame signed with another key.
    let script: Vec<u8> = (0..10u8)
        .flat_map(|i| [0x80 | 0x70 | i, 5, 0x04, 0])
        .collect();
    let forged: Vec<u8> = (0..10u8)
        .flat_map(|i| [0x80 | 0x70 | i, 5, 0x07, 0])
        .collect();
    assert_eq!(script_datagrams(&script).len(), 10);
    let a = feed_swarm(&script_datagrams(&script));
    assert_eq!(a, feed_swarm(&script_datagrams(&script)), "deterministic");
    let f = feed_swarm(&script_datagrams(&forged));
    for i in 0..2 {
        assert_eq!(f.nodes[i].verify.bad_signature, 10, "{f:?}");
        assert_eq!(f.handed[i], 0);
        assert!(a.nodes[i].verify.accepted == 10, "{a:?}");
    }
}
