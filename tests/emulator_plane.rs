//! The ArduPlane personality in virtual time, without sockets: the answers a
//! real ArduPlane gives, and a fixed wing that never hovers.

#![allow(deprecated)]

use firewatch::autopilot::flown_loiter_radius;
use firewatch::emulator::arduplane::{mode, ArduPlane, VehicleFault};
use firewatch::emulator::fixedwing::GRAVITY;
use firewatch::emulator::{command_long, Boot};
use firewatch::model::{GeoOrigin, Vec2};
use mavlink::dialects::ardupilotmega::{self as apm, MavCmd, MavFrame, MavMessage, MavResult};
use mavlink::MavHeader;

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};
const HOME: GeoOrigin = GeoOrigin {
    lat: 35.1,
    lon: -111.75,
    alt_m: 2100.0,
};

/// A plane on the strict boot (INITIALISING until 3 s, a position
/// estimate at 38 s).
fn plane() -> ArduPlane {
    ArduPlane::new(1, HOME, 1200.0, 0.0)
}

/// A plane on the quick boot (a position estimate at 3 s), for the tests
/// that fly: the boot is not what they test.
fn quick_boot_plane() -> ArduPlane {
    plane().with_boot(Boot::QUICK)
}

fn drain(p: &mut ArduPlane) -> Vec<MavMessage> {
    std::iter::from_fn(|| p.poll_transmit()).collect()
}

fn ack_of(out: &[MavMessage], cmd: MavCmd) -> MavResult {
    out.iter()
        .find_map(|m| match m {
            MavMessage::COMMAND_ACK(a) if a.command == cmd => Some(a.result),
            _ => None,
        })
        .expect("every command is acknowledged")
}

fn command(p: &mut ArduPlane, cmd: MavCmd, params: [f32; 7], now: f64) -> MavResult {
    p.handle(&GCS, &command_long(1, cmd, params), now);
    ack_of(&drain(p), cmd)
}

fn command_int(
    p: &mut ArduPlane,
    cmd: MavCmd,
    frame: MavFrame,
    params: [f32; 4],
    (x, y, z): (i32, i32, f32),
    now: f64,
) -> MavResult {
    let msg = MavMessage::COMMAND_INT(apm::COMMAND_INT_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        x,
        y,
        z,
        command: cmd,
        target_system: 1,
        target_component: 1,
        frame,
        current: 0,
        autocontinue: 0,
    });
    p.handle(&GCS, &msg, now);
    ack_of(&drain(p), cmd)
}

/// Step physics tick by tick from `from` to `to`, calling `f` after each.
fn fly(p: &mut ArduPlane, from: f64, to: f64, mut f: impl FnMut(&ArduPlane, f64)) {
    let n = ((to - from) / 0.02).round() as usize;
    for i in 1..=n {
        let t = from + i as f64 * 0.02 + 1e-7;
        p.step(t);
        drain(p);
        f(p, t);
    }
}

fn set_mode(p: &mut ArduPlane, m: u32, now: f64) -> MavResult {
    command(
        p,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, m as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        now,
    )
}

fn arm(p: &mut ArduPlane, now: f64) -> MavResult {
    command(
        p,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        now,
    )
}

