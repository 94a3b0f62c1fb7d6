//! One emulated PX4 served as PX4 SITL serves its MAVLink instances: an API
//! (onboard) link from local port 14580 + i to 14540 + i and a GCS link from
//! local port 18570 + i to 14550, both streaming without being asked. Each
//! link answers whoever last wrote to it, as PX4 does; until then it sends
//! to the configured remote port. Bad input (garbage, corrupt CRC, unknown,
//! undecodable or truncated frames) is counted and dropped.

use std::net::SocketAddr;
use std::sync::atomic::Ordering;

use mavlink::dialects::ardupilotmega::MavMessage;
use tokio::net::UdpSocket;

use super::tcp::{LinkFaults, LinkStats};
use super::Shell;
use crate::clock::SimClock;
use crate::emulator::{Link, Vehicle};
use crate::link::Deframer;

/// One UDP link: its socket and where it sends.
pub struct UdpLink {
    /// The bound socket.
    pub socket: UdpSocket,
    /// Where frames go (the last peer that wrote, or the configured port).
    pub remote: SocketAddr,
}

/// Serve `vehicle` on its links (index = the vehicle's link number) until
/// `shutdown` turns true.
pub async fn serve<V: Vehicle>(
    mut vehicle: V,
    mut links: Vec<UdpLink>,
    shell: Shell,
) -> std::io::Result<()> {
    let Shell {
        clock,
        stats,
        faults,
        mut shutdown,
        mirror,
    } = shell;
    let mut faults = LinkFaults::new(vehicle.sysid(), faults);
    let mut bufs = [[0u8; 2048], [0u8; 2048]];
    loop {
        let now = clock.now();
        faults.apply_due(&mut vehicle, now);
        vehicle.advance(now);
        stats.sim_us.store((now * 1e6) as u64, Ordering::Relaxed);
        while let Some((to, msg)) = vehicle.next_frame() {
            if matches!(to, Link::Only(l) if l as usize >= links.len()) {
                // For a link this vehicle does not have.
                continue;
            }
            let Some(buf) = faults.encode(vehicle.sysid(), &msg, now, &stats, mirror.as_ref())
            else {
                continue;
            };
            for (i, link) in links.iter().enumerate() {
                if to == Link::All || to == Link::Only(i as u8) {
                    send(link, &buf, &stats);
                }
            }
        }
        if !vehicle.alive() {
            stats.sim_us.store(u64::MAX, Ordering::Relaxed);
            let _ = shutdown.changed().await;
            return Ok(());
        }
        let wake = clock.wall(vehicle.next_wakeup());
        let [b0, b1] = &mut bufs;
        // The API link always; the GCS link unless the fleet has none.
        let (api, gcs) = match &links[..] {
            [a, g] => (&a.socket, Some(&g.socket)),
            [a] => (&a.socket, None),
            _ => return Err(std::io::Error::other("a PX4 vehicle has one or two links")),
        };
        tokio::select! {
            _ = tokio::time::sleep_until(wake) => {
                let lag = tokio::time::Instant::now().saturating_duration_since(wake).as_micros() as u64;
                stats.max_lag_us.fetch_max(lag, Ordering::Relaxed);
            }
            r = api.recv_from(b0) => {
                let (n, peer) = r?;
                links[0].remote = peer;
                let acks = deliver(&mut vehicle, 0, &bufs[0][..n], &clock, &mut faults, &stats);
                send_acks(&links, acks, &stats);
            }
            r = async { match gcs { Some(g) => g.recv_from(b1).await, None => std::future::pending().await } } => {
                let (n, peer) = r?;
                links[1].remote = peer;
                let acks = deliver(&mut vehicle, 1, &bufs[1][..n], &clock, &mut faults, &stats);
                send_acks(&links, acks, &stats);
            }
            _ = shutdown.changed() => return Ok(()),
        }
    }
}

fn send(link: &UdpLink, frame: &[u8], stats: &LinkStats) {
    match link.socket.try_send_to(frame, link.remote) {
        Ok(_) => {
            stats.sent.fetch_add(1, Ordering::Relaxed);
        }
        // A full socket buffer loses the frame, as a radio would.
        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
        Err(e) => tracing::debug!(remote = %link.remote, error = %e, "send failed"),
    }
}

/// Send the COMMAND_ACKs of unknown commands where the vehicle said.
fn send_acks(links: &[UdpLink], acks: Vec<(Link, Vec<u8>)>, stats: &LinkStats) {
    for (to, buf) in acks {
        for (i, link) in links.iter().enumerate() {
            if to == Link::All || to == Link::Only(i as u8) {
                send(link, &buf, stats);
            }
        }
    }
}

/// Hand every frame of one datagram to the vehicle; a frame cut off by the
/// datagram's end counts as truncated. The COMMAND_ACKs UNSUPPORTED of the
/// commands the dialect does not know, and where they go.
fn deliver<V: Vehicle>(
    vehicle: &mut V,
    link: u8,
    datagram: &[u8],
    clock: &SimClock,
    faults: &mut LinkFaults,
    stats: &LinkStats,
) -> Vec<(Link, Vec<u8>)> {
    let mut deframer = Deframer::<MavMessage>::new();
    deframer.push(datagram);
    deframer.finish();
    for (h, _, m) in deframer.by_ref() {
        let now = clock.now();
        if faults.drops(now) {
            stats.lost.fetch_add(1, Ordering::Relaxed);
        } else {
            vehicle.on_frame(link, &h, &m, now);
        }
    }
    stats.add_deframed(&deframer.stats());
    let mut acks = Vec::new();
    while let Some(u) = deframer.take_unknown_command() {
        let now = clock.now();
        if faults.drops(now) {
            stats.lost.fetch_add(1, Ordering::Relaxed);
        } else if let Some(to) = vehicle.unknown_command(link, &u, now) {
            if let Some(buf) = faults.unsupported_ack(vehicle.sysid(), &u, stats) {
                acks.push((to, buf));
            }
        }
    }
    acks
}
