//! CBBA, the consensus-based bundle algorithm (H.-L. Choi, L. Brunet and
//! J. P. How, "Consensus-Based Decentralized Auctions for Robust Task
//! Allocation", IEEE Transactions on Robotics 25(4):912-926, 2009), as the
//! peer that multi-robot task allocation compares against.
//!
//! Agents are the followers, tasks are the places (every coalition's
//! sectors, which every drone derives from the fire report). A follower
//! takes at most one place, so each bundle holds one task and CBBA is its
//! single-assignment form CBAA (the paper's Algorithms 1 and 2):
//!
//! - Score of follower `j` for place `p`: `fill - d(j, p)` when `j` is
//!   feasible for `p`'s coalition (as in the auction: filling a place beats
//!   any saving in distance), none otherwise.
//! - Selection: a follower without a place bids on the place of best score
//!   among those where its score beats the winning bid it knows (ties: the
//!   lower follower id wins), and records itself as that place's winner.
//! - Consensus: followers broadcast their winning-bid list (winner and bid
//!   per place) to every follower in range; a receiver keeps, place by
//!   place, the higher bid, and a follower whose place was taken selects
//!   again. Scores do not change during the auction, so the winning bids
//!   only rise and the max-consensus needs no timestamps.
//!
//! Consensus runs between followers: the only frames not between followers
//! are the leaders' one proposal broadcast each that starts it. A follower
//! broadcasts its list when it changed (at most once per half
//! `retransmit_s`) and repeats it once `settle_s` after its last change,
//! against loss. A list takes `ceil(places / 40)` frames (a winner `u16` and
//! a bid `f32` per place in a 255-byte MAVLink payload), each a signed
//! MAVLink 2 frame on the air (10 header, 6 bytes a place, 2 checksum, 13
//! signature bytes); a lost list loses all its frames. A leader's start is
//! a proposal (FW_PROPOSAL, [`START_LEN`] bytes). Members need no extra frame to tell their leader: every
//! companion's FW_STATUS carries its coalition and sector. Where two
//! followers still both claim a place at the end (lists lost), the higher
//! bid keeps it.

use super::network::{LinkModel, SimNet};
use super::run::{fill_value_m, RunResult};
use super::{Addr, Span, Time, Timing};
use crate::coalition::assignment::{Assigned, Assignment};
use crate::coalition::instance::Instance;

/// Places per frame of a winning-bid list.
const PLACES_PER_FRAME: usize = 40;

/// Bytes a list frame adds to its places: header, checksum, signature.
const FRAME_OVERHEAD: usize = 10 + 2 + 13;

/// Bytes of a leader's start on the air: a signed FW_PROPOSAL with every
/// field in use (10 + 86 + 2 + 13).
pub const START_LEN: usize = 111;

/// Bytes of a winning-bid list of `places` places on the air.
fn list_len(places: usize) -> usize {
    let frames = places.div_ceil(PLACES_PER_FRAME).max(1);
    frames * FRAME_OVERHEAD + 6 * places
}

/// A CBBA frame.
#[derive(Debug, Clone)]
enum Frame {
    /// A leader's proposal: the allocation starts.
    Start,
    /// A follower's winning-bid list: per place, (winner, bid).
    Bids(Vec<Option<(u16, f64)>>),
}

/// `a` beats `b`: higher bid, then lower follower id.
fn beats(a: (u16, f64), b: Option<(u16, f64)>) -> bool {
    match b {
        None => true,
        Some(b) => a.1 > b.1 || (a.1 == b.1 && a.0 < b.0),
    }
}

struct Agent {
    id: u16,
    /// Score per place, `None` when infeasible.
    score: Vec<Option<f64>>,
    started: bool,
    winners: Vec<Option<(u16, f64)>>,
    task: Option<usize>,
    bids: u32,
    last_change: Option<Time>,
    last_sent: Option<Time>,
    /// A list to send at this time.
    send_at: Option<Time>,
    /// The reminder after the last change.
    remind_at: Option<Time>,
}

impl Agent {
    /// Bid if without a place; true when the list changed.
    fn select(&mut self) -> bool {
        if self.task.is_some() {
            return false;
        }
        let me = self.id;
        let best = self
            .score
            .iter()
            .enumerate()
            .filter_map(|(p, c)| c.map(|c| (p, c)))
            .filter(|(p, c)| beats((me, *c), self.winners[*p]))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
        let Some((p, c)) = best else {
            return false;
        };
        self.winners[p] = Some((me, c));
        self.task = Some(p);
        self.bids += 1;
        true
    }

