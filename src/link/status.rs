//! FW_STATUS <-> [`Status`]: a companion's report of itself on the swarm
//! link. The companion encodes it; the runner decodes what the radio medium
//! carries when the companions are processes of their own, as a ground
//! station would.

use super::dialect::{FwPhase, FwRole, FW_STATUS_DATA};
use super::swarm::SwarmIds;
use crate::coalition::protocol::Addr;
use crate::coalition::Instance;
use crate::drone::clearance::{Point, Reservation};
use crate::drone::{Phase, Role, Status};
use crate::model::Vec2;

/// The FW_STATUS of `s` at `now` (seconds since the companion started).
pub fn to_wire(s: &Status, inst: &Instance, ids: &SwarmIds, now: f64) -> FW_STATUS_DATA {
    let origin = inst.scenario.origin;
    let e7 = |x: f64| (x * 1e7).round() as i32;
    let (lat, lon, alt) = s.position.unwrap_or((0.0, 0.0, 0.0));
    let (slat, slon) = s
        .station
        .map(|(x, y)| origin.to_wgs84(Vec2::new(x, y)))
        .unwrap_or((0.0, 0.0));
    FW_STATUS_DATA {
        time_boot_ms: (now * 1000.0) as u32,
        lat: e7(lat),
        lon: e7(lon),
        relative_alt: (alt * 1000.0) as i32,
        sector_lat: e7(slat),
        sector_lon: e7(slon),
        orbit_radius: if s.sector.is_some() {
            inst.orbit_radius_m as f32
        } else {
            0.0
        },
        battery_remaining: s
            .battery_s
            .map_or(u16::MAX, |b| b.clamp(0.0, (u16::MAX - 1) as f64) as u16),
        role: match s.role {
            _ if s.leads.is_some() => FwRole::FW_ROLE_LEADER,
            Role::Leader(_) => FwRole::FW_ROLE_LEADER,
            Role::Follower(_) if s.sector.is_some() => FwRole::FW_ROLE_FOLLOWER,
            Role::Follower(_) => FwRole::FW_ROLE_SPARE,
        },
        coalition: s.coalition.map_or(255, |c| c as u8),
        sector: s.sector.map_or(255, |c| c as u8),
        phase: phase_of(s.phase),
        leader_system: match s.coalition {
            Some(k) => ids.system_id(Addr::Leader(k as u16)).unwrap_or(0),
            None => 0,
        },
        ..Default::default()
    }
}

/// Quantisation of a reservation's points on the wire (whole metres east
/// and north of the sender): a receiver adds this much to its slack.
pub const RESERVATION_ROUNDING_M: f64 = 1.0;

/// One reservation's fields of an FW_STATUS.
struct Chain<'a> {
    east: &'a mut [i16; 5],
    north: &'a mut [i16; 5],
    up: &'a mut [i16; 5],
    slack: &'a mut [u16; 5],
    hold: &'a mut u8,
    points: &'a mut u8,
}

impl Chain<'_> {
    fn put(self, r: Option<&Reservation>, at: Vec2) {
        let Some(r) = r else { return };
        let sat = |x: f64| x.round().clamp(i16::MIN as f64, i16::MAX as f64) as i16;
        for (i, p) in r.points().iter().enumerate().take(5) {
            self.east[i] = sat(p.xy.x - at.x);
            self.north[i] = sat(p.xy.y - at.y);
            self.up[i] = sat(p.alt_m * 10.0);
            // Rounded up, so that the receiver never reckons less slack.
            self.slack[i] = (p.slack_m * 10.0).ceil().clamp(0.0, u16::MAX as f64) as u16;
        }
        *self.hold = (r.hold_m * 10.0).ceil().clamp(0.0, u8::MAX as f64) as u8;
        *self.points = r.points().len().min(5) as u8;
    }
}

