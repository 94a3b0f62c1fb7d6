//! Breach state as ArduPilot's AC_Fence keeps it (libraries/AC_Fence/
//! AC_Fence.cpp): a bitmask of the fence types breached, the breach count
//! and the time of the first breach, new breaches reported once until
//! cleared; FENCE_STATUS from it (libraries/GCS_MAVLink/GCS_Fence.cpp,
//! `send_fence_status`); the STATUSTEXT naming the fences
//! (`print_fence_message`); and the action each family takes
//! (ArduCopter/fence.cpp, ArduPlane/fence.cpp, PX4's GF_ACTION in
//! src/modules/navigator/geofence_params.c).

use crate::emulator::params::{ArduPilotFence, Params};
use mavlink::dialects::ardupilotmega::{
    self as apm, FenceBreach, FenceMitigate, MavMessage, MavResult,
};

use super::{outside, Zone};
use crate::model::Vec2;

/// FENCE_TYPE bit: maximum altitude.
pub const TYPE_ALT_MAX: u8 = 1;
/// FENCE_TYPE bit: circle of FENCE_RADIUS around home.
pub const TYPE_CIRCLE: u8 = 2;
/// FENCE_TYPE bit: the uploaded polygons and circles.
pub const TYPE_POLYGON: u8 = 4;

/// Copter lands instead when more than this far outside the fence, metres
/// (`AC_FENCE_GIVE_UP_DISTANCE`).
pub const GIVE_UP_DISTANCE_M: f64 = 100.0;

/// What the vehicle does on a new breach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FenceAction {
    /// Report only (a STATUSTEXT, FENCE_STATUS).
    Report,
    /// RTL (ArduPilot) / Return mode (PX4).
    Rtl,
    /// LAND / Land mode.
    Land,
    /// ArduCopter BRAKE.
    Brake,
    /// PX4 Hold mode.
    Hold,
    /// ArduPlane GUIDED to the fence's return point.
    Guided,
    /// PX4 flight termination.
    Terminate,
}

impl FenceAction {
    /// ArduCopter's FENCE_ACTION (0 report, 1 RTL or land, 2 land,
    /// 3 SmartRTL or RTL or land, 4 brake or land, 5 SmartRTL or land), and
    /// LAND whenever more than [`GIVE_UP_DISTANCE_M`] outside. SmartRTL is
    /// not emulated: 3 takes RTL, 5 takes LAND (its fallbacks).
    pub fn copter(param: f32, distance_m: f64) -> FenceAction {
        let a = param as i32;
        if a == 0 {
            return FenceAction::Report;
        }
        if distance_m > GIVE_UP_DISTANCE_M {
            return FenceAction::Land;
        }
        match a {
            2 | 5 => FenceAction::Land,
            4 => FenceAction::Brake,
            _ => FenceAction::Rtl,
        }
    }

    /// ArduPlane's FENCE_ACTION (0 report, 1 RTL, 6 and 7 GUIDED to the
    /// return point, 8 AUTOLAND else RTL; the copter-only values do nothing).
    pub fn plane(param: f32) -> FenceAction {
        match param as i32 {
            1 | 8 => FenceAction::Rtl,
            6 | 7 => FenceAction::Guided,
            _ => FenceAction::Report,
        }
    }

    /// PX4's GF_ACTION (0 none, 1 warning, 2 Hold, 3 Return, 4 terminate,
    /// 5 Land); `None` for 0, which does not even warn.
    pub fn px4(param: f32) -> Option<FenceAction> {
        Some(match param as i32 {
            0 => return None,
            2 => FenceAction::Hold,
            3 => FenceAction::Rtl,
            4 => FenceAction::Terminate,
            5 => FenceAction::Land,
            _ => FenceAction::Report,
        })
    }
}

/// The fences named as ArduPilot names them: "Polygon fence", "Max Alt and
/// Polygon fences" (`AC_Fence::get_fence_names`).
pub fn fence_names(mask: u8) -> String {
    const NAMES: [&str; 4] = ["Max Alt", "Circle", "Polygon", "Min Alt"];
    let set: Vec<&str> = (0..4)
        .filter(|i| mask & (1 << i) != 0)
        .map(|i| NAMES[i])
        .collect();
    let mut s = String::new();
    for (i, n) in set.iter().enumerate() {
        if i > 0 {
            s.push_str(if i + 1 == set.len() { " and " } else { ", " });
        }
        s.push_str(n);
    }
    s.push_str(if set.len() > 1 { " fences" } else { " fence" });
    s
}

