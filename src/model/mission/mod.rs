//! The mission file (TOML): field, fire, coalitions, fleet distributions,
//! swarm network and protocol timing. Every field has a unit in its name.
//!
//! Loading never panics on bad input: a syntax error names the file, line and
//! column; a value out of range names the file, the field and its line.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::geometry::GeoOrigin;

mod field;
mod fleet;
mod network;
mod roster;
mod source;
mod validate;

pub use field::Field;
pub use fleet::{
    follower_bands, leader_band_spacing_m, leader_bands, ArdupilotLink, Autopilot, EmulatorBoot,
    FleetSection, DEFAULT_TAKEOFF_DEADLINE_S, LEADER_BAND_ROOM_M, LEADER_HOLD_MARGIN_M,
    LEADER_SEPARATION_MAX_M,
};
pub use network::NetworkSection;
pub use roster::{Emulated, Home, RosterDrone, RosterRole};

pub use source::Perimeters;
use source::{field_at, line_col, locate};

/// Properties an identity vector can carry (fixed-size swarm message field).
pub const MAX_PROPERTIES: usize = 8;
/// Extra resources an identity vector can carry (fixed-size swarm message field).
pub const MAX_RESOURCES: usize = 8;

/// Why a mission file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The file could not be read.
    #[error("cannot read mission file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not valid TOML or does not match the mission schema.
    #[error("{path}:{line}:{column}: {}{message}", field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted path of the field at that place, when there is one.
        field: Option<String>,
        /// What the parser said.
        message: String,
    },
    /// The fire perimeter the mission names cannot be used.
    #[error("{path}:{line}: field `fire.perimeter`: {source}")]
    Perimeter {
        /// The mission file.
        path: PathBuf,
        /// 1-based line of `perimeter`.
        line: usize,
        /// What is wrong with the perimeter file.
        source: Box<crate::model::perimeter::PerimeterError>,
    },
    /// A value is syntactically fine but not usable.
    #[error("{path}:{line}:{column}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the field (that of its table, or 0, when the field
        /// was left out).
        line: usize,
        /// 1-based column of the field's key.
        column: usize,
        /// Dotted path of the field, e.g. `followers.speed_mps`.
        field: String,
        /// What is wrong and what would be accepted.
        message: String,
    },
}

/// A value drawn uniformly from `[min, max]`; a single number means fixed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "RangeRepr", into = "RangeRepr")]
pub struct Uniform {
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum RangeRepr {
    Fixed(f64),
    Range([f64; 2]),
}

impl From<RangeRepr> for Uniform {
    fn from(r: RangeRepr) -> Self {
        match r {
            RangeRepr::Fixed(v) => Uniform { min: v, max: v },
            RangeRepr::Range([min, max]) => Uniform { min, max },
        }
    }
}

impl From<Uniform> for RangeRepr {
    fn from(u: Uniform) -> Self {
        if u.min == u.max {
            RangeRepr::Fixed(u.min)
        } else {
            RangeRepr::Range([u.min, u.max])
        }
    }
}

impl Uniform {
    /// Draw one value.
    pub fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        use rand::RngExt;
        if self.max > self.min {
            rng.random_range(self.min..=self.max)
        } else {
            self.min
        }
    }
}

/// A whole mission file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    /// Name, seed, mission length.
    pub mission: MissionSection,
    /// The square field.
    pub field: FieldSection,
    /// How the random fire zone is drawn.
    pub fire: FireSection,
    /// Coalitions, sectors and tasks.
    pub coalitions: CoalitionSection,
    /// The leader drones (fixed-wing).
    #[serde(default)]
    pub leaders: LeaderSection,
    /// The follower (observer) drones, rotary.
    pub followers: FollowerSection,
    /// The swarm radio network.
    #[serde(default)]
    pub network: NetworkSection,
    /// Negotiation timing and the auction's precision.
    #[serde(default)]
    pub protocol: ProtocolSection,
    /// Autopilots, leaders' battery, faults to inject.
    #[serde(default)]
    pub fleet: FleetSection,
    /// The field as flown: `[field]` with what a perimeter gives.
    #[serde(skip)]
    pub area: Field,
}

