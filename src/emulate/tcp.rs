//! One emulated vehicle served on a TCP port, as ArduPilot SITL serves its
//! SERIAL0: every connected client gets the vehicle's frames, and whatever a
//! client sends reaches the vehicle through the [`crate::link::Deframer`]:
//! garbage, corrupt-CRC, unknown, undecodable and truncated frames are
//! counted and dropped; a client that goes away is forgotten.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavHeader, MavlinkVersion};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpListener;
use tokio::sync::mpsc;

use rand::{RngExt, SeedableRng};

use super::faults::FaultKind;
use super::Shell;
use crate::emulator::Vehicle;
use crate::link::deframe::UnknownCommand;
use crate::link::{DeframeStats, Deframer};

/// Counters of one vehicle's link.
#[derive(Debug, Default)]
pub struct LinkStats {
    /// Frames received and handled.
    pub received: AtomicU64,
    /// Bad frames dropped: bad CRC, unknown message id, undecodable
    /// payload, unsupported flags, truncated ([`DeframeStats::total_bad`]).
    pub dropped: AtomicU64,
    /// Of the dropped frames, those whose CRC did not match.
    pub bad_crc: AtomicU64,
    /// Bytes received outside any good frame.
    pub garbage_bytes: AtomicU64,
    /// Frames sent (to each client).
    pub sent: AtomicU64,
    /// Frames the vehicle produced (whether or not a client listened).
    pub produced: AtomicU64,
    /// Frames lost to an injected link fault (either direction).
    pub lost: AtomicU64,
    /// Largest delay of a wake-up behind its simulated schedule, µs of wall
    /// time: how far the runtime falls behind when overloaded.
    pub max_lag_us: AtomicU64,
    /// Simulated time the vehicle has been stepped to, µs (`u64::MAX` once it
    /// is down): the achieved real-time factor is its rate against the wall.
    pub sim_us: AtomicU64,
}

impl LinkStats {
    /// Add what a client's deframer counted (since it was last added).
    pub fn add_deframed(&self, d: &DeframeStats) {
        self.received.fetch_add(d.frames, Ordering::Relaxed);
        self.dropped.fetch_add(d.total_bad(), Ordering::Relaxed);
        self.bad_crc.fetch_add(d.bad_crc, Ordering::Relaxed);
        self.garbage_bytes
            .fetch_add(d.garbage_bytes, Ordering::Relaxed);
    }
}

/// Serve `vehicle` on `listener` until `shutdown` turns true.
pub async fn serve<V: Vehicle>(
    mut vehicle: V,
    listener: TcpListener,
    shell: Shell,
) -> std::io::Result<()> {
    let Shell {
        clock,
        stats,
        faults,
        mut shutdown,
        mirror,
    } = shell;
    let (in_tx, mut in_rx) = mpsc::channel::<Inbound>(1024);
    let mut clients: Vec<mpsc::Sender<Arc<Vec<u8>>>> = Vec::new();
    let mut link = LinkFaults::new(vehicle.sysid(), faults);
    loop {
        let now = clock.now();
        link.apply_due(&mut vehicle, now);
        vehicle.advance(now);
        stats.sim_us.store((now * 1e6) as u64, Ordering::Relaxed);
        while let Some((_, msg)) = vehicle.next_frame() {
            let Some(buf) = link.encode(vehicle.sysid(), &msg, now, &stats, mirror.as_ref()) else {
                continue;
            };
            let buf = Arc::new(buf);
            // A client too slow to keep up loses frames, as over a radio.
            clients.retain(|c| match c.try_send(buf.clone()) {
                Ok(()) => {
                    stats.sent.fetch_add(1, Ordering::Relaxed);
                    true
                }
                Err(mpsc::error::TrySendError::Full(_)) => true,
                Err(mpsc::error::TrySendError::Closed(_)) => false,
            });
        }
        if !vehicle.alive() {
            stats.sim_us.store(u64::MAX, Ordering::Relaxed);
            // Battery empty: the vehicle is down and silent.
            let _ = shutdown.changed().await;
            return Ok(());
        }
        let wake = clock.wall(vehicle.next_wakeup());
        tokio::select! {
            _ = tokio::time::sleep_until(wake) => {
                let lag = tokio::time::Instant::now().saturating_duration_since(wake).as_micros() as u64;
                stats.max_lag_us.fetch_max(lag, Ordering::Relaxed);
            }
            Some(inbound) = in_rx.recv() => {
                let now = clock.now();
                if link.drops(now) {
                    stats.lost.fetch_add(1, Ordering::Relaxed);
                    continue;
                }
                match inbound {
                    Inbound::Frame(h, m) => vehicle.on_frame(0, &h, &m, now),
                    Inbound::UnknownCommand(u) => {
                        if vehicle.unknown_command(0, &u, now).is_some() {
                            if let Some(buf) = link.unsupported_ack(vehicle.sysid(), &u, &stats) {
                                let buf = Arc::new(buf);
                                clients.retain(|c| !matches!(
                                    c.try_send(buf.clone()),
                                    Err(mpsc::error::TrySendError::Closed(_))
                                ));
                            }
                        }
                    }
                }
            }
            accepted = listener.accept() => {
                let (stream, peer) = accepted?;
                clients.push(spawn_client(stream, peer, in_tx.clone(), stats.clone()));
            }
            _ = shutdown.changed() => return Ok(()),
        }
    }
}

