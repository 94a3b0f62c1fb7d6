//! A generated incident's fleet, as crews set one up: 1 to 3 staging
//! areas 1 to 8 km outside the perimeter, the followers on pads 10 to 30
//! m apart in rows there, the leaders at a launch site of their own or
//! in a row beside a staging area's pads; 1 to 5 coalitions of 1 to 5
//! sectors and followers for every sector and some spares, 30 drones at
//! most; ArduPlane leaders or multicopter leaders (ArduCopter, PX4), and
//! ArduCopter or PX4 followers.
//!
//! Batteries: 15 to 40 minutes. The mission's time on station T is 10
//! to 20 minutes, and no follower's battery is longer than 2 T - 300 s:
//! a follower is eligible when it can fly out and hold T on its battery
//! (`Requirement::reachable`), so every eligible one is on station 300 s
//! before T, when the simulation stops, and a place the optimum fills is
//! covered at the end. Multicopter leaders carry batteries of at least
//! T + 600 s (up to 40 minutes); fixed-wing leaders fly 1 to 3 hours.

use geo::{Distance, Euclidean, MultiPolygon, Point};
use rand::{Rng, RngExt};

use crate::model::geometry::{from_bearing, Vec2};
use crate::model::mission::Autopilot;

/// Most drones of an incident (keeps a campaign's missions short).
pub const MAX_DRONES: usize = 30;

/// A staging area.
#[derive(Debug, Clone)]
pub struct Staging {
    /// Its position (the first pad), local metres.
    pub at: Vec2,
    /// Its distance outside the perimeter, metres.
    pub outside_m: f64,
    /// The pads' spacing, metres.
    pub spacing_m: f64,
    /// Pads per row.
    pub per_row: usize,
    /// The rows' direction, radians from east.
    pub angle_rad: f64,
}

impl Staging {
    /// Pad `k` (row by row).
    fn pad(&self, k: usize) -> Vec2 {
        let (row, col) = (k / self.per_row, k % self.per_row);
        let along = Vec2::new(self.angle_rad.cos(), self.angle_rad.sin());
        let across = Vec2::new(-along.y, along.x);
        self.at + along * (col as f64 * self.spacing_m) + across * (row as f64 * self.spacing_m)
    }
}

/// Where the leaders stand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LeaderSite {
    /// A launch site of their own, this far outside the perimeter.
    Own {
        /// Metres outside the perimeter.
        outside_m: f64,
    },
    /// In a row beside staging area `k`'s pads.
    Staging(usize),
}

/// One roster entry.
#[derive(Debug, Clone)]
pub struct Entry {
    /// A leader (else a follower).
    pub leader: bool,
    /// Its autopilot.
    pub autopilot: Autopilot,
    /// Where it stands, local metres.
    pub at: Vec2,
    /// Cruise speed, m/s (followers).
    pub speed_mps: f64,
    /// Battery, seconds.
    pub endurance_s: f64,
    /// Camera class (followers).
    pub camera_class: u8,
    /// Highest altitude it may fly, metres (followers).
    pub max_altitude_m: f64,
    /// The comment above it.
    pub note: String,
}

/// The fleet and the coalitions it serves.
#[derive(Debug, Clone)]
pub struct Fleet {
    /// Staging areas.
    pub staging: Vec<Staging>,
    /// Where the leaders stand.
    pub leader_site: LeaderSite,
    /// Leaders first, then followers, in roster order.
    pub entries: Vec<Entry>,
    /// Coalitions.
    pub coalitions: usize,
    /// Sectors per coalition.
    pub sectors: usize,
    /// Zone radius, metres.
    pub radius_m: f64,
    /// Fraction of a zone over the fire.
    pub min_overlap: f64,
    /// Observers' orbit radius, metres.
    pub orbit_radius_m: f64,
    /// Time on station, seconds.
    pub mission_time_s: f64,
    /// Leaders' cruise speed, m/s.
    pub leader_speed_mps: f64,
    /// Leaders' loiter radius, metres.
    pub loiter_radius_m: f64,
    /// The task's highest altitude, metres.
    pub task_altitude_m: f64,
    /// The camera class a task needs, if any.
    pub task_camera_class: Option<u8>,
}

impl Fleet {
    /// The leaders' autopilot family for `[fleet] leader_autopilot`: the
    /// most common among them.
    pub fn leader_autopilot(&self) -> Autopilot {
        most_common(
            self.entries
                .iter()
                .filter(|e| e.leader)
                .map(|e| e.autopilot),
        )
    }

