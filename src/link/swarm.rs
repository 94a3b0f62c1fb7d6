//! The negotiation on the swarm link: [`Message`] <-> [`SwarmMessage`],
//! field for field and losslessly, and who is who in MAVLink terms.
//!
//! Drones are numbered as in the mission: instance `i` has system id
//! `i + 1`, leaders first, so with `C` coalitions ([`SwarmIds::leaders`])
//! the leader of coalition `k` is system `k + 1` and follower `j` is system
//! `C + j + 1`. Every companion is component [`COMPANION_COMPONENT`].
//!
//! | [`Addr`] | target_system | target_component |
//! |---|---|---|
//! | `Leader(k)` | `k + 1` | 191 |
//! | `Follower(j)` | `C + j + 1` | 191 |
//! | `Followers` | 0 (broadcast) from a leader | 0 |
//! | `Leaders` | 0 (broadcast) from a follower | 0 |
//!
//! A leader that fails is succeeded by a member of its coalition
//! (src/drone/succession.rs): from then on `Leader(k)` is that member's
//! system id, announced by its FW_ROSTER of a higher epoch
//! ([`SwarmIds::succeed`]), and the failed leader's own system id is nobody
//! ([`SwarmIds::addr`] gives `None`).
//!
//! Every swarm negotiation message carries its target, so any [`Transmit`]
//! survives the trip; the sender is the frame's source system, which must
//! agree with the message's own sender field ([`sender`]): a Bid from system
//! 3 that says it comes from leader 0 is refused.
//!
//! ```
//! use firewatch::coalition::protocol::messages::OutbidAck;
//! use firewatch::coalition::protocol::{Addr, Message, Transmit};
//! use firewatch::link::swarm::{Received, SwarmIds};
//!
//! let ids = SwarmIds::new(3);
//! let ack = Message::OutbidAck(OutbidAck { leader: 2, follower: 4, seq: 9 });
//! let t = Transmit { to: Addr::Follower(4), msg: ack };
//! let wire = ids.encode(&t).unwrap();
//! let source = ids.source_system(&ack).unwrap();
//! assert_eq!((source, ids.system_id(Addr::Follower(4)).unwrap()), (3, 8));
//! let got = ids.decode(source, &wire).unwrap().unwrap();
//! assert_eq!(got, Received { from: Addr::Leader(2), to: t.to, msg: ack });
//! ```

use std::collections::BTreeMap;

use crate::coalition::protocol::messages::{
    Answer, Assign, AssignAck, Bid, Outbid, OutbidAck, Proposal, Response,
};
use crate::coalition::protocol::{Addr, Message, Transmit};

use super::dialect::{
    SwarmMessage, FW_ANSWER_DATA, FW_ASSIGN_ACK_DATA, FW_ASSIGN_DATA, FW_BID_DATA,
    FW_OUTBID_ACK_DATA, FW_OUTBID_DATA, FW_PROPOSAL_DATA, FW_RESPONSE_DATA,
};

/// MAV_COMP_ID_ONBOARD_COMPUTER: the component id of every companion, on
/// the autopilot link and on the swarm link.
pub const COMPANION_COMPONENT: u8 = 191;

/// The longest signed MAVLink 2 frame: 10 + 255 + 2 + 13 bytes.
pub const MAX_SIGNED_FRAME: usize = 280;

/// The numbering of a fleet with `leaders` coalitions (one leader each),
/// and the successors of leaders that failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SwarmIds {
    /// Number of leaders `C`: system ids `1..=C` are leaders.
    pub leaders: u16,
    /// Coalition -> (system id of its acting leader, roster epoch that
    /// announced it), for the coalitions whose leader was succeeded or
    /// whose roster was heard.
    acting: BTreeMap<u16, (u8, u32)>,
}

/// A node address that has no MAVLink system id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum AddrError {
    /// `Leader(k)` with `k` not below the number of leaders.
    #[error("leader {leader} does not exist: the fleet has {leaders} leaders")]
    NoSuchLeader {
        /// The coalition index asked for.
        leader: u16,
        /// Leaders in the fleet.
        leaders: u16,
    },
    /// The node's system id does not fit MAVLink's 1..=255.
    #[error("{addr:?} would be system id {system_id}, past MAVLink's 255")]
    TooLarge {
        /// The node.
        addr: Addr,
        /// The system id it would have.
        system_id: u32,
    },
    /// The follower broadcast is a destination, not a sender.
    #[error("the follower broadcast sends nothing")]
    Broadcast,
}

/// A swarm frame that does not decode into a negotiation message.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// Source system 0 is nobody.
    #[error("source system 0 is not a drone")]
    NoSource,
    /// The frame's source system is not the node the message says sent it.
    #[error("{message} from system {source_system} claims to come from {claimed:?}")]
    WrongSender {
        /// Message name.
        message: &'static str,
        /// The frame's source system.
        source_system: u8,
        /// Who the message's fields say sent it.
        claimed: Addr,
    },
    /// A yes/no field holds something other than 0 or 1.
    #[error("{message}.{field} is {value}, neither 0 nor 1")]
    NotABool {
        /// Message name.
        message: &'static str,
        /// Field name.
        field: &'static str,
        /// The value received.
        value: u8,
    },
    /// A number no drone could have sent (not finite, or out of its range):
    /// a peer's speed of 0 would make every transit time infinite.
    #[error("{message}.{field} is {value}, {want}")]
    OutOfRange {
        /// Message name.
        message: &'static str,
        /// Field name.
        field: &'static str,
        /// The value received.
        value: f64,
        /// What a drone sends.
        want: &'static str,
    },
}

