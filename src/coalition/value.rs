//! Requirements `[P_k, R_k]`, feasibility of a follower for a coalition, and
//! the coalition value `v(C_k) = sum_l gamma(sum_j r_j^l / R_k^l)`.
//!
//! The battery is the resource every follower has. The paper shows that with
//! the battery as the only resource, maximising `v` amounts to minimising the
//! distance of the members to their places; with the penalty `L -> infinity`
//! for an unfilled place, the objective of every method is lexicographic:
//! first the most places filled, then the best `sum_l gamma` over the extra
//! resources of the mission, then the least total distance ([`Score`]).

use serde::{Deserialize, Serialize};

use crate::model::mission::Mission;
use crate::model::{Follower, Vec2};

/// The share of a follower's full flight time it keeps when it comes home
/// from a stint, beyond its flight home: above the autopilots'
/// low-battery failsafes (ArduCopter's BATT_LOW_MAH or BATT_LOW_TIMER set
/// by the mission, PX4's BAT_LOW_THR 15 %; the emulator's 20 %). A member
/// leaves its sector with this much besides its flight home
/// (`drone::replace`), and a follower is eligible for a stint only if it
/// can fly out, hold the stint and come home with it.
pub const RETURN_RESERVE: f64 = 0.25;

/// Penalty of an insufficient resource (`gamma(x) = -L` for `x < 1`).
pub const PENALTY_L: f64 = 1e6;

/// The paper's `gamma`: `-L` when the resource is insufficient, `-x` (the
/// over-provisioning) when it is enough.
///
/// The paper writes `x <= 1` for the insufficient case; since its constraint
/// (1) calls `sum r >= R` sufficient, exactly enough (`x = 1`) counts as
/// sufficient here.
pub fn gamma(x: f64) -> f64 {
    if x < 1.0 - 1e-12 {
        -PENALTY_L
    } else {
        -x
    }
}

/// What a coalition region needs.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Requirement {
    /// `P_k`: element-wise maximum of the tasks' property needs.
    pub properties: Vec<f64>,
    /// `R_k`: sum of the tasks' extra-resource needs (0 = not needed).
    pub resources: Vec<f64>,
    /// The mission's time on station, seconds (what is left of it, for a
    /// replacement).
    pub mission_time_s: f64,
    /// The shortest stint a member must be able to hold, seconds
    /// (`fleet.min_stint_s`): with it a follower that cannot stay the whole
    /// mission is still eligible, relieved when its battery runs low; none:
    /// the paper's rule, the whole mission.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_stint_s: Option<f64>,
    /// In a watch of stints, the speed of the followers' return to launch
    /// (`fleet.follower_autopilot`'s, [`Autopilot::return_speed_mps`]),
    /// m/s: a follower's flight home is reckoned at it or at its cruise
    /// speed, whichever is lower; none: at its cruise speed.
    ///
    /// [`Autopilot::return_speed_mps`]: crate::model::mission::Autopilot::return_speed_mps
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub return_speed_mps: Option<f64>,
}

impl Requirement {
    /// The requirement of every coalition of a mission.
    pub fn from_mission(mission: &Mission) -> Requirement {
        let props = mission.property_names();
        let res = mission.resource_names();
        let mut properties = vec![0.0f64; props.len()];
        let mut resources = vec![0.0; res.len()];
        for task in &mission.coalitions.tasks {
            for (i, name) in props.iter().enumerate() {
                if let Some(v) = task.properties.get(name) {
                    properties[i] = properties[i].max(*v);
                }
            }
            for (i, name) in res.iter().enumerate() {
                if let Some(v) = task.resources.get(name) {
                    resources[i] += *v;
                }
            }
        }
        Requirement {
            properties,
            resources,
            mission_time_s: mission.mission.mission_time_s,
            min_stint_s: mission.fleet.min_stint_s,
            return_speed_mps: mission
                .fleet
                .min_stint_s
                .map(|_| mission.fleet.follower_autopilot.return_speed_mps()),
        }
    }

    /// True when the follower's properties meet `P_k` element-wise.
    pub fn properties_met(&self, properties: &[f64]) -> bool {
        self.properties
            .iter()
            .enumerate()
            .all(|(i, need)| properties.get(i).copied().unwrap_or(0.0) >= *need)
    }

    /// The time on station a member must be able to hold, seconds: the
    /// mission's (the paper's rule), or the shortest stint when that is
    /// shorter.
    pub fn on_station_s(&self) -> f64 {
        self.min_stint_s
            .map_or(self.mission_time_s, |s| s.min(self.mission_time_s))
    }

    /// True when the follower can fly to `centre` and still stay on station
    /// for [`Requirement::on_station_s`] (the paper's `d_jk <= D`: the whole
    /// mission); in a watch of stints, and then fly home and land with
    /// [`RETURN_RESERVE`] of its flight time left.
    pub fn reachable(&self, pos: Vec2, speed_mps: f64, flight_time_s: f64, centre: Vec2) -> bool {
        let d = (centre - pos).norm();
        let out_s = d / speed_mps;
        match self.min_stint_s {
            None => out_s + self.on_station_s() <= flight_time_s,
            Some(_) => {
                out_s
                    + self.on_station_s()
                    + self.home_s(d, speed_mps)
                    + RETURN_RESERVE * flight_time_s
                    <= flight_time_s
            }
        }
    }

