//! A pymavlink ground station on `firewatch run --gcs udpout:127.0.0.1:P`
//! sees the mission flown: sitl/monitor.py listens on P while the run flies
//! tests/missions/gcs_small.toml (2 coalitions x 2 sectors, 8 followers) and
//! writes what it heard; tests/py/gcs_orbits.py then checks, from the
//! listener's data, that every orbiting follower flew a clockwise circle of
//! its orbit radius around its sector point at constant speed over its last
//! 20 simulated seconds, that every leader loiters within 2x its loiter
//! radius of its coalition centre, and that the listener's system id ->
//! (role, coalition, sector) is the report's. It prints the figures per
//! drone (`cargo nextest run --test all gcs_listener:: --no-capture`). Then
//! tests/py/tlog_separation.py replays the run's tlogs with pymavlink and
//! checks the report's closest approach between airborne vehicles against
//! the tracks the tlogs hold.
//!
//! Needs the venv that tests/run installs; fails, never skips, without it.
//! The wall-time limits only stop a hung run.

use crate::common;

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::Kill;

const MISSION: &str = "tests/missions/gcs_small.toml";

fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Wait for `child` to exit within `limit`; its status.
fn wait(child: &mut Kill, what: &str, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.0.try_wait().unwrap() {
            return s;
        }
        assert!(start.elapsed() < limit, "{what} hung for {limit:?}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_gcs_listener_sees_clockwise_orbits_and_the_reported_coalitions() {
    let py = common::python();
    let dir = std::env::temp_dir().join(format!("firewatch-gcs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let port = common::free_udp_port();
    let listener_json = dir.join("listener.json");
    let listener_err = dir.join("listener.err");

    // The listener first: it reports on stderr once its socket is open.
    let mut listener = Kill(
        Command::new(&py)
            .arg(manifest("sitl/monitor.py"))
            .arg(format!("udpin:127.0.0.1:{port}"))
            .arg("--until-eof")
            .arg("--json")
            .arg(&listener_json)
            .stdin(Stdio::piped())
            .stdout(File::create(dir.join("listener.out")).unwrap())
            .stderr(File::create(&listener_err).unwrap())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run {py}: {e}")),
    );
    let start = Instant::now();
    while !std::fs::read_to_string(&listener_err)
        .unwrap_or_default()
        .contains("listening on")
    {
        if let Some(s) = listener.0.try_wait().unwrap() {
            panic!(
                "monitor.py exited ({s}) before listening:\n{}",
                std::fs::read_to_string(&listener_err).unwrap_or_default()
            );
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "monitor.py never listened"
        );
        std::thread::sleep(Duration::from_millis(100));
    }

    // The run, relaying to the listener.
    let out = dir.join("run");
    let mut run = Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["run", MISSION, "--gcs"])
            .arg(format!("udpout:127.0.0.1:{port}"))
            .arg("--out")
            .arg(&out)
            .stdout(File::create(dir.join("run.out")).unwrap())
            .stderr(File::create(dir.join("run.err")).unwrap())
            .spawn()
            .expect("start firewatch run"),
    );
    let status = wait(&mut run, "firewatch run", Duration::from_secs(600));
    let run_out = std::fs::read_to_string(dir.join("run.out")).unwrap_or_default();
    let run_err = std::fs::read_to_string(dir.join("run.err")).unwrap_or_default();
    assert!(
        status.success(),
        "firewatch run failed ({status}):\n{run_out}\n{run_err}"
    );
    println!("{run_out}");
    // Not a failure, but the first thing to look at when a figure is off:
    // a loaded machine that stalls the run makes companions lose their
    // autopilots for a moment.
    println!(
        "'autopilot silent' reports in the run's log: {}",
        run_err.matches("autopilot silent").count()
    );

    // End of input: the listener drains its socket, writes the JSON, exits.
    drop(listener.0.stdin.take());
    let status = wait(&mut listener, "monitor.py", Duration::from_secs(120));
    let table = std::fs::read_to_string(dir.join("listener.out")).unwrap_or_default();
    assert!(
        status.success(),
        "monitor.py failed ({status}):\n{table}\n{}",
        std::fs::read_to_string(&listener_err).unwrap_or_default()
    );
    println!("{table}");

    let report = out.join("report.json");
    let figures = common::run_script(
        "gcs_orbits.py",
        &[
            listener_json.display().to_string(),
            report.display().to_string(),
            manifest(MISSION).display().to_string(),
        ],
        Duration::from_secs(120),
    );
    println!("{figures}");
    assert!(figures.contains("\nOK"), "gcs_orbits.py said:\n{figures}");
    // Every place covered, and the listener heard it orbited.
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let places = report["flown"].as_array().unwrap().len();
    assert_eq!(places, 4, "report: {report}");
    assert_eq!(
        figures.matches("clockwise +").count(),
        places,
        "one clockwise orbit per place:\n{figures}"
    );

    // The report's closest approach is what the tlogs replay.
    let separation = common::run_script(
        "tlog_separation.py",
        &[
            out.join("tlog").display().to_string(),
            out.join("report.json").display().to_string(),
        ],
        Duration::from_secs(120),
    );
    println!("{separation}");
    assert!(
        separation.contains("\nOK"),
        "tlog_separation.py said:\n{separation}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
