//! What a companion reports about itself (FW_STATUS on the swarm link): its
//! role, coalition, sector and phase, with the vehicle's position and
//! battery, so that monitors and the mission runner see the whole fleet.

use serde::{Deserialize, Serialize};

use super::{Drone, Phase, Role};
use crate::autopilot::VehicleState;

/// A companion's report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// Role.
    pub role: Role,
    /// Coalition, if any.
    pub coalition: Option<usize>,
    /// Sector, if any.
    pub sector: Option<usize>,
    /// Phase.
    pub phase: Phase,
    /// Latitude, longitude (degrees) and altitude above home (metres).
    pub position: Option<(f64, f64, f64)>,
    /// Battery remaining, percent.
    pub battery_pct: Option<f64>,
    /// Flight time left on the battery, seconds (a follower's: its
    /// battery percentage of its full flight time, or its autopilot's
    /// estimate when less: [`VehicleState::flight_time_left_s`]).
    pub battery_s: Option<f64>,
    /// The coalition a follower leads as successor of its failed leader.
    pub leads: Option<usize>,
    /// Sector point or coalition centre, local metres.
    pub station: Option<(f64, f64)>,
}

impl Drone {
    /// The report of this drone, with its vehicle's state.
    pub fn status(&self, vehicle: &VehicleState) -> Status {
        let (coalition, sector, station) = match self.role() {
            Role::Leader(k) => (
                Some(k),
                None,
                self.coalition().map(|c| (c.centre.x, c.centre.y)),
            ),
            Role::Follower(_) => match self.station() {
                Some((l, s, p)) => (Some(l as usize), Some(s as usize), Some((p.x, p.y))),
                None => (None, None, None),
            },
        };
        Status {
            role: self.role(),
            coalition,
            sector,
            phase: self.phase(),
            position: vehicle
                .position
                .as_ref()
                .map(|p| (p.lat, p.lon, p.rel_alt_m)),
            battery_pct: vehicle.battery_pct,
            battery_s: self
                .endurance_s
                .and_then(|full| vehicle.flight_time_left_s(full)),
            leads: self.leads(),
            station,
        }
    }

    /// True when this drone covers its place: an orbiting follower.
    pub fn covering(&self) -> bool {
        self.phase() == Phase::Orbiting
    }
}