/// A negotiation message off the swarm link, with its sender and recipient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    /// Who sent it (from the frame's source system).
    pub from: Addr,
    /// Whom it is for (from its target_system).
    pub to: Addr,
    /// The message.
    pub msg: Message,
}

impl Received {
    /// True when the node `me` should handle it: addressed to `me`, or to
    /// every follower and `me` is one, or to every leader and `me` is one.
    pub fn is_for(&self, me: Addr) -> bool {
        self.to == me
            || (self.to == Addr::Followers && matches!(me, Addr::Follower(_)))
            || (self.to == Addr::Leaders && matches!(me, Addr::Leader(_)))
    }
}

impl SwarmIds {
    /// The numbering of a fleet of `leaders` coalitions, no leader succeeded.
    pub const fn new(leaders: u16) -> SwarmIds {
        SwarmIds {
            leaders,
            acting: BTreeMap::new(),
        }
    }

    /// A roster of `epoch` for `coalition` came from system `system_id`:
    /// true when it is news (an epoch above the last one heard, the acting
    /// leader's own at the same epoch, or the same epoch from a lower system
    /// id: two members that took over at once settle on the lower one on
    /// every link); the sender then leads the coalition. Rosters of an older
    /// epoch, or of the same epoch from a higher system id, change nothing.
    pub fn succeed(&mut self, coalition: u16, system_id: u8, epoch: u32) -> bool {
        if coalition >= self.leaders || system_id == 0 {
            return false;
        }
        match self.acting.get(&coalition) {
            Some(&(s, e)) if epoch < e || (epoch == e && system_id > s) => false,
            _ => {
                self.acting.insert(coalition, (system_id, epoch));
                true
            }
        }
    }

    /// The system id leading `coalition` now, and the epoch that said so
    /// (epoch 0: the mission's own leader, no roster heard).
    pub fn acting(&self, coalition: u16) -> (u8, u32) {
        self.acting
            .get(&coalition)
            .copied()
            .unwrap_or(((coalition as u32 + 1).min(255) as u8, 0))
    }

    /// The system id of a node, 0 for the follower and leader broadcasts.
    pub fn system_id(&self, addr: Addr) -> Result<u8, AddrError> {
        let id = match addr {
            Addr::Followers | Addr::Leaders => return Ok(0),
            Addr::Leader(k) if k >= self.leaders => {
                return Err(AddrError::NoSuchLeader {
                    leader: k,
                    leaders: self.leaders,
                })
            }
            Addr::Leader(k) => match self.acting.get(&k) {
                Some(&(s, _)) => return Ok(s),
                None => k as u32 + 1,
            },
            Addr::Follower(j) => self.leaders as u32 + j as u32 + 1,
        };
        u8::try_from(id).map_err(|_| AddrError::TooLarge {
            addr,
            system_id: id,
        })
    }

    /// The node with system id `system_id`; system 0 (broadcast) is the
    /// follower broadcast. A member that succeeded the leader of coalition
    /// `k` is `Leader(k)`; the failed leader it succeeded is nobody (`None`).
    pub fn addr(&self, system_id: u8) -> Option<Addr> {
        if let Some((&k, _)) = self.acting.iter().find(|(_, (s, _))| *s == system_id) {
            return Some(Addr::Leader(k));
        }
        let s = system_id as u16;
        Some(match s {
            0 => Addr::Followers,
            s if s <= self.leaders && self.acting.contains_key(&(s - 1)) => return None,
            s if s <= self.leaders => Addr::Leader(s - 1),
            s => Addr::Follower(s - self.leaders - 1),
        })
    }

    /// The source system a frame carrying `msg` must have.
    pub fn source_system(&self, msg: &Message) -> Result<u8, AddrError> {
        self.system_id(sender(msg))
    }

    /// The swarm message for `t`, addressed to `t.to`.
    pub fn encode(&self, t: &Transmit) -> Result<SwarmMessage, AddrError> {
        let target = self.system_id(t.to)?;
        let component = if target == 0 { 0 } else { COMPANION_COMPONENT };
        Ok(to_swarm(&t.msg, target, component))
    }

    /// Bytes of `t` on the air as the companion sends it: one signed
    /// MAVLink 2 frame ([`super::signing::signed_len`]); the longest frame
    /// MAVLink 2 allows when `t.to` has no system id.
    pub fn air_len(&self, t: &Transmit) -> usize {
        match self.encode(t) {
            Ok(m) => super::signing::signed_len(&m),
            Err(_) => MAX_SIGNED_FRAME,
        }
    }

    /// The negotiation message in a frame from `source_system`, with its
    /// sender and recipient; `None` for swarm messages that are not part of
    /// the negotiation (FW_STATUS, FW_ROSTER, FW_PERIMETER).
    pub fn decode(
        &self,
        source_system: u8,
        msg: &SwarmMessage,
    ) -> Result<Option<Received>, DecodeError> {
        let Some(m) = from_swarm(msg)? else {
            return Ok(None);
        };
        check(&m)?;
        if source_system == 0 {
            return Err(DecodeError::NoSource);
        }
        let claimed = sender(&m);
        if self.addr(source_system) != Some(claimed) {
            return Err(DecodeError::WrongSender {
                message: msg_name(msg),
                source_system,
                claimed,
            });
        }
        // A frame for a failed leader's system is for nobody.
        let Some(mut to) = self.addr(target_system(msg).unwrap_or(0)) else {
            return Ok(None);
        };
        // A broadcast goes to the other role: a follower's to every leader.
        if to == Addr::Followers && matches!(claimed, Addr::Follower(_)) {
            to = Addr::Leaders;
        }
        Ok(Some(Received {
            from: claimed,
            to,
            msg: m,
        }))
    }
}

