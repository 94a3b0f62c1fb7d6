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

use super::battery::Battery;
use super::multicopter::{Enu, Limits, Multicopter, Setpoint};
use super::params::Params;
use super::streams::{ardupilot_group, ids, Streams, ALL_GROUPS};
use super::telemetry::{self, Snapshot};
use crate::model::GeoOrigin;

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
/// SERIAL0 stream-rate parameters and the stream group each sets.
const SR_PARAMS: [(&str, u8); 5] = [
    ("SR0_EXT_STAT", 2),
    ("SR0_POSITION", 6),
    ("SR0_EXTRA1", 10),
    ("SR0_EXTRA2", 11),
    ("SR0_EXTRA3", 12),
];

fn stream_group_of(param: &str) -> Option<u8> {
    SR_PARAMS.iter().find(|(n, _)| *n == param).map(|(_, g)| *g)
}

/// Physics step, seconds (50 Hz and more, independent of the streams).
pub const PHYSICS_DT: f64 = 0.02;

#[derive(Debug, Clone, Copy, PartialEq)]
enum RtlStage {
    Climb,
    Return,
    Land,
}

/// One emulated ArduCopter.
#[derive(Debug)]
pub struct ArduCopter {
    sysid: u8,
    home: GeoOrigin,
    boot_at: f64,
    last_step: f64,
    last_heartbeat: Option<f64>,
    /// Parameters.
    pub params: Params,
    mode: u32,
    armed: bool,
    frame: Multicopter,
    battery: Battery,
    target: Option<Enu>,
    rtl: RtlStage,
    circle: Option<(Enu, f64)>,
    rc3: Option<(u16, f64)>,
    landed_since: Option<f64>,
    failsafe: bool,
    dead: bool,
    pos_ready_sent: bool,
    streams: Streams,
    out: VecDeque<MavMessage>,
}

