//! The watch over the fleet: fed the datagrams of the ground-station
//! mirror (the vehicles' HEARTBEAT, GLOBAL_POSITION_INT, GPS_RAW_INT,
//! SYS_STATUS and BATTERY_STATUS) and of the swarm (the companions'
//! FW_STATUS, the mapping aircraft's FW_PERIMETER), as `sitl/monitor.py`
//! reads them, and optionally the mission's plan (zones, sector points,
//! the fire as first reported, the staging areas), it makes the
//! [`Picture`] at any instant: who observes each sector, the coverage
//! timeline, the alerts and the summary. Pure: time is a parameter.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use mavlink::dialects::ardupilotmega::MavMessage;

use super::picture::{
    sector_name, Airframe, Alert, AlertKind, Drone, Duty, Picture, Sector, Summary, UNKNOWN_ERROR_M,
};
use super::plan::Plan;
use crate::drone::Phase;
use crate::link::dialect::{FwRole, SwarmMessage, FW_STATUS_DATA};
use crate::link::perimeter::Reassembler;
use crate::link::status::phase_from;
use crate::link::Deframer;
use crate::model::GeoOrigin;

/// Seconds without a frame after which a vehicle counts as lost (its
/// CoT event goes stale, its sector loses its observer): the runner's
/// own [`crate::fleet::report::STATUS_STALE_S`].
pub const LOST_S: f64 = crate::fleet::report::STATUS_STALE_S;

/// Battery percentage at or under which an airborne vehicle is near its
/// reserve: the return reserve ([`crate::coalition::value::RETURN_RESERVE`]
/// of a full battery) and 5 points of margin.
pub const BATTERY_ALERT_PCT: f64 = crate::coalition::value::RETURN_RESERVE * 100.0 + 5.0;

/// Seconds a perimeter update may stay incomplete (some of its chunks
/// heard, not all) before the picture says it was not delivered.
pub const PERIMETER_LATE_S: f64 = 10.0;

/// Points of each drone's short track on the page (one every
/// [`TRACK_EVERY_S`] at most).
pub const TRACK_POINTS: usize = 30;

/// Height above home under which a vehicle counts as on the ground (no
/// separation alert, no battery alert).
const AIRBORNE_M: f64 = 3.0;

/// What is known of one vehicle.
#[derive(Debug, Clone, Default)]
struct Known {
    mav_type: Option<u32>,
    fix: Option<Fix>,
    fixes: u64,
    seen_s: f64,
    ce_m: Option<f64>,
    le_m: Option<f64>,
    geoid_m: f64,
    battery_pct: Option<f64>,
    status: Option<FW_STATUS_DATA>,
    track: VecDeque<(f64, f64)>,
    track_s: f64,
}

#[derive(Debug, Clone, Copy)]
struct Fix {
    lat: f64,
    lon: f64,
    alt_m: f64,
    rel_m: f64,
    vn: f64,
    ve: f64,
}

/// Builds the [`Picture`] from what a ground station hears.
pub struct Watch {
    plan: Plan,
    vehicles: Deframer<MavMessage>,
    swarm: Deframer<SwarmMessage>,
    known: BTreeMap<u8, Known>,
    reassembler: Reassembler,
    perimeter: Vec<Vec<(f64, f64)>>,
    perimeter_update: u32,
    /// Since when an update has been incomplete.
    incomplete_since: Option<f64>,
    /// A publisher's own word that an update did not go out.
    not_delivered: Option<String>,
    /// Sectors learned from FW_STATUS (position of the last report).
    learned: BTreeMap<(usize, usize), (f64, f64)>,
    /// Sectors that had an observer once.
    held_once: BTreeSet<(usize, usize)>,
    coverage: Vec<(f64, f64)>,
    full_at: Option<f64>,
    closest_m: Option<f64>,
    now: f64,
}

