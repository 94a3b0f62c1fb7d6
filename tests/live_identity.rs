//! Each companion negotiates with the identity its autopilot reports
//! (position from HOME_POSITION or GLOBAL_POSITION_INT, flight time from
//! the battery), not with what the roster says. The roster mission of
//! tests/missions/roster_small.toml is flown in the simulation (the
//! emulated vehicles, the companions and the radio medium in virtual time)
//! with its vehicles started elsewhere than their entries say
//! (`emulated.at`, `emulated.battery_pct`):
//! - four followers 2 km south of their roster homes: the flown assignment
//!   is the optimum from where the vehicles are, not the one from the
//!   roster's homes;
//! - the follower the roster's optimum gives the first place, at 40 %
//!   battery: it gets no sector it cannot hold, and the others cover.

use std::path::Path;

use firewatch::coalition::assignment::Assigned;
use firewatch::coalition::centralized::solve_lsap;
use firewatch::coalition::Instance;
use firewatch::model::mission::{Emulated, Home};
use firewatch::model::{Mission, Vec2};
use firewatch::sim::{default_limit_s, simulate};

fn roster_small() -> Mission {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/missions/roster_small.toml");
    Mission::load(&p).expect("the mission file")
}

/// The instance every drone derives (the fire, the coalitions) with the
/// followers as the roster gives them.
fn roster_instance(m: &Mission) -> Instance {
    Instance::generate(m, m.mission.seed)
}

/// Follower `j`'s roster entry.
fn follower_entry(m: &mut Mission, j: usize) -> &mut firewatch::model::mission::RosterDrone {
    let c = m.coalitions.count;
    m.fleet
        .drones
        .iter_mut()
        .find(|d| usize::from(d.sysid) == c + j + 1)
        .expect("a roster entry")
}

fn sorted(mut v: Vec<Assigned>) -> Vec<Assigned> {
    v.sort();
    v
}

#[test]
fn drones_2_km_from_their_roster_homes_are_assigned_where_they_really_are() {
    let mut m = roster_small();
    let roster = roster_instance(&m);
    let origin = roster.scenario.origin;
    let south = Vec2::new(0.0, -2000.0);
    // The four followers of the south-west staging area stand 2 km further south.
    let mut truth = roster.clone();
    for j in 0..4 {
        let pos = roster.followers()[j].pos + south;
        let (lat, lon) = origin.to_wgs84(pos);
        follower_entry(&mut m, j).emulated = Some(Emulated {
            at: Some(Home { lat, lon }),
            battery_pct: None,
        });
        truth.scenario.followers[j].pos = pos;
    }
    let from_roster = sorted(solve_lsap(&roster).unwrap().0);
    let from_truth = solve_lsap(&truth).unwrap();
    assert_ne!(
        from_roster,
        sorted(from_truth.0.clone()),
        "moving the followers must change the optimum, or this test shows nothing"
    );

    let out = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    let r = &out.report;
    println!(
        "flown {:?}\nroster optimum {from_roster:?}\nflown {:.1} m, optimum from the reported positions {:.1} m, from the roster {:.1} m",
        r.flown,
        r.flown_assignment_m,
        r.centralized_m,
        solve_lsap(&roster).unwrap().total_distance(&roster)
    );
    assert!(r.goal_met, "full coverage");
    assert_eq!(sorted(r.flown.clone()), sorted(from_truth.0.clone()));
    assert_ne!(sorted(r.flown.clone()), from_roster);
    // The report's optimum is solved on the positions the autopilots
    // reported: the same as the truth's to the centimetre of a lat/lon.
    let truth_m = from_truth.total_distance(&truth);
    assert!(
        (r.centralized_m - truth_m).abs() < 0.5,
        "report's optimum {} m, from the vehicles' positions {truth_m} m",
        r.centralized_m
    );
    assert!(r.flown_assignment_m <= r.centralized_m * 1.001);
}

#[test]
fn a_follower_at_40_percent_battery_gets_no_sector_it_cannot_hold() {
    let m = roster_small();
    let roster = roster_instance(&m);
    let first = solve_lsap(&roster).unwrap().0[0];
    let j = first.drone;

    // With a full battery it flies the place the optimum gives it.
    let full = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    assert!(
        full.report.flown.iter().any(|a| a.drone == j),
        "follower {j} flies with a full battery: {:?}",
        full.report.flown
    );

    let mut low = m.clone();
    follower_entry(&mut low, j).emulated = Some(Emulated {
        at: None,
        battery_pct: Some(40.0),
    });
    let endurance = roster.followers()[j].flight_time_s;
    let mission_s = roster.scenario.mission_time_s;
    assert!(
        0.4 * endurance < mission_s,
        "40 % of {endurance} s must not hold a {mission_s} s mission"
    );
    let out = simulate(&low, 0, &[], default_limit_s(&low)).unwrap();
    let r = &out.report;
    println!("flown {:?}", r.flown);
    assert!(r.goal_met, "the others cover every place");
    assert!(
        r.flown.iter().all(|a| a.drone != j),
        "follower {j} at 40 % ({:.0} s) got a sector: {:?}",
        0.4 * endurance,
        r.flown
    );
    let me = r
        .drones
        .iter()
        .find(|d| d.system_id as usize == m.coalitions.count + j + 1)
        .unwrap();
    assert_eq!(me.sector, None);
    let s = me.battery_s.expect("its flight time reported");
    assert!(
        (s - 0.4 * endurance).abs() <= 0.01 * endurance,
        "reports {s} s"
    );
}
