//! `firewatch simulate`: whole missions in one deterministic simulation.
//! The world ([`world`]) holds the mission's emulated vehicles, one sans-IO
//! companion per drone and the radio medium, stepped by one event loop in
//! virtual time (no socket, clock or thread); faults ([`faults`]) are
//! injected at simulated times, drawn from the seed or given; every mission
//! is checked against the invariants of [`invariants`]; a campaign
//! ([`campaign`]) runs one mission per seed on worker threads, its result
//! independent of their number. The runner's tracker and separation watch
//! decide the end as in `firewatch run`: full coverage held 20 s, every
//! leader a lap on station, 20 s past the last fault, or a time limit.

pub mod campaign;
pub mod faults;
pub mod incident;
pub mod invariants;
pub mod operator;
pub mod world;

use serde::Serialize;

use crate::coalition::assignment::Assignment;
use crate::coalition::centralized::solve_lsap;
use crate::drone::Role;
use crate::fleet::radio::RadioStats;
use crate::fleet::report::RunReport;
use crate::model::separation::Approach;
use crate::model::Mission;
pub use faults::{SimFault, SimFaultKind};
pub use invariants::Violation;
pub use world::{World, WorldError};

/// The simulated seconds a mission may fly before it is stopped: the
/// mission's `mission.mission_time_s` (the end is normally decided much
/// earlier by the coverage tracker).
pub fn default_limit_s(mission: &Mission) -> f64 {
    mission.mission.mission_time_s
}

/// What one mission gave.
#[derive(Debug, Clone)]
pub struct MissionOutcome {
    /// The runner's report, as `firewatch run` writes it.
    pub report: RunReport,
    /// The campaign's line for it.
    pub record: SeedRecord,
}

/// One seed of a campaign.
#[derive(Debug, Clone, Serialize)]
pub struct SeedRecord {
    /// The run seed.
    pub seed: u64,
    /// `covered` (full coverage at the end), `not covered`, or `panic`.
    pub outcome: String,
    /// Simulated time the mission ended, seconds.
    pub end_s: f64,
    /// First full coverage, simulated seconds.
    pub full_coverage_s: Option<f64>,
    /// Every place with a member, simulated seconds.
    pub formation_s: Option<f64>,
    /// Negotiation frames sent per follower.
    pub frames_per_follower: f64,
    /// Places covered at the end.
    pub covered: usize,
    /// Places of the mission.
    pub places: usize,
    /// Total distance of the flown assignment, metres.
    pub flown_assignment_m: f64,
    /// Of the centralized optimum, metres.
    pub centralized_m: f64,
    /// The flown assignment's distance above the optimum, percent.
    pub gap_pct: f64,
    /// Faults injected (the specs that replay them).
    pub faults: Vec<SimFault>,
    /// Invariants that failed.
    pub violations: Vec<Violation>,
    /// Closest approach of two airborne vehicles.
    pub closest: Option<Approach>,
    /// Wall time of the mission, seconds (the only field that is not
    /// determined by the seed).
    pub wall_s: f64,
    /// A generated incident's key figures ([`incident`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub incident: Option<incident::Figures>,
}

/// Why a mission could not be simulated.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The world could not be built.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The centralized optimum failed.
    #[error(transparent)]
    Centralized(#[from] crate::coalition::centralized::CentralizedError),
}

