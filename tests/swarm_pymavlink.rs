//! Real pymavlink reads the swarm link that Rust writes, and the other way
//! round (tests/py/swarm_dialect.py): pymavlink generates the firewatch
//! dialect from dialect/firewatch.xml with its mavgen, checks the signatures
//! of the FW_* frames Rust signed with the fleet key, refuses a frame signed
//! with another key, an unsigned one and a replay, and signs every frame it
//! accepted again; Rust verifies those and gets every field back bit for
//! bit, then verifies and decodes pymavlink's own FW_STATUS and FW_ROSTER.
//! An operator's FW_PERIMETER chunk (system 255, component 190) makes the
//! same round trip.
//! Needs the venv that tests/run installs; fails, never skips, without it.

use crate::common;

use std::path::PathBuf;
use std::time::{Duration, SystemTime};

use firewatch::coalition::protocol::messages::{
    Answer, Assign, AssignAck, Bid, Outbid, OutbidAck, Proposal, Response,
};
use firewatch::coalition::protocol::{Addr, Message, Transmit};
use firewatch::link::dialect::{FwPhase, FwRole, SwarmMessage, FW_ROSTER_DATA, FW_STATUS_DATA};
use firewatch::link::perimeter::to_chunks;
use firewatch::link::signing::{Key, Signer, Timestamp, Verifier};
use firewatch::link::swarm::{sender, Received, SwarmIds, COMPANION_COMPONENT};
use firewatch::link::Deframer;
use mavlink::MavHeader;
use serde_json::Value;

/// The fleet key of this test.
const KEY: [u8; 32] = *b"firewatch swarm interop test key";
/// The link id Rust signs with, and the one the script signs with.
const RUST_LINK: u8 = 2;
const PY_LINK: u8 = 7;
/// Coalitions in the test fleet: systems 1-3 are leaders, 4.. followers.
const IDS: SwarmIds = SwarmIds::new(3);

/// One of each negotiation message, with extreme values where they fit.
fn transmits() -> Vec<Transmit> {
    let t = |to, msg| Transmit { to, msg };
    vec![
        t(
            Addr::Followers,
            Message::Proposal(Proposal {
                leader: 2,
                sectors: 6,
                priority: 100,
                centre_x_m: -1234.5,
                centre_y_m: f32::MAX,
                radius_m: f32::MIN_POSITIVE,
                mission_time_s: 900.0,
                required_properties: [1.0, 0.5, -0.0, 0.1, 0.0, 0.0, 0.0, f32::MIN],
                required_resources: [f32::from_bits(1), 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-3],
            }),
        ),
        t(
            Addr::Leader(2),
            Message::Response(Response {
                follower: 250,
                leader: 2,
                x_m: -0.0,
                y_m: 3.3,
                speed_mps: 12.0,
                flight_time_s: 1799.5,
                properties: [0.7; 8],
                resources: [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, f32::MAX],
                price: f64::MAX,
            }),
        ),
        t(
            Addr::Follower(7),
            Message::Bid(Bid {
                leader: 0,
                follower: 7,
                seq: u16::MAX,
                sector: 255,
                amount: 1e-300,
            }),
        ),
        t(
            Addr::Leader(0),
            Message::Answer(Answer {
                follower: 7,
                leader: 0,
                seq: u16::MAX,
                accept: true,
                price: f64::INFINITY,
            }),
        ),
        t(
            Addr::Leader(1),
            Message::Outbid(Outbid {
                follower: 1,
                leader: 1,
                seq: 0,
                sector: 3,
                price: 12_345.678_9,
            }),
        ),
        t(
            Addr::Follower(1),
            Message::OutbidAck(OutbidAck {
                leader: 1,
                follower: 1,
                seq: 9,
            }),
        ),
        t(
            Addr::Follower(1),
            Message::Assign(Assign {
                leader: 1,
                follower: 1,
                seq: 10,
                sector: 3,
                x_m: 1.5,
                y_m: -2.25,
                orbit_radius_m: 40.0,
            }),
        ),
        t(
            Addr::Leader(1),
            Message::AssignAck(AssignAck {
                follower: 1,
                leader: 1,
                seq: 10,
                sector: 3,
                accept: false,
                price: 0.1,
            }),
        ),
    ]
}

