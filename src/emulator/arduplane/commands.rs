//! ArduPlane's answers to modes and commands (GCS_MAVLink_Plane.cpp and
//! GCS_Common.cpp): SET_MODE and DO_SET_MODE, arming rules, DO_REPOSITION
//! and its loiter radius and direction, speed, message requests, and
//! SET_POSITION_TARGET_GLOBAL_INT, which ArduPlane uses for altitude only.

// Deprecated commands and frames that real clients still send.
#![allow(deprecated)]

use super::parameters::*;
use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavFrame, MavResult, MavSeverity};

use super::{mode, ArduPlane, RtlPlan, Waypoint, FORCE_ARM, KNOWN_MODES};
use crate::emulator::streams::ids;
use crate::model::Vec2;

/// A location carried by a command: x/y degrees * 1e7, z metres, its frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct CommandLocation {
    x: i32,
    y: i32,
    z: f32,
    frame: MavFrame,
}

impl ArduPlane {
    /// SET_MODE and DO_SET_MODE: only custom modes (base-mode bit 1).
    pub(super) fn set_mode_common(&mut self, base_mode: u32, custom: u32) -> MavResult {
        if base_mode & 1 == 0 {
            return MavResult::MAV_RESULT_UNSUPPORTED;
        }
        self.set_mode(custom)
    }

