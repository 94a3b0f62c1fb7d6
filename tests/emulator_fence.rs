//! The emulator's fence protocol, as a ground station meets it, in virtual
//! time without sockets: each bad upload gets the ack ArduPilot gives
//! (libraries/GCS_MAVLink/MissionItemProtocol.cpp,
//! MissionItemProtocol_Fence.cpp, libraries/AC_Fence/AC_PolyFence_loader.cpp),
//! never a panic, and leaves the stored fence as it was.

#![allow(deprecated)]

use firewatch::emulator::arducopter::ArduCopter;
use firewatch::emulator::px4::{Px4, LINK_GCS};
use firewatch::emulator::Boot;
use firewatch::model::{GeoOrigin, Vec2};
use mavlink::dialects::ardupilotmega::{
    self as apm, MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType,
};
use mavlink::MavHeader;

const HOME: GeoOrigin = GeoOrigin {
    lat: -35.363261,
    lon: 149.165230,
    alt_m: 584.0,
};
const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};
const OTHER_GCS: MavHeader = MavHeader {
    system_id: 254,
    component_id: 190,
    sequence: 0,
};
const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;

/// A copter, its boot banner read.
fn copter() -> ArduCopter {
    let mut c = ArduCopter::new(1, HOME, 1200.0, 0.0).with_boot(Boot::QUICK);
    while c.poll_transmit().is_some() {}
    c
}

fn drain(c: &mut ArduCopter) -> Vec<MavMessage> {
    std::iter::from_fn(|| c.poll_transmit()).collect()
}

fn count(n: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(apm::MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        mission_type: FENCE,
        opaque_id: 0,
    })
}

/// Vertex `i` of a square of half-side 100 m around home.
fn vertex(seq: u16, i: usize, n: f32) -> apm::MISSION_ITEM_INT_DATA {
    let c = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)][i % 4];
    let (lat, lon) = HOME.to_wgs84(Vec2::new(c.0 * 100.0, c.1 * 100.0));
    apm::MISSION_ITEM_INT_DATA {
        param1: n,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        seq,
        command: MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL,
        mission_type: FENCE,
        ..Default::default()
    }
}

fn acks(out: &[MavMessage]) -> Vec<MavMissionResult> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::MISSION_ACK(a) => {
                assert_eq!(a.mission_type, FENCE);
                Some(a.mavtype)
            }
            _ => None,
        })
        .collect()
}

fn texts(out: &[MavMessage]) -> Vec<String> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("").to_owned()),
            _ => None,
        })
        .collect()
}

/// Upload `items` after MISSION_COUNT(n); everything the copter answered.
fn upload(c: &mut ArduCopter, n: u16, items: &[apm::MISSION_ITEM_INT_DATA]) -> Vec<MavMessage> {
    c.handle(&GCS, &count(n), 1.0);
    let mut out = drain(c);
    for it in items {
        c.handle(&GCS, &MavMessage::MISSION_ITEM_INT(it.clone()), 1.0);
        out.extend(drain(c));
    }
    out
}

fn square() -> Vec<apm::MISSION_ITEM_INT_DATA> {
    (0..4).map(|i| vertex(i as u16, i, 4.0)).collect()
}

#[test]
fn a_good_polygon_is_stored_and_downloads_as_ardupilot_gives_it() {
    let mut c = copter();
    let out = upload(&mut c, 4, &square());
    let requests: Vec<u16> = out
        .iter()
        .filter_map(|m| match m {
            MavMessage::MISSION_REQUEST(r) => Some(r.seq),
            _ => None,
        })
        .collect();
    assert_eq!(requests, vec![0, 1, 2, 3]);
    assert_eq!(acks(&out), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
    c.handle(
        &GCS,
        &MavMessage::MISSION_REQUEST_LIST(apm::MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: FENCE,
        }),
        2.0,
    );
    assert!(matches!(&drain(&mut c)[..], [MavMessage::MISSION_COUNT(n)] if n.count == 4));
    let req = |seq| {
        MavMessage::MISSION_REQUEST_INT(apm::MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: FENCE,
        })
    };
    c.handle(&GCS, &req(2), 2.0);
    let MavMessage::MISSION_ITEM_INT(it) = &drain(&mut c)[0] else {
        panic!("no item")
    };
    let sent = vertex(2, 2, 4.0);
    assert_eq!(
        (it.x, it.y, it.param1, it.command),
        (sent.x, sent.y, 4.0, sent.command)
    );
    // ArduPilot stores no altitude: frame GLOBAL, z 0.
    assert_eq!((it.frame, it.z), (MavFrame::MAV_FRAME_GLOBAL, 0.0));
    c.handle(&GCS, &req(4), 2.0);
    assert_eq!(
        acks(&drain(&mut c)),
        vec![MavMissionResult::MAV_MISSION_INVALID_SEQUENCE]
    );
}

