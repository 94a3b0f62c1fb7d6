//! The negotiation messages. Each is laid out as the MAVLink message it becomes
//! on the swarm link (see docs/protocol.md): fixed-size numeric fields, node
//! ids instead of names, `f32` positions in the local frame, `f64` prices.

use crate::model::mission::{MAX_PROPERTIES, MAX_RESOURCES};

/// A leader's call for members, broadcast to the followers in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proposal {
    /// Sending leader (coalition index).
    pub leader: u16,
    /// Number of sectors (places) in the coalition.
    pub sectors: u8,
    /// Region priority, percent of the zone on fire.
    pub priority: u8,
    /// Coalition centre, local east metres.
    pub centre_x_m: f32,
    /// Coalition centre, local north metres.
    pub centre_y_m: f32,
    /// Zone radius, metres.
    pub radius_m: f32,
    /// Time on station, seconds.
    pub mission_time_s: f32,
    /// `P_k` (unused entries 0).
    pub required_properties: [f32; MAX_PROPERTIES],
    /// `R_k` of the extra resources (unused entries 0).
    pub required_resources: [f32; MAX_RESOURCES],
}

/// A follower's answer to a proposal: its identity, position and price.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// Sending follower.
    pub follower: u16,
    /// The leader it answers.
    pub leader: u16,
    /// Position, local east metres.
    pub x_m: f32,
    /// Position, local north metres.
    pub y_m: f32,
    /// Cruise speed, m/s.
    pub speed_mps: f32,
    /// Remaining flight time, seconds.
    pub flight_time_s: f32,
    /// Properties p.
    pub properties: [f32; MAX_PROPERTIES],
    /// Extra resources r.
    pub resources: [f32; MAX_RESOURCES],
    /// Current auction price (0 in the paper method).
    pub price: f64,
}

/// A leader's request that a follower join (for a sector, at a price).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bid {
    /// Bidding leader.
    pub leader: u16,
    /// Target follower.
    pub follower: u16,
    /// Request number, echoed in the answer.
    pub seq: u16,
    /// The sector the bid is for.
    pub sector: u8,
    /// Offered price (auction); 0 in the paper method.
    pub amount: f64,
}

/// A follower's yes or no to a bid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer {
    /// Answering follower.
    pub follower: u16,
    /// The leader that asked.
    pub leader: u16,
    /// The request answered.
    pub seq: u16,
    /// Yes or no.
    pub accept: bool,
    /// The follower's price after the request (infinite once committed elsewhere).
    pub price: f64,
}

/// A follower tells a leader it was outbid for one of its sectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outbid {
    /// The follower.
    pub follower: u16,
    /// The leader that lost it.
    pub leader: u16,
    /// Request number (the follower's), echoed in the acknowledgement.
    pub seq: u16,
    /// The sector it held.
    pub sector: u8,
    /// The new price.
    pub price: f64,
}

/// A leader confirms it heard an [`Outbid`] (the follower repeats it until then).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutbidAck {
    /// The leader.
    pub leader: u16,
    /// The follower.
    pub follower: u16,
    /// The follower's request number.
    pub seq: u16,
}

/// A leader's final instruction: fly to this sector point and orbit it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assign {
    /// The leader.
    pub leader: u16,
    /// The member.
    pub follower: u16,
    /// Request number.
    pub seq: u16,
    /// Sector index.
    pub sector: u8,
    /// Sector point, local east metres.
    pub x_m: f32,
    /// Sector point, local north metres.
    pub y_m: f32,
    /// Clockwise orbit radius, metres.
    pub orbit_radius_m: f32,
}

/// A member's confirmation (or refusal) of an assignment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssignAck {
    /// The member.
    pub follower: u16,
    /// The leader.
    pub leader: u16,
    /// The request answered.
    pub seq: u16,
    /// Sector acknowledged.
    pub sector: u8,
    /// True when the member commits.
    pub accept: bool,
    /// The follower's price.
    pub price: f64,
}

/// Every negotiation message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    /// Leader -> followers.
    Proposal(Proposal),
    /// Follower -> leader.
    Response(Response),
    /// Leader -> follower.
    Bid(Bid),
    /// Follower -> leader.
    Answer(Answer),
    /// Follower -> leader.
    Outbid(Outbid),
    /// Leader -> follower.
    OutbidAck(OutbidAck),
    /// Leader -> follower.
    Assign(Assign),
    /// Follower -> leader.
    AssignAck(AssignAck),
}

/// Pack a vector into a fixed-size field (extra entries are dropped by
/// mission validation before they get here).
pub fn pack<const N: usize>(v: &[f64]) -> [f32; N] {
    let mut a = [0.0f32; N];
    for (slot, x) in a.iter_mut().zip(v) {
        *slot = *x as f32;
    }
    a
}

/// Unpack the first `n` entries of a fixed-size field.
pub fn unpack<const N: usize>(a: &[f32; N], n: usize) -> Vec<f64> {
    a.iter().take(n).map(|x| *x as f64).collect()
}
