//! ArduCopter plans (and the multicopter checks and watches the PX4 plans
//! share: `refuse`, `arrive_at`, `on_circle`, `come_down`). Everything flies
//! in GUIDED:
//!
//! - Takeoff: GUIDED first (DO_SET_MODE p1 = 1, p2 = 4), then arm once the
//!   pre-arm bit is healthy in GUIDED, then NAV_TAKEOFF with p7 = metres
//!   above home; already flying: a position target at the new altitude.
//!   The order matters: ArduCopter computes its pre-arm checks for the
//!   current mode (`AP_Arming_Copter::mandatory_gps_checks` asks for a
//!   position estimate only when `flightmode->requires_GPS()`), so the bit
//!   turns healthy in STABILIZE about 20 s before GUIDED can arm ("Arm:
//!   Need Position Estimate" until the EKF uses GPS, about 38 s after boot
//!   on SITL); and a disarmed copter takes any mode (`Copter::set_mode`:
//!   "allow switching to any mode if disarmed. We rely on the arming
//!   check"). Refusals of the arm and the takeoff are "not yet" until the
//!   takeoff deadline (`patience`).
//! - GoTo: DO_CHANGE_SPEED (p1 = 1 ground speed, p2 = speed), GUIDED, then
//!   SET_POSITION_TARGET_GLOBAL_INT (relative altitude, position only) at
//!   2 Hz until arrival.
//! - Orbit: ArduCopter has no DO_ORBIT, and CIRCLE mode takes its climb
//!   rate from the pilot's throttle stick (with no RC it descends and
//!   lands), puts the centre ahead of the vehicle and runs at CIRCLE_RATE:
//!   so the companion follows the circle itself in GUIDED with position +
//!   velocity targets at 10 Hz (see `setpoints`).
//! - Rtl, Land: NAV_RETURN_TO_LAUNCH, NAV_LAND (ArduCopter switches to RTL or
//!   LAND), then wait for the landing and the automatic disarm.
//! - Return at `alt_m`: above it (by more than [`RETURN_START_TOL_M`]),
//!   GUIDED and a position target where the vehicle is at `alt_m`, wait
//!   until it is down there, then plan again; at or below it, PARAM_SET
//!   RTL_ALT to `alt_m` in centimetres, then as Rtl. ArduCopter's RTL
//!   returns at the highest of RTL_ALT and the current altitude
//!   (`ModeRTL::compute_return_target` in ArduCopter's mode_rtl.cpp; "If
//!   the vehicle is flying higher than this value it will return at its
//!   current altitude", RTL_ALT in Parameters.cpp): so it neither climbs
//!   back to a larger RTL_ALT nor stays higher than `alt_m`.

use mavlink::dialects::ardupilotmega::MavCmd;

use super::commands::Command;
use super::family::FlightMode;
use super::intent::Intent;
use super::plan::{Goal, Step};
use super::setpoints::Setpoints;
use super::telemetry::VehicleState;

/// Horizontal arrival tolerance of a multicopter go-to, m.
const ARRIVAL_TOL_M: f64 = 2.0;

/// How far above the altitude of an [`Intent::Return`] a multicopter may
/// be and still return at once (RTL climbs to the return altitude from
/// below; the descent ends within `watch::DESCENT_TOL_M`, less than this).
pub(super) const RETURN_START_TOL_M: f64 = 1.0;

/// Why a multicopter cannot fly `intent` (already as a multicopter flies
/// it) now, if it cannot: the checks ArduCopter and PX4 plans share.
pub(super) fn refuse(intent: &Intent, flying: bool) -> Option<&'static str> {
    match intent {
        Intent::Takeoff { .. } => None,
        Intent::Rtl | Intent::Return { .. } | Intent::Land => {
            (!flying).then_some("already on the ground")
        }
        _ => (!flying).then_some("not flying: take off first"),
    }
}

/// Wait for a multicopter to reach a point.
pub(super) fn arrive_at(lat: f64, lon: f64, alt_m: f64) -> Step {
    Step::Watch(Goal::Point {
        lat,
        lon,
        alt_m,
        tol_m: ARRIVAL_TOL_M,
        alt_tol_m: 1.5,
    })
}

/// Wait for a multicopter to settle on a circle.
pub(super) fn on_circle(lat: f64, lon: f64, alt_m: f64, radius_m: f64) -> Step {
    Step::Watch(Goal::Circle {
        lat,
        lon,
        alt_m,
        radius_m,
        tol_m: (0.1 * radius_m).max(2.0),
        alt_tol_m: 2.0,
    })
}

/// Return or land with `command` (it changes the mode), then wait for the
/// landing and the automatic disarm.
pub(super) fn come_down(command: Command) -> Vec<Step> {
    vec![Step::mode_command(command), Step::Watch(Goal::Landed)]
}

/// True when a multicopter at `rel_alt_m` above home must come down before
/// it returns at `alt_m`.
pub(super) fn above_return(rel_alt_m: f64, alt_m: f64) -> bool {
    rel_alt_m > alt_m + RETURN_START_TOL_M
}

