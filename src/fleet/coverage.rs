//! Coverage over time, place by place: when each place (a coalition's
//! sector) was held by an orbiting follower, the time-weighted coverage
//! from the first full coverage to the end, and every gap after it.
//!
//! Fed the places held at each of the tracker's instants; what was held at
//! one instant counts as held until the next (the statuses arrive at 1 Hz
//! and go stale after [`super::report::STATUS_STALE_S`], so the timeline is
//! as fine as the tracker's ticks). Pure: fed times and sets.

use serde::Serialize;

/// One place's record.
#[derive(Debug, Clone, Default)]
struct PlaceLine {
    /// Since when the place has been held, if it is held now.
    held_since: Option<f64>,
    /// The intervals it was held, `[from, to)`, simulated seconds.
    held: Vec<(f64, f64)>,
    /// Why it went empty at the end of each interval, and the spares then.
    causes: Vec<(f64, GapCause, usize)>,
}

/// Why a place went empty, as the runner saw the fleet at that moment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GapCause {
    /// Its member failed or fell silent (autopilot lost, vehicle down,
    /// companion dead).
    MemberLost,
    /// Its member flew to its zone's moved sector point (a perimeter
    /// update moved the zone).
    ZoneMoved,
    /// Its member left (home on its battery, relieved, replaced) while
    /// another follower was still flying to the place: the relief was late.
    ReliefLate,
    /// Its member left and nobody was flying to the place, with eligible
    /// spares on hand: a recruitment round had yet to find one.
    NotYetRecruited,
    /// Its member left and nobody was flying to the place, with no
    /// eligible spare on hand (all flying, landed or recharging).
    NoSpare,
}

/// The places' timelines.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    places: Vec<(usize, usize)>,
    lines: Vec<PlaceLine>,
    full_at: Option<f64>,
    now: f64,
}

/// A place empty after the first full coverage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gap {
    /// The coalition.
    pub coalition: usize,
    /// Its sector.
    pub sector: usize,
    /// Simulated seconds when the place was left empty.
    pub from_s: f64,
    /// When a follower orbited it again (the end of the report when none
    /// did).
    pub to_s: f64,
    /// False when the place was still empty at the end.
    pub closed: bool,
    /// Why it went empty (none: it was not held when full coverage began).
    pub why: Option<GapCause>,
    /// Eligible followers waiting to be recruited when it went empty.
    pub spares: Option<usize>,
}

impl Gap {
    /// Its length, seconds.
    pub fn secs(&self) -> f64 {
        self.to_s - self.from_s
    }
}

/// One place's coverage from the first full coverage to the end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlaceCoverage {
    /// The coalition.
    pub coalition: usize,
    /// Its sector.
    pub sector: usize,
    /// The fraction of the time the place was held, 0 to 1.
    pub time_weighted: f64,
}

/// One place's holds over the whole run (before the first full coverage
/// too): when a follower first orbited it and every interval it was held.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlaceHeld {
    /// The coalition.
    pub coalition: usize,
    /// Its sector.
    pub sector: usize,
    /// Simulated seconds a follower first orbited it; none: never held.
    pub first_s: Option<f64>,
    /// The intervals it was held, `[from, to)` simulated seconds, in order.
    pub intervals: Vec<(f64, f64)>,
}

/// What report.json says under `coverage`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoverageReport {
    /// (simulated s, fraction of places covered), at every change.
    pub timeline: Vec<(f64, f64)>,
    /// Simulated seconds of the first full coverage; none: never reached.
    pub from_s: Option<f64>,
    /// The end of the report, simulated seconds.
    pub to_s: f64,
    /// The fraction of place-seconds held from the first full coverage to
    /// the end, 0 to 1 (0 when full coverage was never reached).
    pub time_weighted: f64,
    /// The longest gap of any place, seconds (0 without a gap).
    pub longest_gap_s: f64,
    /// Each place's time-weighted coverage, coalition by coalition.
    pub places: Vec<PlaceCoverage>,
    /// Every gap, in the order they began.
    pub gaps: Vec<Gap>,
    /// Every place's holds from the start, full coverage reached or not.
    pub held: Vec<PlaceHeld>,
}

impl Timeline {
    /// A timeline of `places` (coalition, sector), none held.
    pub fn new(places: Vec<(usize, usize)>) -> Timeline {
        Timeline {
            lines: vec![PlaceLine::default(); places.len()],
            places,
            full_at: None,
            now: 0.0,
        }
    }

    /// At simulated time `t` (not before the last), the places in `held`
    /// are held, the others not; `why` says why a place that was held went
    /// empty, and how many spares there were.
    pub fn update(
        &mut self,
        t: f64,
        held: &[(usize, usize)],
        why: impl Fn((usize, usize)) -> (GapCause, usize),
    ) {
        self.now = self.now.max(t);
        let now = self.now;
        let mut all = !self.places.is_empty();
        for (place, line) in self.places.iter().zip(&mut self.lines) {
            let on = held.contains(place);
            all &= on;
            match (on, line.held_since) {
                (true, None) => line.held_since = Some(now),
                (false, Some(from)) => {
                    line.held_since = None;
                    if now > from {
                        line.held.push((from, now));
                        let (cause, spares) = why(*place);
                        line.causes.push((now, cause, spares));
                    }
                }
                _ => {}
            }
        }
        if all {
            self.full_at.get_or_insert(now);
        }
    }

