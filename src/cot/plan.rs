//! What the mission planned, for the picture: the frame's origin, each
//! coalition's zone, each sector point, the fire as first reported, the
//! staging areas and the separation the fleet keeps. The runner knows it
//! from the placed instance; `firewatch cot --mission` builds it the same
//! way; without a mission the picture learns zones and sectors from the
//! companions' reports only.

use serde::Serialize;

use crate::coalition::Instance;
use crate::model::{GeoOrigin, Mission};

/// A coalition's zone: a circle round its centre.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Zone {
    /// Coalition.
    pub coalition: usize,
    /// Centre latitude, degrees (its leader's reported station once heard).
    pub lat: f64,
    /// Centre longitude, degrees.
    pub lon: f64,
    /// Radius, metres.
    pub radius_m: f64,
}

/// The planned picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Origin of the mission's local frame.
    pub origin: Option<GeoOrigin>,
    /// Zones, by coalition.
    pub zones: Vec<Zone>,
    /// Sector points: (coalition, sector, lat, lon).
    pub sectors: Vec<(usize, usize, f64, f64)>,
    /// The fire perimeter: exterior rings, (lat, lon).
    pub perimeter: Vec<Vec<(f64, f64)>>,
    /// Where the vehicles take off, (lat, lon).
    pub staging: Vec<(f64, f64)>,
    /// The separation the fleet keeps, metres (`fleet.separation_m`).
    pub separation_m: f64,
}

impl Default for Plan {
    /// No plan: the picture learns from the fleet, with the default
    /// separation.
    fn default() -> Plan {
        Plan {
            origin: None,
            zones: Vec::new(),
            sectors: Vec::new(),
            perimeter: Vec::new(),
            staging: Vec::new(),
            separation_m: crate::model::mission::FleetSection::default().separation_m,
        }
    }
}

/// Degrees to the degE7 the frames carry.
fn e7((lat, lon): (f64, f64)) -> (f64, f64) {
    let r = |x: f64| (x * 1e7).round() / 1e7;
    (r(lat), r(lon))
}

impl Plan {
    /// The plan of `mission` placed as `inst`.
    pub fn of(mission: &Mission, inst: &Instance) -> Plan {
        let origin = inst.scenario.origin;
        let wgs84 = |p| e7(origin.to_wgs84(p));
        let zones = inst
            .coalitions
            .iter()
            .map(|c| {
                let (lat, lon) = wgs84(c.centre);
                Zone {
                    coalition: c.id,
                    lat,
                    lon,
                    radius_m: c.radius_m,
                }
            })
            .collect();
        let sectors = inst
            .places()
            .iter()
            .map(|p| {
                let (lat, lon) = wgs84(p.pos);
                (p.coalition, p.sector, lat, lon)
            })
            .collect();
        let perimeter = inst
            .scenario
            .fire
            .to_perimeter(&origin)
            .0
            .iter()
            .map(|poly| poly.exterior().0.iter().map(|c| e7((c.y, c.x))).collect())
            .collect();
        let mut staging: Vec<(f64, f64)> = inst.followers().iter().map(|f| wgs84(f.pos)).collect();
        staging.push((origin.lat, origin.lon));
        Plan {
            origin: Some(origin),
            zones,
            sectors,
            perimeter,
            staging,
            separation_m: mission.fleet.separation_m,
        }
    }
}
