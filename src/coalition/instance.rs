//! One allocation problem: the placed coalitions with their sector points and
//! requirements, and the followers that could fill them.

use serde::{Deserialize, Serialize};

use super::placement::{place, Placement};
use super::sectors::{sector_points, SectorPoint};
use super::value::Requirement;
use crate::model::{FireZone, Follower, GeoOrigin, Mission, Scenario, Vec2};

/// One coalition: a leader's zone over the fire.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Coalition {
    /// Index (also the leader's index).
    pub id: usize,
    /// Centre of the zone, where the leader loiters.
    pub centre: Vec2,
    /// Radius of the zone, metres.
    pub radius_m: f64,
    /// Fraction of the zone over the fire.
    pub overlap: f64,
    /// Region priority announced in the proposal (percent of the zone on fire).
    pub priority: u8,
    /// `[P_k, R_k]` and the mission time.
    pub requirement: Requirement,
    /// One point per sector.
    pub sectors: Vec<SectorPoint>,
}

/// A place to fill: one sector of one coalition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Place {
    /// Coalition index.
    pub coalition: usize,
    /// Sector index within the coalition.
    pub sector: usize,
    /// The sector point.
    pub pos: Vec2,
}

/// A scenario with its coalitions placed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Instance {
    /// The drawn scenario.
    pub scenario: Scenario,
    /// The coalitions.
    pub coalitions: Vec<Coalition>,
    /// How the leaders were placed.
    pub placement: Placement,
    /// Observer orbit radius, metres.
    pub orbit_radius_m: f64,
}

impl Instance {
    /// Place the coalitions of `mission` over the fire of `scenario`.
    pub fn build(mission: &Mission, scenario: Scenario) -> Instance {
        let c = &mission.coalitions;
        let placement = place(
            &scenario.fire,
            scenario.field_m,
            c.count,
            c.radius_m,
            c.min_overlap,
        );
        let requirement = Requirement::from_mission(mission);
        let coalitions = placement
            .centres
            .iter()
            .zip(&placement.overlaps)
            .enumerate()
            .map(|(id, (centre, overlap))| Coalition {
                id,
                centre: *centre,
                radius_m: c.radius_m,
                overlap: *overlap,
                priority: (overlap * 100.0).round() as u8,
                requirement: requirement.clone(),
                sectors: sector_points(*centre, c.radius_m, c.sectors),
            })
            .collect();
        Instance {
            scenario,
            coalitions,
            placement,
            orbit_radius_m: c.orbit_radius_m,
        }
    }

    /// An instance whose coalitions are already placed at `centres`, over a
    /// fire that covers the whole square field of side `field_m`: synthetic
    /// studies, tests and benchmarks.
    #[allow(clippy::too_many_arguments)]
    pub fn placed(
        field_m: f64,
        origin: GeoOrigin,
        followers: Vec<Follower>,
        centres: &[Vec2],
        radius_m: f64,
        sectors: usize,
        requirement: Requirement,
        orbit_radius_m: f64,
    ) -> Instance {
        let coalitions: Vec<Coalition> = centres
            .iter()
            .enumerate()
            .map(|(id, centre)| Coalition {
                id,
                centre: *centre,
                radius_m,
                overlap: 1.0,
                priority: 100,
                requirement: requirement.clone(),
                sectors: sector_points(*centre, radius_m, sectors),
            })
            .collect();
        let placement = Placement {
            centres: centres.to_vec(),
            overlaps: vec![1.0; centres.len()],
            min_separation_m: 0.0,
            target: 0.0,
            moves: 0,
        };
        let corners = [
            (0.0, 0.0),
            (field_m, 0.0),
            (field_m, field_m),
            (0.0, field_m),
        ];
        let corners: Vec<Vec2> = corners.iter().map(|(x, y)| Vec2::new(*x, *y)).collect();
        let fire = FireZone::from_ring(&corners);
        let scenario = Scenario {
            seed: 0,
            field_m,
            origin,
            mission_time_s: requirement.mission_time_s,
            fire,
            followers,
        };
        Instance {
            scenario,
            coalitions,
            placement,
            orbit_radius_m,
        }
    }