/// A plane that took off in TAKEOFF mode at 5 s and flew until `t`.
fn airborne(t: f64) -> ArduPlane {
    let mut p = quick_boot_plane();
    fly(&mut p, 0.0, 5.0, |_, _| {});
    assert_eq!(
        set_mode(&mut p, mode::TAKEOFF, 5.0),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(arm(&mut p, 5.0), MavResult::MAV_RESULT_ACCEPTED);
    fly(&mut p, 5.0, t, |_, _| {});
    assert!(p.flying() && p.position().z > 40.0, "at {:?}", p.position());
    p
}

/// `(lat, lon)` * 1e7 of a point `east`, `north` metres from home.
fn latlon(east: f64, north: f64) -> (i32, i32) {
    let (lat, lon) = HOME.to_wgs84(Vec2::new(east, north));
    ((lat * 1e7).round() as i32, (lon * 1e7).round() as i32)
}

/// Mean distance from `centre` and the angle turned around it (positive
/// clockwise) over the positions of the track.
fn circling(track: &[(f64, f64)], centre: Vec2) -> (f64, f64) {
    let r = track
        .iter()
        .map(|(x, y)| (Vec2::new(*x, *y) - centre).norm())
        .sum::<f64>()
        / track.len() as f64;
    let turn = track
        .windows(2)
        .map(|w| {
            let a0 = (w[0].0 - centre.x).atan2(w[0].1 - centre.y);
            let a1 = (w[1].0 - centre.x).atan2(w[1].1 - centre.y);
            let d = a1 - a0;
            (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        })
        .sum();
    (r, turn)
}

#[test]
fn heartbeat_is_a_fixed_wing_initialising_then_manual() {
    let mut p = plane();
    p.step(0.5);
    let hb = drain(&mut p)
        .into_iter()
        .find_map(|m| match m {
            MavMessage::HEARTBEAT(h) => Some(h),
            _ => None,
        })
        .unwrap();
    assert_eq!(hb.mavtype, apm::MavType::MAV_TYPE_FIXED_WING);
    assert_eq!(hb.autopilot, apm::MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
    assert_eq!(hb.custom_mode, mode::INITIALISING);
    assert_eq!(hb.system_status, apm::MavState::MAV_STATE_CALIBRATING);
    assert_eq!(hb.base_mode.bits(), 1 | 16);
    let mut last = None;
    fly(&mut p, 0.5, 5.0, |_, _| {});
    p.step(6.0);
    for m in drain(&mut p) {
        if let MavMessage::HEARTBEAT(h) = m {
            last = Some(h);
        }
    }
    let hb = last.unwrap();
    assert_eq!(hb.custom_mode, mode::MANUAL);
    assert_eq!(hb.base_mode.bits(), 1 | 16 | 64);
    assert_eq!(hb.system_status, apm::MavState::MAV_STATE_STANDBY);
    assert_eq!(
        set_mode(&mut p, mode::GUIDED, 6.0),
        MavResult::MAV_RESULT_ACCEPTED
    );
    p.step(7.1);
    let hb = drain(&mut p).into_iter().rev().find_map(|m| match m {
        MavMessage::HEARTBEAT(h) => Some(h),
        _ => None,
    });
    assert_eq!(hb.unwrap().base_mode.bits(), 1 | 8 | 16 | 64);
}

#[test]
fn streams_about_1_hz_unasked() {
    let mut p = plane();
    let mut positions = 0;
    for i in 1..=200 {
        p.step(i as f64 * 0.1);
        positions += drain(&mut p)
            .iter()
            .filter(|m| matches!(m, MavMessage::GLOBAL_POSITION_INT(_)))
            .count();
    }
    assert!((19..=21).contains(&positions), "{positions} in 20 s");
}

#[test]
fn arming_waits_for_the_position_estimate() {
    let mut p = plane();
    p.step(0.5);
    drain(&mut p);
    p.handle(
        &GCS,
        &command_long(
            1,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        0.5,
    );
    let out = drain(&mut p);
    assert_eq!(
        ack_of(&out, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM),
        MavResult::MAV_RESULT_FAILED
    );
    assert!(out.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
        if t.text.to_str().unwrap_or("").starts_with("Arm: AHRS: "))));
    assert!(!p.armed());
    // A plane needs a position in every mode: MANUAL at 20 s still fails.
    fly(&mut p, 0.5, 20.0, |_, _| {});
    assert_eq!(arm(&mut p, 20.0), MavResult::MAV_RESULT_FAILED);
    fly(&mut p, 20.0, 38.1, |_, _| {});
    assert_eq!(arm(&mut p, 38.1), MavResult::MAV_RESULT_ACCEPTED);
    assert!(p.armed());
    // Armed in MANUAL with no RC input: the throttle is closed, it stays.
    fly(&mut p, 38.1, 48.0, |_, _| {});
    assert!(!p.flying() && p.position().norm() < 0.01);
}

#[test]
fn takeoff_climbs_to_tkoff_alt_and_loiters_ahead() {
    let mut p = quick_boot_plane();
    fly(&mut p, 0.0, 5.0, |_, _| {});
    set_mode(&mut p, mode::TAKEOFF, 5.0);
    arm(&mut p, 5.0);
    let mut reached = None;
    let mut track = Vec::new();
    fly(&mut p, 5.0, 150.0, |p, t| {
        if p.position().z >= 48.0 {
            reached.get_or_insert(t);
        }
        if t > 90.0 {
            track.push((p.position().x, p.position().y));
        }
    });
    let reached = reached.expect("reached TKOFF_ALT") - 5.0;
    assert!((5.0..30.0).contains(&reached), "48 m after {reached:.1} s");
    assert_eq!(p.mode(), mode::TAKEOFF);
    assert!(
        (p.position().z - 50.0).abs() < 2.0,
        "at {:.1} m",
        p.position().z
    );
    // Loitering clockwise at WP_LOITER_RAD about the point TKOFF_DIST north,
    // flown as ArduPlane flies it (EAS2TAS² and the L1 overshoot).
    let (r, turn) = circling(&track, Vec2::new(0.0, 200.0));
    let flown = flown_loiter_radius(80.0, HOME.alt_m + 50.0);
    assert!((r - flown).abs() < 5.0, "radius {r:.1} (flown {flown:.1})");
    assert!(turn > 0.0);
    // A plane cannot be disarmed by a ground station in flight.
    assert_eq!(
        command(
            &mut p,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [0.0; 7],
            150.0
        ),
        MavResult::MAV_RESULT_FAILED
    );
}

#[test]
fn guided_reposition_loiters_at_the_asked_radius_in_the_asked_direction() {
    for (p4, clockwise) in [(0.0f32, true), (f32::NAN, true), (1.0, false)] {
        let mut p = airborne(40.0);
        let (lat, lon) = latlon(600.0, 300.0);
        let r = command_int(
            &mut p,
            MavCmd::MAV_CMD_DO_REPOSITION,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            [-1.0, 1.0, 150.0, p4],
            (lat, lon, 80.0),
            40.0,
        );
        assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(p.mode(), mode::GUIDED);
        let mut track = Vec::new();
        fly(&mut p, 40.0, 160.0, |p, t| {
            if t > 100.0 {
                track.push((p.position().x, p.position().y));
            }
        });
        let (radius, turn) = circling(&track, Vec2::new(600.0, 300.0));
        let flown = flown_loiter_radius(150.0, HOME.alt_m + 80.0);
        assert!(
            (radius - flown).abs() < 5.0,
            "p4 {p4}: radius {radius:.1} (flown {flown:.1})"
        );
        assert_eq!(turn > 0.0, clockwise, "p4 {p4}: turned {turn:.2} rad");
        assert!((p.position().z - 80.0).abs() < 2.0);
    }
}

#[test]
fn no_turn_is_tighter_than_the_roll_limit_and_no_flight_slower_than_stall() {
    let mut p = airborne(40.0);
    let (lat, lon) = latlon(-300.0, 500.0);
    // Asks for a 10 m circle, tighter than the plane can turn.
    let r = command_int(
        &mut p,
        MavCmd::MAV_CMD_DO_REPOSITION,
        MavFrame::MAV_FRAME_GLOBAL_INT,
        [-1.0, 1.0, 10.0, 0.0],
        (lat, lon, 2100.0 + 120.0),
        40.0,
    );
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    let roll_limit =
        (p.params
            .get(firewatch::emulator::arduplane::parameters::ROLL_LIMIT_DEG) as f64)
            .to_radians();
    let v_min = p
        .params
        .get(firewatch::emulator::arduplane::parameters::AIRSPEED_MIN) as f64;
    let mut prev = p.velocity();
    let mut tightest = f64::MAX;
    let mut check = |p: &ArduPlane, _t: f64| {
        let v = p.velocity();
        let (a, b) = (Vec2::new(prev.x, prev.y), Vec2::new(v.x, v.y));
        let turn = (a.x * b.y - a.y * b.x).atan2(a.dot(&b)).abs();
        if turn > 1e-9 {
            let radius = b.norm() * 0.02 / turn;
            let limit = b.norm().powi(2) / (GRAVITY * roll_limit.tan());
            tightest = tightest.min(radius / limit);
        }
        if p.flying() {
            assert!(p.airspeed() >= v_min, "{:.2} m/s", p.airspeed());
        }
        prev = v;
    };
    fly(&mut p, 40.0, 140.0, &mut check);
    set_mode(&mut p, mode::CIRCLE, 140.0);
    fly(&mut p, 140.0, 200.0, &mut check);
    set_mode(&mut p, mode::RTL, 200.0);
    fly(&mut p, 200.0, 260.0, &mut check);
    assert!(
        tightest >= 0.999,
        "turned at {tightest:.3} of the limit radius"
    );
    assert!(tightest < 1.1, "never near the limit: {tightest:.2}");
}

#[test]
fn rtl_returns_and_loiters_over_home_at_rtl_altitude() {
    let mut p = airborne(40.0);
    let (lat, lon) = latlon(900.0, 900.0);
    command_int(
        &mut p,
        MavCmd::MAV_CMD_DO_REPOSITION,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        [-1.0, 1.0, 0.0, 0.0],
        (lat, lon, 150.0),
        40.0,
    );
    fly(&mut p, 40.0, 120.0, |_, _| {});
    assert!(p.position().xy().norm() > 900.0);
    assert_eq!(
        command(
            &mut p,
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
            [0.0; 7],
            120.0
        ),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(p.mode(), mode::RTL);
    let mut track = Vec::new();
    fly(&mut p, 120.0, 300.0, |p, t| {
        if t > 240.0 {
            track.push((p.position().x, p.position().y));
        }
    });
    let (radius, turn) = circling(&track, Vec2::zeros());
    let flown = flown_loiter_radius(80.0, HOME.alt_m + 100.0);
    assert!(
        (radius - flown).abs() < 5.0,
        "radius {radius:.1} (flown {flown:.1})"
    );
    assert!(turn > 0.0);
    assert!(
        (p.position().z - 100.0).abs() < 2.0,
        "{:.1} m",
        p.position().z
    );
}

#[test]
fn set_position_target_changes_the_guided_altitude_only() {
    let mut p = airborne(40.0);
    set_mode(&mut p, mode::GUIDED, 40.0);
    let centre = p.position().xy();
    let (lat, lon) = latlon(2000.0, 2000.0);
    let t = apm::SET_POSITION_TARGET_GLOBAL_INT_DATA {
        lat_int: lat,
        lon_int: lon,
        alt: 90.0,
        type_mask: apm::PositionTargetTypemask::from_bits_truncate(0x0DF8),
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        ..Default::default()
    };
    p.handle(&GCS, &MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t), 40.0);
    fly(&mut p, 40.0, 100.0, |_, _| {});
    assert!(
        (p.position().z - 90.0).abs() < 2.0,
        "{:.1} m",
        p.position().z
    );
    assert!((p.position().xy() - centre).norm() < 200.0);
}

#[test]
fn do_orbit_is_unsupported_and_bad_parameters_are_denied() {
    let mut p = airborne(40.0);
    assert_eq!(
        command(
            &mut p,
            MavCmd::MAV_CMD_DO_ORBIT,
            [50.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            40.0
        ),
        MavResult::MAV_RESULT_UNSUPPORTED
    );
    let (lat, lon) = latlon(100.0, 100.0);
    assert_eq!(
        command_int(
            &mut p,
            MavCmd::MAV_CMD_DO_ORBIT,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            [50.0, 10.0, 0.0, 0.0],
            (lat, lon, 60.0),
            40.0
        ),
        MavResult::MAV_RESULT_UNSUPPORTED
    );
    assert_eq!(
        command(
            &mut p,
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
            40.0
        ),
        MavResult::MAV_RESULT_DENIED
    );
    assert_eq!(set_mode(&mut p, 7, 40.0), MavResult::MAV_RESULT_FAILED);
    for (frame, loc) in [
        (MavFrame::MAV_FRAME_GLOBAL_INT, (lat, lon, f32::NAN)),
        (MavFrame::MAV_FRAME_GLOBAL_INT, (0, 0, 2200.0)),
        (MavFrame::MAV_FRAME_GLOBAL_INT, (950_000_000, lon, 2200.0)),
        (MavFrame::MAV_FRAME_LOCAL_NED, (lat, lon, 60.0)),
    ] {
        assert_eq!(
            command_int(
                &mut p,
                MavCmd::MAV_CMD_DO_REPOSITION,
                frame,
                [-1.0, 1.0, 0.0, 0.0],
                loc,
                40.0
            ),
            MavResult::MAV_RESULT_DENIED,
            "{frame:?} {loc:?}"
        );
    }
    assert_eq!(p.mode(), mode::TAKEOFF);
    // Without the mode-change bit, DO_REPOSITION outside GUIDED fails.
    assert_eq!(
        command_int(
            &mut p,
            MavCmd::MAV_CMD_DO_REPOSITION,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            [-1.0, 0.0, 0.0, 0.0],
            (lat, lon, 60.0),
            40.0
        ),
        MavResult::MAV_RESULT_FAILED
    );
    assert_eq!(
        command(
            &mut p,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [0.0, f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
            40.0
        ),
        MavResult::MAV_RESULT_DENIED
    );
    // DO_CHANGE_SPEED outside GUIDED and AUTO fails; inside, it is flown.
    assert_eq!(
        command(
            &mut p,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [0.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            40.0
        ),
        MavResult::MAV_RESULT_FAILED
    );
    set_mode(&mut p, mode::GUIDED, 40.0);
    assert_eq!(
        command(
            &mut p,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [0.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            40.0
        ),
        MavResult::MAV_RESULT_ACCEPTED
    );
    fly(&mut p, 40.0, 60.0, |_, _| {});
    assert!((p.airspeed() - 15.0).abs() < 0.1);
    // NAV_TAKEOFF is a QuadPlane command; NAV_LAND a mission item.
    assert_eq!(
        command(
            &mut p,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 50.0],
            60.0
        ),
        MavResult::MAV_RESULT_FAILED
    );
    assert_eq!(
        command(&mut p, MavCmd::MAV_CMD_NAV_LAND, [0.0; 7], 60.0),
        MavResult::MAV_RESULT_UNSUPPORTED
    );
}

#[test]
fn auto_without_a_mission_returns_home() {
    let mut p = airborne(40.0);
    assert_eq!(
        set_mode(&mut p, mode::AUTO, 40.0),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(p.mode(), mode::RTL);
}

#[test]
fn a_fast_draining_battery_triggers_the_rtl_failsafe_when_asked() {
    let mut p = airborne(40.0);
    p.set_param("BATT_FS_LOW_ACT", 1.0, 40.0).unwrap();
    p.inject(VehicleFault::BatteryDrain(100.0));
    let mut now = 40.0;
    while p.mode() != mode::RTL && now < 60.0 {
        fly(&mut p, now, now + 0.2, |_, _| {});
        now += 0.2;
    }
    assert_eq!(
        p.mode(),
        mode::RTL,
        "still in mode {} at {now:.1} s",
        p.mode()
    );
}

#[test]
fn gps_loss_keeps_flying_the_mode_and_a_dead_vehicle_is_silent() {
    let mut p = airborne(40.0);
    p.inject(VehicleFault::GpsLost);
    fly(&mut p, 40.0, 50.0, |_, _| {});
    assert_eq!(p.mode(), mode::TAKEOFF);
    assert!(p.flying());
    p.step(51.0);
    let positions: Vec<_> = drain(&mut p)
        .into_iter()
        .filter_map(|m| match m {
            MavMessage::GLOBAL_POSITION_INT(g) => Some(g),
            _ => None,
        })
        .collect();
    assert!(positions.iter().all(|g| g.lat == 0 && g.lon == 0));
    p.inject(VehicleFault::Die);
    p.step(55.0);
    assert!(!p.alive());
    assert!(p.poll_transmit().is_none());
}

/// The circle a plane flies asked for an 80 m clockwise loiter 120 m above
/// a home at `home_alt_m` AMSL, fitted over the last 25 s of a 70 s loiter
/// (as measured on SITL).
fn loiter_80_m_at_120_m(home_alt_m: f64) -> f64 {
    let home = GeoOrigin {
        alt_m: home_alt_m,
        ..HOME
    };
    let mut p = ArduPlane::new(1, home, 1200.0, 0.0).with_boot(Boot::QUICK);
    fly(&mut p, 0.0, 5.0, |_, _| {});
    set_mode(&mut p, mode::TAKEOFF, 5.0);
    assert_eq!(arm(&mut p, 5.0), MavResult::MAV_RESULT_ACCEPTED);
    fly(&mut p, 5.0, 60.0, |_, _| {});
    // (Same latitude and longitude as HOME.)
    let (lat, lon) = latlon(300.0, 300.0);
    let r = command_int(
        &mut p,
        MavCmd::MAV_CMD_DO_REPOSITION,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        [-1.0, 1.0, 80.0, 0.0],
        (lat, lon, 120.0),
        60.0,
    );
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    // Reach the circle, then loiter 70 s.
    fly(&mut p, 60.0, 120.0, |_, _| {});
    let mut track = Vec::new();
    fly(&mut p, 120.0, 190.0, |p, t| {
        if t > 165.0 {
            track.push((p.position().x, p.position().y));
        }
    });
    let (radius, turn) = circling(&track, Vec2::new(300.0, 300.0));
    assert!(turn > 0.0, "clockwise");
    assert!((p.position().z - 120.0).abs() < 3.0);
    radius
}

#[test]
fn an_80_m_loiter_is_flown_as_arduplane_sitl_flies_it_at_sea_level_and_at_2100_m() {
    // ArduPlane SITL 4.7.0-dev: 92.4 m with home at sea level, 110.2 m with
    // home at 2,100 m (EAS2TAS² and the L1 controller's overshoot).
    for (home_alt, sitl) in [(0.0, 92.4), (2100.0, 110.2)] {
        let r = loiter_80_m_at_120_m(home_alt);
        println!("home {home_alt} m: fitted radius {r:.1} m (SITL {sitl} m)");
        assert!(
            (r / sitl - 1.0).abs() < 0.05,
            "home {home_alt} m: {r:.1} m, SITL {sitl} m"
        );
    }
}