impl Watch {
    /// A watch with what the mission planned (`Plan::default()` for none).
    pub fn new(plan: Plan) -> Watch {
        Watch {
            perimeter: plan.perimeter.clone(),
            plan,
            vehicles: Deframer::new(),
            swarm: Deframer::new(),
            known: BTreeMap::new(),
            reassembler: Reassembler::new(),
            perimeter_update: 0,
            incomplete_since: None,
            not_delivered: None,
            learned: BTreeMap::new(),
            held_once: BTreeSet::new(),
            coverage: Vec::new(),
            full_at: None,
            closest_m: None,
            now: 0.0,
        }
    }

    /// One datagram (vehicle or swarm frames, or both) heard at simulated
    /// time `t`. No input panics: what is not a frame is skipped.
    pub fn feed(&mut self, datagram: &[u8], t: f64) {
        self.now = self.now.max(t);
        self.vehicles.push(datagram);
        self.vehicles.finish();
        while let Some((h, _, msg)) = self.vehicles.next() {
            self.vehicle(h.system_id as u8, &msg, t);
        }
        self.swarm.push(datagram);
        self.swarm.finish();
        while let Some((h, _, msg)) = self.swarm.next() {
            match msg {
                SwarmMessage::FW_STATUS(s) => self.status(h.system_id as u8, s, t),
                SwarmMessage::FW_PERIMETER(c) => match self.reassembler.push(h.system_id as u8, &c)
                {
                    Ok(Some(p)) => {
                        self.perimeter = p
                            .perimeter
                            .0
                            .iter()
                            .map(|poly| poly.exterior().0.iter().map(|c| (c.y, c.x)).collect())
                            .collect();
                        self.perimeter_update = p.update;
                        self.incomplete_since = None;
                        self.not_delivered = None;
                    }
                    Ok(None) => {
                        self.incomplete_since.get_or_insert(t);
                    }
                    Err(_) => {}
                },
                _ => {}
            }
        }
    }

    /// The publisher's own word that perimeter update `what` did not go
    /// out (the runner's publish failed); cleared by the next update
    /// received whole.
    pub fn perimeter_not_delivered(&mut self, what: String) {
        self.not_delivered = Some(what);
    }

