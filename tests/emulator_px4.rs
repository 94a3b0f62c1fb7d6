//! The PX4 personality in virtual time, without sockets: the answers PX4's
//! Commander gives, its custom-mode encoding, its two links, orbit and
//! offboard rules.

#![allow(deprecated)]

use firewatch::emulator::px4::{Nav, Px4, LINK_API, LINK_GCS};
use firewatch::emulator::Link;
use firewatch::emulator::{command_long, Boot};
use firewatch::model::GeoOrigin;
use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavMessage, MavResult};
use mavlink::MavHeader;

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};
const HOME: GeoOrigin = GeoOrigin {
    lat: 47.397742,
    lon: 8.545594,
    alt_m: 488.0,
};
const NAN: f32 = f32::NAN;

/// A PX4 that has run `t` seconds, with what it sent.
struct Sim {
    v: Px4,
    now: f64,
    sent: Vec<(Link, MavMessage)>,
}

impl Sim {
    /// PX4 on the strict boot (global position at 12 s).
    fn strict() -> Sim {
        Sim {
            v: Px4::new(1, HOME, 1200.0, 0.0),
            now: 0.0,
            sent: Vec::new(),
        }
    }

    /// PX4 on the quick boot (a position estimate at 3 s), for the tests
    /// that fly: the boot is not what they test.
    fn quick_boot() -> Sim {
        let mut s = Sim::strict();
        s.v = s.v.with_boot(Boot::QUICK);
        s
    }

    fn run(&mut self, dt: f64) {
        let end = self.now + dt;
        while self.now < end {
            self.now = (self.now + 0.1).min(end);
            self.v.step(self.now);
            self.sent
                .extend(std::iter::from_fn(|| self.v.poll_transmit()));
        }
    }

    /// Send a COMMAND_LONG on `link`; the acks that came back, with their link.
    fn command(&mut self, link: u8, cmd: MavCmd, p: [f32; 7]) -> Vec<(Link, MavResult)> {
        self.v
            .handle(link, &GCS, &command_long(1, cmd, p), self.now);
        let mut acks = Vec::new();
        while let Some((l, m)) = self.v.poll_transmit() {
            if let MavMessage::COMMAND_ACK(a) = &m {
                assert_eq!(a.command, cmd);
                acks.push((l, a.result));
            }
            self.sent.push((l, m));
        }
        acks
    }

    fn result(&mut self, cmd: MavCmd, p: [f32; 7]) -> MavResult {
        let acks = self.command(LINK_API, cmd, p);
        assert_eq!(acks.len(), 1, "one ack for {cmd:?}: {acks:?}");
        acks[0].1
    }

    fn texts(&self) -> Vec<String> {
        self.sent
            .iter()
            .filter_map(|(_, m)| match m {
                MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("").to_owned()),
                _ => None,
            })
            .collect()
    }

    fn airborne(alt: f32) -> Sim {
        let mut s = Sim::quick_boot();
        s.run(3.0);
        assert_eq!(
            s.result(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm()),
            ACCEPTED
        );
        let amsl = HOME.alt_m as f32 + alt;
        let p = [NAN, NAN, NAN, NAN, NAN, NAN, amsl];
        assert_eq!(s.result(MavCmd::MAV_CMD_NAV_TAKEOFF, p), ACCEPTED);
        s.run(alt as f64 / 1.5 + 5.0);
        assert_eq!(s.v.nav(), Nav::Hold);
        assert!((s.v.position().z - alt as f64).abs() < 0.5);
        s
    }
}

const ACCEPTED: MavResult = MavResult::MAV_RESULT_ACCEPTED;

fn arm() -> [f32; 7] {
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
}

fn last_heartbeat(s: &Sim) -> apm::HEARTBEAT_DATA {
    s.sent
        .iter()
        .rev()
        .find_map(|(_, m)| match m {
            MavMessage::HEARTBEAT(h) => Some(h.clone()),
            _ => None,
        })
        .expect("a heartbeat")
}

