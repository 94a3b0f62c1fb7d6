//! Simulated time for the tokio drivers (the emulator's IO shell, the
//! companion, the runner and the radio): wall time since start times the
//! speedup, like SITL's `--speedup`. The pure core takes time as a
//! parameter; only these drivers read the wall.
//!
//! A runner's clock ([`SimClock::paced`]) is shared by every task of the
//! run and can change its rate while they fly: simulated time runs as a
//! chain of [`Segment`]s, each from a wall instant at its own rate, so that
//! it never jumps when the rate changes. The runner lowers the rate when
//! the host cannot wake its tasks on time (src/fleet/pace.rs), and the
//! clock skips a stall: when its pacer's beat (every [`BEAT`] of wall time)
//! has not come for longer than [`STALL`], nothing of the run was running,
//! and the wall time past [`STALL`] is not simulated time (a vehicle that
//! sent nothing then was not silent: the whole run was).

use std::sync::Mutex;
use std::time::Duration;

use tokio::time::Instant;

/// The wall time between two beats of a paced clock's pacer.
pub const BEAT: Duration = Duration::from_millis(10);

/// Wall time without a beat after which a paced clock stops simulated time
/// until the next beat: the run was stalled.
pub const STALL: Duration = Duration::from_millis(20);

/// Simulated time from the wall instant `wall` on: `sim` seconds then, at
/// `rate` simulated seconds per wall second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Where the segment starts.
    pub wall: Instant,
    /// Simulated seconds at `wall`.
    pub sim: f64,
    /// Simulated seconds per wall second.
    pub rate: f64,
}

impl Segment {
    /// Simulated seconds at wall instant `w` (not before the segment).
    pub fn sim_at(&self, w: Instant) -> f64 {
        self.sim + w.saturating_duration_since(self.wall).as_secs_f64() * self.rate
    }

    /// The wall instant of simulated time `t` (the segment's start for a
    /// time before it).
    pub fn wall_at(&self, t: f64) -> Instant {
        self.wall + Duration::from_secs_f64(((t - self.sim) / self.rate).max(0.0))
    }

    /// The segment from `w` on at `rate`: the same simulated time at `w`.
    pub fn with_rate(&self, w: Instant, rate: f64) -> Segment {
        Segment {
            wall: w,
            sim: self.sim_at(w),
            rate: rate.max(1e-3),
        }
    }
}

/// A paced clock's state, behind its lock.
#[derive(Debug)]
struct Paced {
    seg: Segment,
    /// The latest simulated time handed out: time never goes back.
    issued: f64,
    /// The pacer's last beat; `None` once it stopped (no stall detection).
    beat: Option<Instant>,
    /// Simulated time the stalls did not count, wall seconds.
    stalled_s: f64,
}

impl Paced {
    /// Simulated time at `w`, after skipping a stall that ends at `w`.
    fn now_at(&mut self, w: Instant) -> f64 {
        if let Some(b) = self.beat {
            let gap = w.saturating_duration_since(b);
            if gap > STALL {
                // Simulated time stops at the stall's start (+ STALL) and
                // goes on from `w`.
                let frozen = self.seg.sim_at(b + STALL);
                self.stalled_s += (gap - STALL).as_secs_f64();
                self.seg = Segment {
                    wall: w,
                    sim: frozen,
                    rate: self.seg.rate,
                };
                self.beat = Some(w);
            }
        }
        let t = self.seg.sim_at(w).max(self.issued);
        self.issued = t;
        t
    }
}

/// Maps wall time to simulated seconds.
#[derive(Debug, Clone, Copy)]
pub struct SimClock {
    start: Instant,
    speedup: f64,
    /// A run's shared, adjustable clock. Leaked on purpose: one per run
    /// (a few dozen bytes), and it keeps the clock `Copy` for every task.
    paced: Option<&'static Mutex<Paced>>,
}

impl SimClock {
    /// A clock starting now, running `speedup` times faster than the wall.
    pub fn new(speedup: f64) -> SimClock {
        SimClock {
            start: Instant::now(),
            speedup: speedup.max(1e-3),
            paced: None,
        }
    }

    /// A clock starting now at `speedup`, whose rate [`SimClock::set_rate`]
    /// changes for every copy of it, and which skips stalls once
    /// [`SimClock::beat`] is called every [`BEAT`].
    pub fn paced(speedup: f64) -> SimClock {
        let start = Instant::now();
        let speedup = speedup.max(1e-3);
        let state = Paced {
            seg: Segment {
                wall: start,
                sim: 0.0,
                rate: speedup,
            },
            issued: 0.0,
            beat: None,
            stalled_s: 0.0,
        };
        SimClock {
            start,
            speedup,
            paced: Some(Box::leak(Box::new(Mutex::new(state)))),
        }
    }

