//! One random scenario drawn from a mission and a seed: the fire zone and the
//! followers on their stand-by pads. Same mission and seed, same scenario.
//! With a roster (`[[fleet.drones]]`) the followers are the roster's, where
//! their homes are; a follower with an endpoint and no home starts at the
//! field's origin until its autopilot reports where it is.

use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::fire::FireZone;
use super::fleet::{Follower, Identity};
use super::geometry::{GeoOrigin, Vec2};
use super::mission::{Mission, ResourceKind};

/// A drawn scenario.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Scenario {
    /// Seed it was drawn from.
    pub seed: u64,
    /// Side of the field, metres.
    pub field_m: f64,
    /// WGS84 origin of the local frame.
    pub origin: GeoOrigin,
    /// Observation time each member must spend on station, seconds.
    pub mission_time_s: f64,
    /// The fire.
    pub fire: FireZone,
    /// The followers.
    pub followers: Vec<Follower>,
}

impl Scenario {
    /// Draw the scenario of `seed`.
    pub fn generate(mission: &Mission, seed: u64) -> Scenario {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
        let field = mission.area.size_m;
        let f = &mission.fire;
        let fire = match (&mission.area.perimeter, f.mean_radius_m) {
            (Some(p), _) => FireZone::from_perimeter(p, &mission.area.origin),
            (None, r) => FireZone::random(
                &mut rng,
                field,
                f.vertices,
                r.unwrap_or(field / 4.0),
                f.irregularity,
            ),
        };
        let fl = &mission.followers;
        if !mission.fleet.drones.is_empty() {
            let followers = roster_followers(mission);
            return Scenario {
                seed,
                field_m: field,
                origin: mission.area.origin,
                mission_time_s: mission.mission.mission_time_s,
                fire,
                followers,
            };
        }
        let followers = (0..fl.count)
            .map(|id| {
                // Values travel as f32 in the swarm messages: draw them at that
                // precision so that every party computes the same distances.
                let pos = Vec2::new(
                    q(rng.random_range(0.0..=field)),
                    q(rng.random_range(0.0..=field)),
                );
                let speed_mps = q(fl.speed_mps.sample(&mut rng));
                let flight_time_s = q(fl.flight_time_s.sample(&mut rng));
                let properties = fl
                    .properties
                    .iter()
                    .map(|p| {
                        let v = p.range.sample(&mut rng);
                        q(if p.integer { v.round() } else { v })
                    })
                    .collect();
                let resources = fl
                    .resources
                    .iter()
                    .map(|r| match r.kind {
                        ResourceKind::Consumable => {
                            q(r.range.map(|u| u.sample(&mut rng)).unwrap_or(0.0))
                        }
                        ResourceKind::NonConsumable => {
                            f64::from(u8::from(rng.random_bool(r.probability.unwrap_or(0.0))))
                        }
                    })
                    .collect();
                Follower {
                    id,
                    pos,
                    speed_mps,
                    flight_time_s,
                    identity: Identity {
                        properties,
                        resources,
                    },
                }
            })
            .collect();
        Scenario {
            seed,
            field_m: field,
            origin: mission.area.origin,
            mission_time_s: mission.mission.mission_time_s,
            fire,
            followers,
        }
    }
}

/// The followers of the mission's roster, where their homes are, with
/// their own speed, endurance, properties and resources (a resource the
/// entry leaves out is 0).
fn roster_followers(mission: &Mission) -> Vec<Follower> {
    let origin = mission.area.origin;
    let fl = &mission.followers;
    mission
        .fleet
        .roster_followers()
        .enumerate()
        .map(|(id, d)| {
            let pos = d
                .home
                .map(|h| origin.to_local(h.lat, h.lon))
                .unwrap_or_else(|| Vec2::new(0.0, 0.0));
            Follower {
                id,
                pos: Vec2::new(q(pos.x), q(pos.y)),
                speed_mps: q(d.speed_mps.unwrap_or(0.0)),
                flight_time_s: q(d.endurance_s),
                identity: Identity {
                    properties: fl
                        .properties
                        .iter()
                        .map(|p| q(d.properties.get(&p.name).copied().unwrap_or(0.0)))
                        .collect(),
                    resources: fl
                        .resources
                        .iter()
                        .map(|r| q(d.resources.get(&r.name).copied().unwrap_or(0.0)))
                        .collect(),
                },
            }
        })
        .collect()
}

/// Round to the nearest f32, the precision of the swarm messages.
fn q(x: f64) -> f64 {
    x as f32 as f64
}
