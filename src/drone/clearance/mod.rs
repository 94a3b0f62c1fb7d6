//! Clearance: separation by construction. No vehicle starts a move until
//! the air space the whole move needs, to where it rests again, is clear
//! of the air space every other vehicle holds or has asked for; a vehicle
//! that waits keeps doing what it was already cleared for (on the ground,
//! a hover, its orbit), which lies inside what it holds.
//!
//! Each companion sits between its drone's intents and its autopilot
//! adapter: every intent that moves the vehicle becomes a
//! [`Reservation`] ([`path`]), asked for in the drone's FW_STATUS
//! (`pending`) and flown only once cleared; the reservation it flies is
//! in every FW_STATUS too (`held`), less the legs it has flown. The rule,
//! for a drone `x` whose request `P` has been out since `since`:
//!
//! 1. `x` needs, from every other drone it has heard, a status that left
//!    it after `since` (received [`FRESH_AFTER_S`] after it: the swarm
//!    channel holds no frame longer than its 1 s queue), except from one
//!    silent for [`SILENT_S`] (out of radio range, or gone: what it last
//!    held still counts, rule 2). A drone on the ground that asks for
//!    nothing is no exception: it may have asked since its last status,
//!    and two that each took the other for idle would both go.
//! 2. `P` must be clear of what every other drone holds, as last heard.
//! 3. A request `Q` of another drone `y` that conflicts with `P`: when `Q`
//!    also conflicts with what `x` holds, `y` cannot move before `x`, and
//!    `x` goes on; otherwise the request that climbs higher goes first (a
//!    stack is filled from the top: the next climbs under it), of two as
//!    high the lower system id: `x` withdraws its request while `y`'s is
//!    out (and asks again afterwards, with a new `since`), or `x` waits
//!    until `y` has withdrawn. A detour ([`Clearance::with_detours`]) is a
//!    new request, with a new `since`.
//! 4. `P` is frozen from its first status to its clearance: it is
//!    reckoned from where the vehicle rests (a hover point, the centre of
//!    its circle, its pad), so a drone still on its way asks only once it
//!    has arrived.
//!
//! Why two drones never hold reservations that conflict: say `y` was
//! cleared for `P_y` at `t_y` and `x` for `P_x` at `t_x >= t_y`. `x` had
//! a status of `y` that left after `since_x`. If it left after `t_y` it
//! showed `P_y` (or the part of it `y` had still to fly, which holds all
//! that `y` will fly), and `x` would have waited (rule 2). If it left
//! before `t_y` and after `since_y`, it showed the request `P_y`, frozen
//! (rule 4), and `x` would have waited or withdrawn, unless `P_y`
//! conflicted with what `x` held, in which case `y` could not have been
//! cleared before `x` moved (rule 2 on `y`'s side). If it left before
//! `since_y`, then `y` needed a status of `x` that left after `since_y`,
//! after `since_x`, while `x` asked for `P_x`, and `y` would have waited or
//! withdrawn (rule 3), or `P_x` conflicted with what `y` held, and `x`
//! could not have been cleared (rule 2). A vehicle inside reservations
//! that do not conflict is a separation from every other
//! ([`shape`]). What it assumes: every drone hears every other within
//! [`SILENT_S`] while both fly, and every vehicle stays within its
//! reservation's slack (its autopilot flies what it was told). Outside the
//! construction, as faults: a failsafe an autopilot takes on its own, and
//! a vehicle whose companion no longer hears it (its drone reports FAILED
//! and holds nothing, and the others stop counting it: a vehicle that
//! went silent has crashed or is flying its own failsafe home).
//!
//! docs/separation.md gives the whole argument with the figures.

pub mod path;
pub mod shape;

use std::collections::BTreeMap;

pub use shape::{Point, Reservation};

use crate::autopilot::Intent;

/// A status counts as sent after a request once it arrives this long
/// after it, seconds: the swarm channel's 1 s queue and its latency.
pub const FRESH_AFTER_S: f64 = 1.5;

/// A drone not heard for this long no longer holds up a request, seconds
/// (what it last held still does).
pub const SILENT_S: f64 = 30.0;

/// What an airborne drone that reported no reservation may fly through:
/// a disc this wide around where it was, metres (a companion restarted in
/// the air).
pub const UNRESERVED_SLACK_M: f64 = 50.0;

