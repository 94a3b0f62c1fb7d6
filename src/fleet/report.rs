//! What the runner learns from the companions' reports while the mission
//! flies: coverage over time (a place is covered while its follower orbits
//! it), the distance each drone flew, battery left, and the flown
//! assignment against the centralized optimum. Pure: fed statuses and times.

use std::collections::BTreeMap;

use serde::Serialize;

use super::coverage::{CoverageReport, GapCause, Timeline};
use super::radio::RadioStats;
use crate::coalition::assignment::Assigned;
use crate::coalition::Instance;
use crate::drone::{Phase, Role, Status};
use crate::model::mission::Autopilot;
use crate::model::Vec2;

/// The runner's running view of the fleet.
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    places: usize,
    last: BTreeMap<u8, Status>,
    pos: BTreeMap<u8, Vec2>,
    /// Metres flown per system id (from 1 Hz positions).
    pub flown_m: BTreeMap<u8, f64>,
    /// Track of each system id, local metres, one point per report.
    pub tracks: BTreeMap<u8, Vec<Vec2>>,
    /// (simulated s, covered fraction), on every change.
    pub coverage: Vec<(f64, f64)>,
    /// Simulated time of the first full coverage.
    pub full_at: Option<f64>,
    /// Simulated time when every place first had a member (formation).
    pub formed_at: Option<f64>,
    /// Since when the coverage is full now.
    pub full_since: Option<f64>,
    /// (simulated s lost, simulated s restored) of every loss of full coverage.
    pub restorations: Vec<(f64, Option<f64>)>,
    /// Every leader succession, in the order the runner first heard it.
    pub successions: Vec<Succession>,
    /// Since when every coalition has had a leader on station, without a
    /// break.
    pub led_since: Option<f64>,
    /// Per system id on station as a coalition's leader: the compass bearing
    /// from its station to it at its last report, and the angle it has
    /// swept clockwise round its station since it came on station, radians.
    pub laps: BTreeMap<u8, (f64, f64)>,
    coalitions: usize,
    seen: BTreeMap<u8, f64>,
    now: f64,
    timeline: Timeline,
    /// The orbiting followers (system ids) of each place at the last tick.
    holders: BTreeMap<(usize, usize), Vec<u8>>,
    /// Every handover: a place's follower left it while another orbited it.
    pub handovers: Vec<Handover>,
    /// `eligible[j][k]`: follower `j` meets coalition `k`'s needs and
    /// reaches it for a stint, by the fire report.
    eligible: Vec<Vec<bool>>,
}

/// A place handed from one follower to another with no gap: the one that
/// left stopped orbiting while the other orbited it (a relief, or a
/// replacement that arrived before the member it replaced left).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Handover {
    /// The coalition.
    pub coalition: usize,
    /// Its sector.
    pub sector: usize,
    /// System id of the follower that left.
    pub from: u8,
    /// System id of the follower that held on.
    pub to: u8,
    /// Simulated seconds when the first stopped orbiting.
    pub at_s: f64,
}

/// A follower that took the lead of a coalition whose leader failed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Succession {
    /// The coalition.
    pub coalition: usize,
    /// The successor's follower index.
    pub follower: usize,
    /// Its system id.
    pub system_id: u8,
    /// Simulated time of its first status as leader, seconds.
    pub at_s: f64,
}

/// Seconds after which a drone's last status no longer counts.
pub const STATUS_STALE_S: f64 = 5.0;

impl Tracker {
    /// A tracker for the places of `inst`.
    pub fn new(inst: &Instance) -> Tracker {
        Tracker {
            places: inst.places().len(),
            coalitions: inst.coalitions.len(),
            timeline: Timeline::new(
                inst.places()
                    .iter()
                    .map(|p| (p.coalition, p.sector))
                    .collect(),
            ),
            eligible: (0..inst.followers().len())
                .map(|j| {
                    (0..inst.coalitions.len())
                        .map(|k| inst.eligible(j, k))
                        .collect()
                })
                .collect(),
            ..Default::default()
        }
    }

