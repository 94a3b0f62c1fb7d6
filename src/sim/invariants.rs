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
//!   turn, a mission flown for a duration, or one in which a member left
//!   its place for home before the end, down to its reserve: it is
//!   checked as with faults);
//! - `fillable-places-covered`: with faults, at the end at least as many
//!   places covered as the live, eligible followers can fill (a maximum
//!   matching of the followers no fault disabled to the places they are
//!   eligible for);
//! - `separation`: the closest approach of two airborne vehicles is at
//!   least `fleet.separation_m`;
//! - `battery-reserve`: no airborne vehicle (above
//!   [`crate::model::separation::AIRBORNE_M`] over its home) reports less
//!   charge than `fleet.return_reserve` of a full battery, unless an
//!   injected fault drained it or took it out of its companion's hands
//!   (battery drain, GPS lost, its vehicle or companion dead:
//!   [`crate::sim::SimFault::disables`]).

use std::collections::{BTreeMap, BTreeSet};

use mavlink::dialects::ardupilotmega::MavMessage;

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
    /// The battery reserve every vehicle keeps in the air.
    reserve: Reserve,
}

/// What `battery-reserve` watches: each vehicle's reported charge and
/// height, as its telemetry says.
#[derive(Debug, Default)]
struct Reserve {
    /// `fleet.return_reserve`, percent; none: not watched.
    pct: Option<f64>,
    /// Systems a fault exempts.
    exempt: BTreeSet<u8>,
    /// Last reported charge, percent, by system.
    charge: BTreeMap<u8, f64>,
    /// Airborne at the last position report, by system.
    airborne: BTreeMap<u8, bool>,
    /// Systems already reported.
    reported: BTreeSet<u8>,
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

    /// Watch `battery-reserve`: every airborne vehicle keeps `reserve` (a
    /// fraction of a full battery), but the systems in `exempt`.
    pub fn watch_reserve(&mut self, reserve: f64, exempt: impl IntoIterator<Item = u8>) {
        self.reserve.pct = Some(reserve * 100.0);
        self.reserve.exempt = exempt.into_iter().collect();
    }

    /// A frame of system `sysid`'s autopilot at `now`: its charge
    /// (BATTERY_STATUS, SYS_STATUS) and height (GLOBAL_POSITION_INT).
    pub fn vehicle_frame(&mut self, sysid: u8, msg: &MavMessage, now: f64) {
        let r = &mut self.reserve;
        let Some(min) = r.pct.filter(|_| !r.exempt.contains(&sysid)) else {
            return;
        };
        match msg {
            MavMessage::BATTERY_STATUS(b) if b.id == 0 && b.battery_remaining >= 0 => {
                r.charge.insert(sysid, b.battery_remaining as f64);
            }
            MavMessage::SYS_STATUS(s) if s.battery_remaining >= 0 => {
                r.charge.insert(sysid, s.battery_remaining as f64);
            }
            MavMessage::GLOBAL_POSITION_INT(p) => {
                let up = p.relative_alt as f64 * 1e-3 > crate::model::separation::AIRBORNE_M;
                r.airborne.insert(sysid, up);
            }
            _ => return,
        }
        let (Some(&pct), Some(true)) = (r.charge.get(&sysid), r.airborne.get(&sysid).copied())
        else {
            return;
        };
        // The report is a whole percent: below by more than its rounding.
        if pct + 0.5 < min && r.reported.insert(sysid) {
            self.push(
                "battery-reserve",
                format!(
                    "system {sysid} airborne at {pct:.0} % of its battery, below fleet.return_reserve ({min:.0} %)"
                ),
                now,
            );
        }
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
