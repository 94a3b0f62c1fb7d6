//! The ArduCopter personality in virtual time, without sockets: the answers a
//! real ArduCopter gives.

use firewatch::emulator::arducopter::{mode, ArduCopter, VehicleFault};
use firewatch::emulator::reboot::COLD_BOOT_SILENT_S;
use firewatch::emulator::{command_long, Boot, Vehicle};
use firewatch::model::GeoOrigin;
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavResult};
use mavlink::MavHeader;

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};

/// A copter on the quick boot (a position estimate at 3 s): these tests fly;
/// the strict boot is tests/emulator_boot.rs's subject.
fn quick_boot_copter() -> ArduCopter {
    ArduCopter::new(
        1,
        GeoOrigin {
            lat: 35.1,
            lon: -111.75,
            alt_m: 2100.0,
        },
        1200.0,
        0.0,
    )
    .with_boot(Boot::QUICK)
}

fn command(c: &mut ArduCopter, cmd: MavCmd, p: [f32; 7], now: f64) -> MavResult {
    c.handle(&GCS, &command_long(1, cmd, p), now);
    let mut result = None;
    while let Some(m) = c.poll_transmit() {
        if let MavMessage::COMMAND_ACK(a) = m {
            assert_eq!(a.command, cmd);
            result = Some(a.result);
        }
    }
    result.expect("every command is acknowledged")
}

fn run_to(c: &mut ArduCopter, t: f64) {
    let mut now = 0.0f64;
    while now < t {
        now = (now + 0.1).min(t);
        c.step(now);
        while c.poll_transmit().is_some() {}
    }
}

#[test]
fn do_orbit_is_unsupported_and_bad_parameters_are_denied() {
    let mut c = quick_boot_copter();
    run_to(&mut c, 5.0);
    assert_eq!(
        command(
            &mut c,
            MavCmd::MAV_CMD_DO_ORBIT,
            [30.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            5.0
        ),
        MavResult::MAV_RESULT_UNSUPPORTED
    );
    command(
        &mut c,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, mode::GUIDED as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        5.0,
    );
    command(
        &mut c,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        5.0,
    );
    assert_eq!(
        command(
            &mut c,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f32::NAN],
            5.0
        ),
        MavResult::MAV_RESULT_DENIED
    );
    assert_eq!(
        command(
            &mut c,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [0.0, f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
            5.0
        ),
        MavResult::MAV_RESULT_DENIED
    );
    assert_eq!(
        command(
            &mut c,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 20.0],
            5.0
        ),
        MavResult::MAV_RESULT_ACCEPTED
    );
}

#[test]
fn guided_takeoff_climbs_to_20_m_in_about_13_s_and_takeoff_in_flight_fails() {
    let mut c = taking_off();
    let mut t = 5.0;
    while c.position().z < 19.0 && t < 60.0 {
        t += 0.1;
        c.step(t);
        while c.poll_transmit().is_some() {}
    }
    let climb = t - 5.0;
    assert!((8.0..16.0).contains(&climb), "19 m after {climb:.1} s");
    assert_eq!(
        command(
            &mut c,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 30.0],
            t
        ),
        MavResult::MAV_RESULT_FAILED
    );
}

/// A copter that was just told, at 5 s, to take off to 20 m in GUIDED.
fn taking_off() -> ArduCopter {
    let mut c = quick_boot_copter();
    run_to(&mut c, 5.0);
    command(
        &mut c,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, mode::GUIDED as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        5.0,
    );
    command(
        &mut c,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        5.0,
    );
    command(
        &mut c,
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 20.0],
        5.0,
    );
    c
}

fn airborne(t: f64) -> ArduCopter {
    let mut c = taking_off();
    let mut now = 5.0;
    while now < t {
        now += 0.1;
        c.step(now);
        while c.poll_transmit().is_some() {}
    }
    assert!(c.position().z > 15.0);
    c
}

#[test]
fn a_dead_vehicle_is_silent() {
    let mut c = airborne(20.0);
    c.inject(VehicleFault::Die);
    c.step(25.0);
    assert!(!c.alive());
    assert!(c.poll_transmit().is_none());
}

