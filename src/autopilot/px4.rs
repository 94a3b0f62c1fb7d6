//! PX4 plans. PX4 flies its own manoeuvres from commands; altitudes it
//! takes above mean sea level (home altitude + the intent's height).
//!
//! - Takeoff: Hold first (DO_SET_MODE p1 = 1, p2 = 4 AUTO, p3 = 3 LOITER)
//!   if in another mode, then arm once the pre-arm bit is healthy in Hold
//!   (PX4's arming checks are per mode: `Commander::arm` asks
//!   `canArm(_vehicle_status.nav_state)`; a refused arm, like a mode it
//!   cannot enter yet, is TEMPORARILY_REJECTED, the reasons in "Preflight
//!   Fail: ..." / "Arming denied: ..." texts), then NAV_TAKEOFF with p7 = AMSL altitude (PX4
//!   goes AUTO.TAKEOFF, then Hold); already flying: DO_REPOSITION to the
//!   new altitude. Until the home altitude is known the plan only waits
//!   for the vehicle to be armable, then plans again.
//! - GoTo: DO_REPOSITION as COMMAND_INT, frame GLOBAL_INT, p1 = speed,
//!   p2 = 1 (MAV_DO_REPOSITION_FLAGS_CHANGE_MODE), p4 = NaN (keep yaw),
//!   x/y degE7, z AMSL: what MAVSDK's goto_location sends.
//! - Orbit: MAV_CMD_DO_ORBIT as COMMAND_INT, frame GLOBAL_INT, p1 = radius
//!   (positive clockwise, negative counter-clockwise), p2 = speed, p3 = 0
//!   (yaw to the centre), p4 = 0 (orbit forever), centre x/y, z AMSL: PX4's
//!   orbit mode flies the circle at that speed and reports it.
//! - Rtl, Land: NAV_RETURN_TO_LAUNCH, NAV_LAND; PX4 lands and disarms.
//! - Return at `alt_m`: above it (as for ArduCopter), DO_REPOSITION where
//!   the vehicle is at `alt_m`, wait until it is down there, then plan
//!   again; at or below it, PARAM_SET RTL_RETURN_ALT to `alt_m` (metres),
//!   then as Rtl. PX4's multicopter RTL returns at the highest of home +
//!   RTL_RETURN_ALT and the current altitude (`RTL::computeReturnAltitude`
//!   in PX4's navigator/rtl.cpp: `constrain(..., current, home +
//!   RTL_RETURN_ALT)`, lower only inside the RTL_MIN_DIST cone at home).

#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::{MavCmd, MavFrame};

use super::arducopter::{above_return, arrive_at, come_down, on_circle, refuse, rtl};
use super::commands::Command;
use super::family::FlightMode;
use super::intent::Intent;
use super::plan::{Goal, Step};
use super::telemetry::VehicleState;

const NAN: f32 = f32::NAN;

/// A COMMAND_INT in frame GLOBAL_INT at `lat`, `lon`, `amsl_m`.
pub(super) fn global_int(
    command: MavCmd,
    params: [f32; 4],
    lat: f64,
    lon: f64,
    amsl_m: f64,
) -> Command {
    Command::Int {
        command,
        frame: MavFrame::MAV_FRAME_GLOBAL_INT,
        params,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        z: amsl_m as f32,
    }
}

