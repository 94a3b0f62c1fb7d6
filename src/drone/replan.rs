//! Re-placement when the fire moves: a perimeter update heard on the swarm
//! link (FW_PERIMETER, numbered) moves the zones that no longer lie at least
//! `coalitions.min_overlap` over the fire, by the greedy displacement of
//! [`crate::coalition::placement::replace`] from where they are.
//!
//! Every drone computes it from the same perimeter and the zones it already
//! knows (every drone derives every coalition from the fire report), so
//! leaders and members agree on the moved sector points without a message,
//! and no leader talks to another. A leader flies its loiter to the moved
//! centre; a member flies to its moved sector point in its own orbit band
//! (no other drone orbits there) and orbits it again; a station assigned
//! later takes the point of the moved zone whatever point the Assign
//! carried (a recruitment round built before the update). An update not
//! newer than the last applied one changes nothing.

use super::{Drone, Phase, Role};
use crate::autopilot::Intent;
use crate::coalition::placement;
use crate::coalition::protocol::messages::Assign;
use crate::coalition::sectors::sector_points;
use crate::model::{FireZone, Vec2};

/// What a drone needs to re-place the zones, and the last update applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Replan {
    /// Side of the mission's field, metres (zones stay inside it).
    pub field_m: f64,
    /// `coalitions.min_overlap`.
    pub target: f64,
    /// The number of the last perimeter applied.
    pub update: Option<u32>,
}

/// What a perimeter update did to the zones.
#[derive(Debug, Clone, PartialEq)]
pub struct Replaced {
    /// The coalitions whose zone moved.
    pub moved: Vec<usize>,
    /// Each zone's overlap with the new fire, after the walk.
    pub overlaps: Vec<f64>,
}

impl Drone {
    /// A perimeter update `update` (the fire in local metres): re-place the
    /// zones below the overlap and fly what moved (see the module). `None`
    /// when the update is not newer than the last one applied.
    pub fn handle_perimeter(&mut self, update: u32, fire: &FireZone) -> Option<Replaced> {
        if self.replan.update.is_some_and(|u| update <= u) {
            return None;
        }
        self.replan.update = Some(update);
        let radius = self.coalitions.first()?.radius_m;
        let centres: Vec<Vec2> = self.coalitions.iter().map(|c| c.centre).collect();
        let p = placement::replace(
            fire,
            self.replan.field_m,
            &centres,
            radius,
            self.replan.target,
        );
        let mut moved = Vec::new();
        for (co, (centre, overlap)) in self
            .coalitions
            .iter_mut()
            .zip(p.centres.iter().zip(&p.overlaps))
        {
            co.overlap = *overlap;
            co.priority = (overlap * 100.0).round() as u8;
            if co.centre != *centre {
                co.centre = *centre;
                co.sectors = sector_points(*centre, co.radius_m, co.sectors.len());
                moved.push(co.id);
            }
        }
        if let Some(own) = &mut self.coalition {
            if let Some(now) = self.coalitions.get(own.id) {
                own.centre = now.centre;
                own.sectors = now.sectors.clone();
                own.overlap = now.overlap;
                own.priority = now.priority;
            }
        }
        tracing::info!(update, moved = ?moved, "perimeter update");
        self.fly_moved(&moved);
        Some(Replaced {
            moved,
            overlaps: p.overlaps,
        })
    }

    /// The last perimeter update applied.
    pub fn perimeter_update(&self) -> Option<u32> {
        self.replan.update
    }

    /// A station at the sector point of its zone as this drone knows it
    /// once a perimeter moved the zones (the Assign's point before).
    pub(super) fn placed_station(&self, a: Assign) -> Assign {
        if self.replan.update.is_none() {
            return a;
        }
        let point = self
            .coalitions
            .get(a.leader as usize)
            .and_then(|c| c.sectors.get(a.sector as usize));
        match point {
            Some(p) => Assign {
                x_m: p.pos.x as f32,
                y_m: p.pos.y as f32,
                ..a
            },
            None => a,
        }
    }

