use super::*;
use crate::link::dialect::FwPhase;
use mavlink::dialects::ardupilotmega as apm;
use mavlink::MavHeader;

fn bytes<M: mavlink::Message>(sysid: u8, compid: u8, msg: &M) -> Vec<u8> {
    let mut b = Vec::new();
    let h = MavHeader {
        system_id: sysid.into(),
        component_id: compid,
        sequence: 0,
    };
    mavlink::write_v2_msg(&mut b, h, msg).unwrap();
    b
}

fn heartbeat(sysid: u8, ty: apm::MavType) -> Vec<u8> {
    bytes(
        sysid,
        1,
        &MavMessage::HEARTBEAT(apm::HEARTBEAT_DATA {
            mavtype: ty,
            ..Default::default()
        }),
    )
}

fn position(sysid: u8, lat: f64, lon: f64, rel_m: f64, vn: f64, ve: f64) -> Vec<u8> {
    bytes(
        sysid,
        1,
        &MavMessage::GLOBAL_POSITION_INT(apm::GLOBAL_POSITION_INT_DATA {
            lat: (lat * 1e7) as i32,
            lon: (lon * 1e7) as i32,
            alt: ((2100.0 + rel_m) * 1000.0) as i32,
            relative_alt: (rel_m * 1000.0) as i32,
            vx: (vn * 100.0) as i16,
            vy: (ve * 100.0) as i16,
            ..Default::default()
        }),
    )
}

fn status(sysid: u8, role: FwRole, k: u8, s: u8, phase: FwPhase) -> Vec<u8> {
    bytes(
        sysid,
        191,
        &SwarmMessage::FW_STATUS(FW_STATUS_DATA {
            role,
            coalition: k,
            sector: s,
            phase,
            sector_lat: (35.11 * 1e7) as i32,
            sector_lon: (-111.74 * 1e7) as i32,
            battery_remaining: 600,
            ..Default::default()
        }),
    )
}

#[test]
fn a_follower_orbiting_observes_its_sector_until_it_falls_silent() {
    let mut w = Watch::new(Plan::default());
    // One datagram with both dialects, as the ground-station relay has.
    let mut d = heartbeat(4, apm::MavType::MAV_TYPE_QUADROTOR);
    d.extend(position(4, 35.11, -111.74, 60.0, 3.0, 4.0));
    d.extend(status(
        4,
        FwRole::FW_ROLE_FOLLOWER,
        0,
        1,
        FwPhase::FW_PHASE_ORBITING,
    ));
    w.feed(&d, 10.0);
    w.feed(&heartbeat(1, apm::MavType::MAV_TYPE_FIXED_WING), 10.0);
    w.feed(&position(1, 35.12, -111.74, 120.0, 20.0, 0.0), 10.0);
    let p = w.picture(10.0);
    assert_eq!(p.drones.len(), 2);
    let d4 = p.drones.iter().find(|d| d.system_id == 4).unwrap();
    assert_eq!(d4.airframe, Airframe::Rotary);
    assert_eq!(d4.duty, Some(Duty::Follower));
    assert_eq!((d4.coalition, d4.sector), (Some(0), Some(1)));
    assert!((d4.speed_mps - 5.0).abs() < 1e-9);
    // North 3, east 4: 53.13 degrees.
    assert!((d4.course_deg - 53.130).abs() < 1e-2, "{}", d4.course_deg);
    assert_eq!(d4.battery_s, Some(600.0));
    let d1 = p.drones.iter().find(|d| d.system_id == 1).unwrap();
    assert_eq!(d1.airframe, Airframe::FixedWing);
    assert_eq!(p.sectors.len(), 1);
    assert_eq!(p.sectors[0].observer, Some(4));
    assert_eq!(p.summary.covered, 1);
    assert_eq!(p.summary.full_coverage_s, Some(10.0));
    assert!(p.alerts.is_empty(), "{:?}", p.alerts);

    // Silent past LOST_S: lost, the sector uncovered, both alerted.
    w.feed(&position(1, 35.12, -111.73, 120.0, 20.0, 0.0), 16.0);
    let p = w.picture(16.0);
    let d4 = p.drones.iter().find(|d| d.system_id == 4).unwrap();
    assert!(d4.lost);
    assert_eq!(p.sectors[0].observer, None);
    let kinds: Vec<AlertKind> = p.alerts.iter().map(|a| a.kind).collect();
    assert!(kinds.contains(&AlertKind::SectorUncovered), "{kinds:?}");
    assert!(kinds.contains(&AlertKind::VehicleLost), "{kinds:?}");
    assert_eq!(p.coverage, vec![(10.0, 1.0), (16.0, 0.0)]);
}

