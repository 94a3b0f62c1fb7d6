//! ArduCopter's flight logic: the physics loop at 50 Hz, the setpoint of
//! each mode (GUIDED, LOITER, RTL, LAND, CIRCLE), battery failsafe and the
//! automatic disarm on the ground.

// Deprecated commands and frames that real clients still send.
#![allow(deprecated)]

use super::parameters::*;
use mavlink::dialects::ardupilotmega::{self as apm, MavSeverity};

use super::{mode, ArduCopter, RtlStage, PHYSICS_DT};
use crate::emulator::multicopter::{Enu, Limits, Setpoint};
use crate::emulator::streams::ids;
use crate::emulator::telemetry;

/// Position error gain of the position controller, 1/s (PSC_POSXY_P).
const POS_GAIN: f64 = 1.0;

impl ArduCopter {
    /// Advance the vehicle to `now` and queue what is due.
    pub fn step(&mut self, now: f64) {
        if self.dead {
            return;
        }
        let waiting = !self.armed && self.frame.on_ground() && self.battery.remaining() < 1.0;
        if self.turnaround.due(now, waiting) {
            self.battery = self.battery.recharged();
            self.reboot.request();
        }
        if self.reboot.take() {
            self.reset(now);
        }
        if self.reboot.silent(now) {
            // Restarting: the airframe flies on, nothing goes out.
            while self.last_step + PHYSICS_DT <= now {
                self.last_step += PHYSICS_DT;
                self.physics(self.last_step);
            }
            self.out.clear();
            return;
        }
        if self.last_heartbeat.is_none() {
            self.emit_due(now);
        }
        let fence = self.fence.poll(now);
        self.out.extend(fence);
        // Telemetry is due in simulated time: at a high speedup one wake-up
        // covers many physics ticks, each with its own messages.
        while self.last_step + PHYSICS_DT <= now {
            self.last_step += PHYSICS_DT;
            self.physics(self.last_step);
            if self.dead {
                return;
            }
            self.emit_due(self.last_step);
        }
    }

    /// Queue the heartbeat, events and streamed messages due at `t`.
    fn emit_due(&mut self, t: f64) {
        if self.last_heartbeat.is_none_or(|h| t - h >= 1.0 - 1e-9) {
            self.last_heartbeat = Some(t);
            self.out.push_back(telemetry::heartbeat_copter(
                self.mode,
                self.armed,
                self.system_status(t),
            ));
        }
        self.boot_events(t);
        let due = self.streams.due(t);
        if !due.is_empty() {
            let snap = self.snapshot(t);
            for id in due {
                if id == ids::FENCE_STATUS {
                    // Sent while the fence is enabled (`send_fence_status`).
                    if self.fence_enabled() {
                        self.out.push_back(self.fence_monitor.status());
                    }
                } else if let Some(m) = snap.message(id) {
                    self.out.push_back(m);
                }
            }
        }
    }

