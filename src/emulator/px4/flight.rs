//! PX4's flight logic: the physics loop at 50 Hz, the setpoint of each
//! navigation state, the heartbeat and per-link streams, the battery and
//! offboard-loss failsafes and the automatic disarm after landing.

#![allow(deprecated)]

use super::parameters::*;
use mavlink::dialects::ardupilotmega::{self as apm, MavMessage, MavSeverity};

use super::{
    Nav, Offboard, Px4, RtlStage, LINK_API, LINK_GCS, ORBIT_EXECUTION_STATUS, ORBIT_SPEED_FACTOR,
    PHYSICS_DT,
};
use crate::emulator::multicopter::{Enu, Setpoint};
use crate::emulator::streams::ids;
use crate::emulator::vehicle::Link;
use crate::model::Vec2;

/// Below this height PX4 descends at MPC_LAND_SPEED (MPC_LAND_ALT2).
const LAND_SLOW_ALT_M: f64 = 5.0;

impl Px4 {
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
            // Restarting on the ground: nothing goes out.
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
        let link = Link::Only(self.fence_link);
        let fence = self.fence.poll(now);
        self.out.extend(fence.into_iter().map(|m| (link, m)));
        while self.last_step + PHYSICS_DT <= now {
            self.last_step += PHYSICS_DT;
            self.physics(self.last_step);
            if self.dead {
                return;
            }
            self.emit_due(self.last_step);
        }
    }

    fn emit_due(&mut self, t: f64) {
        if self.last_heartbeat.is_none_or(|h| t - h >= 1.0 - 1e-9) {
            self.last_heartbeat = Some(t);
            let hb = self.heartbeat(t);
            self.out.push_back((Link::All, hb));
        }
        if !self.ready_sent && self.pos_ready(t) {
            self.ready_sent = true;
            if let Some(m) = self.message(ids::HOME_POSITION, t) {
                self.out.push_back((Link::All, m));
            }
        }
        for link in [LINK_API, LINK_GCS] {
            let due = self.streams[link as usize].due(t);
            for id in due {
                if let Some(m) = self.message(id, t) {
                    self.out.push_back((Link::Only(link), m));
                }
            }
        }
    }

    /// PX4's HEARTBEAT: base mode 29 (+128 armed) in the auto modes, 17 in
    /// orbit (POSCTL), custom mode `sub << 24 | main << 16`.
    fn heartbeat(&self, now: f64) -> MavMessage {
        use apm::MavModeFlag as F;
        let mut base = F::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | F::MAV_MODE_FLAG_STABILIZE_ENABLED;
        if self.nav != Nav::Orbit {
            base |= F::MAV_MODE_FLAG_AUTO_ENABLED | F::MAV_MODE_FLAG_GUIDED_ENABLED;
        }
        if self.armed {
            base |= F::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        let status = if !self.boot.initialised(self.since_boot(now)) {
            apm::MavState::MAV_STATE_BOOT
        } else if self.failsafe {
            apm::MavState::MAV_STATE_CRITICAL
        } else if self.armed {
            apm::MavState::MAV_STATE_ACTIVE
        } else {
            apm::MavState::MAV_STATE_STANDBY
        };
        MavMessage::HEARTBEAT(apm::HEARTBEAT_DATA {
            custom_mode: self.nav.custom_mode(),
            mavtype: apm::MavType::MAV_TYPE_QUADROTOR,
            autopilot: apm::MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: base,
            system_status: status,
            mavlink_version: 3,
        })
    }

    /// The message with id `id` as PX4 sends it.
    pub(super) fn message(&self, id: u32, now: f64) -> Option<MavMessage> {
        if id == ORBIT_EXECUTION_STATUS {
            let o = self.orbit?;
            let (lat, lon) = self.home.to_wgs84(Vec2::new(o.centre.x, o.centre.y));
            return Some(MavMessage::ORBIT_EXECUTION_STATUS(
                apm::ORBIT_EXECUTION_STATUS_DATA {
                    time_usec: ((now - self.boot_at) * 1e6) as u64,
                    radius: o.radius as f32,
                    x: (lat * 1e7).round() as i32,
                    y: (lon * 1e7).round() as i32,
                    z: (o.centre.z + self.home.alt_m) as f32,
                    frame: apm::MavFrame::MAV_FRAME_GLOBAL,
                },
            ));
        }
        if id == ids::HEARTBEAT {
            return Some(self.heartbeat(now));
        }
        self.snapshot(now).message(id)
    }

    fn physics(&mut self, now: f64) {
        let lim = self.limits();
        let flying = self.armed && !self.frame.on_ground();
        let sp = if !self.armed {
            Setpoint::Land { rate: 5.0 }
        } else {
            self.setpoint()
        };
        let mut lim = lim;
        if self.nav == Nav::Takeoff {
            lim.climb_mps = self.params.get(MPC_TKO_SPEED) as f64;
        }
        self.frame.step(PHYSICS_DT, sp, &lim);
        self.battery
            .drain(PHYSICS_DT, self.armed, flying, self.frame.vel.z);
        if self.battery.empty() {
            self.dead = true;
            return;
        }
        self.failsafes(now);
        self.fence_check(now);
        self.auto_disarm(now);
    }

    fn setpoint(&mut self) -> Setpoint {
        let pos = self.frame.pos;
        match self.nav {
            Nav::Hold => match self.target {
                Some(t) if !(self.frame.on_ground() && t.z <= 0.5) => Setpoint::Position(t),
                _ => Setpoint::Hold,
            },
            Nav::Takeoff => {
                let t = self.target.unwrap_or(pos);
                if (pos.z - t.z).abs() < 0.3 {
                    self.text(MavSeverity::MAV_SEVERITY_INFO, "Takeoff complete, holding");
                    // Hold where the takeoff ends.
                    self.nav = Nav::Hold;
                }
                Setpoint::Position(t)
            }
            Nav::Land => Setpoint::Land {
                rate: self.land_rate(),
            },
            Nav::Rtl => self.rtl_setpoint(),
            Nav::Orbit => self.orbit_setpoint(),
            Nav::Offboard => match self.offboard {
                Some(Offboard::Position(t)) => Setpoint::Position(t),
                Some(Offboard::Velocity(v)) => Setpoint::Velocity(v),
                None => Setpoint::Hold,
            },
        }
    }

    fn land_rate(&self) -> f64 {
        if self.frame.pos.z > LAND_SLOW_ALT_M {
            self.params.get(MPC_Z_VEL_MAX_DN) as f64
        } else {
            self.params.get(MPC_LAND_SPEED) as f64
        }
    }

    fn rtl_setpoint(&mut self) -> Setpoint {
        let pos = self.frame.pos;
        let ret_alt = (self.params.get(RTL_RETURN_ALT) as f64).max(pos.z);
        match self.rtl {
            RtlStage::Climb => {
                if pos.z >= ret_alt - 0.5 || self.frame.on_ground() {
                    self.rtl = RtlStage::Return;
                }
                Setpoint::Position(Enu::new(pos.x, pos.y, ret_alt))
            }
            RtlStage::Return => {
                let horiz = Enu::new(pos.x, pos.y, 0.0).norm();
                if horiz < 1.0 && self.frame.vel.norm() < 0.5 {
                    self.rtl = RtlStage::Descend;
                }
                Setpoint::Position(Enu::new(0.0, 0.0, pos.z))
            }
            RtlStage::Descend => Setpoint::Land {
                rate: self.land_rate(),
            },
        }
    }

    /// Follow the orbit's circle at its speed, clockwise for a positive
    /// radius, holding the orbit's altitude: the tangent at the vehicle's
    /// bearing from the centre plus a correction towards the circle; the
    /// speed is the one asked times [`ORBIT_SPEED_FACTOR`] (as flown on
    /// SITL), limited so that the centripetal acceleration stays within
    /// MPC_ACC_HOR.
    fn orbit_setpoint(&mut self) -> Setpoint {
        let Some(o) = self.orbit else {
            return Setpoint::Hold;
        };
        let r = o.radius.abs();
        let dir = o.radius.signum();
        let acc = self.params.get(MPC_ACC_HOR) as f64;
        let v = (o.speed * ORBIT_SPEED_FACTOR).min((acc * r).sqrt());
        let d = self.frame.pos - o.centre;
        let dist = d.x.hypot(d.y).max(1e-3);
        let bearing = d.x.atan2(d.y);
        let outward = Enu::new(d.x / dist, d.y / dist, 0.0);
        let tangent = Enu::new(bearing.cos(), -bearing.sin(), 0.0) * (dir * v);
        let radial = outward * ((r - dist) * 0.8).clamp(-v.max(2.0), v.max(2.0));
        let mut vel = tangent + radial;
        vel.z = o.centre.z - self.frame.pos.z;
        Setpoint::Velocity(vel)
    }

    fn failsafes(&mut self, now: f64) {
        if !self.armed || self.frame.on_ground() {
            return;
        }
        // Offboard setpoints stopped: hold position.
        if self.nav == Nav::Offboard
            && self
                .setpoints
                .back()
                .is_none_or(|t| now - t > self.params.get(COM_OF_LOSS_T) as f64)
        {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Failsafe: offboard control lost, holding",
            );
            self.enter(Nav::Hold, now);
        }
        if self.failsafe || matches!(self.nav, Nav::Rtl | Nav::Land) {
            return;
        }
        // Remaining flight time below the time to return (COM_FLTT_LOW_ACT:
        // return), or the battery critical (COM_LOW_BAT_ACT).
        let home_dist = Vec2::new(self.frame.pos.x, self.frame.pos.y).norm();
        let to_home = home_dist / self.params.get(MPC_XY_CRUISE).max(0.5) as f64
            + self.frame.pos.z / self.params.get(MPC_Z_VEL_MAX_DN).max(0.1) as f64;
        let left = self.battery.time_remaining_s() as f64 / self.battery.drain_factor.max(1e-6);
        let critical = self.battery.remaining() < self.params.get(BAT_CRIT_THR) as f64;
        if left < to_home * 1.2 + 30.0 {
            self.failsafe = true;
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Remaining flight time low, returning to land",
            );
            self.enter(Nav::Rtl, now);
        } else if critical {
            self.failsafe = true;
            self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Battery level critical");
            match self.params.get(COM_LOW_BAT_ACT) as i32 {
                2 => self.enter(Nav::Land, now),
                1 | 3 => self.enter(Nav::Rtl, now),
                _ => {}
            }
        }
    }

    /// COM_DISARM_LAND after landing; COM_DISARM_PRFLT when armed and never
    /// taking off. After landing PX4 is back in Hold.
    fn auto_disarm(&mut self, now: f64) {
        if !self.armed || !self.frame.on_ground() {
            self.landed_since = None;
            return;
        }
        let since = *self.landed_since.get_or_insert(now);
        let landing =
            matches!(self.nav, Nav::Land) || self.nav == Nav::Rtl && self.rtl == RtlStage::Descend;
        let taking_off = matches!(self.nav, Nav::Takeoff)
            || self.target.is_some_and(|t| t.z > 0.5) && self.nav == Nav::Hold;
        if landing && now - since >= self.params.get(COM_DISARM_LAND) as f64 {
            self.disarm("Disarmed by landing");
            self.failsafe = false;
            self.target = Some(self.frame.pos);
            self.enter(Nav::Hold, now);
        } else if !landing
            && !taking_off
            && now - self.armed_at.max(since) >= self.params.get(COM_DISARM_PRFLT) as f64
        {
            self.disarm("Disarmed by auto preflight disarming");
        }
    }
}
