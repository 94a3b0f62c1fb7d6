//! The PX4 multicopter personality: navigation states and their custom-mode
//! encoding, arming, commands and their COMMAND_ACK results (from PX4's
//! Commander), parameters with byte-wise integers, two MAVLink links (the
//! API/onboard link and the GCS link) with their own unasked streams, and
//! the flight logic of Hold, Takeoff, DO_REPOSITION, Orbit, Offboard, RTL
//! and Land, as measured on PX4 SITL (docs/emulator.md).
//! Pure: `handle(link, header, msg, now)`, `step(now)`, `poll_transmit()`.

#![allow(deprecated)]

use std::collections::VecDeque;

use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavMessage, MavResult, MavSeverity};
use mavlink::MavHeader;

mod commands;
mod fence;
mod flight;
pub mod parameters;

use super::battery::Battery;
use super::boot::Boot;
use super::fence::{FenceMonitor, FenceServer, Rules, Zone};
use super::multicopter::{Enu, Limits, Multicopter};
use super::params::{Encoding, ParamError, ParamRequest, Params};
use super::reboot::{self, Reboot, Turnaround};
use super::streams::{ids, Streams};
use super::telemetry::{self, Snapshot};
use super::vehicle::{Link, Vehicle, VehicleFault};
use crate::model::GeoOrigin;
use parameters::*;

/// The API (onboard) link: PX4 SITL's local port 14580 + i to 14540 + i.
pub const LINK_API: u8 = 0;
/// The GCS link: local port 18570 + i to 14550.
pub const LINK_GCS: u8 = 1;
/// ORBIT_EXECUTION_STATUS.
pub const ORBIT_EXECUTION_STATUS: u32 = 360;

/// PX4 navigation states the emulator flies, with their custom mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Nav {
    /// AUTO.LOITER (Hold).
    Hold,
    /// AUTO.TAKEOFF.
    Takeoff,
    /// AUTO.RTL.
    Rtl,
    /// AUTO.LAND.
    Land,
    /// POSCTL/ORBIT.
    Orbit,
    /// OFFBOARD.
    Offboard,
}

impl Nav {
    /// `custom_mode = sub << 24 | main << 16`.
    pub fn custom_mode(self) -> u32 {
        let (main, sub) = match self {
            Nav::Hold => (4, 3),
            Nav::Takeoff => (4, 2),
            Nav::Rtl => (4, 5),
            Nav::Land => (4, 6),
            Nav::Orbit => (3, 1),
            Nav::Offboard => (6, 0),
        };
        (sub << 24) | (main << 16)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum RtlStage {
    Climb,
    Return,
    Descend,
}

/// An orbit in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Orbit {
    centre: Enu,
    /// Metres, positive = clockwise.
    radius: f64,
    /// Tangential speed, m/s.
    speed: f64,
}

/// An offboard setpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Offboard {
    Position(Enu),
    Velocity(Enu),
}

impl Offboard {
    fn finite(&self) -> bool {
        match self {
            Offboard::Position(v) | Offboard::Velocity(v) => v.iter().all(|x| x.is_finite()),
        }
    }
}

/// Physics step, seconds (50 Hz).
pub const PHYSICS_DT: f64 = 0.02;
const FORCE_ARM: f32 = 21196.0;
/// Seconds from boot until the position estimate is valid (SIH gets a fix
/// within a few seconds).
/// DO_ORBIT's ground speed per the speed asked, as flown on PX4 SITL (SIH:
/// 4.23-4.25 m/s for 5 m/s at 30 m; docs/emulator.md, "Orbit speed").
pub const ORBIT_SPEED_FACTOR: f64 = 0.848;

/// One emulated PX4 multicopter.
#[derive(Debug)]
pub struct Px4 {
    sysid: u8,
    home: GeoOrigin,
    boot_at: f64,
    boot: Boot,
    last_step: f64,
    last_heartbeat: Option<f64>,
    /// Parameters.
    pub params: Params<Px4Table>,
    nav: Nav,
    armed: bool,
    armed_at: f64,
    frame: Multicopter,
    battery: Battery,
    /// Hold / takeoff / reposition / offboard target.
    target: Option<Enu>,
    /// Speed limit of the current leg (DO_REPOSITION and cruise), m/s.
    leg_speed: Option<f64>,
    rtl: RtlStage,
    orbit: Option<Orbit>,
    /// Times of the last offboard setpoints (to require >= 2 Hz).
    setpoints: VecDeque<f64>,
    offboard: Option<Offboard>,
    landed_since: Option<f64>,
    failsafe: bool,
    dead: bool,
    gps_lost: bool,
    reboot: Reboot,
    turnaround: Turnaround,
    ready_sent: bool,
    streams: [Streams; 2],
    /// The fence store and its mission protocol.
    fence: FenceServer,
    /// The stored fence's zones, and the store generation they are of.
    fence_zones: (u32, Vec<Zone>),
    fence_monitor: FenceMonitor,
    /// The link the last fence-protocol frame came in on (PX4 answers there).
    fence_link: u8,
    out: VecDeque<(Link, MavMessage)>,
}