/// What a client's reader hands the vehicle.
// A frame travels unboxed, as it always has: the rare unknown command is
// the small variant.
#[allow(clippy::large_enum_variant)]
enum Inbound {
    /// A decoded frame.
    Frame(MavHeader, MavMessage),
    /// A command the dialect does not know.
    UnknownCommand(UnknownCommand),
}

fn spawn_client(
    stream: tokio::net::TcpStream,
    peer: SocketAddr,
    to_vehicle: mpsc::Sender<Inbound>,
    stats: Arc<LinkStats>,
) -> mpsc::Sender<Arc<Vec<u8>>> {
    let _ = stream.set_nodelay(true);
    let (mut read, mut write) = stream.into_split();
    let (tx, mut rx) = mpsc::channel::<Arc<Vec<u8>>>(4096);
    tokio::spawn(async move {
        while let Some(frame) = rx.recv().await {
            if let Err(e) = write.write_all(&frame).await {
                tracing::debug!(%peer, error = %e, "client write failed; dropping client");
                break;
            }
        }
    });
    tokio::spawn(async move {
        let mut buf = vec![0u8; 4096];
        let mut deframer = Deframer::<MavMessage>::new();
        let mut counted = DeframeStats::default();
        loop {
            let n = match read.read(&mut buf).await {
                Ok(n) => n,
                Err(e) => {
                    tracing::debug!(%peer, error = %e, "client read failed");
                    0
                }
            };
            if n == 0 {
                // A frame cut off by the close is counted as truncated.
                deframer.finish();
            } else {
                deframer.push(&buf[..n]);
            }
            while let Some((header, _, msg)) = deframer.next() {
                // Count what came before this frame first, so the counters
                // are current by the time the vehicle answers it.
                let now = deframer.stats();
                stats.add_deframed(&now.since(&counted));
                counted = now;
                if to_vehicle.send(Inbound::Frame(header, msg)).await.is_err() {
                    return;
                }
                while let Some(u) = deframer.take_unknown_command() {
                    if to_vehicle.send(Inbound::UnknownCommand(u)).await.is_err() {
                        return;
                    }
                }
            }
            while let Some(u) = deframer.take_unknown_command() {
                if to_vehicle.send(Inbound::UnknownCommand(u)).await.is_err() {
                    return;
                }
            }
            let now = deframer.stats();
            let new = now.since(&counted);
            if new.total_bad() > 0 || new.garbage_bytes > 0 {
                tracing::debug!(%peer, ?new, "dropped bad input");
            }
            stats.add_deframed(&new);
            counted = now;
            if n == 0 {
                tracing::debug!(%peer, "client closed");
                break;
            }
        }
    });
    tx
}

/// Injected faults of one vehicle and the state of its link.
pub(super) struct LinkFaults {
    pending: std::collections::VecDeque<(f64, FaultKind)>,
    down_until: f64,
    loss: f64,
    rng: rand::rngs::ChaCha8Rng,
    /// Sequence number of the next frame out.
    seq: u8,
}

