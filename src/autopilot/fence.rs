//! The geofence upload, companion side, pure: an inclusion polygon (and
//! optional exclusion polygons) sent to the vehicle with the MAVLink
//! mission protocol for `mission_type` FENCE, as QGroundControl sends it
//! (MISSION_COUNT, then a MISSION_ITEM_INT for each MISSION_REQUEST_INT
//! or MISSION_REQUEST, until the vehicle's MISSION_ACK), then the
//! parameters that turn the fence on the way each autopilot expects:
//!
//! - ArduPilot: FENCE_TYPE = 5 (maximum altitude + polygons), FENCE_ALT_MAX,
//!   FENCE_ACTION = 1 (RTL, LAND if RTL is refused), FENCE_ENABLE = 1 last,
//!   so that the fence is never on half configured;
//! - PX4: GF_MAX_VER_DIST (its maximum altitude above home) and
//!   GF_ACTION = 3 (Return); PX4 checks an uploaded fence without an
//!   enabling parameter.
//!
//! Every wait is bounded: MISSION_COUNT is sent again when no request
//! comes, the last item again when neither the next request nor the ack
//! comes, a PARAM_SET again until its PARAM_VALUE; after [`MAX_TRIES`]
//! the upload fails with the phase it was in. Every MISSION_ACK is
//! handled: ACCEPTED after the last item ends the upload, INVALID_SEQUENCE
//! (an item the vehicle did not expect) is waited out, DENIED to the count
//! is "busy, not yet" (ArduPilot's MissionItemProtocol.cpp denies a second
//! uploader while another one's upload runs, until it completes or has
//! been silent for 8 s): MISSION_COUNT goes again after [`BUSY_RETRY_S`],
//! as a try; every other result fails the upload with that result.
//!
//! Only the vehicle's requests and acks addressed to the companion
//! (target system and component, or 0) are its own: on a link shared with
//! a ground station (SITL's TCP port serves every client, a MAVLink router
//! forwards everything to everyone) the vehicle's DENIED to a ground
//! station's download, or its requests to another uploader, pass by.
//! ArduPilot addresses them to the sender (`send_mission_ack` and
//! `queued_request_send` in MissionItemProtocol.cpp), PX4 to its transfer
//! partner (src/modules/mavlink/mavlink_mission.cpp). Pure: `handle(msg, now)`,
//! `handle_timeout(now)`, `poll_transmit()`, `poll_timeout()`,
//! `outcome()`. The Adapter runs it beside the flight plan
//! ([`super::Adapter::upload_fence`]).

// ArduPilot asks for fence items with MISSION_REQUEST (deprecated).
#![allow(deprecated)]

use std::collections::VecDeque;

use mavlink::dialects::ardupilotmega::{
    self as apm, MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MavParamType,
};

use super::family::Family;
use super::{AUTOPILOT_COMPONENT, COMPANION_COMPONENT};

/// Seconds between tries of a wait.
pub const RETRY_S: f64 = 1.5;
/// Seconds before MISSION_COUNT goes again after a DENIED (the vehicle is
/// taking another uploader's fence): [`MAX_TRIES`] of them outlast
/// ArduPilot's 8 s upload timeout.
pub const BUSY_RETRY_S: f64 = 2.0;
/// Tries of one wait before the upload fails.
pub const MAX_TRIES: u32 = 5;

/// The fence to upload: WGS84 degrees (latitude, longitude).
#[derive(Debug, Clone, PartialEq)]
pub struct FenceSpec {
    /// The inclusion polygon's vertices, at least three.
    pub inclusion: Vec<(f64, f64)>,
    /// Exclusion polygons, each of at least three vertices.
    pub exclusions: Vec<Vec<(f64, f64)>>,
    /// Maximum altitude above home, metres.
    pub alt_max_m: f64,
}

/// Why a fence upload failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FenceFailure {
    /// The fence cannot be uploaded as given.
    #[error("invalid fence: {0}")]
    Invalid(&'static str),
    /// The vehicle's family is not known yet (no HEARTBEAT).
    #[error("no vehicle to upload a fence to")]
    NotConnected,
    /// The vehicle refused the upload with this MISSION_ACK.
    #[error("vehicle refused the fence ({phase}): {result:?}")]
    Rejected {
        /// What was being sent: "count" or "item N".
        phase: String,
        /// The ack's result.
        result: MavMissionResult,
    },
    /// No answer after [`MAX_TRIES`] tries.
    #[error("no answer from the vehicle ({phase}) after {tries} tries")]
    Timeout {
        /// The wait that ran out.
        phase: String,
        /// Tries made.
        tries: u32,
    },
}