impl Px4 {
    /// A PX4 quad with system id `sysid` at `home`, booted at `now`, with
    /// `flight_time_s` of battery.
    pub fn new(sysid: u8, home: GeoOrigin, flight_time_s: f64, now: f64) -> Px4 {
        let mut params = Params::<Px4Table>::new();
        // As PX4 SITL boots: the firmware's defaults, then what the
        // startup scripts set (every name of which the table has: tested).
        params.load_defaults(parameters::SITL_STARTUP);
        // rcS: MAV_SYS_ID is the instance + 1.
        params.put(MAV_SYS_ID, sysid as f32);
        // The battery holds `flight_time_s` of flight (the battery model).
        params.put(BAT1_CAPACITY, Battery::capacity_mah(flight_time_s) as f32);
        let mut v = Px4 {
            sysid,
            home,
            boot_at: now,
            boot: Boot::PX4,
            last_step: now,
            last_heartbeat: None,
            params,
            nav: Nav::Hold,
            armed: false,
            armed_at: now,
            frame: Multicopter::default(),
            battery: Battery::new(flight_time_s),
            target: None,
            leg_speed: None,
            rtl: RtlStage::Climb,
            orbit: None,
            setpoints: VecDeque::new(),
            offboard: None,
            landed_since: None,
            failsafe: false,
            dead: false,
            gps_lost: false,
            reboot: Reboot::default(),
            turnaround: Turnaround::default(),
            ready_sent: false,
            streams: [Streams::default(), Streams::default()],
            fence: FenceServer::new(sysid, Rules::PX4),
            fence_zones: (0, Vec::new()),
            fence_monitor: FenceMonitor::default(),
            fence_link: LINK_GCS,
            out: VecDeque::new(),
        };
        v.default_streams(now);
        v
    }

    /// The streams PX4 SITL sends without being asked, per link (measured
    /// rates; EXTENDED_SYS_STATE, BATTERY_STATUS and HOME_POSITION on the
    /// API link from PX4's onboard stream profile).
    fn default_streams(&mut self, now: f64) {
        use ids::*;
        let api: [(u32, f64); 7] = [
            (GLOBAL_POSITION_INT, 50.0),
            (SYS_STATUS, 5.0),
            (SYSTEM_TIME, 1.0),
            (EXTENDED_SYS_STATE, 5.0),
            (ATTITUDE, 20.0),
            (BATTERY_STATUS, 0.5),
            (HOME_POSITION, 0.5),
        ];
        let gcs: [(u32, f64); 8] = [
            (GLOBAL_POSITION_INT, 50.0),
            (ATTITUDE, 50.0),
            (GPS_RAW_INT, 5.0),
            (SYS_STATUS, 1.0),
            (EXTENDED_SYS_STATE, 1.0),
            (BATTERY_STATUS, 0.5),
            (HOME_POSITION, 0.5),
            (VFR_HUD, 4.0),
        ];
        for (id, hz) in api {
            self.streams[LINK_API as usize].set(id, Some(1.0 / hz), now);
        }
        for (id, hz) in gcs {
            self.streams[LINK_GCS as usize].set(id, Some(1.0 / hz), now);
        }
    }

    /// Current navigation state.
    pub fn nav(&self) -> Nav {
        self.nav
    }

    /// Armed state.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Position from home, metres east/north/up.
    pub fn position(&self) -> Enu {
        self.frame.pos
    }

    /// Velocity, m/s east/north/up.
    pub fn velocity(&self) -> Enu {
        self.frame.vel
    }

    /// Seconds since boot.
    fn since_boot(&self, now: f64) -> f64 {
        now - self.boot_at
    }

    /// EKF2 has a global position (and home): the pre-flight checks pass.
    pub(super) fn pos_ready(&self, now: f64) -> bool {
        !self.gps_lost && self.boot.position(self.since_boot(now))
    }

    /// The same vehicle booting on `boot`'s timeline (the strict
    /// [`Boot::PX4`] unless told).
    pub fn with_boot(mut self, boot: Boot) -> Px4 {
        self.boot = boot;
        self
    }