/// How often a waiting request is looked at besides the statuses that
/// come in, seconds.
pub const LOOK_EVERY_S: f64 = 0.5;

/// How long a go-to waits on what another drone holds before it looks
/// for a detour at another height, seconds.
pub const DETOUR_AFTER_S: f64 = 5.0;

/// How far a blocked return may first fly towards home in its band,
/// metres, nearest first ([`path::detour`]).
pub const RETURN_DETOURS_M: [f64; 3] = [100.0, 200.0, 400.0];

/// A leg counts as flown once the vehicle is this close to its end, metres.
pub const LEG_DONE_M: f64 = 3.0;

/// The highest point of a reservation, decimetres above home, as
/// FW_STATUS carries it: the two drones that compare their requests
/// compare the same numbers.
fn top_dm(r: &Reservation) -> i64 {
    r.points()
        .iter()
        .map(|p| (p.alt_m * 10.0).round() as i64)
        .max()
        .unwrap_or(0)
}

/// Of two conflicting requests, whether `a` goes first: the one that
/// climbs higher (so that the next climbs under it, as a stack is filled
/// from the top), then the lower system id.
fn goes_first(a: (i64, u8), b: (i64, u8)) -> bool {
    a.0 > b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// What a drone last said of itself.
#[derive(Debug, Clone, Copy)]
struct Heard {
    at: f64,
    airborne: bool,
    position: Option<Point>,
    held: Option<Reservation>,
    pending: Option<Reservation>,
}

/// A request for an intent.
#[derive(Debug, Clone, Copy)]
struct Request {
    intent: Intent,
    /// Reckoned once the vehicle rests; frozen from then on.
    reservation: Option<Reservation>,
    /// When it first went out (or went out again after a withdrawal).
    since: f64,
    /// Withdrawn in favour of this drone's request.
    yielded_to: Option<u8>,
    /// Flown as a detour at this height ([`path::detour`]), if it is.
    detour_alt_m: Option<f64>,
}

/// Why a request waits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wait {
    /// The vehicle has not come to rest yet.
    NotAtRest,
    /// For a status of this drone sent after the request.
    Fresh(u8),
    /// What this drone holds is in the way.
    Held(u8),
    /// This drone's request goes first.
    Request(u8),
}

/// One drone's clearance (see the module).
#[derive(Debug, Clone)]
pub struct Clearance {
    me: u8,
    separation_m: f64,
    held: Option<Reservation>,
    /// How far the vehicle strays from its track, metres.
    base_m: f64,
    request: Option<Request>,
    heard: BTreeMap<u8, Heard>,
    was_airborne: bool,
    /// Why the request waited last, for the log.
    waiting: Option<Wait>,
    /// When a waiting request is looked at again.
    next_look: f64,
    /// Heights a blocked go-to may detour at ([`Clearance::with_detours`]).
    detour_alts: Vec<f64>,
    /// The go-tos of a detour still to fly, after the one under way.
    route: std::collections::VecDeque<Intent>,
}

impl Clearance {
    /// The clearance of system `me` in a fleet kept `separation_m` apart.
    pub fn new(me: u8, separation_m: f64) -> Clearance {
        Clearance {
            me,
            separation_m,
            held: None,
            base_m: path::COPTER_SLACK_M,
            request: None,
            heard: BTreeMap::new(),
            was_airborne: false,
            waiting: None,
            next_look: 0.0,
            detour_alts: Vec::new(),
            route: Default::default(),
        }
    }

    /// A multicopter's go-to that what another drone holds keeps waiting
    /// for [`DETOUR_AFTER_S`] may fly at one of `alts` instead, nearest
    /// its own height first (the follower bands and the return band: a
    /// transit that crosses another's in its band crosses it a band
    /// above or below); a blocked return may first fly out towards home in
    /// its band ([`RETURN_DETOURS_M`]).
    pub fn with_detours(mut self, alts: Vec<f64>) -> Clearance {
        self.detour_alts = alts;
        self
    }

    /// The next go-to of a detour once the vehicle arrived at the end of
    /// the one before, if the detour goes on.
    pub fn next_leg(&mut self) -> Option<Intent> {
        self.route.pop_front()
    }

    /// True while the drone's latest intent has not reached the vehicle:
    /// what the vehicle says it reached is of an earlier one.
    pub fn asking(&self) -> bool {
        self.request.is_some() || !self.route.is_empty()
    }

