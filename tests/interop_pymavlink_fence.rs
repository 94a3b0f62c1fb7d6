//! pymavlink fences the emulated ArduCopter over TCP on loopback, as a
//! ground station does with the mission protocol for fences
//! (tests/py/pymavlink_fence.py): upload, download and compare, enable,
//! fly out in GUIDED, see FENCE_STATUS, the breach text and RTL; and the
//! emulated PX4 on its GCS link (tests/py/pymavlink_fence_px4.py): upload,
//! download, GF_ACTION Return, a reposition out of the fence.
//!
//! Then the fence a real `firewatch companion` process uploads: the
//! companion of follower 0 of tests/missions/onboard_pair.toml (instance 1,
//! system id 2) on an emulated ArduCopter or PX4 as SITL instance 1, and
//! pymavlink beside it on a second link (the ArduCopter's TCP port, which
//! serves every client; PX4's GCS link) waits for the fence, downloads it
//! (tests/py/pymavlink_fence_companion.py) and flies out of it. The follower
//! stays on the ground and never commands its vehicle: its leader
//! (instance 0) never starts, so no leader recruits it and it never gets a
//! sector. The test computes the fence the companion must have sent
//! (`firewatch::drone::fence::mission_fence` of the mission and the home
//! the vehicle reports) and asserts the same items, to the int32 of
//! MISSION_ITEM_INT (1e-7 degree), and the parameters the companion set.
//!
//! Needs the venv that tests/run installs; fails, never skips, without it.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use firewatch::drone::fence::mission_fence;
use firewatch::drone::Flight;
use firewatch::model::{Mission, Scenario};

#[test]
fn pymavlink_fences_the_arducopter_profile() {
    common::python();
    let port = common::free_port();
    let _emu = common::emulator("arducopter", port, 5.0);
    let out = common::run_script(
        "pymavlink_fence.py",
        &[port.to_string(), "5".into()],
        Duration::from_secs(240),
    );
    for step in [
        "uploaded 4 fence points, requested [0, 1, 2, 3]",
        "downloaded 4 fence points, the same",
        "fence enabled, FENCE_STATUS clear",
        "STATUSTEXT: Polygon fence breached",
        "FENCE_STATUS breach_status 1, boundary",
        "RTL after the breach",
        "breach cleared on the way home",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}

#[test]
fn pymavlink_fences_the_px4_profile() {
    common::python();
    // PX4's GCS link sends to port + 10 (its API link to port).
    let port = common::free_udp_port_block();
    let _emu = common::emulator("px4", port, 5.0);
    let out = common::run_script(
        "pymavlink_fence_px4.py",
        &[(port + 10).to_string(), "5".into()],
        Duration::from_secs(240),
    );
    for step in [
        "uploaded 4 fence points with ['MISSION_REQUEST_INT']",
        "downloaded 4 fence points, the same",
        "GF_ACTION 3 (Return)",
        "STATUSTEXT: Geofence breached",
        "Return mode after the breach",
        "OK",
    ] {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}

/// The mission whose follower 0 is the companion.
const MISSION: &str = "tests/missions/onboard_pair.toml";
/// The companion's instance in it: follower 0, system id 2.
const INSTANCE: usize = 1;
const SPEEDUP: f64 = 10.0;

fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// `firewatch emulate` with one `profile` vehicle as SITL instance
/// [`INSTANCE`] from `base`; returns once it listens.
fn emulate_instance(profile: &str, base: u16) -> common::Kill {
    let mut emu = common::Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .args(["emulate", "--profile", profile, "--bind", "127.0.0.1"])
            .args(["--instance", &INSTANCE.to_string()])
            .args(["--base-port", &base.to_string()])
            .args(["--speedup", &SPEEDUP.to_string()])
            .stdout(Stdio::piped())
            .spawn()
            .expect("start the emulator"),
    );
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(emu.0.stdout.take().unwrap()),
        &mut line,
    )
    .unwrap();
    let sysid = format!("system id {}", INSTANCE + 1);
    assert!(line.contains(&sysid), "emulator said: {line}");
    emu
}

/// A `firewatch companion` of instance [`INSTANCE`] on `autopilot`, its
/// swarm link to `swarm` (a socket nobody reads); its log goes to `log`.
fn companion(autopilot: &str, swarm: u16, log: &Path) -> common::Kill {
    let dir = log.parent().unwrap();
    std::fs::create_dir_all(dir).unwrap();
    let key = dir.join("fleet.key");
    std::fs::write(&key, "00".repeat(32)).unwrap();
    common::Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .args(["companion", "--autopilot", autopilot])
            .args(["--swarm", &format!("udpout:127.0.0.1:{swarm}")])
            .args(["--instance", &INSTANCE.to_string(), "--role", "follower"])
            .arg("--mission")
            .arg(manifest(MISSION))
            .arg("--key")
            .arg(&key)
            .args(["--speedup", &SPEEDUP.to_string()])
            .env("RUST_LOG", "info")
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(log).unwrap())
            .spawn()
            .expect("start the companion"),
    )
}

