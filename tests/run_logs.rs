//! What an operator reads on stderr while `firewatch run` flies: a clean
//! run of the small mission of tests/missions (2 ArduPlane leaders, 8
//! ArduCopter followers that refuse to arm until their EKF uses GPS, as
//! every ArduCopter does after boot) prints only a handful of WARN or
//! ERROR lines, and with RUST_LOG=info one "armed after" line per drone
//! that was made to wait (the refusals themselves are DEBUG).

use std::process::Command;

/// WARN or ERROR lines of the tracing output (the progress lines start
/// with `run:`).
fn warnings(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| !l.starts_with("run"))
        .filter(|l| l.contains(" WARN ") || l.contains(" ERROR "))
        .collect()
}

#[test]
fn a_clean_run_warns_little_and_says_when_each_drone_armed() {
    let dir = std::env::temp_dir().join(format!("firewatch-run-logs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mission = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/missions/gcs_small.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("run")
        .arg(mission)
        .arg("--out")
        .arg(&dir)
        .args(["--wall-limit", "200", "--speedup", "10"])
        .env("RUST_LOG", "info")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "full coverage:\n{stderr}");
    let w = warnings(&stderr);
    assert!(
        w.len() <= 5,
        "{} WARN/ERROR lines:\n{}",
        w.len(),
        w.join("\n")
    );
    assert!(
        !stderr.contains("not yet; trying again"),
        "the refusals of a booting vehicle are DEBUG:\n{stderr}"
    );
    let armed: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains(" INFO ") && l.contains("armed after "))
        .collect();
    // ArduCopter: "Arm: AHRS: not using configured AHRS type", then
    // "Arm: Need Position Estimate" until its EKF uses GPS.
    assert!(
        armed
            .iter()
            .any(|l| l.contains("refusals in") && l.contains(" s: Arm: ")),
        "an \"armed after N refusals in S s: Arm: ...\" line:\n{stderr}"
    );
    let report = std::fs::read_to_string(dir.join("report.json")).unwrap();
    let r: serde_json::Value = serde_json::from_str(&report).unwrap();
    assert_eq!(r["speedup"]["asked"], 10.0, "{}", r["speedup"]);
    assert!(r["speedup"]["flown_mean"].as_f64().unwrap() > 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}