/// Every frame Rust sends: the negotiation, then a status and a roster.
fn frames() -> Vec<(MavHeader, SwarmMessage)> {
    let header = |system_id: u8, sequence: u8| MavHeader {
        system_id: system_id as u32,
        component_id: COMPANION_COMPONENT,
        sequence,
    };
    let mut v: Vec<_> = transmits()
        .iter()
        .zip(0u8..)
        .map(|(t, seq)| {
            let source = IDS.source_system(&t.msg).unwrap();
            (header(source, seq), IDS.encode(t).unwrap())
        })
        .collect();
    v.push((
        header(5, 100),
        SwarmMessage::FW_STATUS(FW_STATUS_DATA {
            time_boot_ms: u32::MAX,
            lat: -900_000_000,
            lon: 1_800_000_000,
            relative_alt: i32::MIN,
            sector_lat: 473_977_420,
            sector_lon: 85_455_940,
            orbit_radius: 35.5,
            battery_remaining: u16::MAX,
            role: FwRole::FW_ROLE_FOLLOWER,
            coalition: 1,
            sector: 3,
            phase: FwPhase::FW_PHASE_FAILED,
            leader_system: 2,
            ..Default::default()
        }),
    ));
    v.push((
        header(2, 101),
        SwarmMessage::FW_ROSTER(FW_ROSTER_DATA {
            epoch: 77,
            battery_remaining: std::array::from_fn(|i| if i < 3 { 900 + i as u16 } else { 0 }),
            members: std::array::from_fn(|i| if i < 3 { 4 + i as u8 } else { 0 }),
            sectors: std::array::from_fn(|i| if i < 3 { i as u8 } else { 0 }),
            coalition: 1,
            count: 3,
        }),
    ));
    // The first chunk of the incident's perimeter, from a ground station.
    let fire = firewatch::model::perimeter::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("mission_configs/incident_example.geojson"),
    )
    .unwrap();
    let chunk = to_chunks(4_000_000_000, &fire).unwrap().remove(0);
    v.push((
        MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 102,
        },
        SwarmMessage::FW_PERIMETER(chunk),
    ));
    // A drone's answer to that operator: chunks 0, 1 and 9 of 10 held.
    let mut chunks = [0u8; 32];
    chunks[0] = 0b11;
    chunks[1] = 0b10;
    v.push((
        MavHeader {
            system_id: 6,
            component_id: 191,
            sequence: 103,
        },
        SwarmMessage::FW_PERIMETER_ACK(firewatch::link::dialect::FW_PERIMETER_ACK_DATA {
            update: 4_000_000_000,
            held: 3_999_999_999,
            target_system: 255,
            target_component: 190,
            chunks,
        }),
    ));
    v
}

fn now() -> Timestamp {
    Timestamp::from_system_time(SystemTime::now())
}

/// A float field as the script printed it (its Python repr).
fn float(v: &Value) -> f64 {
    v.as_str()
        .unwrap_or_else(|| panic!("a float as a string, got {v}"))
        .parse()
        .unwrap()
}

/// Bitwise equality of two swarm messages (-0.0 is not 0.0 here).
fn same(a: &SwarmMessage, b: &SwarmMessage) -> bool {
    a == b && format!("{a:?}") == format!("{b:?}")
}