#[test]
fn a_non_fence_command_is_unsupported() {
    let mut c = copter();
    let mut items = square();
    items[1].command = MavCmd::MAV_CMD_NAV_WAYPOINT;
    let out = upload(&mut c, 4, &items);
    // The upload ends at the bad item; the items after it belong to no
    // upload.
    use MavMissionResult::*;
    assert_eq!(
        acks(&out),
        vec![
            MAV_MISSION_UNSUPPORTED,
            MAV_MISSION_ERROR,
            MAV_MISSION_ERROR
        ]
    );
    assert!(c.fence().items().is_empty());
    assert!(!c.fence().receiving(), "the upload ended");
}

#[test]
fn a_vertex_count_mismatch_fails_validation_with_ardupilots_words() {
    let mut c = copter();
    let mut items = square();
    items[2].param1 = 5.0;
    let out = upload(&mut c, 4, &items);
    assert_eq!(acks(&out), vec![MavMissionResult::MAV_MISSION_ERROR]);
    assert_eq!(
        texts(&out),
        vec![
            "Unexpected vertex count want=4 got=5",
            "Fence validation failed"
        ]
    );
    assert!(c.fence().items().is_empty());
}

#[test]
fn fewer_vertices_than_the_polygon_says_is_an_incorrect_item_count() {
    let mut c = copter();
    let out = upload(&mut c, 3, &square()[..3]);
    assert_eq!(acks(&out), vec![MavMissionResult::MAV_MISSION_ERROR]);
    assert_eq!(texts(&out)[0], "Incorrect item count");
}

#[test]
fn out_of_range_latitude_or_a_nan_vertex_count_is_refused() {
    let mut c = copter();
    let mut items = square();
    items[3].x = 950_000_000;
    let out = upload(&mut c, 4, &items);
    assert_eq!(acks(&out), vec![MavMissionResult::MAV_MISSION_ERROR]);
    assert_eq!(texts(&out)[0], "Bad lat or lon");
    let mut items = square();
    items[0].param1 = f32::NAN;
    let out = upload(&mut c, 4, &items[..1]);
    assert_eq!(
        acks(&out),
        vec![MavMissionResult::MAV_MISSION_INVALID_PARAM1]
    );
    let mut items = square();
    items[0].frame = MavFrame::MAV_FRAME_LOCAL_NED;
    let out = upload(&mut c, 4, &items[..1]);
    assert_eq!(
        acks(&out),
        vec![MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME]
    );
    assert!(c.fence().items().is_empty());
}

