//! `firewatch perimeter` over a real UDP socket on loopback: the operator's
//! signed FW_PERIMETER chunks reach a drone's swarm endpoint, which hands
//! over the file's perimeter vertex for vertex (to degE7) and says so
//! (FW_PERIMETER_ACK), and the command exits 0 naming it; with a wrong key
//! nobody holds it and the command exits 5; unsigned,
//! tampered, older and malformed chunks are dropped and counted. A missing
//! or malformed GeoJSON stops the command with exit code 2, naming it.

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, SystemTime};

use firewatch::companion::swarm::{SwarmEndpoint, SwarmIn};
use firewatch::link::dialect::{SwarmMessage, FW_PERIMETER_DATA};
use firewatch::link::perimeter::to_chunks;
use firewatch::link::signing::{Key, Signer, Timestamp};
use firewatch::link::swarm::SwarmIds;
use firewatch::model::perimeter;
use firewatch::onboard::swarm::FleetShape;
use geo::{CoordsIter, MultiPolygon};
use mavlink::{MavHeader, MavlinkVersion};

const KEY: [u8; 32] = *b"firewatch perimeter push test ke";

fn firewatch() -> Command {
    Command::new(env!("CARGO_BIN_EXE_firewatch"))
}

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/incident_example.geojson")
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn key_file(dir: &Path) -> PathBuf {
    let f = dir.join("fleet.key");
    std::fs::write(&f, format!("{}\n", Key::new(KEY).to_hex())).unwrap();
    f
}

fn now() -> Timestamp {
    Timestamp::from_system_time(SystemTime::now())
}

/// Every vertex of every ring, in degE7, in order.
fn e7(m: &MultiPolygon<f64>) -> Vec<Vec<(i64, i64)>> {
    let ring = |r: &geo::LineString<f64>| {
        r.coords_iter()
            .map(|c| ((c.x * 1e7).round() as i64, (c.y * 1e7).round() as i64))
            .collect()
    };
    m.0.iter()
        .flat_map(|p| std::iter::once(ring(p.exterior())).chain(p.interiors().iter().map(ring)))
        .collect()
}

/// The endpoint of follower system 8 in a fleet of 3 coalitions, with the
/// fleet's shape (which an operator's system id 255 is outside of).
fn endpoint() -> SwarmEndpoint {
    SwarmEndpoint::new(Key::new(KEY), SwarmIds::new(3), 8).with_shape(FleetShape {
        followers: 5,
        sectors: vec![2, 2, 2],
    })
}

fn perimeters(got: Vec<SwarmIn>) -> Vec<(u32, MultiPolygon<f64>)> {
    got.into_iter()
        .filter_map(|i| match i {
            SwarmIn::Perimeter {
                update, perimeter, ..
            } => Some((update, perimeter)),
            _ => None,
        })
        .collect()
}

/// Signed frames of `chunks` from system 200, a second operator.
fn signed(signer: &mut Signer, chunks: &[FW_PERIMETER_DATA]) -> Vec<Vec<u8>> {
    chunks
        .iter()
        .zip(0u8..)
        .map(|(c, sequence)| {
            let h = MavHeader {
                system_id: 200,
                component_id: 190,
                sequence,
            };
            signer
                .sign(h, &SwarmMessage::FW_PERIMETER(c.clone()), now())
                .unwrap()
        })
        .collect()
}

/// Run `cmd` (a `firewatch perimeter` pushing to `fleet`) while `drone`,
/// behind `fleet`, answers as a drone does: its FW_STATUS (signed with
/// `key`, its clock running `speedup` times the wall clock) every 100 ms
/// to where the chunks come from, and the endpoint's FW_PERIMETER_ACKs. The command's output and every datagram it sent.
fn answered(
    mut cmd: Command,
    fleet: &UdpSocket,
    drone: &mut SwarmEndpoint,
    key: [u8; 32],
    speedup: f64,
) -> (std::process::Output, Vec<Vec<u8>>) {
    let mut child = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    fleet
        .set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let mut status = Signer::new(Key::new(key), 8);
    let mut sender = None;
    let mut got = Vec::new();
    let mut buf = [0u8; 2048];
    let began = std::time::Instant::now();
    let mut next_status = began;
    let mut seq = 0u8;
    while child.try_wait().unwrap().is_none() {
        if let Ok((n, from)) = fleet.recv_from(&mut buf) {
            sender = Some(from);
            got.push(buf[..n].to_vec());
            drone.receive(&buf[..n], now());
        }
        let Some(to) = sender else { continue };
        if std::time::Instant::now() >= next_status {
            next_status += Duration::from_millis(100);
            let h = MavHeader {
                system_id: 8,
                component_id: 191,
                sequence: seq,
            };
            seq = seq.wrapping_add(1);
            // Its clock runs at the speedup the command is told.
            let time_boot_ms = (began.elapsed().as_secs_f64() * speedup * 1000.0) as u32;
            let st = firewatch::link::dialect::FW_STATUS_DATA {
                time_boot_ms,
                ..Default::default()
            };
            let f = status.sign(h, &SwarmMessage::FW_STATUS(st), now()).unwrap();
            let _ = fleet.send_to(&f, to);
        }
        drone.poll_acks(now());
        while let Some(d) = drone.poll_datagram() {
            let _ = fleet.send_to(&d, to);
        }
    }
    (child.wait_with_output().unwrap(), got)
}

