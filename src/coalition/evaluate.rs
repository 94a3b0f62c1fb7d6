//! One scenario evaluated with every method, in the stable shape of
//! `montecarlo.json` (docs/results.md). Pure: the caller decides threads.

use serde::{Deserialize, Serialize};

use super::assignment::{Assigned, AssignmentError};
use super::centralized::{self, CentralizedError};
use super::instance::Instance;
use super::protocol::network::LinkModel;
use super::protocol::run::{run, Distributed, RunConfig};
use super::protocol::{Time, Timing};
use super::Method;
use crate::model::Mission;

/// A drone as recorded.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DroneRecord {
    /// Fleet index.
    pub id: usize,
    /// Start, east metres.
    pub x_m: f64,
    /// Start, north metres.
    pub y_m: f64,
    /// Cruise speed.
    pub speed_mps: f64,
    /// Flight time.
    pub flight_time_s: f64,
    /// Properties.
    pub properties: Vec<f64>,
    /// True when feasible for at least one coalition.
    pub eligible: bool,
}

/// A sector point as recorded.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SlotRecord {
    /// Sector index.
    pub sector: usize,
    /// East metres.
    pub x_m: f64,
    /// North metres.
    pub y_m: f64,
}

/// A coalition as recorded.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CoalitionRecord {
    /// Index.
    pub id: usize,
    /// Centre, east metres.
    pub center_x_m: f64,
    /// Centre, north metres.
    pub center_y_m: f64,
    /// Fraction of the zone over the fire.
    pub overlap: f64,
    /// `P_k`.
    pub required_properties: Vec<f64>,
    /// Sector points.
    pub slots: Vec<SlotRecord>,
}

/// One method's result on one scenario.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MethodRecord {
    /// Filled places.
    pub assignment: Vec<Assigned>,
    /// Total straight-line distance start -> place.
    pub total_distance_m: f64,
    /// Places filled.
    pub filled: usize,
    /// `sum gamma` over extra resources (0 without).
    pub resource_value: f64,
    /// Frames sent on the swarm network (0 for centralized).
    pub messages: u64,
    /// Frames from a leader to a leader.
    pub leader_to_leader_messages: u64,
    /// Most bid rounds of a leader.
    pub rounds: u32,
    /// Virtual seconds until the last leader finished.
    pub formation_time_s: f64,
    /// True when every leader finished.
    pub completed: bool,
    /// The auction's largest bid increment epsilon, metres: its total
    /// distance is within places times this of the optimum (0 for the
    /// other methods).
    #[serde(default)]
    pub epsilon_m: f64,
}

/// Every method.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Methods {
    /// Exact optimum.
    pub centralized: MethodRecord,
    /// Paper's protocol.
    pub paper: MethodRecord,
    /// Auction.
    pub auction: MethodRecord,
    /// Every leader solves the global problem.
    pub global: MethodRecord,
    /// Consensus-based bundle algorithm.
    pub cbba: MethodRecord,
}

impl Methods {
    /// The record of `m`.
    pub fn get(&self, m: Method) -> &MethodRecord {
        match m {
            Method::Centralized => &self.centralized,
            Method::Paper => &self.paper,
            Method::Auction => &self.auction,
            Method::Global => &self.global,
            Method::Cbba => &self.cbba,
        }
    }
}

/// One scenario and its results.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScenarioRecord {
    /// Seed.
    pub seed: u64,
    /// Mission time.
    pub mission_time_s: f64,
    /// Followers.
    pub drones: Vec<DroneRecord>,
    /// Coalitions.
    pub coalitions: Vec<CoalitionRecord>,
    /// True when every zone reached the target overlap.
    pub placement_reached: bool,
    /// Results per method.
    pub methods: Methods,
    /// True when the assignment solver and the MILP found the same optimum.
    pub centralized_verified: bool,
}

/// Why a scenario could not be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum EvaluateError {
    /// The exact solver failed.
    #[error("scenario {seed}: {source}")]
    Centralized {
        /// Scenario seed.
        seed: u64,
        /// Cause.
        source: CentralizedError,
    },
    /// A method produced something that is not an allocation (a bug).
    #[error("scenario {seed}: method {method} produced an invalid allocation: {source}")]
    Invalid {
        /// Scenario seed.
        seed: u64,
        /// Method.
        method: &'static str,
        /// What is wrong.
        source: AssignmentError,
    },
}