    /// The report at simulated time `end` (not before the last update):
    /// what is held then counts as held until `end`.
    pub fn report(&self, end: f64, timeline: Vec<(f64, f64)>) -> CoverageReport {
        let end = end.max(self.now);
        let mut out = CoverageReport {
            timeline,
            from_s: self.full_at,
            to_s: end,
            time_weighted: 0.0,
            longest_gap_s: 0.0,
            places: Vec::new(),
            gaps: Vec::new(),
            held: self
                .places
                .iter()
                .zip(&self.lines)
                .map(|(&(coalition, sector), line)| {
                    let mut intervals = line.held.clone();
                    if let Some(s) = line.held_since {
                        intervals.push((s, end));
                    }
                    PlaceHeld {
                        coalition,
                        sector,
                        first_s: intervals.first().map(|i| i.0),
                        intervals,
                    }
                })
                .collect(),
        };
        let Some(from) = self.full_at else {
            return out;
        };
        let span = end - from;
        let mut sum = 0.0;
        for (&(coalition, sector), line) in self.places.iter().zip(&self.lines) {
            let mut held: Vec<(f64, f64)> = line.held.clone();
            if let Some(s) = line.held_since {
                held.push((s, end));
            }
            // Clip to [from, end]; the gaps are what is left.
            let mut secs = 0.0;
            let mut cursor = from;
            let cause = |t: f64| {
                line.causes
                    .iter()
                    .find(|c| c.0 == t)
                    .map_or((None, None), |c| (Some(c.1), Some(c.2)))
            };
            for &(a, b) in &held {
                let (a, b) = (a.max(from), b.min(end));
                if b <= a {
                    continue;
                }
                if a > cursor {
                    let (why, spares) = cause(cursor);
                    out.gaps.push(Gap {
                        coalition,
                        sector,
                        from_s: cursor,
                        to_s: a,
                        closed: true,
                        why,
                        spares,
                    });
                }
                secs += b - a;
                cursor = b;
            }
            if cursor < end {
                let (why, spares) = cause(cursor);
                out.gaps.push(Gap {
                    coalition,
                    sector,
                    from_s: cursor,
                    to_s: end,
                    closed: false,
                    why,
                    spares,
                });
            }
            let time_weighted = if span > 0.0 { secs / span } else { 1.0 };
            sum += time_weighted;
            out.places.push(PlaceCoverage {
                coalition,
                sector,
                time_weighted,
            });
        }
        out.time_weighted = if out.places.is_empty() {
            1.0
        } else {
            sum / out.places.len() as f64
        };
        out.gaps.sort_by(|a, b| a.from_s.total_cmp(&b.from_s));
        out.longest_gap_s = out.gaps.iter().map(Gap::secs).fold(0.0, f64::max);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLACES: [(usize, usize); 3] = [(0, 0), (0, 1), (1, 0)];

    #[test]
    fn never_full_reports_nothing_held() {
        let mut t = Timeline::new(PLACES.to_vec());
        t.update(10.0, &[(0, 0), (0, 1)], |_| (GapCause::MemberLost, 1));
        let r = t.report(100.0, vec![]);
        assert_eq!(r.from_s, None);
        assert_eq!(r.time_weighted, 0.0);
        assert!(r.gaps.is_empty() && r.places.is_empty());
    }

    #[test]
    fn a_gap_after_full_coverage_is_weighted_and_listed() {
        let mut t = Timeline::new(PLACES.to_vec());
        t.update(5.0, &[(0, 0)], |_| (GapCause::MemberLost, 1));
        t.update(10.0, &PLACES, |_| (GapCause::MemberLost, 1));
        // (0, 1) empty from 40 s to 70 s; the report ends at 110 s.
        t.update(40.0, &[(0, 0), (1, 0)], |p| {
            assert_eq!(p, (0, 1), "only the place that went empty is asked");
            (GapCause::ReliefLate, 2)
        });
        t.update(70.0, &PLACES, |_| (GapCause::MemberLost, 1));
        let r = t.report(110.0, vec![]);
        assert_eq!(r.from_s, Some(10.0));
        assert_eq!(r.gaps.len(), 1);
        let g = r.gaps[0];
        assert_eq!(
            (g.coalition, g.sector, g.from_s, g.to_s, g.closed),
            (0, 1, 40.0, 70.0, true)
        );
        assert_eq!((g.why, g.spares), (Some(GapCause::ReliefLate), Some(2)));
        assert_eq!(r.longest_gap_s, 30.0);
        // 100 s from the first full coverage: (0, 1) held 70 s of them.
        assert!((r.places[1].time_weighted - 0.7).abs() < 1e-12);
        assert!((r.time_weighted - 2.7 / 3.0).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn a_place_empty_at_the_end_has_an_open_gap_to_the_end() {
        let mut t = Timeline::new(PLACES.to_vec());
        t.update(0.0, &PLACES, |_| (GapCause::MemberLost, 1));
        t.update(50.0, &[(0, 0), (0, 1)], |_| (GapCause::MemberLost, 1));
        let r = t.report(80.0, vec![]);
        assert_eq!(r.gaps.len(), 1);
        assert_eq!((r.gaps[0].from_s, r.gaps[0].to_s), (50.0, 80.0));
        assert!(!r.gaps[0].closed);
        assert!((r.places[2].time_weighted - 50.0 / 80.0).abs() < 1e-12);
    }

    #[test]
    fn a_handover_without_an_empty_instant_has_no_gap() {
        // One follower leaves a place at the instant another orbits it.
        let mut t = Timeline::new(PLACES.to_vec());
        for k in 0..100 {
            t.update(k as f64, &PLACES, |_| (GapCause::MemberLost, 1));
        }
        let r = t.report(100.0, vec![]);
        assert!(r.gaps.is_empty(), "{r:?}");
        assert_eq!(r.time_weighted, 1.0);
        assert_eq!(r.longest_gap_s, 0.0);
    }
}