#[test]
fn two_airborne_vehicles_too_close_and_a_low_battery_are_alerted() {
    let mut w = Watch::new(Plan::default());
    w.feed(&position(4, 35.11, -111.74, 60.0, 0.0, 0.0), 1.0);
    // 5 m east of it, same height.
    let east = 5.0 / (111_320.0 * 35.11f64.to_radians().cos());
    w.feed(&position(5, 35.11, -111.74 + east, 60.0, 0.0, 0.0), 1.0);
    let low = bytes(
        5,
        1,
        &MavMessage::SYS_STATUS(apm::SYS_STATUS_DATA {
            battery_remaining: 20,
            ..Default::default()
        }),
    );
    w.feed(&low, 1.0);
    let p = w.picture(1.0);
    let sep: Vec<&Alert> = p
        .alerts
        .iter()
        .filter(|a| a.kind == AlertKind::Separation)
        .collect();
    assert_eq!(sep.len(), 1, "{:?}", p.alerts);
    let closest = p.summary.closest_m.unwrap();
    assert!((closest - 5.0).abs() < 0.1, "{closest}");
    assert!(p
        .alerts
        .iter()
        .any(|a| a.kind == AlertKind::BatteryReserve && a.system_id == Some(5)));
}

#[test]
fn garbage_is_skipped_and_a_perimeter_refusal_is_alerted() {
    let mut w = Watch::new(Plan::default());
    w.feed(&[0xfd, 0xff, 0x00, 0x13, 0x37], 0.0);
    w.feed(&[], 0.0);
    w.perimeter_not_delivered("update 3: no route".into());
    let p = w.picture(1.0);
    assert!(p.drones.is_empty());
    assert_eq!(p.alerts.len(), 1);
    assert_eq!(p.alerts[0].kind, AlertKind::PerimeterNotDelivered);
}

#[test]
fn a_perimeter_update_heard_whole_replaces_the_planned_fire() {
    use geo::{polygon, MultiPolygon};
    let fire = MultiPolygon::new(vec![polygon![
        (x: -111.70, y: 35.10),
        (x: -111.60, y: 35.10),
        (x: -111.60, y: 35.20),
        (x: -111.70, y: 35.20),
    ]]);
    let mut w = Watch::new(Plan::default());
    for c in crate::link::perimeter::to_chunks(3, &fire).unwrap() {
        w.feed(&bytes(255, 190, &SwarmMessage::FW_PERIMETER(c)), 30.0);
    }
    let p = w.picture(30.0);
    assert_eq!(p.perimeter_update, 3);
    assert_eq!(p.summary.perimeter_updates, 1);
    assert_eq!(p.perimeter.len(), 1);
    // Closed ring of the four corners, (lat, lon).
    assert_eq!(p.perimeter[0].len(), 5);
    assert!(
        p.perimeter[0].contains(&(35.2, -111.6)),
        "{:?}",
        p.perimeter
    );
    assert!(p.alerts.is_empty(), "{:?}", p.alerts);
}

#[test]
fn extreme_values_from_a_peer_make_a_picture_and_events_without_a_panic() {
    let mut w = Watch::new(Plan::default());
    let mut d = bytes(
        9,
        1,
        &MavMessage::GPS_RAW_INT(apm::GPS_RAW_INT_DATA {
            alt: i32::MIN,
            alt_ellipsoid: i32::MAX,
            eph: u16::MAX - 1,
            ..Default::default()
        }),
    );
    d.extend(bytes(
        9,
        1,
        &MavMessage::GLOBAL_POSITION_INT(apm::GLOBAL_POSITION_INT_DATA {
            lat: i32::MAX,
            lon: i32::MIN,
            alt: i32::MAX,
            relative_alt: i32::MIN,
            vx: i16::MIN,
            vy: i16::MAX,
            ..Default::default()
        }),
    ));
    d.extend(bytes(
        9,
        191,
        &SwarmMessage::FW_STATUS(FW_STATUS_DATA {
            role: FwRole::FW_ROLE_FOLLOWER,
            coalition: 254,
            sector: 254,
            sector_lat: i32::MIN,
            sector_lon: i32::MAX,
            ..Default::default()
        }),
    ));
    w.feed(&d, f64::MAX);
    w.feed(&d[..d.len() / 2], -1.0);
    let p = w.picture(f64::MAX);
    assert_eq!(p.drones.len(), 1);
    for e in crate::cot::event::shapes(&p, u64::MAX / 2)
        .into_iter()
        .chain(p.drones.iter().map(|d| crate::cot::event::drone(d, 0)))
    {
        assert!(crate::cot::xml::encode(&e).ends_with("</event>"));
        assert!(crate::cot::proto::mesh(&e).len() > 3);
    }
}
