//! The fire of a mission as it grows (`[fire.spread]`): stepped
//! by the growth model ([`crate::model::growth`]) in steps of at most
//! [`GROWTH_STEP_S`], and every `fire.update_s` published to the fleet on
//! the swarm medium as the mapping flights of an incident would bring it:
//! FW_PERIMETER chunks signed with the fleet key from system
//! [`MAPPING_SYSID`], which every drone hears. Each update is recorded with
//! the fire's area and each coalition zone's overlap as its leader holds
//! it when the update goes out.

use serde::Serialize;

use crate::link::perimeter::{PublishError, Publisher};
use crate::link::signing::{Key, Timestamp};
use crate::model::growth::{self, Resolution, Spread};
use crate::model::{FireZone, GeoOrigin, Mission, Vec2};

/// Longest step of the growth model, simulated seconds.
pub const GROWTH_STEP_S: f64 = 30.0;

/// The system id the perimeter updates come from (a ground station's).
pub const MAPPING_SYSID: u8 = 255;

/// One perimeter update as published.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PerimeterRecord {
    /// Simulated time it went out, seconds.
    pub t_s: f64,
    /// Its update number.
    pub update: u32,
    /// Grown by the runner's fire model, or pushed by an operator.
    pub source: super::perimeters::Source,
    /// The fire's area then, square metres.
    pub area_m2: f64,
    /// Its vertices (closing vertices not counted).
    pub vertices: usize,
    /// FW_PERIMETER chunks it took.
    pub frames: usize,
    /// Grown: each coalition zone's overlap with the perimeter before this
    /// one (the mission's fire before the first), as the coalition's
    /// leader held the zone when this update went out: what the
    /// re-placement over that perimeter settled to. Pushed: each zone's
    /// overlap with this perimeter, the zones as their leaders held them
    /// when it was complete (before they moved for it).
    pub overlaps: Vec<f64>,
    /// System ids of the drones that said they hold it or a newer update
    /// (FW_PERIMETER_ACK), at the end of the run.
    pub held_by: Vec<u8>,
}

/// A growing fire and its publisher.
pub struct Growing {
    zone: FireZone,
    /// The fire of the last update (the mission's before the first).
    published: FireZone,
    spread: Spread,
    every_s: f64,
    grown_to_s: f64,
    /// When the next update goes out.
    pub next_s: f64,
    update: u32,
    publisher: Publisher,
    /// The updates published.
    pub records: Vec<PerimeterRecord>,
}

impl Growing {
    /// The fire of `mission` from `zone` at time 0, or `None` when it
    /// stands still (no `[fire.spread]`).
    pub fn new(mission: &Mission, zone: FireZone, key: Key) -> Option<Growing> {
        let spread = mission.fire.spread?.spread();
        let publisher = Publisher::new(key, MAPPING_SYSID).expect("a system id above 0");
        Some(Growing {
            published: zone.clone(),
            zone,
            spread,
            every_s: mission.fire.update_s,
            grown_to_s: 0.0,
            next_s: mission.fire.update_s,
            update: 0,
            publisher,
            records: Vec::new(),
        })
    }

    /// The fire now.
    pub fn zone(&self) -> &FireZone {
        &self.zone
    }

    /// Grow the fire to `now`.
    pub fn grow_to(&mut self, now: f64) {
        let res = Resolution::default();
        while self.grown_to_s < now - 1e-9 {
            let dt = (now - self.grown_to_s).min(GROWTH_STEP_S);
            self.zone = growth::step(&self.zone, &self.spread, dt, &res);
            self.grown_to_s += dt;
        }
    }

    /// The update due at `now`: the fire grown to it and its signed
    /// frames, stamped `stamp`; `zones` are the coalition zones (centre,
    /// radius) as their leaders hold them. The next one is due
    /// `fire.update_s` later.
    pub fn publish(
        &mut self,
        now: f64,
        origin: &GeoOrigin,
        stamp: Timestamp,
        zones: &[(Vec2, f64)],
    ) -> Result<Vec<Vec<u8>>, PublishError> {
        let overlaps = zones
            .iter()
            .map(|(c, r)| self.published.overlap(*c, *r))
            .collect();
        self.grow_to(now);
        self.published = self.zone.clone();
        self.next_s = now + self.every_s;
        self.update += 1;
        let made = self
            .publisher
            .frames(self.update, &self.zone.to_perimeter(origin), stamp)?;
        self.records.push(PerimeterRecord {
            t_s: now,
            update: self.update,
            source: super::perimeters::Source::Grown,
            held_by: Vec::new(),
            area_m2: self.zone.area_m2(),
            vertices: made.vertices,
            frames: made.frames.len(),
            overlaps,
        });
        Ok(made.frames)
    }
}