/// `[mission]`
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSection {
    /// Free text name.
    pub name: String,
    /// Seed of the first scenario.
    #[serde(default)]
    pub seed: u64,
    /// Time each observer must spend on station, seconds (the paper: 15 min).
    pub mission_time_s: f64,
    /// Scenarios of a Monte Carlo evaluation.
    #[serde(default = "default_runs")]
    pub runs: usize,
}

fn default_runs() -> usize {
    100
}

/// `[field]`: required for a drawn fire; for a reported perimeter each
/// value left out is derived from it (see [`Field`]).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSection {
    /// Side L of the square field, metres.
    #[serde(default)]
    pub size_m: Option<f64>,
    /// WGS84 position of the field's south-west corner.
    #[serde(default)]
    pub origin: Option<GeoOrigin>,
    /// Height of the ground above sea level, metres, for a field derived
    /// from a perimeter (an `origin` gives its own).
    #[serde(default)]
    pub alt_m: Option<f64>,
}

/// `[fire]`
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FireSection {
    /// The fire as reported: a GeoJSON perimeter (RFC 7946, WGS84), relative
    /// to the mission file. Without it the fire is drawn from the seed.
    #[serde(default)]
    pub perimeter: Option<PathBuf>,
    /// Vertices of the drawn fire polygon.
    #[serde(default = "default_vertices")]
    pub vertices: usize,
    /// Mean distance of the drawn fire's vertices from its centre, metres
    /// (required without a perimeter).
    #[serde(default)]
    pub mean_radius_m: Option<f64>,
    /// Relative spread of the vertex radii, in `[0, 0.9]`; larger is more ragged.
    #[serde(default = "default_irregularity")]
    pub irregularity: f64,
    /// How the fire grows over the mission (src/model/growth.rs); without
    /// it the fire stands still.
    #[serde(default)]
    pub spread: Option<SpreadSection>,
    /// Seconds between two perimeter updates the runner publishes to the
    /// fleet while the fire grows, as an incident's mapping flights bring
    /// them.
    #[serde(default = "default_update_s")]
    pub update_s: f64,
}

/// `[fire.spread]`: the head fire's rate of spread and the wind.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpreadSection {
    /// Rate of spread of the head fire, m/s (a grass fire in a fresh wind
    /// runs 0.5 to 2 m/s, timber litter 0.01 to 0.1).
    pub head_ros_mps: f64,
    /// Midflame wind speed, m/s.
    pub wind_mps: f64,
    /// Compass direction the wind blows from, degrees (as a weather report
    /// gives it; the head fire runs the opposite way).
    pub wind_from_deg: f64,
}

impl SpreadSection {
    /// The growth model's spread.
    pub fn spread(&self) -> crate::model::growth::Spread {
        crate::model::growth::Spread {
            head_ros_mps: self.head_ros_mps,
            wind_mps: self.wind_mps,
            toward_rad: (self.wind_from_deg + 180.0).rem_euclid(360.0).to_radians(),
        }
    }
}

fn default_update_s() -> f64 {
    300.0
}

fn default_vertices() -> usize {
    14
}
fn default_irregularity() -> f64 {
    0.4
}

/// One task of a coalition region: properties it needs and resources it uses.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Minimum value of each named property, e.g. `{ camera_class = 2 }`.
    #[serde(default)]
    pub properties: BTreeMap<String, f64>,
    /// Amount of each named extra resource, e.g. `{ thermal_camera = 1 }`.
    #[serde(default)]
    pub resources: BTreeMap<String, f64>,
}