impl LinkFaults {
    pub(super) fn new(sysid: u8, faults: Vec<(f64, FaultKind)>) -> LinkFaults {
        LinkFaults {
            pending: faults.into(),
            down_until: f64::NEG_INFINITY,
            loss: 0.0,
            rng: rand::rngs::ChaCha8Rng::seed_from_u64(sysid as u64),
            seq: 0,
        }
    }

    /// Apply the faults due at `now`.
    pub(super) fn apply_due(&mut self, vehicle: &mut impl Vehicle, now: f64) {
        while self.pending.front().is_some_and(|(t, _)| *t <= now) {
            let Some((t, kind)) = self.pending.pop_front() else {
                break;
            };
            tracing::info!(sysid = vehicle.sysid(), at = t, ?kind, "fault injected");
            match kind {
                FaultKind::LinkDown(s) => self.down_until = t + s,
                FaultKind::Loss(p) => self.loss = p,
                k => {
                    if let Some(f) = super::faults::vehicle_fault(k) {
                        vehicle.inject_fault(f);
                    }
                }
            }
        }
    }

    /// A frame the vehicle produced at `now`: counted, lost to an injected
    /// fault, or numbered, encoded as MAVLink 2 (from component 1) and handed
    /// to the `--gcs` mirror; the bytes to send.
    pub(super) fn encode(
        &mut self,
        sysid: u8,
        msg: &MavMessage,
        now: f64,
        stats: &LinkStats,
        mirror: Option<&super::gcs::Mirror>,
    ) -> Option<Vec<u8>> {
        stats.produced.fetch_add(1, Ordering::Relaxed);
        if self.drops(now) {
            stats.lost.fetch_add(1, Ordering::Relaxed);
            return None;
        }
        let (header, buf) = self.frame(sysid, msg)?;
        if let Some(m) = mirror {
            // A ground station that cannot keep up loses frames.
            let _ = m.try_send((header, msg.clone()));
        }
        Some(buf)
    }

    /// `msg` from the autopilot (component 1) of `sysid`, numbered next,
    /// as a MAVLink 2 frame.
    fn frame(&mut self, sysid: u8, msg: &MavMessage) -> Option<(MavHeader, Vec<u8>)> {
        let header = MavHeader {
            system_id: sysid as _,
            component_id: 1,
            sequence: self.seq,
        };
        self.seq = self.seq.wrapping_add(1);
        let mut buf = Vec::with_capacity(64);
        mavlink::write_versioned_msg(&mut buf, MavlinkVersion::V2, header, msg).ok()?;
        Some((header, buf))
    }

    /// COMMAND_ACK UNSUPPORTED for `cmd`, numbered and encoded as
    /// [`encode`](Self::encode) does (not mirrored): the mavlink crate's
    /// COMMAND_ACK holds only known commands, so it is encoded with one and
    /// the command field (the payload's first two bytes) and the checksum
    /// are then set to the unknown one's.
    pub(super) fn unsupported_ack(
        &mut self,
        sysid: u8,
        cmd: &UnknownCommand,
        stats: &LinkStats,
    ) -> Option<Vec<u8>> {
        use mavlink::dialects::ardupilotmega as apm;
        use mavlink::Message;
        stats.produced.fetch_add(1, Ordering::Relaxed);
        let ack = MavMessage::COMMAND_ACK(apm::COMMAND_ACK_DATA {
            command: apm::MavCmd::MAV_CMD_NAV_WAYPOINT,
            result: apm::MavResult::MAV_RESULT_UNSUPPORTED,
            progress: 0,
            result_param2: 0,
            target_system: cmd.header.system_id as u8,
            target_component: cmd.header.component_id,
        });
        let (_, mut buf) = self.frame(sysid, &ack)?;
        // MAVLink 2: 10 header bytes, the payload, the checksum.
        let len = *buf.get(1)? as usize;
        if buf.len() < 12 + len || len < 2 {
            return None;
        }
        buf[10..12].copy_from_slice(&cmd.command.to_le_bytes());
        let crc =
            crate::link::deframe::crc16(&buf[1..10 + len], MavMessage::extra_crc(ack.message_id()));
        buf[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
        Some(buf)
    }

    /// True when a frame at `now` is lost.
    pub(super) fn drops(&mut self, now: f64) -> bool {
        now < self.down_until || (self.loss > 0.0 && self.rng.random_bool(self.loss))
    }
}
