//! The invariants every simulated mission is checked against, each a named
//! check with a message and the simulated time it failed at:
//!
//! - `time-monotonic`: the event loop's time never goes back;
//! - `no-leader-to-leader`: no negotiation frame from a leader to a leader;
//! - `forged-never-negotiates`: a flooded frame (forged, replayed,
//!   truncated) never reaches a drone's negotiation (the companion's
//!   counter of negotiation messages does not move);
//! - `one-holder-per-sector`: no place orbited by two live followers for
//!   longer than [`DOUBLE_HOLD_S`];
//! - `no-panic`: no companion, vehicle or medium panics (the mission runs
//!   under `catch_unwind`);
//! - `full-coverage-at-optimum`: without faults, every place covered and
//!   the flown assignment's distance that of the centralized optimum (not
//!   for a watch of stints, `fleet.min_stint_s`, whose members leave in
//!   turn: it is checked as with faults);
//! - `fillable-places-covered`: with faults, at the end at least as many
//!   places covered as the live, eligible followers can fill (a maximum
//!   matching of the followers no fault disabled to the places they are
//!   eligible for);
//! - `separation`: the closest approach of two airborne vehicles is at
//!   least `fleet.separation_m`.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::coalition::Instance;
use crate::drone::{Phase, Role};
use crate::fleet::report::{Tracker, STATUS_STALE_S};

/// Two followers may orbit one place this long (a replacement that arrives
/// while the member it replaces still reports).
pub const DOUBLE_HOLD_S: f64 = 10.0;

/// Relative distance gap to the optimum that still counts as equal.
pub const OPTIMUM_TOLERANCE: f64 = 5e-5;

/// One failed check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// The invariant's name.
    pub invariant: &'static str,
    /// What was seen.
    pub message: String,
    /// Simulated time, seconds.
    pub t_s: f64,
}

/// The checks of one mission as it runs.
#[derive(Debug, Default)]
pub struct Checks {
    /// What failed, in order.
    pub violations: Vec<Violation>,
    /// Since when each place has had two holders: (coalition, sector) ->
    /// (since, reported).
    double: BTreeMap<(usize, usize), (f64, bool)>,
}

impl Checks {
    fn push(&mut self, invariant: &'static str, message: String, t_s: f64) {
        // One entry per invariant and message is enough to replay it.
        if !self
            .violations
            .iter()
            .any(|v| v.invariant == invariant && v.message == message)
        {
            self.violations.push(Violation {
                invariant,
                message,
                t_s,
            });
        }
    }

    /// The loop went from `prev` to `now`.
    pub fn time(&mut self, prev: f64, now: f64) {
        if now < prev || now.is_nan() {
            self.push(
                "time-monotonic",
                format!("time went from {prev} s to {now} s"),
                prev,
            );
        }
    }

    /// Leader `sysid` sent a frame to a leader.
    pub fn leader_to_leader(&mut self, sysid: u8, now: f64) {
        self.push(
            "no-leader-to-leader",
            format!("system {sysid} sent a negotiation frame to a leader"),
            now,
        );
    }

    /// A flooded frame reached the negotiation of system `sysid`.
    pub fn forged_accepted(&mut self, sysid: u8, from: Option<u8>, now: f64) {
        let from = from.map_or("no system".to_owned(), |f| format!("system {f}"));
        self.push(
            "forged-never-negotiates",
            format!("a flooded frame (header of {from}) reached the negotiation of system {sysid}"),
            now,
        );
    }

    /// A check at the end of the mission failed.
    pub fn push_end(&mut self, invariant: &'static str, message: String, t_s: f64) {
        self.push(invariant, message, t_s);
    }

    /// A panic in the mission.
    pub fn panicked(&mut self, message: String, now: f64) {
        self.push("no-panic", message, now);
    }

    /// The tracker's view at `now`: places held by two fresh, orbiting followers.
    pub fn tick(&mut self, _inst: &Instance, tracker: &Tracker, now: f64) {
        let mut holders: BTreeMap<(usize, usize), Vec<u8>> = BTreeMap::new();
        for (&id, s) in tracker.last() {
            if s.phase != Phase::Orbiting || !matches!(s.role, Role::Follower(_)) {
                continue;
            }
            if tracker.seen(id).is_none_or(|t| now - t > STATUS_STALE_S) {
                continue;
            }
            if let (Some(c), Some(k)) = (s.coalition, s.sector) {
                holders.entry((c, k)).or_default().push(id);
            }
        }
        let mut double = std::mem::take(&mut self.double);
        double.retain(|p, _| holders.get(p).is_some_and(|h| h.len() > 1));
        for (p, h) in holders.iter().filter(|(_, h)| h.len() > 1) {
            let e = double.entry(*p).or_insert((now, false));
            if now - e.0 > DOUBLE_HOLD_S && !e.1 {
                e.1 = true;
                self.push(
                    "one-holder-per-sector",
                    format!(
                        "coalition {} sector {} orbited by systems {h:?} since {:.1} s",
                        p.0, p.1, e.0
                    ),
                    now,
                );
            }
        }
        self.double = double;
    }
}

/// Seconds within which a place whose holder was lost is held again by an
/// eligible spare, besides the spare's transit to it at its cruise speed:
/// the leader's 10 s of silence, a recruitment round (a few seconds, more
/// on a lossy channel), the spare's arming and climb.
pub const REPLACE_BOUND_S: f64 = 120.0;

/// The most places the followers `live` can fill (a maximum matching on
/// eligibility, Kuhn's augmenting paths).
pub fn fillable(inst: &Instance, live: &[usize]) -> usize {
    fillable_of(inst, live, &inst.places(), |_, _| true)
}

/// The most of `places` the followers `live` can fill, follower `j` only
/// the places `p` where `can(j, p)` (besides its eligibility).
pub fn fillable_of(
    inst: &Instance,
    live: &[usize],
    places: &[crate::coalition::instance::Place],
    can: impl Fn(usize, &crate::coalition::instance::Place) -> bool,
) -> usize {
    let mut owner: Vec<Option<usize>> = vec![None; places.len()];
    fn augment(
        inst: &Instance,
        places: &[crate::coalition::instance::Place],
        can: &dyn Fn(usize, &crate::coalition::instance::Place) -> bool,
        j: usize,
        seen: &mut [bool],
        owner: &mut [Option<usize>],
    ) -> bool {
        for (p, place) in places.iter().enumerate() {
            if seen[p] || !inst.eligible(j, place.coalition) || !can(j, place) {
                continue;
            }
            seen[p] = true;
            if owner[p].is_none_or(|o| augment(inst, places, can, o, seen, owner)) {
                owner[p] = Some(j);
                return true;
            }
        }
        false
    }
    let mut n = 0;
    for &j in live {
        let mut seen = vec![false; places.len()];
        if augment(inst, places, &can, j, &mut seen, &mut owner) {
            n += 1;
        }
    }
    n
}