    /// The reservation the vehicle flies, less what it has flown.
    pub fn held(&self) -> Option<&Reservation> {
        self.held.as_ref()
    }

    /// The request out, if any (not while withdrawn).
    pub fn pending(&self) -> Option<&Reservation> {
        self.request
            .as_ref()
            .filter(|r| r.yielded_to.is_none())
            .and_then(|r| r.reservation.as_ref())
    }

    /// Why the request waits, if one does.
    pub fn waiting(&self) -> Option<Wait> {
        self.waiting
    }

    /// The drone wants `intent` flown: it replaces any request not yet
    /// cleared.
    pub fn ask(&mut self, intent: Intent, now: f64) {
        self.request = Some(Request {
            intent,
            reservation: None,
            since: now,
            yielded_to: None,
            detour_alt_m: None,
        });
    }

    /// System `from` said at `now` where it is and what it holds and asks
    /// for; `lost` when it said its companion no longer hears its vehicle
    /// (FAILED, holding nothing): it no longer counts (see the module).
    #[allow(clippy::too_many_arguments)]
    pub fn heard(
        &mut self,
        from: u8,
        position: Option<Point>,
        airborne: bool,
        held: Option<Reservation>,
        pending: Option<Reservation>,
        lost: bool,
        now: f64,
    ) {
        if from == self.me {
            return;
        }
        if lost {
            self.heard.remove(&from);
            return;
        }
        self.heard.insert(
            from,
            Heard {
                at: now,
                airborne,
                position,
                held,
                pending,
            },
        );
    }

    /// The companion no longer hears its vehicle: it can vouch for
    /// nothing it holds, and what it asked for waits for the vehicle.
    pub fn vehicle_lost(&mut self) {
        self.held = None;
        self.route.clear();
    }

    /// The vehicle is at `p`: what it has flown drops out of what it
    /// holds, and a vehicle back on the ground holds nothing.
    pub fn flown(&mut self, p: Point, airborne: bool) {
        if self.was_airborne && !airborne {
            self.held = None;
        }
        self.was_airborne = airborne;
        if let Some(h) = &self.held {
            // A vehicle on the circle it ends on is there once within it.
            let pts = h.points();
            let done = if pts.len() == 2 {
                LEG_DONE_M + (pts[1].slack_m - self.base_m).max(0.0)
            } else {
                LEG_DONE_M
            };
            self.held = Some(h.flown_to(p, done));
        }
    }

    /// Where the vehicle rests, with how far from it it may be: where it
    /// is while it holds nothing, the point it holds when it holds one.
    fn rest(&self, p: Point) -> Option<Point> {
        match &self.held {
            None => Some(p.with_slack(0.0)),
            Some(h) if h.points().len() == 1 => Some(h.points()[0]),
            Some(_) => None,
        }
    }

    /// The intent cleared at `now`, if any, for a vehicle at `p` that
    /// strays `base_m` from its track and moves `lag_m` while a command
    /// takes hold. `reckon` gives the reservation of an intent from a
    /// start point (with its slack); `None` when it moves nothing.
    ///
    /// The request is reckoned from where the vehicle rests, widened by
    /// how far it may be from there; once cleared, the vehicle holds the
    /// reservation reckoned from where it is, which lies inside it.
    pub fn poll(
        &mut self,
        now: f64,
        p: Point,
        airborne: bool,
        (base_m, lag_m): (f64, f64),
        reckon: impl Fn(&Intent, Point) -> Option<Reservation>,
        detour: impl Fn(&Intent, Point, f64) -> Option<(Reservation, Vec<Intent>)>,
    ) -> Option<Intent> {
        self.base_m = base_m;
        let mut req = self.request?;
        let lag_m = if airborne { lag_m } else { 0.0 };
        if req.reservation.is_none() {
            let Some(rest) = self.rest(p) else {
                self.waiting = Some(Wait::NotAtRest);
                return None;
            };
            match reckon(&req.intent, rest.with_slack(rest.slack_m + base_m + lag_m)) {
                None => {
                    self.request = None;
                    self.waiting = None;
                    return Some(req.intent);
                }
                Some(r) => {
                    req.reservation = Some(r);
                    req.since = now;
                }
            }
        }
        let mut verdict = self.verdict(&mut req, now);
        if matches!(verdict, Err(Wait::Held(_)))
            && req.detour_alt_m.is_none()
            && now >= req.since + DETOUR_AFTER_S
        {
            if let Some(rest) = self.rest(p) {
                let from = rest.with_slack(rest.slack_m + base_m + lag_m);
                if let Some((alt, r)) = self.clear_detour(&req.intent, from, &detour) {
                    req.reservation = Some(r);
                    req.detour_alt_m = Some(alt);
                    req.since = now;
                    verdict = Err(Wait::Fresh(self.me));
                }
            }
        }
        self.waiting = verdict.err();
        match verdict {
            Ok(()) => {
                let start = p.with_slack(base_m + lag_m);
                self.request = None;
                if let Some(alt) = req.detour_alt_m {
                    if let Some((r, legs)) = detour(&req.intent, start, alt) {
                        self.held = Some(r);
                        self.route = legs.into();
                        return self.route.pop_front();
                    }
                }
                self.held = reckon(&req.intent, start).or(req.reservation);
                Some(req.intent)
            }
            Err(_) => {
                self.next_look = (req.since + FRESH_AFTER_S).max(now + LOOK_EVERY_S);
                self.request = Some(req);
                None
            }
        }
    }