    fn fly_moved(&mut self, moved: &[usize]) {
        match self.role {
            Role::Leader(_) => {
                let mine = self
                    .coalition
                    .as_ref()
                    .is_some_and(|c| moved.contains(&c.id));
                if mine && self.airborne && self.phase != Phase::Returning {
                    self.intents.extend(self.station_intent());
                }
            }
            Role::Follower(_) => {
                let Some(a) = self.station else { return };
                if !moved.contains(&(a.leader as usize)) {
                    return;
                }
                let a = self.placed_station(a);
                self.station = Some(a);
                if !self.airborne || !matches!(self.phase, Phase::Transit | Phase::Orbiting) {
                    return;
                }
                let alt_m = if self.in_relief_band {
                    self.relief_alt_m(&a)
                } else {
                    self.station_alt_m(&a)
                };
                let (lat, lon) = self.origin.to_wgs84(Vec2::new(a.x_m as f64, a.y_m as f64));
                self.phase = Phase::Transit;
                self.intents.push(Intent::GoTo {
                    lat,
                    lon,
                    alt_m,
                    speed_mps: self.transit_speed.unwrap_or(self.flight.orbit_speed_mps),
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coalition::instance::Instance;
    use crate::model::Mission;

    fn instance() -> Instance {
        let text = include_str!("../../tests/missions/gcs_small.toml");
        let mission = Mission::parse(text, std::path::Path::new("gcs_small.toml")).unwrap();
        Instance::generate(&mission, mission.mission.seed)
    }

    /// The mission's fire moved 250 to 500 m in a compass direction that
    /// leaves zone `k` below the overlap.
    fn fire_leaving(inst: &Instance, k: usize) -> FireZone {
        let c = &inst.coalitions[k];
        for d in [100.0, 150.0, 200.0, 250.0] {
            for dir in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                let fire = inst
                    .scenario
                    .fire
                    .translated(Vec2::new(dir.0 * d * 2.0, dir.1 * d * 2.0));
                let (lo, hi) = fire.bounds();
                let inside = lo.x >= 0.0 && lo.y >= 0.0 && hi.x <= 2_000.0 && hi.y <= 2_000.0;
                if inside && fire.overlap(c.centre, c.radius_m) < inst.placement.target - 0.05 {
                    return fire;
                }
            }
        }
        panic!("no move of the fire leaves zone {k}");
    }

    #[test]
    fn a_member_flies_to_its_moved_sector_point_in_its_band_and_an_old_update_changes_nothing() {
        let inst = instance();
        let mut d = Drone::follower_at_station(Phase::Orbiting, true);
        let band = d.station_alt_m(&d.station.unwrap());
        let fire = fire_leaving(&inst, 0);
        let r = d.handle_perimeter(7, &fire).expect("a newer update");
        assert!(r.moved.contains(&0), "{r:?}");
        assert!(
            r.overlaps
                .iter()
                .all(|o| *o >= inst.placement.target - 1e-9),
            "{r:?}"
        );
        let point = d.coalitions[0].sectors[1].pos;
        assert_ne!(point, inst.coalitions[0].sectors[1].pos);
        let a = d.station.unwrap();
        assert_eq!((a.x_m, a.y_m), (point.x as f32, point.y as f32));
        assert_eq!(d.phase, Phase::Transit);
        let (lat, lon) = d.origin.to_wgs84(Vec2::new(a.x_m as f64, a.y_m as f64));
        match d.poll_intent() {
            Some(Intent::GoTo {
                lat: la,
                lon: lo,
                alt_m,
                ..
            }) => {
                assert_eq!((la, lo), (lat, lon));
                assert_eq!(alt_m, band);
            }
            other => panic!("{other:?}"),
        }
        // Same or older numbers are not news.
        let back = inst.scenario.fire.clone();
        assert!(d.handle_perimeter(7, &back).is_none());
        assert!(d.handle_perimeter(3, &back).is_none());
        assert_eq!(d.coalitions[0].sectors[1].pos, point);
        assert_eq!(d.perimeter_update(), Some(7));
    }

    #[test]
    fn a_leader_loiters_over_its_moved_centre_and_a_zone_still_over_the_fire_stays() {
        let inst = instance();
        let mut d = Drone::new(
            Role::Leader(0),
            &inst,
            crate::coalition::protocol::Timing::from_section(&Default::default()),
            super::super::Flight::defaults(),
            crate::coalition::protocol::Time(0),
        );
        while d.poll_intent().is_some() {}
        d.airborne = true;
        d.phase = Phase::Loitering;
        // The same fire: no zone below the overlap, nothing moves.
        let same = inst.scenario.fire.clone();
        let r = d.handle_perimeter(1, &same).unwrap();
        assert!(r.moved.is_empty(), "{r:?}");
        assert!(d.poll_intent().is_none());
        let fire = fire_leaving(&inst, 0);
        let r = d.handle_perimeter(2, &fire).unwrap();
        assert!(r.moved.contains(&0), "{r:?}");
        let centre = d.coalition().unwrap().centre;
        assert_ne!(centre, inst.coalitions[0].centre);
        let (lat, lon) = d.origin.to_wgs84(centre);
        match d.poll_intent() {
            Some(Intent::Loiter {
                lat: la, lon: lo, ..
            }) => assert_eq!((la, lo), (lat, lon)),
            other => panic!("{other:?}"),
        }
    }
}
