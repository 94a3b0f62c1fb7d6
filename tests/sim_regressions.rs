//! Violations the fault campaigns of `firewatch simulate` found, each
//! replayed from its seed after its fix (docs/simulation.md, "What the
//! campaigns found"). Each test fails on the code before its fix.

use std::path::Path;

use firewatch::model::Mission;
use firewatch::sim::campaign::FaultPlan;
use firewatch::sim::{default_limit_s, simulate, MissionOutcome};

fn fig4() -> Mission {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/paper_fig4.toml");
    Mission::load(&p).expect("the mission file")
}

/// Seed `seed` of `m` with the faults `--faults random` draws for it.
fn replay(m: &Mission, seed: u64) -> MissionOutcome {
    let faults = FaultPlan::Random.faults(m, seed);
    println!(
        "seed {seed}: {:?}",
        faults.iter().map(|f| f.to_string()).collect::<Vec<_>>()
    );
    simulate(m, seed, &faults, default_limit_s(m)).unwrap()
}

fn broken(o: &MissionOutcome, invariant: &str) -> Vec<String> {
    o.record
        .violations
        .iter()
        .filter(|v| v.invariant == invariant)
        .map(|v| format!("{:.1} s: {}", v.t_s, v.message))
        .collect()
}

#[test]
fn a_member_replaced_while_it_was_silent_leaves_its_sector_to_the_replacement() {
    // Fig. 4 seeds 9 and 166: a member whose statuses stopped for 10 s was
    // dropped and its sector given to a spare; back, it went on orbiting
    // beside the spare (coalition 2 sector 1 orbited by systems 5 and 10
    // from 233 s; 8 and 14 from 299 s, 0.5 m apart). It now hears the
    // roster that gave its sector away and returns to launch.
    let m = fig4();
    for seed in [9, 166] {
        let o = replay(&m, seed);
        let v = broken(&o, "one-holder-per-sector");
        assert!(v.is_empty(), "seed {seed}: {v:?}");
        let s = broken(&o, "separation");
        assert!(s.is_empty(), "seed {seed}: {s:?}");
    }
}

#[test]
fn the_places_to_cover_are_those_the_vehicles_say_they_can_fill() {
    // Fig. 4 seed 42 without faults: the followers announce the flight
    // time their autopilot reports (BATTERY_STATUS time_remaining, whole
    // seconds), a fraction of a second under the seed's; one follower
    // eligible by the seed's figure is not by its own, the optimum from
    // the reported identities fills 2 places, and the simulation waited
    // for the seed's 3 until its batteries ran out. The places to cover
    // are now counted from the identities the followers announced.
    let m = fig4();
    let o = simulate(&m, 42, &[], default_limit_s(&m)).unwrap();
    assert!(o.record.violations.is_empty(), "{:?}", o.record.violations);
    assert!(
        o.record.end_s < m.mission.mission_time_s,
        "ended at {} s",
        o.record.end_s
    );
}

#[test]
fn a_mission_whose_leader_died_with_no_member_ends_once_the_rest_is_covered() {
    // Fig. 4 seed 164: leader 0 died at 18 s with no member (none was
    // eligible for its coalition); the end waited for its loiter lap,
    // which could never come, until the batteries of the others ran out
    // (0 of 6 places covered at 900 s). A coalition whose leader is gone
    // with no successor no longer holds the end back.
    let m = fig4();
    let o = replay(&m, 164);
    assert!(o.record.end_s < 600.0, "ended at {} s", o.record.end_s);
    let v = broken(&o, "fillable-places-covered");
    assert!(v.is_empty(), "{v:?}");
}

fn fig3() -> Mission {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/paper_fig3.toml");
    Mission::load(&p).expect("the mission file")
}

#[test]
fn leaders_levelling_off_one_band_apart_keep_the_separation() {
    // Fig. 3 seed 25: with the leader bands exactly fleet.separation_m
    // apart, two leaders levelling off one band apart came 14.6 m close
    // under the 15 m separation. The bands are now the separation plus
    // model::mission::LEADER_HOLD_MARGIN_M apart.
    let o = replay(&fig3(), 25);
    let s = broken(&o, "separation");
    assert!(s.is_empty(), "{s:?}");
}

#[test]
fn a_deposed_leader_returns_home_in_its_own_band() {
    // Fig. 3 seed 838: a leader deposed during a loss burst returned to
    // launch descending towards ArduPlane's default RTL_ALTITUDE of 100 m,
    // through the band of a loitering leader (5.9 m apart at 763.5 s). The
    // companion sets RTL_ALTITUDE -1 (return at the current altitude).
    let o = replay(&fig3(), 838);
    let s = broken(&o, "separation");
    assert!(s.is_empty(), "{s:?}");
}