    /// Status `s` of system `sysid` at simulated time `t`, its position in the
    /// local frame of `inst`.
    pub fn observe(&mut self, inst: &Instance, t: f64, sysid: u8, s: Status) {
        if let Some((lat, lon, _)) = s.position {
            if lat != 0.0 || lon != 0.0 {
                let p = inst.scenario.origin.to_local(lat, lon);
                if let Some(prev) = self.pos.insert(sysid, p) {
                    *self.flown_m.entry(sysid).or_default() += (p - prev).norm();
                }
                self.tracks.entry(sysid).or_default().push(p);
            }
        }
        if let (Some(k), Role::Follower(j)) = (s.leads, s.role) {
            let known = self
                .successions
                .iter()
                .any(|x| x.coalition == k && x.system_id == sysid);
            if !known {
                self.successions.push(Succession {
                    coalition: k,
                    follower: j,
                    system_id: sysid,
                    at_s: t,
                });
            }
        }
        self.lap(sysid, &s);
        self.last.insert(sysid, s);
        self.seen.insert(sysid, t);
        if self.formed_at.is_none() {
            let mut places: Vec<(usize, usize)> = self
                .last
                .values()
                .filter(|s| matches!(s.role, Role::Follower(_)))
                .filter_map(|s| Some((s.coalition?, s.sector?)))
                .collect();
            places.sort();
            places.dedup();
            if places.len() >= self.places {
                self.formed_at = Some(t);
            }
        }
        self.tick(t);
    }

    /// Advance to simulated time `t`: statuses older than
    /// [`STATUS_STALE_S`] stop counting (a dead drone covers nothing).
    pub fn tick(&mut self, t: f64) {
        self.now = self.now.max(t);
        let flown = self.flown();
        let c = self.fraction(flown.len());
        let held: Vec<(usize, usize)> = flown.iter().map(|a| (a.coalition, a.sector)).collect();
        let mut timeline = std::mem::take(&mut self.timeline);
        timeline.update(self.now, &held, |p| self.gap_cause(p));
        self.timeline = timeline;
        self.note_handovers();
        if self.coverage.last().is_none_or(|(_, f)| *f != c) {
            self.coverage.push((self.now, c));
        }
        if c >= 1.0 {
            self.full_at.get_or_insert(self.now);
            if self.full_since.is_none() {
                self.full_since = Some(self.now);
                if let Some(r) = self.restorations.last_mut().filter(|r| r.1.is_none()) {
                    r.1 = Some(self.now);
                }
            }
        } else if self.full_since.take().is_some() {
            self.restorations.push((self.now, None));
        }
        if self.leaders_on_station() {
            self.led_since.get_or_insert(self.now);
        } else {
            self.led_since = None;
        }
    }

    /// Why place `p` (coalition, sector) went empty now, from the last
    /// statuses and the followers that orbited it at the last tick, and
    /// the spares (followers negotiating, freshly reported, that the fire
    /// report makes eligible for the coalition).
    fn gap_cause(&self, (k, s): (usize, usize)) -> (GapCause, usize) {
        let fresh = |id: &u8| {
            self.seen
                .get(id)
                .is_some_and(|t| self.now - t <= STATUS_STALE_S)
        };
        let followers = || {
            self.last
                .iter()
                .filter(|(id, st)| fresh(id) && matches!(st.role, Role::Follower(_)))
        };
        let eligible = |r: Role| match r {
            Role::Follower(j) => self.eligible.get(j).and_then(|e| e.get(k)) == Some(&true),
            Role::Leader(_) => false,
        };
        let spares = followers()
            .filter(|(_, st)| st.phase == Phase::Negotiating && eligible(st.role))
            .count();
        let at = |st: &Status| st.coalition == Some(k) && st.sector == Some(s);
        let before = self.holders.get(&(k, s)).cloned().unwrap_or_default();
        let lost = before.iter().any(|id| {
            !fresh(id)
                || self
                    .last
                    .get(id)
                    .is_some_and(|st| st.phase == Phase::Failed)
        });
        let moved = before.iter().any(|id| {
            self.last
                .get(id)
                .is_some_and(|st| st.phase == Phase::Transit && at(st))
        });
        let coming = followers()
            .any(|(id, st)| !before.contains(id) && st.phase == Phase::Transit && at(st));
        let cause = if lost {
            GapCause::MemberLost
        } else if moved {
            GapCause::ZoneMoved
        } else if coming {
            GapCause::ReliefLate
        } else if spares > 0 {
            GapCause::NotYetRecruited
        } else {
            GapCause::NoSpare
        };
        (cause, spares)
    }

