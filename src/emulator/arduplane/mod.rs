//! The ArduPlane personality: modes, arming rules, commands and their
//! COMMAND_ACK results, parameters, and the flight logic of TAKEOFF, GUIDED,
//! LOITER, RTL and CIRCLE on a fixed wing that never hovers, as ArduPlane 4.x
//! implements them (docs/emulator.md names the sources).
//! Pure: `handle(header, msg, now)`, `step(now)`, `poll_transmit()`.

// Real clients (pymavlink, MAVProxy) still send SET_MODE and
// REQUEST_DATA_STREAM, and ArduPilot answers them: handle what is deprecated.
#![allow(deprecated)]

use std::collections::VecDeque;

use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavMessage, MavResult, MavSeverity};
use mavlink::MavHeader;

mod commands;
mod fence;
mod flight;
pub mod parameters;
mod telemetry;

use super::battery::Battery;
use super::boot::{Boot, PrearmReport};
use super::fence::breach::ZoneCache;
use super::fence::{FenceMonitor, FenceServer, FenceSwitch, Rules};
use super::fixedwing::{FixedWing, Limits};
use super::multicopter::Enu;
use super::params::{Encoding, ParamError, Params};
use super::reboot::{self, Reboot, Turnaround};
use super::streams::{data_stream_request, sr0_param_of, stream_group_of, Streams, SR0_PARAMS};
use super::telemetry::{command_ack, statustext, Snapshot};
use crate::model::{GeoOrigin, Vec2};
use parameters::*;

pub use super::vehicle::VehicleFault;

/// ArduPlane custom modes (`Mode::Number`).
pub mod mode {
    /// MANUAL.
    pub const MANUAL: u32 = 0;
    /// CIRCLE.
    pub const CIRCLE: u32 = 1;
    /// STABILIZE.
    pub const STABILIZE: u32 = 2;
    /// FLY_BY_WIRE_A.
    pub const FBWA: u32 = 5;
    /// AUTO.
    pub const AUTO: u32 = 10;
    /// RTL.
    pub const RTL: u32 = 11;
    /// LOITER.
    pub const LOITER: u32 = 12;
    /// TAKEOFF.
    pub const TAKEOFF: u32 = 13;
    /// GUIDED.
    pub const GUIDED: u32 = 15;
    /// INITIALISING (boot; cannot be asked for).
    pub const INITIALISING: u32 = 16;
}

/// Modes a client may ask for.
const KNOWN_MODES: [u32; 9] = [
    mode::MANUAL,
    mode::CIRCLE,
    mode::STABILIZE,
    mode::FBWA,
    mode::AUTO,
    mode::RTL,
    mode::LOITER,
    mode::TAKEOFF,
    mode::GUIDED,
];
const FORCE_ARM: f32 = 21196.0;
/// ArduPlane's loiter radius when WP_LOITER_RAD is too small (m).
const LOITER_RADIUS_DEFAULT: f64 = 60.0;
/// How far outside the (EAS2TAS²-scaled) loiter circle ArduPlane's L1
/// controller flies, m: fitted to SITL (80 m asked at 120 m above home:
/// 92.4 m flown with home at sea level, 110.2 m with home at 2,100 m;
/// docs/emulator.md, "Loiter radius").
pub const L1_LOITER_OVERSHOOT_M: f64 = 11.0;

/// Physics step, seconds (50 Hz, independent of the streams).
pub const PHYSICS_DT: f64 = 0.02;

/// Where the navigation flies to (ArduPlane's `next_WP_loc`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Waypoint {
    /// East/north metres from home.
    xy: Vec2,
    /// Metres above home.
    alt: f64,
    /// Loiter counter-clockwise around it (DO_REPOSITION p4 non-zero).
    ccw: bool,
}

/// TAKEOFF mode's progress (mode_takeoff.cpp).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Takeoff {
    /// Where the takeoff started.
    start: Vec2,
    /// Course of the climb-out, rad.
    course: f64,
    /// Still in the takeoff flight stage (below TKOFF_ALT).
    climbing: bool,
    /// The loiter point was re-aimed at TKOFF_LVL_ALT.
    aimed: bool,
}

/// RTL's altitude plan: climb at once, or descend linearly with distance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RtlPlan {
    entry_alt: f64,
    entry_dist: f64,
}

