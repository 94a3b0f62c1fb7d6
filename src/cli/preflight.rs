//! Whether a mission can be flown at all, as `firewatch plan` decides it:
//! the places even the centralized optimum leaves empty, and why. `run`,
//! `companion` and the SITL launchers (through `plan`) check it before any
//! vehicle or process starts and refuse an infeasible mission (exit 4)
//! unless `--partial`, which flies what can be filled and makes those
//! places the goal.

use anyhow::Context;

use super::CliError;
use crate::coalition::assignment::Assigned;
use crate::coalition::centralized::solve_lsap;
use crate::coalition::Instance;

/// What `--partial` adds to a refusal.
pub(super) const PARTIAL_HINT: &str = "--partial flies the places that can be filled";

/// The places of a mission the centralized optimum fills: (coalition,
/// sector), in the instance's order.
pub(super) fn fillable(best: &[Assigned]) -> Vec<(usize, usize)> {
    let mut v: Vec<(usize, usize)> = best.iter().map(|a| (a.coalition, a.sector)).collect();
    v.sort();
    v
}

/// Why even the optimum `best` leaves places of `inst` empty, if it does:
/// `N of M places stay empty even in the optimum (S11, ...): reason`.
pub(super) fn shortfall(inst: &Instance, best: &[Assigned]) -> Option<String> {
    let places = inst.places();
    if best.len() >= places.len() {
        return None;
    }
    let empty: Vec<String> = places
        .iter()
        .filter(|p| {
            !best
                .iter()
                .any(|a| a.coalition == p.coalition && a.sector == p.sector)
        })
        .map(|p| format!("S{}{}", p.coalition + 1, p.sector + 1))
        .collect();
    let n = inst.followers().len();
    let eligible = inst
        .followers()
        .iter()
        .filter(|f| inst.eligible_anywhere(f.id))
        .count();
    let reason = if n < places.len() {
        format!(
            "the mission has {n} followers for {} places (followers.count)",
            places.len()
        )
    } else if eligible == 0 {
        "no follower is eligible: none meets the tasks' properties and can reach a coalition with the time on station left (coalitions.tasks, followers.flight_time_s, mission.mission_time_s, fleet.min_stint_s)".to_owned()
    } else {
        format!("only {eligible} of {n} followers are eligible and they cannot reach the rest (coalitions.tasks, followers.flight_time_s, mission.mission_time_s, fleet.min_stint_s)")
    };
    Some(format!(
        "{} of {} places stay empty even in the optimum ({}): {reason}",
        empty.len(),
        places.len(),
        empty.join(", ")
    ))
}

/// The places a run's goal is: every place of `inst`, or with `partial`
/// on an infeasible mission those the optimum fills. An infeasible mission
/// without `partial` is refused with plan's reason (exit 4).
pub(super) fn goal(inst: &Instance, partial: bool) -> Result<Vec<(usize, usize)>, CliError> {
    let best = solve_lsap(inst).context("centralized optimum")?;
    match shortfall(inst, &best.0) {
        None => Ok(inst
            .places()
            .iter()
            .map(|p| (p.coalition, p.sector))
            .collect()),
        Some(why) if partial => {
            let goal = fillable(&best.0);
            eprintln!(
                "warning: {why}; --partial: the goal is the {} places that can be filled",
                goal.len()
            );
            Ok(goal)
        }
        Some(why) => Err(CliError::Infeasible(format!(
            "infeasible mission, nothing started: {why} ({PARTIAL_HINT})"
        ))),
    }
}