impl ArduCopter {
    /// A copter with system id `sysid` standing at `home`, booted at `now`,
    /// with `flight_time_s` of battery.
    pub fn new(sysid: u8, home: GeoOrigin, flight_time_s: f64, now: f64) -> ArduCopter {
        use apm::MavParamType::*;
        let params = Params::new(&[
            ("SYSID_THISMAV", sysid as f32, MAV_PARAM_TYPE_INT16),
            ("SYSID_MYGCS", 255.0, MAV_PARAM_TYPE_INT16),
            ("WPNAV_SPEED", 1000.0, MAV_PARAM_TYPE_REAL32),
            ("WPNAV_SPEED_UP", 250.0, MAV_PARAM_TYPE_REAL32),
            ("WPNAV_SPEED_DN", 150.0, MAV_PARAM_TYPE_REAL32),
            ("WPNAV_ACCEL", 250.0, MAV_PARAM_TYPE_REAL32),
            ("CIRCLE_RADIUS", 1000.0, MAV_PARAM_TYPE_REAL32),
            ("CIRCLE_RATE", 20.0, MAV_PARAM_TYPE_REAL32),
            ("RTL_ALT", 1500.0, MAV_PARAM_TYPE_INT32),
            ("LAND_SPEED", 50.0, MAV_PARAM_TYPE_INT16),
            ("PILOT_SPEED_UP", 250.0, MAV_PARAM_TYPE_INT16),
            ("PILOT_SPEED_DN", 0.0, MAV_PARAM_TYPE_INT16),
            ("DISARM_DELAY", 10.0, MAV_PARAM_TYPE_INT8),
            (
                "BATT_CAPACITY",
                Battery::capacity_mah(flight_time_s) as f32,
                MAV_PARAM_TYPE_INT32,
            ),
            ("BATT_LOW_MAH", 0.0, MAV_PARAM_TYPE_INT32),
            ("BATT_FS_LOW_ACT", 2.0, MAV_PARAM_TYPE_INT8),
            ("SIM_EKF_DELAY", 3.0, MAV_PARAM_TYPE_REAL32),
            // Stream rates of SERIAL0 in Hz, per ArduPilot stream group;
            // 0 on SITL's first port, so nothing streams until asked.
            ("SR0_EXT_STAT", 0.0, MAV_PARAM_TYPE_INT16),
            ("SR0_POSITION", 0.0, MAV_PARAM_TYPE_INT16),
            ("SR0_EXTRA1", 0.0, MAV_PARAM_TYPE_INT16),
            ("SR0_EXTRA2", 0.0, MAV_PARAM_TYPE_INT16),
            ("SR0_EXTRA3", 0.0, MAV_PARAM_TYPE_INT16),
        ]);
        let mut c = ArduCopter {
            sysid,
            home,
            boot_at: now,
            last_step: now,
            last_heartbeat: None,
            params,
            mode: mode::STABILIZE,
            armed: false,
            frame: Multicopter::default(),
            battery: Battery::new(flight_time_s),
            target: None,
            rtl: RtlStage::Climb,
            circle: None,
            rc3: None,
            landed_since: None,
            failsafe: false,
            dead: false,
            pos_ready_sent: false,
            streams: Streams::default(),
            out: VecDeque::new(),
        };
        c.text(
            MavSeverity::MAV_SEVERITY_INFO,
            "ArduCopter V4.7.0-dev (emulated)",
        );
        c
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

    /// Armed state.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Position from home, metres east/north/up.
    pub fn position(&self) -> Enu {
        self.frame.pos
    }

    fn pos_ready(&self, now: f64) -> bool {
        now - self.boot_at >= self.params.get("SIM_EKF_DELAY") as f64
    }

    fn limits(&self) -> Limits {
        Limits {
            speed_mps: self.params.get("WPNAV_SPEED") as f64 / 100.0,
            climb_mps: self.params.get("WPNAV_SPEED_UP") as f64 / 100.0,
            descent_mps: self.params.get("WPNAV_SPEED_DN") as f64 / 100.0,
            accel_mps2: self.params.get("WPNAV_ACCEL") as f64 / 100.0,
        }
    }

    fn text(&mut self, severity: MavSeverity, s: &str) {
        self.out
            .push_back(MavMessage::STATUSTEXT(apm::STATUSTEXT_DATA {
                severity,
                text: s.into(),
                id: 0,
                chunk_seq: 0,
            }));
    }

    fn ack(&mut self, command: MavCmd, result: MavResult, header: &MavHeader) {
        self.out
            .push_back(MavMessage::COMMAND_ACK(apm::COMMAND_ACK_DATA {
                command,
                result,
                progress: 0,
                result_param2: 0,
                target_system: header.system_id as u8,
                target_component: header.component_id,
            }));
    }

    fn for_me(&self, target_system: u8) -> bool {
        target_system == self.sysid || target_system == 0
    }

    /// A frame arrived at `now` (sim seconds).
    pub fn handle(&mut self, header: &MavHeader, msg: &MavMessage, now: f64) {
        if self.dead {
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
                self.position_target(t);
            }
            MavMessage::PARAM_REQUEST_LIST(p) if self.for_me(p.target_system) => {
                for i in 0..self.params.len() {
                    self.param_value(i);
                }
            }
            MavMessage::PARAM_REQUEST_READ(p) if self.for_me(p.target_system) => {
                let name = p
                    .param_id
                    .to_str()
                    .unwrap_or("")
                    .trim_end_matches('\0')
                    .to_owned();
                let i = if p.param_index >= 0 {
                    Some(p.param_index as usize)
                } else {
                    self.params.find(&name)
                };
                if let Some(i) = i.filter(|i| *i < self.params.len()) {
                    self.param_value(i);
                }
            }
            MavMessage::PARAM_SET(p) if self.for_me(p.target_system) => {
                let name = p
                    .param_id
                    .to_str()
                    .unwrap_or("")
                    .trim_end_matches('\0')
                    .to_owned();
                if let Ok(i) = self.params.set(&name, p.param_value) {
                    if let Some(g) = stream_group_of(&name) {
                        self.set_group_rate(g, self.params.get(&name), now);
                    }
                    self.param_value(i);
                }
            }
            MavMessage::REQUEST_DATA_STREAM(r) if self.for_me(r.target_system) => {
                let id = r.req_stream_id as u8;
                let groups: Vec<u8> = if id == 0 {
                    ALL_GROUPS.to_vec()
                } else {
                    vec![id]
                };
                let rate = if r.start_stop == 0 {
                    0.0
                } else {
                    r.req_message_rate as f32
                };
                for g in groups {
                    // ArduPilot keeps the rate in the SRn_ parameter.
                    if let Some(name) = SR_PARAMS.iter().find(|(_, gg)| *gg == g).map(|(n, _)| *n) {
                        let _ = self.params.set(name, rate);
                    }
                    self.set_group_rate(g, rate, now);
                }
            }
            // Accepted only from the ground station SYSID_MYGCS names.
            MavMessage::RC_CHANNELS_OVERRIDE(rc)
                if self.for_me(rc.target_system)
                    && header.system_id as f32 == self.params.get("SYSID_MYGCS")
                    && rc.chan3_raw != 0
                    && rc.chan3_raw != u16::MAX =>
            {
                self.rc3 = Some((rc.chan3_raw, now));
            }
            _ => {}
        }
    }