/// Fly `mission` with run seed `seed` and `faults` until the tracker says
/// it is done or `limit_s` simulated seconds passed. A panic inside is not
/// caught here ([`campaign::run_seed`] does).
pub fn simulate(
    mission: &Mission,
    seed: u64,
    faults: &[SimFault],
    limit_s: f64,
) -> Result<MissionOutcome, SimulateError> {
    let wall = std::time::Instant::now();
    let mut w = World::new(mission, seed, faults)?;
    while w.step(limit_s) {}
    let inst = w.instance().clone();
    let c = inst.coalitions.len();
    let n = inst.followers().len();
    let t = &w.tracker;
    let flown = t.flown();
    let assignment = Assignment::new(flown.clone());
    // Distances and the optimum from where the vehicles said they were.
    let reported = w.observer().as_reported(&inst);
    let centralized = solve_lsap(&reported)?;
    let members = t.members();
    let drones = t.drone_reports();
    let ms = w.medium.stats();
    let swarm_rejected = w
        .drones
        .iter()
        .filter_map(|d| d.companion.as_ref())
        .map(|c| c.counters().rejected())
        .sum();
    let report = RunReport {
        mission: mission.mission.name.clone(),
        speedup: crate::fleet::pace::Speedup::fixed(f64::INFINITY),
        goal_met: t.full_since.is_some(),
        goal: crate::fleet::report::Goal::every_place(&inst),
        end: None,
        interrupted: false,
        full_coverage_s: t.full_at,
        formation_s: t.formed_at,
        wall_s: wall.elapsed().as_secs_f64(),
        coverage: t.coverage_report(),
        handovers: t.handovers.clone(),
        members,
        places: t.places(),
        flown_assignment_m: assignment.total_distance(&reported),
        centralized_m: centralized.total_distance(&reported),
        flown: flown.clone(),
        followers_flown_m: drones
            .iter()
            .filter(|d| matches!(d.role, Role::Follower(_)))
            .map(|d| d.flown_m)
            .sum(),
        radio: RadioStats {
            frames: ms.frames,
            delivered: ms.delivered,
            lost: ms.lost,
            out_of_range: ms.out_of_range,
            duplicated: ms.duplicated,
            overflow: ms.overflow,
            bytes: ms.channel.bytes,
            airtime_s: ms.channel.airtime_s,
            channel_wait_s: ms.channel.wait_s,
            max_channel_wait_s: ms.channel.max_wait_s,
            busiest_second: ms.channel.busiest,
        },
        frames_per_follower: w.observer().follower_frames as f64 / n.max(1) as f64,
        leader_to_leader: w.observer().leader_to_leader,
        swarm_rejected,
        restorations: t.restorations.clone(),
        successions: t.successions.clone(),
        companion_processes: 0,
        leader_loiter_radius_m: mission.leaders.loiter_radius_m,
        leader_flown_radius_m: crate::fleet::report::leader_flown_radius(
            mission.fleet.leader_autopilot,
            mission.leaders.loiter_radius_m,
            inst.scenario.origin.alt_m + mission.fleet.leader_alt_m,
        ),
        separation: w.separation.report(),
        drones,
        perimeters: w.perimeter_log.records(
            &w.fire
                .as_ref()
                .map(|f| f.records.clone())
                .unwrap_or_default(),
        ),
        tracks: t.tracks.clone(),
    };
    let now = w.now();
    // The checks at the end.
    let places = inst.places().len();
    let gap = if report.centralized_m > 0.0 {
        report.flown_assignment_m / report.centralized_m - 1.0
    } else {
        0.0
    };
    // A watch of stints outlasts batteries: it is judged by its
    // time-weighted coverage and by its spares, not by its last instant.
    if faults.is_empty() && mission.watch_end_s().is_none() {
        // The optimum fills what the fleet can fill (all places when
        // enough followers are eligible).
        let can = centralized.filled();
        if flown.len() < can {
            w.checks.push_end(
                "full-coverage-at-optimum",
                format!(
                    "without faults, {} of {places} places covered, the optimum fills {can}",
                    flown.len()
                ),
                now,
            );
        } else if gap.abs() > invariants::OPTIMUM_TOLERANCE {
            w.checks.push_end(
                "full-coverage-at-optimum",
                format!(
                    "without faults, the flown assignment is {:+.3} % off the optimum ({:.1} m vs {:.1} m)",
                    gap * 100.0,
                    report.flown_assignment_m,
                    report.centralized_m
                ),
                now,
            );
        }
    } else {
        let disabled: Vec<usize> = faults
            .iter()
            .filter(|f| f.disables())
            .map(|f| f.instance)
            .collect();
        // Places empty for longer than the bound at the end, and the
        // spares (live followers that never held a sector) that could
        // have held them, as their vehicles reported them: the leaders
        // recruit spares for a lost member's sector; they do not move
        // members from one sector to another.
        let spares: Vec<usize> = (0..n)
            .filter(|j| !disabled.contains(&(c + j)) && !w.committed.contains(j))
            .collect();
        let empty_for = |p: &crate::coalition::instance::Place| {
            w.empty_since
                .get(&(p.coalition, p.sector))
                .map_or(0.0, |&t| now - t)
        };
        let stale: Vec<crate::coalition::instance::Place> = inst
            .places()
            .into_iter()
            .filter(|p| empty_for(p) >= invariants::REPLACE_BOUND_S)
            .collect();
        // A spare counts for a place it had the time to reach.
        let can = invariants::fillable_of(&reported, &spares, &stale, |j, p| {
            let f = &reported.followers()[j];
            empty_for(p) >= invariants::REPLACE_BOUND_S + f.transit_s(p.pos)
        });
        if can > 0 {
            let empty: Vec<(usize, usize, f64)> = stale
                .iter()
                .map(|p| {
                    (
                        p.coalition,
                        p.sector,
                        w.empty_since[&(p.coalition, p.sector)],
                    )
                })
                .collect();
            w.checks.push_end(
                "fillable-places-covered",
                format!(
                    "{can} of the places empty for over {} s plus a spare's transit could be held by the {} spares; empty (coalition, sector, since s): {empty:?}",
                    invariants::REPLACE_BOUND_S,
                    spares.len()
                ),
                now,
            );
        }
    }
    let min = mission.fleet.separation_m;
    if let Some(a) = report.separation.closest.filter(|a| a.distance_m < min) {
        w.checks.push_end(
            "separation",
            format!(
                "systems {} and {} {:.1} m apart (fleet.separation_m {min} m)",
                a.a, a.b, a.distance_m
            ),
            a.t_s,
        );
    }
    let record = SeedRecord {
        seed,
        outcome: if report.goal_met {
            "covered"
        } else {
            "not covered"
        }
        .into(),
        end_s: now,
        full_coverage_s: report.full_coverage_s,
        formation_s: report.formation_s,
        frames_per_follower: report.frames_per_follower,
        covered: flown.len(),
        places,
        flown_assignment_m: report.flown_assignment_m,
        centralized_m: report.centralized_m,
        gap_pct: gap * 100.0,
        faults: faults.to_vec(),
        violations: w.checks.violations.clone(),
        closest: report.separation.closest,
        wall_s: wall.elapsed().as_secs_f64(),
        incident: None,
    };
    Ok(MissionOutcome { report, record })
}
