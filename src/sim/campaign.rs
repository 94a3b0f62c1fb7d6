//! A campaign: one simulated mission per seed on worker threads, each under
//! `catch_unwind` (a panic is a violation of that seed, not the end of the
//! campaign), collected in seed order so that the result does not depend
//! on the number of threads. The missions are a mission file's, or a
//! generated incident per seed (`--incidents`, [`super::incident`]), each
//! generated, loaded and flown in memory.

use std::panic::{catch_unwind, AssertUnwindSafe};

use rayon::prelude::*;
use serde::Serialize;

use super::faults::{self, SimFault};
use super::incident::{Defects, Incident};
use super::invariants::Violation;
use super::{simulate, SeedRecord, SimulateError};
use crate::model::Mission;

/// Which faults each mission gets (besides the mission's `fleet.faults`).
#[derive(Debug, Clone, PartialEq)]
pub enum FaultPlan {
    /// Only the mission's.
    None,
    /// These, in every mission.
    Given(Vec<SimFault>),
    /// Drawn from each seed ([`faults::random`]).
    Random,
}

impl FaultPlan {
    /// `random`, or a comma-separated list of fault specs.
    pub fn parse(s: &str) -> Result<FaultPlan, String> {
        if s == "random" {
            return Ok(FaultPlan::Random);
        }
        s.split(',')
            .filter(|p| !p.trim().is_empty())
            .map(|p| SimFault::parse(p.trim()))
            .collect::<Result<Vec<_>, _>>()
            .map(FaultPlan::Given)
    }

    /// The faults of the mission with seed `seed`.
    pub fn faults(&self, mission: &Mission, seed: u64) -> Vec<SimFault> {
        let mut v: Vec<SimFault> = mission
            .fleet
            .parsed_faults()
            .into_iter()
            .map(|f| SimFault {
                at_s: f.at_s,
                instance: f.instance,
                kind: super::SimFaultKind::Vehicle(f.kind),
            })
            .collect();
        match self {
            FaultPlan::None => {}
            FaultPlan::Given(g) => v.extend(g.iter().copied()),
            FaultPlan::Random => {
                let c = mission.coalitions.count;
                let n = mission.followers.count;
                v.extend(faults::random(
                    mission.mission.seed ^ seed.wrapping_mul(0x9E37_79B9_7F4A_7C15),
                    c,
                    n,
                ));
            }
        }
        v
    }
}

/// A violation with its seed.
#[derive(Debug, Clone, Serialize)]
pub struct SeedViolation {
    /// The seed that replays it.
    pub seed: u64,
    /// What failed.
    #[serde(flatten)]
    pub violation: Violation,
}

/// What `campaign.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Campaign {
    /// The mission's name (`generated incidents` for `--incidents`).
    pub mission: String,
    /// The defects the generated incidents' perimeters may have
    /// (`--incidents`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub defects: Option<String>,
    /// First seed.
    pub first_seed: u64,
    /// One past the last seed.
    pub end_seed: u64,
    /// `none`, `random` or the spec given.
    pub faults: String,
    /// Missions whose coverage was full at the end.
    pub covered: usize,
    /// One line per seed, in seed order.
    pub missions: Vec<SeedRecord>,
    /// Every violation, by seed.
    pub violations: Vec<SeedViolation>,
}

/// The panic's message.
fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "a panic".into())
}

/// The record of a seed that did not fly: `outcome`, and `invariant`
/// failed with `message`.
fn not_flown(
    seed: u64,
    outcome: &str,
    places: usize,
    faults: Vec<SimFault>,
    invariant: &'static str,
    message: String,
    wall: std::time::Instant,
) -> SeedRecord {
    SeedRecord {
        seed,
        outcome: outcome.into(),
        end_s: 0.0,
        full_coverage_s: None,
        formation_s: None,
        frames_per_follower: 0.0,
        covered: 0,
        places,
        flown_assignment_m: 0.0,
        centralized_m: 0.0,
        gap_pct: 0.0,
        faults,
        violations: vec![Violation {
            invariant,
            message,
            t_s: 0.0,
        }],
        closest: None,
        wall_s: wall.elapsed().as_secs_f64(),
        incident: None,
    }
}