#[test]
fn a_spare_recruited_by_a_leader_that_stood_down_leaves_to_the_successor() {
    // Fig. 4 seed 162: during a loss burst a member took over its
    // coalition while its leader, not hearing it, recruited a spare for
    // its sector; the leader stood down before the spare heard a roster
    // naming it, and spare and successor orbited one sector. A roster
    // heard drone::succession::UNLISTED_AFTER_S after committing that gives
    // the sector to another follower now sends the spare home.
    let o = replay(&fig4(), 162);
    let v = broken(&o, "one-holder-per-sector");
    assert!(v.is_empty(), "{v:?}");
}

#[test]
fn a_frame_to_a_leader_its_sender_never_heard_of_is_not_leader_to_leader() {
    // Fig. 3 seed 229: leader 1's successor, recruiting during a loss
    // burst, bid for a follower that had just taken over coalition 2; the
    // roster that said so never reached it. The simulation's observer now
    // asks the sender's numbering (SwarmObserver::observe_sent): such a
    // frame counts as to_unknown_leader; a frame to a drone its sender
    // had heard lead would still break the invariant.
    let o = replay(&fig3(), 229);
    let v = broken(&o, "no-leader-to-leader");
    assert!(v.is_empty(), "{v:?}");
}

#[test]
fn a_place_whose_member_is_lost_in_transit_is_empty_from_the_loss() {
    // Fig. 3 seed 46: the member of coalition 0's sector 1 was lost on its
    // way there at 234 s and its replacement, the nearest spare, was still
    // flying its 7 km at the end. The place counted as empty from 0 s,
    // and the invariant asked for a spare that would have arrived long
    // ago. A place a live follower is flying to is not empty.
    let o = replay(&fig3(), 46);
    let v = broken(&o, "fillable-places-covered");
    assert!(v.is_empty(), "{v:?}");
}

#[test]
fn a_formation_a_loss_burst_swallowed_is_recruited_for_again() {
    // Fig. 4 seed 233: a burst of 87 % loss from 7 s to 32 s swallowed the
    // formation's assignments, every coalition formed with no member, and
    // no place was ever covered. A leader whose formation left requests
    // unanswered now recruits for its empty sectors after
    // drone::replace::ROUND_RETRY_S, under the formation's requirement.
    let o = replay(&fig4(), 233);
    let v = broken(&o, "fillable-places-covered");
    assert!(v.is_empty(), "{v:?}");
    assert!(o.record.covered > 0, "{} places covered", o.record.covered);
}

#[test]
fn a_transit_over_another_coalitions_orbit_flies_a_band_clear_of_it() {
    // Fig. 3 seeds 536 and 231: a follower's transit (536 in the formation,
    // 231 a replacement's) crossed another coalition's orbit in the band
    // both flew, 2.1 and 3.0 m apart. A follower now transits in the band
    // nearest its own whose track clears every other orbit
    // (src/drone/transit.rs).
    let m = fig3();
    for seed in [536, 231] {
        let o = replay(&m, seed);
        let s = broken(&o, "separation");
        assert!(s.is_empty(), "seed {seed}: {s:?}");
    }
}

#[test]
fn of_two_followers_launching_side_by_side_the_lower_goes_first() {
    // Fig. 3 seed 749: the seed put followers 4 and 7 13.4 m apart; both
    // were assigned at once, took off together and climbed side by side,
    // and 4's transit passed 7's climb 11.8 m off. A launch now waits
    // while another drone flies in the climb's air space, and of two
    // launching side by side the lower system id goes first
    // (src/drone/launch.rs).
    let o = replay(&fig3(), 749);
    let s = broken(&o, "separation");
    assert!(s.is_empty(), "{s:?}");
}

#[test]
fn a_leader_reset_in_its_climb_levels_off_while_another_climbs_past() {
    // Fig. 4 seed 321: leader 0's autopilot was reset by its watchdog
    // 6.6 m up in its takeoff; its companion asked for the climb again,
    // over where it was, and it crossed leader 2's takeoff circle at the
    // same height (7.7 m apart at 51.9 s). A climb asked for again in the
    // air now levels off while the launch hold holds it.
    let o = replay(&fig4(), 321);
    let s = broken(&o, "separation");
    assert!(s.is_empty(), "{s:?}");
}