/// Put what the sender holds and asks for ([`crate::drone::clearance`])
/// into `w`, its points relative to the position `w` reports (`origin`:
/// the mission's frame).
pub fn put_reservations(
    w: &mut FW_STATUS_DATA,
    held: Option<&Reservation>,
    pending: Option<&Reservation>,
    origin: &crate::model::GeoOrigin,
) {
    let at = origin.to_local(w.lat as f64 / 1e7, w.lon as f64 / 1e7);
    Chain {
        east: &mut w.held_east,
        north: &mut w.held_north,
        up: &mut w.held_up,
        slack: &mut w.held_slack,
        hold: &mut w.held_hold,
        points: &mut w.held_points,
    }
    .put(held, at);
    Chain {
        east: &mut w.pending_east,
        north: &mut w.pending_north,
        up: &mut w.pending_up,
        slack: &mut w.pending_slack,
        hold: &mut w.pending_hold,
        points: &mut w.pending_points,
    }
    .put(pending, at);
}

/// What an FW_STATUS says its sender holds and asks for, in `origin`'s
/// frame; nothing without a position.
pub fn reservations(
    w: &FW_STATUS_DATA,
    origin: &crate::model::GeoOrigin,
) -> (Option<Reservation>, Option<Reservation>) {
    if w.lat == 0 && w.lon == 0 {
        return (None, None);
    }
    let at = origin.to_local(w.lat as f64 / 1e7, w.lon as f64 / 1e7);
    let chain = |e: &[i16; 5], n: &[i16; 5], u: &[i16; 5], slack: &[u16; 5], hold: u8, k: u8| {
        if k == 0 {
            return None;
        }
        let pts: Vec<Point> = (0..(k as usize).min(5))
            .map(|i| {
                Point::new(at + Vec2::new(e[i] as f64, n[i] as f64), u[i] as f64 / 10.0)
                    .with_slack(slack[i] as f64 / 10.0 + RESERVATION_ROUNDING_M)
            })
            .collect();
        Some(Reservation::new(&pts, hold as f64 / 10.0))
    };
    (
        chain(
            &w.held_east,
            &w.held_north,
            &w.held_up,
            &w.held_slack,
            w.held_hold,
            w.held_points,
        ),
        chain(
            &w.pending_east,
            &w.pending_north,
            &w.pending_up,
            &w.pending_slack,
            w.pending_hold,
            w.pending_points,
        ),
    )
}

/// The status in an FW_STATUS from system `sysid` of a fleet of
/// `leaders` coalitions; `None` for system 0 or an unknown phase. The
/// battery percentage is not on the wire (`battery_pct` is `None`).
pub fn from_wire(sysid: u8, w: &FW_STATUS_DATA, leaders: u16, inst: &Instance) -> Option<Status> {
    let s = sysid as u16;
    let role = match s {
        0 => return None,
        s if s <= leaders => Role::Leader(s as usize - 1),
        s => Role::Follower((s - leaders - 1) as usize),
    };
    let origin = inst.scenario.origin;
    let deg = |x: i32| x as f64 / 1e7;
    let some = |x: u8| (x != 255).then_some(x as usize);
    let coalition = some(w.coalition);
    Some(Status {
        role,
        coalition,
        sector: some(w.sector),
        phase: phase_from(w.phase)?,
        position: (w.lat != 0 || w.lon != 0)
            .then(|| (deg(w.lat), deg(w.lon), w.relative_alt as f64 / 1000.0)),
        battery_pct: None,
        battery_s: (w.battery_remaining != u16::MAX).then_some(w.battery_remaining as f64),
        leads: match (role, w.role) {
            (Role::Follower(_), FwRole::FW_ROLE_LEADER) => coalition,
            _ => None,
        },
        station: (w.sector_lat != 0 || w.sector_lon != 0).then(|| {
            let p = origin.to_local(deg(w.sector_lat), deg(w.sector_lon));
            (p.x, p.y)
        }),
    })
}