/// One seed, a panic caught and reported as its violation.
pub fn run_seed(
    mission: &Mission,
    seed: u64,
    plan: &FaultPlan,
    limit_s: f64,
) -> Result<SeedRecord, SimulateError> {
    let faults = plan.faults(mission, seed);
    let wall = std::time::Instant::now();
    match catch_unwind(AssertUnwindSafe(|| {
        simulate(mission, seed, &faults, limit_s)
    })) {
        Ok(r) => r.map(|o| o.record),
        Err(p) => Ok(not_flown(
            seed,
            "panic",
            mission.coalitions.count * mission.coalitions.sectors,
            faults,
            "no-panic",
            format!("panicked: {}", panic_message(p)),
            wall,
        )),
    }
}

/// The generated incident of `seed` ([`incident`]), flown with run seed 0
/// (as `firewatch simulate DIR/incident-SEED.toml` flies the file
/// `--write-incident` writes: the same mission, step for step) until
/// `limit_s` or its `mission.mission_time_s`. An incident the mission
/// loader refuses is that seed's `incident-loads` violation; a generator
/// panic its `no-panic`.
pub fn run_incident(
    seed: u64,
    defects: &Defects,
    plan: &FaultPlan,
    limit_s: Option<f64>,
) -> SeedRecord {
    let wall = std::time::Instant::now();
    let incident = match catch_unwind(|| Incident::generate(seed, defects)) {
        Ok(i) => i,
        Err(p) => {
            return not_flown(
                seed,
                "panic",
                0,
                Vec::new(),
                "no-panic",
                format!("the incident generator panicked: {}", panic_message(p)),
                wall,
            )
        }
    };
    let figures = incident.figures.clone();
    let places = figures.coalitions * figures.sectors;
    let mut record = match incident.mission() {
        Err(e) => not_flown(
            seed,
            "not loaded",
            places,
            Vec::new(),
            "incident-loads",
            e.to_string(),
            wall,
        ),
        Ok(mission) => {
            let limit = limit_s.unwrap_or_else(|| super::default_limit_s(&mission));
            match run_seed(&mission, 0, plan, limit) {
                Ok(r) => r,
                Err(e) => not_flown(
                    seed,
                    "not flown",
                    places,
                    plan.faults(&mission, 0),
                    "incident-flies",
                    e.to_string(),
                    wall,
                ),
            }
        }
    };
    record.seed = seed;
    record.incident = Some(figures);
    record.wall_s = wall.elapsed().as_secs_f64();
    record
}

/// What a campaign flies.
#[derive(Debug, Clone, Copy)]
pub enum Flights<'a> {
    /// A mission file's mission, seed by seed, until `limit_s`.
    Mission {
        /// The mission.
        mission: &'a Mission,
        /// Simulated seconds.
        limit_s: f64,
    },
    /// The generated incident of each seed ([`run_incident`]).
    Incidents {
        /// Which defects their perimeters may have.
        defects: &'a Defects,
        /// Simulated seconds (default each incident's mission time).
        limit_s: Option<f64>,
    },
}

/// Seeds `seeds` of `mission` on `threads` worker threads (0: all cores);
/// `done` is called after each mission with its record.
pub fn run(
    mission: &Mission,
    seeds: std::ops::Range<u64>,
    plan: &FaultPlan,
    plan_text: &str,
    threads: usize,
    limit_s: f64,
    done: &(dyn Fn(&SeedRecord) + Sync),
) -> Result<Campaign, CampaignError> {
    run_flights(
        Flights::Mission { mission, limit_s },
        seeds,
        plan,
        plan_text,
        threads,
        done,
    )
}