    fn vehicle(&mut self, sysid: u8, msg: &MavMessage, t: f64) {
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                let ty = hb.mavtype as u32;
                if is_vehicle(ty) {
                    self.known.entry(sysid).or_default().mav_type = Some(ty);
                }
            }
            MavMessage::GLOBAL_POSITION_INT(p) => {
                if p.lat == 0 && p.lon == 0 {
                    return;
                }
                let k = self.known.entry(sysid).or_default();
                let fix = Fix {
                    lat: p.lat as f64 / 1e7,
                    lon: p.lon as f64 / 1e7,
                    alt_m: p.alt as f64 / 1000.0,
                    rel_m: p.relative_alt as f64 / 1000.0,
                    vn: p.vx as f64 / 100.0,
                    ve: p.vy as f64 / 100.0,
                };
                k.fix = Some(fix);
                k.fixes += 1;
                k.seen_s = t;
                if k.track.is_empty() || t >= k.track_s + TRACK_EVERY_S {
                    k.track
                        .push_back((round(fix.lat, 1e6), round(fix.lon, 1e6)));
                    k.track_s = t;
                    if k.track.len() > TRACK_POINTS {
                        k.track.pop_front();
                    }
                }
            }
            MavMessage::GPS_RAW_INT(g) => {
                let k = self.known.entry(sysid).or_default();
                // The receiver's own accuracy when it gives one (mm), else
                // the dilution of precision (x100) times a user range
                // error of 5 m; unknown (UINT16_MAX) stays unknown.
                k.ce_m = if g.h_acc > 0 {
                    Some(g.h_acc as f64 / 1000.0)
                } else if g.eph != u16::MAX {
                    Some(g.eph as f64 / 100.0 * UERE_M)
                } else {
                    None
                };
                k.le_m = if g.v_acc > 0 {
                    Some(g.v_acc as f64 / 1000.0)
                } else if g.epv != u16::MAX {
                    Some(g.epv as f64 / 100.0 * UERE_M)
                } else {
                    None
                };
                // The geoid's height above the ellipsoid, where the
                // receiver reports both altitudes.
                if g.alt_ellipsoid != 0 {
                    k.geoid_m = (i64::from(g.alt_ellipsoid) - i64::from(g.alt)) as f64 / 1000.0;
                }
            }
            MavMessage::SYS_STATUS(s) if s.battery_remaining >= 0 => {
                self.known.entry(sysid).or_default().battery_pct = Some(s.battery_remaining as f64);
            }
            MavMessage::BATTERY_STATUS(s) if s.battery_remaining >= 0 => {
                self.known.entry(sysid).or_default().battery_pct = Some(s.battery_remaining as f64);
            }
            _ => {}
        }
    }

    fn status(&mut self, sysid: u8, s: FW_STATUS_DATA, t: f64) {
        if sysid == 0 {
            return;
        }
        let deg = |x: i32| x as f64 / 1e7;
        if (s.sector_lat != 0 || s.sector_lon != 0) && s.coalition != 255 {
            let at = (deg(s.sector_lat), deg(s.sector_lon));
            match s.role {
                FwRole::FW_ROLE_FOLLOWER if s.sector != 255 => {
                    self.learned
                        .insert((s.coalition as usize, s.sector as usize), at);
                }
                FwRole::FW_ROLE_LEADER => {
                    if let Some(z) = self
                        .plan
                        .zones
                        .iter_mut()
                        .find(|z| z.coalition == s.coalition as usize)
                    {
                        (z.lat, z.lon) = at;
                    }
                }
                _ => {}
            }
        }
        let k = self.known.entry(sysid).or_default();
        // A vehicle not mirrored (a real one on its own link) is placed
        // where its companion says it is.
        if k.fix.is_none() && (s.lat != 0 || s.lon != 0) {
            k.seen_s = t;
            k.fixes += 1;
        }
        k.status = Some(s);
    }

    fn fresh(&self, k: &Known) -> bool {
        self.now - k.seen_s <= LOST_S
    }

    /// The picture at simulated time `t`.
    pub fn picture(&mut self, t: f64) -> Picture {
        self.now = self.now.max(t);
        let origin = self.plan.origin.unwrap_or_else(|| self.first_fix());
        let drones: Vec<Drone> = self
            .known
            .iter()
            .filter_map(|(&id, k)| self.drone(id, k))
            .collect();
        let sectors = self.sectors(&drones);
        for s in sectors.iter().filter(|s| s.observer.is_some()) {
            self.held_once.insert((s.coalition, s.sector));
        }
        let covered = sectors.iter().filter(|s| s.observer.is_some()).count();
        let fraction = if sectors.is_empty() {
            0.0
        } else {
            covered as f64 / sectors.len() as f64
        };
        if self.coverage.last().is_none_or(|&(_, f)| f != fraction) {
            self.coverage.push((self.now, fraction));
        }
        if fraction >= 1.0 {
            self.full_at.get_or_insert(self.now);
        }
        let (close, closest) = self.close_pairs(&origin, &drones);
        if let Some(d) = closest {
            self.closest_m = Some(self.closest_m.map_or(d, |c: f64| c.min(d)));
        }
        let mut alerts = Vec::new();
        for s in &sectors {
            if s.observer.is_none() && self.held_once.contains(&(s.coalition, s.sector)) {
                alerts.push(Alert {
                    kind: AlertKind::SectorUncovered,
                    text: format!(
                        "sector {} has no observer",
                        sector_name(s.coalition, s.sector)
                    ),
                    system_id: None,
                });
            }
        }
        for &(a, b, d) in &close {
            alerts.push(Alert {
                kind: AlertKind::Separation,
                text: format!(
                    "{a} and {b} are {d:.1} m apart (separation {:.0} m)",
                    self.plan.separation_m
                ),
                system_id: Some(a),
            });
        }
        for d in &drones {
            if d.lost {
                let why = match d.phase {
                    Some(Phase::Failed) => "reported failed".to_owned(),
                    _ => format!("silent for {:.0} s", d.age_s),
                };
                alerts.push(Alert {
                    kind: AlertKind::VehicleLost,
                    text: format!("{} lost: {why}", d.system_id),
                    system_id: Some(d.system_id),
                });
            } else if d.alt_rel_m > AIRBORNE_M
                && d.battery_pct.is_some_and(|b| b <= BATTERY_ALERT_PCT)
            {
                alerts.push(Alert {
                    kind: AlertKind::BatteryReserve,
                    text: format!(
                        "{} battery at {:.0} % (reserve {:.0} %)",
                        d.system_id,
                        d.battery_pct.unwrap_or_default(),
                        crate::coalition::value::RETURN_RESERVE * 100.0
                    ),
                    system_id: Some(d.system_id),
                });
            }
        }
        let late = self
            .incomplete_since
            .filter(|&s| self.reassembler.in_progress() > 0 && self.now - s > PERIMETER_LATE_S);
        if let Some(why) = &self.not_delivered {
            alerts.push(Alert {
                kind: AlertKind::PerimeterNotDelivered,
                text: format!("perimeter not delivered: {why}"),
                system_id: None,
            });
        } else if let Some(since) = late {
            alerts.push(Alert {
                kind: AlertKind::PerimeterNotDelivered,
                text: format!(
                    "perimeter update incomplete for {:.0} s: chunks lost",
                    self.now - since
                ),
                system_id: None,
            });
        }
        let summary = Summary {
            drones: drones.len(),
            airborne: drones
                .iter()
                .filter(|d| !d.lost && d.alt_rel_m > AIRBORNE_M)
                .count(),
            lost: drones.iter().filter(|d| d.lost).count(),
            covered,
            sectors: sectors.len(),
            full_coverage_s: self.full_at,
            closest_m: self.closest_m,
            perimeter_updates: self.reassembler.counters().accepted,
        };
        Picture {
            t_s: self.now,
            origin: (origin.lat, origin.lon),
            drones,
            perimeter: self.perimeter.clone(),
            perimeter_update: self.perimeter_update,
            zones: self.plan.zones.clone(),
            sectors,
            staging: self.plan.staging.clone(),
            coverage: self.coverage.clone(),
            alerts,
            summary,
        }
    }

    /// Without a plan, the frame's origin is the first vehicle's position.
    fn first_fix(&self) -> GeoOrigin {
        self.known
            .values()
            .find_map(|k| k.fix)
            .map(|f| GeoOrigin {
                lat: f.lat,
                lon: f.lon,
                alt_m: f.alt_m - f.rel_m,
            })
            .unwrap_or(GeoOrigin {
                lat: 0.0,
                lon: 0.0,
                alt_m: 0.0,
            })
    }

    fn drone(&self, id: u8, k: &Known) -> Option<Drone> {
        let st = k.status.as_ref();
        let deg = |x: i32| x as f64 / 1e7;
        let fix = k.fix.or_else(|| {
            st.filter(|s| s.lat != 0 || s.lon != 0).map(|s| Fix {
                lat: deg(s.lat),
                lon: deg(s.lon),
                alt_m: self.plan.origin.map_or(0.0, |o| o.alt_m) + s.relative_alt as f64 / 1000.0,
                rel_m: s.relative_alt as f64 / 1000.0,
                vn: 0.0,
                ve: 0.0,
            })
        })?;
        let phase = st.and_then(|s| phase_from(s.phase));
        let some = |x: u8| (x != 255).then_some(x as usize);
        let age_s = (self.now - k.seen_s).max(0.0);
        let mut d = Drone {
            system_id: id,
            callsign: String::new(),
            airframe: match k.mav_type {
                Some(t) if FIXED_WING_TYPES.contains(&t) => Airframe::FixedWing,
                Some(_) => Airframe::Rotary,
                None => Airframe::Unknown,
            },
            duty: st.map(|s| match s.role {
                FwRole::FW_ROLE_LEADER => Duty::Leader,
                FwRole::FW_ROLE_FOLLOWER => Duty::Follower,
                _ => Duty::Spare,
            }),
            coalition: st.and_then(|s| some(s.coalition)),
            sector: st.and_then(|s| some(s.sector)),
            phase,
            lat: round(fix.lat, 1e7),
            lon: round(fix.lon, 1e7),
            hae_m: round(fix.alt_m + k.geoid_m, 1e3),
            alt_rel_m: round(fix.rel_m, 1e3),
            ce_m: k.ce_m.unwrap_or(UNKNOWN_ERROR_M),
            le_m: k.le_m.unwrap_or(UNKNOWN_ERROR_M),
            course_deg: round(fix.ve.atan2(fix.vn).to_degrees().rem_euclid(360.0), 1e2),
            speed_mps: round(fix.vn.hypot(fix.ve), 1e2),
            battery_pct: k.battery_pct,
            battery_s: st
                .filter(|s| s.battery_remaining != u16::MAX)
                .map(|s| s.battery_remaining as f64),
            age_s,
            lost: !self.fresh(k) || phase == Some(Phase::Failed),
            track: k.track.iter().copied().collect(),
            fix: k.fixes,
        };
        d.callsign = super::event::callsign(&d);
        Some(d)
    }

    /// The plan's sector points and those the followers reported, each
    /// with its observer: a fresh follower orbiting it.
    fn sectors(&self, drones: &[Drone]) -> Vec<Sector> {
        let mut at: BTreeMap<(usize, usize), (f64, f64)> = self
            .plan
            .sectors
            .iter()
            .map(|&(k, s, lat, lon)| ((k, s), (lat, lon)))
            .collect();
        at.extend(self.learned.iter().map(|(&p, &x)| (p, x)));
        at.into_iter()
            .map(|((k, s), (lat, lon))| Sector {
                coalition: k,
                sector: s,
                lat,
                lon,
                observer: drones
                    .iter()
                    .find(|d| {
                        !d.lost
                            && d.duty == Some(Duty::Follower)
                            && d.phase == Some(Phase::Orbiting)
                            && d.coalition == Some(k)
                            && d.sector == Some(s)
                    })
                    .map(|d| d.system_id),
            })
            .collect()
    }

    /// Pairs of airborne, fresh vehicles closer than the separation:
    /// (system, system, metres), 3D distance in the local frame; and the
    /// closest two of any.
    fn close_pairs(
        &self,
        origin: &GeoOrigin,
        drones: &[Drone],
    ) -> (Vec<(u8, u8, f64)>, Option<f64>) {
        let up: Vec<(u8, f64, f64, f64)> = drones
            .iter()
            .filter(|d| !d.lost && d.alt_rel_m > AIRBORNE_M)
            .map(|d| {
                let p = origin.to_local(d.lat, d.lon);
                (d.system_id, p.x, p.y, d.hae_m)
            })
            .collect();
        let mut out = Vec::new();
        let mut closest: Option<f64> = None;
        for (i, a) in up.iter().enumerate() {
            for b in &up[i + 1..] {
                let d = ((a.1 - b.1).powi(2) + (a.2 - b.2).powi(2) + (a.3 - b.3).powi(2)).sqrt();
                closest = Some(closest.map_or(d, |c| c.min(d)));
                if d < self.plan.separation_m {
                    out.push((a.0, b.0, d));
                }
            }
        }
        (out, closest)
    }
}

/// Simulated seconds between two points of a drone's short track.
pub const TRACK_EVERY_S: f64 = 2.0;

/// `x` to the nearest `1 / per` (the degE7 and millimetres the frames
/// carry, no more digits than that in the page's JSON).
fn round(x: f64, per: f64) -> f64 {
    (x * per).round() / per
}

/// User range error that turns a dilution of precision into metres.
const UERE_M: f64 = 5.0;

/// MAV_TYPE values of fixed-wing airframes, the VTOL types among them
/// (common.xml; the sets `sitl/monitor.py` uses).
const FIXED_WING_TYPES: [u32; 8] = [1, 19, 20, 21, 22, 23, 24, 25];
/// MAV_TYPE values that are no vehicle: GCS, onboard controller, gimbal,
/// camera.
const NOT_A_VEHICLE_TYPES: [u32; 4] = [6, 18, 26, 30];

fn is_vehicle(ty: u32) -> bool {
    ty != 0 && !NOT_A_VEHICLE_TYPES.contains(&ty)
}

#[cfg(test)]
#[path = "watch_tests.rs"]
mod tests;
