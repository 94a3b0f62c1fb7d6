//! The MAVLink mission protocol for `mission_type` FENCE, vehicle side:
//! upload (MISSION_COUNT, the vehicle's MISSION_REQUEST(_INT) for each
//! item, MISSION_ITEM_INT, the final MISSION_ACK), download
//! (MISSION_REQUEST_LIST, MISSION_COUNT, MISSION_REQUEST_INT,
//! MISSION_ITEM_INT) and MISSION_CLEAR_ALL, with the error acks the
//! autopilots give.
//!
//! ArduPilot: libraries/GCS_MAVLink/MissionItemProtocol.cpp (the state
//! machine: DENIED to a second uploader, NO_SPACE past `max_items`,
//! INVALID_SEQUENCE for an item out of turn, the request resent after 1 s
//! of silence, OPERATION_CANCELLED when the uploader goes quiet) and
//! MissionItemProtocol_Fence.cpp (each item converted on arrival:
//! UNSUPPORTED_FRAME, INVALID_PARAM1, UNSUPPORTED for a non-fence command;
//! the whole fence validated on the last item, MAV_MISSION_ERROR and a
//! STATUSTEXT when it is not a fence). PX4: src/modules/mavlink/
//! mavlink_mission.cpp (same messages; fence items with fewer than three
//! vertices refused with MAV_MISSION_ERROR).
//! Pure: `handle(header, msg, now)` and `poll(now)` return the frames to send.

// ArduPilot still sends MISSION_REQUEST and accepts MISSION_ITEM.
#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::{
    self as apm, MavFrame, MavMessage, MavMissionResult, MavMissionType, MavSeverity,
};
use mavlink::MavHeader;

use super::{validate, FenceItem, FenceKind};
use crate::emulator::telemetry::statustext;

/// How an autopilot runs the fence protocol.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    /// Most items it stores.
    pub max_items: u16,
    /// Seconds without an item before it asks again.
    pub retry_s: f64,
    /// Seconds without an item before it gives the upload up.
    pub timeout_s: f64,
    /// It asks with MISSION_REQUEST_INT (PX4) rather than MISSION_REQUEST
    /// (ArduPilot's `queued_request_send`).
    pub request_int: bool,
    /// It answers a download in the frame and altitude it was given (PX4)
    /// rather than MAV_FRAME_GLOBAL with z = 0 (ArduPilot, which stores no
    /// altitude: `get_item_as_mission_item`).
    pub keeps_frame: bool,
}

impl Rules {
    /// ArduPilot: 84 items (the `max_items` of a Pixhawk's fence storage;
    /// SITL's size not verified), a request resent after 1 s, the upload
    /// cancelled after 8 s (`upload_timeout_ms`, not verified).
    pub const ARDUPILOT: Rules = Rules {
        max_items: 84,
        retry_s: 1.0,
        timeout_s: 8.0,
        request_int: false,
        keeps_frame: false,
    };
    /// PX4: 64 fence points (`DM_KEY_FENCE_POINTS_MAX`, not verified),
    /// retry after 0.25 s, give up after 5 s (mavlink_mission.h defaults,
    /// not verified).
    pub const PX4: Rules = Rules {
        max_items: 64,
        retry_s: 0.25,
        timeout_s: 5.0,
        request_int: true,
        keeps_frame: true,
    };
}

#[derive(Debug, Clone)]
struct Upload {
    from: (u8, u8),
    count: u16,
    items: Vec<FenceItem>,
    last_request: f64,
    last_item: f64,
}

/// The vehicle's fence store and its mission-protocol server.
#[derive(Debug, Clone)]
pub struct FenceServer {
    rules: Rules,
    sysid: u8,
    items: Vec<FenceItem>,
    upload: Option<Upload>,
    /// Bumped each time the stored fence changes.
    generation: u32,
}

fn ack(to: &MavHeader, result: MavMissionResult) -> MavMessage {
    MavMessage::MISSION_ACK(apm::MISSION_ACK_DATA {
        target_system: to.system_id as u8,
        target_component: to.component_id,
        mavtype: result,
        mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
        opaque_id: 0,
    })
}

/// The frames ArduPilot's `convert_MISSION_ITEM_INT_to_AC_PolyFenceItem`
/// takes.
fn frame_ok(f: MavFrame) -> bool {
    use MavFrame::*;
    matches!(
        f,
        MAV_FRAME_GLOBAL
            | MAV_FRAME_GLOBAL_INT
            | MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
            | MAV_FRAME_GLOBAL_TERRAIN_ALT
            | MAV_FRAME_GLOBAL_TERRAIN_ALT_INT
    )
}

/// One MISSION_ITEM_INT turned into a fence item, or the ack that refuses it.
fn convert(m: &apm::MISSION_ITEM_INT_DATA) -> Result<FenceItem, MavMissionResult> {
    if !frame_ok(m.frame) {
        return Err(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME);
    }
    if !m.param1.is_finite() {
        return Err(MavMissionResult::MAV_MISSION_INVALID_PARAM1);
    }
    let kind = FenceKind::of(m.command).ok_or(MavMissionResult::MAV_MISSION_UNSUPPORTED)?;
    if kind.is_polygon() && !(0.0..=255.0).contains(&m.param1) {
        return Err(MavMissionResult::MAV_MISSION_INVALID_PARAM1);
    }
    Ok(FenceItem {
        kind,
        param1: if kind.is_polygon() {
            m.param1.trunc()
        } else {
            m.param1
        },
        lat: m.x,
        lon: m.y,
        z: m.z,
        frame: m.frame,
    })
}