#[test]
fn heartbeat_says_px4_in_hold_and_streams_run_unasked_on_both_links() {
    let mut s = Sim::quick_boot();
    s.run(3.0);
    let hb = last_heartbeat(&s);
    assert_eq!(hb.autopilot, apm::MavAutopilot::MAV_AUTOPILOT_PX4);
    assert_eq!(hb.mavtype, apm::MavType::MAV_TYPE_QUADROTOR);
    assert_eq!(hb.custom_mode, 0x0304_0000, "AUTO.LOITER");
    assert_eq!(hb.base_mode.bits(), 29);
    let count = |link: u8, id: u32| {
        s.sent
            .iter()
            .filter(|(l, m)| *l == Link::Only(link) && mavlink::Message::message_id(m) == id)
            .count()
    };
    // 3 s at 50 Hz of GLOBAL_POSITION_INT on each link; SYS_STATUS 5 Hz on
    // the API link, 1 Hz on the GCS link.
    assert!(
        (140..=160).contains(&count(LINK_API, 33)),
        "{}",
        count(LINK_API, 33)
    );
    assert!((140..=160).contains(&count(LINK_GCS, 33)));
    assert!((14..=16).contains(&count(LINK_API, 1)));
    assert!((2..=4).contains(&count(LINK_GCS, 1)));
    assert!(
        count(LINK_API, 24) == 0 && count(LINK_GCS, 24) >= 14,
        "GPS_RAW_INT on the GCS link"
    );
}

#[test]
fn arming_before_the_estimate_is_temporarily_rejected_and_a_bad_arm_param_gets_no_ack() {
    let mut s = Sim::strict();
    s.run(11.8);
    assert_eq!(
        s.result(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm()),
        MavResult::MAV_RESULT_TEMPORARILY_REJECTED
    );
    assert!(s.texts().iter().any(|t| t.starts_with("Arming denied")));
    s.run(0.4);
    let mut p = arm();
    p[0] = NAN;
    assert!(s
        .command(LINK_API, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, p)
        .is_empty());
    assert!(!s.v.armed());
    assert_eq!(
        s.result(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm()),
        ACCEPTED
    );
    assert!(s.v.armed());
    assert_eq!(
        last_heartbeat(&s).base_mode.bits() & 128,
        0,
        "heartbeat not yet sent"
    );
    s.run(1.0);
    assert_eq!(last_heartbeat(&s).base_mode.bits(), 157);
}

#[test]
fn takeoff_with_nan_altitude_uses_mis_takeoff_alt_then_holds() {
    let mut s = Sim::quick_boot();
    s.run(3.0);
    s.result(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm());
    assert_eq!(s.result(MavCmd::MAV_CMD_NAV_TAKEOFF, [NAN; 7]), ACCEPTED);
    assert!(s
        .texts()
        .iter()
        .any(|t| t == "Using default takeoff altitude: 2.5 m"));
    assert_eq!(s.v.nav(), Nav::Takeoff);
    s.run(1.0);
    assert_eq!(last_heartbeat(&s).custom_mode, 0x0204_0000, "AUTO.TAKEOFF");
    s.run(5.0);
    assert_eq!(s.v.nav(), Nav::Hold);
    assert!(
        (s.v.position().z - 2.5).abs() < 0.35,
        "{}",
        s.v.position().z
    );
}

#[test]
fn acks_go_back_only_on_the_link_the_command_came_in_on() {
    let mut s = Sim::quick_boot();
    s.run(3.0);
    let acks = s.command(LINK_GCS, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm());
    assert_eq!(acks, vec![(Link::Only(LINK_GCS), ACCEPTED)]);
}

#[test]
fn reposition_needs_its_mode_flag_and_flies_at_cruise_speed() {
    let mut s = Sim::airborne(20.0);
    let north = HOME.lat as f32 + 100.0 / 111_195.0;
    let amsl = HOME.alt_m as f32 + 20.0;
    let p = [-1.0, 0.0, 0.0, NAN, north, HOME.lon as f32, amsl];
    assert_eq!(
        s.result(MavCmd::MAV_CMD_DO_REPOSITION, p),
        MavResult::MAV_RESULT_UNSUPPORTED
    );
    let p = [-1.0, 1.0, 0.0, NAN, north, HOME.lon as f32, amsl];
    assert_eq!(s.result(MavCmd::MAV_CMD_DO_REPOSITION, p), ACCEPTED);
    let mut top = 0.0f64;
    for _ in 0..300 {
        s.run(0.1);
        top = top.max(s.v.velocity().xy().norm());
    }
    assert_eq!(s.v.nav(), Nav::Hold, "DO_REPOSITION stays in Hold");
    assert!(
        (s.v.position().y - 100.0).abs() < 2.0,
        "{:?}",
        s.v.position()
    );
    assert!(
        (4.5..=5.2).contains(&top),
        "MPC_XY_CRUISE 5 m/s, flew {top}"
    );
}

