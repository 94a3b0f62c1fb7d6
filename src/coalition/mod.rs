//! Coalition formation (paper sections III and IV): where the leaders go, what
//! each coalition needs, who may join it, and three ways to fill its places.
//!
//! - [`placement`]: greedy displacement of the leaders over the fire.
//! - [`sectors`]: the S sector points of a coalition zone.
//! - [`value`]: requirement vectors `[P_k, R_k]`, feasibility and `v(C)`.
//! - [`instance`]: one allocation problem (coalitions, places, followers).
//! - [`assignment`]: a result, its checks and its figures.
//! - [`centralized`]: the exact optimum (assignment solver, MILP).
//! - [`solver`]: the linear assignment solver (dense shortest augmenting
//!   paths with a Jonker-Volgenant start).
//! - [`protocol`]: the distributed methods as sans-IO state machines and the
//!   deterministic network that drives them.

pub mod assignment;
pub mod centralized;
pub mod evaluate;
pub mod instance;
pub mod placement;
pub mod protocol;
pub mod sectors;
pub mod solver;
pub mod summary;
pub mod value;

pub use assignment::{Assigned, Assignment};
pub use instance::{Coalition, Instance, Place};

/// The allocation methods compared by `plan` and `montecarlo`.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The optimal mapping of all followers onto all places.
    Centralized,
    /// The paper's distributed bid/response protocol, as written.
    Paper,
    /// Consensus-based bundle algorithm (Choi, Brunet and How 2009).
    Cbba,
    /// Distributed price-based auction (Bertsekas).
    Auction,
    /// Every follower tells every leader who it is; every leader solves the
    /// same global assignment and keeps its part.
    Global,
}

impl Method {
    /// All methods, in report order.
    pub const ALL: [Method; 5] = [
        Method::Centralized,
        Method::Paper,
        Method::Cbba,
        Method::Auction,
        Method::Global,
    ];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Centralized => "centralized",
            Method::Paper => "paper",
            Method::Auction => "auction",
            Method::Global => "global",
            Method::Cbba => "cbba",
        }
    }
}