/// NAV_RETURN_TO_LAUNCH, then wait for the landing.
pub(super) fn rtl() -> Vec<Step> {
    come_down(Command::long(
        MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
        [0.0; 7],
    ))
}

/// DO_CHANGE_SPEED to `speed` m/s ground speed.
pub(super) fn change_speed(speed_mps: f64) -> Command {
    Command::long(
        MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        [1.0, speed_mps as f32, -1.0, 0.0, 0.0, 0.0, 0.0],
    )
}

/// The steps of `intent` for an ArduCopter in `state`.
pub(super) fn plan(
    intent: Intent,
    state: &VehicleState,
    now: f64,
) -> Result<Vec<Step>, &'static str> {
    let flying = state.armed && state.in_air();
    let intent = intent.as_multicopter();
    if let Some(why) = refuse(&intent, flying) {
        return Err(why);
    }
    Ok(match intent {
        Intent::Takeoff { alt_m } if flying => {
            let p = state.fresh_position(now).ok_or("no position")?;
            vec![
                Step::Mode(FlightMode::Guided),
                Step::Stream(Setpoints::goto(p.lat, p.lon, alt_m)),
                Step::Watch(Goal::Altitude { alt_m }),
            ]
        }
        Intent::Takeoff { alt_m } => vec![
            Step::Mode(FlightMode::Guided),
            Step::Arm,
            Step::command(Command::long(
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, alt_m as f32],
            )),
            Step::Watch(Goal::Altitude { alt_m }),
        ],
        Intent::GoTo {
            lat,
            lon,
            alt_m,
            speed_mps,
        } => vec![
            Step::command(change_speed(speed_mps)),
            Step::Mode(FlightMode::Guided),
            Step::Stream(Setpoints::goto(lat, lon, alt_m)),
            arrive_at(lat, lon, alt_m),
        ],
        Intent::Orbit {
            lat,
            lon,
            alt_m,
            radius_m,
            speed_mps,
            clockwise,
        } => vec![
            Step::command(change_speed(speed_mps)),
            Step::Mode(FlightMode::Guided),
            Step::Stream(Setpoints::circle(
                lat, lon, alt_m, radius_m, speed_mps, clockwise,
            )),
            on_circle(lat, lon, alt_m, radius_m),
        ],
        Intent::Loiter { .. } => return Err("a multicopter loiter is an orbit"),
        Intent::Rtl => rtl(),
        Intent::Return { alt_m } => {
            let p = state.fresh_position(now).ok_or("no position")?;
            if above_return(p.rel_alt_m, alt_m) {
                vec![
                    Step::Mode(FlightMode::Guided),
                    Step::Stream(Setpoints::goto(p.lat, p.lon, alt_m)),
                    Step::Watch(Goal::Descended { alt_m }),
                    Step::Replan,
                ]
            } else {
                let mut steps = vec![Step::Param {
                    name: "RTL_ALT",
                    value: (alt_m * 100.0).round() as f32,
                }];
                steps.extend(rtl());
                steps
            }
        }
        Intent::Land => come_down(Command::long(MavCmd::MAV_CMD_NAV_LAND, [0.0; 7])),
    })
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::autopilot::telemetry::Position;

    /// A multicopter flying at `rel_alt_m` above a home 500 m above sea level.
    pub(in crate::autopilot) fn flying_at(rel_alt_m: f64) -> VehicleState {
        VehicleState {
            armed: true,
            position: Some(Position {
                lat: 47.4,
                lon: 8.5,
                alt_amsl_m: 500.0 + rel_alt_m,
                rel_alt_m,
                vel_ned: [0.0; 3],
                at: 0.0,
            }),
            ..Default::default()
        }
    }

    const RETURN: Intent = Intent::Return { alt_m: 25.0 };

    #[test]
    fn a_return_from_an_orbit_band_comes_down_where_it_is_first() {
        let steps = plan(RETURN, &flying_at(85.0), 0.0).unwrap();
        assert_eq!(
            steps,
            vec![
                Step::Mode(FlightMode::Guided),
                Step::Stream(Setpoints::goto(47.4, 8.5, 25.0)),
                Step::Watch(Goal::Descended { alt_m: 25.0 }),
                Step::Replan,
            ]
        );
    }

    #[test]
    fn down_there_rtl_alt_is_the_return_altitude_then_rtl() {
        // Down (within the tolerance), or below it: RTL climbs to RTL_ALT.
        for alt in [25.9, 25.0, 12.0] {
            let steps = plan(RETURN, &flying_at(alt), 0.0).unwrap();
            assert_eq!(
                steps,
                vec![
                    Step::Param {
                        name: "RTL_ALT",
                        value: 2500.0,
                    },
                    Step::mode_command(Command::long(
                        MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
                        [0.0; 7],
                    )),
                    Step::Watch(Goal::Landed),
                ],
                "at {alt} m"
            );
        }
    }

    #[test]
    fn a_return_on_the_ground_is_refused() {
        let mut s = flying_at(0.0);
        s.armed = false;
        assert_eq!(plan(RETURN, &s, 0.0), Err("already on the ground"));
    }
}