/// `[coalitions]`
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoalitionSection {
    /// Number of coalitions C (one leader each).
    pub count: usize,
    /// Sectors S per coalition, one observer each.
    pub sectors: usize,
    /// Radius of a coalition zone, metres.
    pub radius_m: f64,
    /// Fraction of each coalition zone that must lie over the fire.
    #[serde(default = "default_overlap")]
    pub min_overlap: f64,
    /// Radius of an observer's clockwise orbit around its sector point, metres.
    #[serde(default = "default_orbit")]
    pub orbit_radius_m: f64,
    /// Tasks found in every coalition region (P_k is their element-wise max,
    /// R_k their sum).
    #[serde(default)]
    pub tasks: Vec<TaskSpec>,
}

fn default_overlap() -> f64 {
    0.8
}
fn default_orbit() -> f64 {
    30.0
}

/// `[leaders]`
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeaderSection {
    /// Cruise airspeed of the fixed-wing leaders, m/s.
    #[serde(default = "default_leader_speed")]
    pub speed_mps: f64,
    /// Loiter radius over the coalition centre, metres.
    #[serde(default = "default_loiter")]
    pub loiter_radius_m: f64,
}

impl Default for LeaderSection {
    fn default() -> Self {
        LeaderSection {
            speed_mps: default_leader_speed(),
            loiter_radius_m: default_loiter(),
        }
    }
}

fn default_leader_speed() -> f64 {
    20.0
}
fn default_loiter() -> f64 {
    80.0
}

/// A named property of the followers, drawn per drone.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropertySpec {
    /// Name, with its unit, e.g. `max_altitude_m`.
    pub name: String,
    /// Distribution over the fleet.
    pub range: Uniform,
    /// Round draws to whole numbers (classes, levels).
    #[serde(default)]
    pub integer: bool,
}

/// How much of an extra resource a follower carries.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResourceKind {
    /// Used up by the task (e.g. storage); the amount is drawn from `range`.
    Consumable,
    /// Not used up (a sensor): a carrier counts one unit, drawn with `probability`.
    NonConsumable,
}

/// A named extra resource of the followers (battery is always present and is
/// the flight time).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResourceSpec {
    /// Name, e.g. `thermal_camera`.
    pub name: String,
    /// Consumable or not.
    pub kind: ResourceKind,
    /// Amount carried, for consumables.
    #[serde(default)]
    pub range: Option<Uniform>,
    /// Chance that a follower carries it, for non-consumables.
    #[serde(default)]
    pub probability: Option<f64>,
}

/// `[followers]`
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FollowerSection {
    /// Number N of followers.
    pub count: usize,
    /// Cruise ground speed, m/s.
    pub speed_mps: Uniform,
    /// Flight time on a full battery, seconds (the paper: 10-20 min).
    pub flight_time_s: Uniform,
    /// Properties p (each >= 0).
    #[serde(default)]
    pub properties: Vec<PropertySpec>,
    /// Extra resources r besides the battery.
    #[serde(default)]
    pub resources: Vec<ResourceSpec>,
}

/// `[protocol]`: negotiation timing and precision.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolSection {
    /// How long a leader collects responses to its proposal, seconds.
    #[serde(default = "default_response_window")]
    pub response_window_s: f64,
    /// How long a follower collects bids before it answers (paper method), seconds.
    #[serde(default = "default_bid_window")]
    pub bid_window_s: f64,
    /// Retransmission timeout of an unanswered request, seconds.
    #[serde(default = "default_retransmit")]
    pub retransmit_s: f64,
    /// Retransmissions before a peer is given up.
    #[serde(default = "default_retries")]
    pub max_retries: u32,
    /// Quiet time after which an auction leader considers prices settled, seconds.
    #[serde(default = "default_settle")]
    pub settle_s: f64,
    /// Final bid increment of the auction, metres (the result is within
    /// places x epsilon of the optimum).
    #[serde(default = "default_epsilon")]
    pub auction_epsilon_m: f64,
}

impl Default for ProtocolSection {
    fn default() -> Self {
        ProtocolSection {
            response_window_s: default_response_window(),
            bid_window_s: default_bid_window(),
            retransmit_s: default_retransmit(),
            max_retries: default_retries(),
            settle_s: default_settle(),
            auction_epsilon_m: default_epsilon(),
        }
    }
}