    fn limits(&self) -> Limits {
        let speed = self
            .leg_speed
            .unwrap_or(self.params.get(MPC_XY_CRUISE) as f64)
            .min(self.params.get(MPC_XY_VEL_MAX) as f64);
        Limits {
            speed_mps: speed,
            climb_mps: self.params.get(MPC_Z_VEL_MAX_UP) as f64,
            descent_mps: self.params.get(MPC_Z_VEL_MAX_DN) as f64,
            accel_mps2: self.params.get(MPC_ACC_HOR) as f64,
        }
    }

    fn text(&mut self, severity: MavSeverity, s: &str) {
        self.out
            .push_back((Link::All, telemetry::statustext(severity, s)));
    }

    fn ack(&mut self, link: u8, command: MavCmd, result: MavResult, header: &MavHeader) {
        // PX4 answers only on the link the command came in on.
        self.out.push_back((
            Link::Only(link),
            telemetry::command_ack(command, result, header),
        ));
    }

    fn for_me(&self, target_system: u8) -> bool {
        target_system == self.sysid || target_system == 0
    }

    /// A frame arrived on `link` at `now` (sim seconds).
    pub fn handle(&mut self, link: u8, header: &MavHeader, msg: &MavMessage, now: f64) {
        if self.dead || self.reboot.silent(now) {
            return;
        }
        let link = link.min(LINK_GCS);
        if let Some(reply) = self.fence.handle(header, msg, now) {
            self.fence_link = link;
            self.out
                .extend(reply.into_iter().map(|m| (Link::Only(link), m)));
            return;
        }
        if let Some(req) = self.params.request(msg, self.sysid, Encoding::Bytewise) {
            self.param_request(link, header, msg, req);
            return;
        }
        match msg {
            MavMessage::COMMAND_LONG(c) if self.for_me(c.target_system) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                if let Some(r) = self.command(link, c.command, p, None, now) {
                    self.ack(link, c.command, r, header);
                }
            }
            MavMessage::COMMAND_INT(c) if self.for_me(c.target_system) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ];
                if let Some(r) =
                    self.command(link, c.command, p, Some((c.x, c.y, c.z, c.frame)), now)
                {
                    self.ack(link, c.command, r, header);
                }
            }
            MavMessage::SET_MODE(m) if self.for_me(m.target_system) => {
                let main = (m.custom_mode >> 16) & 0xFF;
                let sub = (m.custom_mode >> 24) & 0xFF;
                self.set_mode(main, sub, now);
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) if self.for_me(t.target_system) => {
                self.setpoint_local(t, now);
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) if self.for_me(t.target_system) => {
                self.setpoint_global(t, now);
            }
            _ => {}
        }
    }

    /// The parameter protocol as PX4 serves it
    /// (src/modules/mavlink/mavlink_parameters.cpp, `handle_message`):
    /// only for its own system id (not 0); a read answered on its link, a
    /// new value on every link; a PARAM_SET whose type is not the
    /// parameter's ignored; an unknown name or index answered with
    /// PARAM_ERROR DOES_NOT_EXIST to the sender, on its link.
    fn param_request(&mut self, link: u8, header: &MavHeader, msg: &MavMessage, req: ParamRequest) {
        use apm::MavParamType::{MAV_PARAM_TYPE_INT32, MAV_PARAM_TYPE_REAL32};
        let target = match msg {
            MavMessage::PARAM_REQUEST_LIST(p) => p.target_system,
            MavMessage::PARAM_REQUEST_READ(p) => p.target_system,
            MavMessage::PARAM_SET(p) => p.target_system,
            _ => return,
        };
        if target != self.sysid {
            return;
        }
        let error = |id: &str, index: i16| {
            MavMessage::PARAM_ERROR(apm::PARAM_ERROR_DATA {
                target_system: header.system_id as u8,
                target_component: header.component_id,
                param_id: id.into(),
                param_index: index,
                error: apm::MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST,
            })
        };
        match req {
            ParamRequest::List => {
                for i in 0..self.params.len() {
                    self.param_value(Link::Only(link), i);
                }
            }
            ParamRequest::Read(i) => self.param_value(Link::Only(link), i),
            ParamRequest::ReadUnknown(name, index) => {
                let m = if index >= 0 {
                    error("", index)
                } else {
                    error(&name, -1)
                };
                self.out.push_back((Link::Only(link), m));
            }
            ParamRequest::Set {
                name,
                value,
                wire_kind,
            } => {
                let Some(i) = self.params.find(&name) else {
                    self.out.push_back((Link::Only(link), error(&name, -1)));
                    return;
                };
                let kind = self.params.at(i).map(|p| p.kind);
                let int = kind == Some(MAV_PARAM_TYPE_INT32);
                let matches = if int {
                    wire_kind == MAV_PARAM_TYPE_INT32
                } else {
                    wire_kind == MAV_PARAM_TYPE_REAL32
                };
                if matches && self.params.set(&name, value).is_ok() {
                    self.param_value(Link::All, i);
                }
            }
        }
    }

    fn param_value(&mut self, to: Link, i: usize) {
        if let Some(m) = self.params.value_msg(i, Encoding::Bytewise) {
            self.out.push_back((to, m));
        }
    }

    /// Inject a vehicle fault.
    pub fn inject(&mut self, fault: VehicleFault) {
        match fault {
            VehicleFault::Die => self.dead = true,
            // Armed in the air, PX4 comes back disarmed and the vehicle
            // falls: down at once, as one that died.
            VehicleFault::Reboot if self.armed && !self.frame.on_ground() => self.dead = true,
            VehicleFault::Reboot => self.reboot.request(),
            VehicleFault::BatteryDrain(k) => self.battery.drain_factor = k.max(0.0),
            VehicleFault::BatteryCharge(f) => self.battery.set_charge(f),
            VehicleFault::GpsLost => {
                self.gps_lost = true;
                if self.armed && !self.frame.on_ground() {
                    self.text(
                        MavSeverity::MAV_SEVERITY_CRITICAL,
                        "Failsafe: no global position, landing",
                    );
                    self.nav = Nav::Land;
                    self.orbit = None;
                    self.failsafe = true;
                }
            }
        }
    }

    /// The reset of a [`VehicleFault::Reboot`] on the ground at `now`: a
    /// cold boot after [`reboot::COLD_BOOT_SILENT_S`].
    fn reset(&mut self, now: f64) {
        let at = now + reboot::COLD_BOOT_SILENT_S;
        let mut fresh = Px4::new(self.sysid, self.home, 1.0, at).with_boot(self.boot);
        fresh.params = self.params.clone();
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

    /// What the telemetry builders need.
    pub fn snapshot(&self, now: f64) -> Snapshot {
        Snapshot {
            sysid: self.sysid,
            boot_ms: ((now - self.boot_at) * 1000.0).max(0.0) as u32,
            now_s: now,
            home: self.home,
            pos: self.frame.pos,
            vel: self.frame.vel,
            yaw: self.frame.yaw,
            gps_fix: !self.gps_lost && self.boot.gps(self.since_boot(now)),
            ahrs_ok: self.boot.prearm(self.since_boot(now)),
            position_ready: self.pos_ready(now),
            // Commander's pre-flight checks: Hold needs the global position.
            prearm_ok: self.pos_ready(now),
            armed: self.armed,
            on_ground: self.frame.on_ground(),
            battery: self.battery.clone(),
            target: None,
            // MAVLINK2, MISSION_INT, COMMAND_INT, PARAM_ENCODE_BYTEWISE, ...
            capabilities: 0xe8ff,
            vehicle_type: apm::MavType::MAV_TYPE_QUADROTOR,
        }
    }

    /// Next frame to send (from component 1) and the link it goes out on.
    pub fn poll_transmit(&mut self) -> Option<(Link, MavMessage)> {
        self.out.pop_front()
    }
}

