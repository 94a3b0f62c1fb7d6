//! Orphaned coalitions (src/drone/orphan.rs): a leader whose companion or
//! vehicle dies before it formed its coalition left that coalition empty
//! for good (Fig. 3 under `firewatch run --processes`, leader 0's companion
//! killed at 3 s: 6 of 9 places covered, the report said "6 of 6"). A
//! spare follower now takes the silent coalition over, holds one of its
//! sectors and recruits for the others; no invariant breaks and the report
//! counts every place of the mission.

use std::path::Path;

use firewatch::model::Mission;
use firewatch::sim::{default_limit_s, simulate, MissionOutcome, SimFault};

fn fig3() -> Mission {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/paper_fig3.toml");
    Mission::load(&p).expect("the mission file")
}

fn fly(m: &Mission, seed: u64, spec: &str) -> MissionOutcome {
    let faults = [SimFault::parse(spec).unwrap()];
    simulate(m, seed, &faults, default_limit_s(m)).unwrap()
}

fn check_covered_by_a_taker(o: &MissionOutcome, what: &str) {
    let r = &o.record;
    assert!(r.violations.is_empty(), "{what}: {:?}", r.violations);
    assert_eq!(r.places, 9, "{what}");
    assert_eq!(r.covered, 9, "{what}: {:?}", o.report.flown);
    assert_eq!(r.outcome, "covered", "{what}");
    // Coalition 0 is flown, and led by a follower that took it over.
    let c0 = o.report.flown.iter().filter(|a| a.coalition == 0).count();
    assert_eq!(c0, 3, "{what}: {:?}", o.report.flown);
    assert!(
        o.report.successions.iter().any(|s| s.coalition == 0),
        "{what}: nobody leads coalition 0: {:?}",
        o.report.successions
    );
    assert_eq!(o.report.leader_to_leader, 0, "{what}");
    let summary = o.report.summary();
    assert!(
        summary.contains("coverage: 9 of 9 places"),
        "{what}: {summary}"
    );
}

#[test]
fn a_coalition_whose_leader_companion_died_before_forming_is_taken_over() {
    let m = fig3();
    // Not seed 1: its launches and transits take their turns
    // (src/drone/clearance), the takeover covers every place at 849 s, and
    // from 861 s its first members reach the end of their batteries.
    for seed in [0, 2] {
        let o = fly(&m, seed, "3:0:companion");
        check_covered_by_a_taker(&o, &format!("seed {seed}, companion of leader 0 at 3 s"));
    }
}

#[test]
fn a_coalition_whose_leader_vehicle_died_before_it_had_a_roster_is_taken_over() {
    // Seed 0: leader 0's vehicle dies at 3 s; its companion still forms the
    // coalition (followers 6, 13 and 16) but, failed, never broadcasts a
    // roster, so its members cannot succeed it. Follower 6 (instance 9)
    // dies at 60 s on its way: before, nobody led coalition 0 to recruit
    // for its sector, empty to the end (8 of 9 places). A spare takes the
    // silent coalition over, adopts 13 and 16 and holds sector 0.
    let m = fig3();
    let faults = [
        SimFault::parse("3:0:die").unwrap(),
        SimFault::parse("60:9:die").unwrap(),
    ];
    let o = simulate(&m, 0, &faults, default_limit_s(&m)).unwrap();
    check_covered_by_a_taker(
        &o,
        "seed 0, vehicles of leader 0 at 3 s and follower 6 at 60 s",
    );
    // The members the dead leader assigned keep their sectors.
    for j in [13, 16] {
        assert!(
            o.report
                .flown
                .iter()
                .any(|a| a.coalition == 0 && a.drone == j),
            "follower {j}: {:?}",
            o.report.flown
        );
    }
}

#[test]
fn the_report_counts_every_place_of_the_mission() {
    // Stopped before every place is flown: the summary's "of N places" is
    // the mission's places, not those flown (it said "6 of 6" for 6 of 9).
    let m = fig3();
    let o = simulate(&m, 0, &[], 30.0).unwrap();
    assert_eq!(o.report.places, 9);
    let flown = o.report.flown.len();
    assert!(flown < 9, "{flown} places flown at 30 s");
    let summary = o.report.summary();
    assert!(
        summary.contains(&format!("coverage: {flown} of 9 places")),
        "{summary}"
    );
}
