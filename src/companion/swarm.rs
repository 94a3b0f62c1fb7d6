//! The companion's swarm link: signed MAVLink 2 frames of the swarm
//! dialect over UDP. Every frame sent is signed with the fleet key; every
//! frame received is deframed (bad input counted) and verified (unsigned,
//! forged, wrong-key and replayed frames counted and dropped) before the
//! negotiation sees it. FW_ROSTER frames keep the link's numbering current:
//! a roster of a newer epoch makes its sender the leader of its coalition
//! ([`SwarmIds::succeed`]).

use std::time::SystemTime;

use mavlink::MavHeader;
use tokio::net::UdpSocket;

use super::CompanionError;
use crate::coalition::instance::Instance;
use crate::coalition::protocol::Addr;
use crate::coalition::protocol::Transmit;
use crate::drone::succession::RosterMsg;
use crate::drone::{Phase, Status};
use crate::link::dialect::SwarmMessage;
use crate::link::signing::{Key, Signer, Timestamp, Verifier, VerifyStats};
use crate::link::swarm::{Received, SwarmIds, COMPANION_COMPONENT};
use crate::link::{roster, status};
use crate::link::{DeframeStats, Deframer};

/// What the swarm link hands the drone.
#[derive(Debug, Clone, PartialEq)]
pub enum SwarmIn {
    /// A negotiation message.
    Negotiation(Received),
    /// Another drone's FW_STATUS: who and in which phase.
    Status {
        /// The sender.
        from: Addr,
        /// Its phase.
        phase: Phase,
        /// Flight time left on its battery, seconds.
        battery_s: Option<f64>,
    },
    /// A leader's roster, news to this link (a newer epoch, or the acting
    /// leader's own repeat).
    Roster {
        /// The sender, as the roster made it: its coalition's leader.
        from: Addr,
        /// The roster.
        roster: RosterMsg,
    },
}

/// Counters of one swarm link.
#[derive(Debug, Clone, Copy, Default)]
pub struct SwarmCounters {
    /// Frames sent.
    pub sent: u64,
    /// Negotiation messages handed to the drone.
    pub received: u64,
    /// What the deframer dropped.
    pub deframe: DeframeStats,
    /// What the verifier dropped.
    pub verify: VerifyStats,
    /// Signed frames whose content did not decode into a message.
    pub undecodable: u64,
}

impl SwarmCounters {
    /// Frames dropped for any reason.
    pub fn rejected(&self) -> u64 {
        self.deframe.total_bad() + self.verify.dropped() + self.undecodable
    }
}

/// An open swarm link.
pub struct SwarmLink {
    socket: UdpSocket,
    peer: std::net::SocketAddr,
    ids: SwarmIds,
    sysid: u8,
    seq: u8,
    signer: Signer,
    verifier: Verifier,
    deframer: Deframer<SwarmMessage>,
    inbox: std::collections::VecDeque<SwarmIn>,
    counters: SwarmCounters,
    buf: Vec<u8>,
}

fn now_ts() -> Timestamp {
    Timestamp::from_system_time(SystemTime::now())
}

impl SwarmLink {
    /// Open `endpoint` (`udpout:HOST:PORT`: the radio medium, a router or a
    /// peer) as system `sysid`.
    pub async fn open(
        endpoint: &str,
        key: Key,
        ids: SwarmIds,
        sysid: u8,
    ) -> Result<SwarmLink, CompanionError> {
        let peer = endpoint
            .strip_prefix("udpout:")
            .and_then(|a| a.parse::<std::net::SocketAddr>().ok())
            .ok_or_else(|| {
                CompanionError::Endpoint(format!(
                    "--swarm {endpoint}: expected udpout:HOST:PORT (the radio medium or a MAVLink router)"
                ))
            })?;
        let local = if peer.ip().is_loopback() {
            "127.0.0.1:0"
        } else {
            "0.0.0.0:0"
        };
        let socket = UdpSocket::bind(local)
            .await
            .map_err(|source| CompanionError::Swarm {
                endpoint: endpoint.to_owned(),
                source,
            })?;
        Ok(SwarmLink {
            socket,
            peer,
            ids,
            sysid,
            seq: 0,
            // Link id: the system id, so that every sender has its own
            // timestamp stream.
            signer: Signer::new(key.clone(), sysid),
            verifier: Verifier::new(key),
            deframer: Deframer::new(),
            inbox: Default::default(),
            counters: SwarmCounters::default(),
            buf: vec![0u8; 4096],
        })
    }