    /// The places' orbiting followers now against the last tick's: a
    /// follower that stopped orbiting a place another still orbits handed
    /// it over.
    fn note_handovers(&mut self) {
        let mut now: BTreeMap<(usize, usize), Vec<u8>> = BTreeMap::new();
        for (&id, s) in &self.last {
            let fresh = self
                .seen
                .get(&id)
                .is_some_and(|t| self.now - t <= STATUS_STALE_S);
            if let (true, Phase::Orbiting, Role::Follower(_), Some(c), Some(k)) =
                (fresh, s.phase, s.role, s.coalition, s.sector)
            {
                now.entry((c, k)).or_default().push(id);
            }
        }
        for (&(coalition, sector), before) in &self.holders {
            let Some(after) = now.get(&(coalition, sector)) else {
                continue;
            };
            for &from in before.iter().filter(|f| !after.contains(f)) {
                if let Some(&to) = after.iter().find(|t| before.contains(t)) {
                    self.handovers.push(Handover {
                        coalition,
                        sector,
                        from,
                        to,
                        at_s: self.now,
                    });
                }
            }
        }
        self.holders = now;
    }

    /// Coverage over time and place by place, to the last instant the
    /// tracker was told of.
    pub fn coverage_report(&self) -> CoverageReport {
        self.timeline.report(self.now, self.coverage.clone())
    }

    /// Fraction of the places with an orbiting follower.
    pub fn covered(&self) -> f64 {
        self.fraction(self.flown().len())
    }

    /// `held` places as a fraction of the mission's.
    fn fraction(&self, held: usize) -> f64 {
        if self.places == 0 {
            return 1.0;
        }
        held as f64 / self.places as f64
    }

    /// Places held by orbiting followers.
    pub fn flown(&self) -> Vec<Assigned> {
        self.places_in(&[Phase::Orbiting])
    }

    /// Places orbited, or that a follower is on its way to (freshly
    /// reported): a place whose member is lost in transit is empty from
    /// then, not from the start.
    pub fn attended(&self) -> Vec<Assigned> {
        self.places_in(&[Phase::Orbiting, Phase::Transit])
    }

    fn places_in(&self, phases: &[Phase]) -> Vec<Assigned> {
        let mut v: Vec<Assigned> = self
            .last
            .iter()
            .filter(|(id, _)| {
                self.seen
                    .get(id)
                    .is_some_and(|t| self.now - t <= STATUS_STALE_S)
            })
            .map(|(_, s)| s)
            .filter(|s| phases.contains(&s.phase))
            .filter_map(|s| match (s.role, s.coalition, s.sector) {
                (Role::Follower(j), Some(c), Some(k)) => Some(Assigned {
                    coalition: c,
                    sector: k,
                    drone: j,
                }),
                _ => None,
            })
            .collect();
        v.sort_by_key(|a| (a.coalition, a.sector));
        v.dedup_by_key(|a| (a.coalition, a.sector));
        v
    }

    /// True when every coalition has a leader on station, as freshly
    /// reported: the mission's leader loitering over the centre, or the
    /// successor of a failed one orbiting its sector.
    pub fn leaders_on_station(&self) -> bool {
        let coalitions = self.coalitions;
        let mut led = vec![false; coalitions];
        for (id, s) in &self.last {
            let fresh = self
                .seen
                .get(id)
                .is_some_and(|t| self.now - t <= STATUS_STALE_S);
            let k = match (s.role, s.leads, s.phase) {
                (Role::Leader(k), _, Phase::Loitering) => k,
                (Role::Follower(_), Some(k), Phase::Orbiting) => k,
                _ => continue,
            };
            if fresh && k < coalitions {
                led[k] = true;
            }
        }
        led.iter().all(|&l| l)
    }

