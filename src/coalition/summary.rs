//! Figures over many scenarios: how far each method is from the optimum.

use serde::{Deserialize, Serialize};

use super::evaluate::ScenarioRecord;
use super::Method;

/// Figures of one method over all scenarios.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MethodSummary {
    /// Method name.
    pub method: String,
    /// Mean total distance per scenario, metres.
    pub mean_total_distance_m: f64,
    /// Mean distance per filled place, metres.
    pub mean_member_distance_m: f64,
    /// (mean distance - mean optimal distance) / mean optimal distance, percent.
    pub gap_of_means_pct: f64,
    /// Mean over scenarios of the per-scenario gap, percent (scenarios where
    /// the method filled as many places as the optimum).
    pub mean_gap_pct: f64,
    /// Worst per-scenario gap, percent.
    pub worst_gap_pct: f64,
    /// Seed of the worst scenario.
    pub worst_seed: u64,
    /// Scenarios where the method filled as many places as the optimum.
    pub same_filled_scenarios: usize,
    /// Places left empty over all scenarios.
    pub empty_places: usize,
    /// Places filled over all scenarios.
    pub filled_places: usize,
    /// Mean swarm frames per follower per scenario.
    pub messages_per_follower: f64,
    /// Frames from a leader to a leader, all scenarios.
    pub leader_to_leader_messages: u64,
    /// Mean bid rounds (largest of the leaders).
    pub mean_rounds: f64,
    /// Most bid rounds in one scenario.
    pub max_rounds: u32,
    /// Mean virtual formation time, seconds.
    pub mean_formation_time_s: f64,
    /// Scenarios where some leader did not finish.
    pub incomplete_scenarios: usize,
}

/// Figures of every method.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Scenarios.
    pub runs: usize,
    /// Scenarios in which the assignment solver and the MILP agreed.
    pub centralized_verified: usize,
    /// Scenarios whose placement reached the target overlap.
    pub placement_reached: usize,
    /// Per method, in report order.
    pub methods: Vec<MethodSummary>,
}

impl Summary {
    /// Summarise `records`.
    pub fn of(records: &[ScenarioRecord]) -> Summary {
        let runs = records.len().max(1) as f64;
        let methods = Method::ALL
            .iter()
            .map(|&m| {
                let mut s = MethodSummary {
                    method: m.name().to_owned(),
                    mean_total_distance_m: 0.0,
                    mean_member_distance_m: 0.0,
                    gap_of_means_pct: 0.0,
                    mean_gap_pct: 0.0,
                    worst_gap_pct: 0.0,
                    worst_seed: records.first().map(|r| r.seed).unwrap_or(0),
                    same_filled_scenarios: 0,
                    empty_places: 0,
                    filled_places: 0,
                    messages_per_follower: 0.0,
                    leader_to_leader_messages: 0,
                    mean_rounds: 0.0,
                    max_rounds: 0,
                    mean_formation_time_s: 0.0,
                    incomplete_scenarios: 0,
                };
                let (mut sum_d, mut sum_c, mut gaps) = (0.0, 0.0, Vec::new());
                for r in records {
                    let rec = r.methods.get(m);
                    let opt = &r.methods.centralized;
                    let places: usize = r.coalitions.iter().map(|c| c.slots.len()).sum();
                    sum_d += rec.total_distance_m;
                    sum_c += opt.total_distance_m;
                    s.filled_places += rec.filled;
                    s.empty_places += places - rec.filled;
                    s.messages_per_follower += rec.messages as f64 / r.drones.len().max(1) as f64;
                    s.leader_to_leader_messages += rec.leader_to_leader_messages;
                    s.mean_rounds += rec.rounds as f64;
                    s.max_rounds = s.max_rounds.max(rec.rounds);
                    s.mean_formation_time_s += rec.formation_time_s;
                    s.incomplete_scenarios += usize::from(!rec.completed);
                    if rec.filled == opt.filled {
                        s.same_filled_scenarios += 1;
                        let gap = if opt.total_distance_m > 0.0 {
                            (rec.total_distance_m - opt.total_distance_m) / opt.total_distance_m
                                * 100.0
                        } else {
                            0.0
                        };
                        if gaps.is_empty() || gap > s.worst_gap_pct {
                            s.worst_gap_pct = gap;
                            s.worst_seed = r.seed;
                        }
                        gaps.push(gap);
                    }
                }
                s.mean_total_distance_m = sum_d / runs;
                s.mean_member_distance_m = sum_d / s.filled_places.max(1) as f64;
                s.gap_of_means_pct = if sum_c > 0.0 {
                    (sum_d - sum_c) / sum_c * 100.0
                } else {
                    0.0
                };
                s.mean_gap_pct = gaps.iter().sum::<f64>() / gaps.len().max(1) as f64;
                s.messages_per_follower /= runs;
                s.mean_rounds /= runs;
                s.mean_formation_time_s /= runs;
                s
            })
            .collect();
        Summary {
            runs: records.len(),
            centralized_verified: records.iter().filter(|r| r.centralized_verified).count(),
            placement_reached: records.iter().filter(|r| r.placement_reached).count(),
            methods,
        }
    }

    /// The figures of `m`.
    pub fn get(&self, m: Method) -> &MethodSummary {
        &self.methods[Method::ALL
            .iter()
            .position(|x| *x == m)
            .expect("every method is summarised")]
    }
}