/// One emulated ArduPlane.
#[derive(Debug)]
pub struct ArduPlane {
    sysid: u8,
    home: GeoOrigin,
    boot_at: f64,
    boot: Boot,
    prearm_report: PrearmReport,
    /// Boot events already reported: origin set, using GPS.
    boot_events: [bool; 2],
    last_step: f64,
    last_heartbeat: Option<f64>,
    /// Parameters.
    pub params: Params<Plane>,
    mode: u32,
    armed: bool,
    frame: FixedWing,
    battery: Battery,
    wp: Option<Waypoint>,
    /// GUIDED's loiter radius from DO_REPOSITION p3 (0 = WP_LOITER_RAD).
    guided_radius: f64,
    /// Loiter direction ArduPlane keeps in `loiter.direction` (+1 clockwise).
    loiter_dir: f64,
    takeoff: Option<Takeoff>,
    rtl: Option<RtlPlan>,
    circle_alt: f64,
    /// DO_CHANGE_SPEED's airspeed, m/s, until disarmed.
    new_airspeed: Option<f64>,
    initialised: bool,
    /// When the plane last left the ground.
    flying_since: Option<f64>,
    failsafe: bool,
    dead: bool,
    gps_lost: bool,
    reboot: Reboot,
    turnaround: Turnaround,
    streams: Streams,
    /// The fence store and its mission protocol.
    fence: FenceServer,
    /// The stored fence's zones, and the store generation they are of.
    fence_zones: ZoneCache,
    fence_monitor: FenceMonitor,
    fence_switch: FenceSwitch,
    out: VecDeque<MavMessage>,
}

impl ArduPlane {
    /// A plane with system id `sysid` standing at `home` facing north,
    /// booted at `now`, with `flight_time_s` of battery.
    pub fn new(sysid: u8, home: GeoOrigin, flight_time_s: f64, now: f64) -> ArduPlane {
        let mut params = Params::<Plane>::new();
        // As SITL boots: the firmware's defaults, then sim_vehicle.py's
        // defaults file (every name of which the table has: tested).
        params.load_defaults(parameters::SITL_DEFAULTS);
        params.put(SYSID_THISMAV, sysid as f32);
        // The battery holds `flight_time_s` of flight (the battery model).
        params.put(BATT_CAPACITY, Battery::capacity_mah(flight_time_s) as f32);
        let mut p = ArduPlane {
            sysid,
            home,
            boot_at: now,
            boot: Boot::ARDUPILOT,
            prearm_report: PrearmReport::default(),
            boot_events: [false; 2],
            last_step: now,
            last_heartbeat: None,
            params,
            mode: mode::INITIALISING,
            armed: false,
            frame: FixedWing::default(),
            battery: Battery::new(flight_time_s),
            wp: None,
            guided_radius: 0.0,
            loiter_dir: 1.0,
            takeoff: None,
            rtl: None,
            circle_alt: 0.0,
            new_airspeed: None,
            initialised: false,
            flying_since: None,
            failsafe: false,
            dead: false,
            gps_lost: false,
            reboot: Reboot::default(),
            turnaround: Turnaround::default(),
            streams: Streams::default(),
            fence: FenceServer::new(sysid, Rules::ARDUPILOT),
            fence_zones: ZoneCache::default(),
            fence_monitor: FenceMonitor::default(),
            fence_switch: FenceSwitch::default(),
            out: VecDeque::new(),
        };
        for (name, group) in SR0_PARAMS {
            if let Some(rate) = p.params.value_of(name) {
                p.streams.set_group(group, rate, now);
            }
        }
        p.text(
            MavSeverity::MAV_SEVERITY_INFO,
            "ArduPlane V4.7.0-dev (emulated)",
        );
        p
    }

    /// The reset of a [`VehicleFault::Reboot`] at `now`: armed, a watchdog
    /// reset (armed, the mode entered again from here: GUIDED loiters where
    /// the plane is; streams from the SR0_ parameters); disarmed, a cold
    /// boot after [`reboot::COLD_BOOT_SILENT_S`].
    fn reset(&mut self, now: f64) {
        if self.armed {
            self.reboot.silence(now + reboot::WATCHDOG_SILENT_S);
            self.streams = Streams::default();
            for (name, group) in SR0_PARAMS {
                if let Some(rate) = self.params.value_of(name) {
                    self.streams.set_group(group, rate, now);
                }
            }
            let m = self.mode;
            self.mode = mode::INITIALISING;
            if self.set_mode(m) != MavResult::MAV_RESULT_ACCEPTED {
                self.mode = m;
            }
            return;
        }
        let at = now + reboot::COLD_BOOT_SILENT_S;
        let mut fresh = ArduPlane::new(self.sysid, self.home, 1.0, at).with_boot(self.boot);
        fresh.params = reboot::kept_params(&self.params, &fresh.params);
        fresh.battery = self.battery.clone();
        fresh.turnaround = self.turnaround;
        fresh.frame = self.frame;
        fresh.fence = self.fence.clone();
        fresh.gps_lost = self.gps_lost;
        fresh.last_step = self.last_step;
        fresh.out.clear();
        fresh.reboot.silence(at);
        *self = fresh;
    }

