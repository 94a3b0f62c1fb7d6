//! How fast a run can fly on this host. The runner's pacer wakes every
//! [`crate::clock::BEAT`] of wall time and measures how late it woke: a
//! host that cannot keep up (busy cores, too many vehicles for its speed)
//! wakes every task of the run late, and what is late by `d` of wall time
//! is late by `d x rate` of simulated time, so that a companion's
//! three-second silence timer fires at a vehicle that had no chance to
//! speak. [`Pace`] (pure: fed wake-up delays, it chooses the rate) lowers
//! the clock's rate until the delays cost at most [`LAG_BUDGET_S`] of
//! simulated time, and raises it back towards the speedup asked once they
//! are small; [`Flown`] keeps the speedup actually flown for the report.

use serde::{Deserialize, Serialize};

/// Simulated seconds a wake-up may be late (its 90th percentile over a
/// window): a twelfth of the shortest silence timer, the autopilot's 3 s
/// without a HEARTBEAT ([`crate::autopilot::LOST_AFTER_S`]; a member or a
/// leader is lost after 10 s).
pub const LAG_BUDGET_S: f64 = 0.25;

/// Wall seconds of one window of wake-ups.
pub const WINDOW_S: f64 = 1.0;

/// Calm windows (lag under half the budget) before the rate goes up.
pub const CALM_WINDOWS: u32 = 3;

/// The rate controller.
#[derive(Debug, Clone)]
pub struct Pace {
    asked: f64,
    floor: f64,
    rate: f64,
    window_from: Option<f64>,
    delays: Vec<f64>,
    calm: u32,
}

impl Pace {
    /// Flying at `asked` (simulated per wall second); never below 1x (or
    /// `asked`, if lower).
    pub fn new(asked: f64) -> Pace {
        Pace {
            asked,
            floor: asked.min(1.0),
            rate: asked,
            window_from: None,
            delays: Vec::new(),
            calm: 0,
        }
    }

    /// The rate chosen.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// A wake-up at wall second `wall_s`, `late_s` wall seconds after it
    /// was due. The new rate when this ends a window that changes it.
    pub fn woke(&mut self, wall_s: f64, late_s: f64) -> Option<f64> {
        let from = *self.window_from.get_or_insert(wall_s);
        self.delays.push(late_s.max(0.0));
        if wall_s - from < WINDOW_S {
            return None;
        }
        self.window_from = Some(wall_s);
        let mut d = std::mem::take(&mut self.delays);
        d.sort_by(f64::total_cmp);
        let p90 = d[(d.len() * 9 / 10).min(d.len() - 1)];
        let lag = p90 * self.rate;
        let old = self.rate;
        // Down past a fifth over the budget (a rate that meets it exactly
        // stays), up when well under it.
        if lag > LAG_BUDGET_S * 1.2 {
            self.calm = 0;
            // Down at once, at least by a fifth, at most by half.
            let needed = LAG_BUDGET_S / p90;
            self.rate = needed.clamp(old * 0.5, old * 0.8).max(self.floor);
        } else if lag < LAG_BUDGET_S / 2.0 {
            self.calm += 1;
            if self.calm >= CALM_WINDOWS {
                self.calm = 0;
                self.rate = (old * 1.2).min(self.asked);
            }
        } else {
            self.calm = 0;
        }
        (self.rate != old).then_some(self.rate)
    }
}

/// Wall seconds of one window of the speedup flown.
pub const FLOWN_WINDOW_S: f64 = 5.0;

/// The speedup asked and the speedup actually flown (in report.json).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Speedup {
    /// Simulated seconds per wall second asked for.
    pub asked: f64,
    /// Over the whole run: simulated time over wall time.
    pub flown_mean: f64,
    /// The slowest window of [`FLOWN_WINDOW_S`] of wall time.
    pub flown_min: f64,
}

impl Speedup {
    /// Flown as asked.
    pub fn fixed(x: f64) -> Speedup {
        Speedup {
            asked: x,
            flown_mean: x,
            flown_min: x,
        }
    }
}

/// The speedup flown, from (wall, simulated) samples.
#[derive(Debug, Clone)]
pub struct Flown {
    asked: f64,
    first: Option<(f64, f64)>,
    window: Option<(f64, f64)>,
    last: (f64, f64),
    min: Option<f64>,
}

impl Flown {
    /// Flying at `asked`.
    pub fn new(asked: f64) -> Flown {
        Flown {
            asked,
            first: None,
            window: None,
            last: (0.0, 0.0),
            min: None,
        }
    }

