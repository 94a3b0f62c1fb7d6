//! The SITL launchers users run, run here end to end: sitl/launch_ardupilot.sh
//! and sitl/launch_px4.sh with `--check` on tests/missions/gcs_small.toml,
//! against the stand-ins of tests/sitl_standins (a fake ArduPilot checkout
//! and PX4 build whose programs start `firewatch emulate` for their
//! instance). The vehicles' ports are SITL's fixed ones (TCP 5760 + 10 i,
//! UDP 14540 + i and 14550): .config/nextest.toml runs these tests one at a
//! time, in the group of the other whole-mission tests; the launchers' own
//! ports (swarm hub, its copy to the monitor) are free ones.

use crate::common;

use std::net::{TcpListener, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const MISSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/missions/gcs_small.toml");
/// Fast enough for a short run, slow enough that a loaded debug build keeps
/// 3 simulated seconds of heartbeat (300 ms of wall time).
const SPEEDUP: &str = "10";

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh directory of this test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("firewatch-sitl-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The stand-in trees (tests/sitl_standins/make_trees.sh) in `dir`.
fn trees(dir: &Path) -> PathBuf {
    let t = dir.join("trees");
    let o = Command::new(repo().join("tests/sitl_standins/make_trees.sh"))
        .arg(&t)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    t
}

/// A UDP port free on loopback right now.
fn free_udp() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The environment a user gives the launchers: the test build's firewatch,
/// the venv's Python, and that Python first on PATH (the stand-ins run
/// `python3` and sim_vehicle.py's needs pymavlink).
fn with_env(cmd: &mut Command) -> &mut Command {
    let py = common::python();
    let bin = Path::new(&py).parent().unwrap().to_path_buf();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    cmd.env("FIREWATCH", env!("CARGO_BIN_EXE_firewatch"))
        .env("PYTHON", &py)
        .env("PATH", path)
}

/// Run `script` (in sitl/) with `args`; SIGTERM (the launcher then stops
/// all it started) and a failed test when it overruns `limit`.
fn launch(script: &str, args: &[&str], limit: Duration) -> (Output, String) {
    let mut cmd = Command::new(repo().join("sitl").join(script));
    with_env(&mut cmd)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let child = cmd.spawn().unwrap();
    let pid = child.id();
    let start = Instant::now();
    let watchdog = std::thread::spawn(move || {
        while start.elapsed() < limit {
            std::thread::sleep(Duration::from_millis(500));
            if Command::new("kill")
                .args(["-0", &pid.to_string()])
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| !s.success())
            {
                return false;
            }
        }
        let _ = Command::new("kill").arg(pid.to_string()).status();
        true
    });
    let out = child.wait_with_output().unwrap();
    let overran = start.elapsed() >= limit;
    let _ = watchdog.join();
    let text = format!(
        "{}\n--- stderr\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!overran, "{script} overran {limit:?}:\n{text}");
    (out, text)
}

/// Every fixed SITL port of the 10 drones is free again: the launcher
/// stopped every vehicle it started.
fn sitl_ports_free(tcp: bool) {
    for i in 0..10u16 {
        if tcp {
            for p in [5760 + 10 * i, 5762 + 10 * i] {
                assert!(
                    TcpListener::bind(("127.0.0.1", p)).is_ok(),
                    "TCP {p} still held"
                );
            }
        } else {
            for p in [14580 + i, 18570 + i] {
                assert!(
                    UdpSocket::bind(("127.0.0.1", p)).is_ok(),
                    "UDP {p} still held"
                );
            }
        }
    }
}

/// What `--check` printed when it passed: both places of both coalitions
/// held by their followers, and a full lap by each of the two leaders.
fn assert_check_ok(text: &str) {
    assert!(text.contains("\ncheck OK"), "{text}");
    assert!(
        text.contains(
            "coverage: 4 of 4 places (coalition/sector) held at once by orbiting followers"
        ),
        "{text}"
    );
    for (sysid, k) in [(1, 0), (2, 1)] {
        assert!(
            text.contains(&format!(
                "leader {sysid} (coalition {k}): a full lap clockwise round its centre"
            )),
            "{text}"
        );
    }
}

fn ardupilot(name: &str, extra: &[&str], limit: Duration) -> (Output, String, PathBuf) {
    let dir = scratch(name);
    let t = trees(&dir);
    let work = dir.join("work");
    let (swarm, gcs) = (free_udp().to_string(), free_udp().to_string());
    let ap = t.join("ardupilot");
    let mut args = vec![
        ap.to_str().unwrap(),
        MISSION,
        "--speedup",
        SPEEDUP,
        "--check",
        "--work",
        work.to_str().unwrap(),
        "--swarm-port",
        &swarm,
        "--gcs-port",
        &gcs,
    ];
    args.extend_from_slice(extra);
    let (out, text) = launch("launch_ardupilot.sh", &args, limit);
    (out, text, work)
}

#[test]
fn ardupilot_launcher_check_passes_with_one_sitl_binary_per_drone() {
    let (out, text, work) = ardupilot("ap", &["--timeout", "240"], Duration::from_secs(300));
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert_check_ok(&text);
    assert!(
        text.contains("SITL (one SITL binary each): 2 x ArduPlane"),
        "{text}"
    );
    // Each binary got its instance, system id, home with heading, model and
    // defaults file, in a directory of its own.
    let log = std::fs::read_to_string(work.join("logs/sitl-3.log")).unwrap();
    assert!(
        log.starts_with("arducopter: instance 2, home 35.1088563,-111.7469987,2100.0 heading 0.0"),
        "{log}"
    );
    assert!(log.contains("default_params/copter.parm"), "{log}");
    assert!(
        log.contains("--instance 2") && log.contains("system id 3"),
        "{log}"
    );
    let plane = std::fs::read_to_string(work.join("logs/sitl-1.log")).unwrap();
    assert!(
        plane.contains("(system id 1, arduplane): tcp:127.0.0.1:5760"),
        "{plane}"
    );
    assert!(work.join("ardupilot/instance_9").is_dir());
    sitl_ports_free(true);
}

#[test]
fn ardupilot_launcher_check_passes_with_sim_vehicle() {
    let (out, text, work) = ardupilot(
        "simvehicle",
        &["--sim-vehicle", "--timeout", "240"],
        Duration::from_secs(300),
    );
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert_check_ok(&text);
    let log = std::fs::read_to_string(work.join("logs/sitl-followers.log")).unwrap();
    assert!(
        log.contains("\"--model\" \"+\"")
            && log.contains("\"-I9\"")
            && log.contains("\"--sysid\" \"10\""),
        "{log}"
    );
    sitl_ports_free(true);
}

#[test]
fn px4_launcher_check_passes_with_one_px4_per_drone() {
    let dir = scratch("px4");
    let t = trees(&dir);
    let work = dir.join("work");
    let (swarm, gcs) = (free_udp().to_string(), free_udp().to_string());
    let px4 = t.join("px4");
    let (out, text) = launch(
        "launch_px4.sh",
        &[
            px4.to_str().unwrap(),
            MISSION,
            "--speedup",
            SPEEDUP,
            "--check",
            "--timeout",
            "300",
            "--work",
            work.to_str().unwrap(),
            "--swarm-port",
            &swarm,
            "--gcs-port",
            &gcs,
        ],
        Duration::from_secs(360),
    );
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert_check_ok(&text);
    let log = std::fs::read_to_string(work.join("logs/px4-4.log")).unwrap();
    assert!(
        log.contains("px4: instance 3, model sihsim_quadx, home 35.1"),
        "{log}"
    );
    assert!(
        log.contains("API 127.0.0.1:14583 -> 127.0.0.1:14543"),
        "{log}"
    );
    assert!(
        log.contains("GCS 127.0.0.1:18573 -> 127.0.0.1:14550"),
        "{log}"
    );
    assert!(work.join("px4/instance_3/etc").is_symlink());
    sitl_ports_free(false);
}

#[test]
fn a_check_that_runs_out_of_time_fails_saying_what_was_missing() {
    // No time at all: the check gives up before it hears a single report,
    // however far the fleet got while the launcher started it, so the
    // verdict and every line of it are the same on any machine.
    let (out, text, _) = ardupilot("timeout", &["--timeout", "0"], Duration::from_secs(180));
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("\ncheck FAILED after 0 s of wall time"),
        "{text}"
    );
    assert!(
        text.contains(
            "coverage: at most 0 of 4 places held at once; never with them: \
             coalition 0 sector 0, coalition 0 sector 1, coalition 1 sector 0, coalition 1 sector 1"
        ),
        "{text}"
    );
    for k in 0..2 {
        assert!(
            text.contains(&format!(
                "leader of coalition {k}: no leader heard, at most 0 of 360 deg round its centre"
            )),
            "{text}"
        );
    }
    sitl_ports_free(true);
}

/// Run a stand-in of the trees with `args` (and `env`); its exit code and
/// everything it printed.
fn standin(t: &Path, prog: &str, args: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String) {
    let mut cmd = Command::new(t.join(prog));
    with_env(&mut cmd).args(args).envs(env.iter().copied());
    let o = cmd.output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code(), text)
}