#[test]
fn a_fast_draining_battery_triggers_the_rtl_failsafe() {
    let mut c = airborne(20.0);
    c.inject(VehicleFault::BatteryDrain(100.0));
    let mut now = 20.0;
    while c.mode() != mode::RTL && now < 40.0 {
        now += 0.1;
        c.step(now);
        while c.poll_transmit().is_some() {}
    }
    assert_eq!(
        c.mode(),
        mode::RTL,
        "still in mode {} at {now:.1} s",
        c.mode()
    );
}

#[test]
fn gps_loss_in_flight_lands() {
    let mut c = airborne(20.0);
    c.inject(VehicleFault::GpsLost);
    assert_eq!(c.mode(), mode::LAND);
    let mut now = 20.0;
    while c.armed() && now < 120.0 {
        now += 0.1;
        c.step(now);
        while c.poll_transmit().is_some() {}
    }
    assert!(
        c.position().z < 0.1 && !c.armed(),
        "at {:.1} m, armed {}",
        c.position().z,
        c.armed()
    );
}

/// SET_POSITION_TARGET_GLOBAL_INT with position and velocity (type mask
/// 0x0DC0, frame GLOBAL_RELATIVE_ALT_INT) for component 1 of system 1.
#[allow(deprecated)]
fn posvel_target(lat: f64, lon: f64, alt: f32, v_north: f32, v_east: f32) -> MavMessage {
    use mavlink::dialects::ardupilotmega as apm;
    MavMessage::SET_POSITION_TARGET_GLOBAL_INT(apm::SET_POSITION_TARGET_GLOBAL_INT_DATA {
        lat_int: (lat * 1e7).round() as i32,
        lon_int: (lon * 1e7).round() as i32,
        alt,
        vx: v_north,
        vy: v_east,
        type_mask: apm::PositionTargetTypemask::from_bits_truncate(0x0DC0),
        target_system: 1,
        target_component: 1,
        coordinate_frame: apm::MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        ..Default::default()
    })
}

