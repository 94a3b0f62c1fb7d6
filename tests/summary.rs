//! What `firewatch simulate` prints: every seed that ended uncovered with
//! its faults and the command that replays it, and never a NaN or an
//! infinity, even for a single seed that never reached full coverage.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mission() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/gcs_small.toml")
}

fn simulate(name: &str, args: &[&str]) -> (Output, String) {
    let out = std::env::temp_dir().join(format!("firewatch-summary-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("simulate")
        .arg(mission())
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&out);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o, text)
}

/// Words of `text` that print a NaN or an infinity ("NaN", "inf", "infx",
/// "-inf"); words that merely begin with the letters (none printed today)
/// do not count.
fn not_finite(text: &str) -> Vec<String> {
    text.split(|c: char| c.is_whitespace() || "(),;:".contains(c))
        .filter(|w| {
            let w = w.trim_start_matches(['+', '-']);
            w.contains("NaN") || w == "inf" || w == "infx" || w.starts_with("inf%")
        })
        .map(str::to_owned)
        .collect()
}

#[test]
fn one_seed_with_its_report_prints_no_nan_and_no_infinity() {
    // Covered, then stopped before anything was held: every mean, the
    // gap and the pace have a value or say "none".
    for (name, extra) in [("covered", &[][..]), ("early", &["--time-limit", "3"][..])] {
        let mut args = vec!["--seeds", "1", "--report"];
        args.extend_from_slice(extra);
        let (o, text) = simulate(name, &args);
        assert!(o.status.success(), "{text}");
        assert!(text.contains("1 mission (seeds 1..2)"), "{text}");
        assert!(!text.contains("NaN"), "{text}");
        assert!(!text.contains("inf"), "{text}");
        assert_eq!(not_finite(&text), Vec::<String>::new(), "{text}");
        assert!(!text.contains("-0 m"), "{text}");
    }
    let (_, text) = simulate("early-means", &["--seeds", "1", "--time-limit", "3"]);
    assert!(text.contains("mean full coverage none"), "{text}");
    assert!(
        text.contains("gap to the optimum none (no mission held every place)"),
        "{text}"
    );
}

#[test]
fn every_uncovered_seed_is_listed_with_its_faults_and_a_replay_command() {
    // Three seeds stopped at 3 s: none is covered.
    let (o, text) = simulate(
        "uncovered",
        &[
            "--seeds",
            "0..3",
            "--time-limit",
            "3",
            "--faults",
            "1:2:die",
        ],
    );
    assert_ne!(o.status.code(), Some(2), "{text}");
    assert!(
        text.contains("3 missions (seeds 0..3), faults 1:2:die: 0 covered at the end, 3 not"),
        "{text}"
    );
    let m = mission();
    for seed in 0..3 {
        let listed =
            format!("seed {seed}: not covered, 0 of 4 places held at the end; faults: 1:2:die");
        assert!(text.contains(&listed), "{listed}\n{text}");
        let replay = format!(
            "replay: firewatch simulate {} --seeds {seed} --faults '1:2:die' --time-limit 3",
            m.display()
        );
        assert_eq!(text.matches(&replay).count(), 1, "{replay}\n{text}");
    }
    // A covered seed is neither listed nor replayed.
    let (o, text) = simulate("covered-only", &["--seeds", "1"]);
    assert!(o.status.success(), "{text}");
    assert!(!text.contains("replay:"), "{text}");
    assert!(!text.contains("not covered"), "{text}");
}
