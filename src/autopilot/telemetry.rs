//! What the companion knows about its vehicle, from the vehicle's own
//! telemetry: HEARTBEAT (armed bit 128, mode, status), SYS_STATUS (the
//! pre-arm check and GPS sensor bits, battery until a BATTERY_STATUS
//! arrives), GLOBAL_POSITION_INT, BATTERY_STATUS, EXTENDED_SYS_STATE,
//! HOME_POSITION, STATUSTEXT and PARAM_VALUE. Each field keeps the time it
//! was last heard, so that stale telemetry can be told from fresh.
//!
//! The pre-arm bit is the vehicle's readiness for the mode it is in
//! (ArduCopter's `AP_Arming_Copter` and PX4's arming checks are per mode:
//! ArduCopter's bit turns healthy in STABILIZE about 20 s before it does in
//! GUIDED), so [`VehicleState::ready_since`] counts only SYS_STATUS that
//! arrived after the HEARTBEAT showed the current mode.

use std::collections::{BTreeMap, VecDeque};

use mavlink::dialects::ardupilotmega::{
    MavLandedState, MavMessage, MavModeFlag, MavSeverity, MavState, MavSysStatusSensor, MavType,
};

use super::family::{Family, FlightMode};
use crate::model::{GeoOrigin, Vec2};

/// Seconds after which a position report is too old to act on.
pub const POSITION_STALE_S: f64 = 2.0;
/// STATUSTEXTs kept to explain a refusal.
const TEXTS_KEPT: usize = 16;
/// A STATUSTEXT explains a refusal that came this close to it, seconds.
const EXPLAINS_WITHIN_S: f64 = 1.5;

/// A position report (GLOBAL_POSITION_INT).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Altitude above mean sea level, metres.
    pub alt_amsl_m: f64,
    /// Altitude above home, metres.
    pub rel_alt_m: f64,
    /// Velocity north, east, down, m/s.
    pub vel_ned: [f64; 3],
    /// When it arrived (companion time, seconds).
    pub at: f64,
}

impl Position {
    /// Ground speed, m/s.
    pub fn ground_speed(&self) -> f64 {
        self.vel_ned[0].hypot(self.vel_ned[1])
    }

    /// East/north metres of this position from `origin`.
    pub fn local_from(&self, origin: &GeoOrigin) -> Vec2 {
        origin.to_local(self.lat, self.lon)
    }
}

/// The home position (HOME_POSITION).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Home {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Altitude above mean sea level, metres.
    pub alt_amsl_m: f64,
}

/// A STATUSTEXT.
#[derive(Debug, Clone, PartialEq)]
pub struct Text {
    /// Severity.
    pub severity: MavSeverity,
    /// The text.
    pub text: String,
    /// When it arrived.
    pub at: f64,
}

