//! The fleet as it is: `[[fleet.drones]]`, one entry per drone, instead of
//! pads and identities drawn from the mission's seed.
//!
//! ```toml
//! [[fleet.drones]]
//! sysid = 4
//! role = "follower"
//! autopilot = "arducopter"             # emulated; or endpoint = "tcpout:..."
//! home = { lat = 35.2791, lon = -111.6930 }
//! speed_mps = 8
//! endurance_s = 1500                   # flight time on a full battery
//! properties = { camera_class = 2, max_altitude_m = 120 }
//! # rehearsal only: the emulated vehicle stands elsewhere, part-charged
//! emulated = { at = { lat = 35.2791, lon = -111.6710 }, battery_pct = 40 }
//! ```
//!
//! The roster is the crew's word for where a drone is and what it can
//! do; each companion negotiates with what its autopilot reports
//! (position, battery). `emulated` makes the two differ on purpose, to
//! rehearse a fleet that is not where the roster says.
//!
//! Numbering: the swarm numbers the C leaders 1..=C and the followers
//! C+1..; the roster's leaders, in file order, lead coalitions 0..C and must
//! carry system ids 1..=C, its followers system ids C+1.. in file order
//! (set `SYSID_THISMAV` / `MAV_SYS_ID` on the vehicles to match).
//! With a roster, `[followers]` gives the count and the property names in
//! identity order; its ranges are not drawn.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{Autopilot, FollowerSection};

/// A drone's role in the roster.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RosterRole {
    /// A fixed-wing coalition leader.
    Leader,
    /// A rotary observer.
    Follower,
}

/// Where a drone starts: latitude and longitude in degrees (WGS84).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Home {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
}

/// How an emulated vehicle differs from its roster entry (rehearsals).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Emulated {
    /// Where the emulated vehicle really stands (default: the entry's home).
    #[serde(default)]
    pub at: Option<Home>,
    /// Its battery's charge at start, percent (default 100).
    #[serde(default)]
    pub battery_pct: Option<f64>,
}

/// One `[[fleet.drones]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RosterDrone {
    /// MAVLink system id of the vehicle.
    pub sysid: u8,
    /// Leader or follower.
    pub role: RosterRole,
    /// Emulated autopilot profile (default: the fleet's for the role).
    #[serde(default)]
    pub autopilot: Option<Autopilot>,
    /// A real autopilot's endpoint for its companion (mavlink address
    /// syntax); the drone is then not emulated.
    #[serde(default)]
    pub endpoint: Option<String>,
    /// Where the vehicle stands (the emulator puts it there).
    #[serde(default)]
    pub home: Option<Home>,
    /// Cruise ground speed, m/s (followers).
    #[serde(default)]
    pub speed_mps: Option<f64>,
    /// Flight time on a full battery, seconds.
    pub endurance_s: f64,
    /// Properties by name (followers): every name of `[followers]`.
    #[serde(default)]
    pub properties: BTreeMap<String, f64>,
    /// Extra resources by name (followers); a missing one is 0.
    #[serde(default)]
    pub resources: BTreeMap<String, f64>,
    /// The emulated vehicle's start, when it is not as the entry says.
    #[serde(default)]
    pub emulated: Option<Emulated>,
}

impl RosterDrone {
    /// Where the emulated vehicle boots: `emulated.at`, else `home`.
    pub fn emulated_home(&self) -> Option<Home> {
        self.emulated.and_then(|e| e.at).or(self.home)
    }

    /// The emulated battery's charge at start, 0..=1.
    pub fn emulated_charge(&self) -> f64 {
        self.emulated
            .and_then(|e| e.battery_pct)
            .map_or(1.0, |p| p / 100.0)
    }
}

/// `Err` with the reason when `h` is not a place on Earth.
fn check_home(h: Home) -> Result<(), String> {
    if h.lat.abs() <= 90.0 && h.lon.abs() <= 180.0 {
        return Ok(());
    }
    let hint = if h.lat.abs() > 90.0 && h.lon.abs() <= 90.0 {
        ": latitude and longitude look swapped"
    } else {
        ""
    };
    Err(format!(
        "lat {} lon {} is not on Earth (|lat| <= 90, |lon| <= 180){hint}",
        h.lat, h.lon
    ))
}