/// Who sends `msg`, by its own fields: the leader of leader messages
/// (Proposal, Bid, OutbidAck, Assign), the follower of the others.
pub fn sender(msg: &Message) -> Addr {
    match msg {
        Message::Proposal(m) => Addr::Leader(m.leader),
        Message::Bid(m) => Addr::Leader(m.leader),
        Message::OutbidAck(m) => Addr::Leader(m.leader),
        Message::Assign(m) => Addr::Leader(m.leader),
        Message::Response(m) => Addr::Follower(m.follower),
        Message::Answer(m) => Addr::Follower(m.follower),
        Message::Outbid(m) => Addr::Follower(m.follower),
        Message::AssignAck(m) => Addr::Follower(m.follower),
    }
}

fn msg_name(msg: &SwarmMessage) -> &'static str {
    mavlink::Message::message_name(msg)
}

fn target_system(msg: &SwarmMessage) -> Option<u8> {
    mavlink::Message::target_system_id(msg)
}

/// The swarm message carrying `msg`, with the given target.
pub fn to_swarm(msg: &Message, target_system: u8, target_component: u8) -> SwarmMessage {
    match *msg {
        Message::Proposal(p) => SwarmMessage::FW_PROPOSAL(FW_PROPOSAL_DATA {
            centre_x: p.centre_x_m,
            centre_y: p.centre_y_m,
            radius: p.radius_m,
            mission_time: p.mission_time_s,
            required_properties: p.required_properties,
            required_resources: p.required_resources,
            leader: p.leader,
            target_system,
            target_component,
            sectors: p.sectors,
            priority: p.priority,
        }),
        Message::Response(r) => SwarmMessage::FW_RESPONSE(FW_RESPONSE_DATA {
            price: r.price,
            x: r.x_m,
            y: r.y_m,
            speed: r.speed_mps,
            flight_time: r.flight_time_s,
            properties: r.properties,
            resources: r.resources,
            follower: r.follower,
            leader: r.leader,
            target_system,
            target_component,
        }),
        Message::Bid(b) => SwarmMessage::FW_BID(FW_BID_DATA {
            amount: b.amount,
            leader: b.leader,
            follower: b.follower,
            seq: b.seq,
            target_system,
            target_component,
            sector: b.sector,
        }),
        Message::Answer(a) => SwarmMessage::FW_ANSWER(FW_ANSWER_DATA {
            price: a.price,
            follower: a.follower,
            leader: a.leader,
            seq: a.seq,
            target_system,
            target_component,
            accept: a.accept as u8,
        }),
        Message::Outbid(o) => SwarmMessage::FW_OUTBID(FW_OUTBID_DATA {
            price: o.price,
            follower: o.follower,
            leader: o.leader,
            seq: o.seq,
            target_system,
            target_component,
            sector: o.sector,
        }),
        Message::OutbidAck(a) => SwarmMessage::FW_OUTBID_ACK(FW_OUTBID_ACK_DATA {
            leader: a.leader,
            follower: a.follower,
            seq: a.seq,
            target_system,
            target_component,
        }),
        Message::Assign(a) => SwarmMessage::FW_ASSIGN(FW_ASSIGN_DATA {
            x: a.x_m,
            y: a.y_m,
            orbit_radius: a.orbit_radius_m,
            leader: a.leader,
            follower: a.follower,
            seq: a.seq,
            target_system,
            target_component,
            sector: a.sector,
        }),
        Message::AssignAck(a) => SwarmMessage::FW_ASSIGN_ACK(FW_ASSIGN_ACK_DATA {
            price: a.price,
            follower: a.follower,
            leader: a.leader,
            seq: a.seq,
            target_system,
            target_component,
            sector: a.sector,
            accept: a.accept as u8,
        }),
    }
}