/// The vehicle as its telemetry describes it.
#[derive(Debug, Clone, Default)]
pub struct VehicleState {
    /// The vehicle's system id, once known.
    pub sysid: Option<u8>,
    /// Its autopilot family, from the first HEARTBEAT.
    pub family: Option<Family>,
    /// Its airframe type, from the HEARTBEAT.
    pub vehicle_type: Option<MavType>,
    /// HEARTBEAT custom mode, as sent.
    pub custom_mode: u32,
    /// The decoded flight mode.
    pub mode: Option<FlightMode>,
    /// When the HEARTBEAT first showed the current mode.
    pub mode_since: Option<f64>,
    /// Armed (HEARTBEAT base mode bit 128).
    pub armed: bool,
    /// HEARTBEAT system status.
    pub system_status: Option<MavState>,
    /// When the last HEARTBEAT from component 1 arrived.
    pub last_heartbeat: Option<f64>,
    /// SYS_STATUS says the pre-arm checks pass (MAV_SYS_STATUS_PREARM_CHECK
    /// present and healthy; without that bit, the GPS healthy).
    pub prearm_ok: bool,
    /// SYS_STATUS says the GPS is present and healthy.
    pub gps_ok: bool,
    /// When the last SYS_STATUS arrived.
    pub last_sys_status: Option<f64>,
    /// Arrival of the first SYS_STATUS of the current run of healthy
    /// pre-arm bits that came after the HEARTBEAT showed the current mode.
    pub prearm_ok_since: Option<f64>,
    /// Battery remaining, percent (BATTERY_STATUS once one arrived, else
    /// SYS_STATUS).
    pub battery_pct: Option<f64>,
    /// Battery voltage, volts.
    pub battery_v: Option<f64>,
    /// BATTERY_STATUS reported its charge state as low or worse.
    pub battery_low: bool,
    /// A BATTERY_STATUS arrived: the battery figures come from it from then on.
    pub battery_status_seen: bool,
    /// The autopilot's own estimate of the flight time left, seconds
    /// (BATTERY_STATUS `time_remaining`; 0 there means not computed).
    pub battery_time_remaining_s: Option<f64>,
    /// The last position report.
    pub position: Option<Position>,
    /// EXTENDED_SYS_STATE landed state.
    pub landed: Option<MavLandedState>,
    /// Home, once HOME_POSITION arrived.
    pub home: Option<Home>,
    /// The last STATUSTEXT.
    pub last_text: Option<Text>,
    /// The last few STATUSTEXTs, oldest first.
    pub texts: VecDeque<Text>,
    /// Parameter values seen in PARAM_VALUE (raw float field) and when.
    pub params: BTreeMap<String, (f32, f64)>,
}

impl VehicleState {
    /// A position report younger than [`POSITION_STALE_S`] with a fix
    /// (ArduPilot reports lat/lon 0 before it has a position estimate).
    pub fn fresh_position(&self, now: f64) -> Option<&Position> {
        self.position
            .as_ref()
            .filter(|p| now - p.at <= POSITION_STALE_S && !(p.lat == 0.0 && p.lon == 0.0))
    }

    /// The vehicle reports that it can arm in the mode it is in: pre-arm
    /// checks healthy in a SYS_STATUS that came after the HEARTBEAT showed
    /// the mode, and a valid, fresh position.
    pub fn can_arm(&self, now: f64) -> bool {
        self.ready_since().is_some() && self.fresh_position(now).is_some()
    }

    /// Since when the vehicle has said it can arm in its current mode (the
    /// pre-arm bit healthy in a SYS_STATUS that came after the HEARTBEAT
    /// showed the mode).
    pub fn ready_since(&self) -> Option<f64> {
        self.prearm_ok_since.filter(|_| self.prearm_ok)
    }

    /// The text that explains a refusal at `at`: of the STATUSTEXTs within
    /// 1.5 s of it, the arming text ("Arm: ...", "PreArm: ...") nearest in
    /// time, else the nearest of severity WARNING or worse.
    pub fn reason_near(&self, at: f64) -> Option<&str> {
        let nearest = |keep: &dyn Fn(&Text) -> bool| {
            self.texts
                .iter()
                .rev()
                .filter(|t| (t.at - at).abs() <= EXPLAINS_WITHIN_S && keep(t))
                .min_by(|a, b| (a.at - at).abs().total_cmp(&(b.at - at).abs()))
        };
        nearest(&|t| super::patience::is_arming_text(&t.text))
            .or_else(|| nearest(&|t| (t.severity as u32) <= 4))
            .map(|t| t.text.as_str())
    }

    /// Flight time left, seconds, for a vehicle that flies `full_s` on a
    /// full battery: the remaining percentage of it, or the autopilot's own
    /// `time_remaining` when it sends one and that is less (ArduPilot
    /// computes it from the current drawn; on the ground it is long).
    pub fn flight_time_left_s(&self, full_s: f64) -> Option<f64> {
        let by_charge = self.battery_pct? / 100.0 * full_s;
        Some(match self.battery_time_remaining_s {
            Some(t) => by_charge.min(t),
            None => by_charge,
        })
    }