fn scratch() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("swarm_pymavlink-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn pymavlink_and_rust_read_each_others_signed_swarm_frames() {
    common::python();
    let dir = scratch();
    let key = Key::new(KEY);
    let key_file = dir.join("fleet.key");
    std::fs::write(&key_file, format!("{}\n", key.to_hex())).unwrap();
    assert_eq!(Key::load(&key_file).unwrap(), key);

    // Rust signs every frame, then adds three that pymavlink must refuse.
    let sent = frames();
    let mut signer = Signer::new(key.clone(), RUST_LINK);
    let mut bytes = Vec::new();
    let mut first = None;
    for (h, m) in &sent {
        let f = signer.sign(*h, m, now()).unwrap();
        first.get_or_insert_with(|| f.clone());
        bytes.extend(f);
    }
    let (h, m) = &sent[0];
    let wrong_key = Signer::new(Key::new([0x55; 32]), RUST_LINK)
        .sign(*h, m, now() + Duration::from_secs(1))
        .unwrap();
    let mut unsigned = Vec::new();
    mavlink::write_v2_msg(&mut unsigned, *h, m).unwrap();
    bytes.extend(wrong_key);
    bytes.extend(unsigned);
    bytes.extend(first.unwrap());
    let rust_frames = dir.join("rust.mavlink");
    std::fs::write(&rust_frames, &bytes).unwrap();

    let echo_file = dir.join("echo.mavlink");
    let own_file = dir.join("own.mavlink");
    let arg = |p: &PathBuf| p.to_str().unwrap().to_owned();
    let out = common::run_script(
        "swarm_dialect.py",
        &[
            arg(&key_file),
            arg(&rust_frames),
            arg(&echo_file),
            arg(&own_file),
        ],
        Duration::from_secs(180),
    );
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();

    // What pymavlink decoded, frame by frame.
    let decoded: Vec<&Value> = lines.iter().filter(|l| l.get("name").is_some()).collect();
    assert_eq!(decoded.len(), sent.len(), "{out}");
    for (d, (h, m)) in decoded.iter().zip(&sent) {
        let name = mavlink::Message::message_name(m);
        assert_eq!(d["name"], name, "{d}");
        assert_eq!(d["id"], mavlink::Message::message_id(m), "{d}");
        assert_eq!(d["src"], h.system_id, "{d}");
        assert_eq!(d["comp"], h.component_id, "{d}");
        assert_eq!(
            (d["signed"].as_bool(), d["link_id"].as_u64()),
            (Some(true), Some(RUST_LINK as u64)),
            "{d}"
        );
        if let Some(t) = mavlink::Message::target_system_id(m) {
            assert_eq!(d["fields"]["target_system"], t, "{d}");
        }
    }
    let field = |name: &str, f: &str| {
        decoded
            .iter()
            .find(|d| d["name"] == name)
            .map(|d| d["fields"][f].clone())
            .unwrap()
    };
    assert_eq!(float(&field("FW_PROPOSAL", "centre_y")), f32::MAX as f64);
    assert_eq!(
        float(&field("FW_PROPOSAL", "radius")),
        f32::MIN_POSITIVE as f64
    );
    assert_eq!(field("FW_PROPOSAL", "required_properties")[2], "-0.0");
    assert_eq!(
        float(&field("FW_PROPOSAL", "required_resources")[0]),
        f32::from_bits(1) as f64
    );
    assert_eq!(float(&field("FW_RESPONSE", "price")), f64::MAX);
    assert_eq!(field("FW_RESPONSE", "follower"), 250);
    assert_eq!(field("FW_ANSWER", "price"), "inf");
    assert_eq!(field("FW_ANSWER", "accept"), 1);
    assert_eq!(float(&field("FW_BID", "amount")), 1e-300);
    assert_eq!(field("FW_BID", "seq"), u16::MAX);
    assert_eq!(field("FW_STATUS", "relative_alt"), i32::MIN);
    assert_eq!(field("FW_STATUS", "phase"), FwPhase::FW_PHASE_FAILED as u8);
    assert_eq!(field("FW_PERIMETER", "update"), 4_000_000_000u32);
    assert_eq!(field("FW_PERIMETER", "vertex_count"), 28);
    // The incident file's first vertex, [-111.676542, 35.155897].
    assert_eq!(field("FW_PERIMETER", "lat")[0], 351_558_970);
    assert_eq!(field("FW_PERIMETER", "lon")[0], -1_116_765_420);
    assert_eq!(field("FW_PERIMETER", "lon")[29], 0);
    assert_eq!(field("FW_PERIMETER_ACK", "held"), 3_999_999_999u32);
    assert_eq!(field("FW_PERIMETER_ACK", "target_system"), 255);
    assert_eq!(field("FW_PERIMETER_ACK", "chunks")[1], 0b10);
    assert_eq!(field("FW_PERIMETER_ACK", "chunks")[31], 0);
    assert_eq!(
        field("FW_ROSTER", "members"),
        serde_json::json!([4, 5, 6, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])
    );

    // The wrong key, the unsigned frame and the replay.
    let bad: Vec<&Value> = lines.iter().filter(|l| l.get("bad").is_some()).collect();
    assert_eq!(bad.len(), 3, "{out}");
    assert!(
        bad.iter()
            .all(|b| b["bad"].as_str().unwrap().contains("signature")),
        "{out}"
    );
    let summary = &lines.last().unwrap()["summary"];
    assert_eq!(summary["good"], sent.len());
    assert_eq!(summary["bad"], 3);
    assert_eq!(summary["goodsig"], sent.len());
    assert_eq!(summary["badsig"], 2, "the wrong key and the replay: {out}");

    // pymavlink signed every frame again: same bytes of payload, every field.
    let mut verifier = Verifier::new(key.clone());
    let mut deframer = Deframer::<SwarmMessage>::new();
    let mut echoed = Vec::new();
    let echo = std::fs::read(&echo_file).unwrap();
    verifier.feed(&mut deframer, &echo, now(), |f, sig| echoed.push((f, sig)));
    assert_eq!(verifier.stats().dropped(), 0, "{:?}", verifier.stats());
    assert_eq!(deframer.stats().total_bad(), 0, "{:?}", deframer.stats());
    assert_eq!(echoed.len(), sent.len());
    for (((h, _, m), sig), (sh, sm)) in echoed.iter().zip(&sent) {
        assert!(same(m, sm), "pymavlink turned\n{sm:?} into\n{m:?}");
        assert_eq!(
            (h.system_id, h.component_id),
            (sh.system_id, sh.component_id)
        );
        assert_eq!(sig.link_id, PY_LINK);
    }
    for (((h, _, m), _), t) in echoed.iter().zip(transmits()) {
        let got = IDS.decode(h.system_id as u8, m).unwrap().unwrap();
        assert_eq!(
            got,
            Received {
                from: sender(&t.msg),
                to: t.to,
                msg: t.msg
            }
        );
    }

    // pymavlink's own status and roster, verified and decoded.
    let own = std::fs::read(&own_file).unwrap();
    let mut verifier = Verifier::new(key.clone());
    let mut deframer = Deframer::<SwarmMessage>::new();
    let mut got = Vec::new();
    verifier.feed(&mut deframer, &own, now(), |f, _| got.push(f));
    assert_eq!(verifier.stats().accepted, 2, "{:?}", verifier.stats());
    let (h, _, status) = &got[0];
    assert_eq!((h.system_id, h.component_id), (200, COMPANION_COMPONENT));
    assert_eq!(
        *status,
        SwarmMessage::FW_STATUS(FW_STATUS_DATA {
            time_boot_ms: 987_654,
            lat: -353_632_610,
            lon: 1_491_652_300,
            relative_alt: -1_500,
            sector_lat: -353_600_000,
            sector_lon: 1_491_600_000,
            orbit_radius: 42.25,
            battery_remaining: 1_234,
            role: FwRole::FW_ROLE_SPARE,
            coalition: 255,
            sector: 255,
            phase: FwPhase::FW_PHASE_LOITERING,
            leader_system: 0,
            ..Default::default()
        })
    );
    assert_eq!(
        got[1].2,
        SwarmMessage::FW_ROSTER(FW_ROSTER_DATA {
            epoch: 4_000_000_000,
            battery_remaining: std::array::from_fn(|i| 600 + i as u16),
            members: std::array::from_fn(|i| 10 + i as u8),
            sectors: std::array::from_fn(|i| if i < 5 { i as u8 } else { 255 }),
            coalition: 2,
            count: 16,
        })
    );
    // Heard again, both are replays.
    verifier.feed(&mut deframer, &own, now(), |_, _| {
        panic!("a replay got through")
    });
    assert_eq!(verifier.stats().replayed, 2);
    // And a verifier with another key takes none of them.
    let mut other = Verifier::new(Key::new([0x55; 32]));
    let mut d = Deframer::<SwarmMessage>::new();
    other.feed(&mut d, &own, now(), |_, _| {
        panic!("another key's frame got through")
    });
    assert_eq!(other.stats().bad_signature, 2);
    std::fs::remove_dir_all(&dir).unwrap();
}