    async fn send_msg(&mut self, msg: &SwarmMessage) {
        let header = MavHeader {
            system_id: self.sysid as _,
            component_id: COMPANION_COMPONENT as _,
            sequence: self.seq as _,
        };
        self.seq = self.seq.wrapping_add(1);
        match self.signer.sign(header, msg, now_ts()) {
            // `send_to` waits for the socket to be writable (a fresh
            // socket's first `try_send_to` would fail before the reactor has
            // seen it writable).
            Ok(frame) => match self.socket.send_to(&frame, self.peer).await {
                Ok(_) => self.counters.sent += 1,
                Err(e) => tracing::debug!(error = %e, "swarm send failed"),
            },
            Err(e) => tracing::warn!(error = %e, "cannot sign a swarm frame"),
        }
    }

    /// Send a negotiation message.
    pub async fn send(&mut self, t: &Transmit, _now: f64) {
        match self.ids.encode(t) {
            Ok(m) => self.send_msg(&m).await,
            Err(e) => tracing::warn!(error = %e, "swarm message without an address"),
        }
    }

    /// Broadcast this companion's FW_STATUS.
    pub async fn send_status(&mut self, s: &Status, inst: &Instance, now: f64) {
        let w = status::to_wire(s, inst, &self.ids, now);
        self.send_msg(&SwarmMessage::FW_STATUS(w)).await;
    }

    /// Broadcast a roster as the leader of its coalition (this link's
    /// numbering learns it first).
    pub async fn send_roster(&mut self, r: &RosterMsg) {
        self.ids.succeed(r.coalition as u16, self.sysid, r.epoch);
        let w = roster::to_wire(r, &self.ids);
        self.send_msg(&SwarmMessage::FW_ROSTER(w)).await;
    }

    /// The next message received (verified).
    pub async fn recv(&mut self) -> Option<SwarmIn> {
        loop {
            if let Some(r) = self.inbox.pop_front() {
                return Some(r);
            }
            let n = match self.socket.recv(&mut self.buf).await {
                Ok(n) => n,
                Err(e) => {
                    tracing::debug!(error = %e, "swarm receive failed");
                    return None;
                }
            };
            let ids = &mut self.ids;
            let inbox = &mut self.inbox;
            let counters = &mut self.counters;
            self.verifier.feed(
                &mut self.deframer,
                &self.buf[..n],
                now_ts(),
                |(h, _, msg), _sig| match ids.decode(h.system_id as u8, &msg) {
                    Ok(Some(r)) => {
                        counters.received += 1;
                        inbox.push_back(SwarmIn::Negotiation(r));
                    }
                    Ok(None) => match &msg {
                        SwarmMessage::FW_STATUS(st) => {
                            // A failed leader's system speaks for nobody.
                            if let (Some(phase), Some(from)) =
                                (status::phase_from(st.phase), ids.addr(h.system_id as u8))
                            {
                                inbox.push_back(SwarmIn::Status {
                                    from,
                                    phase,
                                    battery_s: (st.battery_remaining != u16::MAX)
                                        .then_some(st.battery_remaining as f64),
                                });
                            }
                        }
                        SwarmMessage::FW_ROSTER(w)
                            if ids.succeed(w.coalition as u16, h.system_id as u8, w.epoch) =>
                        {
                            inbox.push_back(SwarmIn::Roster {
                                from: Addr::Leader(w.coalition as u16),
                                roster: roster::from_wire(w, ids),
                            });
                        }
                        _ => {}
                    },
                    Err(e) => {
                        counters.undecodable += 1;
                        tracing::debug!(error = %e, "swarm frame dropped");
                    }
                },
            );
        }
    }

    /// The local address of the link's socket.
    pub fn local_addr(&self) -> std::io::Result<std::net::SocketAddr> {
        self.socket.local_addr()
    }

    /// Counters so far.
    pub fn counters(&self) -> SwarmCounters {
        let mut c = self.counters;
        c.deframe = self.deframer.stats();
        c.verify = self.verifier.stats();
        c
    }
}