/// The drone phase of an FW_PHASE.
pub fn phase_from(p: FwPhase) -> Option<Phase> {
    Some(match p {
        FwPhase::FW_PHASE_BOOT => Phase::Boot,
        FwPhase::FW_PHASE_NEGOTIATING => Phase::Negotiating,
        FwPhase::FW_PHASE_TRANSIT => Phase::Transit,
        FwPhase::FW_PHASE_ORBITING => Phase::Orbiting,
        FwPhase::FW_PHASE_LOITERING => Phase::Loitering,
        FwPhase::FW_PHASE_RETURNING => Phase::Returning,
        FwPhase::FW_PHASE_LANDED => Phase::Landed,
        FwPhase::FW_PHASE_FAILED => Phase::Failed,
        #[allow(unreachable_patterns)]
        _ => return None,
    })
}

/// The FW_PHASE of a drone phase.
pub fn phase_of(p: Phase) -> FwPhase {
    match p {
        Phase::Boot => FwPhase::FW_PHASE_BOOT,
        Phase::Negotiating => FwPhase::FW_PHASE_NEGOTIATING,
        Phase::Transit => FwPhase::FW_PHASE_TRANSIT,
        Phase::Orbiting => FwPhase::FW_PHASE_ORBITING,
        Phase::Loitering => FwPhase::FW_PHASE_LOITERING,
        Phase::Returning => FwPhase::FW_PHASE_RETURNING,
        Phase::Landed => FwPhase::FW_PHASE_LANDED,
        Phase::Failed => FwPhase::FW_PHASE_FAILED,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Mission;

    fn instance() -> Instance {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/missions/gcs_small.toml"
        ))
        .unwrap();
        let m = Mission::parse(&text, std::path::Path::new("gcs_small.toml")).unwrap();
        let sc = crate::model::Scenario::generate(&m, m.mission.seed);
        Instance::build(&m, sc)
    }

    #[test]
    fn a_successor_orbiting_its_sector_survives_the_wire() {
        let inst = instance();
        let mut ids = SwarmIds::new(2);
        // Follower 3 (system 6) leads coalition 1.
        assert!(ids.succeed(1, 6, 3));
        let s = Status {
            role: Role::Follower(3),
            coalition: Some(1),
            sector: Some(0),
            phase: Phase::Orbiting,
            position: Some((35.1012345, -111.7456789, 40.25)),
            battery_pct: Some(71.0),
            battery_s: Some(812.6),
            leads: Some(1),
            station: Some((850.0, 920.0)),
        };
        let w = to_wire(&s, &inst, &ids, 12.5);
        assert_eq!(
            (w.role, w.leader_system, w.battery_remaining),
            (FwRole::FW_ROLE_LEADER, 6, 812)
        );
        let back = from_wire(6, &w, 2, &inst).unwrap();
        assert_eq!(back.role, s.role);
        assert_eq!(
            (back.coalition, back.sector, back.leads),
            (Some(1), Some(0), Some(1))
        );
        assert_eq!(back.phase, Phase::Orbiting);
        let (lat, lon, alt) = back.position.unwrap();
        assert!((lat - 35.1012345).abs() < 1e-7 && (lon + 111.7456789).abs() < 1e-7);
        assert!((alt - 40.25).abs() < 1e-3);
        let (x, y) = back.station.unwrap();
        assert!(
            (x - 850.0).abs() < 0.05 && (y - 920.0).abs() < 0.05,
            "{x} {y}"
        );
        assert_eq!((back.battery_s, back.battery_pct), (Some(812.0), None));
        // A spare with nothing: no position, no station, no leadership.
        let spare = Status {
            role: Role::Follower(0),
            coalition: None,
            sector: None,
            phase: Phase::Negotiating,
            position: None,
            battery_pct: None,
            battery_s: None,
            leads: None,
            station: None,
        };
        let w = to_wire(&spare, &inst, &ids, 0.0);
        assert_eq!(w.role, FwRole::FW_ROLE_SPARE);
        assert_eq!(from_wire(3, &w, 2, &inst), Some(spare));
        assert_eq!(from_wire(0, &w, 2, &inst), None);
    }
}
