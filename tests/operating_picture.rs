//! The operating picture of the paper's Fig. 3 mission, seen as a TAK
//! client and a browser see it, in one run: `firewatch run --cot
//! udp:127.0.0.1:P --cot udp:127.0.0.1:Q?proto=1 --serve 127.0.0.1:R`
//! with one member killed after full coverage (instance 12 at 400 s).
//!
//! - tests/py/cot_listen.py decodes both feeds with takproto: 27 drones,
//!   the leaders as unmanned fixed-wing and the observers as unmanned
//!   rotary-wing air tracks, callsigns that name the report's coalitions
//!   and sectors, every drone event within 5 m of a position its vehicle's
//!   tlog recorded, the perimeter and 3 zones, and the sector whose member
//!   was killed turning red and green again;
//! - tests/py/page_check.py opens the page in Debian's headless Chromium
//!   (selenium and chromedriver): 27 drones and 9 sectors drawn, the page
//!   following the fleet, the gap alert once the member is killed; the
//!   screenshot goes under the test's output (`page.png`).
//!
//! Needs the venv and the Chromium that tests/run installs; fails, never
//! skips, without them. The wall-time limits only stop a hung run.

use crate::common;

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::Kill;
use serde_json::Value;

fn script(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/py")
        .join(name)
}

fn read_all(r: &mut Option<impl Read>) -> String {
    let mut s = String::new();
    if let Some(r) = r.as_mut() {
        let _ = r.read_to_string(&mut s);
    }
    s
}