/// The negotiation message a swarm message carries (its target aside), or
/// `None` for FW_STATUS, FW_ROSTER, FW_PERIMETER and FW_PERIMETER_ACK.
pub fn from_swarm(msg: &SwarmMessage) -> Result<Option<Message>, DecodeError> {
    let m = match msg {
        SwarmMessage::FW_PROPOSAL(p) => Message::Proposal(Proposal {
            leader: p.leader,
            sectors: p.sectors,
            priority: p.priority,
            centre_x_m: p.centre_x,
            centre_y_m: p.centre_y,
            radius_m: p.radius,
            mission_time_s: p.mission_time,
            required_properties: p.required_properties,
            required_resources: p.required_resources,
        }),
        SwarmMessage::FW_RESPONSE(r) => Message::Response(Response {
            follower: r.follower,
            leader: r.leader,
            x_m: r.x,
            y_m: r.y,
            speed_mps: r.speed,
            flight_time_s: r.flight_time,
            properties: r.properties,
            resources: r.resources,
            price: r.price,
        }),
        SwarmMessage::FW_BID(b) => Message::Bid(Bid {
            leader: b.leader,
            follower: b.follower,
            seq: b.seq,
            sector: b.sector,
            amount: b.amount,
        }),
        SwarmMessage::FW_ANSWER(a) => Message::Answer(Answer {
            follower: a.follower,
            leader: a.leader,
            seq: a.seq,
            accept: flag("FW_ANSWER", a.accept)?,
            price: a.price,
        }),
        SwarmMessage::FW_OUTBID(o) => Message::Outbid(Outbid {
            follower: o.follower,
            leader: o.leader,
            seq: o.seq,
            sector: o.sector,
            price: o.price,
        }),
        SwarmMessage::FW_OUTBID_ACK(a) => Message::OutbidAck(OutbidAck {
            leader: a.leader,
            follower: a.follower,
            seq: a.seq,
        }),
        SwarmMessage::FW_ASSIGN(a) => Message::Assign(Assign {
            leader: a.leader,
            follower: a.follower,
            seq: a.seq,
            sector: a.sector,
            x_m: a.x,
            y_m: a.y,
            orbit_radius_m: a.orbit_radius,
        }),
        SwarmMessage::FW_ASSIGN_ACK(a) => Message::AssignAck(AssignAck {
            follower: a.follower,
            leader: a.leader,
            seq: a.seq,
            sector: a.sector,
            accept: flag("FW_ASSIGN_ACK", a.accept)?,
            price: a.price,
        }),
        SwarmMessage::FW_STATUS(_)
        | SwarmMessage::FW_ROSTER(_)
        | SwarmMessage::FW_PERIMETER(_)
        | SwarmMessage::FW_PERIMETER_ACK(_) => return Ok(None),
    };
    Ok(Some(m))
}

/// Every number of a negotiation message in the range a drone sends:
/// coordinates and requirements finite, speeds and radii above 0, times
/// not negative, prices not NaN (an infinite price means "taken").
fn check(m: &Message) -> Result<(), DecodeError> {
    fn finite(message: &'static str, field: &'static str, v: f64) -> Result<(), DecodeError> {
        within(message, field, v, v.is_finite(), "not a finite number")
    }
    fn within(
        message: &'static str,
        field: &'static str,
        value: f64,
        ok: bool,
        want: &'static str,
    ) -> Result<(), DecodeError> {
        if ok {
            Ok(())
        } else {
            Err(DecodeError::OutOfRange {
                message,
                field,
                value,
                want,
            })
        }
    }
    let positive = |message, field, v: f32| {
        let v = v as f64;
        within(
            message,
            field,
            v,
            v.is_finite() && v > 0.0,
            "must be a number above 0",
        )
    };
    let not_negative = |message, field, v: f32| {
        let v = v as f64;
        within(
            message,
            field,
            v,
            v.is_finite() && v >= 0.0,
            "must be a number of at least 0",
        )
    };
    let price = |message, v: f64| within(message, "price", v, !v.is_nan(), "not a number");
    match m {
        Message::Proposal(p) => {
            let n = "FW_PROPOSAL";
            finite(n, "centre_x", p.centre_x_m as f64)?;
            finite(n, "centre_y", p.centre_y_m as f64)?;
            positive(n, "radius", p.radius_m)?;
            not_negative(n, "mission_time", p.mission_time_s)?;
            for v in p.required_properties.iter().chain(&p.required_resources) {
                finite(n, "required", *v as f64)?;
            }
        }
        Message::Response(r) => {
            let n = "FW_RESPONSE";
            finite(n, "x", r.x_m as f64)?;
            finite(n, "y", r.y_m as f64)?;
            positive(n, "speed", r.speed_mps)?;
            not_negative(n, "flight_time", r.flight_time_s)?;
            for v in r.properties.iter().chain(&r.resources) {
                finite(n, "properties", *v as f64)?;
            }
            price(n, r.price)?;
        }
        Message::Bid(b) => finite("FW_BID", "amount", b.amount)?,
        Message::Answer(a) => price("FW_ANSWER", a.price)?,
        Message::Outbid(o) => price("FW_OUTBID", o.price)?,
        Message::Assign(a) => {
            finite("FW_ASSIGN", "x", a.x_m as f64)?;
            finite("FW_ASSIGN", "y", a.y_m as f64)?;
            positive("FW_ASSIGN", "orbit_radius", a.orbit_radius_m)?;
        }
        Message::AssignAck(a) => price("FW_ASSIGN_ACK", a.price)?,
        Message::OutbidAck(_) => {}
    }
    Ok(())
}

