//! The strict boot of the emulated ArduCopter, as measured on ArduCopter
//! SITL (docs/emulator.md, "Boot and pre-arm"): GPS lat/lon from about 6 s,
//! "EKF3 IMU0 origin set" at about 16 s, the pre-arm bit healthy in
//! STABILIZE from about 20 s while GUIDED arming is refused with "Arm: Need
//! Position Estimate" until "EKF3 IMU0 is using GPS" at about 38 s. Times
//! are read on the vehicle's own clock (time_boot_ms of SYSTEM_TIME and
//! GLOBAL_POSITION_INT), once in virtual time and once over TCP through
//! `firewatch emulate --speedup 10` (the default boot), where they are the
//! same simulated seconds, ten times faster on the wall.

// Real clients still send REQUEST_DATA_STREAM; SITL's SERIAL0 needs it.
#![allow(deprecated)]

use crate::common;

use std::collections::VecDeque;

use firewatch::emulator::arducopter::{mode, ArduCopter};
use firewatch::emulator::command_long;
use firewatch::model::GeoOrigin;
use mavlink::dialects::ardupilotmega::{
    self as apm, MavCmd, MavMessage, MavResult, MavSysStatusSensor,
};
use mavlink::{MavConnection, MavHeader};

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};

/// A ground station's end of a link to one vehicle.
trait Link {
    fn send(&mut self, msg: MavMessage);
    fn recv(&mut self) -> MavMessage;
}

/// The vehicle in virtual time: stepped 50 ms whenever it has nothing to say.
struct Pure {
    v: ArduCopter,
    now: f64,
    queue: VecDeque<MavMessage>,
}

impl Link for Pure {
    fn send(&mut self, msg: MavMessage) {
        self.v.handle(&GCS, &msg, self.now);
    }
    fn recv(&mut self) -> MavMessage {
        loop {
            if let Some(m) = self.queue.pop_front() {
                return m;
            }
            self.now += 0.05;
            self.v.step(self.now);
            self.queue
                .extend(std::iter::from_fn(|| self.v.poll_transmit()));
        }
    }
}

/// The vehicle behind `firewatch emulate` over TCP.
struct Socket<C: MavConnection<MavMessage>>(C);

impl<C: MavConnection<MavMessage>> Link for Socket<C> {
    fn send(&mut self, msg: MavMessage) {
        self.0.send(&GCS, &msg).expect("send to the emulator");
    }
    fn recv(&mut self) -> MavMessage {
        loop {
            match self.0.recv() {
                Ok((_, m)) => return m,
                Err(mavlink::error::MessageReadError::Io(e)) => panic!("link lost: {e}"),
                Err(_) => continue,
            }
        }
    }
}

/// What a ground station saw of the boot, in seconds of the vehicle's clock.
#[derive(Debug, Default)]
struct Seen {
    /// HEARTBEAT back in STABILIZE after a GUIDED request at 1 s.
    guided_reverted: Option<f64>,
    gps: Option<f64>,
    origin: Option<f64>,
    /// Pre-arm bit healthy with the heartbeat in STABILIZE.
    stabilize_armable: Option<f64>,
    /// SYS_STATUS in GUIDED: (time, pre-arm bit healthy).
    guided_bit: Vec<(f64, bool)>,
    /// Arming in GUIDED: (time, result, the "Arm: " text that came with it).
    arms: Vec<(f64, MavResult, Option<String>)>,
    prearm_texts: Vec<(f64, String)>,
    using_gps: Option<f64>,
}