    /// Count the angle a leader on station sweeps round its station (the
    /// coalition centre, or a successor's sector point); off station, start
    /// again.
    fn lap(&mut self, sysid: u8, s: &Status) {
        let on_station = matches!(
            (s.role, s.leads, s.phase),
            (Role::Leader(_), _, Phase::Loitering) | (Role::Follower(_), Some(_), Phase::Orbiting)
        );
        let (Some(p), Some((x, y)), true) = (self.pos.get(&sysid), s.station, on_station) else {
            self.laps.remove(&sysid);
            return;
        };
        let b = crate::model::geometry::bearing(p - Vec2::new(x, y));
        let e = self.laps.entry(sysid).or_insert((b, 0.0));
        let d = (b - e.0 + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        *e = (b, e.1 + d);
    }

    /// True when every coalition has a leader on station, freshly reported,
    /// that has flown at least one full clockwise lap round its station;
    /// a coalition whose leader was heard and is gone (silent, failed,
    /// returning, landed) with no successor has none to wait for.
    pub fn leaders_lapped(&self) -> bool {
        let mut done = vec![false; self.coalitions];
        let mut heard = vec![false; self.coalitions];
        let mut alive = vec![false; self.coalitions];
        for (id, s) in &self.last {
            let fresh = self
                .seen
                .get(id)
                .is_some_and(|t| self.now - t <= STATUS_STALE_S);
            let k = match (s.role, s.leads) {
                (Role::Leader(k), _) | (Role::Follower(_), Some(k)) => k,
                _ => continue,
            };
            let lapped = self
                .laps
                .get(id)
                .is_some_and(|(_, swept)| *swept >= std::f64::consts::TAU);
            if k >= self.coalitions {
                continue;
            }
            heard[k] = true;
            let gone = matches!(s.phase, Phase::Failed | Phase::Returning | Phase::Landed);
            alive[k] |= fresh && !gone;
            if fresh && lapped {
                done[k] = true;
            }
        }
        (0..self.coalitions).all(|k| done[k] || (heard[k] && !alive[k]))
    }

    /// How many places the mission has, every coalition's sectors (a
    /// coalition nobody leads included).
    pub fn places(&self) -> usize {
        self.places
    }

    /// Members per coalition among the places flown now.
    pub fn members(&self) -> Vec<usize> {
        let mut members = vec![0usize; self.coalitions];
        for a in self.flown() {
            if let Some(m) = members.get_mut(a.coalition) {
                *m += 1;
            }
        }
        members
    }

    /// Every drone as it last reported, with the distance it flew.
    pub fn drone_reports(&self) -> Vec<DroneReport> {
        self.last
            .iter()
            .map(|(&id, s)| DroneReport {
                system_id: id,
                role: s.role,
                coalition: s.coalition,
                sector: s.sector,
                phase: s.phase,
                flown_m: self.flown_m.get(&id).copied().unwrap_or(0.0),
                battery_pct: s.battery_pct,
                battery_s: s.battery_s,
                station: s.station,
            })
            .collect()
    }

    /// Each coalition zone (centre, radius) as its leader (or successor)
    /// last reported its station; the placed zone before it did.
    pub fn zones(&self, inst: &Instance) -> Vec<(Vec2, f64)> {
        inst.coalitions
            .iter()
            .map(|co| {
                let reported = self.last.values().find_map(|s| {
                    let leads =
                        matches!(s.role, Role::Leader(k) if k == co.id) || s.leads == Some(co.id);
                    match (leads, s.leads, s.station) {
                        // A successor reports its own sector point; its
                        // zone is the coalition's.
                        (true, None, Some((x, y))) => Some(Vec2::new(x, y)),
                        _ => None,
                    }
                });
                (reported.unwrap_or(co.centre), co.radius_m)
            })
            .collect()
    }

    /// Last known position of every system, local metres.
    pub fn positions(&self) -> &BTreeMap<u8, Vec2> {
        &self.pos
    }

    /// The last status of every system.
    pub fn last(&self) -> &BTreeMap<u8, Status> {
        &self.last
    }

    /// When system `sysid` last reported, simulated seconds.
    pub fn seen(&self, sysid: u8) -> Option<f64> {
        self.seen.get(&sysid).copied()
    }
}

/// One drone in the report.
#[derive(Debug, Clone, Serialize)]
pub struct DroneReport {
    /// System id.
    pub system_id: u8,
    /// Role.
    pub role: Role,
    /// Coalition and sector, when it has them.
    pub coalition: Option<usize>,
    /// Sector.
    pub sector: Option<usize>,
    /// Last phase.
    pub phase: Phase,
    /// Metres flown.
    pub flown_m: f64,
    /// Battery left, percent.
    pub battery_pct: Option<f64>,
    /// Flight time left on the battery, seconds (followers).
    pub battery_s: Option<f64>,
    /// The station it last reported, local metres: a leader's zone
    /// centre, a member's sector point.
    pub station: Option<(f64, f64)>,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum End {
    /// The end rule said so: the goal held, every leader lapped, the
    /// faults and the watch over.
    Done,
    /// The wall-time limit passed first: the mission was cut short.
    WallLimit,
    /// SIGINT or SIGTERM.
    Interrupted,
}

/// A place of the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct GoalPlace {
    /// Coalition index.
    pub coalition: usize,
    /// Sector index.
    pub sector: usize,
}

/// The places a run must cover.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Goal {
    /// False: every place of the mission. True (`--partial` on an
    /// infeasible mission): those the centralized optimum fills.
    pub partial: bool,
    /// The places.
    pub places: Vec<GoalPlace>,
}

