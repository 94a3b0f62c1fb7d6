//! The companion's link to its autopilot: one mavlink connection (any
//! address the mavlink crate accepts), opened again whenever it fails,
//! carrying the frames the machine numbered (component 191 of the drone's
//! system). The adapter
//! decides what a silent autopilot means; this only keeps the pipe open.

use std::sync::Arc;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{AsyncMavConnection, MavHeader, MavlinkVersion};
use tokio::sync::{mpsc, watch};

/// Pause before opening a failed connection again.
const RECONNECT: Duration = Duration::from_millis(500);

/// The running link.
pub struct AutopilotLink {
    to_vehicle: mpsc::Sender<(MavHeader, MavMessage)>,
    from_vehicle: mpsc::Receiver<(MavHeader, MavMessage)>,
}

impl AutopilotLink {
    /// Open `endpoint` (and keep opening it) until `shutdown`.
    pub fn start(endpoint: String, shutdown: watch::Receiver<bool>) -> AutopilotLink {
        let (to_tx, to_rx) = mpsc::channel(1024);
        let (from_tx, from_rx) = mpsc::channel(4096);
        tokio::spawn(keep_open(endpoint, to_rx, from_tx, shutdown));
        AutopilotLink {
            to_vehicle: to_tx,
            from_vehicle: from_rx,
        }
    }

    /// Queue `msg` with `header` (the machine's: component 191 of the
    /// drone's system, numbered); lost if the link is down (the adapter
    /// retries what matters).
    pub fn send(&mut self, header: MavHeader, msg: MavMessage) {
        let _ = self.to_vehicle.try_send((header, msg));
    }

    /// The next frame from the autopilot.
    pub async fn recv(&mut self) -> Option<(MavHeader, MavMessage)> {
        self.from_vehicle.recv().await
    }
}

async fn keep_open(
    endpoint: String,
    mut to_vehicle: mpsc::Receiver<(MavHeader, MavMessage)>,
    from_vehicle: mpsc::Sender<(MavHeader, MavMessage)>,
    mut shutdown: watch::Receiver<bool>,
) {
    let mut failures = 0u32;
    loop {
        if *shutdown.borrow() {
            return;
        }
        let conn = match mavlink::connect_async::<MavMessage>(&endpoint).await {
            Ok(mut c) => {
                c.set_protocol_version(MavlinkVersion::V2);
                if failures > 0 {
                    tracing::info!(%endpoint, attempts = failures + 1, "autopilot link open");
                }
                failures = 0;
                Arc::new(c)
            }
            Err(e) => {
                failures += 1;
                // Said once (a vehicle still booting refuses for a while);
                // each further attempt at debug level.
                if failures == 1 {
                    tracing::warn!(%endpoint, error = %e, "cannot open the autopilot link; retrying every {} ms until it opens", RECONNECT.as_millis());
                } else {
                    tracing::debug!(%endpoint, error = %e, attempt = failures, "autopilot link still not open");
                }
                tokio::select! {
                    _ = tokio::time::sleep(RECONNECT) => continue,
                    _ = shutdown.changed() => return,
                }
            }
        };
        let reader = {
            let conn = conn.clone();
            let from_vehicle = from_vehicle.clone();
            tokio::spawn(async move {
                loop {
                    match conn.recv().await {
                        Ok(frame) => {
                            if from_vehicle.send(frame).await.is_err() {
                                return;
                            }
                        }
                        Err(mavlink::error::MessageReadError::Io(e)) => {
                            tracing::debug!(error = %e, "autopilot link read failed");
                            return;
                        }
                        // Frames that do not parse are dropped by the reader.
                        Err(_) => {}
                    }
                }
            })
        };
        loop {
            tokio::select! {
                out = to_vehicle.recv() => {
                    let Some((h, m)) = out else { reader.abort(); return };
                    if let Err(e) = conn.send(&h, &m).await {
                        tracing::debug!(error = %e, "autopilot link write failed; reopening");
                        break;
                    }
                }
                _ = async {
                    while !reader.is_finished() {
                        tokio::time::sleep(Duration::from_millis(100)).await;
                    }
                } => break,
                _ = shutdown.changed() => { reader.abort(); return }
            }
        }
        reader.abort();
        tokio::select! {
            _ = tokio::time::sleep(RECONNECT) => {}
            _ = shutdown.changed() => return,
        }
    }
}