    /// Where the vehicle is now: HOME_POSITION while on the ground (the
    /// point ArduPilot and PX4 set when their position estimate became
    /// good), else a fresh GLOBAL_POSITION_INT with a fix.
    pub fn where_now(&self, now: f64) -> Option<(f64, f64)> {
        match (self.home, self.in_air()) {
            (Some(h), false) => Some((h.lat, h.lon)),
            _ => self.fresh_position(now).map(|p| (p.lat, p.lon)),
        }
    }

    /// Home altitude above mean sea level: HOME_POSITION's, or else the
    /// difference of a position report's AMSL and relative altitudes.
    pub fn home_alt_amsl(&self) -> Option<f64> {
        self.home
            .map(|h| h.alt_amsl_m)
            .or_else(|| self.position.map(|p| p.alt_amsl_m - p.rel_alt_m))
    }

    /// In the air: the landed state says so, or (without one) armed and
    /// more than a metre above home.
    pub fn in_air(&self) -> bool {
        match self.landed {
            Some(MavLandedState::MAV_LANDED_STATE_ON_GROUND) => false,
            Some(MavLandedState::MAV_LANDED_STATE_UNDEFINED) | None => {
                self.armed && self.position.is_some_and(|p| p.rel_alt_m > 1.0)
            }
            Some(_) => true,
        }
    }

    /// On the ground and disarmed.
    pub fn landed_and_disarmed(&self) -> bool {
        let on_ground = match self.landed {
            Some(MavLandedState::MAV_LANDED_STATE_ON_GROUND) => true,
            Some(MavLandedState::MAV_LANDED_STATE_UNDEFINED) | None => {
                self.position.is_some_and(|p| p.rel_alt_m < 0.5)
            }
            Some(_) => false,
        };
        on_ground && !self.armed
    }