impl Goal {
    /// Every place of `inst`.
    pub fn every_place(inst: &Instance) -> Goal {
        Goal {
            partial: false,
            places: inst
                .places()
                .iter()
                .map(|p| GoalPlace {
                    coalition: p.coalition,
                    sector: p.sector,
                })
                .collect(),
        }
    }
}

/// What `firewatch run` reports.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Mission name.
    pub mission: String,
    /// Simulated time per wall time: asked, and flown (lowered by the
    /// runner when the host could not keep up, src/fleet/pace.rs).
    pub speedup: super::pace::Speedup,
    /// True when the run ended by its end rule ([`End::Done`]) with every
    /// place of [`RunReport::goal`] covered; false when a limit or a
    /// signal cut it short.
    pub goal_met: bool,
    /// The places the goal is.
    pub goal: Goal,
    /// How the run ended (none for a simulation: its campaign record says).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end: Option<End>,
    /// SIGINT or SIGTERM ended the run: the report holds what was flown
    /// until then.
    pub interrupted: bool,
    /// Simulated seconds from the fire report to full coverage.
    pub full_coverage_s: Option<f64>,
    /// Simulated seconds until every place had a member (as the companions
    /// reported it, at 1 Hz).
    pub formation_s: Option<f64>,
    /// Wall seconds the run took.
    pub wall_s: f64,
    /// Coverage over time (the fraction of places covered at every
    /// change), the time-weighted coverage from the first full coverage to
    /// the end, the longest gap, each place's coverage and every gap.
    pub coverage: CoverageReport,
    /// Members per coalition at the end.
    pub members: Vec<usize>,
    /// Places of the mission (every coalition's sectors).
    pub places: usize,
    /// Places covered, as flown.
    pub flown: Vec<Assigned>,
    /// Straight-line pad-to-place distance of the flown assignment, metres.
    pub flown_assignment_m: f64,
    /// The same for the centralized optimum, metres.
    pub centralized_m: f64,
    /// Metres flown by all followers (their tracks).
    pub followers_flown_m: f64,
    /// Swarm frames the radio medium carried.
    pub radio: RadioStats,
    /// Swarm frames sent per follower, on average.
    pub frames_per_follower: f64,
    /// Frames a leader addressed to another leader.
    pub leader_to_leader: u64,
    /// Swarm frames companions dropped (unsigned, forged, replayed).
    pub swarm_rejected: u64,
    /// Each loss of full coverage after it was first reached (a member
    /// failed) and when it was restored (its replacement orbits), simulated s.
    pub restorations: Vec<(f64, Option<f64>)>,
    /// Leaders that failed and the members that succeeded them.
    pub successions: Vec<Succession>,
    /// Places handed from one follower to another with no gap (reliefs).
    pub handovers: Vec<Handover>,
    /// Companions that ran as processes of their own (`--processes`), 0
    /// when they were tasks of the runner.
    pub companion_processes: usize,
    /// The leaders' loiter radius the mission asks for, metres.
    pub leader_loiter_radius_m: f64,
    /// The radius the leaders' autopilot flies for it at their altitude,
    /// metres: what a check of the leaders' circles must expect (ArduPlane:
    /// [`crate::autopilot::flown_loiter_radius`]; the asked radius for
    /// multicopters).
    pub leader_flown_radius_m: f64,
    /// The closest approach of two airborne vehicles, and the pairs that
    /// came closer than `fleet.separation_m`, from the vehicles' own
    /// GLOBAL_POSITION_INT reports.
    pub separation: crate::model::separation::SeparationReport,
    /// Every drone.
    pub drones: Vec<DroneReport>,
    /// Every perimeter in force: the updates published while the fire
    /// grew and the ones an operator pushed, each with its source, the
    /// fire's area, each zone's overlap and who holds it
    /// ([`crate::fleet::perimeters`]); none for a fire that stands still
    /// and nobody pushed.
    pub perimeters: Vec<crate::fleet::fire::PerimeterRecord>,
    /// Tracks by system id, local metres (in the GeoJSON, not the JSON).
    #[serde(skip)]
    pub tracks: BTreeMap<u8, Vec<Vec2>>,
}

/// `n` and `noun`, plural unless `n` is 1 ("1 gap", "2 gaps", "3
/// processes").
pub fn count(n: usize, noun: &str) -> String {
    match n {
        1 => format!("1 {noun}"),
        _ if noun.ends_with('s') => format!("{n} {noun}es"),
        _ if noun.ends_with("py") => format!("{n} {}ies", &noun[..noun.len() - 1]),
        _ => format!("{n} {noun}s"),
    }
}