    /// The followers' most common autopilot.
    pub fn follower_autopilot(&self) -> Autopilot {
        most_common(
            self.entries
                .iter()
                .filter(|e| !e.leader)
                .map(|e| e.autopilot),
        )
    }

    /// Followers.
    pub fn followers(&self) -> usize {
        self.entries.iter().filter(|e| !e.leader).count()
    }
}

fn most_common(it: impl Iterator<Item = Autopilot>) -> Autopilot {
    let mut n = [0usize; 3];
    for a in it {
        n[match a {
            Autopilot::Arducopter => 0,
            Autopilot::Arduplane => 1,
            Autopilot::Px4 => 2,
        }] += 1;
    }
    let best = (0..3).max_by_key(|&i| (n[i], 3 - i)).unwrap_or(0);
    [Autopilot::Arducopter, Autopilot::Arduplane, Autopilot::Px4][best]
}

/// A point `d` metres outside `fire` (its nearest point that far), beyond
/// a random vertex of the exterior of its largest polygon.
fn outside_at<R: Rng>(fire: &MultiPolygon<f64>, rng: &mut R, d: f64) -> Vec2 {
    let dist = |p: Vec2| Euclidean.distance(fire, &Point::new(p.x, p.y));
    let all: Vec<Vec2> = fire
        .0
        .iter()
        .flat_map(|p| p.exterior().0.iter().map(|c| Vec2::new(c.x, c.y)))
        .collect();
    let centre = all.iter().sum::<Vec2>() / all.len().max(1) as f64;
    let v = all[rng.random_range(0..all.len())];
    let dir = (v - centre)
        .try_normalize(1e-9)
        .unwrap_or_else(|| from_bearing(rng.random_range(0.0..std::f64::consts::TAU)));
    // Out along the ray until the fire is farther than d, then halve back
    // to it (the distance grows continuously from 0 at the vertex).
    let mut hi = d;
    while dist(v + dir * hi) < d && hi < 1e6 {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..40 {
        let mid = (lo + hi) / 2.0;
        if dist(v + dir * mid) < d {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    v + dir * hi
}

/// A distance of 1 to 8 km, drawn log-uniform (most staging areas lie
/// nearer the fire).
fn staging_distance<R: Rng>(rng: &mut R) -> f64 {
    (rng.random_range(1000f64.ln()..8000f64.ln())).exp()
}

/// Draw the fleet for `fire` (local metres) of `area_m2`.
pub fn draw<R: Rng>(rng: &mut R, fire: &MultiPolygon<f64>, area_m2: f64) -> Fleet {
    let coalitions = rng.random_range(1..=5usize);
    // Leaders, places and at least one spare within MAX_DRONES.
    let most_sectors = ((MAX_DRONES - coalitions - 1) / coalitions).min(5);
    let sectors = rng.random_range(1..=most_sectors);
    let places = coalitions * sectors;
    let most_spares = (MAX_DRONES - coalitions - places).min((places / 2).max(1));
    let spares = rng.random_range(1..=most_spares);
    let n = places + spares;
    // Zones that fit the fire side by side.
    let fit = (area_m2 / (coalitions as f64 * std::f64::consts::PI)).sqrt();
    let radius_m = (fit * rng.random_range(0.4..0.9))
        .clamp(150.0, 1000.0)
        .round();
    let min_overlap = (rng.random_range(0.5..0.9f64) * 100.0).round() / 100.0;
    let orbit_radius_m = rng.random_range(20..=40) as f64;
    let mission_time_s = 60.0 * rng.random_range(10..=20) as f64;
    let battery_max = (2.0 * mission_time_s - 300.0).min(2400.0);

    let count = rng.random_range(1..=3usize);
    let staging: Vec<Staging> = (0..count)
        .map(|_| {
            let outside_m = staging_distance(rng);
            Staging {
                at: outside_at(fire, rng, outside_m),
                outside_m,
                spacing_m: rng.random_range(10..=30) as f64,
                per_row: rng.random_range(3..=6),
                angle_rad: rng.random_range(0.0..std::f64::consts::TAU),
            }
        })
        .collect();
    // Each staging area gets at least one follower, the others at random.
    let mut area_of: Vec<usize> = (0..n)
        .map(|j| {
            if j < count {
                j
            } else {
                rng.random_range(0..count)
            }
        })
        .collect();
    area_of.sort();

    let plane_leaders = rng.random_bool(0.5);
    // 0: all ArduCopter, 1: all PX4, 2: either, drone by drone.
    let copter_mix = |rng: &mut R, mode: u8| match mode {
        0 => Autopilot::Arducopter,
        1 => Autopilot::Px4,
        _ => {
            if rng.random_bool(0.5) {
                Autopilot::Arducopter
            } else {
                Autopilot::Px4
            }
        }
    };
    let leader_mode = rng.random_range(0..3u8);
    let follower_mode = rng.random_range(0..3u8);
    let leader_site = if rng.random_bool(0.4) {
        LeaderSite::Own {
            outside_m: staging_distance(rng),
        }
    } else {
        LeaderSite::Staging(rng.random_range(0..count))
    };
    let name = |k: usize| (b'A' + k as u8) as char;
    let mut entries = Vec::with_capacity(coalitions + n);
    // The leaders: a row of their own, 30-60 m apart (a plane needs room
    // to launch), or 10-30 m for multicopters.
    let leader_spacing = if plane_leaders {
        rng.random_range(30..=60) as f64
    } else {
        rng.random_range(10..=30) as f64
    };
    let (leader_row, leader_angle, leader_note) = match leader_site {
        LeaderSite::Own { outside_m } => (
            outside_at(fire, rng, outside_m),
            rng.random_range(0.0..std::f64::consts::TAU),
            format!(
                "Leaders' launch site, {:.1} km outside the perimeter.",
                outside_m / 1000.0
            ),
        ),
        LeaderSite::Staging(k) => {
            let s = &staging[k];
            let rows = area_of
                .iter()
                .filter(|&&a| a == k)
                .count()
                .div_ceil(s.per_row);
            // A gap of one to three pad spacings beyond the last row.
            let gap = s.spacing_m * rng.random_range(1..=3) as f64;
            let across = Vec2::new(-s.angle_rad.sin(), s.angle_rad.cos());
            (
                s.at + across * ((rows.max(1) - 1) as f64 * s.spacing_m + gap),
                s.angle_rad,
                format!("Leaders beside staging area {}'s pads.", name(k)),
            )
        }
    };
    for k in 0..coalitions {
        let autopilot = if plane_leaders {
            Autopilot::Arduplane
        } else {
            copter_mix(rng, leader_mode)
        };
        let endurance_s = if plane_leaders {
            60.0 * rng.random_range(60..=180) as f64
        } else {
            let lo = (mission_time_s + 600.0).min(2400.0);
            (rng.random_range(lo..=2400.0) / 60.0).round() * 60.0
        };
        let along = Vec2::new(leader_angle.cos(), leader_angle.sin());
        entries.push(Entry {
            leader: true,
            autopilot,
            at: leader_row + along * (k as f64 * leader_spacing),
            speed_mps: 0.0,
            endurance_s,
            camera_class: 0,
            max_altitude_m: 0.0,
            note: leader_note.clone(),
        });
    }
    let mut pad = vec![0usize; count];
    for &k in &area_of {
        let s = &staging[k];
        let at = s.pad(pad[k]);
        pad[k] += 1;
        entries.push(Entry {
            leader: false,
            autopilot: copter_mix(rng, follower_mode),
            at,
            speed_mps: rng.random_range(16..=30) as f64 / 2.0,
            endurance_s: 60.0 * (rng.random_range(900.0..=battery_max) / 60.0).floor(),
            camera_class: rng.random_range(1..=3),
            max_altitude_m: 10.0 * rng.random_range(10..=40) as f64,
            note: format!(
                "Staging area {}, {:.1} km outside the perimeter, pads {} m apart.",
                name(k),
                s.outside_m / 1000.0,
                s.spacing_m
            ),
        });
    }
    let leader_speed_mps = if plane_leaders {
        rng.random_range(18..=24) as f64
    } else {
        rng.random_range(10..=15) as f64
    };
    Fleet {
        staging,
        leader_site,
        entries,
        coalitions,
        sectors,
        radius_m,
        min_overlap,
        orbit_radius_m,
        mission_time_s,
        leader_speed_mps,
        loiter_radius_m: if plane_leaders {
            rng.random_range(60..=100) as f64
        } else {
            rng.random_range(40..=80) as f64
        },
        task_altitude_m: [100.0, 120.0, 150.0][rng.random_range(0..3)],
        task_camera_class: rng.random_bool(0.3).then_some(2),
    }
}