/// Seeds `seeds` of `flights` on `threads` worker threads (0: all
/// cores); `done` is called after each mission with its record.
pub fn run_flights(
    flights: Flights<'_>,
    seeds: std::ops::Range<u64>,
    plan: &FaultPlan,
    plan_text: &str,
    threads: usize,
    done: &(dyn Fn(&SeedRecord) + Sync),
) -> Result<Campaign, CampaignError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(CampaignError::Threads)?;
    let records: Result<Vec<SeedRecord>, SimulateError> = pool.install(|| {
        seeds
            .clone()
            .into_par_iter()
            .map(|s| {
                let r = match flights {
                    Flights::Mission { mission, limit_s } => run_seed(mission, s, plan, limit_s),
                    Flights::Incidents { defects, limit_s } => {
                        Ok(run_incident(s, defects, plan, limit_s))
                    }
                };
                if let Ok(r) = &r {
                    done(r);
                }
                r
            })
            .collect()
    });
    let missions = records?;
    let violations = missions
        .iter()
        .flat_map(|m| {
            m.violations.iter().map(|v| SeedViolation {
                seed: m.seed,
                violation: v.clone(),
            })
        })
        .collect();
    let (name, defects) = match flights {
        Flights::Mission { mission, .. } => (mission.mission.name.clone(), None),
        Flights::Incidents { defects, .. } => ("generated incidents".into(), Some(defects.spec())),
    };
    Ok(Campaign {
        mission: name,
        defects,
        first_seed: seeds.start,
        end_seed: seeds.end,
        faults: plan_text.to_owned(),
        covered: missions.iter().filter(|m| m.outcome == "covered").count(),
        missions,
        violations,
    })
}

impl Campaign {
    /// Violations per invariant, by name.
    pub fn by_invariant(&self) -> std::collections::BTreeMap<&'static str, usize> {
        let mut m = std::collections::BTreeMap::new();
        for v in &self.violations {
            *m.entry(v.violation.invariant).or_insert(0) += 1;
        }
        m
    }
}

/// A mean and how many missions it is over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mean {
    /// The mean.
    pub value: f64,
    /// The missions counted.
    pub of: usize,
}

impl Mean {
    /// The mean of `v`; none when `v` is empty (never NaN).
    pub fn of(v: impl IntoIterator<Item = f64>) -> Option<Mean> {
        let (sum, n) = v
            .into_iter()
            .filter(|x| x.is_finite())
            .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
        (n > 0).then(|| Mean {
            value: sum / n as f64,
            of: n,
        })
    }
}

/// What a campaign's summary says, computed from its records.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Missions flown.
    pub missions: usize,
    /// Missions with full coverage at the end.
    pub covered: usize,
    /// Seeds that ended without full coverage, in seed order.
    pub uncovered: Vec<u64>,
    /// Seeds with an invariant violation, in seed order.
    pub failing: Vec<u64>,
    /// Seeds to replay (uncovered or failing), in seed order, each once.
    pub replay: Vec<u64>,
    /// Mean first full coverage over the missions that reached it, s.
    pub full_coverage_s: Option<Mean>,
    /// Mean formation time over the missions that formed, s.
    pub formation_s: Option<Mean>,
    /// Mean negotiation frames per follower over every mission but
    /// panicked ones.
    pub frames_per_follower: Option<Mean>,
    /// Mean gap to the optimum, percent, over the missions whose flown
    /// assignment held every place ([`gap_counts`]).
    pub gap_pct: Option<Mean>,
}

/// Whether a mission's gap to the optimum enters the campaign's mean: only
/// when its flown assignment held every place of the mission. A mission
/// that held fewer flew to fewer places, so its distance is below the
/// optimum's (which fills every place it can) without being better.
pub fn gap_counts(r: &SeedRecord) -> bool {
    r.outcome != "panic" && r.places > 0 && r.covered == r.places && r.centralized_m > 0.0
}