    fn with<R>(&self, f: impl FnOnce(&mut Paced) -> R) -> Option<R> {
        let m = self.paced?;
        let mut g = m.lock().unwrap_or_else(|e| e.into_inner());
        Some(f(&mut g))
    }

    /// Simulated seconds since start.
    pub fn now(&self) -> f64 {
        let w = Instant::now();
        self.with(|p| p.now_at(w))
            .unwrap_or_else(|| w.saturating_duration_since(self.start).as_secs_f64() * self.speedup)
    }

    /// The wall instant of simulated time `t`.
    pub fn wall(&self, t: f64) -> Instant {
        self.with(|p| p.seg.wall_at(t))
            .unwrap_or_else(|| self.start + Duration::from_secs_f64((t / self.speedup).max(0.0)))
    }

    /// The speedup asked for.
    pub fn asked(&self) -> f64 {
        self.speedup
    }

    /// The rate now: simulated seconds per wall second.
    pub fn rate(&self) -> f64 {
        self.with(|p| p.seg.rate).unwrap_or(self.speedup)
    }

    /// Run at `rate` from now on (a paced clock; a plain one keeps its
    /// speedup). Simulated time does not jump.
    pub fn set_rate(&self, rate: f64) {
        let w = Instant::now();
        self.with(|p| {
            p.now_at(w);
            p.seg = p.seg.with_rate(w, rate);
        });
    }

    /// The pacer is alive at `w` (a paced clock skips the stalls between
    /// beats); `alive: false` stops the stall detection.
    pub fn beat(&self, w: Instant, alive: bool) {
        self.with(|p| {
            p.now_at(w);
            p.beat = alive.then_some(w);
        });
    }

    /// Wall seconds of stalls that simulated time skipped so far.
    pub fn stalled_s(&self) -> f64 {
        self.with(|p| p.stalled_s).unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    #[test]
    fn a_rate_change_keeps_the_time_and_changes_its_pace() {
        let w0 = Instant::now();
        let s = Segment {
            wall: w0,
            sim: 0.0,
            rate: 20.0,
        };
        assert!((s.sim_at(w0 + ms(500)) - 10.0).abs() < 1e-9);
        let slow = s.with_rate(w0 + ms(500), 5.0);
        assert!((slow.sim_at(w0 + ms(500)) - 10.0).abs() < 1e-9, "no jump");
        assert!((slow.sim_at(w0 + ms(1500)) - 15.0).abs() < 1e-9);
        // Simulated 12 s is 400 ms of wall after the change at 5x.
        assert_eq!(slow.wall_at(12.0), w0 + ms(900));
        assert_eq!(
            slow.wall_at(3.0),
            w0 + ms(500),
            "the past: the segment's start"
        );
    }

    #[test]
    fn a_stall_past_its_limit_is_not_simulated_time() {
        let w0 = Instant::now();
        let mut p = Paced {
            seg: Segment {
                wall: w0,
                sim: 0.0,
                rate: 20.0,
            },
            issued: 0.0,
            beat: Some(w0),
            stalled_s: 0.0,
        };
        // Beats on time: simulated time follows the wall.
        assert!((p.now_at(w0 + ms(15)) - 0.3).abs() < 1e-9);
        p.beat = Some(w0 + ms(15));
        // Nothing ran for 200 ms: only STALL (20 ms) of it counts.
        let t = p.now_at(w0 + ms(215));
        assert!((t - 0.3 - 0.4).abs() < 1e-9, "{t}");
        assert!((p.stalled_s - 0.18).abs() < 1e-9);
        // And it goes on from there at the same rate.
        assert!((p.now_at(w0 + ms(225)) - 0.9).abs() < 1e-9);
    }

    #[test]
    fn time_never_goes_back_and_a_stopped_pacer_detects_no_stall() {
        let w0 = Instant::now();
        let mut p = Paced {
            seg: Segment {
                wall: w0,
                sim: 0.0,
                rate: 10.0,
            },
            issued: 5.0,
            beat: None,
            stalled_s: 0.0,
        };
        assert_eq!(
            p.now_at(w0 + ms(100)),
            5.0,
            "never before what was handed out"
        );
        assert!(
            (p.now_at(w0 + ms(1000)) - 10.0).abs() < 1e-9,
            "no pacer: no stall"
        );
        assert_eq!(p.stalled_s, 0.0);
    }

    #[tokio::test]
    async fn a_paced_clock_changes_rate_for_every_copy() {
        let c = SimClock::paced(20.0);
        let copy = c;
        c.set_rate(4.0);
        assert_eq!(copy.rate(), 4.0);
        assert_eq!(copy.asked(), 20.0);
        let plain = SimClock::new(20.0);
        plain.set_rate(4.0);
        assert_eq!(plain.rate(), 20.0, "a plain clock keeps its speedup");
    }
}