    /// The same plane booting on `boot`'s timeline (the strict
    /// [`Boot::ARDUPILOT`] unless told).
    pub fn with_boot(mut self, boot: Boot) -> ArduPlane {
        self.boot = boot;
        self
    }

    /// System id.
    pub fn sysid(&self) -> u8 {
        self.sysid
    }

    /// False once the vehicle is down: it stays silent.
    pub fn alive(&self) -> bool {
        !self.dead
    }

    /// Current custom mode.
    pub fn mode(&self) -> u32 {
        self.mode
    }

    /// Armed state.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Position from home, metres east/north/up.
    pub fn position(&self) -> Enu {
        self.frame.pos
    }

    /// Velocity over the ground, m/s east/north/up.
    pub fn velocity(&self) -> Enu {
        self.frame.velocity()
    }

    /// True airspeed, m/s.
    pub fn airspeed(&self) -> f64 {
        self.frame.airspeed
    }

    /// In the air.
    pub fn flying(&self) -> bool {
        self.frame.airborne
    }

    /// Seconds since boot.
    fn since_boot(&self, now: f64) -> f64 {
        now - self.boot_at
    }

    /// Boot done (INITIALISING over): `startup_ground()` has finished.
    fn boot_done(&self, now: f64) -> bool {
        self.boot.initialised(self.since_boot(now))
    }

    /// The EKF has a position estimate.
    fn pos_ready(&self, now: f64) -> bool {
        !self.gps_lost && self.boot.position(self.since_boot(now))
    }

