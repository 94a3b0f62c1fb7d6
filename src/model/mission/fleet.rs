//! `[fleet]`: which autopilot flies each role, the leaders' battery, and the
//! faults to inject while the mission flies (`T:DRONE:KIND[:ARG]`, DRONE the
//! instance number: leaders first, then followers; system id = DRONE + 1).

use serde::{Deserialize, Serialize};

use crate::model::fault::Fault;

/// Default seconds from a takeoff intent until the companion gives up on a
/// vehicle that does not become armable: ArduCopter SITL needs about 40 s
/// after boot before it arms in GUIDED, a real vehicle outdoors needs a GPS
/// fix (a cold start takes about 30 s), its GPS checks passing and the EKF
/// using GPS after that: one to a few minutes. Three minutes covers that
/// (`docs/autopilot.md`, "Not yet, and the takeoff deadline").
pub const DEFAULT_TAKEOFF_DEADLINE_S: f64 = 180.0;

/// An autopilot family and airframe, as SITL runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Autopilot {
    /// ArduCopter (quad).
    Arducopter,
    /// ArduPlane (fixed-wing).
    Arduplane,
    /// PX4 multicopter.
    Px4,
}

impl Autopilot {
    /// The ground speed its return to launch flies at with its defaults,
    /// m/s: ArduCopter's RTL at RTL_SPEED, which is 0 and so WPNAV_SPEED
    /// (1000 cm/s; `ModeRTL::init`); PX4's at its cruise speed
    /// MPC_XY_CRUISE (5 m/s, as measured on PX4 SITL); ArduPlane's at its
    /// cruise airspeed (AIRSPEED_CRUISE, 22 m/s; an upper bound, as each
    /// follower's own cruise speed also bounds it).
    pub fn return_speed_mps(self) -> f64 {
        match self {
            Autopilot::Px4 => 5.0,
            Autopilot::Arducopter => 10.0,
            Autopilot::Arduplane => 22.0,
        }
    }
}

/// How the companion reaches an emulated ArduPilot vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArdupilotLink {
    /// TCP, as SITL serves SERIAL0 on 5760 + 10 i (the companion connects).
    #[default]
    Tcp,
    /// UDP, as SITL run with `--serial0 udpclient:HOST:PORT` (the vehicle
    /// sends to base + 10 i, where the companion listens).
    Udp,
}

/// How the emulated vehicles boot (`[fleet] emulator_boot`, `firewatch
/// emulate --boot`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum EmulatorBoot {
    /// As the autopilots boot on SITL: ArduCopter arms in a position mode
    /// about 38 s after boot, PX4 about 12 s (docs/emulator.md).
    #[default]
    Strict,
    /// A position estimate after 3 s, for quick experiments.
    Quick,
}

