//! `firewatch emulate --mission MISSION.toml`: the fleet of a mission file.
//! Instance order is the mission's: the C leaders first (instance k leads
//! coalition k, on the field's origin pad, 60 m apart going east), then the
//! followers on the stand-by pads the scenario draws from the mission's
//! seed, each with its own flight time. With a roster (`[[fleet.drones]]`,
//! leaders first then followers, in the validated numbering) every vehicle
//! stands at its entry's home (or its `emulated.at`, charged to its
//! `emulated.battery_pct`) with its entry's autopilot and endurance. Autopilots per role and the faults
//! come from the mission's `[fleet]` section; drones given a real endpoint
//! there (`fleet.endpoints`) are not emulated.

use super::{Profile, VehicleSpec};
use crate::model::mission::Autopilot;
use crate::model::{GeoOrigin, Mission, Scenario, Vec2};

/// Distance between leader pads, metres.
const LEADER_SPACING_M: f64 = 60.0;

/// The emulator profile of an autopilot.
pub fn profile_of(a: Autopilot) -> Profile {
    match a {
        Autopilot::Arducopter => Profile::Arducopter,
        Autopilot::Arduplane => Profile::Arduplane,
        Autopilot::Px4 => Profile::Px4,
    }
}

/// The vehicles of `mission` (leaders, then followers) for its scenario.
pub fn vehicles(mission: &Mission, scenario: &Scenario) -> Vec<VehicleSpec> {
    let origin = scenario.origin;
    let at = |p: Vec2| {
        let (lat, lon) = origin.to_wgs84(p);
        GeoOrigin {
            lat,
            lon,
            alt_m: origin.alt_m,
        }
    };
    let fleet = &mission.fleet;
    let real = fleet.real_endpoints();
    let c = mission.coalitions.count;
    // With a roster, each drone's autopilot and home are its entry's.
    let entry = |i: usize| fleet.roster_entry(i);
    let profile = |i: usize, default: Autopilot| {
        profile_of(entry(i).and_then(|d| d.autopilot).unwrap_or(default))
    };
    let home = |i: usize, pad: Vec2| match entry(i).and_then(|d| d.emulated_home()) {
        Some(h) => GeoOrigin {
            lat: h.lat,
            lon: h.lon,
            alt_m: origin.alt_m,
        },
        None => at(pad),
    };
    let leaders = (0..c).map(|k| VehicleSpec {
        instance: k,
        profile: profile(k, fleet.leader_autopilot),
        home: home(k, Vec2::new(LEADER_SPACING_M * k as f64, 0.0)),
        flight_time_s: entry(k).map_or(fleet.leader_flight_time_s, |d| d.endurance_s),
        charge: entry(k).map_or(1.0, |d| d.emulated_charge()),
        turnaround_s: fleet.turnaround_s,
    });
    let followers = scenario
        .followers
        .iter()
        .enumerate()
        .map(|(j, f)| VehicleSpec {
            instance: c + j,
            profile: profile(c + j, fleet.follower_autopilot),
            home: home(c + j, f.pos),
            flight_time_s: f.flight_time_s,
            charge: entry(c + j).map_or(1.0, |d| d.emulated_charge()),
            turnaround_s: fleet.turnaround_s,
        });
    leaders
        .chain(followers)
        .filter(|v| !real.contains_key(&v.instance))
        .collect()
}