/// Bearing of the vehicle from `c`, radians clockwise from north.
fn bearing(s: &Sim, c: (f64, f64)) -> f64 {
    let p = s.v.position();
    (p.x - c.0).atan2(p.y - c.1)
}

fn orbit(radius: f32) -> (Sim, f64, f64) {
    let mut s = Sim::airborne(20.0);
    let p = [radius, 4.0, 0.0, NAN, NAN, NAN, NAN];
    assert_eq!(s.result(MavCmd::MAV_CMD_DO_ORBIT, p), ACCEPTED);
    s.run(30.0);
    let before = s.sent.len();
    let (mut turn, mut last) = (0.0, bearing(&s, (0.0, 0.0)));
    let mut dist = Vec::new();
    for _ in 0..200 {
        s.run(0.1);
        let b = bearing(&s, (0.0, 0.0));
        let d = (b - last + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        turn += d;
        last = b;
        dist.push(s.v.position().xy().norm());
    }
    let statuses = s.sent[before..]
        .iter()
        .filter(|(_, m)| matches!(m, MavMessage::ORBIT_EXECUTION_STATUS(_)))
        .count();
    assert!(
        (130..=150).contains(&statuses),
        "5 Hz + 2 Hz for 20 s: {statuses}"
    );
    let mean = dist.iter().sum::<f64>() / dist.len() as f64;
    (s, turn, mean)
}

#[test]
fn orbit_positive_radius_is_clockwise_in_posctl_orbit_with_status_streamed() {
    let (s, turn, mean) = orbit(25.0);
    assert!(turn > 2.5, "clockwise: turned {turn} rad in 20 s at 4 m/s");
    assert!((mean - 25.0).abs() < 1.0, "radius {mean}");
    let hb = last_heartbeat(&s);
    assert_eq!(hb.custom_mode, 0x0103_0000, "POSCTL/ORBIT");
    assert_eq!(hb.base_mode.bits(), 145);
}

#[test]
fn orbit_negative_radius_is_counter_clockwise_and_leaving_stops_the_status() {
    let (mut s, turn, mean) = orbit(-25.0);
    assert!(turn < -2.5, "counter-clockwise: turned {turn}");
    assert!((mean - 25.0).abs() < 1.0);
    s.result(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7]);
    let before = s.sent.len();
    s.run(2.0);
    assert!(!s.sent[before..]
        .iter()
        .any(|(_, m)| matches!(m, MavMessage::ORBIT_EXECUTION_STATUS(_))));
}

#[test]
fn orbit_out_of_range_is_denied_and_on_the_ground_rejected() {
    let mut s = Sim::quick_boot();
    s.run(3.0);
    let p = [30.0, 4.0, 0.0, NAN, NAN, NAN, NAN];
    assert_eq!(
        s.result(MavCmd::MAV_CMD_DO_ORBIT, p),
        MavResult::MAV_RESULT_TEMPORARILY_REJECTED
    );
    let mut s = Sim::airborne(10.0);
    let p = [5000.0, 4.0, 0.0, NAN, NAN, NAN, NAN];
    assert_eq!(
        s.result(MavCmd::MAV_CMD_DO_ORBIT, p),
        MavResult::MAV_RESULT_DENIED
    );
}

fn local_setpoint(s: &mut Sim, north: f32, east: f32, up: f32) {
    let t = apm::SET_POSITION_TARGET_LOCAL_NED_DATA {
        x: north,
        y: east,
        z: -up,
        type_mask: apm::PositionTargetTypemask::from_bits_truncate(0x0DF8),
        target_system: 1,
        target_component: 1,
        coordinate_frame: apm::MavFrame::MAV_FRAME_LOCAL_NED,
        ..Default::default()
    };
    s.v.handle(
        LINK_API,
        &GCS,
        &MavMessage::SET_POSITION_TARGET_LOCAL_NED(t),
        s.now,
    );
}

#[test]
fn offboard_needs_streaming_setpoints_and_falls_back_to_hold_when_they_stop() {
    let mut s = Sim::airborne(10.0);
    let offboard = [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        s.result(MavCmd::MAV_CMD_DO_SET_MODE, offboard),
        MavResult::MAV_RESULT_TEMPORARILY_REJECTED
    );
    for _ in 0..5 {
        local_setpoint(&mut s, 30.0, 0.0, 10.0);
        s.run(0.2);
    }
    assert_eq!(s.result(MavCmd::MAV_CMD_DO_SET_MODE, offboard), ACCEPTED);
    for _ in 0..100 {
        local_setpoint(&mut s, 30.0, 0.0, 10.0);
        s.run(0.2);
    }
    assert_eq!(s.v.nav(), Nav::Offboard);
    assert!(
        (s.v.position().y - 30.0).abs() < 1.0,
        "{:?}",
        s.v.position()
    );
    s.run(2.0);
    assert_eq!(s.v.nav(), Nav::Hold, "offboard loss after COM_OF_LOSS_T");
}

