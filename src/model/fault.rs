//! Faults injected at a simulated time, from the command line
//! (`--fault T:INSTANCE:KIND[:ARG]`) or a mission file (`fleet.faults`): the
//! vehicle dies, its autopilot reboots, its battery drains k times faster,
//! it loses GPS, its link drops for a while, or its link loses a percentage
//! of frames.

/// What happens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// The vehicle goes down and stops answering.
    Die,
    /// The autopilot resets (`emulator::reboot`): silent while it restarts,
    /// then boots again, or resumes armed after a watchdog reset.
    Reboot,
    /// The battery drains this many times faster.
    BatteryDrain(f64),
    /// GPS lost.
    GpsLost,
    /// No frame in or out for this many simulated seconds.
    LinkDown(f64),
    /// From now on, each frame in or out is lost with this probability.
    Loss(f64),
}

/// A fault at a time on one instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// Simulated time, seconds from start.
    pub at_s: f64,
    /// Instance index (system id - 1).
    pub instance: usize,
    /// What happens.
    pub kind: FaultKind,
}

impl Fault {
    /// Parse `T:INSTANCE:KIND[:ARG]`: `die`, `reboot`, `battery:K`, `gps`,
    /// `link:SECONDS`, `loss:PERCENT`.
    pub fn parse(s: &str) -> Result<Fault, String> {
        let usage = || {
            format!("{s}: expected T:INSTANCE:KIND[:ARG] with KIND die, reboot, battery:K, gps, link:SECONDS or loss:PERCENT")
        };
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() < 3 {
            return Err(usage());
        }
        let at_s: f64 = parts[0].parse().map_err(|_| usage())?;
        let instance: usize = parts[1].parse().map_err(|_| usage())?;
        let arg = |i: usize| {
            parts
                .get(i)
                .and_then(|a| a.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0)
        };
        let kind = match (parts[2], parts.len()) {
            ("die", 3) => FaultKind::Die,
            ("reboot", 3) => FaultKind::Reboot,
            ("gps", 3) => FaultKind::GpsLost,
            ("battery", 4) => FaultKind::BatteryDrain(arg(3).ok_or_else(usage)?),
            ("link", 4) => FaultKind::LinkDown(arg(3).ok_or_else(usage)?),
            ("loss", 4) => {
                let pct = arg(3).filter(|p| *p <= 100.0).ok_or_else(usage)?;
                FaultKind::Loss(pct / 100.0)
            }
            _ => return Err(usage()),
        };
        if !(at_s.is_finite() && at_s >= 0.0) {
            return Err(usage());
        }
        Ok(Fault {
            at_s,
            instance,
            kind,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_kind_and_rejects_nonsense() {
        assert_eq!(
            Fault::parse("120:2:die").unwrap(),
            Fault {
                at_s: 120.0,
                instance: 2,
                kind: FaultKind::Die
            }
        );
        assert_eq!(
            Fault::parse("60:0:battery:5").unwrap().kind,
            FaultKind::BatteryDrain(5.0)
        );
        assert_eq!(Fault::parse("1:0:gps").unwrap().kind, FaultKind::GpsLost);
        assert_eq!(Fault::parse("5:2:reboot").unwrap().kind, FaultKind::Reboot);
        assert!(Fault::parse("5:2:reboot:1").is_err());
        assert_eq!(
            Fault::parse("30:1:link:10").unwrap().kind,
            FaultKind::LinkDown(10.0)
        );
        assert_eq!(
            Fault::parse("0:1:loss:20").unwrap().kind,
            FaultKind::Loss(0.2)
        );
        for bad in [
            "",
            "1:2",
            "x:0:die",
            "1:0:loss:150",
            "1:0:battery",
            "1:0:explode",
            "-1:0:die",
            "1:0:die:3",
        ] {
            assert!(Fault::parse(bad).is_err(), "{bad}");
        }
    }
}