    /// Seconds a follower cruising at `speed_mps` needs to fly `d_m`
    /// home: at [`Requirement::return_speed_mps`] or its cruise speed,
    /// whichever is lower.
    pub fn home_s(&self, d_m: f64, speed_mps: f64) -> f64 {
        let mps = self
            .return_speed_mps
            .map_or(speed_mps, |r| r.min(speed_mps));
        d_m / mps.max(0.1)
    }

    /// Feasibility of a follower for a coalition centred at `centre`.
    pub fn feasible(&self, f: &Follower, centre: Vec2) -> bool {
        self.properties_met(&f.identity.properties)
            && self.reachable(f.pos, f.speed_mps, f.flight_time_s, centre)
    }

    /// True when the mission needs any extra resource: the objective is then
    /// not separable per place and needs the MILP.
    pub fn has_resources(&self) -> bool {
        self.resources.iter().any(|r| *r > 0.0)
    }

    /// `sum_l gamma(sum_j r_j^l / R_k^l)` over the extra resources needed.
    pub fn resource_value<'a>(&self, members: impl Iterator<Item = &'a Follower> + Clone) -> f64 {
        self.resources
            .iter()
            .enumerate()
            .filter(|(_, need)| **need > 0.0)
            .map(|(l, need)| {
                let have: f64 = members
                    .clone()
                    .map(|f| f.identity.resources.get(l).copied().unwrap_or(0.0))
                    .sum();
                gamma(have / need)
            })
            .sum()
    }
}

/// The lexicographic objective of an allocation (larger is better).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Places filled.
    pub filled: usize,
    /// `sum_k sum_l gamma(..)` over the extra resources (0 when none).
    pub resource_value: f64,
    /// Total straight-line distance from the members' starts to their places.
    pub distance_m: f64,
}

impl Score {
    /// True when `self` is at least as good as `other` up to `tol` metres.
    pub fn at_least(&self, other: &Score, tol: f64) -> bool {
        if self.filled != other.filled {
            return self.filled > other.filled;
        }
        if (self.resource_value - other.resource_value).abs() > 1e-6 {
            return self.resource_value > other.resource_value;
        }
        self.distance_m <= other.distance_m + tol
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_penalises_shortage_harshly_and_surplus_linearly() {
        assert_eq!(gamma(0.5), -PENALTY_L);
        assert_eq!(gamma(1.0), -1.0);
        assert_eq!(gamma(2.5), -2.5);
    }

    #[test]
    fn reachability_is_transit_plus_mission_within_flight_time() {
        let mut r = Requirement {
            properties: vec![],
            resources: vec![],
            mission_time_s: 900.0,
            min_stint_s: None,
            return_speed_mps: None,
        };
        let at = Vec2::new(0.0, 0.0);
        // 3000 m at 10 m/s is 300 s; 300 + 900 = 1200.
        assert!(r.reachable(at, 10.0, 1200.0, Vec2::new(3000.0, 0.0)));
        assert!(!r.reachable(at, 10.0, 1199.0, Vec2::new(3000.0, 0.0)));
        // A 10-minute stint: 300 s out, 600 s on station, 300 s home and a
        // quarter of the battery kept: 1200 / 0.75 = 1600 s suffice.
        r.min_stint_s = Some(600.0);
        assert_eq!(r.on_station_s(), 600.0);
        assert!(r.reachable(at, 10.0, 1600.0, Vec2::new(3000.0, 0.0)));
        assert!(!r.reachable(at, 10.0, 1599.0, Vec2::new(3000.0, 0.0)));
        // Home at a return speed of 5 m/s takes 600 s: 1500 / 0.75 = 2000 s.
        r.return_speed_mps = Some(5.0);
        assert!(r.reachable(at, 10.0, 2000.0, Vec2::new(3000.0, 0.0)));
        assert!(!r.reachable(at, 10.0, 1999.0, Vec2::new(3000.0, 0.0)));
        // A stint longer than what is left of the mission asks for the rest.
        r.mission_time_s = 100.0;
        assert_eq!(r.on_station_s(), 100.0);
    }

    #[test]
    fn scores_compare_filled_first_then_distance() {
        let a = Score {
            filled: 6,
            resource_value: 0.0,
            distance_m: 9000.0,
        };
        let b = Score {
            filled: 5,
            resource_value: 0.0,
            distance_m: 100.0,
        };
        assert!(a.at_least(&b, 0.0) && !b.at_least(&a, 0.0));
        let c = Score {
            filled: 6,
            resource_value: 0.0,
            distance_m: 8000.0,
        };
        assert!(c.at_least(&a, 0.0) && !a.at_least(&c, 0.0));
    }
}
