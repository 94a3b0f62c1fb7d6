//! The swarm dialect: the Rust code that `build.rs` generates with
//! mavlink-bindgen from `dialect/firewatch_swarm.xml`, the messages the
//! companions of a fleet exchange on the swarm link (ids 44000-44099).
//!
//! | id | message | from -> to |
//! |---|---|---|
//! | 44000 | [`FW_PROPOSAL_DATA`] | leader -> followers in range |
//! | 44001 | [`FW_RESPONSE_DATA`] | follower -> leader |
//! | 44002 | [`FW_BID_DATA`] | leader -> follower |
//! | 44003 | [`FW_ANSWER_DATA`] | follower -> leader |
//! | 44004 | [`FW_OUTBID_DATA`] | follower -> leader |
//! | 44005 | [`FW_OUTBID_ACK_DATA`] | leader -> follower |
//! | 44006 | [`FW_ASSIGN_DATA`] | leader -> follower |
//! | 44007 | [`FW_ASSIGN_ACK_DATA`] | follower -> leader |
//! | 44008 | [`FW_STATUS_DATA`] | every companion -> everyone, ~1 Hz |
//! | 44009 | [`FW_ROSTER_DATA`] | leader -> its members |
//! | 44010 | [`FW_PERIMETER_DATA`] | perimeter publisher (any system, e.g. an operator's ground station) -> everyone, in chunks |
//! | 44011 | [`FW_PERIMETER_ACK_DATA`] | every drone -> the perimeter publisher it hears: the update held, the chunks held of one in progress |
//!
//! Only the swarm messages are generated here (a second copy of
//! ardupilotmega and common would double the crate's compile time); the
//! autopilot link keeps using [`mavlink::dialects::ardupilotmega`].
//! Decoders of the whole stream (pymavlink, MAVProxy) use
//! `dialect/firewatch.xml`, which includes both. [`MavMessage`] is a
//! [`mavlink::Message`] like any dialect's, so [`super::Deframer`] and the
//! `mavlink` crate's readers and writers take it as it is.
//!
//! ```
//! use firewatch::link::dialect::{FwPhase, FwRole, SwarmMessage, FW_STATUS_DATA};
//! use mavlink::Message;
//!
//! let status = SwarmMessage::FW_STATUS(FW_STATUS_DATA {
//!     role: FwRole::FW_ROLE_FOLLOWER,
//!     phase: FwPhase::FW_PHASE_ORBITING,
//!     coalition: 2,
//!     sector: 1,
//!     ..Default::default()
//! });
//! assert_eq!(status.message_id(), 44008);
//! assert_eq!(status.message_name(), "FW_STATUS");
//! ```

include!(concat!(env!("OUT_DIR"), "/swarm_dialect.rs"));

pub use firewatch_swarm::*;

/// The swarm dialect's message enum under a name that says which dialect it is.
pub type SwarmMessage = MavMessage;