/// `x` rounded to a whole number for printing, never -0 (which `{:.0}`
/// prints for -0.0 and for small negative sums).
pub fn whole(x: f64) -> f64 {
    let r = x.round();
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// The radius the leaders fly for a loiter of `radius_m` at `alt_amsl_m`
/// metres above sea level, by their autopilot.
pub fn leader_flown_radius(autopilot: Autopilot, radius_m: f64, alt_amsl_m: f64) -> f64 {
    match autopilot {
        Autopilot::Arduplane => crate::autopilot::flown_loiter_radius(radius_m, alt_amsl_m),
        Autopilot::Arducopter | Autopilot::Px4 => radius_m,
    }
}

impl RunReport {
    /// What formed: when every place first had a member (committed, in
    /// flight or orbiting), and which coalitions had an orbiting member on
    /// every sector at the end (`members`; coalitions named as mission.png
    /// names their leaders, `L1` ...).
    fn formation_line(&self) -> String {
        let sectors = |k: usize| {
            let n = self
                .coverage
                .held
                .iter()
                .filter(|p| p.coalition == k)
                .count();
            if n > 0 {
                n
            } else {
                self.places / self.members.len().max(1)
            }
        };
        let name = |k: usize| format!("L{}", k + 1);
        let (formed, short): (Vec<usize>, Vec<usize>) =
            (0..self.members.len()).partition(|&k| self.members[k] >= sectors(k));
        let when = match self.formation_s {
            Some(t) => format!(
                "every place had a member (holding it or flying to it) at {t:.1} s (simulated)"
            ),
            None => "never every place with a member at once".to_owned(),
        };
        let end = if short.is_empty() {
            "at the end a member orbited every sector of every coalition".to_owned()
        } else {
            let listed: Vec<String> = short
                .iter()
                .map(|&k| format!("{} {} of {}", name(k), self.members[k], sectors(k)))
                .collect();
            let ok: Vec<String> = formed.iter().map(|&k| name(k)).collect();
            format!(
                "at the end sectors orbited by a member: {}; every sector orbited: {}",
                listed.join(", "),
                if ok.is_empty() {
                    "none".to_owned()
                } else {
                    ok.join(", ")
                }
            )
        };
        format!("formation: {when}; {end}\n")
    }

    /// The human summary.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let full = self.full_coverage_s.map_or("not reached".to_owned(), |t| {
            format!("{t:.1} s (simulated)")
        });
        let pace = if self.speedup.asked.is_finite() {
            format!("at {}x", self.speedup.asked)
        } else {
            "unpaced (simulated as fast as it computes)".to_owned()
        };
        s += &format!(
            "mission {}: full coverage {full}, {:.1} s of wall time {pace}\n",
            self.mission, self.wall_s
        );
        if self.speedup.flown_min < self.speedup.asked * 0.95 {
            s += &format!(
                "speedup: {}x asked, {:.1}x flown on average, {:.1}x at the slowest (the host could not keep up)\n",
                self.speedup.asked, self.speedup.flown_mean, self.speedup.flown_min
            );
        }
        s += &self.formation_line();
        s += &format!(
            "coverage: {} of {} places held at the end; members per coalition {:?}\n",
            self.flown.len(),
            self.places,
            self.members
        );
        if let Some(from) = self.coverage.from_s {
            let longest = self
                .coverage
                .gaps
                .iter()
                .max_by(|a, b| a.secs().total_cmp(&b.secs()))
                .map_or(String::new(), |g| {
                    format!(
                        " ({})",
                        crate::report::fig3::place_name(g.coalition, g.sector)
                    )
                });
            s += &format!(
                "watch: time-weighted coverage {:.4} from {from:.1} s to {:.1} s (simulated), {}, the longest {:.1} s{longest}; {} without a gap\n",
                self.coverage.time_weighted,
                self.coverage.to_s,
                count(self.coverage.gaps.len(), "gap"),
                self.coverage.longest_gap_s,
                count(self.handovers.len(), "handover")
            );
            let mut causes: BTreeMap<&str, usize> = BTreeMap::new();
            for g in &self.coverage.gaps {
                let why = match g.why {
                    Some(GapCause::MemberLost) => "member lost",
                    Some(GapCause::ZoneMoved) => "zone moved",
                    Some(GapCause::ReliefLate) => "relief late",
                    Some(GapCause::NotYetRecruited) => "not yet recruited",
                    Some(GapCause::NoSpare) => "no spare",
                    None => "not held at first full coverage",
                };
                *causes.entry(why).or_default() += 1;
            }
            if !causes.is_empty() {
                let list: Vec<String> = causes.iter().map(|(w, n)| format!("{n} {w}")).collect();
                s += &format!("gaps: {}\n", list.join(", "));
            }
        }
        s += &format!(
            "leaders: loiter radius {:.0} m asked, {:.1} m as their autopilot flies it\n",
            self.leader_loiter_radius_m, self.leader_flown_radius_m
        );
        // The gap only means something when the flown assignment held
        // every place: one holding fewer flew less without being better.
        let gap = if self.flown.len() < self.places {
            format!(
                "no gap: {} of {} places held",
                self.flown.len(),
                self.places
            )
        } else if self.centralized_m > 0.0 {
            format!(
                "{:+.2} %",
                (self.flown_assignment_m / self.centralized_m - 1.0) * 100.0
            )
        } else {
            "+0.00 %".to_owned()
        };
        s += &format!(
            "distance pad -> place: flown {:.0} m, centralized optimum {:.0} m ({gap}); tracks {:.0} m\n",
            whole(self.flown_assignment_m),
            whole(self.centralized_m),
            whole(self.followers_flown_m)
        );
        s += &format!(
            "swarm: {} sent ({:.1} per follower), {} delivered, {} lost by the radio in the air, {} out of range, {} dropped by a full transmit queue before sending, {} leader-to-leader, {} rejected\n",
            count(self.radio.frames as usize, "frame"),
            self.frames_per_follower,
            count(self.radio.delivered as usize, "copy"),
            self.radio.lost,
            self.radio.out_of_range,
            self.radio.overflow,
            self.leader_to_leader,
            self.swarm_rejected
        );
        // Grown updates are many in a long watch: the last one, and every
        // push.
        let last_grown = self
            .perimeters
            .iter()
            .rposition(|p| p.source == crate::fleet::perimeters::Source::Grown);
        for (i, p) in self.perimeters.iter().enumerate() {
            let pushed = p.source == crate::fleet::perimeters::Source::Pushed;
            if !pushed && Some(i) != last_grown {
                continue;
            }
            s += &format!(
                "perimeter update {} ({}) at {:.1} s: {} vertices, {:.2} km², zone overlaps [{}]; held by {} drones\n",
                p.update,
                if pushed { "pushed" } else { "grown, the last" },
                p.t_s,
                p.vertices,
                p.area_m2 / 1e6,
                p.overlaps
                    .iter()
                    .map(|o| format!("{o:.2}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                p.held_by.len()
            );
        }
        let sep = &self.separation;
        match sep.closest {
            Some(c) => {
                s += &format!(
                    "separation: closest approach {:.1} m (systems {} and {} at {:.1} s); {} closer than {:.0} m\n",
                    c.distance_m,
                    c.a,
                    c.b,
                    c.t_s,
                    count(sep.pairs_closer.len(), "pair"),
                    sep.min_m
                )
            }
            None => s += "separation: never two vehicles airborne at once\n",
        }
        let r = &self.radio;
        s += &format!(
            "radio channel: busiest second at {:.1} s: {:.1} % airtime, {}; in all {:.1} s of airtime for {} bytes, frames waited {:.2} s for the channel (at most {:.3} s), {} never sent (the sender's transmit queue was full)\n",
            r.busiest_second.start_s,
            r.busiest_second.airtime_fraction * 100.0,
            count(r.busiest_second.frames as usize, "frame"),
            r.airtime_s,
            r.bytes,
            r.channel_wait_s,
            r.max_channel_wait_s,
            count(r.overflow as usize, "frame")
        );
        for (lost, back) in &self.restorations {
            match back {
                Some(b) => s += &format!("coverage lost at {lost:.0} s, restored at {b:.0} s (a replacement took the sector)\n"),
                None => s += &format!("coverage lost at {lost:.0} s, not restored\n"),
            }
        }
        for x in &self.successions {
            s += &format!(
                "leader of coalition {} lost: follower {} (system {}) leads it since {:.0} s\n",
                x.coalition, x.follower, x.system_id, x.at_s
            );
        }
        let lowest = |v: Vec<f64>| v.into_iter().reduce(f64::min);
        let pct = lowest(self.drones.iter().filter_map(|d| d.battery_pct).collect());
        let secs = lowest(self.drones.iter().filter_map(|d| d.battery_s).collect());
        match (pct, secs) {
            (Some(p), Some(t)) => {
                s += &format!("battery left: lowest {p:.0} %; least flight time left {t:.0} s\n")
            }
            (Some(p), None) => s += &format!("battery left: lowest {p:.0} %\n"),
            (None, Some(t)) => s += &format!("battery left: least flight time left {t:.0} s\n"),
            (None, None) => {}
        }
        if self.companion_processes > 0 {
            s += &format!(
                "companions: {} of their own\n",
                count(self.companion_processes, "process")
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Mission, Scenario};

    #[test]
    fn counts_are_singular_for_one_and_minus_zero_prints_as_zero() {
        assert_eq!(count(1, "gap"), "1 gap");
        assert_eq!(count(0, "gap"), "0 gaps");
        assert_eq!(count(2, "handover"), "2 handovers");
        assert_eq!(count(1, "process"), "1 process");
        assert_eq!(count(3, "process"), "3 processes");
        assert_eq!(format!("{:.0}", whole(-0.0)), "0");
        assert_eq!(format!("{:.0}", whole(-0.3)), "0");
        assert_eq!(format!("{:.0}", whole(-2.6)), "-3");
        assert_eq!(format!("{:.0}", whole(1234.4)), "1234");
    }

    #[test]
    fn formation_names_the_coalitions_short_of_members_and_a_short_run_has_no_gap() {
        let text = include_str!("../../tests/missions/gcs_small.toml");
        let mission = Mission::parse(text, std::path::Path::new("gcs_small.toml")).unwrap();
        let limit = crate::sim::default_limit_s(&mission);
        let mut r = crate::sim::simulate(&mission, 0, &[], limit)
            .unwrap()
            .report;
        assert!(r.formation_s.is_some(), "formed");
        let s = r.summary();
        assert!(
            s.contains("; at the end a member orbited every sector of every coalition\n"),
            "{s}"
        );
        assert!(!s.contains("inf") && !s.contains("NaN"), "{s}");
        // As after an interrupt: coalition 2's members gone, one place
        // held.
        r.members = vec![2, 0];
        r.flown.truncate(1);
        let s = r.summary();
        assert!(
            s.contains(
                "at the end sectors orbited by a member: L2 0 of 2; every sector orbited: L1\n"
            ),
            "{s}"
        );
        assert!(s.contains("(no gap: 1 of 4 places held)"), "{s}");
        assert_eq!(count(2, "copy"), "2 copies");
    }

    #[test]
    fn a_leader_counts_as_lapped_after_a_full_clockwise_turn_on_station() {
        let text = include_str!("../../tests/missions/gcs_small.toml");
        let mission = Mission::parse(text, std::path::Path::new("gcs_small.toml")).unwrap();
        let inst = Instance::build(&mission, Scenario::generate(&mission, mission.mission.seed));
        let mut t = Tracker::new(&inst);
        let o = inst.scenario.origin;
        let centre = Vec2::new(2000.0, 2000.0);
        let report = |t: &mut Tracker, sysid: u8, k: usize, bearing_deg: f64, at: f64| {
            let p = centre + crate::model::geometry::from_bearing(bearing_deg.to_radians()) * 80.0;
            let (lat, lon) = o.to_wgs84(p);
            let s = Status {
                role: Role::Leader(k),
                coalition: Some(k),
                sector: None,
                phase: Phase::Loitering,
                position: Some((lat, lon, 120.0)),
                battery_pct: None,
                battery_s: None,
                leads: None,
                station: Some((centre.x, centre.y)),
            };
            t.observe(&inst, at, sysid, s);
        };
        let leaders = inst.coalitions.len();
        // Every leader turns clockwise 30 degrees a second; leader 1 only
        // counter-clockwise at first.
        for step in 0..=12 {
            for k in 0..leaders {
                let b = if k == 0 { -30.0 } else { 30.0 } * step as f64;
                report(&mut t, k as u8 + 1, k, b, step as f64);
            }
        }
        assert!(!t.leaders_lapped(), "leader 1 turned the wrong way");
        for step in 13..=25 {
            for k in 0..leaders {
                report(&mut t, k as u8 + 1, k, 30.0 * step as f64, step as f64);
            }
        }
        assert!(!t.leaders_lapped(), "leader 1 is back where it started");
        for step in 26..=38 {
            for k in 0..leaders {
                report(&mut t, k as u8 + 1, k, 30.0 * step as f64, step as f64);
            }
        }
        assert!(t.leaders_lapped(), "{:?}", t.laps);
    }
}