    /// The first detour height whose route is clear of what every other
    /// drone holds, with the route.
    fn clear_detour(
        &self,
        intent: &Intent,
        from: Point,
        detour: &impl Fn(&Intent, Point, f64) -> Option<(Reservation, Vec<Intent>)>,
    ) -> Option<(f64, Reservation)> {
        let variants: Vec<f64> = match *intent {
            Intent::GoTo { alt_m, .. } => {
                let mut alts = self.detour_alts.clone();
                alts.sort_by(|a, b| (a - alt_m).abs().total_cmp(&(b - alt_m).abs()));
                alts.into_iter().filter(|a| *a != alt_m).collect()
            }
            Intent::Return { .. } if !self.detour_alts.is_empty() => RETURN_DETOURS_M.to_vec(),
            _ => return None,
        };
        variants.into_iter().find_map(|a| {
            let (r, _) = detour(intent, from, a)?;
            let clear = self
                .heard
                .values()
                .all(|h| h.held.is_none_or(|q| !q.conflicts(&r, self.separation_m)));
            clear.then_some((a, r))
        })
    }

    /// Rules 1 to 3 of the module for `req` at `now`.
    fn verdict(&self, req: &mut Request, now: f64) -> Result<(), Wait> {
        let p = req.reservation.expect("reckoned");
        let sep = self.separation_m;
        // Rule 3 first: a withdrawn request goes out again once the one
        // it gave way to is gone.
        if let Some(y) = req.yielded_to {
            let still = self.heard.get(&y).is_some_and(|h| {
                now - h.at <= SILENT_S && h.pending.is_some_and(|q| q.conflicts(&p, sep))
            });
            if still {
                return Err(Wait::Request(y));
            }
            req.yielded_to = None;
            req.since = now;
        }
        if now < req.since + FRESH_AFTER_S {
            return Err(Wait::Fresh(self.me));
        }
        let mut wait = None;
        for (&y, h) in &self.heard {
            let silent = now - h.at > SILENT_S;
            let held = h.held.or_else(|| {
                h.position
                    .filter(|_| h.airborne)
                    .map(|pos| Reservation::new(&[pos.with_slack(UNRESERVED_SLACK_M)], 0.0))
            });
            if held.is_some_and(|q| q.conflicts(&p, sep)) {
                return Err(Wait::Held(y));
            }
            if silent {
                continue;
            }
            if h.at < req.since + FRESH_AFTER_S {
                wait = wait.or(Some(Wait::Fresh(y)));
                continue;
            }
            if let Some(q) = h.pending.filter(|q| q.conflicts(&p, sep)) {
                let blocked_by_me = self.held.is_some_and(|mine| mine.conflicts(&q, sep));
                if blocked_by_me {
                    continue;
                }
                if goes_first((top_dm(&q), y), (top_dm(&p), self.me)) {
                    req.yielded_to = Some(y);
                    return Err(Wait::Request(y));
                }
                wait = wait.or(Some(Wait::Request(y)));
            }
        }
        match wait {
            Some(w) => Err(w),
            None => Ok(()),
        }
    }

    /// When the request next needs a look, if one waits.
    pub fn poll_timeout(&self) -> Option<f64> {
        self.request.map(|_| self.next_look)
    }
}

#[cfg(test)]
mod tests;
