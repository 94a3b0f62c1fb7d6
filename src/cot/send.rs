//! The Cursor on Target feed's tokio driver: once a second of wall time
//! it takes the latest [`Picture`], asks the [`Schedule`] what is due and
//! sends it to every endpoint, each in its own format. UDP never blocks
//! the feed; a TCP endpoint that is down is tried again every
//! [`RECONNECT_S`] seconds and its events meanwhile are dropped (a TAK
//! server wants the present, not a backlog), as are events a slow server
//! does not take within [`WRITE_TIMEOUT_S`].

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use tokio::io::AsyncWriteExt;
use tokio::net::{TcpStream, UdpSocket};
use tokio::sync::watch;

use super::endpoint::{Endpoint, Transport};
use super::event::Event;
use super::picture::Picture;
use super::schedule::{Schedule, TICK_MS};
use super::{proto, xml};

/// Seconds between two connection attempts to a TCP endpoint.
pub const RECONNECT_S: u64 = 5;
/// Seconds a TCP write may take before its events are dropped.
pub const WRITE_TIMEOUT_S: u64 = 2;

/// What the feed did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct FeedStats {
    /// Events sent (counted once per endpoint).
    pub events: u64,
    /// Bytes sent.
    pub bytes: u64,
    /// Events dropped: a send failed, or a TCP endpoint was down.
    pub dropped: u64,
}

/// Why the feed could not start.
#[derive(Debug, thiserror::Error)]
#[error("--cot {endpoint}: cannot open a socket: {source}")]
pub struct FeedError {
    /// The endpoint, as written.
    pub endpoint: String,
    /// Cause.
    pub source: std::io::Error,
}

enum Link {
    Udp(UdpSocket),
    Tcp {
        stream: Option<TcpStream>,
        next_try: tokio::time::Instant,
    },
}

struct Sink {
    endpoint: Endpoint,
    link: Link,
    warned: bool,
}