/// Arguments, environment, and what px4 must say refusing them.
type Px4Case<'a> = (Vec<&'a str>, &'a [(&'a str, &'a str)], &'a str);

#[test]
fn the_stand_ins_refuse_what_the_real_programs_refuse() {
    let dir = scratch("refuse");
    let t = trees(&dir);
    let copter = "ardupilot/build/sitl/bin/arducopter";
    let home = ["--home", "35.1,-111.75,2100,0"];
    let cases: &[(&str, Vec<&str>, &str)] = &[
        (copter, vec!["-I", "0"], "You must specify a vehicle model"),
        (
            copter,
            vec!["--model", "+", "--no-such-option"],
            "unrecognized arguments",
        ),
        (
            copter,
            vec!["--model", "+", "--home", "35.1,-111.75,2100"],
            "Should be LAT,LON,ALT,HDG",
        ),
        (
            copter,
            vec!["--model", "+", "-I", "0", "--sysid", "0"],
            "greater than 0 and less than 256",
        ),
        (
            copter,
            [&["--model", "+", "-I", "2", "--sysid", "2"][..], &home[..]].concat(),
            "system id 3",
        ),
        (
            copter,
            vec!["--model", "plane"],
            "emulates models +, quad, copter, x",
        ),
        (
            copter,
            vec!["--model", "+", "--defaults", "/nonexistent.parm"],
            "no file /nonexistent.parm",
        ),
        (
            "ardupilot/Tools/autotest/sim_vehicle.py",
            vec![
                "-v",
                "ArduCopter",
                "-N",
                "--no-mavproxy",
                "--speedup",
                "2.5",
            ],
            "invalid int value",
        ),
        (
            "ardupilot/Tools/autotest/sim_vehicle.py",
            vec![
                "-v",
                "ArduCopter",
                "-N",
                "--no-mavproxy",
                "--sysid",
                "3",
                "--auto-sysid",
            ],
            "Cannot use auto-sysid together with sysid",
        ),
    ];
    for (prog, args, says) in cases {
        let (code, text) = standin(&t, prog, args, &[]);
        assert!(
            code.is_some_and(|c| c != 0),
            "{prog} {args:?} passed:\n{text}"
        );
        assert!(
            text.contains(says),
            "{prog} {args:?}: expected {says:?} in\n{text}"
        );
    }
    let px4 = "px4/build/px4_sitl_default/bin/px4";
    let etc = t.join("px4/build/px4_sitl_default/etc");
    let etc = etc.to_str().unwrap();
    let work = dir.join("px4-instance");
    std::fs::create_dir_all(&work).unwrap();
    let w = work.to_str().unwrap();
    let px4_cases: &[Px4Case] = &[
        (
            vec!["-i", "0", "-d", "-w", w, etc],
            &[("PX4_SIM_MODEL", "sihsim_nonesuch")],
            "Unknown model sihsim_nonesuch",
        ),
        (vec!["-i", "0", "-d", "-w", w, etc], &[], "Unknown model"),
        (
            vec!["-i", "0", "-x", etc],
            &[("PX4_SIM_MODEL", "sihsim_quadx")],
            "unrecognized flag",
        ),
        (
            vec!["-i", "0", "-w", w, etc],
            &[("PX4_SIM_MODEL", "sihsim_quadx")],
            "pass -d",
        ),
        (
            vec!["-i", "0", "-d", "-w", w, etc],
            &[("PX4_SIM_MODEL", "sihsim_quadx"), ("PX4_HOME_LAT", "north")],
            "PX4_HOME_LAT='north' is not a number",
        ),
    ];
    for (args, env, says) in px4_cases {
        let (code, text) = standin(&t, px4, args, env);
        assert!(
            code.is_some_and(|c| c != 0),
            "px4 {args:?} {env:?} passed:\n{text}"
        );
        assert!(
            text.contains(says),
            "px4 {args:?}: expected {says:?} in\n{text}"
        );
    }
}

