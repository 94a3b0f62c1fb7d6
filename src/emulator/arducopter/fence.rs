//! ArduCopter's fence: FENCE_ENABLE and FENCE_TYPE choose the fences
//! (maximum altitude, the circle of FENCE_RADIUS around home, the uploaded
//! polygons and circles), checked every other physics tick, 25 Hz, as
//! ArduCopter checks (`Copter::fence_checks_async`); a new breach while armed takes
//! FENCE_ACTION (ArduCopter/fence.cpp, `Copter::fence_check`): on the
//! ground disarm, more than 100 m out LAND, else RTL (LAND if RTL is
//! refused), LAND, or BRAKE; STATUSTEXT `"<fences> breached"` and "Fence
//! breach cleared" (NOTICE), FENCE_STATUS at once on a new breach and on
//! the EXTENDED_STATUS stream while the fence is enabled.

use super::parameters::*;
use mavlink::dialects::ardupilotmega::{MavResult, MavSeverity};

use super::{mode, ArduCopter};
use crate::emulator::fence::breach::{ardupilot_fence_present, fence_names, Limits};
use crate::emulator::fence::FenceAction;
use crate::model::Vec2;

impl ArduCopter {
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
        let landed = self.frame.on_ground();
        if check.cleared && !landed {
            self.text(MavSeverity::MAV_SEVERITY_NOTICE, "Fence breach cleared");
        }
        if check.new == 0 || !self.armed {
            return;
        }
        self.out.push_back(self.fence_monitor.status());
        if !landed {
            let text = format!("{} breached", fence_names(check.new));
            self.text(MavSeverity::MAV_SEVERITY_NOTICE, &text);
        }
        let action = FenceAction::copter(self.params.get(FENCE_ACTION), check.distance_m);
        if action == FenceAction::Report {
            return;
        }
        if landed {
            self.disarm("Disarming motors");
            return;
        }
        let first = match action {
            FenceAction::Rtl => mode::RTL,
            FenceAction::Brake => mode::BRAKE,
            _ => mode::LAND,
        };
        if self.set_mode(first, now) != MavResult::MAV_RESULT_ACCEPTED {
            self.set_mode(mode::LAND, now);
        }
    }
}