#[test]
fn out_of_turn_items_too_many_points_and_a_second_uploader() {
    let mut c = copter();
    // More than the store holds.
    c.handle(&GCS, &count(85), 1.0);
    let out = drain(&mut c);
    assert_eq!(acks(&out), vec![MavMissionResult::MAV_MISSION_NO_SPACE]);
    assert_eq!(texts(&out), vec!["Only 84 items are supported"]);
    // An item out of turn: INVALID_SEQUENCE, the upload goes on.
    c.handle(&GCS, &count(4), 1.0);
    drain(&mut c);
    c.handle(&GCS, &MavMessage::MISSION_ITEM_INT(vertex(2, 2, 4.0)), 1.0);
    assert_eq!(
        acks(&drain(&mut c)),
        vec![MavMissionResult::MAV_MISSION_INVALID_SEQUENCE]
    );
    // Another ground station may not start or join.
    c.handle(&OTHER_GCS, &count(4), 1.0);
    assert_eq!(
        acks(&drain(&mut c)),
        vec![MavMissionResult::MAV_MISSION_DENIED]
    );
    let mut it = vertex(0, 0, 4.0);
    it.seq = 0;
    c.handle(&OTHER_GCS, &MavMessage::MISSION_ITEM_INT(it), 1.0);
    assert_eq!(
        acks(&drain(&mut c)),
        vec![MavMissionResult::MAV_MISSION_DENIED]
    );
    // The first one finishes.
    for (i, v) in square().into_iter().enumerate() {
        c.handle(&GCS, &MavMessage::MISSION_ITEM_INT(v), 1.0 + i as f64 * 0.1);
    }
    assert_eq!(
        acks(&drain(&mut c)),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert_eq!(c.fence().items().len(), 4);
}

#[test]
fn a_quiet_uploader_is_asked_again_then_cancelled() {
    let mut c = copter();
    c.handle(&GCS, &count(4), 0.0);
    drain(&mut c);
    let mut out = Vec::new();
    let mut t = 0.0;
    while t < 10.0 {
        t += 0.02;
        c.step(t);
        out.extend(drain(&mut c));
    }
    let asks = out
        .iter()
        .filter(|m| matches!(m, MavMessage::MISSION_REQUEST(r) if r.seq == 0))
        .count();
    assert!(asks >= 7, "asked again every second: {asks}");
    assert_eq!(
        acks(&out),
        vec![MavMissionResult::MAV_MISSION_OPERATION_CANCELLED]
    );
    assert!(texts(&out).contains(&"Fence upload timeout".to_owned()));
    assert!(!c.fence().receiving());
}

#[test]
fn clear_all_empties_the_fence() {
    let mut c = copter();
    upload(&mut c, 4, &square());
    assert_eq!(c.fence().items().len(), 4);
    c.handle(
        &GCS,
        &MavMessage::MISSION_CLEAR_ALL(apm::MISSION_CLEAR_ALL_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: FENCE,
        }),
        2.0,
    );
    assert_eq!(
        acks(&drain(&mut c)),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert!(c.fence().items().is_empty());
}

#[test]
fn px4_asks_with_mission_request_int_and_keeps_the_frame() {
    let mut v = Px4::new(1, HOME, 1200.0, 0.0).with_boot(Boot::QUICK);
    v.handle(LINK_GCS, &GCS, &count(4), 1.0);
    let mut out: Vec<MavMessage> = std::iter::from_fn(|| v.poll_transmit())
        .map(|(_, m)| m)
        .collect();
    for it in square() {
        let mut it = it;
        it.frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        it.z = 30.0;
        v.handle(LINK_GCS, &GCS, &MavMessage::MISSION_ITEM_INT(it), 1.0);
        out.extend(std::iter::from_fn(|| v.poll_transmit()).map(|(_, m)| m));
    }
    let int_requests = out
        .iter()
        .filter(|m| matches!(m, MavMessage::MISSION_REQUEST_INT(_)))
        .count();
    assert_eq!(int_requests, 4);
    assert_eq!(acks(&out), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
    let stored = &v.fence().items()[0];
    assert_eq!(
        (stored.frame, stored.z),
        (MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT, 30.0)
    );
}

#[test]
fn do_fence_enable_turns_the_fence_on_without_the_parameter() {
    use firewatch::emulator::command_long;
    use mavlink::dialects::ardupilotmega::MavResult;
    let mut c = copter();
    let fence_enable = |c: &mut ArduCopter, p1: f32| {
        c.handle(
            &GCS,
            &command_long(
                1,
                MavCmd::MAV_CMD_DO_FENCE_ENABLE,
                [p1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            1.0,
        );
        drain(c)
            .into_iter()
            .find_map(|m| match m {
                MavMessage::COMMAND_ACK(a) => Some(a.result),
                _ => None,
            })
            .expect("an ack")
    };
    let status = |c: &mut ArduCopter, t: f64| {
        c.step(t);
        drain(c)
            .into_iter()
            .any(|m| matches!(m, MavMessage::FENCE_STATUS(_)))
    };
    // FENCE_STATUS streams with EXTENDED_STATUS only while the fence is on.
    c.set_param("SR0_EXT_STAT", 2.0, 0.0).unwrap();
    assert!(!status(&mut c, 2.0));
    assert_eq!(fence_enable(&mut c, 1.0), MavResult::MAV_RESULT_ACCEPTED);
    assert!(status(&mut c, 3.0));
    assert_eq!(
        c.params
            .get(firewatch::emulator::arducopter::parameters::FENCE_ENABLE),
        0.0,
        "the parameter is not changed"
    );
    assert_eq!(fence_enable(&mut c, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    assert!(!status(&mut c, 4.0));
    assert_eq!(fence_enable(&mut c, 5.0), MavResult::MAV_RESULT_FAILED);
}
