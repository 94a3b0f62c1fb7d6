//! The distributed methods as sans-IO state machines, in the style of
//! quinn-proto: a machine is fed `handle(msg, now)` and `handle_timeout(now)`
//! and drained with `poll_transmit()`; `poll_timeout()` says when it next
//! wants to be woken. No clock, no socket, no global RNG: the same machines run
//! in the Monte Carlo loop over [`network::SimNet`] and, later, inside the
//! per-drone companion over MAVLink.
//!
//! Leaders only ever address followers (unicast or the follower broadcast);
//! followers answer the leader that asked, or tell every leader at once who
//! they are (the leader broadcast). No message goes from a leader to a
//! leader, and [`network::SimNet`] counts any that would.

pub mod auction_follower;
pub mod auction_leader;
pub mod cbba;
pub mod global_leader;
pub mod leader_base;
pub mod messages;
pub mod network;
pub mod paper_follower;
pub mod paper_leader;
pub mod requests;
pub mod run;

use std::collections::VecDeque;
use std::ops::Add;

use serde::{Deserialize, Serialize};

pub use messages::Message;

use crate::model::mission::ProtocolSection;

/// Virtual time in microseconds since the start of the negotiation.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Time(pub u64);

impl Time {
    /// Zero.
    pub const ZERO: Time = Time(0);

    /// From seconds.
    pub fn from_secs(s: f64) -> Time {
        Time((s.max(0.0) * 1e6).round() as u64)
    }

    /// As seconds.
    pub fn secs(self) -> f64 {
        self.0 as f64 / 1e6
    }
}

/// A span of virtual time, microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct Span(pub u64);

impl Span {
    /// From seconds.
    pub fn from_secs(s: f64) -> Span {
        Span((s.max(0.0) * 1e6).round() as u64)
    }
}

impl Add<Span> for Time {
    type Output = Time;
    fn add(self, d: Span) -> Time {
        Time(self.0.saturating_add(d.0))
    }
}

/// Where a frame goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Addr {
    /// One leader (by coalition index).
    Leader(u16),
    /// One follower (by fleet index).
    Follower(u16),
    /// Every follower within radio range.
    Followers,
    /// Every leader within radio range (a follower's identity broadcast).
    Leaders,
}

/// The `leader` field of a follower's identity broadcast to every leader.
pub const ALL_LEADERS: u16 = u16::MAX;

/// A frame a machine wants sent.
#[derive(Debug, Clone, PartialEq)]
pub struct Transmit {
    /// Destination.
    pub to: Addr,
    /// Payload.
    pub msg: Message,
}

/// The surface every negotiation machine offers its driver.
pub trait Machine {
    /// A frame arrived.
    fn handle(&mut self, msg: &Message, now: Time);
    /// The time from [`Machine::poll_timeout`] has come.
    fn handle_timeout(&mut self, now: Time);
    /// Next frame to send, if any.
    fn poll_transmit(&mut self) -> Option<Transmit>;
    /// When the machine next wants [`Machine::handle_timeout`].
    fn poll_timeout(&self) -> Option<Time>;
}

/// What a leader ends with.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LeaderOutcome {
    /// Coalition index.
    pub coalition: usize,
    /// Confirmed members as (sector, follower).
    pub members: Vec<(usize, usize)>,
    /// True once the leader stopped negotiating.
    pub done: bool,
    /// Bid rounds the leader ran.
    pub rounds: u32,
    /// When it finished.
    pub finished_at: Option<Time>,
    /// The largest bid increment epsilon it used, metres (0 without
    /// prices): an auction leader is within its places times this of the
    /// optimum.
    pub epsilon_m: f64,
}

/// A leader machine.
pub trait Leader: Machine {
    /// Its result so far.
    fn outcome(&self) -> LeaderOutcome;
    /// True once it stopped negotiating.
    fn is_done(&self) -> bool;
}

/// Timing and precision of the machines, in virtual time.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    /// Response window after the first proposal.
    pub response_window: Span,
    /// Proposal repetition while collecting responses.
    pub proposal_every: Span,
    /// Proposal repetition once bidding (fresh candidates and price quotes).
    pub proposal_refresh: Span,
    /// Bid collection window of a paper follower.
    pub bid_window: Span,
    /// Retransmission timeout.
    pub retransmit: Span,
    /// Retransmissions before giving a peer up.
    pub max_retries: u32,
    /// Quiet time before an auction leader commits its members.
    pub settle: Span,
    /// Final auction bid increment, metres.
    pub epsilon_m: f64,
}

impl Timing {
    /// From the mission's `[protocol]` section.
    pub fn from_section(p: &ProtocolSection) -> Timing {
        Timing {
            response_window: Span::from_secs(p.response_window_s),
            proposal_every: Span::from_secs(p.response_window_s / 4.0),
            proposal_refresh: Span::from_secs(p.settle_s),
            bid_window: Span::from_secs(p.bid_window_s),
            retransmit: Span::from_secs(p.retransmit_s),
            max_retries: p.max_retries,
            settle: Span::from_secs(p.settle_s),
            epsilon_m: p.auction_epsilon_m,
        }
    }
}

/// A queue of frames to send, shared by all machines.
#[derive(Debug, Default)]
pub struct Outbox(VecDeque<Transmit>);

impl Outbox {
    /// Queue a frame.
    pub fn send(&mut self, to: Addr, msg: Message) {
        self.0.push_back(Transmit { to, msg });
    }

    /// Next frame.
    pub fn pop(&mut self) -> Option<Transmit> {
        self.0.pop_front()
    }
}