fn push(fleet: &UdpSocket, key: &Path, deadline_s: &str) -> Command {
    let mut c = firewatch();
    c.arg("perimeter")
        .arg("--swarm")
        .arg(fleet.local_addr().unwrap().to_string())
        .arg("--key")
        .arg(key)
        .args([
            "--update",
            "1000",
            "--speedup",
            "10",
            "--deadline",
            deadline_s,
        ])
        .arg(example());
    c
}

#[test]
fn a_pushed_perimeter_reaches_the_fleet_and_bad_chunks_are_counted() {
    let dir = scratch("perimeter-push");
    let key = key_file(&dir);
    let fleet = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut drone = endpoint();
    let (out, datagrams) = answered(push(&fleet, &key, "60"), &fleet, &mut drone, KEY, 10.0);
    fleet
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Rings of 28, 10 and 12 vertices: one chunk each.
    assert!(
        stdout.contains("perimeter update 1000: 3 chunks, 50 vertices in 2 polygons"),
        "{stdout}"
    );
    assert!(
        stdout.contains("perimeter update 1000: held by all 1 live drones"),
        "{stdout}"
    );
    assert!(stdout.contains("  held by: 8\n"), "{stdout}");
    assert_eq!(datagrams.len(), 3, "one round: nothing resent");

    // The chunks again, into a fresh drone.
    let mut drone = endpoint();
    let mut got = Vec::new();
    for d in &datagrams {
        got.extend(drone.receive(d, now()));
    }
    let got = perimeters(got);
    assert_eq!(got.len(), 1, "{:?}", drone.counters());
    let file = perimeter::load(&example()).unwrap();
    assert_eq!(got[0].0, 1000);
    assert_eq!(e7(&got[0].1), e7(&file));
    let c = drone.counters();
    assert_eq!((c.perimeter.chunks, c.perimeter.accepted), (3, 1), "{c:?}");

    // Now the bad ones, each from a second operator (system 200).
    let fire = perimeter::load(&example()).unwrap();
    let mut signer = Signer::new(Key::new(KEY), 200);
    // Unsigned.
    let newer = to_chunks(2000, &fire).unwrap();
    let mut unsigned = Vec::new();
    let h = MavHeader {
        system_id: 200,
        component_id: 190,
        sequence: 0,
    };
    mavlink::write_versioned_msg(
        &mut unsigned,
        MavlinkVersion::V2,
        h,
        &SwarmMessage::FW_PERIMETER(newer[0].clone()),
    )
    .unwrap();
    // Tampered: a latitude byte changed after signing, the checksum made
    // good again.
    let mut tampered = signed(&mut signer, &newer[..1]).remove(0);
    crate::common::tamper_keeping_crc(&mut tampered, 20, 0x01);
    // An older update than the one applied, signed right.
    let older = signed(&mut signer, &to_chunks(999, &fire).unwrap());
    // A malformed chunk, signed right: its index is past its count.
    let malformed = signed(
        &mut signer,
        &[FW_PERIMETER_DATA {
            chunk: 5,
            ..newer[1]
        }],
    );
    let mut sent = vec![unsigned, tampered];
    sent.extend(older);
    sent.extend(malformed);
    for d in &sent {
        fleet.send_to(d, fleet.local_addr().unwrap()).unwrap();
    }
    let mut buf = [0u8; 2048];
    for _ in &sent {
        let (n, _) = fleet.recv_from(&mut buf).unwrap();
        let items = drone.receive(&buf[..n], now());
        assert!(perimeters(items).is_empty());
    }
    let c = drone.counters();
    assert_eq!(c.verify.unsigned, 1, "{c:?}");
    assert_eq!(c.verify.bad_signature + c.deframe.bad_crc, 1, "{c:?}");
    assert_eq!(c.perimeter.stale, 3, "{c:?}");
    assert_eq!(c.perimeter.malformed, 1, "{c:?}");
    assert_eq!(c.perimeter.accepted, 1, "{c:?}");
    assert_eq!(c.rejected(), 6, "{c:?}");
    assert_eq!(c.verify.accepted, c.accepted_accounted(), "{c:?}");

    // The newer update, signed right, still goes through.
    let mut got = Vec::new();
    for d in signed(&mut signer, &newer) {
        got.extend(drone.receive(&d, now()));
    }
    let got = perimeters(got);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].0, 2000);
    assert_eq!(e7(&got[0].1), e7(&file));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_or_malformed_perimeter_exits_2_naming_it() {
    let dir = scratch("perimeter-push-bad");
    let key = key_file(&dir);
    // Nothing listens there: the command must stop before sending.
    let swarm = "127.0.0.1:9";
    let not_json = dir.join("not-json.geojson");
    std::fs::write(&not_json, "{\"type\": [").unwrap();
    let cases = [
        (
            dir.join("missing.geojson"),
            "missing.geojson: cannot read the fire perimeter",
        ),
        (
            not_json,
            "not-json.geojson:1:10: the fire perimeter is not JSON",
        ),
    ];
    for (file, want) in cases {
        let out = firewatch()
            .args(["perimeter", "--swarm", swarm, "--key"])
            .arg(&key)
            .arg(&file)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", file.display());
        assert!(err.contains(want), "gave: {err}\nwant: {want}");
        assert!(out.stdout.is_empty(), "nothing sent");
    }
    // A bad key file is a usage error too.
    let out = firewatch()
        .args(["perimeter", "--swarm", swarm, "--key"])
        .arg(dir.join("no.key"))
        .arg(example())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--key"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_push_with_the_wrong_key_exits_5_saying_nobody_holds_it() {
    let dir = scratch("perimeter-push-wrong-key");
    let wrong = dir.join("wrong.key");
    std::fs::write(&wrong, format!("{}\n", Key::new([9; 32]).to_hex())).unwrap();
    let fleet = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut drone = endpoint();
    let (out, datagrams) = answered(push(&fleet, &wrong, "20"), &fleet, &mut drone, KEY, 10.0);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(5), "{stdout}");
    assert!(
        stdout.contains("nobody holds it (1 live drones heard"),
        "{stdout}"
    );
    assert!(stdout.contains("is --key the fleet's key?"), "{stdout}");
    let c = drone.counters();
    assert_eq!(c.perimeter.accepted, 0, "{c:?}");
    assert_eq!(c.verify.bad_signature as usize, datagrams.len(), "{c:?}");
    assert!(datagrams.len() > 3, "it resent until the deadline");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A surveyed perimeter of 7,630 vertices: a wobbly fire 6 km across of