/// Options of an evaluation.
#[derive(Debug, Clone, Copy)]
pub struct EvalOptions {
    /// Medium.
    pub link: LinkModel,
    /// Protocol timing.
    pub timing: Timing,
    /// Also solve the MILP to verify the assignment solver.
    pub verify: bool,
}

impl EvalOptions {
    /// From the mission.
    pub fn from_mission(m: &Mission) -> EvalOptions {
        EvalOptions {
            link: LinkModel::from_section(&m.network),
            timing: Timing::from_section(&m.protocol),
            verify: true,
        }
    }
}

/// Evaluate every method on `inst`.
pub fn evaluate(inst: &Instance, opts: &EvalOptions) -> Result<ScenarioRecord, EvaluateError> {
    let seed = inst.scenario.seed;
    let central =
        centralized::solve(inst).map_err(|source| EvaluateError::Centralized { seed, source })?;
    let verified = if opts.verify && !inst.has_resources() {
        let milp = centralized::solve_milp(inst)
            .map_err(|source| EvaluateError::Centralized { seed, source })?;
        let (a, b) = (central.score(inst), milp.score(inst));
        a.filled == b.filled && (a.distance_m - b.distance_m).abs() < 1e-3
    } else {
        opts.verify
    };
    let record =
        |method: &'static str, a: &super::Assignment| -> Result<MethodRecord, EvaluateError> {
            a.validate(inst).map_err(|source| EvaluateError::Invalid {
                seed,
                method,
                source,
            })?;
            let s = a.score(inst);
            Ok(MethodRecord {
                assignment: a.0.clone(),
                total_distance_m: s.distance_m,
                filled: s.filled,
                resource_value: s.resource_value,
                messages: 0,
                leader_to_leader_messages: 0,
                rounds: 0,
                formation_time_s: 0.0,
                completed: true,
                epsilon_m: 0.0,
            })
        };
    let centralized = record("centralized", &central)?;
    let distributed = |method: Distributed,
                       name: &'static str,
                       salt: u64|
     -> Result<MethodRecord, EvaluateError> {
        let cfg = RunConfig {
            link: opts.link,
            timing: opts.timing,
            seed: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt,
            limit: Time::from_secs(3600.0),
        };
        let r = run(inst, method, &cfg);
        let mut rec = record(name, &r.assignment)?;
        rec.messages = r.stats.frames();
        rec.leader_to_leader_messages = r.stats.leader_to_leader;
        rec.rounds = r.rounds;
        rec.formation_time_s = r.formation_time_s;
        rec.completed = r.completed;
        rec.epsilon_m = r.epsilon_m;
        Ok(rec)
    };
    let paper = distributed(Distributed::Paper, "paper", 1)?;
    let auction = distributed(Distributed::Auction, "auction", 2)?;
    let global = distributed(Distributed::Global, "global", 3)?;
    let cbba = distributed(Distributed::Cbba, "cbba", 4)?;
    let drones = inst
        .followers()
        .iter()
        .map(|f| DroneRecord {
            id: f.id,
            x_m: f.pos.x,
            y_m: f.pos.y,
            speed_mps: f.speed_mps,
            flight_time_s: f.flight_time_s,
            properties: f.identity.properties.clone(),
            eligible: inst.eligible_anywhere(f.id),
        })
        .collect();
    let coalitions = inst
        .coalitions
        .iter()
        .map(|c| CoalitionRecord {
            id: c.id,
            center_x_m: c.centre.x,
            center_y_m: c.centre.y,
            overlap: c.overlap,
            required_properties: c.requirement.properties.clone(),
            slots: c
                .sectors
                .iter()
                .map(|s| SlotRecord {
                    sector: s.sector,
                    x_m: s.pos.x,
                    y_m: s.pos.y,
                })
                .collect(),
        })
        .collect();
    Ok(ScenarioRecord {
        seed,
        mission_time_s: inst.scenario.mission_time_s,
        drones,
        coalitions,
        placement_reached: inst.placement.reached(),
        methods: Methods {
            centralized,
            paper,
            auction,
            global,
            cbba,
        },
        centralized_verified: verified,
    })
}