    /// Merge a neighbour's list; true when ours changed.
    fn merge(&mut self, other: &[Option<(u16, f64)>]) -> bool {
        let mut changed = false;
        for (p, w) in other.iter().enumerate() {
            if let Some(w) = *w {
                if self.winners[p] != Some(w) && beats(w, self.winners[p]) {
                    self.winners[p] = Some(w);
                    changed = true;
                }
            }
        }
        if let Some(p) = self.task {
            if self.winners[p].map(|w| w.0) != Some(self.id) {
                self.task = None;
            }
        }
        changed
    }

    fn changed(&mut self, now: Time, timing: &Timing) {
        self.last_change = Some(now);
        let gap = Span(timing.retransmit.0 / 2);
        let at = self.last_sent.map_or(now, |t| (t + gap).max(now));
        self.send_at = Some(self.send_at.map_or(at, |s| s.min(at)));
        self.remind_at = Some(now + timing.settle);
    }

    fn wake(&self) -> Option<Time> {
        [self.send_at, self.remind_at].into_iter().flatten().min()
    }
}

/// Run CBBA on `inst` over the medium `link` with randomness from `seed`,
/// until the lists settle or `limit` passes.
pub fn run(inst: &Instance, link: LinkModel, timing: Timing, seed: u64, limit: Time) -> RunResult {
    let places = inst.places();
    let fill = fill_value_m(inst);
    let c = inst.coalitions.len();
    let frames_per_list = places.len().div_ceil(PLACES_PER_FRAME).max(1) as u64;
    let mut agents: Vec<Agent> = (0..inst.followers().len())
        .map(|j| Agent {
            id: j as u16,
            score: places
                .iter()
                .map(|p| {
                    inst.eligible(j, p.coalition)
                        .then(|| fill - inst.distance(j, p))
                })
                .collect(),
            started: false,
            winners: vec![None; places.len()],
            task: None,
            bids: 0,
            last_change: None,
            last_sent: None,
            send_at: None,
            remind_at: None,
        })
        .collect();
    let positions = inst
        .coalitions
        .iter()
        .map(|co| co.centre)
        .chain(inst.followers().iter().map(|f| f.pos))
        .collect();
    let mut net: SimNet<Frame> = SimNet::new(link, seed, positions, c);
    let mut now = Time::ZERO;
    for k in 0..c {
        net.send(k, Addr::Followers, Frame::Start, START_LEN, now);
    }
    loop {
        let wake = agents.iter().filter_map(Agent::wake).min();
        let Some(t) = wake.into_iter().chain(net.next_arrival()).min() else {
            break;
        };
        if t > limit {
            break;
        }
        now = now.max(t);
        while let Some((dest, frame)) = net.pop_due(now) {
            let Some(a) = dest.checked_sub(c).and_then(|j| agents.get_mut(j)) else {
                continue;
            };
            let mut changed = false;
            if let Frame::Bids(list) = &frame {
                changed |= a.merge(list);
            }
            if !a.started {
                a.started = true;
                changed = true;
            }
            changed |= a.select();
            if changed {
                a.changed(now, &timing);
            }
        }
        for (j, a) in agents.iter_mut().enumerate() {
            let send = a.send_at.is_some_and(|t| t <= now);
            let remind = a.remind_at.is_some_and(|t| t <= now);
            if !(send || remind) {
                continue;
            }
            if remind {
                a.remind_at = None;
            }
            a.send_at = None;
            a.last_sent = Some(now);
            let len = list_len(places.len());
            net.send(
                c + j,
                Addr::Followers,
                Frame::Bids(a.winners.clone()),
                len,
                now,
            );
            net.count_follower_frames(frames_per_list - 1);
        }
    }
    // Each follower flies to the place it believes it won; a place claimed
    // twice goes to the higher bid.
    let mut claim: Vec<Option<(u16, f64)>> = vec![None; places.len()];
    for a in &agents {
        if let Some(p) = a.task {
            let bid = (a.id, a.score[p].unwrap_or(f64::NEG_INFINITY));
            if beats(bid, claim[p]) {
                claim[p] = Some(bid);
            }
        }
    }
    let assignment = Assignment::new(
        claim
            .iter()
            .enumerate()
            .filter_map(|(p, w)| {
                w.map(|(j, _)| Assigned {
                    coalition: places[p].coalition,
                    sector: places[p].sector,
                    drone: j as usize,
                })
            })
            .collect(),
    );
    let settled = agents.iter().filter_map(|a| a.last_change).max();
    RunResult {
        assignment,
        stats: net.stats(),
        rounds: agents.iter().map(|a| a.bids).max().unwrap_or(0),
        formation_time_s: settled.unwrap_or(Time::ZERO).secs(),
        completed: agents.iter().all(|a| a.wake().is_none()),
        epsilon_m: 0.0,
    }
}