/// 7,000 around an unburnt island of 630.
fn survey_geojson() -> String {
    let ring = |n: usize, r: f64, wobble: f64| {
        let mut coords: Vec<serde_json::Value> = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                let j = ((i as f64 * 12.9898).sin() * 43_758.545).fract() * 4.0;
                let rr = r + wobble * (7.0 * a).sin() + j;
                let (x, y) = (rr * a.cos(), rr * a.sin());
                serde_json::json!([-111.7 + x / (111_195.0 * 0.8181), 35.1 + y / 111_195.0])
            })
            .collect();
        coords.push(coords[0].clone());
        coords
    };
    serde_json::json!({
        "type": "Polygon",
        "coordinates": [ring(7000, 3000.0, 150.0), ring(630, 500.0, 30.0)]
    })
    .to_string()
}

#[test]
fn a_7630_vertex_perimeter_is_simplified_to_fit_and_delivered() {
    let dir = scratch("perimeter-push-survey");
    let key = key_file(&dir);
    let file = dir.join("survey.geojson");
    std::fs::write(&file, survey_geojson()).unwrap();
    let fleet = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut drone = endpoint();
    let mut cmd = firewatch();
    cmd.arg("perimeter")
        .arg("--swarm")
        .arg(fleet.local_addr().unwrap().to_string())
        .arg("--key")
        .arg(&key)
        .args(["--update", "3000", "--speedup", "20", "--deadline", "120"])
        .arg(&file);
    let (out, _) = answered(cmd, &fleet, &mut drone, KEY, 20.0);
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("perimeter simplified to fit (topology preserved): 7630 -> "))
        .unwrap_or_else(|| panic!("{stdout}"));
    let pct: f64 = line
        .rsplit_once('(')
        .unwrap()
        .1
        .trim_end_matches(" %)")
        .parse()
        .unwrap();
    assert!(pct.abs() <= 1.0, "{line}");
    assert!(stdout.contains("held by all 1 live drones"), "{stdout}");
    assert_eq!(drone.perimeter_held(), Some(3000));
    std::fs::remove_dir_all(&dir).unwrap();
}
