//! The result of an allocation: who fills which place, its checks and figures.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use super::instance::Instance;
use super::value::Score;

/// One filled place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Assigned {
    /// Coalition index.
    pub coalition: usize,
    /// Sector index.
    pub sector: usize,
    /// Follower index.
    pub drone: usize,
}

/// Filled places, sorted by coalition and sector.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Assignment(pub Vec<Assigned>);

/// Why an assignment is not a valid allocation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssignmentError {
    /// A follower holds two places.
    #[error("follower {drone} holds two places")]
    FollowerTwice {
        /// The follower.
        drone: usize,
    },
    /// A place is filled twice.
    #[error("place (coalition {coalition}, sector {sector}) is filled twice")]
    PlaceTwice {
        /// Coalition.
        coalition: usize,
        /// Sector.
        sector: usize,
    },
    /// A place or follower does not exist.
    #[error("coalition {coalition}, sector {sector} or follower {drone} does not exist")]
    Unknown {
        /// Coalition.
        coalition: usize,
        /// Sector.
        sector: usize,
        /// Follower.
        drone: usize,
    },
    /// A follower is not feasible for its coalition.
    #[error("follower {drone} is not feasible for coalition {coalition}")]
    Infeasible {
        /// Follower.
        drone: usize,
        /// Coalition.
        coalition: usize,
    },
}

impl Assignment {
    /// Build from unsorted entries.
    pub fn new(mut v: Vec<Assigned>) -> Assignment {
        v.sort();
        Assignment(v)
    }

    /// Places filled.
    pub fn filled(&self) -> usize {
        self.0.len()
    }

    /// Check that it is an allocation of `inst`: every follower at most once,
    /// every place at most once, every member feasible.
    pub fn validate(&self, inst: &Instance) -> Result<(), AssignmentError> {
        let mut drones = BTreeSet::new();
        let mut places = BTreeSet::new();
        for a in &self.0 {
            let known = a.coalition < inst.coalitions.len()
                && a.sector < inst.coalitions[a.coalition].sectors.len()
                && a.drone < inst.followers().len();
            if !known {
                return Err(AssignmentError::Unknown {
                    coalition: a.coalition,
                    sector: a.sector,
                    drone: a.drone,
                });
            }
            if !drones.insert(a.drone) {
                return Err(AssignmentError::FollowerTwice { drone: a.drone });
            }
            if !places.insert((a.coalition, a.sector)) {
                return Err(AssignmentError::PlaceTwice {
                    coalition: a.coalition,
                    sector: a.sector,
                });
            }
            if !inst.eligible(a.drone, a.coalition) {
                return Err(AssignmentError::Infeasible {
                    drone: a.drone,
                    coalition: a.coalition,
                });
            }
        }
        Ok(())
    }

    /// Total straight-line distance from the members' starts to their places.
    pub fn total_distance(&self, inst: &Instance) -> f64 {
        let places = inst.places();
        self.0
            .iter()
            .map(|a| inst.distance(a.drone, &places[inst.place_index(a.coalition, a.sector)]))
            .sum()
    }

    /// The lexicographic objective of this assignment.
    pub fn score(&self, inst: &Instance) -> Score {
        let resource_value = inst
            .coalitions
            .iter()
            .map(|c| {
                let members = self
                    .0
                    .iter()
                    .filter(|a| a.coalition == c.id)
                    .map(|a| &inst.followers()[a.drone]);
                c.requirement.resource_value(members)
            })
            .sum();
        Score {
            filled: self.filled(),
            resource_value,
            distance_m: self.total_distance(inst),
        }
    }
}