    /// Enter mode `m` as `Plane::set_mode` does; FAILED for a mode that does
    /// not exist.
    pub(super) fn set_mode(&mut self, m: u32) -> MavResult {
        if !KNOWN_MODES.contains(&m) {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("No such mode {m}"),
            );
            return MavResult::MAV_RESULT_FAILED;
        }
        if !self.initialised {
            // Accepted, but the plane leaves INITIALISING for MANUAL.
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        if m == self.mode {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        self.mode = m;
        self.takeoff = None;
        self.rtl = None;
        let here = Vec2::new(self.frame.pos.x, self.frame.pos.y);
        match m {
            mode::GUIDED => {
                self.guided_radius = 0.0;
                self.set_guided_wp(Waypoint {
                    xy: here,
                    alt: self.frame.pos.z,
                    ccw: false,
                });
            }
            mode::LOITER => self.set_guided_wp(Waypoint {
                xy: here,
                alt: self.frame.pos.z,
                ccw: false,
            }),
            mode::CIRCLE => self.circle_alt = self.frame.pos.z,
            mode::RTL => {
                let rtl_alt = self.params.get(RTL_ALTITUDE) as f64;
                let alt = if rtl_alt < 0.0 {
                    self.frame.pos.z
                } else {
                    rtl_alt
                };
                self.set_guided_wp(Waypoint {
                    xy: Vec2::zeros(),
                    alt,
                    ccw: false,
                });
                self.rtl = Some(RtlPlan {
                    entry_alt: self.frame.pos.z,
                    entry_dist: here.norm(),
                });
            }
            mode::AUTO => {
                // No mission is stored: it completes at once.
                self.text(
                    MavSeverity::MAV_SEVERITY_INFO,
                    "Mission complete, changing mode to RTL",
                );
                self.set_mode(mode::RTL);
            }
            _ => {}
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// `Plane::set_guided_WP`: the target and the loiter direction.
    pub(super) fn set_guided_wp(&mut self, wp: Waypoint) {
        self.loiter_dir = if self.params.get(WP_LOITER_RAD) < 0.0 || wp.ccw {
            -1.0
        } else {
            1.0
        };
        self.wp = Some(wp);
    }

    pub(super) fn command_long(&mut self, cmd: MavCmd, p: [f32; 7], now: f64) -> MavResult {
        use MavCmd::*;
        match cmd {
            // ArduPilot converts these to COMMAND_INT: DO_REPOSITION with its
            // location in degrees and frame GLOBAL; NAV_TAKEOFF to frame
            // LOCAL_OFFSET_NED (GCS_MAVLink_Plane.cpp).
            MAV_CMD_DO_REPOSITION => {
                let deg = |v: f32| {
                    if v.is_nan() {
                        0
                    } else {
                        (v as f64 * 1e7) as i32
                    }
                };
                let loc = CommandLocation {
                    x: deg(p[4]),
                    y: deg(p[5]),
                    z: p[6],
                    frame: MavFrame::MAV_FRAME_GLOBAL,
                };
                self.reposition(p, loc)
            }
            MAV_CMD_NAV_TAKEOFF => self.nav_takeoff(MavFrame::MAV_FRAME_LOCAL_OFFSET_NED),
            _ => self.command(cmd, p, now),
        }
    }

    pub(super) fn command_int(&mut self, c: &apm::COMMAND_INT_DATA, now: f64) -> MavResult {
        let p = [
            c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
        ];
        match c.command {
            MavCmd::MAV_CMD_DO_REPOSITION => {
                let loc = CommandLocation {
                    x: c.x,
                    y: c.y,
                    z: c.z,
                    frame: c.frame,
                };
                self.reposition(p, loc)
            }
            MavCmd::MAV_CMD_NAV_TAKEOFF => self.nav_takeoff(c.frame),
            _ => self.command(c.command, p, now),
        }
    }

    /// NAV_TAKEOFF is a QuadPlane command: DENIED in a frame other than
    /// LOCAL_OFFSET_NED, FAILED without VTOL motors.
    fn nav_takeoff(&mut self, frame: MavFrame) -> MavResult {
        if frame != MavFrame::MAV_FRAME_LOCAL_OFFSET_NED {
            return MavResult::MAV_RESULT_DENIED;
        }
        MavResult::MAV_RESULT_FAILED
    }

    fn command(&mut self, cmd: MavCmd, p: [f32; 7], now: f64) -> MavResult {
        use MavCmd::*;
        match cmd {
            MAV_CMD_COMPONENT_ARM_DISARM => {
                if p[0] == 1.0 {
                    self.arm(p[1] == FORCE_ARM, now)
                } else if p[0] == 0.0 {
                    self.disarm_command(p[1] == FORCE_ARM)
                } else {
                    MavResult::MAV_RESULT_DENIED
                }
            }
            MAV_CMD_DO_SET_MODE => {
                if !(p[0].is_finite() && p[1].is_finite()) || p[1] < 0.0 || p[0] < 0.0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                self.set_mode_common(p[0] as u32, p[1] as u32)
            }
            MAV_CMD_NAV_RETURN_TO_LAUNCH => {
                self.set_mode(mode::RTL);
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_NAV_LOITER_UNLIM => {
                self.set_mode(mode::LOITER);
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_MISSION_START => {
                if p[0] != 0.0 || p[1] != 0.0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                self.set_mode(mode::AUTO);
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_DO_CHANGE_SPEED => self.change_speed(p),
            MAV_CMD_DO_FENCE_ENABLE => self.fence_command(p[0]),
            MAV_CMD_SET_MESSAGE_INTERVAL => {
                if self.streams.set_message_interval(p[0], p[1], now) {
                    MavResult::MAV_RESULT_ACCEPTED
                } else {
                    MavResult::MAV_RESULT_DENIED
                }
            }
            MAV_CMD_REQUEST_MESSAGE => {
                if !p[0].is_finite() || p[0] < 0.0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                match self.message(p[0] as u32, now) {
                    Some(m) => {
                        self.out.push_back(m);
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    None => MavResult::MAV_RESULT_UNSUPPORTED,
                }
            }
            MAV_CMD_GET_HOME_POSITION => {
                if let Some(m) = self.message(ids::HOME_POSITION, now) {
                    self.out.push_back(m);
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                if let Some(m) = self.message(ids::AUTOPILOT_VERSION, now) {
                    self.out.push_back(m);
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            // ArduPlane has no DO_ORBIT, and NAV_LAND only in missions;
            // unknown commands alike.
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        }
    }

    /// `handle_command_int_do_reposition`: fly to and loiter at a location;
    /// p2 bit 1 switches to GUIDED, p3 > 0 sets the loiter radius, p4
    /// non-zero (and not NaN) loiters counter-clockwise.
    fn reposition(&mut self, p: [f32; 7], loc: CommandLocation) -> MavResult {
        use MavFrame::*;
        let valid_latlng = loc.x.abs() <= 900_000_000 && loc.y.abs() <= 1_800_000_000;
        if !valid_latlng || !loc.z.is_finite() {
            return MavResult::MAV_RESULT_DENIED;
        }
        let alt = match loc.frame {
            MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_INT => loc.z as f64 - self.home.alt_m,
            // No terrain data: terrain heights are heights above home.
            MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
            | MAV_FRAME_GLOBAL_TERRAIN_ALT
            | MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => loc.z as f64,
            _ => return MavResult::MAV_RESULT_DENIED,
        };
        // Location::sanitize replaces a 0/0 location: not loaded, DENIED.
        if loc.x == 0 && loc.y == 0 {
            return MavResult::MAV_RESULT_DENIED;
        }
        let ccw = !(p[3].is_nan() || p[3] == 0.0);
        let change_mode = p[1].is_finite() && (p[1] as i32) & 1 == 1;
        if !(change_mode || self.mode == mode::GUIDED) {
            return MavResult::MAV_RESULT_FAILED;
        }
        self.set_mode(mode::GUIDED);
        let xy = self.home.to_local(loc.x as f64 / 1e7, loc.y as f64 / 1e7);
        self.set_guided_wp(Waypoint { xy, alt, ccw });
        if p[2].is_finite() && p[2] > 0.0 {
            self.guided_radius = (p[2] as f64).min(u16::MAX as f64);
            self.loiter_dir = if ccw { -1.0 } else { 1.0 };
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// DO_CHANGE_SPEED: GUIDED and AUTO only; p2 > 0 sets the airspeed
    /// (within AIRSPEED_MIN..MAX), -2 returns to AIRSPEED_CRUISE.
    fn change_speed(&mut self, p: [f32; 7]) -> MavResult {
        if !p[1].is_finite() {
            return MavResult::MAV_RESULT_DENIED;
        }
        if !matches!(self.mode, mode::GUIDED | mode::AUTO) {
            return MavResult::MAV_RESULT_FAILED;
        }
        if p[1] > 0.0 {
            let (lo, hi) = (
                self.params.get(AIRSPEED_MIN) as f64,
                self.params.get(AIRSPEED_MAX) as f64,
            );
            let v = (p[1] as f64).clamp(lo, hi.max(lo));
            self.new_airspeed = Some(v);
            self.text(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("Set airspeed {} m/s", v.round()),
            );
            MavResult::MAV_RESULT_ACCEPTED
        } else if p[1] == -2.0 {
            self.new_airspeed = None;
            MavResult::MAV_RESULT_ACCEPTED
        } else {
            MavResult::MAV_RESULT_FAILED
        }
    }

    pub(super) fn arm(&mut self, force: bool, now: f64) -> MavResult {
        if self.armed {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        if !force {
            if let Some(reason) = self.prearm_failure(now) {
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    &format!("Arm: {reason}"),
                );
                return MavResult::MAV_RESULT_FAILED;
            }
        }
        self.armed = true;
        self.text(MavSeverity::MAV_SEVERITY_INFO, "Throttle armed");
        if let Some(m) = self.message(ids::HOME_POSITION, now) {
            self.out.push_back(m);
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// A ground station may not disarm a flying plane unless it forces.
    fn disarm_command(&mut self, force: bool) -> MavResult {
        if self.frame.airborne && !force {
            return MavResult::MAV_RESULT_FAILED;
        }
        self.disarm();
        MavResult::MAV_RESULT_ACCEPTED
    }

    pub(super) fn disarm(&mut self) {
        if self.armed {
            self.armed = false;
            self.new_airspeed = None;
            self.text(MavSeverity::MAV_SEVERITY_INFO, "Throttle disarmed");
        }
    }

    /// SET_POSITION_TARGET_GLOBAL_INT in GUIDED: ArduPlane takes the
    /// altitude only (unless its bit is set in the mask); latitude and
    /// longitude are ignored.
    pub(super) fn position_target(&mut self, t: &apm::SET_POSITION_TARGET_GLOBAL_INT_DATA) {
        use MavFrame::*;
        if self.mode != mode::GUIDED {
            return;
        }
        let alt = match t.coordinate_frame {
            MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_INT => t.alt as f64 - self.home.alt_m,
            MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
            | MAV_FRAME_GLOBAL_TERRAIN_ALT
            | MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => t.alt as f64,
            _ => {
                self.text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "Invalid coord frame in SET_POSTION_TARGET_GLOBAL_INT",
                );
                return;
            }
        };
        let z_ignored = t.type_mask.bits() & 0b100 != 0;
        if z_ignored || !alt.is_finite() {
            return;
        }
        if let Some(wp) = self.wp.as_mut() {
            wp.alt = alt;
        }
    }
}