    fn set_group_rate(&mut self, group: u8, hz: f32, now: f64) {
        let interval = (hz > 0.0).then(|| 1.0 / hz as f64);
        for m in ardupilot_group(group) {
            self.streams.set(*m, interval, now);
        }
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

    fn set_mode(&mut self, m: u32, now: f64) -> MavResult {
        if !KNOWN_MODES.contains(&m) {
            return MavResult::MAV_RESULT_DENIED;
        }
        if m == mode::GUIDED && !self.pos_ready(now) {
            return MavResult::MAV_RESULT_FAILED;
        }
        self.mode = m;
        match m {
            mode::GUIDED | mode::LOITER | mode::BRAKE => self.target = Some(self.frame.pos),
            mode::RTL => self.rtl = RtlStage::Climb,
            mode::CIRCLE => {
                // Centre CIRCLE_RADIUS ahead of the vehicle.
                let r = self.params.get("CIRCLE_RADIUS") as f64 / 100.0;
                let ahead = Enu::new(self.frame.yaw.sin(), self.frame.yaw.cos(), 0.0) * r;
                let c = self.frame.pos + ahead;
                let angle = (self.frame.pos.x - c.x).atan2(self.frame.pos.y - c.y);
                self.circle = Some((c, angle));
            }
            _ => {}
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    fn command(
        &mut self,
        cmd: MavCmd,
        p: [f32; 7],
        int: Option<(i32, i32, f32)>,
        now: f64,
    ) -> MavResult {
        use MavCmd::*;
        match cmd {
            MAV_CMD_COMPONENT_ARM_DISARM => {
                if p[0] == 1.0 {
                    self.arm(p[1] == FORCE_ARM, now)
                } else if p[0] == 0.0 {
                    if self.frame.on_ground() || p[1] == FORCE_ARM {
                        self.disarm("Disarming motors");
                        MavResult::MAV_RESULT_ACCEPTED
                    } else {
                        MavResult::MAV_RESULT_FAILED
                    }
                } else {
                    MavResult::MAV_RESULT_DENIED
                }
            }
            MAV_CMD_DO_SET_MODE => {
                if !p[1].is_finite() || p[1] < 0.0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                self.set_mode(p[1] as u32, now)
            }
            MAV_CMD_NAV_TAKEOFF => {
                let alt = p[6];
                if !alt.is_finite() || alt <= 0.0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                if self.mode != mode::GUIDED || !self.armed || !self.frame.on_ground() {
                    return MavResult::MAV_RESULT_FAILED;
                }
                self.target = Some(Enu::new(self.frame.pos.x, self.frame.pos.y, alt as f64));
                self.landed_since = None;
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_NAV_RETURN_TO_LAUNCH => self.set_mode(mode::RTL, now),
            MAV_CMD_NAV_LAND => self.set_mode(mode::LAND, now),
            MAV_CMD_DO_REPOSITION => {
                let Some((lat, lon, z)) = int else {
                    return MavResult::MAV_RESULT_UNSUPPORTED;
                };
                if !z.is_finite() || lat == 0 && lon == 0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                if (p[1] as u32) & 1 == 1
                    && self.mode != mode::GUIDED
                    && self.set_mode(mode::GUIDED, now) != MavResult::MAV_RESULT_ACCEPTED
                {
                    return MavResult::MAV_RESULT_FAILED;
                }
                if self.mode != mode::GUIDED || !self.armed {
                    return MavResult::MAV_RESULT_FAILED;
                }
                let xy = self.home.to_local(lat as f64 / 1e7, lon as f64 / 1e7);
                self.target = Some(Enu::new(xy.x, xy.y, z as f64 - self.home.alt_m));
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_DO_CHANGE_SPEED => {
                if !(p[1].is_finite() && p[1] > 0.0) {
                    return MavResult::MAV_RESULT_DENIED;
                }
                let _ = self.params.set("WPNAV_SPEED", p[1] * 100.0);
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_SET_MESSAGE_INTERVAL => {
                if !p[0].is_finite() || !p[1].is_finite() {
                    return MavResult::MAV_RESULT_DENIED;
                }
                // -1 stops the stream, 0 asks for the default rate (1 Hz here).
                let interval = if p[1] < 0.0 {
                    None
                } else if p[1] == 0.0 {
                    Some(1.0)
                } else {
                    Some(p[1] as f64 / 1e6)
                };
                self.streams.set(p[0] as u32, interval, now);
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_REQUEST_MESSAGE => {
                if !p[0].is_finite() {
                    return MavResult::MAV_RESULT_DENIED;
                }
                match self.snapshot(now).message(p[0] as u32) {
                    Some(m) => {
                        self.out.push_back(m);
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    None => MavResult::MAV_RESULT_UNSUPPORTED,
                }
            }
            MAV_CMD_GET_HOME_POSITION => {
                if let Some(m) = self.snapshot(now).message(ids::HOME_POSITION) {
                    self.out.push_back(m);
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                if let Some(m) = self.snapshot(now).message(ids::AUTOPILOT_VERSION) {
                    self.out.push_back(m);
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            // ArduCopter has no DO_ORBIT; unknown commands alike.
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        }
    }

    fn arm(&mut self, force: bool, now: f64) -> MavResult {
        if self.armed {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        if !force && !self.pos_ready(now) {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Arm: Need Position Estimate",
            );
            return MavResult::MAV_RESULT_FAILED;
        }
        if !force && matches!(self.mode, mode::RTL | mode::LAND | mode::CIRCLE) {
            self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Arm: Mode not armable");
            return MavResult::MAV_RESULT_FAILED;
        }
        self.armed = true;
        self.landed_since = Some(now);
        self.target = Some(self.frame.pos);
        self.text(MavSeverity::MAV_SEVERITY_INFO, "Arming motors");
        if let Some(m) = self.snapshot(now).message(ids::HOME_POSITION) {
            self.out.push_back(m);
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    fn disarm(&mut self, why: &str) {
        if self.armed {
            self.armed = false;
            self.text(MavSeverity::MAV_SEVERITY_INFO, why);
        }
        self.landed_since = None;
    }

    fn position_target(&mut self, t: &apm::SET_POSITION_TARGET_GLOBAL_INT_DATA) {
        use apm::MavFrame::*;
        if self.mode != mode::GUIDED {
            return;
        }
        // A group is ignored if any of its bits is set (position: bits 0-2).
        if t.type_mask.bits() & 0b111 != 0 {
            return;
        }
        let xy = self
            .home
            .to_local(t.lat_int as f64 / 1e7, t.lon_int as f64 / 1e7);
        let up = match t.coordinate_frame {
            MAV_FRAME_GLOBAL_RELATIVE_ALT_INT | MAV_FRAME_GLOBAL_RELATIVE_ALT => t.alt as f64,
            MAV_FRAME_GLOBAL_INT | MAV_FRAME_GLOBAL => t.alt as f64 - self.home.alt_m,
            _ => return,
        };
        if !up.is_finite() || t.lat_int == 0 && t.lon_int == 0 {
            return;
        }
        self.target = Some(Enu::new(xy.x, xy.y, up));
    }

    /// Advance the vehicle to `now` and queue what is due.
    pub fn step(&mut self, now: f64) {
        if self.dead {
            return;
        }
        while self.last_step + PHYSICS_DT <= now {
            self.last_step += PHYSICS_DT;
            self.physics(self.last_step);
            if self.dead {
                return;
            }
        }
        if self.last_heartbeat.is_none_or(|t| now - t >= 1.0) {
            self.last_heartbeat = Some(now);
            self.out.push_back(telemetry::heartbeat_copter(
                self.mode,
                self.armed,
                self.system_status(now),
            ));
        }
        if !self.pos_ready_sent && self.pos_ready(now) {
            self.pos_ready_sent = true;
            self.text(MavSeverity::MAV_SEVERITY_INFO, "EKF3 IMU0 is using GPS");
            if let Some(m) = self.snapshot(now).message(ids::HOME_POSITION) {
                self.out.push_back(m);
            }
        }
        let snap = self.snapshot(now);
        for id in self.streams.due(now) {
            if let Some(m) = snap.message(id) {
                self.out.push_back(m);
            }
        }
    }

    fn system_status(&self, now: f64) -> apm::MavState {
        if !self.pos_ready(now) {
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
            self.setpoint(&lim)
        };
        self.frame.step(PHYSICS_DT, sp, &lim);
        self.battery
            .drain(PHYSICS_DT, self.armed, flying, self.frame.vel.z);
        if self.battery.empty() {
            self.dead = true;
            return;
        }
        if !self.failsafe && self.armed && self.battery.remaining() < 0.2 {
            self.failsafe = true;
            self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Battery 1 is low");
            match self.params.get("BATT_FS_LOW_ACT") as i32 {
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
                self.params.get("DISARM_DELAY") as f64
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

    fn setpoint(&mut self, lim: &Limits) -> Setpoint {
        match self.mode {
            mode::GUIDED | mode::LOITER | mode::BRAKE | mode::AUTO => match self.target {
                Some(t) if self.frame.on_ground() && t.z <= 0.5 => Setpoint::Hold,
                Some(t) => Setpoint::Position(t),
                None => Setpoint::Hold,
            },
            mode::LAND => Setpoint::Land {
                rate: self.params.get("LAND_SPEED") as f64 / 100.0,
            },
            mode::RTL => {
                let rtl_alt = (self.params.get("RTL_ALT") as f64 / 100.0).max(self.frame.pos.z);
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
                        rate: self.params.get("LAND_SPEED") as f64 / 100.0,
                    },
                }
            }
            mode::CIRCLE => {
                let Some((c, angle)) = self.circle else {
                    return Setpoint::Hold;
                };
                let r = self.params.get("CIRCLE_RADIUS") as f64 / 100.0;
                let rate = (self.params.get("CIRCLE_RATE") as f64).to_radians();
                // Speed limited by the acceleration limit on the circle.
                let w = rate.abs().min((lim.accel_mps2 / r.max(1.0)).sqrt());
                let angle = angle + w * rate.signum() * PHYSICS_DT;
                self.circle = Some((c, angle));
                // Climb from the pilot's throttle: low stick (no RC) descends.
                let throttle = self.rc3.map(|(v, _)| v).unwrap_or(1000);
                let vz = if throttle < 1400 {
                    -lim.descent_mps
                } else if throttle > 1600 {
                    self.params.get("PILOT_SPEED_UP") as f64 / 100.0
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

    /// What the telemetry builders need.
    pub fn snapshot(&self, now: f64) -> Snapshot {
        let ready = self.pos_ready(now);
        Snapshot {
            sysid: self.sysid,
            boot_ms: ((now - self.boot_at) * 1000.0).max(0.0) as u32,
            now_s: now,
            home: self.home,
            pos: self.frame.pos,
            vel: self.frame.vel,
            yaw: self.frame.yaw,
            position_ready: ready,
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
        let hb = self.last_heartbeat.map_or(self.last_step, |t| t + 1.0);
        let streams = self.streams.next_due().unwrap_or(f64::INFINITY);
        (self.last_step + PHYSICS_DT).min(hb).min(streams)
    }
}
