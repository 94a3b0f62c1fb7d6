//! The ArduCopter personality: modes, arming rules, commands and their
//! COMMAND_ACK results, parameters, and the flight logic of GUIDED, LOITER,
//! RTL, LAND and CIRCLE, as measured on ArduCopter SITL (docs/emulator.md).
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

use super::battery::Battery;
use super::boot::{Boot, PrearmReport};
use super::fence::breach::ZoneCache;
use super::fence::{FenceMonitor, FenceServer, FenceSwitch, Rules};
use super::multicopter::{Enu, Limits, Multicopter};
use super::params::{Encoding, ParamError, Params};
use super::reboot::{self, Reboot, Turnaround};
use super::streams::{data_stream_request, sr0_param_of, stream_group_of, Streams};
use super::telemetry::{self, Snapshot};
use crate::model::GeoOrigin;
use parameters::*;

/// ArduCopter custom modes.
pub mod mode {
    /// STABILIZE.
    pub const STABILIZE: u32 = 0;
    /// AUTO.
    pub const AUTO: u32 = 3;
    /// GUIDED.
    pub const GUIDED: u32 = 4;
    /// LOITER.
    pub const LOITER: u32 = 5;
    /// RTL.
    pub const RTL: u32 = 6;
    /// CIRCLE.
    pub const CIRCLE: u32 = 7;
    /// LAND.
    pub const LAND: u32 = 9;
    /// BRAKE.
    pub const BRAKE: u32 = 17;
}

const KNOWN_MODES: [u32; 8] = [
    mode::STABILIZE,
    mode::AUTO,
    mode::GUIDED,
    mode::LOITER,
    mode::RTL,
    mode::CIRCLE,
    mode::LAND,
    mode::BRAKE,
];
const FORCE_ARM: f32 = 21196.0;

/// Modes that need a position estimate (`Mode::requires_position`).
fn requires_position(m: u32) -> bool {
    matches!(
        m,
        mode::AUTO | mode::GUIDED | mode::LOITER | mode::RTL | mode::CIRCLE | mode::BRAKE
    )
}

/// Modes a ground station may arm in (`Mode::allows_arming`; AUTO only
/// with AUTO_OPTIONS' arming bit, 0 by default).
fn allows_arming(m: u32) -> bool {
    !matches!(
        m,
        mode::AUTO | mode::RTL | mode::LAND | mode::CIRCLE | mode::BRAKE
    )
}

/// The mode's name as ArduCopter prints it.
fn mode_name(m: u32) -> &'static str {
    match m {
        mode::STABILIZE => "STABILIZE",
        mode::AUTO => "AUTO",
        mode::GUIDED => "GUIDED",
        mode::LOITER => "LOITER",
        mode::RTL => "RTL",
        mode::CIRCLE => "CIRCLE",
        mode::LAND => "LAND",
        mode::BRAKE => "BRAKE",
        _ => "UNKNOWN",
    }
}

/// Physics step, seconds (50 Hz and more, independent of the streams).
pub const PHYSICS_DT: f64 = 0.02;

#[derive(Debug, Clone, Copy, PartialEq)]
enum RtlStage {
    Climb,
    Return,
    Land,
}

pub use super::vehicle::VehicleFault;

