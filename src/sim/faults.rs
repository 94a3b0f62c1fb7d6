//! Faults of a simulated mission: the emulator's own (`T:INSTANCE:KIND[:ARG]`
//! of [`crate::model::fault`]: a vehicle dies, its autopilot reboots, its
//! battery drains, it loses
//! GPS, its autopilot link goes silent for a while, its link loses frames),
//! and those only a simulation can inject: a companion that dies, a burst
//! of loss on the whole swarm link, duplicated and reordered swarm frames
//! (settings of the medium from the start), and a flood of forged, replayed
//! and truncated frames into the medium; and the operator's perimeter
//! pushes (`T:0:push:VERTICES`). `--faults random` draws them from the seed
//! (pushes aside).

use std::fmt;

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use crate::model::fault::{Fault, FaultKind};

/// What happens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimFaultKind {
    /// A fault of the vehicle or its autopilot link, as the emulator applies it.
    Vehicle(FaultKind),
    /// The drone's companion stops for good (its vehicle flies on).
    CompanionDies,
    /// For `secs` seconds every swarm frame is lost with probability `loss`.
    SwarmBurst {
        /// Duration, simulated seconds.
        secs: f64,
        /// Loss probability per delivery.
        loss: f64,
    },
    /// `frames` forged, replayed and truncated frames into the medium.
    Flood {
        /// How many.
        frames: u32,
    },
    /// The medium duplicates frames with this probability (from the start).
    Duplicate(f64),
    /// The medium lets frames overtake with this probability (from the start).
    Reorder(f64),
    /// The operator pushes the fire in force then, its exteriors cut into
    /// `vertices` vertices in all (the same shape; 0: as it is), as
    /// `firewatch perimeter` pushes it ([`super::operator`]).
    Push {
        /// Vertices of the perimeter pushed (0: the fire's own).
        vertices: u32,
    },
}

/// A fault at a time on one instance (instance is ignored by the faults
/// of the whole swarm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimFault {
    /// Simulated time, seconds.
    pub at_s: f64,
    /// Instance (system id - 1).
    pub instance: usize,
    /// What happens.
    pub kind: SimFaultKind,
}

impl SimFault {
    /// Parse `T:INSTANCE:KIND[:ARG]`: the kinds of `--fault` (`die`,
    /// `reboot`, `battery:K`, `gps`, `link:SECONDS`, `loss:PERCENT`) and `companion`,
    /// `burst:SECONDS:PERCENT`, `flood:FRAMES`, `duplicate:PERCENT`,
    /// `reorder:PERCENT`, `push:VERTICES`.
    pub fn parse(s: &str) -> Result<SimFault, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let usage = || {
            format!(
                "{s}: expected T:INSTANCE:KIND[:ARG] with KIND die, reboot, battery:K, gps, link:SECONDS, \
                 loss:PERCENT, companion, burst:SECONDS:PERCENT, flood:FRAMES, duplicate:PERCENT, \
                 reorder:PERCENT or push:VERTICES (the operator pushes the fire, VERTICES up to 4096, 0 as it is)"
            )
        };
        let num = |i: usize| {
            parts
                .get(i)
                .and_then(|a| a.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(usage)
        };
        let pct = |i: usize| {
            num(i).and_then(|p| {
                if p <= 100.0 {
                    Ok(p / 100.0)
                } else {
                    Err(usage())
                }
            })
        };
        if parts.len() < 3 {
            return Err(usage());
        }
        let kind = match (parts[2], parts.len()) {
            ("companion", 3) => SimFaultKind::CompanionDies,
            ("burst", 5) => SimFaultKind::SwarmBurst {
                secs: num(3)?,
                loss: pct(4)?,
            },
            ("flood", 4) => SimFaultKind::Flood {
                frames: parts[3].parse().map_err(|_| usage())?,
            },
            ("duplicate", 4) => SimFaultKind::Duplicate(pct(3)?),
            ("reorder", 4) => SimFaultKind::Reorder(pct(3)?),
            ("push", 4) => SimFaultKind::Push {
                vertices: parts[3]
                    .parse()
                    .ok()
                    .filter(|&v| v <= crate::link::perimeter::MAX_VERTICES as u32)
                    .ok_or_else(usage)?,
            },
            _ => {
                let f = Fault::parse(s)?;
                return Ok(SimFault {
                    at_s: f.at_s,
                    instance: f.instance,
                    kind: SimFaultKind::Vehicle(f.kind),
                });
            }
        };
        Ok(SimFault {
            at_s: num(0)?,
            instance: parts[1].parse().map_err(|_| usage())?,
            kind,
        })
    }