#[test]
fn rtl_returns_lands_disarms_and_holds_again() {
    let mut s = Sim::airborne(20.0);
    let north = HOME.lat as f32 + 50.0 / 111_195.0;
    let p = [
        -1.0,
        1.0,
        0.0,
        NAN,
        north,
        HOME.lon as f32,
        HOME.alt_m as f32 + 20.0,
    ];
    s.result(MavCmd::MAV_CMD_DO_REPOSITION, p);
    s.run(20.0);
    assert_eq!(
        s.result(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7]),
        ACCEPTED
    );
    s.run(1.0);
    assert_eq!(last_heartbeat(&s).custom_mode, 0x0504_0000, "AUTO.RTL");
    let mut top = 0.0f64;
    for _ in 0..1500 {
        s.run(0.1);
        top = top.max(s.v.position().z);
    }
    // RTL_RETURN_ALT as PX4 SITL's rc.mc_defaults sets it: 30 m (the
    // firmware's 60 m otherwise), the height measured on PX4 SITL.
    let ret =
        s.v.params
            .get(firewatch::emulator::px4::parameters::RTL_RETURN_ALT) as f64;
    assert_eq!(ret, 30.0);
    assert!(
        top > ret - 1.0 && top < ret + 2.0,
        "climbed to RTL_RETURN_ALT: {top}"
    );
    assert!(!s.v.armed());
    assert_eq!(s.v.nav(), Nav::Hold);
    assert!(s.v.position().norm() < 1.5, "{:?}", s.v.position());
}

#[test]
fn integer_parameters_travel_bytewise() {
    let mut s = Sim::quick_boot();
    let read = MavMessage::PARAM_REQUEST_READ(apm::PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: "MAV_SYS_ID".into(),
    });
    s.v.handle(LINK_API, &GCS, &read, 0.0);
    let value = std::iter::from_fn(|| s.v.poll_transmit())
        .find_map(|(_, m)| match m {
            MavMessage::PARAM_VALUE(p) => Some(p),
            _ => None,
        })
        .expect("PARAM_VALUE");
    assert_eq!(value.param_type, apm::MavParamType::MAV_PARAM_TYPE_INT32);
    assert_eq!(value.param_value.to_bits(), 1);
    let set = MavMessage::PARAM_SET(apm::PARAM_SET_DATA {
        param_value: f32::from_bits(7),
        target_system: 1,
        target_component: 1,
        param_id: "MAV_SYS_ID".into(),
        param_type: apm::MavParamType::MAV_PARAM_TYPE_INT32,
    });
    s.v.handle(LINK_API, &GCS, &set, 0.0);
    assert_eq!(
        s.v.params
            .get(firewatch::emulator::px4::parameters::MAV_SYS_ID),
        7.0
    );
}

#[test]
fn orbit_at_30_m_and_5_m_s_flies_the_ground_speed_px4_sitl_flies() {
    // PX4 SITL (SIH): 4.23-4.25 m/s for 5 m/s asked at 30 m.
    let mut s = Sim::airborne(20.0);
    let p = [30.0, 5.0, 0.0, NAN, NAN, NAN, NAN];
    assert_eq!(s.result(MavCmd::MAV_CMD_DO_ORBIT, p), ACCEPTED);
    s.run(40.0);
    let mut speeds = Vec::new();
    let mut dist = Vec::new();
    for _ in 0..300 {
        s.run(0.1);
        speeds.push(s.v.velocity().xy().norm());
        dist.push(s.v.position().xy().norm());
    }
    let speed = speeds.iter().sum::<f64>() / speeds.len() as f64;
    let mean = dist.iter().sum::<f64>() / dist.len() as f64;
    println!("orbit 30 m at 5 m/s: {speed:.2} m/s at {mean:.1} m");
    assert!((4.2..=4.28).contains(&speed), "{speed:.2} m/s");
    assert!(speeds.iter().all(|v| (v - speed).abs() < 0.1));
    assert!((mean - 30.0).abs() < 1.5, "radius {mean:.1}");
}