impl Vehicle for Px4 {
    fn sysid(&self) -> u8 {
        self.sysid
    }
    fn alive(&self) -> bool {
        !self.dead
    }
    fn on_frame(&mut self, link: u8, header: &MavHeader, msg: &MavMessage, now: f64) {
        self.handle(link, header, msg, now);
    }
    fn advance(&mut self, now: f64) {
        self.step(now);
    }
    fn next_frame(&mut self) -> Option<(Link, MavMessage)> {
        self.poll_transmit()
    }
    fn next_wakeup(&self) -> f64 {
        self.last_step + PHYSICS_DT
    }
    fn inject_fault(&mut self, fault: VehicleFault) {
        self.inject(fault);
    }
    fn unknown_command(
        &mut self,
        link: u8,
        cmd: &crate::link::deframe::UnknownCommand,
        now: f64,
    ) -> Option<Link> {
        // Answered on the link it came in on, as every COMMAND_ACK.
        let mine = cmd.target_system == self.sysid || cmd.target_system == 0;
        (mine && !self.dead && !self.reboot.silent(now)).then_some(Link::Only(link.min(LINK_GCS)))
    }
    fn set_parameter(&mut self, name: &str, value: f32, _now: f64) -> Result<usize, ParamError> {
        self.params.set(name, value)
    }
    fn set_turnaround(&mut self, after_s: Option<f64>) {
        self.turnaround = Turnaround::new(after_s);
    }
}