    /// At wall second `wall_s`, simulated time was `sim_s`.
    pub fn sample(&mut self, wall_s: f64, sim_s: f64) {
        self.first.get_or_insert((wall_s, sim_s));
        let (w0, s0) = *self.window.get_or_insert((wall_s, sim_s));
        if wall_s - w0 >= FLOWN_WINDOW_S {
            let r = (sim_s - s0) / (wall_s - w0);
            self.min = Some(self.min.map_or(r, |m| m.min(r)));
            self.window = Some((wall_s, sim_s));
        }
        self.last = (wall_s, sim_s);
    }

    /// The speedup asked and flown so far (the asked one before any
    /// wall time).
    pub fn speedup(&self) -> Speedup {
        let mean = match self.first {
            Some((w0, s0)) if self.last.0 > w0 => (self.last.1 - s0) / (self.last.0 - w0),
            _ => self.asked,
        };
        Speedup {
            asked: self.asked,
            flown_mean: mean,
            flown_min: self.min.unwrap_or(mean).min(mean),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feed `n` wake-ups `late_s` late, one every 10 ms from `t`; the rates
    /// chosen and the time reached.
    fn feed(p: &mut Pace, t: f64, n: usize, late_s: f64) -> (Vec<f64>, f64) {
        let mut rates = Vec::new();
        let mut w = t;
        for _ in 0..n {
            w += 0.01;
            if let Some(r) = p.woke(w, late_s) {
                rates.push(r);
            }
        }
        (rates, w)
    }

    #[test]
    fn a_host_that_keeps_up_flies_at_the_speedup_asked() {
        let mut p = Pace::new(20.0);
        // 1 ms late: 0.02 s simulated; 12 ms: 0.24 s, under the budget.
        let (rates, _) = feed(&mut p, 0.0, 1000, 0.001);
        assert!(rates.is_empty(), "{rates:?}");
        let (rates, _) = feed(&mut p, 10.0, 1000, 0.012);
        assert!(rates.is_empty(), "{rates:?}");
        assert_eq!(p.rate(), 20.0);
    }

    #[test]
    fn late_wake_ups_lower_the_rate_to_the_budget_and_calm_raises_it() {
        let mut p = Pace::new(20.0);
        // 20 ms late at 20x: 0.4 s simulated. Down to 12.5x (0.25 s /
        // 20 ms), where it stays.
        let (rates, t) = feed(&mut p, 0.0, 500, 0.020);
        assert_eq!(rates, vec![12.5]);
        assert_eq!(p.rate(), 12.5);
        // 80 ms late: down by half at most per window, to 3.125x.
        let (rates, t) = feed(&mut p, t, 500, 0.080);
        assert_eq!(rates, vec![6.25, 3.125]);
        // Calm again: up by a fifth every three windows, never past 20x.
        let (rates, _) = feed(&mut p, t, 5000, 0.001);
        assert_eq!(rates.first(), Some(&3.75));
        assert_eq!(p.rate(), 20.0);
        assert!(rates.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn one_late_wake_up_in_a_window_does_not_slow_the_run() {
        let mut p = Pace::new(20.0);
        let mut changed = false;
        for i in 0..300 {
            let late = if i % 100 == 50 { 0.2 } else { 0.001 };
            changed |= p.woke(i as f64 * 0.01, late).is_some();
        }
        assert!(!changed);
        assert_eq!(p.rate(), 20.0);
    }

    #[test]
    fn never_below_real_time() {
        let mut p = Pace::new(20.0);
        feed(&mut p, 0.0, 3000, 1.0);
        assert_eq!(p.rate(), 1.0);
        let mut slow = Pace::new(0.5);
        feed(&mut slow, 0.0, 3000, 1.0);
        assert_eq!(slow.rate(), 0.5);
    }

    #[test]
    fn the_speedup_flown_has_its_mean_and_its_slowest_window() {
        let mut f = Flown::new(20.0);
        assert_eq!(f.speedup().flown_mean, 20.0);
        // 10 s of wall at 20x, then 10 s at 5x.
        for i in 0..=200 {
            let w = i as f64 * 0.1;
            let s = if w <= 10.0 {
                w * 20.0
            } else {
                200.0 + (w - 10.0) * 5.0
            };
            f.sample(w, s);
        }
        let s = f.speedup();
        assert_eq!(s.asked, 20.0);
        assert!((s.flown_mean - 12.5).abs() < 1e-6, "{s:?}");
        assert!((s.flown_min - 5.0).abs() < 1e-6, "{s:?}");
    }
}
