//! What `firewatch run` shows while it flies: a snapshot of the mission the
//! runner's loop publishes on every tick (simulated time, wall time, places
//! covered, drones per phase), read by the terminal display of the CLI.
//! Pure: built from the runner's [`Tracker`] and the times it is given.

use std::fmt;

use super::report::{Tracker, STATUS_STALE_S};
use crate::drone::Phase;

/// Every phase, in mission order (the order of the progress line).
const PHASES: [(Phase, &str); 8] = [
    (Phase::Boot, "boot"),
    (Phase::Negotiating, "negotiating"),
    (Phase::Transit, "transit"),
    (Phase::Orbiting, "orbiting"),
    (Phase::Loitering, "loitering"),
    (Phase::Returning, "returning"),
    (Phase::Landed, "landed"),
    (Phase::Failed, "failed"),
];

/// The mission as the runner sees it at one moment.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunProgress {
    /// Simulated seconds since the fleet started.
    pub sim_s: f64,
    /// Wall seconds since the run started.
    pub wall_s: f64,
    /// Places with an orbiting follower.
    pub covered: usize,
    /// Places of the mission.
    pub places: usize,
    /// Drones per phase, freshly reported, in [`PHASES`] order; phases
    /// without a drone are left out.
    pub phases: Vec<(&'static str, usize)>,
    /// Drones whose last status is older than [`STATUS_STALE_S`].
    pub silent: usize,
    /// The speedup asked and the clock's rate now (lower when the host
    /// cannot keep up, src/fleet/pace.rs); 0: not told.
    pub asked: f64,
    /// See `asked`.
    pub rate: f64,
}

impl RunProgress {
    /// The snapshot of `tracker` at simulated `sim_s` and wall `wall_s`.
    pub fn of(tracker: &Tracker, places: usize, sim_s: f64, wall_s: f64) -> RunProgress {
        let mut counts = [0usize; PHASES.len()];
        let mut silent = 0;
        for (id, s) in tracker.last() {
            let fresh = tracker
                .seen(*id)
                .is_some_and(|t| sim_s - t <= STATUS_STALE_S);
            if !fresh {
                silent += 1;
                continue;
            }
            if let Some(i) = PHASES.iter().position(|(p, _)| *p == s.phase) {
                counts[i] += 1;
            }
        }
        RunProgress {
            sim_s,
            wall_s,
            covered: tracker.flown().len(),
            places,
            phases: PHASES
                .iter()
                .zip(counts)
                .filter(|(_, n)| *n > 0)
                .map(|((_, name), n)| (*name, n))
                .collect(),
            silent,
            asked: 0.0,
            rate: 0.0,
        }
    }

    /// The same, flying at `rate` of the `asked` speedup.
    pub fn at_rate(self, asked: f64, rate: f64) -> RunProgress {
        RunProgress {
            asked,
            rate,
            ..self
        }
    }

    /// Simulated time per wall time so far (0 before any wall time).
    pub fn factor(&self) -> f64 {
        if self.wall_s > 0.0 {
            self.sim_s / self.wall_s
        } else {
            0.0
        }
    }
}

/// One line: `12.0 s simulated, 9.8x real time, 3 of 9 places covered,
/// drones: 4 negotiating, 20 transit, 3 orbiting`.
impl fmt::Display for RunProgress {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:.1} s simulated, {:.1}x real time, {} of {} places covered",
            self.sim_s,
            self.factor(),
            self.covered,
            self.places
        )?;
        if self.rate > 0.0 && self.rate < self.asked * 0.999 {
            write!(
                f,
                " (clock slowed to {:.1}x of {}x asked: the host cannot keep up)",
                self.rate, self.asked
            )?;
        }
        write!(f, ", drones:")?;
        if self.phases.is_empty() && self.silent == 0 {
            return write!(f, " none heard");
        }
        let mut parts: Vec<String> = self
            .phases
            .iter()
            .map(|(name, n)| format!("{n} {name}"))
            .collect();
        if self.silent > 0 {
            parts.push(format!("{} silent", self.silent));
        }
        write!(f, " {}", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_names_every_field() {
        let p = RunProgress {
            sim_s: 12.0,
            wall_s: 1.5,
            covered: 3,
            places: 9,
            phases: vec![("negotiating", 4), ("orbiting", 3)],
            silent: 1,
            ..RunProgress::default()
        };
        assert_eq!(
            p.to_string(),
            "12.0 s simulated, 8.0x real time, 3 of 9 places covered, drones: 4 negotiating, 3 orbiting, 1 silent"
        );
        assert_eq!(
            RunProgress::default().to_string(),
            "0.0 s simulated, 0.0x real time, 0 of 0 places covered, drones: none heard"
        );
        assert_eq!(
            RunProgress::default().at_rate(20.0, 8.0).to_string(),
            "0.0 s simulated, 0.0x real time, 0 of 0 places covered (clock slowed to 8.0x of 20x asked: the host cannot keep up), drones: none heard"
        );
        let asked = RunProgress::default().at_rate(20.0, 20.0).to_string();
        assert!(!asked.contains("slowed"), "{asked}");
    }
}