/// A yes/no field: 0 or 1, nothing else.
fn flag(message: &'static str, value: u8) -> Result<bool, DecodeError> {
    match value {
        0 => Ok(false),
        1 => Ok(true),
        value => Err(DecodeError::NotABool {
            message,
            field: "accept",
            value,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::Deframer;
    use crate::model::mission::{MAX_PROPERTIES, MAX_RESOURCES};
    use mavlink::{MavHeader, MavlinkVersion};
    use proptest::prelude::*;

    #[test]
    fn air_len_is_the_length_of_the_signed_frame_sent() {
        use crate::coalition::protocol::messages::OutbidAck;
        use crate::link::signing::{Key, Signer, Timestamp};
        let ids = SwarmIds::new(3);
        let ack = Message::OutbidAck(OutbidAck {
            leader: 2,
            follower: 4,
            seq: 9,
        });
        let t = Transmit {
            to: Addr::Follower(4),
            msg: ack,
        };
        let mut signer = Signer::new(Key::new([7; 32]), 0);
        let header = MavHeader {
            system_id: 3,
            component_id: COMPANION_COMPONENT,
            sequence: 5,
        };
        let frame = signer
            .sign(header, &ids.encode(&t).unwrap(), Timestamp::from_units(1))
            .unwrap();
        assert_eq!(ids.air_len(&t), frame.len());
        // 10 header + 8 payload (leader, follower, seq: 2 bytes each; target
        // system and component) + 2 checksum + 13 signature.
        assert_eq!(frame.len(), 33);
    }

    /// Finite f32 of every class, and the extremes spelled out.
    fn f32s() -> impl Strategy<Value = f32> {
        use proptest::num::f32 as f;
        prop_oneof![
            4 => f::POSITIVE | f::NEGATIVE | f::NORMAL | f::SUBNORMAL | f::ZERO,
            1 => prop::sample::select(vec![
                f32::MAX,
                f32::MIN,
                f32::MIN_POSITIVE,
                -f32::MIN_POSITIVE,
                f32::EPSILON,
                f32::from_bits(1),
                -0.0,
                0.0,
            ]),
        ]
    }

    /// Finite f64 of every class, the extremes, and +infinity (a committed
    /// follower's price).
    fn f64s() -> impl Strategy<Value = f64> {
        use proptest::num::f64 as f;
        prop_oneof![
            4 => f::POSITIVE | f::NEGATIVE | f::NORMAL | f::SUBNORMAL | f::ZERO,
            1 => prop::sample::select(vec![
                f64::MAX,
                f64::MIN,
                f64::MIN_POSITIVE,
                f64::from_bits(1),
                -0.0,
                f64::INFINITY,
            ]),
        ]
    }

    fn props() -> impl Strategy<Value = [f32; MAX_PROPERTIES]> {
        prop::array::uniform8(f32s())
    }

    fn res() -> impl Strategy<Value = [f32; MAX_RESOURCES]> {
        prop::array::uniform8(f32s())
    }

    /// Any negotiation message, every field drawn over its whole range.
    fn message() -> impl Strategy<Value = Message> {
        let id = any::<u16>;
        prop_oneof![
            (
                (id(), any::<u8>(), any::<u8>()),
                (f32s(), f32s(), f32s(), f32s()),
                props(),
                res()
            )
                .prop_map(|((leader, sectors, priority), (x, y, r, t), p, q)| {
                    Message::Proposal(Proposal {
                        leader,
                        sectors,
                        priority,
                        centre_x_m: x,
                        centre_y_m: y,
                        radius_m: r,
                        mission_time_s: t,
                        required_properties: p,
                        required_resources: q,
                    })
                }),
            (
                (id(), id()),
                (f32s(), f32s(), f32s(), f32s()),
                props(),
                res(),
                f64s()
            )
                .prop_map(|((follower, leader), (x, y, v, t), p, r, price)| {
                    Message::Response(Response {
                        follower,
                        leader,
                        x_m: x,
                        y_m: y,
                        speed_mps: v,
                        flight_time_s: t,
                        properties: p,
                        resources: r,
                        price,
                    })
                }),
            (id(), id(), id(), any::<u8>(), f64s()).prop_map(
                |(leader, follower, seq, sector, amount)| {
                    Message::Bid(Bid {
                        leader,
                        follower,
                        seq,
                        sector,
                        amount,
                    })
                }
            ),
            (id(), id(), id(), any::<bool>(), f64s()).prop_map(
                |(follower, leader, seq, accept, price)| {
                    Message::Answer(Answer {
                        follower,
                        leader,
                        seq,
                        accept,
                        price,
                    })
                }
            ),
            (id(), id(), id(), any::<u8>(), f64s()).prop_map(
                |(follower, leader, seq, sector, price)| {
                    Message::Outbid(Outbid {
                        follower,
                        leader,
                        seq,
                        sector,
                        price,
                    })
                }
            ),
            (id(), id(), id()).prop_map(|(leader, follower, seq)| {
                Message::OutbidAck(OutbidAck {
                    leader,
                    follower,
                    seq,
                })
            }),
            (id(), id(), id(), any::<u8>(), (f32s(), f32s(), f32s())).prop_map(
                |(leader, follower, seq, sector, (x, y, r))| {
                    Message::Assign(Assign {
                        leader,
                        follower,
                        seq,
                        sector,
                        x_m: x,
                        y_m: y,
                        orbit_radius_m: r,
                    })
                }
            ),
            (id(), id(), id(), any::<u8>(), any::<bool>(), f64s()).prop_map(
                |(follower, leader, seq, sector, accept, price)| {
                    Message::AssignAck(AssignAck {
                        follower,
                        leader,
                        seq,
                        sector,
                        accept,
                        price,
                    })
                }
            ),
        ]
    }

    /// Bitwise equality, so that -0.0 and 0.0 count as different.
    fn same(a: &Message, b: &Message) -> bool {
        format!("{a:?}") == format!("{b:?}") && a == b
    }

    /// A fleet, a message whose sender exists in it, and a destination.
    /// The message with every number in the range a drone sends (what
    /// `check` lets through): non-finite numbers 0, speeds and radii above 0,
    /// times not negative, NaN prices infinite.
    fn in_range(m: &mut Message) {
        let fin = |v: &mut f32| {
            if !v.is_finite() {
                *v = 0.0;
            }
        };
        let pos = |v: &mut f32| {
            *v = if v.is_finite() && v.abs() > 0.0 {
                v.abs()
            } else {
                1.0
            };
        };
        let price = |v: &mut f64| {
            if v.is_nan() {
                *v = f64::INFINITY;
            }
        };
        match m {
            Message::Proposal(p) => {
                fin(&mut p.centre_x_m);
                fin(&mut p.centre_y_m);
                pos(&mut p.radius_m);
                fin(&mut p.mission_time_s);
                p.mission_time_s = p.mission_time_s.abs();
                p.required_properties.iter_mut().for_each(fin);
                p.required_resources.iter_mut().for_each(fin);
            }
            Message::Response(r) => {
                fin(&mut r.x_m);
                fin(&mut r.y_m);
                pos(&mut r.speed_mps);
                fin(&mut r.flight_time_s);
                r.flight_time_s = r.flight_time_s.abs();
                r.properties.iter_mut().for_each(fin);
                r.resources.iter_mut().for_each(fin);
                price(&mut r.price);
            }
            Message::Bid(b) => {
                if !b.amount.is_finite() {
                    b.amount = 0.0;
                }
            }
            Message::Answer(a) => price(&mut a.price),
            Message::Outbid(o) => price(&mut o.price),
            Message::Assign(a) => {
                fin(&mut a.x_m);
                fin(&mut a.y_m);
                pos(&mut a.orbit_radius_m);
            }
            Message::AssignAck(a) => price(&mut a.price),
            Message::OutbidAck(_) => {}
        }
    }

    fn addressed() -> impl Strategy<Value = (SwarmIds, Transmit)> {
        (1u16..=120, message(), any::<u16>(), any::<u16>(), 0u8..3).prop_map(
            |(leaders, mut msg, a, b, kind)| {
                let followers = 254 - leaders;
                let leader = a % leaders;
                let follower = b % followers;
                match &mut msg {
                    Message::Proposal(m) => m.leader = leader,
                    Message::Bid(m) => m.leader = leader,
                    Message::OutbidAck(m) => m.leader = leader,
                    Message::Assign(m) => m.leader = leader,
                    Message::Response(m) => m.follower = follower,
                    Message::Answer(m) => m.follower = follower,
                    Message::Outbid(m) => m.follower = follower,
                    Message::AssignAck(m) => m.follower = follower,
                }
                in_range(&mut msg);
                let to = match (kind, sender(&msg)) {
                    (0, _) => Addr::Leader(b % leaders),
                    (1, _) => Addr::Follower(a % followers),
                    // A broadcast reaches the other role.
                    (_, Addr::Leader(_)) => Addr::Followers,
                    _ => Addr::Leaders,
                };
                (SwarmIds::new(leaders), Transmit { to, msg })
            },
        )
    }

    /// Through MAVLink 2 bytes and the deframer, as on the link.
    fn over_the_wire(ids: &SwarmIds, t: &Transmit) -> Received {
        let wire = ids.encode(t).unwrap();
        let header = MavHeader {
            system_id: ids.source_system(&t.msg).unwrap() as u32,
            component_id: COMPANION_COMPONENT,
            sequence: 7,
        };
        let mut bytes = Vec::new();
        mavlink::write_v2_msg(&mut bytes, header, &wire).unwrap();
        let mut d = Deframer::<SwarmMessage>::new();
        d.push(&bytes);
        let (h, v, got) = d.next().expect("a frame");
        assert_eq!((h, v), (header, MavlinkVersion::V2));
        assert_eq!(d.stats().total_bad(), 0);
        ids.decode(h.system_id as u8, &got).unwrap().unwrap()
    }

    #[test]
    fn a_follower_broadcast_is_for_every_leader_and_no_follower() {
        let ids = SwarmIds::new(3);
        let r = Response {
            follower: 4,
            leader: crate::coalition::protocol::ALL_LEADERS,
            x_m: 1.0,
            y_m: 2.0,
            speed_mps: 12.0,
            flight_time_s: 900.0,
            properties: [0.0; 8],
            resources: [0.0; 8],
            price: 0.0,
        };
        let t = Transmit {
            to: Addr::Leaders,
            msg: Message::Response(r),
        };
        let got = over_the_wire(&ids, &t);
        assert_eq!(got.to, Addr::Leaders);
        assert!(got.is_for(Addr::Leader(0)) && got.is_for(Addr::Leader(2)));
        assert!(!got.is_for(Addr::Follower(4)) && !got.is_for(Addr::Follower(0)));
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, .. ProptestConfig::default() })]

        #[test]
        fn every_field_survives_the_dialect(msg in message(), ts in any::<u8>(), tc in any::<u8>()) {
            let wire = to_swarm(&msg, ts, tc);
            prop_assert_eq!(target_system(&wire), Some(ts));
            prop_assert_eq!(mavlink::Message::target_component_id(&wire), Some(tc));
            let back = from_swarm(&wire).unwrap().unwrap();
            prop_assert!(same(&back, &msg), "{:?} came back as {:?}", msg, back);
        }

        #[test]
        fn every_message_survives_the_wire((ids, t) in addressed()) {
            let got = over_the_wire(&ids, &t);
            prop_assert!(same(&got.msg, &t.msg), "{:?} came back as {:?}", t.msg, got.msg);
            prop_assert_eq!(got.to, t.to);
            prop_assert_eq!(got.from, sender(&t.msg));
        }

        #[test]
        fn system_ids_and_addresses_are_inverse(leaders in 0u16..=254, s in 0u8..=255) {
            let ids = SwarmIds::new(leaders);
            prop_assert_eq!(ids.addr(s).map(|a| ids.system_id(a)), Some(Ok(s)));
        }
    }

    #[test]
    fn the_numbering_of_the_mission() {
        let ids = SwarmIds::new(4);
        assert_eq!(ids.system_id(Addr::Leader(0)), Ok(1));
        assert_eq!(ids.system_id(Addr::Leader(3)), Ok(4));
        assert_eq!(ids.system_id(Addr::Follower(0)), Ok(5));
        assert_eq!(ids.system_id(Addr::Follower(250)), Ok(255));
        assert_eq!(ids.system_id(Addr::Followers), Ok(0));
        assert_eq!(
            ids.system_id(Addr::Leader(4)),
            Err(AddrError::NoSuchLeader {
                leader: 4,
                leaders: 4
            })
        );
        assert_eq!(
            ids.system_id(Addr::Follower(251)),
            Err(AddrError::TooLarge {
                addr: Addr::Follower(251),
                system_id: 256
            })
        );
        assert_eq!(ids.addr(0), Some(Addr::Followers));
        assert_eq!(ids.addr(4), Some(Addr::Leader(3)));
        assert_eq!(ids.addr(5), Some(Addr::Follower(0)));
        let bcast = ids
            .encode(&Transmit {
                to: Addr::Followers,
                msg: Message::OutbidAck(OutbidAck {
                    leader: 0,
                    follower: 0,
                    seq: 0,
                }),
            })
            .unwrap();
        assert_eq!(
            (
                target_system(&bcast),
                mavlink::Message::target_component_id(&bcast)
            ),
            (Some(0), Some(0))
        );
    }

    #[test]
    fn extreme_values_survive_the_wire() {
        // Speeds, radii and times as a drone sends them: above 0.
        let ids = SwarmIds::new(1);
        let all = |x: f32| [x; 8];
        for (v, p, id, small) in [
            (f32::MAX, f64::MAX, u16::MAX, u8::MAX),
            (f32::MIN, f64::MIN, 0, 0),
            (f32::MIN_POSITIVE, f64::INFINITY, 1, 1),
            (f32::from_bits(1), f64::from_bits(1), 0x8000, 0x80),
        ] {
            let msgs = [
                Message::Proposal(Proposal {
                    leader: 0,
                    sectors: small,
                    priority: small,
                    centre_x_m: v,
                    centre_y_m: -v,
                    radius_m: v.abs(),
                    mission_time_s: v.abs(),
                    required_properties: all(v),
                    required_resources: all(-v),
                }),
                Message::Response(Response {
                    follower: 253,
                    leader: id,
                    x_m: v,
                    y_m: -v,
                    speed_mps: v.abs(),
                    flight_time_s: v.abs(),
                    properties: all(v),
                    resources: all(-v),
                    price: p,
                }),
                Message::Answer(Answer {
                    follower: 0,
                    leader: id,
                    seq: id,
                    accept: true,
                    price: p,
                }),
                Message::AssignAck(AssignAck {
                    follower: 253,
                    leader: id,
                    seq: id,
                    sector: small,
                    accept: false,
                    price: -p,
                }),
                Message::Assign(Assign {
                    leader: 0,
                    follower: id,
                    seq: id,
                    sector: small,
                    x_m: v,
                    y_m: -v,
                    orbit_radius_m: v.abs(),
                }),
            ];
            for msg in msgs {
                let t = Transmit {
                    to: Addr::Follower(253),
                    msg,
                };
                let got = over_the_wire(&ids, &t);
                assert!(same(&got.msg, &msg), "{msg:?} came back as {:?}", got.msg);
            }
        }
    }

    /// Leader 0 bids for follower 1's sector 0.
    fn leader0_bid_to_follower1() -> Message {
        Message::Bid(Bid {
            leader: 0,
            follower: 1,
            seq: 3,
            sector: 0,
            amount: 1.0,
        })
    }

    #[test]
    fn numbers_no_drone_sends_are_refused_not_passed_to_the_negotiation() {
        let ids = SwarmIds::new(2);
        let response = |speed: f32, x: f32, price: f64| {
            Message::Response(Response {
                follower: 1,
                leader: 0,
                x_m: x,
                y_m: 10.0,
                speed_mps: speed,
                flight_time_s: 900.0,
                properties: [1.0; MAX_PROPERTIES],
                resources: [0.0; MAX_RESOURCES],
                price,
            })
        };
        // Follower 1 is system 4; leader 0 system 1.
        let ok = to_swarm(&response(12.0, 5.0, f64::INFINITY), 1, COMPANION_COMPONENT);
        assert!(
            ids.decode(4, &ok).unwrap().is_some(),
            "an infinite price means taken"
        );
        for (m, field) in [
            (response(0.0, 5.0, 0.0), "speed"),
            (response(-3.0, 5.0, 0.0), "speed"),
            (response(f32::NAN, 5.0, 0.0), "speed"),
            (response(12.0, f32::INFINITY, 0.0), "x"),
            (response(12.0, 5.0, f64::NAN), "price"),
        ] {
            let wire = to_swarm(&m, 1, COMPANION_COMPONENT);
            match ids.decode(4, &wire) {
                Err(DecodeError::OutOfRange {
                    message, field: f, ..
                }) => {
                    assert_eq!((message, f), ("FW_RESPONSE", field));
                }
                other => panic!("{field}: {other:?}"),
            }
        }
    }

    #[test]
    fn a_sender_that_is_not_who_the_message_says_is_refused() {
        let ids = SwarmIds::new(2);
        let bid = leader0_bid_to_follower1();
        let wire = to_swarm(&bid, 4, COMPANION_COMPONENT);
        assert!(ids.decode(1, &wire).unwrap().is_some());
        assert_eq!(
            ids.decode(2, &wire),
            Err(DecodeError::WrongSender {
                message: "FW_BID",
                source_system: 2,
                claimed: Addr::Leader(0)
            })
        );
        assert_eq!(ids.decode(0, &wire), Err(DecodeError::NoSource));
        // A follower cannot send a bid.
        assert!(matches!(
            ids.decode(3, &wire),
            Err(DecodeError::WrongSender { .. })
        ));
    }

    #[test]
    fn a_successor_speaks_for_its_coalition_and_the_failed_leader_for_nobody() {
        // Two coalitions; follower 3 (system 6) succeeds leader 0 (system 1).
        let mut ids = SwarmIds::new(2);
        assert_eq!(ids.acting(0), (1, 0));
        assert!(ids.succeed(0, 1, 4), "the leader's own roster");
        assert!(ids.succeed(0, 6, 5), "a higher epoch from its member");
        assert!(!ids.succeed(0, 7, 5), "same epoch, higher system id: stale");
        assert!(!ids.succeed(0, 1, 2), "an older epoch: stale");
        assert!(!ids.succeed(2, 6, 9), "no coalition 2");
        assert_eq!(ids.acting(0), (6, 5));
        assert_eq!(ids.system_id(Addr::Leader(0)), Ok(6));
        assert_eq!(ids.addr(6), Some(Addr::Leader(0)));
        assert_eq!(ids.addr(1), None);
        assert_eq!(ids.addr(2), Some(Addr::Leader(1)));
        let bid = leader0_bid_to_follower1();
        // The successor's bid to follower 1 (system 4) decodes; the same bid
        // from the failed leader is refused; a frame to it is for nobody.
        let wire = to_swarm(&bid, 4, COMPANION_COMPONENT);
        assert_eq!(ids.decode(6, &wire).unwrap().unwrap().from, Addr::Leader(0));
        assert!(matches!(
            ids.decode(1, &wire),
            Err(DecodeError::WrongSender { .. })
        ));
        let answer = Message::Answer(Answer {
            follower: 1,
            leader: 0,
            seq: 3,
            accept: true,
            price: 0.0,
        });
        assert_eq!(ids.decode(4, &to_swarm(&answer, 1, 191)), Ok(None));
        let r = ids.decode(4, &to_swarm(&answer, 6, 191)).unwrap().unwrap();
        assert_eq!(r.to, Addr::Leader(0));
        // A successor that fails in turn is succeeded again.
        assert!(ids.succeed(0, 7, 6));
        assert_eq!(ids.addr(6), Some(Addr::Follower(3)));
        assert_eq!(ids.system_id(Addr::Leader(0)), Ok(7));
        // Two members that took over at once: the lower system id leads.
        assert!(ids.succeed(0, 5, 6));
        assert!(!ids.succeed(0, 7, 6));
        assert_eq!(ids.system_id(Addr::Leader(0)), Ok(5));
    }

    #[test]
    fn accept_is_zero_or_one() {
        let mut wire = FW_ANSWER_DATA {
            accept: 2,
            ..Default::default()
        };
        assert_eq!(
            from_swarm(&SwarmMessage::FW_ANSWER(wire.clone())),
            Err(DecodeError::NotABool {
                message: "FW_ANSWER",
                field: "accept",
                value: 2
            })
        );
        wire.accept = 1;
        assert!(matches!(
            from_swarm(&SwarmMessage::FW_ANSWER(wire)),
            Ok(Some(Message::Answer(Answer { accept: true, .. })))
        ));
    }

    #[test]
    fn status_and_roster_are_not_negotiation() {
        let ids = SwarmIds::new(1);
        for m in [
            SwarmMessage::FW_STATUS(Default::default()),
            SwarmMessage::FW_ROSTER(Default::default()),
            SwarmMessage::FW_PERIMETER(Default::default()),
        ] {
            assert_eq!(ids.decode(1, &m), Ok(None));
        }
    }

    #[test]
    fn who_handles_what() {
        let r = |to| Received {
            from: Addr::Leader(0),
            to,
            msg: Message::OutbidAck(OutbidAck {
                leader: 0,
                follower: 0,
                seq: 0,
            }),
        };
        assert!(r(Addr::Followers).is_for(Addr::Follower(3)));
        assert!(!r(Addr::Followers).is_for(Addr::Leader(0)));
        assert!(r(Addr::Follower(3)).is_for(Addr::Follower(3)));
        assert!(!r(Addr::Follower(3)).is_for(Addr::Follower(4)));
        assert!(r(Addr::Leader(1)).is_for(Addr::Leader(1)));
    }
}