/// Fly the boot as a user's script would: ask for the streams, ask for
/// GUIDED during boot, wait for the pre-arm bit in STABILIZE, switch to
/// GUIDED, then arm every 2 s of vehicle time until accepted.
fn watch_boot(link: &mut dyn Link) -> Seen {
    link.send(MavMessage::REQUEST_DATA_STREAM(
        apm::REQUEST_DATA_STREAM_DATA {
            req_message_rate: 4,
            target_system: 1,
            target_component: 1,
            req_stream_id: apm::MavDataStream::MAV_DATA_STREAM_ALL,
            start_stop: 1,
        },
    ));
    let set_guided = command_long(
        1,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, mode::GUIDED as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let arm = command_long(
        1,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let mut seen = Seen::default();
    let mut t = 0.0f64;
    let mut mode_now = u32::MAX;
    let mut asked_during_boot = false;
    let mut in_guided_since: Option<f64> = None;
    let mut last_arm = f64::NEG_INFINITY;
    let mut arm_text: Option<String> = None;
    let mut pending_arm: Option<f64> = None;
    while t < 60.0 {
        match link.recv() {
            MavMessage::SYSTEM_TIME(s) => t = s.time_boot_ms as f64 / 1000.0,
            MavMessage::GLOBAL_POSITION_INT(p) => {
                t = p.time_boot_ms as f64 / 1000.0;
                if p.lat != 0 && seen.gps.is_none() {
                    seen.gps = Some(t);
                }
            }
            MavMessage::HEARTBEAT(h) => {
                if asked_during_boot
                    && mode_now == mode::GUIDED
                    && h.custom_mode == mode::STABILIZE
                    && seen.guided_reverted.is_none()
                {
                    seen.guided_reverted = Some(t);
                }
                mode_now = h.custom_mode;
            }
            MavMessage::SYS_STATUS(s) => {
                let ok = s
                    .onboard_control_sensors_health
                    .contains(MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK);
                if ok && mode_now == mode::STABILIZE && seen.stabilize_armable.is_none() {
                    seen.stabilize_armable = Some(t);
                }
                if mode_now == mode::GUIDED && in_guided_since.is_some() {
                    seen.guided_bit.push((t, ok));
                }
            }
            MavMessage::STATUSTEXT(s) => {
                let text = s.text.to_str().unwrap_or("").to_owned();
                if text == "EKF3 IMU0 origin set" {
                    seen.origin.get_or_insert(t);
                } else if text == "EKF3 IMU0 is using GPS" {
                    seen.using_gps.get_or_insert(t);
                } else if text.starts_with("PreArm: ") {
                    seen.prearm_texts.push((t, text));
                } else if text.starts_with("Arm: ") {
                    arm_text = Some(text);
                }
            }
            MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                if let Some(at) = pending_arm.take() {
                    seen.arms.push((at, a.result, arm_text.take()));
                    if a.result == MavResult::MAV_RESULT_ACCEPTED {
                        break;
                    }
                }
            }
            _ => {}
        }
        if !asked_during_boot && t >= 1.0 {
            asked_during_boot = true;
            link.send(set_guided.clone());
        }
        if in_guided_since.is_none() && seen.stabilize_armable.is_some() && t >= 22.0 {
            in_guided_since = Some(t);
            link.send(set_guided.clone());
        }
        if in_guided_since.is_some()
            && mode_now == mode::GUIDED
            && pending_arm.is_none()
            && t - last_arm >= 2.0
        {
            last_arm = t;
            pending_arm = Some(t);
            arm_text = None;
            link.send(arm.clone());
        }
    }
    seen
}

fn within(what: &str, t: Option<f64>, lo: f64, hi: f64) -> f64 {
    let t = t.unwrap_or_else(|| panic!("{what}: never seen"));
    assert!(
        (lo..=hi).contains(&t),
        "{what} at {t:.2} s, not in {lo}..{hi}"
    );
    t
}

/// The measured timeline, whichever link it came over.
fn check(seen: &Seen) {
    println!(
        "reverted {:?}, gps {:?}, origin {:?}, STABILIZE armable {:?}, using GPS {:?}, arms {:?}, texts {:?}",
        seen.guided_reverted,
        seen.gps,
        seen.origin,
        seen.stabilize_armable,
        seen.using_gps,
        seen.arms.iter().map(|(t, r, _)| (*t, *r as u8)).collect::<Vec<_>>(),
        seen.prearm_texts
    );
    within(
        "GUIDED during boot reverted to STABILIZE",
        seen.guided_reverted,
        1.0,
        4.5,
    );
    within("GPS lat/lon", seen.gps, 5.5, 7.0);
    within("EKF3 IMU0 origin set", seen.origin, 15.5, 17.0);
    within(
        "pre-arm bit healthy in STABILIZE",
        seen.stabilize_armable,
        19.5,
        21.5,
    );
    let using_gps = within("EKF3 IMU0 is using GPS", seen.using_gps, 37.5, 38.6);
    let refused: Vec<_> = seen
        .arms
        .iter()
        .filter(|(_, r, _)| *r == MavResult::MAV_RESULT_FAILED)
        .collect();
    assert!(refused.len() >= 5, "refusals: {:?}", seen.arms);
    for (t, _, text) in &refused {
        assert!(
            *t < using_gps,
            "refused at {t:.2} s, after the EKF used GPS"
        );
        assert_eq!(
            text.as_deref(),
            Some("Arm: Need Position Estimate"),
            "refused at {t:.2} s"
        );
    }
    let (armed, result, _) = seen.arms.last().expect("armed at last");
    assert_eq!(*result, MavResult::MAV_RESULT_ACCEPTED, "{:?}", seen.arms);
    within(
        "GUIDED arming accepted",
        Some(*armed),
        using_gps,
        using_gps + 2.1,
    );
    // In GUIDED the pre-arm bit is unhealthy until the estimate arrives.
    assert!(seen.guided_bit.iter().any(|(_, ok)| !ok));
    // (t is the last time_boot_ms seen, up to 0.25 s behind the SYS_STATUS.)
    for (t, ok) in &seen.guided_bit {
        assert!(
            if *ok {
                *t >= using_gps - 0.3
            } else {
                *t < using_gps
            },
            "GUIDED pre-arm bit {ok} at {t:.2} s"
        );
    }
    // "PreArm: Need Position Estimate" at the autopilot's rate: every 30 s,
    // the first 30 s after boot.
    let texts: Vec<_> = seen
        .prearm_texts
        .iter()
        .filter(|(_, s)| s == "PreArm: Need Position Estimate")
        .collect();
    assert_eq!(texts.len(), 1, "{:?}", seen.prearm_texts);
    within(
        "PreArm: Need Position Estimate",
        Some(texts[0].0),
        29.5,
        30.8,
    );
}

#[test]
fn arducopter_guided_arming_waits_for_the_ekf_to_use_gps_in_virtual_time() {
    let home = GeoOrigin {
        lat: 35.1,
        lon: -111.75,
        alt_m: 2100.0,
    };
    let mut link = Pure {
        v: ArduCopter::new(1, home, 1200.0, 0.0),
        now: 0.0,
        queue: VecDeque::new(),
    };
    let seen = watch_boot(&mut link);
    check(&seen);
    assert!(link.v.armed() && link.v.mode() == mode::GUIDED);
}

#[test]
fn arducopter_guided_arming_waits_for_the_ekf_to_use_gps_through_firewatch_emulate_at_10x() {
    let port = common::free_port();
    let _emu = common::emulator("arducopter", port, 10.0);
    let mut conn = mavlink::connect::<MavMessage>(&format!("tcpout:127.0.0.1:{port}"))
        .expect("connect to the emulator");
    conn.set_protocol_version(mavlink::MavlinkVersion::V2);
    let seen = watch_boot(&mut Socket(conn));
    check(&seen);
}
