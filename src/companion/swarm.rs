//! The companion's swarm link over UDP: the socket only. What goes over it
//! (signing, verification, deframing, the codec, the counters) is the pure
//! [`crate::onboard::swarm::SwarmEndpoint`]; [`SwarmLink`] joins the two for
//! a program that wants the endpoint on its own socket.

use std::time::SystemTime;

use tokio::net::UdpSocket;

use super::CompanionError;
use crate::coalition::protocol::Transmit;
use crate::link::signing::{Key, Timestamp};
use crate::link::swarm::SwarmIds;
pub use crate::onboard::swarm::{SwarmCounters, SwarmEndpoint, SwarmIn};

/// The largest datagram read.
const MAX_DATAGRAM: usize = 4096;

/// The system time as a signing timestamp: what the driver passes the pure
/// endpoint.
pub fn now_ts() -> Timestamp {
    Timestamp::from_system_time(SystemTime::now())
}

/// A UDP socket sending to one peer (the radio medium, a router or a peer)
/// and receiving whatever reaches it.
pub struct SwarmSocket {
    socket: UdpSocket,
    peer: std::net::SocketAddr,
    buf: Vec<u8>,
}

impl SwarmSocket {
    /// Open `endpoint` (`udpout:HOST:PORT`).
    pub async fn open(endpoint: &str) -> Result<SwarmSocket, CompanionError> {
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
        Ok(SwarmSocket {
            socket,
            peer,
            buf: vec![0u8; MAX_DATAGRAM],
        })
    }

    /// Send one datagram to the peer; a failure is logged and the datagram
    /// lost, as on a radio.
    pub async fn send(&self, datagram: &[u8]) {
        // `send_to` waits for the socket to be writable (a fresh socket's
        // first `try_send_to` would fail before the reactor has seen it
        // writable).
        if let Err(e) = self.socket.send_to(datagram, self.peer).await {
            tracing::debug!(error = %e, "swarm send failed");
        }
    }

    /// The next datagram received; `None` when the socket fails.
    pub async fn recv(&mut self) -> Option<&[u8]> {
        match self.socket.recv(&mut self.buf).await {
            Ok(n) => Some(&self.buf[..n]),
            Err(e) => {
                tracing::debug!(error = %e, "swarm receive failed");
                None
            }
        }
    }

    /// The socket's local address.
    pub fn local_addr(&self) -> std::io::Result<std::net::SocketAddr> {
        self.socket.local_addr()
    }
}

/// A swarm endpoint on its own socket, stamped with the system time.
pub struct SwarmLink {
    socket: SwarmSocket,
    endpoint: SwarmEndpoint,
    inbox: std::collections::VecDeque<SwarmIn>,
}

impl SwarmLink {
    /// Open `endpoint` (`udpout:HOST:PORT`) as system `sysid`.
    pub async fn open(
        endpoint: &str,
        key: Key,
        ids: SwarmIds,
        sysid: u8,
    ) -> Result<SwarmLink, CompanionError> {
        Ok(SwarmLink {
            socket: SwarmSocket::open(endpoint).await?,
            endpoint: SwarmEndpoint::new(key, ids, sysid),
            inbox: Default::default(),
        })
    }

    /// Send a negotiation message.
    pub async fn send(&mut self, t: &Transmit) {
        self.endpoint.send(t, now_ts());
        while let Some(d) = self.endpoint.poll_datagram() {
            self.socket.send(&d).await;
        }
    }

    /// The next message received (verified).
    pub async fn recv(&mut self) -> Option<SwarmIn> {
        loop {
            if let Some(r) = self.inbox.pop_front() {
                return Some(r);
            }
            let datagram = self.socket.recv().await?;
            self.inbox.extend(self.endpoint.receive(datagram, now_ts()));
        }
    }

    /// The local address of the link's socket.
    pub fn local_addr(&self) -> std::io::Result<std::net::SocketAddr> {
        self.socket.local_addr()
    }

    /// Counters so far.
    pub fn counters(&self) -> SwarmCounters {
        self.endpoint.counters()
    }
}