impl Sink {
    async fn open(endpoint: Endpoint) -> Result<Sink, FeedError> {
        let link = match endpoint.transport {
            Transport::Udp => {
                let any: std::net::SocketAddr = if endpoint.addr.is_ipv4() {
                    ([0, 0, 0, 0], 0).into()
                } else {
                    (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
                };
                let s = UdpSocket::bind(any).await.map_err(|source| FeedError {
                    endpoint: endpoint.text.clone(),
                    source,
                })?;
                if endpoint.addr.ip().is_multicast() && endpoint.addr.is_ipv4() {
                    // The local network only, as TAK clients' SA mesh.
                    let _ = s.set_multicast_ttl_v4(1);
                    let _ = s.set_multicast_loop_v4(true);
                }
                Link::Udp(s)
            }
            Transport::Tcp => Link::Tcp {
                stream: None,
                next_try: tokio::time::Instant::now(),
            },
        };
        Ok(Sink {
            endpoint,
            link,
            warned: false,
        })
    }

    fn encode(&self, e: &Event) -> Vec<u8> {
        match (self.endpoint.proto, self.endpoint.transport) {
            (false, _) => xml::encode(e).into_bytes(),
            (true, Transport::Udp) => proto::mesh(e),
            (true, Transport::Tcp) => proto::stream(e),
        }
    }

    async fn send(&mut self, events: &[Event], stats: &mut FeedStats) {
        let text = self.endpoint.text.clone();
        let addr = self.endpoint.addr;
        let payloads: Vec<Vec<u8>> = events.iter().map(|e| self.encode(e)).collect();
        match &mut self.link {
            Link::Udp(s) => {
                for p in payloads {
                    match s.send_to(&p, addr).await {
                        Ok(n) => {
                            stats.events += 1;
                            stats.bytes += n as u64;
                        }
                        Err(e) => {
                            stats.dropped += 1;
                            if !self.warned {
                                tracing::warn!(endpoint = %text, error = %e, "a CoT datagram was not sent");
                                self.warned = true;
                            }
                        }
                    }
                }
            }
            Link::Tcp { stream, next_try } => {
                let now = tokio::time::Instant::now();
                if stream.is_none() && now >= *next_try {
                    *next_try = now + Duration::from_secs(RECONNECT_S);
                    match tokio::time::timeout(
                        Duration::from_secs(WRITE_TIMEOUT_S),
                        TcpStream::connect(addr),
                    )
                    .await
                    {
                        Ok(Ok(s)) => {
                            let _ = s.set_nodelay(true);
                            tracing::info!(endpoint = %text, "CoT connected");
                            *stream = Some(s);
                            self.warned = false;
                        }
                        Ok(Err(e)) if !self.warned => {
                            tracing::warn!(endpoint = %text, error = %e, "CoT endpoint refused; trying again every {RECONNECT_S} s");
                            self.warned = true;
                        }
                        _ => {}
                    }
                }
                let Some(s) = stream.as_mut() else {
                    stats.dropped += payloads.len() as u64;
                    return;
                };
                let all: Vec<u8> = payloads.concat();
                let written =
                    tokio::time::timeout(Duration::from_secs(WRITE_TIMEOUT_S), s.write_all(&all))
                        .await;
                match written {
                    Ok(Ok(())) => {
                        stats.events += payloads.len() as u64;
                        stats.bytes += all.len() as u64;
                    }
                    _ => {
                        tracing::warn!(endpoint = %text, "CoT connection lost; reconnecting");
                        stats.dropped += payloads.len() as u64;
                        *stream = None;
                    }
                }
            }
        }
    }
}

/// Unix milliseconds now.
pub fn unix_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// Open a socket for every endpoint (TCP ones connect on the first tick).
pub async fn open(endpoints: &[Endpoint]) -> Result<Vec<SinkHandle>, FeedError> {
    let mut out = Vec::new();
    for e in endpoints {
        out.push(SinkHandle(Sink::open(e.clone()).await?));
    }
    Ok(out)
}

/// An endpoint opened by [`open`].
pub struct SinkHandle(Sink);

/// Feed `sinks` from `picture` once a second until `stop` turns true.
pub async fn feed(
    mut sinks: Vec<SinkHandle>,
    picture: watch::Receiver<Picture>,
    mut stop: watch::Receiver<bool>,
) -> FeedStats {
    let mut schedule = Schedule::new();
    let mut stats = FeedStats::default();
    let mut tick = tokio::time::interval(Duration::from_millis(TICK_MS));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            r = stop.changed() => {
                if r.is_err() || *stop.borrow() {
                    break;
                }
                continue;
            }
        }
        let p = picture.borrow().clone();
        let due = schedule.due(&p, unix_ms());
        if due.is_empty() {
            continue;
        }
        for s in &mut sinks {
            s.0.send(&due, &mut stats).await;
        }
    }
    stats
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cot::picture::{Airframe, Drone};
    use tokio::io::AsyncReadExt;

    fn picture() -> Picture {
        Picture {
            drones: vec![Drone {
                system_id: 4,
                callsign: "OBS-A1 (4)".into(),
                airframe: Airframe::Rotary,
                duty: None,
                coalition: None,
                sector: None,
                phase: None,
                lat: 35.1,
                lon: -111.7,
                hae_m: 2160.0,
                alt_rel_m: 60.0,
                ce_m: 6.0,
                le_m: 10.0,
                course_deg: 90.0,
                speed_mps: 3.0,
                battery_pct: Some(70.0),
                battery_s: None,
                age_s: 0.0,
                lost: false,
                track: Vec::new(),
                fix: 1,
            }],
            ..Picture::default()
        }
    }

    #[tokio::test]
    async fn a_tcp_server_gets_xml_events_back_to_back_and_a_udp_mesh_gets_protobuf() {
        let server = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let mesh = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let endpoints: Vec<Endpoint> = [
            format!("tcp:{}", server.local_addr().unwrap()),
            format!("udp:{}?proto=1", mesh.local_addr().unwrap()),
        ]
        .iter()
        .map(|e| e.parse().unwrap())
        .collect();
        let sinks = open(&endpoints).await.unwrap();
        let (_tx, rx) = watch::channel(picture());
        let (stop_tx, stop_rx) = watch::channel(false);
        let feed = tokio::spawn(feed(sinks, rx, stop_rx));
        let (mut conn, _) = server.accept().await.unwrap();
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        while !String::from_utf8_lossy(&got).contains("</event>") {
            let n = conn.read(&mut buf).await.unwrap();
            assert!(n > 0, "the feed closed the connection");
            got.extend_from_slice(&buf[..n]);
        }
        let text = String::from_utf8(got).unwrap();
        assert!(text.starts_with("<?xml"), "{text}");
        assert!(text.contains("uid=\"firewatch.uav.4\""), "{text}");
        let n = mesh.recv(&mut buf).await.unwrap();
        assert_eq!(&buf[..3], &[0xbf, 0x01, 0xbf]);
        assert!(String::from_utf8_lossy(&buf[..n]).contains("OBS-A1 (4)"));
        stop_tx.send(true).unwrap();
        let stats = feed.await.unwrap();
        // One drone to two endpoints; nothing dropped.
        assert_eq!((stats.events, stats.dropped), (2, 0));
    }
}