/// `[fleet]`
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetSection {
    /// Autopilot of the leaders (fixed-wing in the paper).
    #[serde(default = "default_leader_autopilot")]
    pub leader_autopilot: Autopilot,
    /// Autopilot of the followers (rotary).
    #[serde(default = "default_follower_autopilot")]
    pub follower_autopilot: Autopilot,
    /// Leaders' battery flight time, seconds.
    #[serde(default = "default_leader_flight_time")]
    pub leader_flight_time_s: f64,
    /// Followers' orbit altitude above home, metres.
    #[serde(default = "default_follower_alt")]
    pub follower_alt_m: f64,
    /// Followers' orbit speed, m/s (constant, clockwise).
    #[serde(default = "default_orbit_speed")]
    pub orbit_speed_mps: f64,
    /// The leaders' lowest altitude band above home, metres: the leader of
    /// coalition k flies `(k mod BL) * separation_m` above it
    /// (`crate::drone::layers`).
    #[serde(default = "default_leader_alt")]
    pub leader_alt_m: f64,
    /// Simulated time per wall time for `firewatch run` (like SITL's --speedup).
    #[serde(default = "default_speedup")]
    pub speedup: f64,
    /// Link of the emulated ArduPilot vehicles: "tcp" (default) or "udp".
    #[serde(default)]
    pub ardupilot_link: ArdupilotLink,
    /// Boot of the emulated vehicles: "strict" (default, the autopilots'
    /// measured timeline) or "quick".
    #[serde(default)]
    pub emulator_boot: EmulatorBoot,
    /// Drones flown by real autopilots instead of emulated ones: instance
    /// number -> the companion's autopilot endpoint (mavlink address syntax,
    /// e.g. `"3" = "tcpout:127.0.0.1:5760"` for ArduPilot SITL instance 0).
    #[serde(default)]
    pub endpoints: std::collections::BTreeMap<String, String>,
    /// Faults to inject, `T:DRONE:KIND[:ARG]` with KIND die, reboot, battery:K, gps,
    /// link:SECONDS or loss:PERCENT, T in simulated seconds from the start.
    #[serde(default)]
    pub faults: Vec<String>,
    /// Seconds a takeoff from the ground waits for the vehicle to become
    /// armable and take off before the drone reports FAILED (its leader then
    /// recruits another follower). Default 180: ArduCopter SITL arms in
    /// GUIDED about 40 s after boot, a real vehicle outdoors can need
    /// minutes for its GPS and EKF.
    #[serde(default = "default_takeoff_deadline")]
    pub takeoff_deadline_s: f64,
    /// Minimum 3-D distance between two airborne vehicles, metres: the
    /// report counts the pairs that came closer. Default 15.
    #[serde(default = "default_separation")]
    pub separation_m: f64,
    /// Seconds a ground crew takes to swap the used battery of a landed,
    /// disarmed vehicle for a full one (the emulated vehicles then boot
    /// with it); none (the default): batteries are not swapped.
    #[serde(default)]
    pub turnaround_s: Option<f64>,
    /// The shortest time on station a follower must be able to hold to be
    /// eligible, seconds: a watch longer than every battery is held by
    /// followers in turn; none (the default): the paper's rule, the whole
    /// `mission.mission_time_s`.
    #[serde(default)]
    pub min_stint_s: Option<f64>,
    /// The fleet as it is, one entry per drone (`[[fleet.drones]]`); empty:
    /// pads and identities drawn from the seed.
    #[serde(default)]
    pub drones: Vec<super::roster::RosterDrone>,
}

impl Default for FleetSection {
    fn default() -> Self {
        FleetSection {
            leader_autopilot: default_leader_autopilot(),
            follower_autopilot: default_follower_autopilot(),
            leader_flight_time_s: default_leader_flight_time(),
            follower_alt_m: default_follower_alt(),
            orbit_speed_mps: default_orbit_speed(),
            leader_alt_m: default_leader_alt(),
            speedup: default_speedup(),
            ardupilot_link: ArdupilotLink::Tcp,
            emulator_boot: EmulatorBoot::Strict,
            endpoints: Default::default(),
            faults: Vec::new(),
            takeoff_deadline_s: default_takeoff_deadline(),
            separation_m: default_separation(),
            turnaround_s: None,
            min_stint_s: None,
            drones: Vec::new(),
        }
    }
}

/// The address schemes a companion's autopilot endpoint may use.
pub const ENDPOINT_PREFIXES: [&str; 6] = [
    "tcpout:",
    "tcpin:",
    "udpin:",
    "udpout:",
    "udpbcast:",
    "serial:",
];

/// Room above `fleet.leader_alt_m` for the leaders' altitude bands, metres:
/// leader bands lie from `leader_alt_m` up to `leader_alt_m + LEADER_BAND_ROOM_M`
/// (the rule is in `crate::drone::layers`), and the fence's ceiling is set
/// above that room (`crate::drone::fence`).
pub const LEADER_BAND_ROOM_M: f64 = 40.0;

/// What the leaders' bands leave besides the separation, metres: a plane
/// holds its altitude less tightly than a multicopter (ArduPlane's TECS
/// trades height for speed in turns and approaches its target altitude
/// from below), so two leaders each a little off their bands must still be
/// `separation_m` apart. Bands exactly `separation_m` apart let two leaders
/// levelling off one band apart come 14.6 m close under a 15 m separation
/// (docs/simulation.md).
pub const LEADER_HOLD_MARGIN_M: f64 = 5.0;

/// The spacing of the leaders' bands, metres: the separation plus
/// [`LEADER_HOLD_MARGIN_M`].
pub fn leader_band_spacing_m(separation_m: f64) -> f64 {
    separation_m + LEADER_HOLD_MARGIN_M
}

/// The widest separation that leaves the leaders two bands.
pub const LEADER_SEPARATION_MAX_M: f64 = LEADER_BAND_ROOM_M - LEADER_HOLD_MARGIN_M;