/// Check a roster against the mission's `c` coalitions and followers;
/// `Err((field, message))` with the field as `fleet.drones[i].key`.
pub(super) fn validate(
    drones: &[RosterDrone],
    c: usize,
    followers: &FollowerSection,
) -> Result<(), (String, String)> {
    if drones.is_empty() {
        return Ok(());
    }
    let at = |i: usize, key: &str| format!("fleet.drones[{i}].{key}");
    let leaders = drones
        .iter()
        .filter(|d| d.role == RosterRole::Leader)
        .count();
    let n = drones.len() - leaders;
    if leaders != c {
        return Err((
            "fleet.drones".into(),
            format!("the roster has {leaders} leaders for coalitions.count = {c}: one leader per coalition"),
        ));
    }
    if n != followers.count {
        return Err((
            "followers.count".into(),
            format!(
                "the roster has {n} followers; followers.count says {}",
                followers.count
            ),
        ));
    }
    let (mut k, mut j) = (0usize, 0usize);
    for (i, d) in drones.iter().enumerate() {
        let (expected, what) = match d.role {
            RosterRole::Leader => {
                k += 1;
                (k, format!("leader {} (coalition {})", k - 1, k - 1))
            }
            RosterRole::Follower => {
                j += 1;
                (c + j, format!("follower {}", j - 1))
            }
        };
        if usize::from(d.sysid) != expected {
            return Err((
                at(i, "sysid"),
                format!(
                    "drone {i} is {what}: the swarm numbers leaders 1..={c} then followers in file order, so its system id must be {expected}, got {}",
                    d.sysid
                ),
            ));
        }
        if let Some(e) = &d.endpoint {
            if !super::fleet::ENDPOINT_PREFIXES
                .iter()
                .any(|p| e.starts_with(p))
            {
                return Err((
                    at(i, "endpoint"),
                    format!(
                        "\"{e}\": expected one of {}",
                        super::fleet::ENDPOINT_PREFIXES.join(" ")
                    ),
                ));
            }
        } else {
            match d.home {
                None => {
                    return Err((
                        at(i, "home"),
                        "an emulated drone needs its home { lat, lon } (or an endpoint for a real autopilot)".into(),
                    ))
                }
                Some(h) => check_home(h).map_err(|e| (at(i, "home"), e))?,
            }
        }
        if let Some(e) = d.emulated {
            if d.endpoint.is_some() {
                return Err((
                    at(i, "emulated"),
                    "a drone with an endpoint is a real autopilot: it has no emulated start".into(),
                ));
            }
            if let Some(h) = e.at {
                check_home(h).map_err(|m| (at(i, "emulated.at"), m))?;
            }
            if let Some(p) = e.battery_pct {
                if !(p.is_finite() && p > 0.0 && p <= 100.0) {
                    return Err((
                        at(i, "emulated.battery_pct"),
                        format!("must be in (0, 100] percent, got {p}"),
                    ));
                }
            }
        }
        if !(d.endurance_s.is_finite() && d.endurance_s > 0.0) {
            return Err((
                at(i, "endurance_s"),
                format!("must be > 0 seconds, got {}", d.endurance_s),
            ));
        }
        if d.role == RosterRole::Leader {
            continue;
        }
        match d.speed_mps {
            Some(v) if v.is_finite() && v > 0.0 => {}
            Some(v) => return Err((at(i, "speed_mps"), format!("must be > 0, got {v}"))),
            None => {
                return Err((
                    at(i, "speed_mps"),
                    "a follower needs its cruise speed, m/s".into(),
                ))
            }
        }
        for p in &followers.properties {
            match d.properties.get(&p.name) {
                Some(v) if v.is_finite() && *v >= 0.0 => {}
                Some(v) => {
                    return Err((
                        at(i, "properties"),
                        format!("{} must be >= 0, got {v}", p.name),
                    ))
                }
                None => {
                    return Err((
                        at(i, "properties"),
                        format!(
                            "missing {} (every follower gives each property of [followers])",
                            p.name
                        ),
                    ))
                }
            }
        }
        let names = |v: &[String]| v.join(", ");
        if let Some(u) = d
            .properties
            .keys()
            .find(|k| !followers.properties.iter().any(|p| &&p.name == k))
        {
            let known: Vec<String> = followers
                .properties
                .iter()
                .map(|p| p.name.clone())
                .collect();
            return Err((
                at(i, "properties"),
                format!("unknown property {u}; [followers] names {}", names(&known)),
            ));
        }
        if let Some(u) = d
            .resources
            .keys()
            .find(|k| !followers.resources.iter().any(|r| &&r.name == k))
        {
            let known: Vec<String> = followers.resources.iter().map(|r| r.name.clone()).collect();
            return Err((
                at(i, "resources"),
                format!("unknown resource {u}; [followers] names {}", names(&known)),
            ));
        }
    }
    Ok(())
}
