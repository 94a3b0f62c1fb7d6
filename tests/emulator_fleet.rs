//! Fleet-level behaviour of `firewatch emulate` over real sockets on
//! loopback: the `--gcs` mirror carries every vehicle's frames with its own
//! system id, a PX4 instance streams unasked to SITL's ports, and ArduPilot
//! vehicles can run on UDP as SITL with `--serial0 udpclient:`.

use crate::common;

use std::collections::{BTreeMap, BTreeSet};
use std::net::UdpSocket;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::MavMessage;

/// Message names by system id seen on `sock` for `wall` of time.
fn listen(sock: &UdpSocket, wall: Duration) -> BTreeMap<u8, BTreeSet<String>> {
    sock.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut seen: BTreeMap<u8, BTreeSet<String>> = BTreeMap::new();
    let start = Instant::now();
    let mut buf = [0u8; 2048];
    while start.elapsed() < wall {
        let Ok(n) = sock.recv(&mut buf) else { continue };
        let mut r = mavlink::MavlinkReader::new(&buf[..n]);
        while let Ok((h, m)) = r.read_any_message::<MavMessage>() {
            let name = mavlink::Message::message_name(&m).to_owned();
            seen.entry(h.system_id as u8).or_default().insert(name);
        }
    }
    seen
}

#[test]
fn gcs_mirror_carries_every_vehicle_with_its_own_system_id() {
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    let endpoint = format!("udpout:{}", gcs.local_addr().unwrap());
    let port = common::free_port();
    let _emu = common::emulator_with(
        "arducopter",
        port,
        1.0,
        &[
            "--vehicles",
            "3",
            "--gcs",
            &endpoint,
            "--param",
            "SR0_POSITION=4",
        ],
    );
    let seen = listen(&gcs, Duration::from_secs(3));
    assert_eq!(
        seen.keys().copied().collect::<Vec<_>>(),
        vec![1, 2, 3],
        "{seen:?}"
    );
    for (id, names) in &seen {
        for m in ["HEARTBEAT", "GLOBAL_POSITION_INT"] {
            assert!(names.contains(m), "system {id} mirrored no {m}: {names:?}");
        }
    }
}

#[test]
fn px4_instances_stream_unasked_to_their_api_and_gcs_ports() {
    let port = common::free_udp_port_block();
    // Instance 1's API link goes to port + 1, both GCS links to port + 10.
    let api1 = UdpSocket::bind(("127.0.0.1", port + 1)).unwrap();
    let gcs = UdpSocket::bind(("127.0.0.1", port + 10)).unwrap();
    let _emu = common::emulator_with("px4", port, 1.0, &["--vehicles", "2"]);
    let on_api = listen(&api1, Duration::from_secs(2));
    assert_eq!(
        on_api.keys().copied().collect::<Vec<_>>(),
        vec![2],
        "{on_api:?}"
    );
    assert!(on_api[&2].contains("GLOBAL_POSITION_INT"));
    let on_gcs = listen(&gcs, Duration::from_secs(2));
    assert_eq!(on_gcs.keys().copied().collect::<Vec<_>>(), vec![1, 2]);
    assert!(on_gcs[&1].contains("GPS_RAW_INT"), "{on_gcs:?}");
}

#[test]
fn ardupilot_over_udp_sends_to_its_port_and_answers_whoever_writes() {
    // `--udp`: instance i sends to base + 10 i, as SITL with `--serial0
    // udpclient:127.0.0.1:PORT`; a listener there (udpin) is answered.
    let port = common::free_udp_port_block();
    let sock = UdpSocket::bind(("127.0.0.1", port + 10)).unwrap();
    let _emu = common::emulator_with("arducopter", port, 1.0, &["--vehicles", "2", "--udp"]);
    sock.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut buf = [0u8; 2048];
    let start = Instant::now();
    let vehicle = loop {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "no heartbeat from system 2"
        );
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            continue;
        };
        let mut r = mavlink::MavlinkReader::new(&buf[..n]);
        if let Ok((h, MavMessage::HEARTBEAT(_))) = r.read_any_message::<MavMessage>() {
            assert_eq!(h.system_id, 2, "instance 1 sends to base + 10");
            break from;
        }
    };
    let read =
        MavMessage::PARAM_REQUEST_READ(mavlink::dialects::ardupilotmega::PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 2,
            target_component: 1,
            param_id: "CIRCLE_RADIUS".into(),
        });
    let header = mavlink::MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    let mut frame = Vec::new();
    mavlink::write_v2_msg(&mut frame, header, &read).unwrap();
    sock.send_to(&frame, vehicle).unwrap();
    let start = Instant::now();
    loop {
        assert!(start.elapsed() < Duration::from_secs(5), "no PARAM_VALUE");
        let Ok(n) = sock.recv(&mut buf) else { continue };
        let mut r = mavlink::MavlinkReader::new(&buf[..n]);
        if let Ok((_, MavMessage::PARAM_VALUE(p))) = r.read_any_message::<MavMessage>() {
            assert_eq!(p.param_id.to_str().unwrap(), "CIRCLE_RADIUS");
            break;
        }
    }
}

#[test]
fn mission_fleet_has_leaders_first_then_followers_with_the_missions_autopilots() {
    let port = common::free_port();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args(["emulate", "--mission"])
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/mission_configs/paper_fig3.toml"
        ))
        .args(["--base-port", &port.to_string(), "--duration", "0.5"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let kinds: Vec<&str> = out
        .lines()
        .filter_map(|l| l.split(", ").nth(1)?.split(')').next())
        .collect();
    assert_eq!(kinds.len(), 3 + 24, "{out}");
    assert!(kinds[..3].iter().all(|k| *k == "arduplane"), "{kinds:?}");
    assert!(kinds[3..].iter().all(|k| *k == "arducopter"), "{kinds:?}");
}

#[test]
fn a_mission_fault_for_a_missing_drone_exits_2_naming_file_line_and_field() {
    let dir = std::env::temp_dir().join(format!("firewatch-fleet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mission_configs/paper_fig3.toml"
    ))
    .unwrap();
    let bad = dir.join("faulty.toml");
    let text = text.replace("speedup = 20\n", "speedup = 20\nfaults = [\"60:99:die\"]\n");
    assert!(text.contains("60:99:die"));
    std::fs::write(&bad, text).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args(["emulate", "--mission"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("faulty.toml:") && err.contains("fleet.faults") && err.contains("drone 99"),
        "{err}"
    );
}

#[test]
fn a_mission_emulator_boot_other_than_strict_or_quick_exits_2_naming_file_line_and_field() {
    let dir = std::env::temp_dir().join(format!("firewatch-boot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mission_configs/paper_fig3.toml"
    ))
    .unwrap();
    let bad = dir.join("slow_boot.toml");
    let text = text.replace("speedup = 20\n", "speedup = 20\nemulator_boot = \"slow\"\n");
    assert!(text.contains("emulator_boot"));
    let line = text
        .lines()
        .position(|l| l.starts_with("emulator_boot"))
        .unwrap()
        + 1;
    std::fs::write(&bad, text).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args(["emulate", "--mission"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("slow_boot.toml:{line}:"))
            && err.contains("emulator_boot")
            && err.contains("strict"),
        "{err}"
    );
    // `--boot` takes the same two values.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args(["emulate", "--boot", "slow"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("quick"));
}
