//! The drones of a scenario and their identity vectors `I = [p, r]`.

use serde::{Deserialize, Serialize};

use super::geometry::Vec2;

/// The identity vector of a follower (paper section III): properties `p >= 0`
/// and extra resources `r >= 0`. The battery is always the first resource and
/// is kept as flight time on [`Follower`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Identity {
    /// Properties, in the mission's `followers.properties` order.
    pub properties: Vec<f64>,
    /// Extra resources, in the mission's `followers.resources` order; a
    /// non-consumable resource is 1 when carried.
    pub resources: Vec<f64>,
}

/// A rotary observer drone waiting on its stand-by pad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Follower {
    /// Index in the fleet (its MAVLink system id is assigned by the runner).
    pub id: usize,
    /// Start position in the local frame.
    pub pos: Vec2,
    /// Cruise ground speed, m/s.
    pub speed_mps: f64,
    /// Flight time on its current battery, seconds.
    pub flight_time_s: f64,
    /// Properties and extra resources.
    pub identity: Identity,
}

impl Follower {
    /// Flight time to a point at cruise speed, seconds.
    pub fn transit_s(&self, to: Vec2) -> f64 {
        (to - self.pos).norm() / self.speed_mps
    }
}