fn default_response_window() -> f64 {
    1.0
}
fn default_bid_window() -> f64 {
    0.3
}
fn default_retransmit() -> f64 {
    0.25
}
fn default_retries() -> u32 {
    12
}
fn default_settle() -> f64 {
    2.0
}
fn default_epsilon() -> f64 {
    0.05
}

impl Mission {
    /// Read and validate a mission file.
    pub fn load(path: &Path) -> Result<Mission, MissionError> {
        let text = std::fs::read_to_string(path).map_err(|source| MissionError::Io {
            path: path.to_owned(),
            source,
        })?;
        Mission::parse(&text, path)
    }

    /// Parse and validate mission text; `path` only names the source in
    /// errors and anchors the perimeter file `[fire] perimeter` names.
    pub fn parse(text: &str, path: &Path) -> Result<Mission, MissionError> {
        Mission::parse_with(text, path, Perimeters::Files)
    }

    /// Parse and validate mission text whose `[fire] perimeter` is read from
    /// `perimeters` (its file, or text given in memory).
    pub fn parse_with(
        text: &str,
        path: &Path,
        perimeters: Perimeters<'_>,
    ) -> Result<Mission, MissionError> {
        let mut mission: Mission = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
            MissionError::Parse {
                path: path.to_owned(),
                line,
                column,
                field: field_at(text, line),
                message: e.message().to_owned(),
            }
        })?;
        let invalid = |(field, message): (String, String)| {
            let (line, column) = locate(text, &field);
            MissionError::Invalid {
                path: path.to_owned(),
                line,
                column,
                field,
                message,
            }
        };
        mission.area = match &mission.fire.perimeter {
            Some(file) => {
                let perimeter =
                    perimeters
                        .read(path, file)
                        .map_err(|source| MissionError::Perimeter {
                            path: path.to_owned(),
                            line: locate(text, "fire.perimeter").0,
                            source: Box::new(source),
                        })?;
                Field::of_perimeter(&mission.field, perimeter, mission.coalitions.radius_m)
            }
            None => Field::given(&mission.field).map_err(invalid)?,
        };
        mission.validate().map_err(invalid)?;
        Ok(mission)
    }

    /// The end of a watch of stints (`fleet.min_stint_s` set): the
    /// mission's time, which it flies to even after full coverage; none:
    /// the paper's mission, over once full coverage held.
    pub fn watch_end_s(&self) -> Option<f64> {
        self.fleet.min_stint_s.map(|_| self.mission.mission_time_s)
    }

    /// Names of the follower properties, in identity-vector order.
    pub fn property_names(&self) -> Vec<String> {
        self.followers
            .properties
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }

    /// Names of the extra resources, in identity-vector order.
    pub fn resource_names(&self) -> Vec<String> {
        self.followers
            .resources
            .iter()
            .map(|r| r.name.clone())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
[mission]
name = "t"
mission_time_s = 900

[field]
size_m = 10000
origin = { lat = 35.2, lon = -111.6 }

[fire]
mean_radius_m = 2000

[coalitions]
count = 3
sectors = 2
radius_m = 1000

[followers]
count = 15
speed_mps = 10
flight_time_s = [600, 1200]
"#;

    #[test]
    fn minimal_mission_loads_with_defaults() {
        let m = Mission::parse(MINIMAL, Path::new("m.toml")).unwrap();
        assert_eq!(m.coalitions.min_overlap, 0.8);
        assert_eq!(
            m.followers.speed_mps,
            Uniform {
                min: 10.0,
                max: 10.0
            }
        );
        assert_eq!(
            m.followers.flight_time_s,
            Uniform {
                min: 600.0,
                max: 1200.0
            }
        );
    }

    #[test]
    fn out_of_range_value_names_field_and_line() {
        let text = MINIMAL.replace("sectors = 2", "sectors = 0");
        let e = Mission::parse(&text, Path::new("m.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.toml:15:1: field `coalitions.sectors`"),
            "{e}"
        );
    }

    #[test]
    fn syntax_error_names_line_and_column() {
        let text = MINIMAL.replace("count = 15", "count = = 15");
        let e = Mission::parse(&text, Path::new("m.toml")).unwrap_err();
        match e {
            MissionError::Parse { line, .. } => assert_eq!(line, 19),
            other => panic!("{other}"),
        }
    }

    #[test]
    fn type_error_names_line_column_and_field() {
        let text = MINIMAL.replace("count = 15", "count = \"many\"");
        let e = Mission::parse(&text, Path::new("m.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.toml:19:9: field `followers.count`: invalid type"),
            "{e}"
        );
    }

    #[test]
    fn network_defaults_are_a_sik_radio_without_bursts() {
        let m = Mission::parse(MINIMAL, Path::new("m.toml")).unwrap();
        let n = &m.network;
        assert_eq!((n.loss, n.burst_enter, n.reorder), (0.0, 0.0, 0.0));
        assert_eq!((n.burst_exit, n.burst_loss), (0.5, 1.0));
        assert_eq!(n.bit_rate_bps, 64_000.0);
    }

    #[test]
    fn a_bad_network_value_names_its_field_and_line() {
        for (line, field) in [
            ("bit_rate_bps = 0", "network.bit_rate_bps"),
            ("burst_exit = 0", "network.burst_exit"),
            ("burst_enter = 1.0", "network.burst_enter"),
            ("burst_loss = 1.5", "network.burst_loss"),
            ("reorder = -0.1", "network.reorder"),
        ] {
            let text = format!("{MINIMAL}\n[network]\n{line}\n");
            let e = Mission::parse(&text, Path::new("m.toml"))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("m.toml:24:1: field `"), "{e}");
            assert!(e.contains(&format!("`{field}`")), "{e}");
        }
    }

    #[test]
    fn unknown_field_is_rejected() {
        let text = MINIMAL.replace("radius_m = 1000", "radius_m = 1000\nradius_km = 1");
        let e = Mission::parse(&text, Path::new("m.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("radius_km"), "{e}");
    }

    #[test]
    fn a_fire_spread_reads_as_the_growth_model_and_bad_values_name_their_field() {
        let m = Mission::parse(MINIMAL, Path::new("m.toml")).unwrap();
        assert!(m.fire.spread.is_none());
        assert_eq!(m.fire.update_s, 300.0);
        let spread = "mean_radius_m = 2000\nupdate_s = 120\nspread = { head_ros_mps = 0.5, wind_mps = 6, wind_from_deg = 225 }";
        let text = MINIMAL.replace("mean_radius_m = 2000", spread);
        let m = Mission::parse(&text, Path::new("m.toml")).unwrap();
        assert_eq!(m.fire.update_s, 120.0);
        let s = m.fire.spread.unwrap().spread();
        // From the south-west: the head fire runs north-east (45 degrees).
        assert!((s.toward_rad - 45f64.to_radians()).abs() < 1e-12);
        assert_eq!((s.head_ros_mps, s.wind_mps), (0.5, 6.0));
        for (bad, field) in [
            (
                "head_ros_mps = 0.5",
                "head_ros_mps = -1",
                "fire.spread.head_ros_mps",
            ),
            ("wind_mps = 6", "wind_mps = 100", "fire.spread.wind_mps"),
            (
                "wind_from_deg = 225",
                "wind_from_deg = 360",
                "fire.spread.wind_from_deg",
            ),
            ("update_s = 120", "update_s = 0", "fire.update_s"),
        ]
        .map(|(a, b, f)| (text.replace(a, b), f))
        {
            let e = Mission::parse(&bad, Path::new("m.toml"))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("m.toml:"), "{e}");
            assert!(e.contains(&format!("`{field}`")), "{e}");
        }
    }
}