/// What the script printed: the home, the fence items as the vehicle
/// holds them (command, param1, lat e7, lon e7) and the parameters.
struct Downloaded {
    home: (i32, i32),
    items: Vec<(u16, u32, i32, i32)>,
    params: Vec<(String, f64)>,
}

fn parse(out: &str) -> Downloaded {
    let mut d = Downloaded {
        home: (0, 0),
        items: Vec::new(),
        params: Vec::new(),
    };
    for line in out.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let n = |i: usize| {
            f[i].parse::<f64>()
                .unwrap_or_else(|e| panic!("{line}: {e}"))
        };
        match f.first() {
            Some(&"home") => d.home = (n(1) as i32, n(2) as i32),
            Some(&"item") => {
                assert_eq!(n(1) as usize, d.items.len(), "{line}");
                d.items
                    .push((n(2) as u16, n(3) as u32, n(4) as i32, n(5) as i32));
            }
            Some(&"param") => d.params.push((f[1].to_owned(), n(2))),
            _ => {}
        }
    }
    d
}

/// The companion's fence on `profile`: the vehicle holds the items the
/// companion must have sent and the parameters it set (`params`, with the
/// fence's ceiling for `ceiling`), and a vehicle sent out of it does
/// `steps`.
fn check_companion_fence(profile: &str, ceiling: &str, params: &[(&str, f64)], steps: &[&str]) {
    common::python();
    let swarm = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let swarm_port = swarm.local_addr().unwrap().port();
    let (_emu, autopilot, gcs) = if profile == "px4" {
        // Instance 1 sends its API link to base + 1 from base + 41, its
        // GCS link to base + 10 from base + 4031.
        let base = loop {
            let p = common::free_udp_port_block();
            let free = [1u16, 41, 4031]
                .iter()
                .all(|o| std::net::UdpSocket::bind(("127.0.0.1", p + o)).is_ok());
            if free {
                break p;
            }
        };
        let emu = emulate_instance("px4", base);
        (emu, format!("udpin:127.0.0.1:{}", base + 1), base + 10)
    } else {
        // Instance 1 listens on base + 10, for every client.
        let port = common::free_port();
        let emu = emulate_instance(profile, port - 10);
        (emu, format!("tcpout:127.0.0.1:{port}"), port)
    };
    let log = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("fence-companion-{profile}"))
        .join("companion.log");
    let _companion = companion(&autopilot, swarm_port, &log);
    let out = common::run_script(
        "pymavlink_fence_companion.py",
        &[profile.into(), gcs.to_string(), SPEEDUP.to_string()],
        Duration::from_secs(240),
    );
    // Shown with --no-capture, or when an assertion below fails.
    eprintln!("{out}");
    let said = std::fs::read_to_string(&log).unwrap();
    assert!(
        said.contains("fence uploaded and enabled"),
        "the companion did not say it uploaded the fence:\n{said}\n{out}"
    );

    let got = parse(&out);
    let mission = Mission::load(&manifest(MISSION)).unwrap();
    let sc = Scenario::generate(&mission, mission.mission.seed);
    let home = sc
        .origin
        .to_local(got.home.0 as f64 / 1e7, got.home.1 as f64 / 1e7);
    let flight = Flight::from_mission(&mission);
    let spec = mission_fence(&sc.origin, sc.field_m, home, flight.leader_alt_m);
    let want: Vec<(u16, u32, i32, i32)> = spec
        .items((INSTANCE + 1) as u8)
        .iter()
        .map(|i| (i.command as u16, i.param1 as u32, i.x, i.y))
        .collect();
    assert_eq!(got.items, want, "the fence the vehicle holds:\n{out}");
    let mut want_params: Vec<(String, f64)> =
        params.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    want_params.push((ceiling.into(), spec.alt_max_m));
    for (name, value) in want_params {
        let is = got.params.iter().find(|(n, _)| *n == name);
        assert!(
            is.is_some_and(|(_, v)| (v - value).abs() < 1e-3),
            "{name} = {is:?}, expected {value}:\n{out}"
        );
    }
    for step in steps {
        assert!(out.contains(step), "missing step `{step}` in:\n{out}");
    }
}

#[test]
fn pymavlink_downloads_the_fence_the_companion_set_on_arducopter() {
    check_companion_fence(
        "arducopter",
        "FENCE_ALT_MAX",
        &[
            ("FENCE_ENABLE", 1.0),
            ("FENCE_TYPE", 5.0),
            ("FENCE_ACTION", 1.0),
        ],
        &[
            "STATUSTEXT: Polygon fence breached",
            "FENCE_STATUS breach_status 1, boundary",
            "RTL after the breach",
            "breach cleared on the way home",
            "OK",
        ],
    );
}

#[test]
fn pymavlink_downloads_the_fence_the_companion_set_on_px4() {
    check_companion_fence(
        "px4",
        "GF_MAX_VER_DIST",
        &[("GF_ACTION", 3.0)],
        &[
            "STATUSTEXT: Geofence breached",
            "Return mode after the breach",
            "OK",
        ],
    );
}