    /// Update from a message of the vehicle's component 1 that arrived at
    /// `now`. The HEARTBEAT's family must be known (set `family` first).
    pub fn update(&mut self, msg: &MavMessage, now: f64) {
        use MavSysStatusSensor as S;
        match msg {
            MavMessage::HEARTBEAT(h) => {
                self.last_heartbeat = Some(now);
                self.vehicle_type = Some(h.mavtype);
                self.custom_mode = h.custom_mode;
                let mode = self.family.map(|f| f.decode_mode(h.custom_mode));
                if mode != self.mode || self.mode_since.is_none() {
                    self.mode_since = Some(now);
                    // The pre-arm bit heard so far was for another mode.
                    self.prearm_ok_since = None;
                }
                self.mode = mode;
                self.armed = h
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                self.system_status = Some(h.system_status);
            }
            MavMessage::SYS_STATUS(s) => {
                let ok = |bit: S| {
                    s.onboard_control_sensors_present.contains(bit)
                        && s.onboard_control_sensors_health.contains(bit)
                };
                self.last_sys_status = Some(now);
                self.gps_ok = ok(S::MAV_SYS_STATUS_SENSOR_GPS);
                // Firmware that does not report the pre-arm bit: a healthy
                // GPS is the best sign there is.
                self.prearm_ok = if s
                    .onboard_control_sensors_present
                    .contains(S::MAV_SYS_STATUS_PREARM_CHECK)
                {
                    ok(S::MAV_SYS_STATUS_PREARM_CHECK)
                } else {
                    self.gps_ok
                };
                // Handled after the HEARTBEAT that showed the mode (which
                // reset `prearm_ok_since`): a bit computed for that mode.
                let after_mode = self.mode_since.is_some();
                self.prearm_ok_since = match (self.prearm_ok && after_mode, self.prearm_ok_since) {
                    (true, Some(t)) => Some(t),
                    (true, None) => Some(now),
                    (false, _) => None,
                };
                if !self.battery_status_seen {
                    self.battery_pct =
                        (s.battery_remaining >= 0).then_some(s.battery_remaining as f64);
                    self.battery_v = (s.voltage_battery != u16::MAX)
                        .then_some(s.voltage_battery as f64 / 1000.0);
                }
            }
            MavMessage::BATTERY_STATUS(b) if b.id == 0 => {
                use mavlink::dialects::ardupilotmega::MavBatteryChargeState as C;
                self.battery_status_seen = true;
                self.battery_pct = (b.battery_remaining >= 0).then_some(b.battery_remaining as f64);
                self.battery_time_remaining_s =
                    (b.time_remaining > 0).then_some(b.time_remaining as f64);
                self.battery_v =
                    (b.voltages[0] != u16::MAX).then_some(b.voltages[0] as f64 / 1000.0);
                self.battery_low = matches!(
                    b.charge_state,
                    C::MAV_BATTERY_CHARGE_STATE_LOW
                        | C::MAV_BATTERY_CHARGE_STATE_CRITICAL
                        | C::MAV_BATTERY_CHARGE_STATE_EMERGENCY
                );
            }
            MavMessage::GLOBAL_POSITION_INT(p) => {
                self.position = Some(Position {
                    lat: p.lat as f64 / 1e7,
                    lon: p.lon as f64 / 1e7,
                    alt_amsl_m: p.alt as f64 / 1000.0,
                    rel_alt_m: p.relative_alt as f64 / 1000.0,
                    vel_ned: [
                        p.vx as f64 / 100.0,
                        p.vy as f64 / 100.0,
                        p.vz as f64 / 100.0,
                    ],
                    at: now,
                });
            }
            MavMessage::EXTENDED_SYS_STATE(e) => self.landed = Some(e.landed_state),
            MavMessage::HOME_POSITION(h) => {
                self.home = Some(Home {
                    lat: h.latitude as f64 / 1e7,
                    lon: h.longitude as f64 / 1e7,
                    alt_amsl_m: h.altitude as f64 / 1000.0,
                });
            }
            MavMessage::STATUSTEXT(t) => {
                let text = t
                    .text
                    .to_str()
                    .unwrap_or("")
                    .trim_end_matches('\0')
                    .to_owned();
                let text = Text {
                    severity: t.severity,
                    text,
                    at: now,
                };
                if self.texts.len() == TEXTS_KEPT {
                    self.texts.pop_front();
                }
                self.texts.push_back(text.clone());
                self.last_text = Some(text);
            }
            MavMessage::PARAM_VALUE(p) => {
                let name = p
                    .param_id
                    .to_str()
                    .unwrap_or("")
                    .trim_end_matches('\0')
                    .to_owned();
                self.params.insert(name, (p.param_value, now));
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega as apm;

    #[test]
    fn prearm_bit_and_position_make_it_armable() {
        use MavSysStatusSensor as S;
        let mut s = VehicleState::default();
        let present = S::MAV_SYS_STATUS_PREARM_CHECK | S::MAV_SYS_STATUS_SENSOR_GPS;
        let status = |health| {
            MavMessage::SYS_STATUS(apm::SYS_STATUS_DATA {
                onboard_control_sensors_present: present,
                onboard_control_sensors_enabled: present,
                onboard_control_sensors_health: health,
                battery_remaining: 87,
                ..Default::default()
            })
        };
        // The HEARTBEAT of the mode the pre-arm bit is computed for.
        s.update(&MavMessage::HEARTBEAT(apm::HEARTBEAT_DATA::default()), 0.0);
        s.update(&status(S::empty()), 0.0);
        assert!(!s.prearm_ok && !s.gps_ok);
        assert_eq!(s.battery_pct, Some(87.0));
        s.update(&status(present), 1.0);
        assert!(s.prearm_ok && s.gps_ok);
        assert!(!s.can_arm(1.0), "no position yet");
        let pos = |lat, lon| {
            MavMessage::GLOBAL_POSITION_INT(apm::GLOBAL_POSITION_INT_DATA {
                lat,
                lon,
                alt: 488_000,
                relative_alt: 0,
                ..Default::default()
            })
        };
        s.update(&pos(0, 0), 1.0);
        assert!(!s.can_arm(1.0), "lat/lon 0 is no position");
        s.update(&pos(473_977_420, 85_455_940), 1.0);
        assert!(s.can_arm(1.5));
        assert!(!s.can_arm(4.0), "stale");
        assert_eq!(s.home_alt_amsl(), Some(488.0));
    }

    #[test]
    fn readiness_counts_only_a_pre_arm_bit_heard_after_the_mode_showed() {
        use MavSysStatusSensor as S;
        let mut s = VehicleState {
            family: Some(Family::ArduCopter),
            ..Default::default()
        };
        let hb = |custom_mode| {
            MavMessage::HEARTBEAT(apm::HEARTBEAT_DATA {
                custom_mode,
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: apm::MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_STANDBY,
                mavlink_version: 3,
            })
        };
        let status = |healthy: bool| {
            let present = S::MAV_SYS_STATUS_PREARM_CHECK;
            MavMessage::SYS_STATUS(apm::SYS_STATUS_DATA {
                onboard_control_sensors_present: present,
                onboard_control_sensors_health: if healthy { present } else { S::empty() },
                ..Default::default()
            })
        };
        s.update(&status(true), 0.5);
        assert_eq!(s.ready_since(), None, "no mode heard yet");
        s.update(&hb(0), 1.0);
        s.update(&status(true), 1.5);
        s.update(&status(true), 2.0);
        assert_eq!(s.ready_since(), Some(1.5), "healthy in STABILIZE");
        s.update(&hb(4), 2.2);
        assert_eq!(s.mode, Some(FlightMode::Guided));
        assert_eq!(s.mode_since, Some(2.2));
        assert_eq!(s.ready_since(), None, "the bit was for STABILIZE");
        s.update(&status(false), 2.5);
        assert_eq!(s.ready_since(), None);
        s.update(&hb(4), 3.2);
        assert_eq!(s.mode_since, Some(2.2), "the same mode");
        s.update(&status(true), 3.5);
        assert_eq!(s.ready_since(), Some(3.5), "healthy in GUIDED");
    }

    #[test]
    fn a_refusal_is_explained_by_the_arming_text_around_it() {
        let mut s = VehicleState::default();
        let text = |severity, t: &str| {
            MavMessage::STATUSTEXT(apm::STATUSTEXT_DATA {
                severity,
                text: t.into(),
                ..Default::default()
            })
        };
        s.update(
            &text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 origin set"),
            9.8,
        );
        assert_eq!(s.reason_near(10.0), None, "INFO explains nothing");
        s.update(
            &text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Arm: Need Position Estimate",
            ),
            10.0,
        );
        s.update(
            &text(MavSeverity::MAV_SEVERITY_WARNING, "GPS 1: detected u-blox"),
            10.1,
        );
        assert_eq!(s.reason_near(10.0), Some("Arm: Need Position Estimate"));
        s.update(
            &text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "PreArm: Need Position Estimate",
            ),
            11.2,
        );
        assert_eq!(
            s.reason_near(10.0),
            Some("Arm: Need Position Estimate"),
            "the nearest arming text"
        );
        assert_eq!(s.reason_near(13.0), None, "too far");
        assert_eq!(s.reason_near(12.5), Some("PreArm: Need Position Estimate"));
        // Without an arming text, a warning explains it.
        let mut s = VehicleState::default();
        s.update(
            &text(MavSeverity::MAV_SEVERITY_WARNING, "Mode change failed"),
            20.0,
        );
        assert_eq!(s.reason_near(20.3), Some("Mode change failed"));
    }

    #[test]
    fn heartbeat_gives_mode_and_armed() {
        let mut s = VehicleState {
            family: Some(Family::Px4),
            ..Default::default()
        };
        s.update(
            &MavMessage::HEARTBEAT(apm::HEARTBEAT_DATA {
                custom_mode: 0x0304_0000,
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: apm::MavAutopilot::MAV_AUTOPILOT_PX4,
                base_mode: MavModeFlag::from_bits_truncate(157),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }),
            2.0,
        );
        assert!(s.armed);
        assert_eq!(s.mode, Some(FlightMode::Hold));
        assert_eq!(s.last_heartbeat, Some(2.0));
    }
}