/// MISSION_ITEM (float degrees) as MISSION_ITEM_INT.
fn item_int(m: &apm::MISSION_ITEM_DATA) -> apm::MISSION_ITEM_INT_DATA {
    let deg = |v: f32| {
        if v.is_finite() {
            (v as f64 * 1e7).clamp(i32::MIN as f64, i32::MAX as f64) as i32
        } else {
            i32::MAX
        }
    };
    apm::MISSION_ITEM_INT_DATA {
        param1: m.param1,
        param2: m.param2,
        param3: m.param3,
        param4: m.param4,
        x: deg(m.x),
        y: deg(m.y),
        z: m.z,
        seq: m.seq,
        command: m.command,
        target_system: m.target_system,
        target_component: m.target_component,
        frame: m.frame,
        current: m.current,
        autocontinue: m.autocontinue,
        mission_type: m.mission_type,
    }
}

impl FenceServer {
    /// An empty fence store for system `sysid`.
    pub fn new(sysid: u8, rules: Rules) -> FenceServer {
        FenceServer {
            rules,
            sysid,
            items: Vec::new(),
            upload: None,
            generation: 0,
        }
    }

    /// The stored items.
    pub fn items(&self) -> &[FenceItem] {
        &self.items
    }

    /// Changes each time a new fence is stored or the fence is cleared.
    pub fn generation(&self) -> u32 {
        self.generation
    }

    /// True while an upload is under way.
    pub fn receiving(&self) -> bool {
        self.upload.is_some()
    }

    fn mine(&self, target: u8, mission_type: MavMissionType) -> bool {
        (target == self.sysid || target == 0)
            && mission_type == MavMissionType::MAV_MISSION_TYPE_FENCE
    }

    fn request(&self, seq: u16, to: (u8, u8)) -> MavMessage {
        let mission_type = MavMissionType::MAV_MISSION_TYPE_FENCE;
        if self.rules.request_int {
            MavMessage::MISSION_REQUEST_INT(apm::MISSION_REQUEST_INT_DATA {
                seq,
                target_system: to.0,
                target_component: to.1,
                mission_type,
            })
        } else {
            MavMessage::MISSION_REQUEST(apm::MISSION_REQUEST_DATA {
                seq,
                target_system: to.0,
                target_component: to.1,
                mission_type,
            })
        }
    }

    /// A frame arrived at `now`: `None` when it is not a fence-protocol
    /// frame for this vehicle, else the frames to answer with.
    pub fn handle(&mut self, h: &MavHeader, msg: &MavMessage, now: f64) -> Option<Vec<MavMessage>> {
        let from = (h.system_id as u8, h.component_id);
        Some(match msg {
            MavMessage::MISSION_COUNT(c) if self.mine(c.target_system, c.mission_type) => {
                if let Some(u) = &self.upload {
                    if u.from != from {
                        return Some(vec![ack(h, MavMissionResult::MAV_MISSION_DENIED)]);
                    }
                }
                self.upload = None;
                if c.count > self.rules.max_items {
                    let text = format!("Only {} items are supported", self.rules.max_items);
                    return Some(vec![
                        ack(h, MavMissionResult::MAV_MISSION_NO_SPACE),
                        statustext(MavSeverity::MAV_SEVERITY_WARNING, &text),
                    ]);
                }
                if c.count == 0 {
                    self.store(Vec::new());
                    return Some(vec![ack(h, MavMissionResult::MAV_MISSION_ACCEPTED)]);
                }
                self.upload = Some(Upload {
                    from,
                    count: c.count,
                    items: Vec::with_capacity(c.count as usize),
                    last_request: now,
                    last_item: now,
                });
                vec![self.request(0, from)]
            }
            MavMessage::MISSION_ITEM_INT(m) if self.mine(m.target_system, m.mission_type) => {
                self.item(h, m, now)
            }
            MavMessage::MISSION_ITEM(m) if self.mine(m.target_system, m.mission_type) => {
                self.item(h, &item_int(m), now)
            }
            MavMessage::MISSION_REQUEST_LIST(r) if self.mine(r.target_system, r.mission_type) => {
                if self.upload.is_some() {
                    return Some(vec![ack(h, MavMissionResult::MAV_MISSION_DENIED)]);
                }
                vec![MavMessage::MISSION_COUNT(apm::MISSION_COUNT_DATA {
                    count: self.items.len() as u16,
                    target_system: h.system_id as u8,
                    target_component: h.component_id,
                    mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
                    opaque_id: 0,
                })]
            }
            MavMessage::MISSION_REQUEST_INT(r) if self.mine(r.target_system, r.mission_type) => {
                vec![self.download(h, r.seq, true)]
            }
            MavMessage::MISSION_REQUEST(r) if self.mine(r.target_system, r.mission_type) => {
                vec![self.download(h, r.seq, false)]
            }
            MavMessage::MISSION_CLEAR_ALL(c) if self.mine(c.target_system, c.mission_type) => {
                if self.upload.is_some() {
                    vec![ack(h, MavMissionResult::MAV_MISSION_ERROR)]
                } else {
                    self.store(Vec::new());
                    vec![ack(h, MavMissionResult::MAV_MISSION_ACCEPTED)]
                }
            }
            // The ground station's ack closing a download needs no answer.
            MavMessage::MISSION_ACK(a) if self.mine(a.target_system, a.mission_type) => Vec::new(),
            _ => return None,
        })
    }