#[test]
fn fig3_in_tak_and_in_a_browser_shows_every_drone_and_the_gap_a_killed_member_leaves() {
    let py = common::python();
    let dir = common::scratch("operating-picture");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mission_configs/paper_fig3.toml"
    ))
    .unwrap()
    .replace(
        "speedup = 20\n",
        "speedup = 20\nfaults = [\"400:12:die\"]\n",
    );
    assert!(text.contains("400:12:die"));
    let mission = dir.join("mission.toml");
    std::fs::write(&mission, text).unwrap();
    let out = dir.join("out");
    let (xml, proto, page) = (
        common::free_udp_port(),
        common::free_udp_port(),
        common::free_port(),
    );

    // The TAK client first: it prints "ready" once it listens.
    let mut listener = Kill(
        Command::new(&py)
            .arg(script("cot_listen.py"))
            .args(["--xml", &xml.to_string(), "--proto", &proto.to_string()])
            .arg("--tlogs")
            .arg(out.join("tlog"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start tests/py/cot_listen.py"),
    );
    let mut listener_out = BufReader::new(listener.0.stdout.take().unwrap());
    let mut line = String::new();
    listener_out.read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "ready", "{}", read_all(&mut listener.0.stderr));

    let shot = out.join("page.png");
    let mut browser = Kill(
        Command::new(&py)
            .arg(script("page_check.py"))
            .arg(format!("http://127.0.0.1:{page}/"))
            .args(["--drones", "27", "--sectors", "9", "--timeout", "200"])
            .arg("--screenshot")
            .arg(&shot)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start tests/py/page_check.py"),
    );

    let run = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("run")
        .arg(&mission)
        .arg("--out")
        .arg(&out)
        .args(["--wall-limit", "240"])
        .arg("--cot")
        .arg(format!("udp:127.0.0.1:{xml}"))
        .arg("--cot")
        .arg(format!("udp:127.0.0.1:{proto}?proto=1"))
        .arg("--serve")
        .arg(format!("127.0.0.1:{page}"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    println!("{stdout}");
    assert_eq!(
        run.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        stdout.contains(&format!("operating picture: http://127.0.0.1:{page}/")),
        "{stdout}"
    );
    assert!(
        stdout.contains("cot: ") && stdout.contains(" 0 dropped"),
        "{stdout}"
    );

    // The browser saw the gap while the run flew.
    let start = Instant::now();
    let status = loop {
        if let Some(s) = browser.0.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "page_check.py hung"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    let page_out = read_all(&mut browser.0.stdout);
    assert!(
        status.success(),
        "page_check.py: {page_out}\n{}",
        read_all(&mut browser.0.stderr)
    );
    println!("page: {page_out}");
    let seen: Value = serde_json::from_str(page_out.trim()).unwrap();
    assert_eq!(seen["drones"], 27, "{seen}");
    assert_eq!(seen["sectors"], 9, "{seen}");
    assert!(seen["updates_in_3_s"].as_u64().unwrap() >= 1, "{seen}");
    let gap = seen["gap_alert"].as_str().unwrap().to_owned();
    assert!(
        gap.starts_with("sector ") && gap.ends_with(" has no observer"),
        "{gap}"
    );
    assert!(seen["uncovered"].as_u64().unwrap() >= 1, "{seen}");
    assert!(
        std::fs::metadata(&shot).unwrap().len() > 10_000,
        "screenshot"
    );

    // The TAK client's view, once the run is over and its tlogs written.
    drop(listener.0.stdin.take());
    let start = Instant::now();
    while listener.0.try_wait().unwrap().is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "cot_listen.py hung"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let mut heard = String::new();
    listener_out.read_to_string(&mut heard).unwrap();
    let heard: Value = serde_json::from_str(&heard).unwrap_or_else(|e| {
        panic!(
            "cot_listen.py ({e}): {heard}\n{}",
            read_all(&mut listener.0.stderr)
        )
    });
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let gap_sector = gap
        .trim_start_matches("sector ")
        .trim_end_matches(" has no observer")
        .to_owned();
    for feed in ["xml", "proto"] {
        check_feed(feed, &heard[feed], &report, &gap_sector);
    }
    assert_eq!(
        heard["undecoded"],
        serde_json::json!({"xml": 0, "proto": 0})
    );
    let errors = heard["tlog_error_m"].as_object().unwrap();
    assert_eq!(errors.len(), 27, "{errors:?}");
    for (uid, e) in errors {
        let e = e
            .as_f64()
            .unwrap_or_else(|| panic!("{uid}: no tlog positions"));
        assert!(e <= 5.0, "{uid}: {e} m from its tlog");
    }
    let _ = std::io::stdout().flush();
}

/// One decoded feed against the report.
fn check_feed(name: &str, feed: &Value, report: &Value, gap_sector: &str) {
    let feed = feed.as_object().unwrap();
    let of = |prefix: &str| -> Vec<(&String, &Value)> {
        feed.iter().filter(|(k, _)| k.starts_with(prefix)).collect()
    };
    let drones = of("firewatch.uav.");
    assert_eq!(drones.len(), 27, "{name}: {:?}", feed.keys());
    let letter = |k: u64| char::from(b'A' + k as u8);
    for (uid, d) in &drones {
        let id: u64 = uid.trim_start_matches("firewatch.uav.").parse().unwrap();
        let want = if id <= 3 {
            "a-f-A-M-F-Q"
        } else {
            "a-f-A-M-H-Q"
        };
        assert_eq!(d["type"], want, "{name}: {uid}");
        assert_eq!(d["last"]["stale_after_s"], 5.0, "{name}: {uid}");
        if id <= 3 {
            assert_eq!(
                d["callsigns"].as_array().unwrap().last().unwrap(),
                &Value::from(format!("LEAD-{} ({id})", letter(id - 1))),
                "{name}: {uid}"
            );
        }
    }
    // Every place's holder at the end is called by its coalition and
    // sector (follower j is system 3 + j + 1).
    for a in report["flown"].as_array().unwrap() {
        let (k, s, j) = (
            a["coalition"].as_u64().unwrap(),
            a["sector"].as_u64().unwrap(),
            a["drone"].as_u64().unwrap(),
        );
        let id = j + 4;
        let d = &feed[&format!("firewatch.uav.{id}")];
        assert_eq!(
            d["callsigns"].as_array().unwrap().last().unwrap(),
            &Value::from(format!("OBS-{}{} ({id})", letter(k), s + 1)),
            "{name}: {d}"
        );
    }
    let perimeter = of("firewatch.perimeter.");
    assert_eq!(perimeter.len(), 1, "{name}");
    assert_eq!(perimeter[0].1["type"], "u-d-f");
    // Fig. 3's fire has 16 vertices: 17 links, the first repeated.
    assert_eq!(perimeter[0].1["links"], 17, "{name}");
    let zones = of("firewatch.zone.");
    assert_eq!(zones.len(), 3, "{name}");
    assert!(zones.iter().all(|(_, z)| z["type"] == "u-d-c-c"));
    let sectors = of("firewatch.sector.");
    assert_eq!(sectors.len(), 9, "{name}");
    for (uid, s) in &sectors {
        assert_eq!(s["type"], "b-m-p-s-m");
        let covered: Vec<bool> = s["covered"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_bool().unwrap())
            .collect();
        let callsign = s["callsigns"].as_array().unwrap().last().unwrap();
        if callsign == &Value::from(format!("Sector {gap_sector}")) {
            // Red, green, red when its member was killed, green again
            // with the replacement.
            assert_eq!(covered, [false, true, false, true], "{name}: {uid}");
        } else {
            assert_eq!(covered.last(), Some(&true), "{name}: {uid}");
        }
    }
}

/// A MAVLink 2 frame of `msg` from `sysid`, component `compid`.
fn frame<M: mavlink::Message>(sysid: u8, compid: u8, msg: &M) -> Vec<u8> {
    let mut b = Vec::new();
    let h = mavlink::MavHeader {
        system_id: sysid.into(),
        component_id: compid,
        sequence: 0,
    };
    mavlink::write_v2_msg(&mut b, h, msg).unwrap();
    b
}

#[test]
fn firewatch_cot_turns_a_ground_station_stream_into_cot_and_refuses_bad_endpoints() {
    use firewatch::link::dialect::{FwPhase, FwRole, SwarmMessage, FW_STATUS_DATA};
    use mavlink::dialects::ardupilotmega as apm;

    // Bad input: exit 2, naming the flag and the forms.
    for args in [
        vec![
            "--gcs",
            "udpin:127.0.0.1:0",
            "--cot",
            "udpout:127.0.0.1:6969",
        ],
        vec![
            "--gcs",
            "udpin:127.0.0.1:0",
            "--cot",
            "udp:127.0.0.1:6969?tls=1",
        ],
        vec![
            "--gcs",
            "udpout:127.0.0.1:14550",
            "--cot",
            "udp:127.0.0.1:6969",
        ],
        vec!["--gcs", "udpin:127.0.0.1:0"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .arg("cot")
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("--cot") || err.contains("--gcs"),
            "{args:?}: {err}"
        );
    }

    // `run` checks its endpoints before anything starts.
    let out = common::scratch("operating-picture-bad").join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("run")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/mission_configs/paper_fig3.toml"
        ))
        .arg("--out")
        .arg(&out)
        .args(["--cot", "udp:127.0.0.1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--cot udp:127.0.0.1: no port") && err.contains("tcp:HOST:PORT"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");

    // A TAK client on loopback, and the command between it and a stream.
    let tak = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    tak.set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let gcs = common::free_udp_port();
    let mut cot = Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .arg("cot")
            .args(["--gcs", &format!("udpin:127.0.0.1:{gcs}")])
            .args([
                "--cot",
                &format!("udp:{}?proto=1", tak.local_addr().unwrap()),
            ])
            .args(["--duration", "60"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let stream = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut datagram = frame(
        7,
        1,
        &apm::MavMessage::HEARTBEAT(apm::HEARTBEAT_DATA {
            mavtype: apm::MavType::MAV_TYPE_HEXAROTOR,
            ..Default::default()
        }),
    );
    datagram.extend(frame(
        7,
        1,
        &apm::MavMessage::GLOBAL_POSITION_INT(apm::GLOBAL_POSITION_INT_DATA {
            lat: 351_100_000,
            lon: -1_117_400_000,
            alt: 2_160_000,
            relative_alt: 60_000,
            ..Default::default()
        }),
    ));
    datagram.extend(frame(
        7,
        191,
        &SwarmMessage::FW_STATUS(FW_STATUS_DATA {
            role: FwRole::FW_ROLE_FOLLOWER,
            phase: FwPhase::FW_PHASE_ORBITING,
            coalition: 1,
            sector: 2,
            sector_lat: 351_100_000,
            sector_lon: -1_117_400_000,
            ..Default::default()
        }),
    ));
    // Until the drone's event and its sector's come back (the command may
    // not listen yet when the first datagrams go out).
    let start = Instant::now();
    let (mut drone, mut sector) = (None, None);
    let mut buf = [0u8; 65_536];
    while drone.is_none() || sector.is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no CoT from firewatch cot: {}",
            {
                let _ = cot.0.kill();
                read_all(&mut cot.0.stderr)
            }
        );
        stream.send_to(&datagram, ("127.0.0.1", gcs)).unwrap();
        let Ok(n) = tak.recv(&mut buf) else {
            continue;
        };
        let got = buf[..n].to_vec();
        assert_eq!(
            &got[..3],
            &[0xbf, 0x01, 0xbf],
            "a TAK Protocol v1 mesh datagram"
        );
        let text = String::from_utf8_lossy(&got).into_owned();
        if text.contains("firewatch.uav.7") {
            drone = Some(text);
        } else if text.contains("firewatch.sector.1.2") {
            sector = Some(text);
        }
    }
    let drone = drone.unwrap();
    assert!(drone.contains("a-f-A-M-H-Q"), "{drone}");
    assert!(drone.contains("OBS-B3 (7)"), "{drone}");
    let sector = sector.unwrap();
    assert!(
        sector.contains("b-m-p-s-m") && sector.contains("observed by 7"),
        "{sector}"
    );
}

#[test]
fn firewatch_cot_hears_the_swarm_through_a_hub_and_places_a_drone_its_companion_reports() {
    use firewatch::link::dialect::{FwPhase, FwRole, SwarmMessage, FW_STATUS_DATA};

    let py = common::python();
    // sitl/swarm_hub.py passes every datagram to every peer it heard.
    let hub_port = common::free_udp_port();
    let mut hub = Kill(
        Command::new(&py)
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("sitl/swarm_hub.py"))
            .args(["--listen", &format!("127.0.0.1:{hub_port}")])
            .stderr(Stdio::piped())
            .spawn()
            .expect("start sitl/swarm_hub.py"),
    );
    let mut line = String::new();
    BufReader::new(hub.0.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(line.starts_with("swarm hub on"), "{line}");

    let tak = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    tak.set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let mut cot = Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .arg("cot")
            .args([
                "--gcs",
                &format!("udpin:127.0.0.1:{}", common::free_udp_port()),
            ])
            .args(["--swarm", &format!("udpout:127.0.0.1:{hub_port}")])
            .args(["--cot", &format!("udp:{}", tak.local_addr().unwrap())])
            .args(["--duration", "60"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    // A companion on the hub whose vehicle nobody mirrors: the picture
    // places it where its FW_STATUS says it is.
    let companion = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let start = Instant::now();
    let mut buf = [0u8; 65_536];
    let mut n_status = 0u32;
    // System 12's companion, a leader loitering over coalition 0, a little
    // further north in each status: a new position each time.
    let leader_status = |n: u32| {
        frame(
            12,
            191,
            &SwarmMessage::FW_STATUS(FW_STATUS_DATA {
                role: FwRole::FW_ROLE_LEADER,
                phase: FwPhase::FW_PHASE_LOITERING,
                coalition: 0,
                sector: 255,
                lat: 351_000_000 + n as i32,
                lon: -1_117_000_000,
                relative_alt: 120_000,
                ..Default::default()
            }),
        )
    };
    let event = loop {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no CoT through the hub: {}",
            {
                let _ = cot.0.kill();
                read_all(&mut cot.0.stderr)
            }
        );
        n_status += 1;
        let status = leader_status(n_status);
        companion.send_to(&status, ("127.0.0.1", hub_port)).unwrap();
        let Ok(n) = tak.recv(&mut buf) else {
            continue;
        };
        let text = String::from_utf8_lossy(&buf[..n]).into_owned();
        if text.contains("firewatch.uav.12") {
            break text;
        }
    };
    assert!(event.starts_with("<?xml"), "{event}");
    assert!(event.contains("LEAD-A (12)"), "{event}");
    assert!(event.contains("lat=\"35.10000"), "{event}");
    // Its companion goes on reporting: so do its events.
    let mut more = 0;
    let until = Instant::now() + Duration::from_secs(20);
    while more < 2 && Instant::now() < until {
        n_status += 1;
        let status = leader_status(n_status);
        companion.send_to(&status, ("127.0.0.1", hub_port)).unwrap();
        if let Ok(n) = tak.recv(&mut buf) {
            if String::from_utf8_lossy(&buf[..n]).contains("firewatch.uav.12") {
                more += 1;
            }
        }
    }
    assert_eq!(more, 2, "one event, then no more");
}
