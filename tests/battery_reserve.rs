//! The return with reserve (src/drone/replace.rs, `Drone::leave_if_low`):
//! in every mission, not only a watch of stints, a member down to its
//! flight home and `fleet.return_reserve` of its battery leaves its
//! sector and lands; its leader recruits a spare for the sector. A mission
//! flown past its followers' endurance (`firewatch simulate --duration`)
//! brings every follower home with its reserve.

use std::path::Path;

use firewatch::drone::{Phase, Role};
use firewatch::model::Mission;
use firewatch::sim::{simulate, Span};

/// tests/missions/gcs_small.toml with 10 to 15 minute observers on a
/// 5 minute mission: eligible under the paper's rule, flown for 25
/// minutes.
fn short_batteries() -> Mission {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/gcs_small.toml"),
    )
    .unwrap()
    .replace("mission_time_s = 900", "mission_time_s = 300")
    .replace("flight_time_s = [900, 1800]", "flight_time_s = [600, 900]");
    Mission::parse(&text, Path::new("short_batteries.toml")).unwrap()
}

#[test]
fn followers_flown_past_their_endurance_land_with_their_reserve() {
    let m = short_batteries();
    let o = simulate(&m, 0, &[], Span::duration(1500.0)).unwrap();
    println!("{}", o.report.summary());
    assert!(
        (o.record.end_s - 1500.0).abs() < 1.0,
        "flown for the whole duration: {}",
        o.record.end_s
    );
    let reserve = m.fleet.return_reserve * 100.0;
    let low: Vec<_> = o
        .record
        .violations
        .iter()
        .filter(|v| v.invariant == "battery-reserve")
        .collect();
    assert!(low.is_empty(), "{low:?}");
    let mut landed = 0;
    for d in o
        .report
        .drones
        .iter()
        .filter(|d| matches!(d.role, Role::Follower(_)) && d.flown_m > 0.0)
    {
        assert_eq!(d.phase, Phase::Landed, "{d:?}");
        let pct = d
            .battery_pct
            .expect("a landed follower reports its battery");
        assert!(pct + 0.5 >= reserve, "landed below the reserve: {d:?}");
        landed += 1;
    }
    // The four places were held in turn by more followers than four.
    assert!(landed > 4, "{landed} followers flew");
}
