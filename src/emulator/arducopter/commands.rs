//! ArduCopter's answers to modes and commands: SET_MODE and DO_SET_MODE,
//! arming rules, takeoff, reposition, speed, message requests, and the
//! guided position target.

// Deprecated commands and frames that real clients still send.
#![allow(deprecated)]

use super::parameters::*;
use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavResult, MavSeverity};

use super::{
    allows_arming, mode, mode_name, requires_position, ArduCopter, RtlStage, FORCE_ARM, KNOWN_MODES,
};
use crate::emulator::multicopter::Enu;
use crate::emulator::streams::ids;

impl ArduCopter {
    pub(super) fn set_mode(&mut self, m: u32, now: f64) -> MavResult {
        if !KNOWN_MODES.contains(&m) {
            return MavResult::MAV_RESULT_DENIED;
        }
        // Any mode while disarmed (the arming checks catch what is
        // missing); armed, a position mode needs the estimate
        // (`Copter::set_mode`).
        if self.armed && requires_position(m) && !self.pos_ready(now) {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Mode change to {} failed: requires position", mode_name(m)),
            );
            return MavResult::MAV_RESULT_FAILED;
        }
        // Entering another mode initialises its navigation at the default
        // speed; the same mode again is no change (`Copter::set_mode`).
        if m != self.mode {
            self.speed_cms = None;
        }
        self.mode = m;
        self.mode_since = now;
        self.guided_vel = None;
        match m {
            mode::GUIDED | mode::LOITER | mode::BRAKE => self.target = Some(self.frame.pos),
            mode::RTL => self.rtl = RtlStage::Climb,
            mode::CIRCLE => {
                // Centre CIRCLE_RADIUS ahead of the vehicle.
                let r = self.params.get(CIRCLE_RADIUS) as f64 / 100.0;
                let ahead = Enu::new(self.frame.yaw.sin(), self.frame.yaw.cos(), 0.0) * r;
                let c = self.frame.pos + ahead;
                let angle = (self.frame.pos.x - c.x).atan2(self.frame.pos.y - c.y);
                self.circle = Some((c, angle));
            }
            _ => {}
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    pub(super) fn command(
        &mut self,
        cmd: MavCmd,
        p: [f32; 7],
        int: Option<(i32, i32, f32)>,
        now: f64,
    ) -> MavResult {
        use MavCmd::*;
        match cmd {
            MAV_CMD_COMPONENT_ARM_DISARM => {
                if p[0] == 1.0 {
                    self.arm(p[1] == FORCE_ARM, now)
                } else if p[0] == 0.0 {
                    if self.frame.on_ground() || p[1] == FORCE_ARM {
                        self.disarm("Disarming motors");
                        MavResult::MAV_RESULT_ACCEPTED
                    } else {
                        MavResult::MAV_RESULT_FAILED
                    }
                } else {
                    MavResult::MAV_RESULT_DENIED
                }
            }
            MAV_CMD_DO_SET_MODE => {
                if !p[1].is_finite() || p[1] < 0.0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                self.set_mode(p[1] as u32, now)
            }
            MAV_CMD_NAV_TAKEOFF => {
                let alt = p[6];
                if !alt.is_finite() || alt <= 0.0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                if self.mode != mode::GUIDED || !self.armed || !self.frame.on_ground() {
                    return MavResult::MAV_RESULT_FAILED;
                }
                self.target = Some(Enu::new(self.frame.pos.x, self.frame.pos.y, alt as f64));
                self.guided_vel = None;
                self.landed_since = None;
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_NAV_RETURN_TO_LAUNCH => self.set_mode(mode::RTL, now),
            MAV_CMD_NAV_LAND => self.set_mode(mode::LAND, now),
            MAV_CMD_DO_REPOSITION => {
                let Some((lat, lon, z)) = int else {
                    return MavResult::MAV_RESULT_UNSUPPORTED;
                };
                if !z.is_finite() || lat == 0 && lon == 0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                if (p[1] as u32) & 1 == 1
                    && self.mode != mode::GUIDED
                    && self.set_mode(mode::GUIDED, now) != MavResult::MAV_RESULT_ACCEPTED
                {
                    return MavResult::MAV_RESULT_FAILED;
                }
                if self.mode != mode::GUIDED || !self.armed {
                    return MavResult::MAV_RESULT_FAILED;
                }
                let xy = self.home.to_local(lat as f64 / 1e7, lon as f64 / 1e7);
                self.target = Some(Enu::new(xy.x, xy.y, z as f64 - self.home.alt_m));
                self.guided_vel = None;
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_DO_CHANGE_SPEED => {
                if !(p[1].is_finite() && p[1] > 0.0) {
                    return MavResult::MAV_RESULT_DENIED;
                }
                self.speed_cms = Some(p[1] as f64 * 100.0);
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_SET_MESSAGE_INTERVAL => {
                if self.streams.set_message_interval(p[0], p[1], now) {
                    MavResult::MAV_RESULT_ACCEPTED
                } else {
                    MavResult::MAV_RESULT_DENIED
                }
            }
            MAV_CMD_REQUEST_MESSAGE => {
                if !p[0].is_finite() {
                    return MavResult::MAV_RESULT_DENIED;
                }
                match self.snapshot(now).message(p[0] as u32) {
                    Some(m) => {
                        self.out.push_back(m);
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    None => MavResult::MAV_RESULT_UNSUPPORTED,
                }
            }
            MAV_CMD_GET_HOME_POSITION => {
                if let Some(m) = self.snapshot(now).message(ids::HOME_POSITION) {
                    self.out.push_back(m);
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                if let Some(m) = self.snapshot(now).message(ids::AUTOPILOT_VERSION) {
                    self.out.push_back(m);
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_DO_FENCE_ENABLE => self.fence_command(p[0]),
            // ArduCopter has no DO_ORBIT; unknown commands alike.
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        }
    }

    pub(super) fn arm(&mut self, force: bool, now: f64) -> MavResult {
        if self.armed {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        // The pre-arm checks, then the arm checks (`AP_Arming::arm`); a
        // forced arm still runs the mandatory position check
        // (`AP_Arming_Copter::mandatory_checks`).
        let failure = if force {
            (requires_position(self.mode) && !self.pos_ready(now))
                .then_some("Need Position Estimate")
        } else {
            self.prearm_failure(now)
        };
        if let Some(reason) = failure {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("Arm: {reason}"),
            );
            return MavResult::MAV_RESULT_FAILED;
        }
        if !force && !allows_arming(self.mode) {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("Arm: {} mode not armable", mode_name(self.mode)),
            );
            return MavResult::MAV_RESULT_FAILED;
        }
        self.armed = true;
        self.landed_since = Some(now);
        self.target = Some(self.frame.pos);
        self.text(MavSeverity::MAV_SEVERITY_INFO, "Arming motors");
        if let Some(m) = self.snapshot(now).message(ids::HOME_POSITION) {
            self.out.push_back(m);
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    pub(super) fn disarm(&mut self, why: &str) {
        if self.armed {
            self.armed = false;
            self.text(MavSeverity::MAV_SEVERITY_INFO, why);
        }
        self.landed_since = None;
    }

    /// SET_POSITION_TARGET_GLOBAL_INT in GUIDED: a position target, or a
    /// position + velocity target whose velocity is a feed-forward that
    /// also moves the target on (ArduCopter's `set_destination_posvel`).
    /// Velocity-only and acceleration targets are not emulated.
    pub(super) fn position_target(
        &mut self,
        t: &apm::SET_POSITION_TARGET_GLOBAL_INT_DATA,
        now: f64,
    ) {
        use apm::MavFrame::*;
        if self.mode != mode::GUIDED {
            return;
        }
        // A group is ignored if any of its bits is set (position: bits 0-2,
        // velocity: bits 3-5).
        let mask = t.type_mask.bits();
        if mask & 0b111 != 0 {
            return;
        }
        let xy = self
            .home
            .to_local(t.lat_int as f64 / 1e7, t.lon_int as f64 / 1e7);
        let up = match t.coordinate_frame {
            MAV_FRAME_GLOBAL_RELATIVE_ALT_INT | MAV_FRAME_GLOBAL_RELATIVE_ALT => t.alt as f64,
            MAV_FRAME_GLOBAL_INT | MAV_FRAME_GLOBAL => t.alt as f64 - self.home.alt_m,
            _ => return,
        };
        if !up.is_finite() || t.lat_int == 0 && t.lon_int == 0 {
            return;
        }
        // NED m/s in the message; ENU here.
        let vel = Enu::new(t.vy as f64, t.vx as f64, -t.vz as f64);
        self.guided_vel =
            (mask & 0b111000 == 0 && vel.iter().all(|v| v.is_finite())).then_some((vel, now));
        self.target = Some(Enu::new(xy.x, xy.y, up));
    }
}
