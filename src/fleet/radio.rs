//! The swarm's radio medium for a fleet flown on one machine, a thin tokio
//! driver of [`crate::medium::Medium`]: every companion sends its swarm
//! frames (UDP datagrams) here, each goes into the medium with its length
//! and the simulated time, and what the medium delivers goes out to the
//! receiver's socket when it is due. So range, loss (bursts included),
//! latency, duplication, order per pair and the shared channel's airtime
//! are the same rules as in `montecarlo` (docs/medium.md). It forwards
//! bytes as they are (signed frames stay signed); it learns each
//! companion's address from the system id of the frames it sends and its
//! position from what the runner observes.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

use tokio::net::UdpSocket;
use tokio::sync::{mpsc, watch};

use crate::clock::SimClock;
use crate::coalition::protocol::Time;
use crate::medium::{BusiestSecond, LinkModel, Medium};
use crate::model::Vec2;

/// Counters of the medium.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct RadioStats {
    /// Frames received from companions.
    pub frames: u64,
    /// Copies delivered.
    pub delivered: u64,
    /// Copies lost (by the medium, or a failed send to the receiver).
    pub lost: u64,
    /// Copies not delivered because the receiver was out of range.
    pub out_of_range: u64,
    /// Extra copies (duplication).
    pub duplicated: u64,
    /// Frames dropped at their sender: the transmit queue was full.
    pub overflow: u64,
    /// Bytes put on the air.
    pub bytes: u64,
    /// Seconds of airtime, all senders (simulated).
    pub airtime_s: f64,
    /// Seconds frames waited for a busy channel, in all (simulated).
    pub channel_wait_s: f64,
    /// Longest wait of one frame for the channel, simulated seconds.
    pub max_channel_wait_s: f64,
    /// The channel's busiest second.
    pub busiest_second: BusiestSecond,
}

/// Positions of the drones by system id, local metres (fed by the runner).
pub type Positions = Arc<Mutex<BTreeMap<u8, Vec2>>>;

/// System id of a MAVLink 1 or 2 frame's sender.
pub fn frame_sysid(frame: &[u8]) -> Option<u8> {
    match frame.first()? {
        0xFD => frame.get(5).copied(),
        0xFE => frame.get(3).copied(),
        _ => None,
    }
}

/// Message id of a MAVLink 2 frame (a MAVLink 1 frame's one byte).
pub fn frame_message_id(frame: &[u8]) -> Option<u32> {
    match frame.first()? {
        0xFD => {
            let b = frame.get(7..10)?;
            Some(b[0] as u32 | (b[1] as u32) << 8 | (b[2] as u32) << 16)
        }
        0xFE => frame.get(5).map(|&b| b as u32),
        _ => None,
    }
}

/// Run the medium on `socket` until `shutdown`; every frame received is
/// also handed to `observer`. Returns the counters. The medium's nodes are
/// the companions' system ids; the simulated time is `clock`'s.
pub async fn serve(
    socket: UdpSocket,
    model: LinkModel,
    clock: SimClock,
    seed: u64,
    positions: Positions,
    observer: mpsc::Sender<Vec<u8>>,
    mut shutdown: watch::Receiver<bool>,
) -> std::io::Result<RadioStats> {
    let mut medium: Medium<Arc<Vec<u8>>> = Medium::new(model, seed);
    let mut peers: BTreeMap<u8, SocketAddr> = BTreeMap::new();
    let mut failed = 0u64;
    let mut buf = vec![0u8; 4096];
    let stats = |m: &Medium<Arc<Vec<u8>>>, failed: u64| {
        let s = m.stats();
        RadioStats {
            frames: s.frames,
            delivered: s.delivered.saturating_sub(failed),
            lost: s.lost + failed,
            out_of_range: s.out_of_range,
            overflow: s.overflow,
            duplicated: s.duplicated,
            bytes: s.channel.bytes,
            airtime_s: s.channel.airtime_s,
            channel_wait_s: s.channel.wait_s,
            max_channel_wait_s: s.channel.max_wait_s,
            busiest_second: s.channel.busiest,
        }
    };
    loop {
        let next = medium.poll_timeout().map(|t| clock.wall(t.secs()));
        tokio::select! {
            r = socket.recv_from(&mut buf) => {
                let (n, from) = r?;
                let frame = Arc::new(buf[..n].to_vec());
                let Some(sender) = frame_sysid(&frame) else { continue };
                peers.insert(sender, from);
                tracing::trace!(sender, peers = peers.len(), t = clock.now(), "radio frame");
                // The observer may lag behind; it loses frames, not the fleet.
                let _ = observer.try_send(frame.to_vec());
                if let Ok(p) = positions.lock() {
                    // Only companions that sent (whose address is known)
                    // are on the air.
                    for (&id, &pos) in p.iter().filter(|(id, _)| peers.contains_key(id)) {
                        medium.set_position(id as usize, pos);
                    }
                }
                let now = Time::from_secs(clock.now());
                medium.send(sender as usize, frame, n, now);
            }
            _ = async { tokio::time::sleep_until(next.unwrap_or_else(tokio::time::Instant::now)).await }, if next.is_some() => {
                let now = Time::from_secs(clock.now());
                while let Some(d) = medium.poll_deliver(now) {
                    let Some(&to) = peers.get(&(d.to as u8)) else { continue };
                    if let Err(e) = socket.send_to(&d.payload, to).await {
                        tracing::debug!(to = %to, error = %e, "radio delivery failed");
                        failed += 1;
                    }
                }
            }
            _ = shutdown.changed() => return Ok(stats(&medium, failed)),
        }
    }
}