/// Leader altitude bands [`leader_band_spacing_m`] apart from
/// `leader_alt_m` up to `leader_alt_m + LEADER_BAND_ROOM_M`: 3 with the
/// default 15 m (120, 140, 160 m); 1 (every leader at `leader_alt_m`) when
/// the spacing is wider than the room.
pub fn leader_bands(separation_m: f64) -> usize {
    if !(separation_m > 0.0 && separation_m.is_finite()) {
        return 1;
    }
    (LEADER_BAND_ROOM_M / leader_band_spacing_m(separation_m)).floor() as usize + 1
}

/// Follower altitude bands `separation_m` apart from `follower_alt_m` up to
/// `leader_alt_m - separation_m` (the rule is in `crate::drone::layers`);
/// 0 when the followers' altitude leaves no room below the leaders.
pub fn follower_bands(follower_alt_m: f64, leader_alt_m: f64, separation_m: f64) -> usize {
    let room = leader_alt_m - separation_m - follower_alt_m;
    if !(room >= 0.0 && separation_m > 0.0 && room.is_finite()) {
        return 0;
    }
    (room / separation_m).floor() as usize + 1
}

fn default_separation() -> f64 {
    15.0
}
fn default_leader_autopilot() -> Autopilot {
    Autopilot::Arduplane
}
fn default_follower_autopilot() -> Autopilot {
    Autopilot::Arducopter
}
fn default_leader_flight_time() -> f64 {
    3600.0
}
fn default_follower_alt() -> f64 {
    40.0
}
fn default_orbit_speed() -> f64 {
    5.0
}
fn default_leader_alt() -> f64 {
    120.0
}
fn default_speedup() -> f64 {
    1.0
}
fn default_takeoff_deadline() -> f64 {
    DEFAULT_TAKEOFF_DEADLINE_S
}

impl FleetSection {
    /// The roster's entry of instance `i` (system id i + 1), if any.
    pub fn roster_entry(&self, i: usize) -> Option<&super::roster::RosterDrone> {
        self.drones.iter().find(|d| usize::from(d.sysid) == i + 1)
    }

    /// The roster's followers, in follower order.
    pub fn roster_followers(&self) -> impl Iterator<Item = &super::roster::RosterDrone> {
        self.drones
            .iter()
            .filter(|d| d.role == super::roster::RosterRole::Follower)
    }
    /// Drones flown by real autopilots, by instance (system id - 1): the
    /// `endpoints` table and the roster's `endpoint`s.
    pub fn real_endpoints(&self) -> std::collections::BTreeMap<usize, String> {
        let mut m: std::collections::BTreeMap<usize, String> = self
            .endpoints
            .iter()
            .filter_map(|(k, e)| Some((k.parse::<usize>().ok()?, e.clone())))
            .collect();
        for d in &self.drones {
            if let Some(e) = &d.endpoint {
                m.insert(usize::from(d.sysid).saturating_sub(1), e.clone());
            }
        }
        m
    }