    /// The problem as one drone sees it: the mission's coalitions (every drone
    /// derives them from the same fire report) and the followers it heard of.
    /// No fire or field: only the allocation is meaningful.
    pub fn of_view(coalitions: Vec<Coalition>, followers: Vec<Follower>) -> Instance {
        let placement = Placement {
            centres: coalitions.iter().map(|c| c.centre).collect(),
            overlaps: coalitions.iter().map(|c| c.overlap).collect(),
            min_separation_m: 0.0,
            target: 0.0,
            moves: 0,
        };
        let scenario = Scenario {
            seed: 0,
            field_m: 0.0,
            origin: GeoOrigin {
                lat: 0.0,
                lon: 0.0,
                alt_m: 0.0,
            },
            mission_time_s: coalitions
                .first()
                .map_or(0.0, |c| c.requirement.mission_time_s),
            fire: FireZone {
                area: geo::MultiPolygon::new(vec![]),
            },
            followers,
        };
        Instance {
            scenario,
            coalitions,
            placement,
            orbit_radius_m: 0.0,
        }
    }

    /// Draw scenario `seed` of `mission` and place its coalitions.
    pub fn generate(mission: &Mission, seed: u64) -> Instance {
        Instance::build(mission, Scenario::generate(mission, seed))
    }

    /// The followers.
    pub fn followers(&self) -> &[Follower] {
        &self.scenario.followers
    }

    /// Every place, coalition by coalition, sector by sector.
    pub fn places(&self) -> Vec<Place> {
        self.coalitions
            .iter()
            .flat_map(|c| {
                c.sectors.iter().map(move |s| Place {
                    coalition: c.id,
                    sector: s.sector,
                    pos: s.pos,
                })
            })
            .collect()
    }

    /// Index of a place in [`Instance::places`].
    pub fn place_index(&self, coalition: usize, sector: usize) -> usize {
        self.coalitions[..coalition]
            .iter()
            .map(|c| c.sectors.len())
            .sum::<usize>()
            + sector
    }

    /// True when follower `j` may join coalition `k`.
    pub fn eligible(&self, j: usize, k: usize) -> bool {
        let c = &self.coalitions[k];
        c.requirement
            .feasible(&self.scenario.followers[j], c.centre)
    }

    /// True when follower `j` may join at least one coalition.
    pub fn eligible_anywhere(&self, j: usize) -> bool {
        (0..self.coalitions.len()).any(|k| self.eligible(j, k))
    }

    /// Straight-line distance from follower `j`'s start to a place.
    pub fn distance(&self, j: usize, place: &Place) -> f64 {
        (place.pos - self.scenario.followers[j].pos).norm()
    }

    /// True when the mission needs extra resources (non-separable objective).
    pub fn has_resources(&self) -> bool {
        self.coalitions
            .iter()
            .any(|c| c.requirement.has_resources())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Fig. 3 mission over a 2 h watch: its followers' 15 to 30 min
    /// batteries hold no one the whole watch; with a 10 min shortest stint
    /// those that can fly to a coalition, hold it 10 min and fly home at
    /// ArduCopter's RTL speed with a quarter of their battery left are
    /// eligible.
    #[test]
    fn a_shortest_stint_makes_followers_eligible_for_a_watch_longer_than_their_batteries() {
        let text = include_str!("../../mission_configs/paper_fig3.toml")
            .replace("mission_time_s = 900", "mission_time_s = 7200");
        let path = std::path::Path::new("paper_fig3.toml");
        let eligible = |text: &str| {
            let m = Mission::parse(text, path).unwrap();
            let inst = Instance::generate(&m, m.mission.seed);
            let n = (0..inst.followers().len())
                .filter(|&j| inst.eligible_anywhere(j))
                .count();
            (n, inst)
        };
        let (none, _) = eligible(&text);
        assert_eq!(none, 0);
        let (some, inst) = eligible(&text.replace("[fleet]\n", "[fleet]\nmin_stint_s = 600\n"));
        // Eligible by the stint: properties met, transit, 600 s, the
        // flight home at 10 m/s at most and a quarter of the battery within
        // the battery.
        let expected = (0..inst.followers().len())
            .filter(|&j| {
                let f = &inst.followers()[j];
                inst.coalitions.iter().any(|c| {
                    let d = (c.centre - f.pos).norm();
                    c.requirement.properties_met(&f.identity.properties)
                        && d / f.speed_mps + 600.0 + d / f.speed_mps.min(10.0)
                            <= 0.75 * f.flight_time_s
                })
            })
            .count();
        assert!(
            some > 0 && some == expected,
            "{some} eligible, {expected} expected"
        );
    }
}
