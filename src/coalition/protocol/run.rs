//! Run one distributed method on an instance: build a leader machine per
//! coalition and a follower machine per drone, connect them over
//! [`SimNet`], drive to the end in virtual time and collect the result.

use serde::{Deserialize, Serialize};

use super::auction_follower::AuctionFollower;
use super::auction_leader::{AuctionLeader, FillValue};
use super::global_leader::GlobalLeader;
use super::network::{Harness, LinkModel, NetStats, SimNet};
use super::paper_follower::PaperFollower;
use super::paper_leader::PaperLeader;
use super::{Leader, Machine, Time, Timing};
use crate::coalition::assignment::{Assigned, Assignment};
use crate::coalition::instance::Instance;

/// Which distributed method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distributed {
    /// The paper's bids and yes/no answers.
    Paper,
    /// The price-based auction.
    Auction,
    /// Every leader solves the same global assignment.
    Global,
    /// The consensus-based bundle algorithm, between followers.
    Cbba,
}

/// How to run it.
#[derive(Debug, Clone, Copy)]
pub struct RunConfig {
    /// The medium.
    pub link: LinkModel,
    /// Protocol timing.
    pub timing: Timing,
    /// Seed of the medium's randomness.
    pub seed: u64,
    /// Virtual-time limit.
    pub limit: Time,
}

/// What a run produced.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunResult {
    /// Confirmed members.
    pub assignment: Assignment,
    /// Network counters.
    pub stats: NetStats,
    /// Most bid rounds of any leader.
    pub rounds: u32,
    /// Virtual time when the last leader finished, seconds.
    pub formation_time_s: f64,
    /// True when every leader finished within the limit.
    pub completed: bool,
    /// The largest bid increment epsilon a leader used, metres (0 without
    /// prices).
    #[serde(default)]
    pub epsilon_m: f64,
}

/// Value of a filled place in the auction, `(places + 1)` field diagonals:
/// more than any total distance, by one diagonal.
pub fn fill_value_m(inst: &Instance) -> f64 {
    fill_value(inst).value_m
}

/// The auction's fill value and its largest bid increment: half a diagonal
/// over the places, so that the increments of every place together (the
/// auction's distance from the optimum) stay below the diagonal by which
/// one more filled place outweighs any total distance.
pub fn fill_value(inst: &Instance) -> FillValue {
    let diag = inst.scenario.field_m * std::f64::consts::SQRT_2;
    let places = inst.places().len().max(1) as f64;
    FillValue {
        value_m: (places + 1.0) * diag,
        max_step_m: diag / (2.0 * places),
    }
}

/// Run `method` on `inst`.
pub fn run(inst: &Instance, method: Distributed, cfg: &RunConfig) -> RunResult {
    let start = Time::ZERO;
    let orbit = inst.orbit_radius_m;
    let fill = fill_value(inst);
    let fleet: Vec<u16> = (0..inst.followers().len() as u16).collect();
    let co = inst.coalitions.iter();
    let fo = inst.followers().iter();
    let t = cfg.timing;
    type Machines = (Vec<Box<dyn Leader>>, Vec<Box<dyn Machine>>);
    let (leaders, followers): Machines = match method {
        Distributed::Cbba => {
            return super::cbba::run(inst, cfg.link, cfg.timing, cfg.seed, cfg.limit)
        }
        Distributed::Paper => (
            co.map(|c| -> Box<dyn Leader> {
                Box::new(PaperLeader::new(c.clone(), orbit, t, start))
            })
            .collect(),
            fo.map(|f| -> Box<dyn Machine> { Box::new(PaperFollower::new(f.clone(), t)) })
                .collect(),
        ),
        Distributed::Auction => (
            co.map(|c| -> Box<dyn Leader> {
                Box::new(AuctionLeader::new(c.clone(), orbit, t, start, fill))
            })
            .collect(),
            fo.map(|f| -> Box<dyn Machine> { Box::new(AuctionFollower::new(f.clone(), t)) })
                .collect(),
        ),
        Distributed::Global => (
            co.map(|c| -> Box<dyn Leader> {
                Box::new(GlobalLeader::new(
                    inst.coalitions.clone(),
                    c.id,
                    fleet.clone(),
                    orbit,
                    t,
                    start,
                ))
            })
            .collect(),
            fo.map(|f| -> Box<dyn Machine> { Box::new(AuctionFollower::announcing(f.clone(), t)) })
                .collect(),
        ),
    };
    let positions = inst
        .coalitions
        .iter()
        .map(|c| c.centre)
        .chain(inst.followers().iter().map(|f| f.pos))
        .collect();
    let net = SimNet::new(cfg.link, cfg.seed, positions, inst.coalitions.len());
    let mut h = Harness::new(leaders, followers, net, start);
    h.drive(cfg.limit);
    let outcomes: Vec<_> = h.leaders.iter().map(|l| l.outcome()).collect();
    let assignment = Assignment::new(
        outcomes
            .iter()
            .flat_map(|o| {
                o.members.iter().map(move |(s, j)| Assigned {
                    coalition: o.coalition,
                    sector: *s,
                    drone: *j,
                })
            })
            .collect(),
    );
    RunResult {
        assignment,
        stats: h.net.stats(),
        rounds: outcomes.iter().map(|o| o.rounds).max().unwrap_or(0),
        formation_time_s: outcomes
            .iter()
            .filter_map(|o| o.finished_at)
            .max()
            .unwrap_or(h.now)
            .secs(),
        completed: outcomes.iter().all(|o| o.done),
        epsilon_m: outcomes.iter().map(|o| o.epsilon_m).fold(0.0, f64::max),
    }
}
