//! The autopilot-reboot fault (`T:I:reboot`, src/emulator/reboot.rs). On
//! the ground a reboot is a cold boot: the autopilot is silent for
//! `COLD_BOOT_SILENT_S`, then boots again disarmed through the strict boot's
//! readiness sequence; the drone's companion finds it again and flies its
//! sector. An armed ArduPilot's reset is a watchdog reset: silent for
//! `WATCHDOG_SILENT_S`, back armed in its mode; the drone flies on and keeps
//! its place. Each in the simulation of the Fig. 3 mission, no invariant
//! broken.

use std::path::Path;

use firewatch::autopilot::LOST_AFTER_S;
use firewatch::emulator::arducopter::{mode, ArduCopter};
use firewatch::emulator::px4::Px4;
use firewatch::emulator::reboot::{COLD_BOOT_SILENT_S, WATCHDOG_SILENT_S};
use firewatch::emulator::{command_long, Boot, Vehicle, VehicleFault};
use firewatch::model::{GeoOrigin, Mission};
use firewatch::sim::{default_limit_s, simulate, SimFault};
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavModeFlag, MavState};
use mavlink::MavHeader;
use serde_json::Value;

fn fig3(specs: &[&str]) -> Value {
    let m = Mission::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/paper_fig3.toml"),
    )
    .unwrap();
    let faults: Vec<SimFault> = specs.iter().map(|s| SimFault::parse(s).unwrap()).collect();
    let o = simulate(&m, 0, &faults, default_limit_s(&m)).unwrap();
    println!(
        "{specs:?}: {} at {:.0} s, full coverage at {:?} s, violations {:?}",
        o.record.outcome, o.record.end_s, o.record.full_coverage_s, o.record.violations
    );
    assert!(o.record.violations.is_empty(), "{:?}", o.record.violations);
    serde_json::to_value(&o.report).unwrap()
}