#[test]
fn a_stand_in_sitl_exits_when_the_process_that_started_it_does() {
    // Instance 30: TCP 6060 and 6062, far from the other tests' vehicles.
    let dir = scratch("orphan");
    let t = trees(&dir);
    let copter = t.join("ardupilot/build/sitl/bin/arducopter");
    // bash starts it, waits until its SERIAL0 listens (at most 30 s), exits.
    let mut cmd = Command::new("bash");
    cmd.arg("-c")
        .arg(concat!(
            r#""$0" --model + -I 30 --sysid 31 --home 35.1,-111.75,2100,0 >/dev/null 2>&1 &"#,
            r#" for _ in $(seq 150); do ss -Hltn "( sport = :6060 )" | grep -q . && exit 0; sleep 0.2; done;"#,
            " exit 1"
        ))
        .arg(&copter);
    let o = with_env(&mut cmd).output().unwrap();
    assert!(o.status.success(), "instance 30 never listened on TCP 6060");
    // Its parent (bash) is gone: within a few seconds so are the stand-in
    // and its emulator, and the ports are free.
    let start = Instant::now();
    while TcpListener::bind("127.0.0.1:6060").is_err()
        || TcpListener::bind("127.0.0.1:6062").is_err()
    {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "instance 30 still serves 10 s after its parent exited"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn the_companion_checks_the_role_its_instance_has_in_the_mission() {
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args([
            "companion",
            "--autopilot",
            "tcpout:127.0.0.1:1",
            "--swarm",
            "udpout:127.0.0.1:1",
        ])
        .args([
            "--instance",
            "2",
            "--role",
            "leader",
            "--mission",
            MISSION,
            "--key",
            "/nonexistent",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("instance 2 is a follower"), "{err}");
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args([
            "companion",
            "--autopilot",
            "tcpout:127.0.0.1:1",
            "--swarm",
            "udpout:127.0.0.1:1",
        ])
        .args([
            "--instance",
            "10",
            "--mission",
            MISSION,
            "--key",
            "/nonexistent",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--instance 10: the mission has 10 drones"),
        "{err}"
    );
}

#[test]
fn the_check_counts_laps_and_places_as_it_says() {
    // Made-up reports: a lap either way, 350 deg and a broken loiter are
    // no lap, a follower too far, not orbiting or stale holds nothing.
    let out = common::run_script("mission_check_cases.py", &[], Duration::from_secs(60));
    assert_eq!(out.trim(), "OK", "{out}");
}

#[test]
fn a_bad_mission_or_argument_stops_a_launcher_with_exit_2_saying_why() {
    let dir = scratch("bad");
    let t = trees(&dir);
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[mission]\nname = \"x\"\nseed = \"a\"\n").unwrap();
    let work = dir.join("work");
    let px4 = t.join("px4");
    let ap = t.join("ardupilot");
    let runs: [(&str, Vec<&str>, &str); 3] = [
        (
            "launch_px4.sh",
            vec![
                px4.to_str().unwrap(),
                bad.to_str().unwrap(),
                "--work",
                work.to_str().unwrap(),
            ],
            "bad.toml:3:8: field `mission.seed`",
        ),
        (
            "launch_ardupilot.sh",
            vec![ap.to_str().unwrap(), MISSION, "--speedup", "fast"],
            "--speedup must be a number > 0, got fast",
        ),
        (
            "launch_ardupilot.sh",
            vec![
                ap.to_str().unwrap(),
                MISSION,
                "--sim-vehicle",
                "--speedup",
                "2.5",
            ],
            "whole number >= 1 for sim_vehicle.py, got 2.5",
        ),
    ];
    for (script, args, says) in runs {
        let (out, text) = launch(script, &args, Duration::from_secs(60));
        assert_eq!(out.status.code(), Some(2), "{script} {args:?}:\n{text}");
        assert!(
            text.contains(says),
            "{script}: expected {says:?} in\n{text}"
        );
    }
}

/// The real trees' paths of tests/sitl_standins/layout.txt: (tree, path).
fn real_layout() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(repo().join("tests/sitl_standins/layout.txt")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f.len(), 3, "layout.txt: {l:?} is not TREE PATH STAND-IN");
            (f[0].to_owned(), f[1].to_owned())
        })
        .collect()
}

