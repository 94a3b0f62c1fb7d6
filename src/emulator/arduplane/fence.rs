//! ArduPlane's fence (ArduPlane/fence.cpp, `Plane::fence_check`): the
//! fences FENCE_ENABLE and FENCE_TYPE choose (the polygon alone by
//! default), a new breach while armed and flying prints `"<fences>
//! breached"` and takes FENCE_ACTION: 1 (and 8 without a landing sequence)
//! RTL, 6 and 7 GUIDED to the fence's return point (its RETURN_POINT item,
//! else the centre of the first inclusion polygon), 0 report only.
//! FENCE_STATUS at once on a new breach and on the EXTENDED_STATUS stream
//! while the fence is enabled. The altitude of the GUIDED return (here
//! FENCE_RET_ALT when set, else the current altitude) is not verified.

use super::parameters::*;
use mavlink::dialects::ardupilotmega::{MavResult, MavSeverity};

use super::{mode, ArduPlane, Waypoint};
use crate::emulator::fence::breach::{ardupilot_fence_present, fence_names, Limits};
use crate::emulator::fence::{return_point, FenceAction, FenceServer};
use crate::model::Vec2;

impl ArduPlane {
    /// The fence is on: FENCE_ENABLE, or MAV_CMD_DO_FENCE_ENABLE since.
    pub(super) fn fence_enabled(&self) -> bool {
        self.fence_switch.enabled(self.params.get(FENCE_ENABLE))
    }

    /// MAV_CMD_DO_FENCE_ENABLE.
    pub(super) fn fence_command(&mut self, p1: f32) -> MavResult {
        let present = ardupilot_fence_present(&self.params, &self.fence);
        let param = self.params.get(FENCE_ENABLE);
        self.fence_switch.command(p1, param, present)
    }

    /// Fence types breached now (FENCE_TYPE bits).
    pub fn fence_breaches(&self) -> u8 {
        self.fence_monitor.breaches()
    }

    /// The fence store (items uploaded with the mission protocol).
    pub fn fence(&self) -> &FenceServer {
        &self.fence
    }

    pub(super) fn fence_check(&mut self, now: f64) {
        if !self.fence_enabled() {
            self.fence_monitor.clear();
            return;
        }
        let zones = self.fence_zones.get(&self.fence, &self.home);
        let lim = Limits::ardupilot(&self.params, zones);
        let pos = Vec2::new(self.frame.pos.x, self.frame.pos.y);
        let boot_ms = ((now - self.boot_at) * 1000.0).max(0.0) as u32;
        let check = self
            .fence_monitor
            .check(&lim, pos, self.frame.pos.z, boot_ms);
        if check.new == 0 || !self.armed || !self.frame.airborne {
            return;
        }
        self.out.push_back(self.fence_monitor.status());
        let text = format!("{} breached", fence_names(check.new));
        self.text(MavSeverity::MAV_SEVERITY_NOTICE, &text);
        match FenceAction::plane(self.params.get(FENCE_ACTION)) {
            FenceAction::Rtl => {
                self.set_mode(mode::RTL);
            }
            FenceAction::Guided => {
                let Some(xy) = return_point(self.fence.items(), &self.home) else {
                    self.set_mode(mode::RTL);
                    return;
                };
                let ret_alt = self.params.get(FENCE_RET_ALT) as f64;
                let alt = if ret_alt > 0.0 {
                    ret_alt
                } else {
                    self.frame.pos.z
                };
                self.set_mode(mode::GUIDED);
                self.set_guided_wp(Waypoint {
                    xy,
                    alt,
                    ccw: false,
                });
            }
            _ => {}
        }
    }
}
