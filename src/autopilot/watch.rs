//! What a plan waits for at its end, and the watch over the telemetry
//! that says when it is there: took off, arrived, on the circle, landed.

use super::{Adapter, Event};
use crate::model::GeoOrigin;

/// Seconds on the circle before an orbit counts as flown.
const ON_CIRCLE_S: f64 = 3.0;
/// How far above its target a descent counts as done, m.
pub(crate) const DESCENT_TOL_M: f64 = 0.5;

/// What a plan waits for at its end.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Goal {
    /// Above `alt_m` less the tolerance: [`Event::TookOff`].
    Altitude {
        /// Metres above home.
        alt_m: f64,
    },
    /// At or below `alt_m` plus [`DESCENT_TOL_M`] (no event: a step on the
    /// way, the return of [`crate::autopilot::Intent::Return`]).
    Descended {
        /// Metres above home.
        alt_m: f64,
    },
    /// Within `tol_m` of the point and `alt_tol_m` of its altitude:
    /// [`Event::Arrived`].
    Point {
        /// Latitude, degrees.
        lat: f64,
        /// Longitude, degrees.
        lon: f64,
        /// Metres above home.
        alt_m: f64,
        /// Horizontal tolerance, m.
        tol_m: f64,
        /// Vertical tolerance, m.
        alt_tol_m: f64,
    },
    /// On the circle (radius error within `tol_m`, height within
    /// `alt_tol_m`) for a few seconds:
    /// [`Event::Orbiting`]; the plan stays here while the orbit is flown.
    Circle {
        /// Centre latitude, degrees.
        lat: f64,
        /// Centre longitude, degrees.
        lon: f64,
        /// Metres above home.
        alt_m: f64,
        /// Radius, m.
        radius_m: f64,
        /// Radius tolerance, m.
        tol_m: f64,
        /// Vertical tolerance, m.
        alt_tol_m: f64,
    },
    /// Down and disarmed ([`Event::Landed`] comes from the telemetry).
    Landed,
    /// The launch hold released ([`Adapter::hold_launch`]; no event): a
    /// climb in the air held at its height goes on.
    Clear,
}

impl Adapter {
    /// Look for `goal` in the telemetry at `now` (raising its event once);
    /// true when the plan may go on past it. `on_circle_since` keeps the
    /// time a circle goal was first met.
    pub(super) fn watch(
        &mut self,
        on_circle_since: &mut Option<f64>,
        goal: &Goal,
        now: f64,
    ) -> bool {
        let Some(p) = self.state.fresh_position(now).copied() else {
            // Landing needs no position: the landed state and the heartbeat tell.
            return *goal == Goal::Landed && self.state.landed_and_disarmed();
        };
        match *goal {
            Goal::Altitude { alt_m } => {
                if p.rel_alt_m >= alt_m - (0.05 * alt_m).max(0.5) {
                    self.events.push_back(Event::TookOff);
                    return true;
                }
            }
            Goal::Descended { alt_m } => {
                if p.rel_alt_m <= alt_m + DESCENT_TOL_M {
                    return true;
                }
            }
            Goal::Point {
                lat,
                lon,
                alt_m,
                tol_m,
                alt_tol_m,
            } => {
                let at = GeoOrigin {
                    lat,
                    lon,
                    alt_m: 0.0,
                };
                let d = p.local_from(&at).norm();
                if d <= tol_m && (p.rel_alt_m - alt_m).abs() <= alt_tol_m {
                    self.events.push_back(Event::Arrived);
                    return true;
                }
            }
            Goal::Circle {
                lat,
                lon,
                alt_m,
                radius_m,
                tol_m,
                alt_tol_m,
            } => {
                let centre = GeoOrigin {
                    lat,
                    lon,
                    alt_m: 0.0,
                };
                let d = p.local_from(&centre).norm();
                let on = (d - radius_m).abs() <= tol_m && (p.rel_alt_m - alt_m).abs() <= alt_tol_m;
                *on_circle_since = if on {
                    on_circle_since.or(Some(now))
                } else {
                    None
                };
                let reported = self.goal.as_ref().is_some_and(|g| g.orbiting_reported);
                if !reported && on_circle_since.is_some_and(|t| now - t >= ON_CIRCLE_S) {
                    self.events.push_back(Event::Orbiting);
                    if let Some(g) = self.goal.as_mut() {
                        g.orbiting_reported = true;
                    }
                }
            }
            Goal::Landed => {
                if self.state.landed_and_disarmed() {
                    return true;
                }
            }
            Goal::Clear => return !self.launch_held,
        }
        false
    }
}