    /// The boot timeline's events at `t`: the mode switch read at the end
    /// of initialisation (a mode asked for before reverts to STABILIZE), the
    /// EKF's texts, home once it has a position, and "PreArm: ..." every
    /// 30 s while a check fails (docs/emulator.md, "Boot and pre-arm").
    fn boot_events(&mut self, t: f64) {
        let since = self.since_boot(t);
        if !self.boot_events[0] && self.boot.initialised(since) {
            self.boot_events[0] = true;
            let init_at = self.boot_at + self.boot.init_s;
            if !self.armed && self.mode != mode::STABILIZE && self.mode_since < init_at {
                self.set_mode(mode::STABILIZE, t);
            }
        }
        if !self.boot_events[1] && self.boot.origin(since) && !self.gps_lost {
            self.boot_events[1] = true;
            self.text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 origin set");
        }
        if !self.boot_events[2] && self.pos_ready(t) {
            self.boot_events[2] = true;
            self.text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 is using GPS");
            if let Some(m) = self.snapshot(t).message(ids::HOME_POSITION) {
                self.out.push_back(m);
            }
        }
        if !self.armed && self.prearm_report.due(since) {
            if let Some(reason) = self.prearm_failure(t) {
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    &format!("PreArm: {reason}"),
                );
            }
        }
    }

    fn system_status(&self, now: f64) -> apm::MavState {
        if !self.boot.initialised(self.since_boot(now)) {
            apm::MavState::MAV_STATE_BOOT
        } else if self.failsafe {
            apm::MavState::MAV_STATE_CRITICAL
        } else if self.armed {
            apm::MavState::MAV_STATE_ACTIVE
        } else {
            apm::MavState::MAV_STATE_STANDBY
        }
    }

    fn physics(&mut self, now: f64) {
        let lim = self.limits();
        let flying = self.armed && !self.frame.on_ground();
        let sp = if !self.armed {
            Setpoint::Land { rate: 5.0 }
        } else {
            self.setpoint(&lim, now)
        };
        self.frame.step(PHYSICS_DT, sp, &lim);
        self.battery
            .drain(PHYSICS_DT, self.armed, flying, self.frame.vel.z);
        if self.battery.empty() {
            self.dead = true;
            return;
        }
        // ArduCopter checks its fence at 25 Hz: every other 50 Hz tick.
        if (now / PHYSICS_DT).round() as u64 % 2 == 0 {
            self.fence_check(now);
        }
        if !self.failsafe && self.armed && self.battery.remaining() < 0.2 {
            self.failsafe = true;
            self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Battery 1 is low");
            match self.params.get(BATT_FS_LOW_ACT) as i32 {
                1 => {
                    self.set_mode(mode::LAND, now);
                }
                2 => {
                    self.set_mode(mode::RTL, now);
                }
                _ => {}
            }
        }
        // Landed and armed: disarm after DISARM_DELAY (LAND and RTL at once).
        let landed = self.frame.on_ground();
        if self.armed && landed {
            let since = *self.landed_since.get_or_insert(now);
            let delay = if matches!(self.mode, mode::LAND | mode::RTL) && self.mode_landing_done() {
                1.0
            } else {
                self.params.get(DISARM_DELAY) as f64
            };
            let taking_off =
                self.target.is_some_and(|t| t.z > 0.5) && matches!(self.mode, mode::GUIDED);
            if !taking_off && delay > 0.0 && now - since >= delay {
                self.disarm("Disarming motors");
            }
        } else if !landed {
            self.landed_since = None;
        }
    }

    fn mode_landing_done(&self) -> bool {
        self.mode == mode::LAND || self.rtl == RtlStage::Land
    }

    /// GUIDED with a position + velocity target: the target moves on with
    /// the velocity, which is also the controller's feed-forward; after
    /// GUID_TIMEOUT s without an update the velocity is zeroed and the
    /// copter stops at the target reached so far.
    fn posvel_setpoint(&mut self, target: Enu, vel: Enu, at: f64, now: f64) -> Setpoint {
        if now - at > self.params.get(GUID_TIMEOUT) as f64 {
            self.guided_vel = None;
            return Setpoint::Position(target);
        }
        let target = target + vel * PHYSICS_DT;
        self.target = Some(target);
        Setpoint::Velocity(vel + (target - self.frame.pos) * POS_GAIN)
    }

    fn setpoint(&mut self, lim: &Limits, now: f64) -> Setpoint {
        match self.mode {
            mode::GUIDED if !self.frame.on_ground() && self.guided_vel.is_some() => {
                match (self.target, self.guided_vel) {
                    (Some(t), Some((v, at))) => self.posvel_setpoint(t, v, at, now),
                    _ => Setpoint::Hold,
                }
            }
            mode::GUIDED | mode::LOITER | mode::BRAKE | mode::AUTO => match self.target {
                Some(t) if self.frame.on_ground() && t.z <= 0.5 => Setpoint::Hold,
                Some(t) => Setpoint::Position(t),
                None => Setpoint::Hold,
            },
            mode::LAND => Setpoint::Land {
                rate: self.params.get(LAND_SPEED) as f64 / 100.0,
            },
            mode::RTL => {
                let rtl_alt = (self.params.get(RTL_ALT) as f64 / 100.0).max(self.frame.pos.z);
                match self.rtl {
                    RtlStage::Climb => {
                        if self.frame.pos.z >= rtl_alt - 0.5 || self.frame.on_ground() {
                            self.rtl = RtlStage::Return;
                        }
                        Setpoint::Position(Enu::new(self.frame.pos.x, self.frame.pos.y, rtl_alt))
                    }
                    RtlStage::Return => {
                        let over_home = Enu::new(0.0, 0.0, self.frame.pos.z);
                        if Enu::new(self.frame.pos.x, self.frame.pos.y, 0.0).norm() < 1.0
                            && self.frame.vel.norm() < 0.5
                        {
                            self.rtl = RtlStage::Land;
                        }
                        Setpoint::Position(over_home)
                    }
                    RtlStage::Land => Setpoint::Land {
                        rate: self.params.get(LAND_SPEED) as f64 / 100.0,
                    },
                }
            }
            mode::CIRCLE => {
                let Some((c, angle)) = self.circle else {
                    return Setpoint::Hold;
                };
                let r = self.params.get(CIRCLE_RADIUS) as f64 / 100.0;
                let rate = (self.params.get(CIRCLE_RATE) as f64).to_radians();
                // Speed limited by the acceleration limit on the circle.
                let w = rate.abs().min((lim.accel_mps2 / r.max(1.0)).sqrt());
                let angle = angle + w * rate.signum() * PHYSICS_DT;
                self.circle = Some((c, angle));
                // Climb from the pilot's throttle: low stick (no RC) descends.
                let throttle = self.rc3.map(|(v, _)| v).unwrap_or(1000);
                let vz = if throttle < 1400 {
                    -lim.descent_mps
                } else if throttle > 1600 {
                    self.params.get(PILOT_SPEED_UP) as f64 / 100.0
                } else {
                    0.0
                };
                let p = Enu::new(
                    c.x + r * angle.sin(),
                    c.y + r * angle.cos(),
                    self.frame.pos.z,
                );
                let tangent = Enu::new(angle.cos(), -angle.sin(), 0.0) * (w * r * rate.signum());
                let v = tangent + (p - self.frame.pos) * 1.5;
                Setpoint::Velocity(Enu::new(v.x, v.y, vz))
            }
            _ => Setpoint::Hold,
        }
    }
}