impl FenceSpec {
    /// Why the fence cannot be uploaded, if it cannot.
    pub fn validate(&self) -> Result<(), FenceFailure> {
        let ok = |p: &[(f64, f64)]| {
            p.len() >= 3
                && p.len() <= 255
                && p.iter().all(|(lat, lon)| {
                    (-90.0..=90.0).contains(lat) && (-180.0..=180.0).contains(lon)
                })
        };
        if !ok(&self.inclusion) {
            return Err(FenceFailure::Invalid(
                "inclusion polygon needs 3 to 255 vertices within ±90° / ±180°",
            ));
        }
        if !self.exclusions.iter().all(|e| ok(e)) {
            return Err(FenceFailure::Invalid(
                "exclusion polygon needs 3 to 255 vertices within ±90° / ±180°",
            ));
        }
        if !(self.alt_max_m.is_finite() && self.alt_max_m > 0.0) {
            return Err(FenceFailure::Invalid("maximum altitude must be > 0 m"));
        }
        Ok(())
    }

    /// The fence items in upload order: the inclusion polygon's vertices,
    /// then each exclusion polygon's (param1 = the polygon's vertex count).
    pub fn items(&self, target_system: u8) -> Vec<apm::MISSION_ITEM_INT_DATA> {
        let inclusion = std::iter::once((&self.inclusion, true));
        let exclusions = self.exclusions.iter().map(|e| (e, false));
        let mut out = Vec::new();
        for (poly, inclusion) in inclusion.chain(exclusions) {
            for (lat, lon) in poly {
                out.push(apm::MISSION_ITEM_INT_DATA {
                    param1: poly.len() as f32,
                    x: (lat * 1e7).round() as i32,
                    y: (lon * 1e7).round() as i32,
                    seq: out.len() as u16,
                    command: if inclusion {
                        MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
                    } else {
                        MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
                    },
                    target_system,
                    target_component: AUTOPILOT_COMPONENT,
                    frame: MavFrame::MAV_FRAME_GLOBAL,
                    mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
                    ..Default::default()
                });
            }
        }
        out
    }
}

/// One parameter to set: name, the value as it travels, its type.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ParamSet {
    name: &'static str,
    wire: f32,
    kind: MavParamType,
}

