//! Altitude layers keep airborne vehicles `fleet.separation_m` apart
//! (issue 12, "kept apart"), shown in `firewatch simulate`'s virtual time:
//! (a) two followers whose transits run head-on along one line
//! (tests/missions/crossing_transits.toml) come horizontally closer than the
//! separation, and their 3-D closest approach is still at least the
//! separation because they fly in different bands (the transit band of
//! the one whose track crosses the other's orbit two bands up); (b) the incident example
//! keeps every pair apart; (c) Katy Creek, a real incident whose adjacent
//! pads launched two observers into each other, keeps every pair apart.
//! The Fig. 3 mission is checked from its tlogs in
//! tests/run_mission.rs.

use std::path::{Path, PathBuf};

use firewatch::drone::{layers, transit, Flight};
use firewatch::model::Mission;
use firewatch::sim::{default_limit_s, simulate};

fn path(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn mission(p: &str) -> Mission {
    Mission::load(&path(p)).expect("the mission file")
}

#[test]
fn head_on_transits_pass_each_other_in_different_bands() {
    let m = mission("tests/missions/crossing_transits.toml");
    let sep = m.fleet.separation_m;
    let o = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    let r = &o.report;
    assert_eq!(o.record.outcome, "covered", "{:?}", o.record);

    // The assignment the mission forces: system 3 to coalition 0, system 4
    // to coalition 1, back along system 3's line.
    let coalition = |id: u8| {
        r.drones
            .iter()
            .find(|d| d.system_id == id)
            .and_then(|d| d.coalition)
    };
    assert_eq!((coalition(3), coalition(4)), (Some(0), Some(1)));
    let flight = Flight::from_mission(&m);
    let (alt3, alt4) = (
        layers::follower_alt_m(&flight, 0, 0, 1),
        layers::follower_alt_m(&flight, 1, 0, 1),
    );

    // Horizontally the two come closer than the separation. Each track is
    // one point per 1 Hz FW_STATUS of a companion; the companions start
    // together and report until the end, so the points counted from the end
    // are at most a status period apart in time: over that period system 4
    // (the faster, 5 m/s) moves at most 5 m, which bounds the horizontal
    // distance at one instant by the points' distance plus 5 m.
    let (a, b) = (&r.tracks[&3], &r.tracks[&4]);
    let n = a.len().min(b.len());
    let (from_end, horizontal) = (1..=n)
        .map(|i| (i, (a[a.len() - i] - b[b.len() - i]).norm()))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap();
    let at_once = horizontal + 5.0;
    println!(
        "horizontal: {horizontal:.1} m between the points {from_end} statuses before the end \
         (under {at_once:.1} m at one instant); 3-D: {:?}",
        r.separation.closest
    );
    assert!(
        at_once < sep,
        "the transits came {horizontal:.1} m close horizontally (+5 m), not under {sep} m"
    );

    // In 3-D the bands keep them apart, closest as they pass, stacked.
    // System 4's track crosses system 3's orbit (band 40 m); its own band,
    // 55 m, would pass over it a bare separation up, so it transits two
    // bands up (src/drone/transit.rs): within a metre of 30 m.
    let c = r.separation.closest.as_ref().expect("a closest approach");
    assert_eq!((c.a, c.b), (3, 4), "{c:?}");
    assert!(
        c.distance_m >= sep + transit::TRANSIT_MARGIN_M && c.distance_m < 2.0 * (alt4 - alt3) + 1.0,
        "closest approach {c:?}, separation {sep} m"
    );
    assert!(
        r.separation.pairs_closer.is_empty(),
        "{:?}",
        r.separation.pairs_closer
    );
    assert!(o.record.violations.is_empty(), "{:?}", o.record.violations);
    assert_eq!((alt3, alt4), (40.0, 55.0), "the two bands");
}

#[test]
fn the_incident_example_keeps_every_pair_the_separation_apart() {
    let m = mission("mission_configs/incident_example.toml");
    let sep = m.fleet.separation_m;
    let o = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    let s = &o.report.separation;
    println!("incident example: {:?}, {:?}", o.record.outcome, s.closest);
    assert_eq!(o.record.outcome, "covered", "{:?}", o.record);
    let c = s.closest.as_ref().expect("a closest approach");
    assert!(c.distance_m >= sep, "closest approach {c:?} under {sep} m");
    assert!(s.pairs_closer.is_empty(), "{:?}", s.pairs_closer);
}

#[test]
fn a_separation_that_leaves_the_leaders_one_band_exits_2_naming_it() {
    // 36 m bands: room for 4 follower bands under 200 m, but for a single
    // leader band (36 m and the 5 m hold margin apart) within 40 m above
    // fleet.leader_alt_m.
    let text = std::fs::read_to_string(path("mission_configs/paper_fig3.toml"))
        .unwrap()
        .replace(
            "[fleet]\n",
            "[fleet]\nleader_alt_m = 200\nseparation_m = 36\n",
        );
    let dir = std::env::temp_dir().join(format!("firewatch-sep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("one_band.toml");
    std::fs::write(&bad, &text).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("plan")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("one_band.toml:")
            && err.contains("fleet.separation_m")
            && err.contains("3 leaders need altitude bands")
            && err.contains("room for 1")
            && err.contains("separation_m <= 35"),
        "{err}"
    );
    // 35 m (40 m bands) leaves room for two: the mission plans.
    std::fs::write(&bad, text.replace("separation_m = 36", "separation_m = 35")).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("plan")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Katy Creek (tests/missions/katy_creek.toml, a WFIGS perimeter with 13
/// unburnt islands, 20 observers on pads 25 m apart at two staging areas):
/// systems 11 and 12, on adjacent pads, bound for zones on opposite sides,
/// came within 1.4 m of each other 76 s in, in every seed, while the
/// separation was only measured. With the clearance (src/drone/clearance)
/// the second climbs only once the first has left the air space its climb
/// and transit need.
#[test]
fn two_observers_from_adjacent_pads_to_opposite_sides_keep_the_separation() {
    let m = mission("tests/missions/katy_creek.toml");
    let sep = m.fleet.separation_m;
    for seed in 0..2 {
        let o = simulate(&m, seed, &[], default_limit_s(&m)).unwrap();
        let s = &o.report.separation;
        println!(
            "katy creek seed {seed}: {:?}, {:?}",
            o.record.outcome, s.closest
        );
        assert!(o.record.violations.is_empty(), "{:?}", o.record.violations);
        assert_eq!(o.record.outcome, "covered", "{:?}", o.record);
        let c = s.closest.as_ref().expect("a closest approach");
        assert!(c.distance_m >= sep, "closest approach {c:?} under {sep} m");
        assert!(s.pairs_closer.is_empty(), "{:?}", s.pairs_closer);
    }
}
