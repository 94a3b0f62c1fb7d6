//! What every leader machine does the same way: announce the coalition,
//! collect the followers' responses, and hand out the final sectors.

use std::collections::BTreeMap;

use super::messages::{pack, unpack, Assign, Proposal, Response};
use super::requests::Requests;
use super::{Addr, Message, Outbox, Time, Timing, ALL_LEADERS};
use crate::coalition::instance::Coalition;
use crate::model::Vec2;

/// What a leader knows of a follower from its last response.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Position.
    pub pos: Vec2,
    /// Cruise speed, m/s.
    pub speed_mps: f64,
    /// Remaining flight time, s.
    pub flight_time_s: f64,
    /// Extra resources.
    pub resources: Vec<f64>,
    /// Feasible for this coalition (properties and reach).
    pub eligible: bool,
    /// Last known price.
    pub price: f64,
}

/// The shared part of a leader.
#[derive(Debug)]
pub struct LeaderBase {
    /// Coalition index, also the leader's address.
    pub id: u16,
    /// The coalition it forms.
    pub co: Coalition,
    /// Orbit radius handed to members.
    pub orbit_radius_m: f64,
    /// Timing.
    pub timing: Timing,
    /// Frames to send.
    pub out: Outbox,
    /// Unanswered requests.
    pub requests: Requests,
    /// Followers that responded.
    pub candidates: BTreeMap<u16, Candidate>,
    /// Next proposal broadcast.
    pub next_proposal: Option<Time>,
    /// End of the response window.
    pub collect_until: Time,
    /// Bid rounds run.
    pub rounds: u32,
    /// When it finished.
    pub finished_at: Option<Time>,
}

impl LeaderBase {
    /// A leader that proposes at `start`.
    pub fn new(co: Coalition, orbit_radius_m: f64, timing: Timing, start: Time) -> LeaderBase {
        LeaderBase {
            id: co.id as u16,
            co,
            orbit_radius_m,
            timing,
            out: Outbox::default(),
            requests: Requests::new(timing.retransmit, timing.max_retries),
            candidates: BTreeMap::new(),
            next_proposal: Some(start),
            collect_until: start + timing.response_window,
            rounds: 0,
            finished_at: None,
        }
    }

    /// Number of places.
    pub fn sectors(&self) -> usize {
        self.co.sectors.len()
    }

    /// Sector point of `sector`.
    pub fn slot(&self, sector: usize) -> Vec2 {
        self.co.sectors[sector].pos
    }

    /// Broadcast the proposal if it is time; schedule the next one.
    pub fn maybe_propose(&mut self, now: Time) {
        let Some(at) = self.next_proposal else { return };
        if at > now {
            return;
        }
        let p = self.proposal();
        self.out.send(Addr::Followers, Message::Proposal(p));
        let every = if now < self.collect_until {
            self.timing.proposal_every
        } else {
            self.timing.proposal_refresh
        };
        self.next_proposal = Some(now + every);
    }

    /// The coalition's proposal.
    pub fn proposal(&self) -> Proposal {
        let r = &self.co.requirement;
        Proposal {
            leader: self.id,
            sectors: self.co.sectors.len() as u8,
            priority: self.co.priority,
            centre_x_m: self.co.centre.x as f32,
            centre_y_m: self.co.centre.y as f32,
            radius_m: self.co.radius_m as f32,
            mission_time_s: r.on_station_s() as f32,
            required_properties: pack(&r.properties),
            required_resources: pack(&r.resources),
        }
    }

    /// Stop proposing (formation finished).
    pub fn finish(&mut self, now: Time) {
        self.next_proposal = None;
        self.finished_at.get_or_insert(now);
    }

    /// Record a response (to this leader or to every leader). Returns true
    /// when it is new or changed.
    pub fn on_response(&mut self, r: &Response) -> bool {
        if r.leader != self.id && r.leader != ALL_LEADERS {
            return false;
        }
        let req = &self.co.requirement;
        let pos = Vec2::new(r.x_m as f64, r.y_m as f64);
        let properties = unpack(&r.properties, req.properties.len());
        let eligible = req.properties_met(&properties)
            && req.reachable(
                pos,
                r.speed_mps as f64,
                r.flight_time_s as f64,
                self.co.centre,
            );
        let c = Candidate {
            pos,
            speed_mps: r.speed_mps as f64,
            flight_time_s: r.flight_time_s as f64,
            resources: unpack(&r.resources, req.resources.len()),
            eligible,
            // Prices only rise; a response may be older than a later answer.
            price: self
                .candidates
                .get(&r.follower)
                .map_or(r.price, |c| c.price.max(r.price)),
        };
        let changed = self.candidates.get(&r.follower) != Some(&c);
        self.candidates.insert(r.follower, c);
        changed
    }

    /// Distance from a candidate's position to sector `sector`.
    pub fn distance(&self, follower: u16, sector: usize) -> f64 {
        (self.slot(sector) - self.candidates[&follower].pos).norm()
    }

    /// Send the final assignment of `follower` to `sector`.
    pub fn send_assign(&mut self, follower: u16, sector: usize, now: Time) -> u16 {
        let seq = self.requests.next_seq();
        let p = self.slot(sector);
        let msg = Message::Assign(Assign {
            leader: self.id,
            follower,
            seq,
            sector: sector as u8,
            x_m: p.x as f32,
            y_m: p.y as f32,
            orbit_radius_m: self.orbit_radius_m as f32,
        });
        self.requests
            .send(seq, Addr::Follower(follower), msg, now, &mut self.out);
        seq
    }

    /// Earliest of the base's own timers.
    pub fn poll_timeout(&self) -> Option<Time> {
        [self.next_proposal, self.requests.next_deadline()]
            .into_iter()
            .flatten()
            .min()
    }
}

/// Best injective map of `members` onto sectors for `cost(member, sector)`:
/// all `S!` permutations for up to 7 sectors (the paper), the assignment
/// solver beyond. Returns (member index, sector) pairs.
pub fn best_sectors(
    members: usize,
    sectors: usize,
    cost: impl Fn(usize, usize) -> f64,
) -> Vec<(usize, usize)> {
    if members == 0 {
        return Vec::new();
    }
    if sectors <= 7 {
        let mut perm: Vec<usize> = (0..sectors).collect();
        let mut best = (f64::INFINITY, perm.clone());
        permute(&mut perm, 0, &mut |p| {
            let c: f64 = (0..members).map(|m| cost(m, p[m])).sum();
            if c < best.0 {
                best = (c, p.to_vec());
            }
        });
        return (0..members).map(|m| (m, best.1[m])).collect();
    }
    let matrix: Vec<f64> = (0..members)
        .flat_map(|m| (0..sectors).map(move |s| (m, s)))
        .map(|(m, s)| cost(m, s))
        .collect();
    crate::coalition::solver::solve(members, sectors, &matrix).expect("finite costs")
}

fn permute(v: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
    if k == v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permute(v, k + 1, f);
        v.swap(k, i);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_and_solver_agree() {
        let cost =
            |m: usize, s: usize| ((m * 7 + s * 13) % 11) as f64 + (m as f64 - s as f64).abs();
        for (members, sectors) in [(3, 3), (2, 5), (4, 6)] {
            let a = best_sectors(members, sectors, cost);
            let total: f64 = a.iter().map(|(m, s)| cost(*m, *s)).sum();
            let matrix: Vec<f64> = (0..members)
                .flat_map(|m| (0..sectors).map(move |s| cost(m, s)))
                .collect();
            let best = lsap::get_assigned_cost(members, sectors, &matrix, false).unwrap();
            assert!((total - best).abs() < 1e-9);
        }
    }
}
