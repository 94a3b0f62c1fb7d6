//! Relief rotation (src/drone/replace.rs, `Relief`): in a watch longer
//! than the followers' batteries (`fleet.min_stint_s`), a leader recruits
//! a relief for a member whose time on station runs out, the relief waits
//! in the relief band over the sector, and the member leaves only once
//! the relief orbits: the place is handed over with no gap.

use std::path::Path;

use firewatch::model::Mission;
use firewatch::sim::{default_limit_s, simulate};
use serde_json::Value;

/// The Fig. 3 mission as a 25 min watch of 5 min stints, its followers on
/// 900 to 1,800 s batteries: none can hold the whole watch and come home
/// with a quarter of its battery; `fleet` lines added to its `[fleet]`.
fn watch(fleet: &str) -> Mission {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/paper_fig3.toml"),
    )
    .unwrap()
    .replace("mission_time_s = 900", "mission_time_s = 1500")
    .replace("[fleet]\n", &format!("[fleet]\nmin_stint_s = 300\n{fleet}"));
    Mission::parse(&text, Path::new("watch.toml")).unwrap()
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"))
}

#[test]
fn a_member_running_low_is_relieved_before_it_leaves_and_its_sector_has_no_gap() {
    let m = watch("");
    let o = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    assert!(o.record.violations.is_empty(), "{:?}", o.record.violations);
    let r = serde_json::to_value(&o.report).unwrap();
    println!("{}", o.report.summary());
    let handovers = r["handovers"].as_array().unwrap();
    assert!(handovers.len() >= 4, "{handovers:?}");
    let gaps = r["coverage"]["gaps"].as_array().unwrap();
    for h in handovers {
        let (c, s, at) = (&h["coalition"], &h["sector"], f(h, "at_s"));
        assert_ne!(h["from"], h["to"]);
        let across = gaps.iter().find(|g| {
            &g["coalition"] == c && &g["sector"] == s && f(g, "from_s") <= at && at <= f(g, "to_s")
        });
        assert!(across.is_none(), "handover {h} inside gap {across:?}");
    }
    // Kept apart while two followers flew over one sector point.
    let closest = f(&r["separation"]["closest"], "distance_m");
    assert!(closest >= m.fleet.separation_m, "{closest} m");
}

#[test]
fn a_relieved_follower_gets_a_new_battery_and_holds_a_sector_again() {
    // A ground crew swaps a landed follower's battery after 5 minutes.
    let m = watch("turnaround_s = 300\n");
    let o = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    assert!(o.record.violations.is_empty(), "{:?}", o.record.violations);
    let r = serde_json::to_value(&o.report).unwrap();
    println!("{}", o.report.summary());
    let handovers = r["handovers"].as_array().unwrap();
    // A follower that handed its place over holds one again later: it
    // hands that one over too, or takes one over.
    let again: Vec<&Value> = handovers
        .iter()
        .filter(|a| {
            handovers.iter().any(|b| {
                (b["to"] == a["from"] || b["from"] == a["from"]) && f(b, "at_s") > f(a, "at_s")
            })
        })
        .collect();
    for a in &again {
        println!(
            "system {} handed its place over at {:.0} s and held one again later",
            a["from"],
            f(a, "at_s")
        );
    }
    assert!(!again.is_empty(), "{handovers:?}");
}

/// Too few spares for the watch (18 followers for 9 places, fewer of them
/// eligible, and no battery swap): the places
/// go empty, and the report says why each gap began.
#[test]
fn a_watch_short_of_spares_has_gaps_and_says_why_each_began() {
    let mut m = watch("");
    m.followers.count = 18;
    let o = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    let r = serde_json::to_value(&o.report).unwrap();
    println!("{}", o.report.summary());
    let gaps = r["coverage"]["gaps"].as_array().unwrap();
    assert!(!gaps.is_empty(), "{}", r["coverage"]);
    let from = f(&r["coverage"], "from_s");
    for g in gaps {
        println!("{g}");
        // Every gap after the first full coverage began for a reason the
        // fleet showed, with the spares counted.
        if f(g, "from_s") > from {
            assert!(g["why"].is_string(), "{g}");
            assert!(g["spares"].is_u64(), "{g}");
        }
    }
    // Short of spares, some gap began with none on hand or none yet found.
    assert!(
        gaps.iter()
            .any(|g| g["why"] == "no_spare" || g["why"] == "not_yet_recruited"),
        "{gaps:?}"
    );
}

/// `mission_configs/long_watch.toml` one spare short of its sizing rule
/// (44 followers: the roster's last follower left out): the 2 h watch runs
/// to its end, and the report shows its gaps and why each began.
#[test]
fn the_long_watch_one_spare_short_of_its_sizing_rule_shows_its_gaps_and_why() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/long_watch.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let full = Mission::parse(&text, &path).unwrap();
    let last = text.rfind("[[fleet.drones]]").unwrap();
    let count = format!("count = {}", full.followers.count);
    assert!(text.contains(&count), "{count}");
    let text = text[..last].replace(&count, &format!("count = {}", full.followers.count - 1));
    let m = Mission::parse(&text, &path).unwrap();
    assert_eq!(m.fleet.drones.len() + 1, full.fleet.drones.len());
    let o = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    let r = serde_json::to_value(&o.report).unwrap();
    println!("{}", o.report.summary());
    let coverage = &r["coverage"];
    // The watch ran to its end.
    assert!(
        f(coverage, "to_s") >= m.mission.mission_time_s,
        "{coverage}"
    );
    let gaps = coverage["gaps"].as_array().unwrap();
    assert!(!gaps.is_empty(), "{coverage}");
    for g in gaps {
        println!("{g}");
        assert!(f(g, "to_s") > f(g, "from_s"), "{g}");
        assert!(g["why"].is_string(), "{g}");
        assert!(g["spares"].is_u64(), "{g}");
    }
    assert!(f(coverage, "longest_gap_s") > 0.0, "{coverage}");
    assert!(f(coverage, "time_weighted") < 1.0, "{coverage}");
}