/// Every file (or link) under `dir`, relative to it.
fn files_under(dir: &Path, rel: &Path, out: &mut Vec<String>) {
    for e in std::fs::read_dir(dir.join(rel)).unwrap() {
        let e = e.unwrap();
        let p = rel.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            files_under(dir, &p, out);
        } else {
            out.push(p.to_str().unwrap().to_owned());
        }
    }
}

/// `NAME=VALUE` assignments of tree paths in a launcher: the lines it
/// declares the real tree's paths with.
fn tree_paths(script: &str) -> std::collections::BTreeMap<String, String> {
    let text = std::fs::read_to_string(repo().join("sitl").join(script)).unwrap();
    text.lines()
        .filter_map(|l| l.split_once('='))
        .filter(|(k, v)| {
            k.chars()
                .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
                && ["_BIN", "_PY", "_DEFAULTS", "_BUILD", "_ROOTFS"]
                    .iter()
                    .any(|s| k.ends_with(s))
                && !v.starts_with('"')
        })
        .map(|(k, v)| (k.to_owned(), v.to_owned()))
        .collect()
}

#[test]
fn the_stand_in_trees_hold_the_real_layout_and_the_launchers_name_nothing_else() {
    let layout = real_layout();
    // The stand-in trees hold exactly the listed paths: nothing the real
    // trees lack can make a launcher pass here.
    let t = trees(&scratch("layout"));
    let mut made = Vec::new();
    files_under(&t, Path::new(""), &mut made);
    made.sort();
    let mut listed: Vec<String> = layout.iter().map(|(t, p)| format!("{t}/{p}")).collect();
    listed.sort();
    assert_eq!(made, listed);
    // ArduPilot's defaults files as sim_vehicle.py's vehicleinfo.py names
    // them (there is no default_params/plane.parm).
    let has = |tree: &str, path: &str| layout.iter().any(|(t, p)| t == tree && p == path);
    assert!(has("ardupilot", "Tools/autotest/models/plane.parm"));
    assert!(has(
        "ardupilot",
        "Tools/autotest/default_params/copter.parm"
    ));
    assert!(!has(
        "ardupilot",
        "Tools/autotest/default_params/plane.parm"
    ));
    // Every tree path a launcher declares is in the real layout, and the
    // launchers reach into the trees only through those declarations.
    let ap = tree_paths("launch_ardupilot.sh");
    assert_eq!(
        ap.keys().collect::<Vec<_>>(),
        [
            "COPTER_BIN",
            "COPTER_DEFAULTS",
            "PLANE_BIN",
            "PLANE_DEFAULTS",
            "SIM_VEHICLE_PY"
        ]
    );
    for (name, path) in &ap {
        assert!(
            has("ardupilot", path),
            "launch_ardupilot.sh {name}={path} is not in the real tree"
        );
    }
    let px4 = tree_paths("launch_px4.sh");
    let build = px4["PX4_BUILD"].replace("$TARGET", "px4_sitl_default");
    let bin = format!("{build}/{}", px4["PX4_BIN"]);
    assert!(
        has("px4", &bin),
        "launch_px4.sh's {bin} is not in the real build"
    );
    let rootfs = format!("{build}/{}/", px4["PX4_ROOTFS"]);
    for needed in [
        "init.d-posix/rcS",
        "init.d-posix/airframes/10040_sihsim_quadx",
    ] {
        assert!(has("px4", &format!("{rootfs}{needed}")), "{rootfs}{needed}");
    }
    for (script, root) in [
        ("launch_ardupilot.sh", "$ARDUPILOT/"),
        ("launch_px4.sh", "$PX4/"),
    ] {
        let text = std::fs::read_to_string(repo().join("sitl").join(script)).unwrap();
        for (at, _) in text.match_indices(root) {
            let next = text[at + root.len()..].chars().next();
            assert_eq!(
                next,
                Some('$'),
                "{script} names a path under {root} directly: {}",
                text[at..].lines().next().unwrap()
            );
        }
    }
}