/// One emulated ArduCopter.
#[derive(Debug)]
pub struct ArduCopter {
    sysid: u8,
    home: GeoOrigin,
    boot_at: f64,
    boot: Boot,
    prearm_report: PrearmReport,
    /// Boot events already reported: initialised, origin set, using GPS.
    boot_events: [bool; 3],
    last_step: f64,
    last_heartbeat: Option<f64>,
    /// Parameters.
    pub params: Params<Copter>,
    mode: u32,
    /// When the mode was last set.
    mode_since: f64,
    armed: bool,
    frame: Multicopter,
    battery: Battery,
    target: Option<Enu>,
    /// Velocity feed-forward of a GUIDED position + velocity target (ENU
    /// m/s) and when it was last updated.
    guided_vel: Option<(Enu, f64)>,
    /// The horizontal speed DO_CHANGE_SPEED set, cm/s, until the next mode
    /// change: ArduCopter's `set_speed_xy` changes the navigation's speed
    /// at run time, and entering a mode initialises it again
    /// (`wp_and_spline_init`), RTL with RTL_SPEED (WPNAV_SPEED at 0).
    speed_cms: Option<f64>,
    rtl: RtlStage,
    circle: Option<(Enu, f64)>,
    rc3: Option<(u16, f64)>,
    landed_since: Option<f64>,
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

impl ArduCopter {
    /// A copter with system id `sysid` standing at `home`, booted at `now`,
    /// with `flight_time_s` of battery.
    pub fn new(sysid: u8, home: GeoOrigin, flight_time_s: f64, now: f64) -> ArduCopter {
        let mut params = Params::<Copter>::new();
        // As SITL boots: the firmware's defaults, then sim_vehicle.py's
        // defaults file (every name of which the table has: tested).
        params.load_defaults(parameters::SITL_DEFAULTS);
        params.put(SYSID_THISMAV, sysid as f32);
        // The battery holds `flight_time_s` of hover (the battery model).
        params.put(BATT_CAPACITY, Battery::capacity_mah(flight_time_s) as f32);
        // The low-battery failsafe the emulator has modelled: RTL (the
        // firmware's default is 0, no action).
        params.put(BATT_FS_LOW_ACT, 2.0);
        let mut c = ArduCopter {
            sysid,
            home,
            boot_at: now,
            boot: Boot::ARDUPILOT,
            prearm_report: PrearmReport::default(),
            boot_events: [false; 3],
            last_step: now,
            last_heartbeat: None,
            params,
            mode: mode::STABILIZE,
            mode_since: now,
            armed: false,
            frame: Multicopter::default(),
            battery: Battery::new(flight_time_s),
            target: None,
            guided_vel: None,
            speed_cms: None,
            rtl: RtlStage::Climb,
            circle: None,
            rc3: None,
            landed_since: None,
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
        c.text(
            MavSeverity::MAV_SEVERITY_INFO,
            "ArduCopter V4.7.0-dev (emulated)",
        );
        c
    }

    /// The same copter booting on `boot`'s timeline (the strict
    /// [`Boot::ARDUPILOT`] unless told).
    pub fn with_boot(mut self, boot: Boot) -> ArduCopter {
        self.boot = boot;
        self
    }

    /// System id.
    pub fn sysid(&self) -> u8 {
        self.sysid
    }

    /// False once the battery is empty: the vehicle is down and silent.
    pub fn alive(&self) -> bool {
        !self.dead
    }

    /// Current custom mode.
    pub fn mode(&self) -> u32 {
        self.mode
    }

    /// The battery's charge left, 0 to 1.
    pub fn battery_remaining(&self) -> f64 {
        self.battery.remaining()
    }

    /// Armed state.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The fence store (items uploaded with the mission protocol).
    pub fn fence(&self) -> &FenceServer {
        &self.fence
    }

    /// Position from home, metres east/north/up.
    pub fn position(&self) -> Enu {
        self.frame.pos
    }

    /// Seconds since boot.
    fn since_boot(&self, now: f64) -> f64 {
        now - self.boot_at
    }

    /// The EKF has a position estimate (`Copter::position_ok`).
    fn pos_ready(&self, now: f64) -> bool {
        !self.gps_lost && self.boot.position(self.since_boot(now))
    }

    /// The first pre-arm check that fails in the current mode, as
    /// ArduCopter words it (`AP_Arming_Copter::pre_arm_checks`,
    /// `mandatory_position_checks`); None when the copter is armable.
    pub(super) fn prearm_failure(&self, now: f64) -> Option<&'static str> {
        if !self.boot.prearm(self.since_boot(now)) {
            return Some("AHRS: not using configured AHRS type");
        }
        if requires_position(self.mode) && !self.pos_ready(now) {
            return Some("Need Position Estimate");
        }
        None
    }

    /// Inject a vehicle fault.
    pub fn inject(&mut self, fault: VehicleFault) {
        match fault {
            VehicleFault::Die => self.dead = true,
            VehicleFault::Reboot => self.reboot.request(),
            VehicleFault::BatteryDrain(k) => self.battery.drain_factor = k.max(0.0),
            VehicleFault::BatteryCharge(f) => self.battery.set_charge(f),
            VehicleFault::GpsLost => {
                self.gps_lost = true;
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "EKF Failsafe: changed to LAND Mode",
                );
                if self.armed && !self.frame.on_ground() {
                    self.mode = mode::LAND;
                    self.failsafe = true;
                }
            }
        }
    }