    /// True for the faults after which the instance can no longer hold a
    /// place (dead, grounded by a failsafe, or without its companion).
    pub fn disables(&self) -> bool {
        matches!(
            self.kind,
            SimFaultKind::CompanionDies
                | SimFaultKind::Vehicle(
                    FaultKind::Die | FaultKind::GpsLost | FaultKind::BatteryDrain(_)
                )
        )
    }

    /// True for the faults of the whole swarm link.
    pub fn is_swarm(&self) -> bool {
        matches!(
            self.kind,
            SimFaultKind::SwarmBurst { .. }
                | SimFaultKind::Flood { .. }
                | SimFaultKind::Duplicate(_)
                | SimFaultKind::Reorder(_)
                | SimFaultKind::Push { .. }
        )
    }
}

/// A probability as the percentage the spec writes.
fn pc(p: f64) -> f64 {
    (p * 100.0 * 1e6).round() / 1e6
}

impl fmt::Display for SimFault {
    /// The spec `parse` reads back.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (t, i) = (self.at_s, self.instance);
        match self.kind {
            SimFaultKind::Vehicle(FaultKind::Die) => write!(f, "{t}:{i}:die"),
            SimFaultKind::Vehicle(FaultKind::Reboot) => write!(f, "{t}:{i}:reboot"),
            SimFaultKind::Vehicle(FaultKind::GpsLost) => write!(f, "{t}:{i}:gps"),
            SimFaultKind::Vehicle(FaultKind::BatteryDrain(k)) => write!(f, "{t}:{i}:battery:{k}"),
            SimFaultKind::Vehicle(FaultKind::LinkDown(s)) => write!(f, "{t}:{i}:link:{s}"),
            SimFaultKind::Vehicle(FaultKind::Loss(p)) => write!(f, "{t}:{i}:loss:{}", pc(p)),
            SimFaultKind::CompanionDies => write!(f, "{t}:{i}:companion"),
            SimFaultKind::SwarmBurst { secs, loss } => {
                write!(f, "{t}:{i}:burst:{secs}:{}", pc(loss))
            }
            SimFaultKind::Flood { frames } => write!(f, "{t}:{i}:flood:{frames}"),
            SimFaultKind::Duplicate(p) => write!(f, "{t}:{i}:duplicate:{}", pc(p)),
            SimFaultKind::Reorder(p) => write!(f, "{t}:{i}:reorder:{}", pc(p)),
            SimFaultKind::Push { vertices } => write!(f, "{t}:{i}:push:{vertices}"),
        }
    }
}

