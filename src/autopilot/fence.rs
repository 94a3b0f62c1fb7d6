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
//! (an item the vehicle did not expect) is waited out, every other result
//! fails the upload with that result. Pure: `handle(msg, now)`,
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
use super::AUTOPILOT_COMPONENT;

/// Seconds between tries of a wait.
pub const RETRY_S: f64 = 1.5;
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

    /// A frame from the vehicle's autopilot arrived at `now`.
    pub fn handle(&mut self, msg: &MavMessage, now: f64) {
        let fence = MavMissionType::MAV_MISSION_TYPE_FENCE;
        match (msg, self.phase.clone()) {
            (MavMessage::MISSION_REQUEST_INT(r), Phase::Count | Phase::Items { .. })
                if r.mission_type == fence =>
            {
                self.requested(r.seq, now)
            }
            (MavMessage::MISSION_REQUEST(r), Phase::Count | Phase::Items { .. })
                if r.mission_type == fence =>
            {
                self.requested(r.seq, now)
            }
            (MavMessage::MISSION_ACK(a), Phase::Count | Phase::Items { .. })
                if a.mission_type == fence =>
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
