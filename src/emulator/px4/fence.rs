//! PX4's geofence: the uploaded polygons and circles plus the cylinder of
//! GF_MAX_HOR_DIST / GF_MAX_VER_DIST around home (each off at 0), always
//! checked once uploaded (src/modules/navigator/geofence.cpp); a new breach
//! in flight takes GF_ACTION (src/modules/navigator/geofence_params.c:
//! 0 none, 1 warning, 2 Hold, 3 Return, 4 terminate, 5 Land). The
//! STATUSTEXT's wording is not verified against PX4 SITL; PX4 streams no
//! FENCE_STATUS.

use super::parameters::*;
use mavlink::dialects::ardupilotmega::MavSeverity;

use super::{Nav, Px4};
use crate::emulator::fence::breach::{Limits, TYPE_ALT_MAX, TYPE_CIRCLE, TYPE_POLYGON};
use crate::emulator::fence::{zones, FenceAction};
use crate::model::Vec2;

impl Px4 {
    /// Fence types breached now (ArduPilot's FENCE_TYPE bits: 1 the
    /// vertical limit, 2 the horizontal one, 4 the uploaded zones).
    pub fn fence_breaches(&self) -> u8 {
        self.fence_monitor.breaches()
    }

    /// The fence store (items uploaded with the mission protocol).
    pub fn fence(&self) -> &crate::emulator::fence::FenceServer {
        &self.fence
    }

    pub(super) fn fence_check(&mut self, now: f64) {
        if self.fence_zones.0 != self.fence.generation() {
            self.fence_zones = (
                self.fence.generation(),
                zones(self.fence.items(), &self.home),
            );
        }
        let hor = self.params.get(GF_MAX_HOR_DIST) as f64;
        let ver = self.params.get(GF_MAX_VER_DIST) as f64;
        let mut enabled = TYPE_POLYGON;
        if hor > 0.0 {
            enabled |= TYPE_CIRCLE;
        }
        if ver > 0.0 {
            enabled |= TYPE_ALT_MAX;
        }
        let lim = Limits {
            enabled,
            alt_max_m: ver,
            radius_m: hor,
            zones: &self.fence_zones.1,
            union: false,
        };
        let pos = Vec2::new(self.frame.pos.x, self.frame.pos.y);
        let boot_ms = ((now - self.boot_at) * 1000.0).max(0.0) as u32;
        let check = self
            .fence_monitor
            .check(&lim, pos, self.frame.pos.z, boot_ms);
        if check.new == 0 || !self.armed || self.frame.on_ground() {
            return;
        }
        let Some(action) = FenceAction::px4(self.params.get(GF_ACTION)) else {
            return;
        };
        self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Geofence breached");
        match action {
            FenceAction::Hold => {
                // A new hold point where the breach was seen, even when
                // the vehicle was already in Hold flying a reposition.
                self.enter(Nav::Hold, now);
                self.target = Some(self.frame.pos);
                self.leg_speed = None;
            }
            FenceAction::Rtl => self.enter(Nav::Rtl, now),
            FenceAction::Land => self.enter(Nav::Land, now),
            FenceAction::Terminate => {
                // Flight termination: motors off, the vehicle comes down
                // disarmed and stays talking.
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Flight termination active",
                );
                self.armed = false;
            }
            _ => {}
        }
    }
}
