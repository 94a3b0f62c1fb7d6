//! Progress on stderr, as plain lines when stderr is not a terminal (here a
//! pipe): a `firewatch simulate` campaign one line per mission with the
//! missions done, the violations so far and the time left; `firewatch run`
//! a line every 10 s of wall time and one at the end with the simulated
//! time, the real-time factor, the places covered and the drones per phase.
//! The reports on stdout carry none of it, and no terminal escape code
//! reaches a log.

use std::process::Command;

fn path(p: &str) -> String {
    format!("{}/{p}", env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("firewatch-progress-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The number before `what` in `line` (`"3 of"` → 3.0 for `" of"`).
fn number_before(line: &str, what: &str) -> f64 {
    let head = &line[..line
        .find(what)
        .unwrap_or_else(|| panic!("{what:?} in {line:?}"))];
    let word = head.rsplit([' ', '(', '/']).next().unwrap();
    word.trim_end_matches('x')
        .parse()
        .unwrap_or_else(|e| panic!("{word:?} before {what:?} in {line:?}: {e}"))
}

#[test]
fn a_campaign_prints_missions_done_violations_and_time_left() {
    let out = scratch("campaign");
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("simulate")
        .arg(path("tests/missions/gcs_small.toml"))
        .args(["--seeds", "0..3", "--threads", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{err}");
    assert!(!err.contains('\x1b'), "no escape codes on a pipe: {err:?}");
    assert!(!stdout.contains("so far"), "progress stays off stdout");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("seed ")).collect();
    assert_eq!(lines.len(), 3, "one line per mission: {err}");
    for (k, l) in lines.iter().enumerate() {
        // One thread: the missions finish in seed order.
        assert!(
            l.starts_with(&format!("seed {k}: covered, 0 violations")),
            "{l}"
        );
        assert!(l.contains(&format!("({}/3 missions done", k + 1)), "{l}");
        assert_eq!(number_before(l, " violations so far"), 0.0, "{l}");
        let left = number_before(l, " s left");
        assert!(left >= 0.0, "{l}");
        if k == 2 {
            assert_eq!(left, 0.0, "nothing left after the last: {l}");
        }
    }
}

#[test]
fn firewatch_run_prints_simulated_time_factor_places_and_phases() {
    let out = scratch("run");
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("run")
        .arg(path("tests/missions/gcs_small.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--wall-limit", "200"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{err}");
    assert!(!err.contains('\x1b'), "no escape codes on a pipe: {err:?}");
    assert!(!stdout.contains("real time"), "progress stays off stdout");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    // The mission runs about 15 s of wall time: at least one line on the
    // way, and the last one at the end.
    let during: Vec<&str> = err.lines().filter(|l| l.starts_with("run: ")).collect();
    let end: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("run done: "))
        .collect();
    println!(
        "{}",
        err.lines()
            .filter(|l| l.starts_with("run"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(end.len(), 1, "{err}");
    let wall = report["wall_s"].as_f64().unwrap();
    if wall >= 11.0 {
        assert!(!during.is_empty(), "a line every 10 s of a {wall} s run");
    }
    let mut last_sim = 0.0;
    for l in during.iter().chain(&end) {
        let sim = number_before(l, " s simulated");
        assert!(sim > last_sim, "simulated time goes on: {l}");
        last_sim = sim;
        let factor = number_before(l, "x real time");
        assert!(factor > 0.0, "{l}");
        assert_eq!(number_before(l, " places covered"), 4.0, "{l}");
        assert!(l.contains(" drones: "), "{l}");
    }
    // At the end every place is held, and the drones per phase add up to
    // the fleet: 2 leaders loitering, 4 members orbiting, 4 spares.
    let end = end[0];
    assert!(end.contains("4 of 4 places covered"), "{end}");
    assert!(end.contains("2 loitering"), "{end}");
    assert!(end.contains("4 orbiting"), "{end}");
    let drones: f64 = end
        .split(" drones: ")
        .nth(1)
        .unwrap()
        .split(", ")
        .map(|p| p.split(' ').next().unwrap().parse::<f64>().unwrap())
        .sum();
    assert_eq!(drones, 10.0, "{end}");
    let factor = number_before(end, "x real time");
    let sim = number_before(end, " s simulated");
    // The factor is the simulated time over the wall time so far; the
    // report's wall time is taken a little later, after the fleet stopped.
    assert!(sim / factor <= wall + 0.5, "{end} vs {wall} s of wall time");
}