/// The parameters that turn the fence on, per family, in order.
fn enabling_params(family: Family, alt_max_m: f64) -> Vec<ParamSet> {
    use MavParamType::*;
    // ArduPilot sends integers as floats of their value; PX4 sends their
    // bytes in the float's bytes (PARAM_ENCODE_BYTEWISE).
    let int = |name, v: i32, kind| ParamSet {
        name,
        wire: v as f32,
        kind,
    };
    let real = |name, v: f64| ParamSet {
        name,
        wire: v as f32,
        kind: MAV_PARAM_TYPE_REAL32,
    };
    match family {
        Family::ArduCopter | Family::ArduPlane => vec![
            int("FENCE_TYPE", 5, MAV_PARAM_TYPE_INT8),
            real("FENCE_ALT_MAX", alt_max_m),
            int("FENCE_ACTION", 1, MAV_PARAM_TYPE_INT8),
            int("FENCE_ENABLE", 1, MAV_PARAM_TYPE_INT8),
        ],
        Family::Px4 => vec![
            real("GF_MAX_VER_DIST", alt_max_m),
            ParamSet {
                name: "GF_ACTION",
                wire: f32::from_bits(3i32 as u32),
                kind: MAV_PARAM_TYPE_INT32,
            },
        ],
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Phase {
    /// MISSION_COUNT sent, waiting for the first request.
    Count,
    /// Items being asked for; `sent` is the last one sent.
    Items { sent: u16 },
    /// Setting parameter `i`.
    Param(usize),
    /// Over.
    Over,
}

/// One fence upload in progress.
#[derive(Debug, Clone)]
pub struct FenceUpload {
    target: u8,
    items: Vec<apm::MISSION_ITEM_INT_DATA>,
    params: Vec<ParamSet>,
    phase: Phase,
    tries: u32,
    next_at: f64,
    out: VecDeque<MavMessage>,
    outcome: Option<Result<(), FenceFailure>>,
}

impl FenceUpload {
    /// Start uploading `spec` to system `target` of `family` at `now`.
    pub fn start(
        spec: &FenceSpec,
        target: u8,
        family: Family,
        now: f64,
    ) -> Result<FenceUpload, FenceFailure> {
        spec.validate()?;
        let mut u = FenceUpload {
            target,
            items: spec.items(target),
            params: enabling_params(family, spec.alt_max_m),
            phase: Phase::Count,
            tries: 0,
            next_at: now,
            out: VecDeque::new(),
            outcome: None,
        };
        u.send(now);
        Ok(u)
    }

    /// Done (`Ok`) or failed, once over.
    pub fn outcome(&self) -> Option<&Result<(), FenceFailure>> {
        self.outcome.as_ref()
    }

    /// Next frame to send.
    pub fn poll_transmit(&mut self) -> Option<MavMessage> {
        self.out.pop_front()
    }

    /// When [`FenceUpload::handle_timeout`] next has something to do.
    pub fn poll_timeout(&self) -> Option<f64> {
        (self.phase != Phase::Over).then_some(self.next_at)
    }

    fn phase_name(&self) -> String {
        match &self.phase {
            Phase::Count => "count".into(),
            Phase::Items { sent } => format!("item {sent}"),
            Phase::Param(i) => format!("parameter {}", self.params[*i].name),
            Phase::Over => "over".into(),
        }
    }

    /// Send what the current phase sends, as a new try.
    fn send(&mut self, now: f64) {
        self.tries += 1;
        self.next_at = now + RETRY_S;
        let m = match self.phase {
            Phase::Count => MavMessage::MISSION_COUNT(apm::MISSION_COUNT_DATA {
                count: self.items.len() as u16,
                target_system: self.target,
                target_component: AUTOPILOT_COMPONENT,
                mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
                opaque_id: 0,
            }),
            Phase::Items { sent } => {
                MavMessage::MISSION_ITEM_INT(self.items[sent as usize].clone())
            }
            Phase::Param(i) => {
                let p = self.params[i];
                MavMessage::PARAM_SET(apm::PARAM_SET_DATA {
                    param_value: p.wire,
                    target_system: self.target,
                    target_component: AUTOPILOT_COMPONENT,
                    param_id: p.name.into(),
                    param_type: p.kind,
                })
            }
            Phase::Over => return,
        };
        self.out.push_back(m);
    }

    /// Move to `phase` and send its first try.
    fn enter(&mut self, phase: Phase, now: f64) {
        self.phase = phase;
        self.tries = 0;
        self.send(now);
    }

    fn finish(&mut self, outcome: Result<(), FenceFailure>) {
        self.phase = Phase::Over;
        self.outcome = Some(outcome);
    }

    fn next_param(&mut self, from: usize, now: f64) {
        if from < self.params.len() {
            self.enter(Phase::Param(from), now);
        } else {
            self.finish(Ok(()));
        }
    }

    /// A fence-protocol frame addressed to the companion (or to all).
    fn for_us(&self, mission_type: MavMissionType, system: u8, component: u8) -> bool {
        mission_type == MavMissionType::MAV_MISSION_TYPE_FENCE
            && (system == 0 || system == self.target)
            && (component == 0 || component == COMPANION_COMPONENT)
    }

    /// A frame from the vehicle's autopilot arrived at `now`.
    pub fn handle(&mut self, msg: &MavMessage, now: f64) {
        match (msg, self.phase.clone()) {
            (MavMessage::MISSION_REQUEST_INT(r), Phase::Count | Phase::Items { .. })
                if self.for_us(r.mission_type, r.target_system, r.target_component) =>
            {
                self.requested(r.seq, now)
            }
            (MavMessage::MISSION_REQUEST(r), Phase::Count | Phase::Items { .. })
                if self.for_us(r.mission_type, r.target_system, r.target_component) =>
            {
                self.requested(r.seq, now)
            }
            (MavMessage::MISSION_ACK(a), Phase::Count | Phase::Items { .. })
                if self.for_us(a.mission_type, a.target_system, a.target_component) =>
            {
                self.acked(a.mavtype, now)
            }
            (MavMessage::PARAM_VALUE(v), Phase::Param(i)) => {
                let p = self.params[i];
                let name = v.param_id.to_str().unwrap_or("").trim_end_matches('\0');
                let same = v.param_value.to_bits() == p.wire.to_bits()
                    || (p.kind != MavParamType::MAV_PARAM_TYPE_INT32
                        && (v.param_value - p.wire).abs() <= 1e-3 * p.wire.abs().max(1.0));
                if name == p.name && same {
                    self.next_param(i + 1, now);
                }
            }
            _ => {}
        }
    }

    fn requested(&mut self, seq: u16, now: f64) {
        if (seq as usize) < self.items.len() {
            self.enter(Phase::Items { sent: seq }, now);
        }
    }

    fn acked(&mut self, result: MavMissionResult, now: f64) {
        use MavMissionResult::*;
        let last = (self.items.len() - 1) as u16;
        match (result, &self.phase) {
            (MAV_MISSION_ACCEPTED, Phase::Items { sent }) if *sent == last => {
                self.next_param(0, now)
            }
            // Accepted before the last item, or an item out of turn: the
            // vehicle asks again for what it wants.
            (MAV_MISSION_ACCEPTED | MAV_MISSION_INVALID_SEQUENCE, _) => {}
            // Busy with another uploader: the count again a little later.
            (MAV_MISSION_DENIED, Phase::Count) if self.tries < MAX_TRIES => {
                self.next_at = now + BUSY_RETRY_S;
            }
            (result, _) => {
                let phase = self.phase_name();
                self.finish(Err(FenceFailure::Rejected { phase, result }));
            }
        }
    }

    /// Timers due at `now`: the current wait's next try, or its failure.
    pub fn handle_timeout(&mut self, now: f64) {
        if self.phase == Phase::Over || now < self.next_at {
            return;
        }
        if self.tries >= MAX_TRIES {
            let (phase, tries) = (self.phase_name(), self.tries);
            self.finish(Err(FenceFailure::Timeout { phase, tries }));
            return;
        }
        self.send(now);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> FenceSpec {
        FenceSpec {
            inclusion: vec![(45.0, 7.0), (45.0, 7.01), (45.01, 7.01), (45.01, 7.0)],
            exclusions: vec![vec![(45.004, 7.004), (45.004, 7.005), (45.005, 7.005)]],
            alt_max_m: 120.0,
        }
    }

    const GCS: (u8, u8) = (255, 190);
    const US: (u8, u8) = (1, COMPANION_COMPONENT);

    fn ack_to(to: (u8, u8), result: MavMissionResult) -> MavMessage {
        MavMessage::MISSION_ACK(apm::MISSION_ACK_DATA {
            target_system: to.0,
            target_component: to.1,
            mavtype: result,
            mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
            ..Default::default()
        })
    }

    fn request_to(to: (u8, u8), seq: u16) -> MavMessage {
        MavMessage::MISSION_REQUEST_INT(apm::MISSION_REQUEST_INT_DATA {
            seq,
            target_system: to.0,
            target_component: to.1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
        })
    }

    /// Answer what the upload sent at `now` as an ArduPilot would; a count
    /// before `busy_until` is DENIED (another uploader holds the fence).
    fn answer(u: &mut FenceUpload, now: f64, busy_until: f64, sent: &mut Vec<MavMessage>) {
        use MavMissionResult::*;
        while let Some(m) = u.poll_transmit() {
            sent.push(m.clone());
            let reply = match &m {
                MavMessage::MISSION_COUNT(_) if now < busy_until => ack_to(US, MAV_MISSION_DENIED),
                MavMessage::MISSION_COUNT(_) => request_to(US, 0),
                MavMessage::MISSION_ITEM_INT(i) if (i.seq as usize) + 1 < u.items.len() => {
                    request_to(US, i.seq + 1)
                }
                MavMessage::MISSION_ITEM_INT(_) => ack_to(US, MAV_MISSION_ACCEPTED),
                MavMessage::PARAM_SET(p) => MavMessage::PARAM_VALUE(apm::PARAM_VALUE_DATA {
                    param_value: p.param_value,
                    param_id: p.param_id,
                    param_type: p.param_type,
                    ..Default::default()
                }),
                _ => continue,
            };
            u.handle(&reply, now);
        }
    }

    /// Run `u` against [`answer`] to its outcome: what it sent.
    fn run(u: &mut FenceUpload, busy_until: f64) -> Vec<MavMessage> {
        let mut sent = Vec::new();
        let mut now = 0.0;
        loop {
            answer(u, now, busy_until, &mut sent);
            if u.outcome().is_some() {
                return sent;
            }
            now = u.poll_timeout().unwrap();
            u.handle_timeout(now);
        }
    }

    fn counts(sent: &[MavMessage]) -> usize {
        sent.iter()
            .filter(|m| matches!(m, MavMessage::MISSION_COUNT(_)))
            .count()
    }

    #[test]
    fn a_ground_stations_acks_and_requests_on_a_shared_link_pass_by() {
        let mut u = FenceUpload::start(&spec(), 1, Family::ArduCopter, 0.0).unwrap();
        let count = u.poll_transmit();
        assert!(matches!(count, Some(MavMessage::MISSION_COUNT(_))));
        // The vehicle denies a ground station's download while our upload
        // runs, and asks another uploader for its items; another drone's
        // companion hears its own vehicle on a shared router: not for us.
        u.handle(&ack_to(GCS, MavMissionResult::MAV_MISSION_DENIED), 0.1);
        let other_companion = (2, COMPANION_COMPONENT);
        u.handle(
            &ack_to(other_companion, MavMissionResult::MAV_MISSION_ERROR),
            0.1,
        );
        // Nor is the ack to another component of the drone's own system.
        u.handle(&ack_to((1, 190), MavMissionResult::MAV_MISSION_ERROR), 0.1);
        u.handle(&ack_to(GCS, MavMissionResult::MAV_MISSION_ERROR), 0.1);
        u.handle(&request_to(GCS, 3), 0.1);
        assert_eq!(u.outcome(), None);
        assert_eq!(
            u.poll_transmit(),
            None,
            "nothing sent for the ground station"
        );
        assert_eq!(u.poll_timeout(), Some(RETRY_S), "our count not put off");
        // A broadcast request is ours.
        u.handle(&request_to((0, 0), 0), 0.2);
        let sent = run(&mut u, 0.0);
        assert_eq!(u.outcome(), Some(&Ok(())));
        let items: Vec<u16> = sent
            .iter()
            .filter_map(|m| match m {
                MavMessage::MISSION_ITEM_INT(i) => Some(i.seq),
                _ => None,
            })
            .collect();
        assert_eq!(items, (0..7).collect::<Vec<_>>(), "each item once");
    }

    #[test]
    fn a_denied_count_goes_again_until_the_vehicle_is_free() {
        // Busy until 5 s: counts at 0, 2 and 4 s denied, the one at 6 s taken.
        let mut u = FenceUpload::start(&spec(), 1, Family::ArduCopter, 0.0).unwrap();
        let sent = run(&mut u, 5.0);
        assert_eq!(u.outcome(), Some(&Ok(())));
        assert_eq!(counts(&sent), 4);
        // Busy for good: DENIED after the last try.
        let mut u = FenceUpload::start(&spec(), 1, Family::ArduCopter, 0.0).unwrap();
        let sent = run(&mut u, f64::INFINITY);
        assert_eq!(counts(&sent), MAX_TRIES as usize);
        assert_eq!(
            u.outcome(),
            Some(&Err(FenceFailure::Rejected {
                phase: "count".into(),
                result: MavMissionResult::MAV_MISSION_DENIED,
            }))
        );
    }

    #[test]
    fn items_carry_each_polygons_vertex_count() {
        let items = spec().items(3);
        assert_eq!(items.len(), 7);
        assert!(items[..4]
            .iter()
            .all(|i| i.param1 == 4.0
                && i.command == MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION));
        assert!(items[4..]
            .iter()
            .all(|i| i.param1 == 3.0
                && i.command == MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION));
        assert_eq!(
            items.iter().map(|i| i.seq).collect::<Vec<_>>(),
            (0..7).collect::<Vec<_>>()
        );
    }

    #[test]
    fn bad_fences_are_refused_before_anything_is_sent() {
        let mut s = spec();
        s.inclusion.truncate(2);
        assert!(FenceUpload::start(&s, 1, Family::ArduCopter, 0.0).is_err());
        let mut s = spec();
        s.inclusion[0].0 = 91.0;
        assert!(matches!(s.validate(), Err(FenceFailure::Invalid(_))));
    }

    #[test]
    fn silence_fails_after_the_tries_naming_the_phase() {
        let mut u = FenceUpload::start(&spec(), 1, Family::Px4, 0.0).unwrap();
        let mut t = 0.0;
        while u.outcome().is_none() {
            t = u.poll_timeout().unwrap();
            u.handle_timeout(t);
        }
        let counts = std::iter::from_fn(|| u.poll_transmit())
            .filter(|m| matches!(m, MavMessage::MISSION_COUNT(_)))
            .count();
        assert_eq!(counts, MAX_TRIES as usize);
        assert_eq!(
            u.outcome(),
            Some(&Err(FenceFailure::Timeout {
                phase: "count".into(),
                tries: MAX_TRIES
            }))
        );
        assert!((t - RETRY_S * MAX_TRIES as f64).abs() < 1e-9);
    }
}