    fn item(&mut self, h: &MavHeader, m: &apm::MISSION_ITEM_INT_DATA, now: f64) -> Vec<MavMessage> {
        let Some(u) = &mut self.upload else {
            // No upload under way: MAV_MISSION_ERROR (GCS_Common.cpp's
            // `handle_mission_item`; not verified on SITL).
            return vec![ack(h, MavMissionResult::MAV_MISSION_ERROR)];
        };
        if m.seq as usize != u.items.len() {
            return vec![ack(h, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE)];
        }
        if (h.system_id as u8, h.component_id) != u.from {
            return vec![ack(h, MavMissionResult::MAV_MISSION_DENIED)];
        }
        let item = match convert(m) {
            Ok(i) => i,
            Err(result) => {
                self.upload = None;
                return vec![ack(h, result)];
            }
        };
        u.items.push(item);
        u.last_item = now;
        if u.items.len() < u.count as usize {
            u.last_request = now;
            let (seq, from) = (u.items.len() as u16, u.from);
            return vec![self.request(seq, from)];
        }
        let items = self.upload.take().map(|u| u.items).unwrap_or_default();
        match validate(&items) {
            Ok(()) => {
                self.store(items);
                vec![ack(h, MavMissionResult::MAV_MISSION_ACCEPTED)]
            }
            Err(e) => vec![
                statustext(MavSeverity::MAV_SEVERITY_WARNING, &e.to_string()),
                statustext(MavSeverity::MAV_SEVERITY_WARNING, "Fence validation failed"),
                ack(h, MavMissionResult::MAV_MISSION_ERROR),
            ],
        }
    }

    fn download(&self, h: &MavHeader, seq: u16, int: bool) -> MavMessage {
        if self.upload.is_some() {
            return ack(h, MavMissionResult::MAV_MISSION_DENIED);
        }
        let Some(it) = self.items.get(seq as usize) else {
            return ack(h, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE);
        };
        let (frame, z) = if self.rules.keeps_frame {
            (it.frame, it.z)
        } else {
            (MavFrame::MAV_FRAME_GLOBAL, 0.0)
        };
        let mission_type = MavMissionType::MAV_MISSION_TYPE_FENCE;
        if int {
            MavMessage::MISSION_ITEM_INT(apm::MISSION_ITEM_INT_DATA {
                param1: it.param1,
                x: it.lat,
                y: it.lon,
                z,
                seq,
                command: it.kind.command(),
                target_system: h.system_id as u8,
                target_component: h.component_id,
                frame,
                mission_type,
                ..Default::default()
            })
        } else {
            MavMessage::MISSION_ITEM(apm::MISSION_ITEM_DATA {
                param1: it.param1,
                x: (it.lat as f64 / 1e7) as f32,
                y: (it.lon as f64 / 1e7) as f32,
                z,
                seq,
                command: it.kind.command(),
                target_system: h.system_id as u8,
                target_component: h.component_id,
                frame,
                mission_type,
                ..Default::default()
            })
        }
    }

    fn store(&mut self, items: Vec<FenceItem>) {
        self.items = items;
        self.generation = self.generation.wrapping_add(1);
    }

    /// Time passes: ask again for the item awaited, or give the upload up
    /// with OPERATION_CANCELLED and ArduPilot's "Fence upload timeout".
    pub fn poll(&mut self, now: f64) -> Vec<MavMessage> {
        let Some(u) = &mut self.upload else {
            return Vec::new();
        };
        if now - u.last_item > self.rules.timeout_s {
            let to = MavHeader {
                system_id: u.from.0.into(),
                component_id: u.from.1,
                sequence: 0,
            };
            self.upload = None;
            return vec![
                statustext(MavSeverity::MAV_SEVERITY_WARNING, "Fence upload timeout"),
                ack(&to, MavMissionResult::MAV_MISSION_OPERATION_CANCELLED),
            ];
        }
        if now - u.last_request > self.rules.retry_s {
            u.last_request = now;
            let (seq, from) = (u.items.len() as u16, u.from);
            return vec![self.request(seq, from)];
        }
        Vec::new()
    }

    /// When `poll` next has something to do.
    pub fn poll_timeout(&self) -> f64 {
        self.upload
            .as_ref()
            .map(|u| (u.last_request + self.rules.retry_s).min(u.last_item + self.rules.timeout_s))
            .unwrap_or(f64::INFINITY)
    }
}