    /// Check the section for a fleet of `drones`; on failure the field and
    /// what is wrong.
    pub(super) fn validate(&self, drones: usize) -> Result<(), (String, String)> {
        if self.follower_autopilot == Autopilot::Arduplane {
            return Err((
                "fleet.follower_autopilot".into(),
                "followers orbit a sector point at constant speed: arducopter or px4".into(),
            ));
        }
        let t = self.leader_flight_time_s;
        if !(t.is_finite() && t > 0.0) {
            return Err((
                "fleet.leader_flight_time_s".into(),
                format!("must be > 0 seconds, got {t}"),
            ));
        }
        for (name, v) in [
            ("fleet.follower_alt_m", self.follower_alt_m),
            ("fleet.orbit_speed_mps", self.orbit_speed_mps),
            ("fleet.leader_alt_m", self.leader_alt_m),
            ("fleet.speedup", self.speedup),
            ("fleet.takeoff_deadline_s", self.takeoff_deadline_s),
            ("fleet.separation_m", self.separation_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((name.into(), format!("must be > 0, got {v}")));
            }
        }
        if let Some(t) = self.turnaround_s.filter(|t| !(t.is_finite() && *t >= 0.0)) {
            return Err((
                "fleet.turnaround_s".into(),
                format!("must be >= 0 seconds, got {t}"),
            ));
        }
        if let Some(t) = self.min_stint_s.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err((
                "fleet.min_stint_s".into(),
                format!("must be > 0 seconds, got {t}"),
            ));
        }
        for (k, e) in &self.endpoints {
            match k.parse::<usize>() {
                Ok(i) if i < drones => {}
                _ => {
                    return Err((
                        "fleet.endpoints".into(),
                        format!(
                            "\"{k}\" = \"{e}\": the key is a drone's instance number, 0..{drones}"
                        ),
                    ))
                }
            }
            if !ENDPOINT_PREFIXES.iter().any(|p| e.starts_with(p)) {
                return Err((
                    "fleet.endpoints".into(),
                    format!("\"{k}\" = \"{e}\": expected a mavlink address such as tcpout:HOST:PORT, udpin:HOST:PORT or serial:PATH:BAUD"),
                ));
            }
        }
        for f in &self.faults {
            let fault = Fault::parse(f).map_err(|e| ("fleet.faults".to_owned(), e))?;
            if fault.instance >= drones {
                return Err((
                    "fleet.faults".into(),
                    format!(
                        "{f}: drone {} does not exist (the fleet has {drones}: leaders 0.., then followers)",
                        fault.instance
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The faults, parsed (valid after validation).
    pub fn parsed_faults(&self) -> Vec<Fault> {
        self.faults
            .iter()
            .filter_map(|f| Fault::parse(f).ok())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_follower_bands_below_the_leaders_by_default() {
        let f = FleetSection::default();
        assert_eq!(
            follower_bands(f.follower_alt_m, f.leader_alt_m, f.separation_m),
            5
        );
        assert_eq!(follower_bands(110.0, 120.0, 15.0), 0);
    }

    #[test]
    fn three_leader_bands_above_the_followers_by_default() {
        let f = FleetSection::default();
        assert_eq!(leader_bands(f.separation_m), 3);
        // Spaced the separation and the 5 m hold margin apart within 40 m.
        assert_eq!(leader_bands(10.0), 3);
        assert_eq!(leader_bands(5.0), 5);
        assert_eq!(leader_bands(LEADER_SEPARATION_MAX_M), 2);
        assert_eq!(leader_bands(LEADER_SEPARATION_MAX_M + 1.0), 1);
        assert_eq!(leader_bands(f64::NAN), 1);
    }

    #[test]
    fn the_takeoff_deadline_defaults_to_three_minutes_and_must_be_positive() {
        let f: FleetSection = toml::from_str("").unwrap();
        assert_eq!(f.takeoff_deadline_s, 180.0);
        assert!(f.validate(4).is_ok());
        let f: FleetSection = toml::from_str("takeoff_deadline_s = 60").unwrap();
        assert_eq!(f.takeoff_deadline_s, 60.0);
        for bad in ["0", "-5", "nan", "inf"] {
            let f: FleetSection = toml::from_str(&format!("takeoff_deadline_s = {bad}")).unwrap();
            let (field, msg) = f.validate(4).unwrap_err();
            assert_eq!(field, "fleet.takeoff_deadline_s", "{bad}");
            assert!(msg.contains("must be > 0"), "{msg}");
        }
    }

    #[test]
    fn the_shortest_stint_is_off_by_default_and_positive() {
        let f: FleetSection = toml::from_str("").unwrap();
        assert_eq!(f.min_stint_s, None);
        let f: FleetSection = toml::from_str("min_stint_s = 600").unwrap();
        assert_eq!(f.min_stint_s, Some(600.0));
        assert!(f.validate(4).is_ok());
        for bad in ["0", "-1", "nan", "inf"] {
            let f: FleetSection = toml::from_str(&format!("min_stint_s = {bad}")).unwrap();
            let (field, msg) = f.validate(4).unwrap_err();
            assert_eq!(field, "fleet.min_stint_s", "{bad}");
            assert!(msg.contains("> 0"), "{msg}");
        }
    }

    #[test]
    fn the_turnaround_is_off_by_default_and_never_negative() {
        let f: FleetSection = toml::from_str("").unwrap();
        assert_eq!(f.turnaround_s, None);
        let f: FleetSection = toml::from_str("turnaround_s = 600").unwrap();
        assert_eq!(f.turnaround_s, Some(600.0));
        assert!(f.validate(4).is_ok());
        for bad in ["-1", "nan", "inf"] {
            let f: FleetSection = toml::from_str(&format!("turnaround_s = {bad}")).unwrap();
            let (field, msg) = f.validate(4).unwrap_err();
            assert_eq!(field, "fleet.turnaround_s", "{bad}");
            assert!(msg.contains(">= 0"), "{msg}");
        }
    }
}
