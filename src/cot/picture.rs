//! The operating picture: what a ground station knows of the fleet, as
//! one value ([`Picture`]) that the Cursor on Target feed
//! ([`super::event`]) and the live page ([`crate::serve`]) both draw;
//! [`super::watch::Watch`] builds it from the frames a ground station
//! hears. Plain data, serialised as the page's JSON.

use serde::Serialize;

use super::plan::Zone;
use crate::drone::Phase;

/// What kind of aircraft a vehicle's HEARTBEAT says it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Airframe {
    /// Fixed wing (and the VTOL types, which cruise on their wings).
    FixedWing,
    /// Multirotor or helicopter.
    Rotary,
    /// No HEARTBEAT heard yet.
    Unknown,
}

/// A drone's duty as its FW_STATUS says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Duty {
    /// Leads a coalition (a successor too).
    Leader,
    /// Holds, or flies to, a sector.
    Follower,
    /// A follower without a sector.
    Spare,
}

/// One vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Drone {
    /// MAVLink system id.
    pub system_id: u8,
    /// Its callsign on TAK and on the page ([`super::event::callsign`]).
    pub callsign: String,
    /// Its airframe.
    pub airframe: Airframe,
    /// Duty, once its companion reported.
    pub duty: Option<Duty>,
    /// Coalition it leads or belongs to.
    pub coalition: Option<usize>,
    /// Sector within the coalition.
    pub sector: Option<usize>,
    /// Mission phase.
    pub phase: Option<Phase>,
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Height above the WGS84 ellipsoid, metres.
    pub hae_m: f64,
    /// Height above home, metres.
    pub alt_rel_m: f64,
    /// Circular (horizontal) error, metres (1 sigma).
    pub ce_m: f64,
    /// Linear (vertical) error, metres.
    pub le_m: f64,
    /// Course over ground, degrees from north.
    pub course_deg: f64,
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Battery remaining, percent.
    pub battery_pct: Option<f64>,
    /// Flight time left, seconds (the companion's estimate).
    pub battery_s: Option<f64>,
    /// Simulated seconds since its last position.
    pub age_s: f64,
    /// Silent for [`super::watch::LOST_S`], or its companion reported it failed.
    pub lost: bool,
    /// Its last positions, oldest first, (lat, lon).
    pub track: Vec<(f64, f64)>,
    /// Sequence number of its last position (the CoT feed sends a drone
    /// only when this moved on).
    pub fix: u64,
}

/// One sector point and who observes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sector {
    /// Coalition.
    pub coalition: usize,
    /// Sector within it.
    pub sector: usize,
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// The follower orbiting it now (fresh, phase ORBITING).
    pub observer: Option<u8>,
}

/// Something an operator must not miss.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Alert {
    /// What kind.
    pub kind: AlertKind,
    /// One line for the operator.
    pub text: String,
    /// The vehicle it is about, if one.
    pub system_id: Option<u8>,
}

/// The kinds of [`Alert`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AlertKind {
    /// A sector that had an observer has none.
    SectorUncovered,
    /// Two airborne vehicles closer than the mission's separation.
    Separation,
    /// An airborne vehicle's battery near its return reserve.
    BatteryReserve,
    /// A vehicle silent for [`super::watch::LOST_S`], or failed.
    VehicleLost,
    /// A perimeter update that did not reach the fleet whole.
    PerimeterNotDelivered,
}

/// The summary's numbers.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Vehicles heard.
    pub drones: usize,
    /// Airborne and not lost.
    pub airborne: usize,
    /// Lost.
    pub lost: usize,
    /// Sectors with an observer.
    pub covered: usize,
    /// Sectors.
    pub sectors: usize,
    /// First time every sector had an observer, simulated seconds.
    pub full_coverage_s: Option<f64>,
    /// Closest approach of two airborne vehicles so far, metres.
    pub closest_m: Option<f64>,
    /// Perimeter updates received whole.
    pub perimeter_updates: u64,
}

/// The whole picture at one instant.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Picture {
    /// Seconds of the watch's clock: the fleet's simulated time in
    /// `firewatch run`, wall seconds since it started in `firewatch cot`.
    pub t_s: f64,
    /// The local frame's origin (lat, lon) the page draws in.
    pub origin: (f64, f64),
    /// Every vehicle heard, by system id.
    pub drones: Vec<Drone>,
    /// The fire perimeter: each polygon's exterior ring, (lat, lon).
    pub perimeter: Vec<Vec<(f64, f64)>>,
    /// Its last update number (0: as planned).
    pub perimeter_update: u32,
    /// Each coalition's zone.
    pub zones: Vec<Zone>,
    /// Each sector point.
    pub sectors: Vec<Sector>,
    /// Staging areas (where the vehicles took off), (lat, lon).
    pub staging: Vec<(f64, f64)>,
    /// Covered fraction over time, (simulated s, fraction), on every change.
    pub coverage: Vec<(f64, f64)>,
    /// The alerts now.
    pub alerts: Vec<Alert>,
    /// The numbers.
    pub summary: Summary,
}

/// A sector's name on the picture: the coalition's letter and the
/// sector's number from 1 (`A1`, `B3`).
pub fn sector_name(coalition: usize, sector: usize) -> String {
    format!("{}{}", coalition_name(coalition), sector + 1)
}

/// A coalition's letter (`A` for coalition 0; past `Z`, its number).
pub fn coalition_name(coalition: usize) -> String {
    match u8::try_from(coalition) {
        Ok(k) if k < 26 => char::from(b'A' + k).to_string(),
        _ => format!("K{coalition}"),
    }
}

/// Metres of error CoT writes for "unknown" (TAK's convention).
pub const UNKNOWN_ERROR_M: f64 = 9_999_999.0;