impl Campaign {
    /// The summary statistics of its records.
    pub fn summary(&self) -> Summary {
        let m = &self.missions;
        let uncovered: Vec<u64> = m
            .iter()
            .filter(|r| r.outcome != "covered")
            .map(|r| r.seed)
            .collect();
        let failing: Vec<u64> = m
            .iter()
            .filter(|r| !r.violations.is_empty())
            .map(|r| r.seed)
            .collect();
        let replay = m
            .iter()
            .filter(|r| r.outcome != "covered" || !r.violations.is_empty())
            .map(|r| r.seed)
            .collect();
        Summary {
            missions: m.len(),
            covered: m.len() - uncovered.len(),
            uncovered,
            failing,
            replay,
            full_coverage_s: Mean::of(m.iter().filter_map(|r| r.full_coverage_s)),
            formation_s: Mean::of(m.iter().filter_map(|r| r.formation_s)),
            frames_per_follower: Mean::of(
                m.iter()
                    .filter(|r| r.outcome != "panic")
                    .map(|r| r.frames_per_follower),
            ),
            gap_pct: Mean::of(m.iter().filter(|r| gap_counts(r)).map(|r| r.gap_pct)),
        }
    }

    /// The record of `seed`.
    pub fn record(&self, seed: u64) -> Option<&SeedRecord> {
        self.missions.iter().find(|r| r.seed == seed)
    }
}

/// Why a campaign could not run.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The worker threads did not start.
    #[error("cannot start worker threads: {0}")]
    Threads(rayon::ThreadPoolBuildError),
    /// A mission could not be simulated.
    #[error(transparent)]
    Simulate(#[from] SimulateError),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(seed: u64, covered: usize, flown_m: f64, violations: usize) -> SeedRecord {
        let places = 4;
        let optimum_m = 1000.0;
        SeedRecord {
            seed,
            outcome: if covered == places {
                "covered"
            } else {
                "not covered"
            }
            .into(),
            end_s: 600.0,
            full_coverage_s: (covered == places).then_some(100.0),
            formation_s: (covered == places).then_some(90.0),
            frames_per_follower: 10.0,
            covered,
            places,
            flown_assignment_m: flown_m,
            centralized_m: optimum_m,
            gap_pct: (flown_m / optimum_m - 1.0) * 100.0,
            faults: vec![],
            violations: (0..violations)
                .map(|_| Violation {
                    invariant: "separation",
                    message: "too close".into(),
                    t_s: 5.0,
                })
                .collect(),
            closest: None,
            wall_s: 0.1,
            incident: None,
        }
    }

    fn campaign(missions: Vec<SeedRecord>) -> Campaign {
        Campaign {
            mission: "m".into(),
            first_seed: 0,
            end_seed: missions.len() as u64,
            faults: "none".into(),
            defects: None,
            covered: 0,
            missions,
            violations: vec![],
        }
    }

    #[test]
    fn a_mission_covering_fewer_places_does_not_pull_the_gap_below_the_optimum() {
        // Seed 1 held 2 of 4 places and flew 40 % less than the optimum
        // for all four: it is left out of the gap.
        let c = campaign(vec![
            record(0, 4, 1020.0, 0),
            record(1, 2, 600.0, 0),
            record(2, 4, 1000.0, 1),
        ]);
        let s = c.summary();
        let gap = s.gap_pct.unwrap();
        assert_eq!(gap.of, 2);
        assert!((gap.value - 1.0).abs() < 1e-9, "{gap:?}");
        assert!(!gap_counts(&c.missions[1]));
        assert_eq!(s.uncovered, vec![1]);
        assert_eq!(s.failing, vec![2]);
        assert_eq!(s.replay, vec![1, 2]);
        assert_eq!(s.covered, 2);
    }

    #[test]
    fn means_over_no_mission_are_none_not_nan() {
        let s = campaign(vec![record(0, 1, 100.0, 0)]).summary();
        assert_eq!(s.full_coverage_s, None);
        assert_eq!(s.formation_s, None);
        assert_eq!(s.gap_pct, None);
        assert_eq!(s.frames_per_follower.unwrap().of, 1);
    }
}
