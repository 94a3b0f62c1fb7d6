//! ArduPlane plans (the leaders). A plane cannot stop, so every goal is a
//! circle; altitudes go out above mean sea level.
//!
//! - Takeoff: PARAM_SET TKOFF_ALT to the altitude and RTL_ALTITUDE to -1
//!   (each confirmed by PARAM_VALUE), arm once armable, then TAKEOFF mode (13): the plane climbs out to
//!   TKOFF_ALT and circles there. Already flying: GUIDED and DO_REPOSITION
//!   here at the new altitude. ArduPlane arms in the mode it boots in:
//!   its pre-arm checks do not depend on the mode (`Mode::_pre_arm_checks`
//!   in ArduPlane's mode.cpp refuses only non-Q modes of a QuadPlane with
//!   ONLY_ARM_IN_QMODE_OR_AUTO), and on SITL this order took off as
//!   measured (PROTOCOL.md). Refusals of the arm and of TAKEOFF mode are
//!   "not yet" until the takeoff deadline (`patience`).
//! - Loiter (and Orbit, whose speed a plane ignores; and GoTo, with the
//!   default radius): GUIDED (15), then DO_REPOSITION as COMMAND_INT, frame
//!   GLOBAL_INT, p2 = 1 (change mode), p3 = radius (m), p4 = 0 clockwise or
//!   1 counter-clockwise, z AMSL. ArduPlane's
//!   `handle_command_int_do_reposition` takes p4 zero or NaN as clockwise,
//!   anything else as counter-clockwise, and sets the loiter radius only
//!   when p3 > 0. The plane flies at its cruise airspeed.
//! - Rtl: RTL mode (11); the plane circles home, so the plan ends when the
//!   heartbeat shows RTL. With RTL_ALTITUDE -1 ("maintains current altitude
//!   if set to -1", ArduPlane's Parameters.cpp) it flies home and circles
//!   there in its own altitude band; at the default 100 m it would descend
//!   through the leader bands below it and into the followers' top band on
//!   the way (a fault campaign found a deposed leader 5.9 m from a loitering
//!   one, Fig. 3 seed 838). Every RTL, the autopilot's own failsafes' too.
//!   Return (a follower's return band) is flown as Rtl.
//! - Land: DO_LAND_START, which needs a landing sequence in the mission
//!   (FAILED without one).

use mavlink::dialects::ardupilotmega::MavCmd;

use super::commands::Command;
use super::family::FlightMode;
use super::intent::Intent;
use super::plan::{Goal, Step};
use super::px4::global_int;
use super::telemetry::VehicleState;

/// RTL_ALTITUDE that makes ArduPlane return at the altitude it flies.
const RTL_AT_CURRENT_ALTITUDE: f32 = -1.0;

/// Horizontal tolerance of a plane's go-to: it circles the point at
/// WP_LOITER_RAD (60-80 m by default), m.
const ARRIVAL_TOL_M: f64 = 150.0;

/// How far outside its loiter circle ArduPlane's L1 controller flies, m:
/// fitted to ArduPlane SITL 4.7.0-dev (80 m asked 120 m above home, default
/// parameters: 92.4 m flown with home at sea level, 110.2 m at 2,100 m).
const L1_LOITER_OVERSHOOT_M: f64 = 11.0;

/// The radius ArduPlane flies for a loiter commanded at `commanded_m`, at
/// `alt_amsl_m` metres above mean sea level, with its default parameters:
/// `AP_L1_Control::loiter_radius` scales the radius by EAS2TAS² (standard
/// atmosphere) while NAVL1_LIM_BANK is 0, and the L1 controller flies
/// [`L1_LOITER_OVERSHOOT_M`] outside that circle.
pub fn flown_loiter_radius(commanded_m: f64, alt_amsl_m: f64) -> f64 {
    commanded_m * crate::model::atmosphere::eas2tas(alt_amsl_m).powi(2) + L1_LOITER_OVERSHOOT_M
}

/// Radius tolerance of a plane's loiter, m.
fn circle_tolerance(radius_m: f64) -> f64 {
    (0.2 * radius_m).max(10.0)
}

/// The steps of `intent` for an ArduPlane in `state`.
pub(super) fn plan(
    intent: Intent,
    state: &VehicleState,
    now: f64,
) -> Result<Vec<Step>, &'static str> {
    let flying = state.armed && state.in_air();
    let amsl = |alt_m: f64| {
        state
            .home_alt_amsl()
            .map(|h| h + alt_m)
            .ok_or("home altitude unknown")
    };
    let loiter = |lat, lon, alt_m, radius_m: f64, clockwise: bool| -> Result<Step, &'static str> {
        let ccw = if clockwise { 0.0 } else { 1.0 };
        Ok(Step::command(global_int(
            MavCmd::MAV_CMD_DO_REPOSITION,
            [-1.0, 1.0, radius_m as f32, ccw],
            lat,
            lon,
            amsl(alt_m)?,
        )))
    };
    Ok(match intent {
        Intent::Takeoff { alt_m } if flying => {
            let p = state.fresh_position(now).ok_or("no position")?;
            vec![
                Step::Mode(FlightMode::Guided),
                loiter(p.lat, p.lon, alt_m, 0.0, true)?,
                Step::Watch(Goal::Altitude { alt_m }),
            ]
        }
        Intent::Takeoff { alt_m } => vec![
            Step::Param {
                name: "TKOFF_ALT",
                value: alt_m as f32,
            },
            Step::Param {
                name: "RTL_ALTITUDE",
                value: RTL_AT_CURRENT_ALTITUDE,
            },
            Step::Arm,
            Step::Mode(FlightMode::Takeoff),
            Step::Watch(Goal::Altitude { alt_m }),
        ],
        // A plane returns in its own band (RTL_ALTITUDE -1, above).
        Intent::Rtl | Intent::Return { .. } => vec![Step::Mode(FlightMode::Rtl)],
        Intent::Land if flying => vec![
            Step::mode_command(Command::long(MavCmd::MAV_CMD_DO_LAND_START, [0.0; 7])),
            Step::Watch(Goal::Landed),
        ],
        Intent::Land => return Err("already on the ground"),
        _ if !flying => return Err("not flying: take off first"),
        Intent::GoTo {
            lat, lon, alt_m, ..
        } => vec![
            Step::Mode(FlightMode::Guided),
            loiter(lat, lon, alt_m, 0.0, true)?,
            Step::Watch(Goal::Point {
                lat,
                lon,
                alt_m,
                tol_m: ARRIVAL_TOL_M,
                alt_tol_m: 10.0,
            }),
        ],
        Intent::Orbit {
            lat,
            lon,
            alt_m,
            radius_m,
            clockwise,
            ..
        }
        | Intent::Loiter {
            lat,
            lon,
            alt_m,
            radius_m,
            clockwise,
        } => {
            // The circle the plane will fly, not the one asked for.
            let flown_m = flown_loiter_radius(radius_m, amsl(alt_m)?);
            vec![
                Step::Mode(FlightMode::Guided),
                loiter(lat, lon, alt_m, radius_m, clockwise)?,
                Step::Watch(Goal::Circle {
                    lat,
                    lon,
                    alt_m,
                    radius_m: flown_m,
                    tol_m: circle_tolerance(flown_m),
                    alt_tol_m: 10.0,
                }),
            ]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::arducopter::tests::flying_at;

    #[test]
    fn a_plane_flies_a_return_as_rtl() {
        let steps = plan(Intent::Return { alt_m: 25.0 }, &flying_at(120.0), 0.0).unwrap();
        assert_eq!(steps, vec![Step::Mode(FlightMode::Rtl)]);
    }
}