    /// The first pre-arm check that fails, as ArduPlane words it; a plane
    /// needs a position in every mode (`AP_Arming_Plane::ins_checks` asks
    /// the AHRS with `requires_position` true). None when armable.
    pub(super) fn prearm_failure(&self, now: f64) -> Option<&'static str> {
        if !self.boot.prearm(self.since_boot(now)) {
            Some("AHRS: not using configured AHRS type")
        } else if !self.pos_ready(now) {
            Some("AHRS: waiting for home")
        } else {
            None
        }
    }

    /// The radius ArduPlane flies for a loiter of `radius` m: scaled by
    /// `AP_L1_Control::loiter_radius` (EAS2TAS² at the plane's altitude
    /// above sea level while NAVL1_LIM_BANK is 0; with a bank limit, the
    /// larger of the radius and the sea-level turn radius at that bank,
    /// times EAS2TAS²), plus the L1 controller's overshoot.
    pub(super) fn flown_loiter_radius(&self, radius: f64) -> f64 {
        let e2t2 = crate::model::atmosphere::eas2tas(self.home.alt_m + self.frame.pos.z).powi(2);
        let bank = (self.params.get(NAVL1_LIM_BANK) as f64).clamp(0.0, 89.0);
        let v = self.limits().airspeed_cruise;
        let lat_acc = bank.to_radians().tan() * 9.80665;
        let scaled = if bank == 0.0 || v <= 0.0 || lat_acc <= 0.0 {
            radius * e2t2
        } else {
            let sea_level = v * v / lat_acc;
            if sea_level > radius {
                radius * e2t2
            } else {
                (sea_level * e2t2).max(radius)
            }
        };
        scaled + L1_LOITER_OVERSHOOT_M
    }

    /// Inject a vehicle fault.
    pub fn inject(&mut self, fault: VehicleFault) {
        match fault {
            VehicleFault::Die => self.dead = true,
            VehicleFault::Reboot => self.reboot.request(),
            VehicleFault::BatteryDrain(k) => self.battery.drain_factor = k.max(0.0),
            VehicleFault::BatteryCharge(f) => self.battery.set_charge(f),
            // ArduPlane's EKF failsafe acts only in VTOL modes
            // (ekf_check.cpp): a fixed wing keeps its mode on dead reckoning.
            VehicleFault::GpsLost => self.gps_lost = true,
        }
    }

    /// The airframe limits from the parameters (and DO_CHANGE_SPEED).
    fn limits(&self) -> Limits {
        let g = |k| self.params.get(k) as f64;
        let cruise = match self.mode {
            mode::GUIDED | mode::AUTO => self.new_airspeed.unwrap_or(g(AIRSPEED_CRUISE)),
            _ => g(AIRSPEED_CRUISE),
        };
        Limits {
            airspeed_min: g(AIRSPEED_MIN),
            airspeed_cruise: cruise,
            airspeed_max: g(AIRSPEED_MAX),
            bank_max: g(ROLL_LIMIT_DEG).to_radians(),
            climb_max: g(TECS_CLMB_MAX),
            sink_min: g(TECS_SINK_MIN),
            sink_max: g(TECS_SINK_MAX),
            pitch_max: g(PTCH_LIM_MAX_DEG).to_radians(),
            pitch_min: g(PTCH_LIM_MIN_DEG).to_radians(),
        }
    }

    /// Wind the simulator blows: SIM_WIND_SPD m/s from SIM_WIND_DIR degrees.
    fn wind(&self) -> Vec2 {
        let speed = self.params.get(SIM_WIND_SPD) as f64;
        let from = (self.params.get(SIM_WIND_DIR) as f64).to_radians();
        Vec2::new(-from.sin(), -from.cos()) * speed
    }

    fn text(&mut self, severity: MavSeverity, s: &str) {
        self.out.push_back(statustext(severity, s));
    }

    fn ack(&mut self, command: MavCmd, result: MavResult, header: &MavHeader) {
        self.out.push_back(command_ack(command, result, header));
    }

    fn for_me(&self, target_system: u8) -> bool {
        target_system == self.sysid || target_system == 0
    }

    /// A frame arrived at `now` (sim seconds).
    pub fn handle(&mut self, header: &MavHeader, msg: &MavMessage, now: f64) {
        if self.dead || self.reboot.silent(now) {
            return;
        }
        if let Some(reply) = self.fence.handle(header, msg, now) {
            self.out.extend(reply);
            return;
        }
        if let Some(req) = self.params.request(msg, self.sysid, Encoding::CCast) {
            let len = self.params.len();
            for i in req.serve(len, |name, value| self.set_param(name, value, now).ok()) {
                self.param_value(i);
            }
            return;
        }
        match msg {
            MavMessage::SET_MODE(m) if self.for_me(m.target_system) => {
                // ArduPilot acks SET_MODE with a COMMAND_ACK for "command 11",
                // which the mavlink crate's MavCmd cannot carry; the heartbeat
                // shows the result.
                let _ = self.set_mode_common(m.base_mode.bits() as u32, m.custom_mode);
            }
            MavMessage::COMMAND_LONG(c) if self.for_me(c.target_system) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                let r = self.command_long(c.command, p, now);
                self.ack(c.command, r, header);
            }
            MavMessage::COMMAND_INT(c) if self.for_me(c.target_system) => {
                let r = self.command_int(c, now);
                self.ack(c.command, r, header);
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) if self.for_me(t.target_system) => {
                self.position_target(t);
            }
            MavMessage::REQUEST_DATA_STREAM(r) if self.for_me(r.target_system) => {
                for (g, rate) in data_stream_request(r) {
                    // ArduPilot keeps the rate in the SR0_ parameter.
                    if let Some(name) = sr0_param_of(g) {
                        let _ = self.params.set(name, rate);
                    }
                    self.streams.set_group(g, rate, now);
                }
            }
            _ => {}
        }
    }

    /// Set a parameter as PARAM_SET does (stream-rate parameters start their
    /// streams); returns its index.
    pub fn set_param(&mut self, name: &str, value: f32, now: f64) -> Result<usize, ParamError> {
        let i = self.params.set(name, value)?;
        if let (Some(g), Some(rate)) = (stream_group_of(name), self.params.value_of(name)) {
            self.streams.set_group(g, rate, now);
        }
        Ok(i)
    }

    fn param_value(&mut self, i: usize) {
        let Some(p) = self.params.at(i) else { return };
        self.out
            .push_back(MavMessage::PARAM_VALUE(apm::PARAM_VALUE_DATA {
                param_value: p.value,
                param_count: self.params.len() as u16,
                param_index: i as u16,
                param_id: p.name.into(),
                param_type: p.kind,
            }));
    }

    /// What the telemetry builders need.
    pub fn snapshot(&self, now: f64) -> Snapshot {
        let wp = self.wp.filter(|_| self.mode != mode::MANUAL);
        Snapshot {
            sysid: self.sysid,
            boot_ms: ((now - self.boot_at) * 1000.0).max(0.0) as u32,
            now_s: now,
            home: self.home,
            pos: self.frame.pos,
            vel: self.frame.velocity(),
            yaw: self.frame.heading,
            gps_fix: !self.gps_lost && self.boot.gps(self.since_boot(now)),
            ahrs_ok: self.boot.prearm(self.since_boot(now)),
            position_ready: self.pos_ready(now),
            prearm_ok: self.prearm_failure(now).is_none(),
            armed: self.armed,
            on_ground: self.frame.on_ground(),
            battery: self.battery.clone(),
            target: wp.map(|w| Enu::new(w.xy.x, w.xy.y, w.alt)),
            capabilities: 0xF36F,
            vehicle_type: apm::MavType::MAV_TYPE_FIXED_WING,
        }
    }

    /// Next frame to send (from component 1).
    pub fn poll_transmit(&mut self) -> Option<MavMessage> {
        self.out.pop_front()
    }

    /// When `step` next has something to do.
    pub fn poll_timeout(&self) -> f64 {
        // Everything happens on physics ticks.
        self.last_step + PHYSICS_DT
    }
}

ardupilot_vehicle!(ArduPlane);