/// (coalition, sector) -> follower of every place flown at the end.
fn holders(r: &Value) -> Vec<(u64, u64, u64)> {
    let mut v: Vec<_> = r["flown"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["coalition"].as_u64().unwrap(),
                a["sector"].as_u64().unwrap(),
                a["drone"].as_u64().unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// Every HEARTBEAT a vehicle sends from `from` to `to` (simulated seconds),
/// with its time.
fn heartbeats(c: &mut dyn Vehicle, from: f64, to: f64) -> Vec<(f64, MavState, bool)> {
    let mut out = Vec::new();
    let mut t = from;
    while t < to {
        t += 0.02;
        c.advance(t);
        while let Some((_, m)) = c.next_frame() {
            if let MavMessage::HEARTBEAT(h) = m {
                let armed = h
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                out.push((t, h.system_status, armed));
            }
        }
    }
    out
}

#[test]
fn a_copter_rebooted_on_the_ground_is_silent_then_boots_again() {
    let mut c = ArduCopter::new(1, HOME, 900.0, 0.0).with_boot(Boot::ARDUPILOT);
    let before = heartbeats(&mut c, 0.0, 30.0);
    assert!(before.last().unwrap().1 == MavState::MAV_STATE_STANDBY);
    c.inject_fault(VehicleFault::Reboot);
    let after = heartbeats(&mut c, 30.0, 60.0);
    let first = after[0];
    // Silent for the cold boot, then BOOT again, disarmed, in STABILIZE.
    assert!(
        (first.0 - (30.0 + COLD_BOOT_SILENT_S)).abs() < 0.05,
        "first heartbeat at {} s",
        first.0
    );
    assert_eq!(first.1, MavState::MAV_STATE_BOOT);
    assert!(!first.2);
    assert_eq!(c.mode(), mode::STABILIZE);
    // The strict boot's readiness sequence again: STANDBY after init.
    let standby = after
        .iter()
        .find(|h| h.1 == MavState::MAV_STATE_STANDBY)
        .unwrap();
    assert!(
        standby.0 >= 30.0 + COLD_BOOT_SILENT_S + Boot::ARDUPILOT.init_s - 0.05,
        "{standby:?}"
    );
}

const HOME: GeoOrigin = GeoOrigin {
    lat: 35.0,
    lon: -111.0,
    alt_m: 2000.0,
};

#[test]
fn px4_reboots_on_the_ground_and_falls_when_reset_in_the_air() {
    let mut v = Px4::new(1, HOME, 900.0, 0.0).with_boot(Boot::PX4);
    heartbeats(&mut v, 0.0, 20.0);
    v.inject_fault(VehicleFault::Reboot);
    let after = heartbeats(&mut v, 20.0, 30.0);
    assert!(
        (after[0].0 - (20.0 + COLD_BOOT_SILENT_S)).abs() < 0.05,
        "{after:?}"
    );
    assert_eq!(after[0].1, MavState::MAV_STATE_BOOT);
    // Armed and climbing, a reset takes it down.
    let gcs = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    let mut t = 40.0;
    heartbeats(&mut v, 30.0, t);
    for (cmd, p1) in [
        (MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0),
        (MavCmd::MAV_CMD_NAV_TAKEOFF, 0.0),
    ] {
        let mut p = [0.0; 7];
        p[0] = p1;
        p[6] = f32::NAN;
        v.on_frame(0, &gcs, &command_long(1, cmd, p), t);
        t += 0.5;
        heartbeats(&mut v, t - 0.5, t);
    }
    heartbeats(&mut v, t, t + 5.0);
    assert!(v.armed() && v.position().z > 1.0, "{:?}", v.position());
    v.inject_fault(VehicleFault::Reboot);
    assert!(!v.alive(), "a PX4 reset in the air falls");
}

#[test]
fn a_follower_rebooted_on_the_ground_before_takeoff_still_flies_its_sector() {
    // Instance 9 (follower 6) holds coalition 0's sector 0 in the optimum;
    // its autopilot reboots 10 s and 30 s after start, during the strict
    // boot (a position estimate at 38 s): a cold boot. At 45 s it is armed
    // and climbing: a watchdog reset, back armed in GUIDED without its
    // takeoff, which its companion plans again from the air.
    let clean = holders(&fig3(&[]));
    assert!(clean.contains(&(0, 0, 6)), "{clean:?}");
    for t in [10, 30, 45] {
        let r = fig3(&[&format!("{t}:9:reboot")]);
        assert_eq!(r["goal_met"], true);
        assert_eq!(holders(&r), clean, "rebooted at {t} s");
        assert_eq!(r["leader_to_leader"], 0);
    }
}

#[test]
fn a_follower_rebooted_in_flight_resumes_armed_and_keeps_its_place() {
    // A watchdog reset at 400 s, after full coverage: silent for
    // WATCHDOG_SILENT_S, shorter than the companion's LOST_AFTER_S, then
    // armed in GUIDED again, its setpoints followed again: nobody replaces
    // it.
    // The silence the companion sees is the reset's and up to one
    // heartbeat period (1 s) before it, and the link's latency.
    const { assert!(WATCHDOG_SILENT_S + 1.0 + 0.1 < LOST_AFTER_S && COLD_BOOT_SILENT_S < LOST_AFTER_S) };
    let clean = holders(&fig3(&[]));
    let r = fig3(&["400:9:reboot"]);
    assert_eq!(r["goal_met"], true);
    assert_eq!(holders(&r), clean);
    let drone = r["drones"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["system_id"] == 10)
        .unwrap()
        .clone();
    assert_eq!(drone["phase"], "Orbiting", "{drone}");
}

#[test]
fn a_leader_rebooted_in_flight_keeps_its_coalition() {
    // Instance 0 leads coalition 0; its ArduPlane resets at 400 s and comes
    // back armed, loitering: no succession, coverage full at the end.
    let r = fig3(&["400:0:reboot"]);
    assert_eq!(r["goal_met"], true);
    assert_eq!(
        r["successions"].as_array().unwrap().len(),
        0,
        "{}",
        r["successions"]
    );
    assert_eq!(holders(&r).len(), 9);
    assert_eq!(r["leader_to_leader"], 0);
}