/// ArduPilot's fence switch: FENCE_ENABLE, and MAV_CMD_DO_FENCE_ENABLE
/// which turns the fence on or off without changing the parameter, until
/// the parameter changes again (`AC_Fence::update`,
/// `GCS_MAVLINK::handle_command_do_fence_enable`).
#[derive(Debug, Clone, Copy, Default)]
pub struct FenceSwitch {
    /// The command's setting, and FENCE_ENABLE's value when it came.
    command: Option<(bool, f32)>,
}

impl FenceSwitch {
    /// Whether the fence is on, with FENCE_ENABLE at `param`.
    pub fn enabled(&self, param: f32) -> bool {
        match self.command {
            Some((on, at)) if at == param => on,
            _ => param as i32 == 1,
        }
    }

    /// MAV_CMD_DO_FENCE_ENABLE with `p1` (0 off, 1 on, 2 the floor off,
    /// which is not emulated); `present`: some configured fence exists
    /// (enabling none is FAILED).
    pub fn command(&mut self, p1: f32, param: f32, present: bool) -> MavResult {
        if !p1.is_finite() {
            return MavResult::MAV_RESULT_FAILED;
        }
        match p1 as i32 {
            0 => self.command = Some((false, param)),
            1 if present => self.command = Some((true, param)),
            2 => {}
            _ => return MavResult::MAV_RESULT_FAILED,
        }
        MavResult::MAV_RESULT_ACCEPTED
    }
}

/// What one check found.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Check {
    /// Fence types newly breached (bitmask).
    pub new: u8,
    /// Every breach cleared by this check.
    pub cleared: bool,
    /// Metres outside the fence (the largest over the breached types).
    pub distance_m: f64,
}

/// What the fences are, for one check.
#[derive(Debug, Clone, Copy)]
pub struct Limits<'a> {
    /// Enabled fence types (bitmask).
    pub enabled: u8,
    /// Maximum altitude above home, metres.
    pub alt_max_m: f64,
    /// Radius of the circle around home, metres.
    pub radius_m: f64,
    /// The uploaded zones, local frame of home.
    pub zones: &'a [Zone],
    /// Inclusion zones unite (FENCE_OPTIONS bit 1).
    pub union: bool,
}

impl<'a> Limits<'a> {
    /// ArduPilot's fences (Copter and Plane) as its FENCE_TYPE,
    /// FENCE_ALT_MAX, FENCE_RADIUS and FENCE_OPTIONS parameters set them,
    /// over `zones`.
    pub fn ardupilot<T: ArduPilotFence>(params: &Params<T>, zones: &'a [Zone]) -> Limits<'a> {
        let configured = params.get(T::FENCE_TYPE) as i32 as u8;
        Limits {
            enabled: configured & (TYPE_ALT_MAX | TYPE_CIRCLE | TYPE_POLYGON),
            alt_max_m: params.get(T::FENCE_ALT_MAX) as f64,
            radius_m: params.get(T::FENCE_RADIUS) as f64,
            zones,
            union: (params.get(T::FENCE_OPTIONS) as i32) & 2 != 0,
        }
    }
}

/// ArduPilot has a fence to switch on (MAV_CMD_DO_FENCE_ENABLE): its
/// FENCE_TYPE holds the altitude or circle fence, or the polygon type and
/// an uploaded fence.
pub fn ardupilot_fence_present<T: ArduPilotFence>(
    params: &Params<T>,
    store: &super::protocol::FenceServer,
) -> bool {
    let configured = params.get(T::FENCE_TYPE) as i32 as u8;
    configured & (TYPE_ALT_MAX | TYPE_CIRCLE) != 0
        || (configured & TYPE_POLYGON != 0 && !store.items().is_empty())
}

/// The zones of the fence store in the local frame of home, rebuilt only
/// when the store changed (its generation).
#[derive(Debug, Clone, Default)]
pub struct ZoneCache {
    generation: u32,
    zones: Vec<Zone>,
}

impl ZoneCache {
    /// The zones of `store` around `home`.
    pub fn get(
        &mut self,
        store: &super::protocol::FenceServer,
        home: &crate::model::GeoOrigin,
    ) -> &[Zone] {
        if self.generation != store.generation() {
            self.generation = store.generation();
            self.zones = super::zones(store.items(), home);
        }
        &self.zones
    }
}

/// Breach bookkeeping.
#[derive(Debug, Clone, Default)]
pub struct FenceMonitor {
    breaches: u8,
    count: u16,
    breach_time_ms: u32,
}

impl FenceMonitor {
    /// Fence types breached now (bitmask).
    pub fn breaches(&self) -> u8 {
        self.breaches
    }

    /// Breaches so far.
    pub fn count(&self) -> u16 {
        self.count
    }

