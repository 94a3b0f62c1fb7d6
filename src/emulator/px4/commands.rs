//! PX4's answers to mode changes and commands, as its Commander and
//! Navigator give them: a rejected mode change or arming is
//! TEMPORARILY_REJECTED, DO_REPOSITION without its mode-switch flag is
//! UNSUPPORTED, an arming command with a parameter that is neither 0 nor 1
//! gets no answer at all.

#![allow(deprecated)]

use super::parameters::*;
use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavFrame, MavResult, MavSeverity};

use super::{Nav, Orbit, Px4, RtlStage, FORCE_ARM, LINK_API, LINK_GCS, ORBIT_EXECUTION_STATUS};
use crate::emulator::multicopter::Enu;
use crate::emulator::streams::ids;
use crate::emulator::vehicle::Link;

/// A COMMAND_INT's position: x, y (degrees * 1e7), z and its frame.
pub(super) type IntPos = (i32, i32, f32, MavFrame);

impl Px4 {
    /// Change to PX4 main mode `main`, sub mode `sub`.
    pub(super) fn set_mode(&mut self, main: u32, sub: u32, now: f64) -> MavResult {
        let nav = match (main, sub) {
            (4, 3) => Nav::Hold,
            (4, 2) => Nav::Takeoff,
            (4, 5) => Nav::Rtl,
            (4, 6) => Nav::Land,
            (6, _) => {
                if !self.setpoints_streaming(now) {
                    self.text(
                        MavSeverity::MAV_SEVERITY_CRITICAL,
                        "Switching to Offboard is currently not available",
                    );
                    return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
                }
                Nav::Offboard
            }
            // Manual modes need a pilot (no RC here); a mission needs a
            // mission; unknown auto sub modes are refused.
            _ => return MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
        };
        if !self.pos_ready(now) {
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        self.enter(nav, now);
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Switch the navigation state, setting up what it flies.
    pub(super) fn enter(&mut self, nav: Nav, now: f64) {
        if nav != Nav::Orbit && self.orbit.take().is_some() {
            self.streams[LINK_API as usize].set(ORBIT_EXECUTION_STATUS, None, now);
            self.streams[LINK_GCS as usize].set(ORBIT_EXECUTION_STATUS, None, now);
        }
        match nav {
            Nav::Hold => {
                if self.nav != Nav::Hold || self.target.is_none() {
                    self.target = Some(self.frame.pos);
                }
                self.leg_speed = None;
            }
            Nav::Rtl => {
                self.rtl = RtlStage::Climb;
                self.leg_speed = None;
            }
            Nav::Takeoff => {
                let alt = self.params.get(MIS_TAKEOFF_ALT) as f64;
                self.target = Some(Enu::new(self.frame.pos.x, self.frame.pos.y, alt));
            }
            Nav::Offboard => self.target = Some(self.frame.pos),
            Nav::Land | Nav::Orbit => {}
        }
        self.nav = nav;
    }

    /// Offboard needs setpoints at 2 Hz or more before the switch.
    pub(super) fn setpoints_streaming(&self, now: f64) -> bool {
        let recent = self.setpoints.iter().filter(|t| now - **t <= 1.0).count();
        self.setpoints.back().is_some_and(|t| now - t <= 0.5) && recent >= 2
    }

    /// Handle a command; `None` when PX4 sends no COMMAND_ACK.
    pub(super) fn command(
        &mut self,
        link: u8,
        cmd: MavCmd,
        p: [f32; 7],
        int: Option<IntPos>,
        now: f64,
    ) -> Option<MavResult> {
        use MavCmd::*;
        use MavResult::*;
        Some(match cmd {
            MAV_CMD_COMPONENT_ARM_DISARM => {
                let action = p[0].round();
                if action == 1.0 {
                    self.arm(now)
                } else if action == 0.0 {
                    if self.frame.on_ground() || p[1].round() == FORCE_ARM {
                        self.disarm("Disarmed by external command");
                        MAV_RESULT_ACCEPTED
                    } else {
                        MAV_RESULT_TEMPORARILY_REJECTED
                    }
                } else {
                    self.text(
                        MavSeverity::MAV_SEVERITY_CRITICAL,
                        "Unsupported ARM_DISARM param",
                    );
                    return None;
                }
            }
            MAV_CMD_DO_SET_MODE => {
                let base = if p[0].is_finite() { p[0] as u32 } else { 0 };
                if base & 1 == 0 {
                    // Base-mode-only requests: nothing the emulator flies.
                    return Some(MAV_RESULT_ACCEPTED);
                }
                let main = if p[1].is_finite() { p[1] as u32 } else { 0 };
                let sub = if p[2].is_finite() { p[2] as u32 } else { 0 };
                if main == 0 {
                    return Some(MAV_RESULT_ACCEPTED);
                }
                self.set_mode(main, sub, now)
            }
            MAV_CMD_NAV_TAKEOFF => {
                if !self.pos_ready(now) {
                    return Some(MAV_RESULT_TEMPORARILY_REJECTED);
                }
                self.enter(Nav::Takeoff, now);
                let alt = if p[6].is_finite() {
                    p[6] as f64 - self.home.alt_m
                } else {
                    let alt = self.params.get(MIS_TAKEOFF_ALT);
                    self.text(
                        MavSeverity::MAV_SEVERITY_INFO,
                        &format!("Using default takeoff altitude: {alt:.1} m"),
                    );
                    alt as f64
                };
                let (x, y) = (self.frame.pos.x, self.frame.pos.y);
                self.target = Some(Enu::new(x, y, alt.max(self.frame.pos.z)));
                MAV_RESULT_ACCEPTED
            }
            MAV_CMD_NAV_LAND => self.mode_command(Nav::Land, "Landing at current position", now),
            MAV_CMD_NAV_RETURN_TO_LAUNCH => self.mode_command(Nav::Rtl, "Returning to launch", now),
            MAV_CMD_DO_REPOSITION => {
                let flags = if p[1].is_finite() { p[1] as u32 } else { 0 };
                if flags != 1 {
                    return Some(MAV_RESULT_UNSUPPORTED);
                }
                if !self.pos_ready(now) {
                    return Some(MAV_RESULT_TEMPORARILY_REJECTED);
                }
                self.enter(Nav::Hold, now);
                if self.armed && !self.frame.on_ground() {
                    let target = self.global_point(p, int);
                    self.target = Some(target);
                    self.leg_speed = (p[0].is_finite() && p[0] > 0.0).then_some(p[0] as f64);
                }
                MAV_RESULT_ACCEPTED
            }
            MAV_CMD_DO_ORBIT => self.orbit_command(p, int, now),
            MAV_CMD_DO_CHANGE_SPEED => {
                if !(p[1].is_finite() && p[1] > 0.0) {
                    return Some(MAV_RESULT_DENIED);
                }
                self.leg_speed = Some(p[1] as f64);
                MAV_RESULT_ACCEPTED
            }
            MAV_CMD_SET_MESSAGE_INTERVAL => {
                if !self.streams[link as usize].set_message_interval(p[0], p[1], now) {
                    return Some(MAV_RESULT_DENIED);
                }
                MAV_RESULT_ACCEPTED
            }
            MAV_CMD_REQUEST_MESSAGE => {
                if !p[0].is_finite() {
                    return Some(MAV_RESULT_DENIED);
                }
                self.reply_message(link, p[0] as u32, now)
            }
            MAV_CMD_GET_HOME_POSITION => self.reply_message(link, ids::HOME_POSITION, now),
            MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                self.reply_message(link, ids::AUTOPILOT_VERSION, now)
            }
            _ => MAV_RESULT_UNSUPPORTED,
        })
    }

    fn mode_command(&mut self, nav: Nav, text: &str, now: f64) -> MavResult {
        if !self.pos_ready(now) {
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        self.text(MavSeverity::MAV_SEVERITY_INFO, text);
        self.enter(nav, now);
        MavResult::MAV_RESULT_ACCEPTED
    }

    fn reply_message(&mut self, link: u8, id: u32, now: f64) -> MavResult {
        match self.message(id, now) {
            Some(m) => {
                self.out.push_back((Link::Only(link), m));
                MavResult::MAV_RESULT_ACCEPTED
            }
            None => MavResult::MAV_RESULT_UNSUPPORTED,
        }
    }

    /// The point of a command's params 5-7 (COMMAND_INT x/y/z or COMMAND_LONG
    /// degrees), in local ENU; missing fields keep the current position's.
    fn global_point(&self, p: [f32; 7], int: Option<IntPos>) -> Enu {
        let here = self.frame.pos;
        let (latlon, z, frame) = match int {
            Some((x, y, z, frame)) => {
                let valid = !(x == 0 && y == 0) && x != i32::MAX && y != i32::MAX;
                (valid.then(|| (x as f64 / 1e7, y as f64 / 1e7)), z, frame)
            }
            None => {
                let valid = p[4].is_finite() && p[5].is_finite();
                let ll = valid.then(|| (p[4] as f64, p[5] as f64));
                (ll, p[6], MavFrame::MAV_FRAME_GLOBAL)
            }
        };
        let up = match frame {
            _ if !z.is_finite() => here.z,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => z as f64,
            _ => z as f64 - self.home.alt_m,
        };
        match latlon.map(|(la, lo)| self.home.to_local(la, lo)) {
            Some(xy) => Enu::new(xy.x, xy.y, up),
            None => Enu::new(here.x, here.y, up),
        }
    }

    fn orbit_command(&mut self, p: [f32; 7], int: Option<IntPos>, now: f64) -> MavResult {
        let max = self.params.get(MC_ORBIT_RAD_MAX) as f64;
        let radius = if p[0].is_finite() { p[0] as f64 } else { 10.0 };
        if !(1.0..=max).contains(&radius.abs()) {
            return MavResult::MAV_RESULT_DENIED;
        }
        if !self.pos_ready(now) || !self.armed || self.frame.on_ground() {
            self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Orbit command rejected");
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        let speed = if p[1].is_finite() && p[1] != 0.0 {
            (p[1] as f64).abs()
        } else {
            1.0
        };
        let centre = self.global_point(p, int);
        self.enter(Nav::Orbit, now);
        self.orbit = Some(Orbit {
            centre,
            radius,
            speed: speed.min(10.0),
        });
        self.streams[LINK_API as usize].set(ORBIT_EXECUTION_STATUS, Some(0.2), now);
        self.streams[LINK_GCS as usize].set(ORBIT_EXECUTION_STATUS, Some(0.5), now);
        MavResult::MAV_RESULT_ACCEPTED
    }

    pub(super) fn arm(&mut self, now: f64) -> MavResult {
        if self.armed {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        // PX4 runs the pre-flight checks on every external arm request,
        // forced or not.
        if !self.pos_ready(now) {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Arming denied: Resolve system health failures first",
            );
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        self.armed = true;
        self.armed_at = now;
        self.landed_since = None;
        if self.nav == Nav::Hold {
            self.target = Some(self.frame.pos);
        }
        self.text(MavSeverity::MAV_SEVERITY_INFO, "Armed by external command");
        if let Some(m) = self.message(ids::HOME_POSITION, now) {
            self.out.push_back((Link::All, m));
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

    /// SET_POSITION_TARGET_LOCAL_NED (offboard setpoints, NED from home).
    pub(super) fn setpoint_local(&mut self, t: &apm::SET_POSITION_TARGET_LOCAL_NED_DATA, now: f64) {
        let mask = t.type_mask.bits();
        let sp = if mask & 0b111 == 0 {
            Some(super::Offboard::Position(Enu::new(
                t.y as f64,
                t.x as f64,
                -t.z as f64,
            )))
        } else if mask & 0b111000 == 0 {
            Some(super::Offboard::Velocity(Enu::new(
                t.vy as f64,
                t.vx as f64,
                -t.vz as f64,
            )))
        } else {
            None
        };
        self.offboard_setpoint(sp, now);
    }

    /// SET_POSITION_TARGET_GLOBAL_INT (offboard setpoints).
    pub(super) fn setpoint_global(
        &mut self,
        t: &apm::SET_POSITION_TARGET_GLOBAL_INT_DATA,
        now: f64,
    ) {
        use MavFrame::*;
        if t.type_mask.bits() & 0b111 != 0 || t.lat_int == 0 && t.lon_int == 0 {
            return self.offboard_setpoint(None, now);
        }
        let xy = self
            .home
            .to_local(t.lat_int as f64 / 1e7, t.lon_int as f64 / 1e7);
        let up = match t.coordinate_frame {
            MAV_FRAME_GLOBAL_RELATIVE_ALT_INT | MAV_FRAME_GLOBAL_RELATIVE_ALT => t.alt as f64,
            _ => t.alt as f64 - self.home.alt_m,
        };
        let sp = up
            .is_finite()
            .then(|| super::Offboard::Position(Enu::new(xy.x, xy.y, up)));
        self.offboard_setpoint(sp, now);
    }

    fn offboard_setpoint(&mut self, sp: Option<super::Offboard>, now: f64) {
        let Some(sp) = sp.filter(|s| s.finite()) else {
            return;
        };
        self.setpoints.push_back(now);
        while self.setpoints.len() > 8 {
            self.setpoints.pop_front();
        }
        self.offboard = Some(sp);
    }
}