/// The steps of `intent` for a PX4 vehicle in `state`.
pub(super) fn plan(
    intent: Intent,
    state: &VehicleState,
    now: f64,
) -> Result<Vec<Step>, &'static str> {
    let flying = state.armed && state.in_air();
    let home_alt = state.home_alt_amsl();
    let amsl = |alt_m: f64| home_alt.map(|h| h + alt_m).ok_or("home altitude unknown");
    let reposition = |lat, lon, alt_m, speed: f32| -> Result<Step, &'static str> {
        Ok(Step::mode_command(global_int(
            MavCmd::MAV_CMD_DO_REPOSITION,
            [speed, 1.0, 0.0, NAN],
            lat,
            lon,
            amsl(alt_m)?,
        )))
    };
    let intent = intent.as_multicopter();
    if let Some(why) = refuse(&intent, flying) {
        return Err(why);
    }
    Ok(match intent {
        Intent::Takeoff { alt_m } if flying => {
            let p = state.fresh_position(now).ok_or("no position")?;
            vec![
                reposition(p.lat, p.lon, alt_m, -1.0)?,
                Step::Watch(Goal::Altitude { alt_m }),
            ]
        }
        Intent::Takeoff { .. } if home_alt.is_none() => vec![Step::Armable, Step::Replan],
        Intent::Takeoff { alt_m } => {
            let mut steps = Vec::new();
            if !matches!(state.mode, Some(FlightMode::Hold | FlightMode::Takeoff)) {
                steps.push(Step::Mode(FlightMode::Hold));
            }
            steps.extend([
                Step::Arm,
                Step::mode_command(Command::long(
                    MavCmd::MAV_CMD_NAV_TAKEOFF,
                    [NAN, NAN, NAN, NAN, NAN, NAN, amsl(alt_m)? as f32],
                )),
                Step::Watch(Goal::Altitude { alt_m }),
            ]);
            steps
        }
        Intent::GoTo {
            lat,
            lon,
            alt_m,
            speed_mps,
        } => vec![
            reposition(lat, lon, alt_m, speed_mps as f32)?,
            arrive_at(lat, lon, alt_m),
        ],
        Intent::Orbit {
            lat,
            lon,
            alt_m,
            radius_m,
            speed_mps,
            clockwise,
        } => {
            let r = if clockwise { radius_m } else { -radius_m };
            vec![
                Step::mode_command(global_int(
                    MavCmd::MAV_CMD_DO_ORBIT,
                    [r as f32, speed_mps as f32, 0.0, 0.0],
                    lat,
                    lon,
                    amsl(alt_m)?,
                )),
                on_circle(lat, lon, alt_m, radius_m),
            ]
        }
        Intent::Loiter { .. } => return Err("a multicopter loiter is an orbit"),
        Intent::Rtl => rtl(),
        Intent::Return { alt_m } => {
            let p = state.fresh_position(now).ok_or("no position")?;
            if above_return(p.rel_alt_m, alt_m) {
                vec![
                    reposition(p.lat, p.lon, alt_m, -1.0)?,
                    Step::Watch(Goal::Descended { alt_m }),
                    Step::Replan,
                ]
            } else {
                let mut steps = vec![Step::Param {
                    name: "RTL_RETURN_ALT",
                    value: alt_m as f32,
                }];
                steps.extend(rtl());
                steps
            }
        }
        Intent::Land => come_down(Command::long(
            MavCmd::MAV_CMD_NAV_LAND,
            [0.0, 0.0, 0.0, NAN, NAN, NAN, NAN],
        )),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::arducopter::tests::flying_at;

    const RETURN: Intent = Intent::Return { alt_m: 25.0 };

    #[test]
    fn a_return_from_an_orbit_band_repositions_down_where_it_is_first() {
        let steps = plan(RETURN, &flying_at(85.0), 0.0).unwrap();
        assert_eq!(steps.len(), 3, "{steps:?}");
        match &steps[0] {
            Step::Command {
                command:
                    Command::Int {
                        command: MavCmd::MAV_CMD_DO_REPOSITION,
                        params,
                        x,
                        y,
                        z,
                        ..
                    },
                changes_mode: true,
            } => {
                assert_eq!(params[..3], [-1.0, 1.0, 0.0]);
                assert!(params[3].is_nan(), "keeps its yaw");
                assert_eq!((*x, *y), (474_000_000, 85_000_000), "where it is");
                assert_eq!(*z, 525.0, "25 m above a home at 500 m");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            steps[1..],
            [Step::Watch(Goal::Descended { alt_m: 25.0 }), Step::Replan]
        );
    }

    #[test]
    fn down_there_rtl_return_alt_is_the_return_altitude_then_rtl() {
        for alt in [25.9, 25.0, 12.0] {
            let steps = plan(RETURN, &flying_at(alt), 0.0).unwrap();
            assert_eq!(
                steps,
                vec![
                    Step::Param {
                        name: "RTL_RETURN_ALT",
                        value: 25.0,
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
}