#[test]
fn guided_velocity_feed_forward_moves_the_target_and_stops_after_guid_timeout() {
    use firewatch::model::Vec2;
    let home = GeoOrigin {
        lat: 35.1,
        lon: -111.75,
        alt_m: 2100.0,
    };
    let mut c = airborne(20.0);
    c.handle(
        &GCS,
        &command_long(
            1,
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, mode::GUIDED as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        20.0,
    );
    let start = c.position();
    let mut now = 20.0;
    // A target moving north at 4 m/s, updated at 2 Hz for 15 s.
    let mut north = start.y;
    let mut speeds = Vec::new();
    for _ in 0..30 {
        let (lat, lon) = home.to_wgs84(Vec2::new(start.x, north));
        c.handle(&GCS, &posvel_target(lat, lon, 20.0, 4.0, 0.0), now);
        let before = c.position();
        for _ in 0..25 {
            now += 0.02;
            c.step(now);
        }
        while c.poll_transmit().is_some() {}
        speeds.push((c.position() - before).norm() / 0.5);
        north += 2.0;
    }
    let steady = &speeds[speeds.len() - 10..];
    let mean = steady.iter().sum::<f64>() / steady.len() as f64;
    assert!(
        (mean - 4.0).abs() < 0.2,
        "flies the feed-forward: {mean} m/s"
    );
    let lag = north - c.position().y;
    assert!(lag.abs() < 2.0, "keeps up with the moving target: {lag} m");
    assert!((c.position().x - start.x).abs() < 0.5);
    // No more updates: the target moves on for GUID_TIMEOUT (3 s), then the
    // copter stops there.
    let last_target = north - 2.0 + 4.0 * 0.5;
    for _ in 0..750 {
        now += 0.02;
        c.step(now);
    }
    while c.poll_transmit().is_some() {}
    let stop = c.position().y;
    assert!(
        (stop - (last_target + 4.0 * 2.5)).abs() < 2.5,
        "stopped at {stop}, last target {last_target}"
    );
}

#[test]
fn a_landed_copter_gets_a_full_battery_after_the_turnaround_and_boots_with_it() {
    let mut c = airborne(60.0);
    c.set_turnaround(Some(120.0));
    command(
        &mut c,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, mode::LAND as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        60.0,
    );
    let mut now = 60.0;
    while c.armed() && now < 200.0 {
        now += 0.1;
        c.step(now);
        while c.poll_transmit().is_some() {}
    }
    assert!(!c.armed(), "landed and disarmed by {now:.1} s");
    let disarmed = now;
    let used = c.battery_remaining();
    assert!(used < 0.99, "{used}");
    // The crew's swap is due 120 s after the disarm: the pack stays used
    // until then, then the vehicle is silent for a cold boot and comes
    // back with a full one.
    let mut last_heard = now;
    let mut silence: Option<(f64, f64)> = None;
    while now < disarmed + 150.0 {
        now += 0.1;
        c.step(now);
        let mut heard = false;
        while c.poll_transmit().is_some() {
            heard = true;
        }
        if heard {
            if now - last_heard > 1.5 && silence.is_none() {
                silence = Some((last_heard, now));
            }
            last_heard = now;
        }
        if now < disarmed + 119.0 {
            assert_eq!(c.battery_remaining(), used, "at {now:.1} s");
        }
    }
    let (from, to) = silence.expect("a cold boot's silence");
    assert!(
        (from - (disarmed + 120.0)).abs() < 0.3,
        "silent from {from:.1} s, disarmed at {disarmed:.1} s"
    );
    assert!(to - from >= COLD_BOOT_SILENT_S - 0.15, "{from:.1}..{to:.1}");
    assert_eq!(c.battery_remaining(), 1.0);
    assert!(!c.armed());
    assert_eq!(c.mode(), mode::STABILIZE, "booted again");
}

/// Horizontal metres per second over `secs` of flight from `now`.
fn speed_over(c: &mut ArduCopter, now: &mut f64, secs: f64) -> f64 {
    let a = c.position();
    let end = *now + secs;
    while *now < end {
        *now += 0.1;
        c.step(*now);
        while c.poll_transmit().is_some() {}
    }
    let b = c.position();
    ((b.x - a.x).powi(2) + (b.y - a.y).powi(2)).sqrt() / secs
}

/// DO_CHANGE_SPEED holds in the mode it was given in: GUIDED flies at
/// it, and RTL starts again at RTL_SPEED, or WPNAV_SPEED when RTL_SPEED
/// is 0 (ArduCopter's `ModeRTL::init`: `wp_and_spline_init(g.rtl_speed_cms)`);
/// the emulator once wrote it into WPNAV_SPEED, and a follower sent home
/// after a 5 m/s orbit crawled home at 5 m/s.
#[test]
fn a_speed_change_holds_in_its_mode_and_rtl_flies_at_rtl_speed_or_wpnav_speed() {
    use firewatch::model::Vec2;
    let home = GeoOrigin {
        lat: 35.1,
        lon: -111.75,
        alt_m: 2100.0,
    };
    for (rtl_speed, expected) in [(0.0, 10.0), (700.0, 7.0)] {
        let mut c = airborne(20.0);
        c.params.set("RTL_SPEED", rtl_speed).unwrap();
        let mut now = 20.0;
        assert_eq!(
            command(
                &mut c,
                MavCmd::MAV_CMD_DO_CHANGE_SPEED,
                [1.0, 5.0, -1.0, 0.0, 0.0, 0.0, 0.0],
                now
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let (lat, lon) = home.to_wgs84(Vec2::new(0.0, 1_500.0));
        c.handle(&GCS, &posvel_target(lat, lon, 20.0, 0.0, 0.0), now);
        // Up to speed, then 40 s at the speed given (some 300 m out).
        speed_over(&mut c, &mut now, 20.0);
        let guided = speed_over(&mut c, &mut now, 40.0);
        assert!((guided - 5.0).abs() < 0.3, "GUIDED at {guided:.2} m/s");
        assert_eq!(
            command(&mut c, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7], now),
            MavResult::MAV_RESULT_ACCEPTED
        );
        speed_over(&mut c, &mut now, 6.0);
        let rtl = speed_over(&mut c, &mut now, 10.0);
        assert!(
            (rtl - expected).abs() < 0.5,
            "RTL_SPEED {rtl_speed}: RTL at {rtl:.2} m/s, {expected} expected"
        );
    }
}