    /// Check the vehicle at `pos` (metres east, north of home) and `alt_m`
    /// above home; `boot_ms` stamps a first breach.
    pub fn check(&mut self, lim: &Limits, pos: Vec2, alt_m: f64, boot_ms: u32) -> Check {
        let was = self.breaches;
        let mut now = 0u8;
        let mut distance = f64::NEG_INFINITY;
        if lim.enabled & TYPE_ALT_MAX != 0 && alt_m >= lim.alt_max_m {
            now |= TYPE_ALT_MAX;
            distance = distance.max(alt_m - lim.alt_max_m);
        }
        if lim.enabled & TYPE_CIRCLE != 0 && pos.norm() >= lim.radius_m {
            now |= TYPE_CIRCLE;
            distance = distance.max(pos.norm() - lim.radius_m);
        }
        if lim.enabled & TYPE_POLYGON != 0 && !lim.zones.is_empty() {
            if let Some(d) = outside(lim.zones, pos, lim.union) {
                now |= TYPE_POLYGON;
                distance = distance.max(d);
            }
        }
        let new = now & !was;
        if new != 0 {
            if was == 0 {
                self.breach_time_ms = boot_ms;
            }
            self.count = self.count.saturating_add(1).min(65500);
        }
        self.breaches = now;
        Check {
            new,
            cleared: was != 0 && now == 0,
            distance_m: distance.max(0.0),
        }
    }

    /// Forget the breaches (fence disabled).
    pub fn clear(&mut self) {
        self.breaches = 0;
    }

    /// FENCE_STATUS as ArduPilot sends it.
    pub fn status(&self) -> MavMessage {
        let breach_type = if self.breaches & (TYPE_CIRCLE | TYPE_POLYGON) != 0 {
            FenceBreach::FENCE_BREACH_BOUNDARY
        } else if self.breaches & TYPE_ALT_MAX != 0 {
            FenceBreach::FENCE_BREACH_MAXALT
        } else {
            FenceBreach::FENCE_BREACH_NONE
        };
        MavMessage::FENCE_STATUS(apm::FENCE_STATUS_DATA {
            breach_time: self.breach_time_ms,
            breach_count: self.count,
            breach_status: (self.breaches != 0) as u8,
            breach_type,
            breach_mitigation: FenceMitigate::FENCE_MITIGATE_UNKNOWN,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_as_ardupilot_prints_them() {
        assert_eq!(fence_names(TYPE_POLYGON), "Polygon fence");
        assert_eq!(
            fence_names(TYPE_ALT_MAX | TYPE_POLYGON),
            "Max Alt and Polygon fences"
        );
        assert_eq!(fence_names(7), "Max Alt, Circle and Polygon fences");
    }

    #[test]
    fn the_command_switches_until_the_parameter_changes() {
        let mut s = FenceSwitch::default();
        assert!(!s.enabled(0.0));
        assert_eq!(s.command(1.0, 0.0, false), MavResult::MAV_RESULT_FAILED);
        assert_eq!(s.command(1.0, 0.0, true), MavResult::MAV_RESULT_ACCEPTED);
        assert!(s.enabled(0.0), "on, FENCE_ENABLE still 0");
        assert_eq!(s.command(0.0, 0.0, true), MavResult::MAV_RESULT_ACCEPTED);
        assert!(!s.enabled(0.0));
        // Setting FENCE_ENABLE afterwards decides again.
        assert!(s.enabled(1.0));
        assert_eq!(s.command(7.0, 0.0, true), MavResult::MAV_RESULT_FAILED);
    }

    #[test]
    fn a_breach_is_new_once_and_counted() {
        let mut m = FenceMonitor::default();
        let lim = Limits {
            enabled: TYPE_ALT_MAX | TYPE_CIRCLE,
            alt_max_m: 100.0,
            radius_m: 300.0,
            zones: &[],
            union: false,
        };
        assert_eq!(m.check(&lim, Vec2::new(10.0, 0.0), 50.0, 1000).new, 0);
        let c = m.check(&lim, Vec2::new(310.0, 0.0), 50.0, 2000);
        assert_eq!(c.new, TYPE_CIRCLE);
        assert!((c.distance_m - 10.0).abs() < 1e-9);
        assert_eq!(m.check(&lim, Vec2::new(320.0, 0.0), 50.0, 3000).new, 0);
        assert!(m.check(&lim, Vec2::new(0.0, 0.0), 50.0, 4000).cleared);
        assert_eq!(m.count(), 1);
        let MavMessage::FENCE_STATUS(s) = m.status() else {
            panic!("not FENCE_STATUS")
        };
        assert_eq!((s.breach_status, s.breach_time), (0, 2000));
    }
}