impl Serialize for SimFault {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Faults drawn per mission by `--faults random`: at least this many.
pub const RANDOM_MIN: usize = 3;
/// And at most this many.
pub const RANDOM_MAX: usize = 5;
/// Latest time a random fault is drawn at, simulated seconds.
pub const RANDOM_UNTIL_S: f64 = 600.0;

/// Whole seconds and round percentages, so that a drawn fault prints as
/// the spec that replays it exactly.
fn round(x: f64) -> f64 {
    x.round()
}

/// Between [`RANDOM_MIN`] and [`RANDOM_MAX`] faults drawn from `seed` for a
/// fleet of `leaders` leaders and `followers` followers (instances
/// `0..leaders`, then the followers), in time order.
pub fn random(seed: u64, leaders: usize, followers: usize) -> Vec<SimFault> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6661_756c_7473);
    let n = rng.random_range(RANDOM_MIN..=RANDOM_MAX);
    let total = leaders + followers;
    let mut out = Vec::new();
    for _ in 0..n {
        let at_s = round(rng.random_range(0.0..RANDOM_UNTIL_S));
        let any = rng.random_range(0..total.max(1));
        let follower = leaders + rng.random_range(0..followers.max(1));
        let pick = rng.random_range(0..11u32);
        let f = |instance, kind| SimFault {
            at_s,
            instance,
            kind,
        };
        match pick {
            0 => out.push(f(any, SimFaultKind::Vehicle(FaultKind::Die))),
            1 => {
                let s = round(rng.random_range(3.0..30.0));
                out.push(f(any, SimFaultKind::Vehicle(FaultKind::LinkDown(s))));
            }
            2 => {
                let k = round(rng.random_range(5.0..30.0));
                out.push(f(any, SimFaultKind::Vehicle(FaultKind::BatteryDrain(k))));
            }
            3 => out.push(f(any, SimFaultKind::Vehicle(FaultKind::GpsLost))),
            4 => {
                let secs = round(rng.random_range(5.0..30.0));
                let loss = round(rng.random_range(30.0..90.0)) / 100.0;
                out.push(f(0, SimFaultKind::SwarmBurst { secs, loss }));
            }
            5 => {
                let p = round(rng.random_range(5.0..20.0)) / 100.0;
                out.push(SimFault {
                    at_s: 0.0,
                    ..f(0, SimFaultKind::Duplicate(p))
                });
            }
            6 => {
                let p = round(rng.random_range(5.0..20.0)) / 100.0;
                out.push(SimFault {
                    at_s: 0.0,
                    ..f(0, SimFaultKind::Reorder(p))
                });
            }
            7 => {
                // Two members at once.
                let other = leaders + rng.random_range(0..followers.max(1));
                out.push(f(follower, SimFaultKind::Vehicle(FaultKind::Die)));
                if other != follower {
                    out.push(f(other, SimFaultKind::Vehicle(FaultKind::Die)));
                }
            }
            8 => {
                let frames = rng.random_range(50..300u32);
                out.push(f(0, SimFaultKind::Flood { frames }));
            }
            9 => out.push(f(any, SimFaultKind::Vehicle(FaultKind::Reboot))),
            _ => out.push(f(
                rng.random_range(0..leaders.max(1)),
                SimFaultKind::Vehicle(FaultKind::Die),
            )),
        }
    }
    out.sort_by(|a, b| a.at_s.total_cmp(&b.at_s).then(a.instance.cmp(&b.instance)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_read_back_and_random_draws_replay() {
        for s in [
            "400:9:die",
            "12:4:reboot",
            "1:0:gps",
            "30:1:link:10",
            "3:0:companion",
            "10:0:burst:20:50",
            "5:0:flood:100",
            "0:0:duplicate:10",
            "0:0:reorder:15",
            "30:0:push:1000",
        ] {
            let f = SimFault::parse(s).unwrap();
            assert_eq!(f.to_string(), s);
        }
        assert!(SimFault::parse("1:0:burst:20").is_err());
        assert!(SimFault::parse("1:0:duplicate:120").is_err());
        assert!(SimFault::parse("1:0:push:5000").is_err());
        let a = random(5, 3, 24);
        assert!(a.len() >= RANDOM_MIN, "{a:?}");
        assert_eq!(a, random(5, 3, 24));
        for f in &a {
            assert_eq!(SimFault::parse(&f.to_string()).unwrap(), *f);
        }
        let reboots = (0..200)
            .flat_map(|s| random(s, 3, 24))
            .filter(|f| f.kind == SimFaultKind::Vehicle(FaultKind::Reboot))
            .count();
        assert!(reboots > 20, "{reboots} reboots drawn in 200 missions");
    }
}