    /// The reset of a [`VehicleFault::Reboot`] at `now`: armed, a watchdog
    /// reset (armed, the mode entered again from here, streams forgotten);
    /// disarmed, a cold boot after [`reboot::COLD_BOOT_SILENT_S`].
    fn reset(&mut self, now: f64) {
        if self.armed {
            self.reboot.silence(now + reboot::WATCHDOG_SILENT_S);
            self.streams = Streams::default();
            let m = self.mode;
            self.mode = mode::STABILIZE;
            if self.set_mode(m, now) != MavResult::MAV_RESULT_ACCEPTED {
                self.mode = m;
            }
            return;
        }
        let at = now + reboot::COLD_BOOT_SILENT_S;
        let mut fresh = ArduCopter::new(self.sysid, self.home, 1.0, at).with_boot(self.boot);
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

    fn limits(&self) -> Limits {
        Limits {
            speed_mps: self.speed_cms() / 100.0,
            climb_mps: self.params.get(WPNAV_SPEED_UP) as f64 / 100.0,
            descent_mps: self.params.get(WPNAV_SPEED_DN) as f64 / 100.0,
            accel_mps2: self.params.get(WPNAV_ACCEL) as f64 / 100.0,
        }
    }

    /// The horizontal speed it flies now, cm/s: what DO_CHANGE_SPEED set
    /// in this mode, else RTL_SPEED in RTL when above 0, else WPNAV_SPEED
    /// (`ModeRTL::init`: `wp_and_spline_init(g.rtl_speed_cms)`).
    fn speed_cms(&self) -> f64 {
        let rtl = self.params.get(RTL_SPEED) as f64;
        match self.speed_cms {
            Some(s) => s,
            None if self.mode == mode::RTL && rtl > 0.0 => rtl,
            None => self.params.get(WPNAV_SPEED) as f64,
        }
    }

    fn text(&mut self, severity: MavSeverity, s: &str) {
        self.out.push_back(telemetry::statustext(severity, s));
    }

    fn ack(&mut self, command: MavCmd, result: MavResult, header: &MavHeader) {
        self.out
            .push_back(telemetry::command_ack(command, result, header));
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
                // SET_MODE has no COMMAND_ACK on ArduPilot 4.x beyond the
                // one for MAV_CMD_DO_SET_MODE; the heartbeat shows the result.
                self.set_mode(m.custom_mode, now);
            }
            MavMessage::COMMAND_LONG(c) if self.for_me(c.target_system) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                let r = self.command(c.command, p, None, now);
                self.ack(c.command, r, header);
            }
            MavMessage::COMMAND_INT(c) if self.for_me(c.target_system) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ];
                let r = self.command(c.command, p, Some((c.x, c.y, c.z)), now);
                self.ack(c.command, r, header);
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) if self.for_me(t.target_system) => {
                self.position_target(t, now);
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
            // Accepted only from the ground station SYSID_MYGCS names.
            MavMessage::RC_CHANNELS_OVERRIDE(rc)
                if self.for_me(rc.target_system)
                    && header.system_id as f32 == self.params.get(SYSID_MYGCS)
                    && rc.chan3_raw != 0
                    && rc.chan3_raw != u16::MAX =>
            {
                self.rc3 = Some((rc.chan3_raw, now));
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
        if let Some(m) = self.params.value_msg(i, Encoding::CCast) {
            self.out.push_back(m);
        }
    }

    /// What the telemetry builders need.
    pub fn snapshot(&self, now: f64) -> Snapshot {
        let ready = self.pos_ready(now);
        let t = self.since_boot(now);
        Snapshot {
            sysid: self.sysid,
            boot_ms: ((now - self.boot_at) * 1000.0).max(0.0) as u32,
            now_s: now,
            home: self.home,
            pos: self.frame.pos,
            vel: self.frame.vel,
            yaw: self.frame.yaw,
            gps_fix: !self.gps_lost && self.boot.gps(t),
            ahrs_ok: self.boot.prearm(t),
            position_ready: ready,
            prearm_ok: self.prearm_failure(now).is_none(),
            armed: self.armed,
            on_ground: self.frame.on_ground(),
            battery: self.battery.clone(),
            target: (self.mode == mode::GUIDED).then_some(self.target).flatten(),
            capabilities: 0xFBEF,
            vehicle_type: apm::MavType::MAV_TYPE_QUADROTOR,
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

ardupilot_vehicle!(ArduCopter);
