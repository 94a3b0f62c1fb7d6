//! The operating picture's outputs on the command line: `--cot ENDPOINT`
//! (repeatable) and `--serve ADDR` of `firewatch run` and `firewatch cot`,
//! and `firewatch cot` itself: the picture of a fleet flying elsewhere,
//! from its ground-station stream (`--gcs udpin:HOST:PORT`, what `firewatch
//! run --gcs udpout:...` or a MAVLink router relays) and optionally the
//! swarm (`--swarm udpout:IP:PORT`), with the mission's plan when
//! `--mission` is given.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use tokio::net::UdpSocket;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use super::CliError;
use crate::cot::send::FeedStats;
use crate::cot::{Endpoint, Picture, Plan, Watch};

/// `--cot` and `--serve`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct PictureArgs {
    /// Send the fleet as Cursor on Target to this endpoint (repeat for
    /// several): udp:HOST:PORT (unicast or multicast, e.g. TAK's
    /// udp:239.2.3.1:6969) or tcp:HOST:PORT (a TAK server's plain input);
    /// CoT XML, or TAK Protocol v1 with ?proto=1 after it.
    #[arg(long = "cot", value_name = "ENDPOINT")]
    cot: Vec<String>,
    /// Serve the live page of the fleet on this address (HOST:PORT, e.g.
    /// 127.0.0.1:8080).
    #[arg(long, value_name = "ADDR")]
    serve: Option<String>,
}

impl PictureArgs {
    /// Whether any output is asked for.
    pub(super) fn wanted(&self) -> bool {
        !self.cot.is_empty() || self.serve.is_some()
    }

    /// The endpoints, checked (a bad one: exit 2).
    pub(super) fn endpoints(&self) -> Result<Vec<Endpoint>, CliError> {
        self.cot
            .iter()
            .map(|c| {
                c.parse().map_err(|e: crate::cot::endpoint::EndpointError| {
                    CliError::Usage(e.to_string())
                })
            })
            .collect()
    }
}

/// The running outputs.
pub(super) struct Outputs {
    stop: watch::Sender<bool>,
    feed: Option<JoinHandle<FeedStats>>,
    server: Option<JoinHandle<std::io::Result<()>>>,
    endpoints: Vec<String>,
}

/// Start the feed and the page for `picture`.
pub(super) async fn start(
    args: &PictureArgs,
    endpoints: Vec<Endpoint>,
    picture: watch::Receiver<Picture>,
) -> Result<Outputs, CliError> {
    let (stop, stop_rx) = watch::channel(false);
    let names = endpoints.iter().map(|e| e.text.clone()).collect();
    let feed = if endpoints.is_empty() {
        None
    } else {
        let sinks = crate::cot::send::open(&endpoints)
            .await
            .map_err(|e| CliError::Other(e.into()))?;
        Some(tokio::spawn(crate::cot::send::feed(
            sinks,
            picture.clone(),
            stop_rx.clone(),
        )))
    };
    let server = match &args.serve {
        Some(addr) => {
            let (listener, at) = crate::serve::listen(addr)
                .await
                .map_err(|e| CliError::Usage(e.to_string()))?;
            println!("operating picture: http://{at}/");
            Some(tokio::spawn(crate::serve::serve(
                listener, picture, stop_rx,
            )))
        }
        None => None,
    };
    Ok(Outputs {
        stop,
        feed,
        server,
        endpoints: names,
    })
}

impl Outputs {
    /// Stop both; say what the feed sent.
    pub(super) async fn finish(self) {
        let _ = self.stop.send(true);
        if let Some(f) = self.feed {
            if let Ok(s) = f.await {
                println!(
                    "cot: {} events ({} bytes) sent to {}, {} dropped",
                    s.events,
                    s.bytes,
                    self.endpoints.join(", "),
                    s.dropped
                );
            }
        }
        if let Some(s) = self.server {
            // Open event streams end with the picture; give them a moment.
            if tokio::time::timeout(Duration::from_secs(2), s)
                .await
                .is_err()
            {
                tracing::debug!("the page's server did not stop in 2 s");
            }
        }
    }
}

/// Arguments of `firewatch cot`.
#[derive(Debug, clap::Args)]
pub struct CotArgs {
    /// Where the ground-station stream arrives: udpin:HOST:PORT (what
    /// `firewatch run --gcs udpout:HOST:PORT` relays, or a MAVLink
    /// router's output).
    #[arg(long, value_name = "ENDPOINT")]
    gcs: String,
    /// Also listen to the swarm: udpout:IP:PORT of a MAVLink router that
    /// forwards to every peer it heard (a heartbeat a second makes it
    /// hear this one).
    #[arg(long, value_name = "ENDPOINT")]
    swarm: Option<String>,
    /// The mission file: zones, sector points, the fire and the staging
    /// areas as planned (without it, learned from the fleet's reports).
    #[arg(long)]
    mission: Option<PathBuf>,
    /// Stop after this many seconds (default: until SIGINT or SIGTERM).
    #[arg(long, value_name = "SECONDS")]
    duration: Option<f64>,
    #[command(flatten)]
    picture: PictureArgs,
}

/// The system id this ground station's heartbeats on the swarm carry.
const GCS_SYSTEM: u8 = 254;

pub(super) fn run(a: CotArgs) -> Result<(), CliError> {
    if !a.picture.wanted() {
        return Err(CliError::Usage(
            "firewatch cot: give --cot ENDPOINT or --serve ADDR (or both)".into(),
        ));
    }
    let endpoints = a.picture.endpoints()?;
    let gcs: std::net::SocketAddr = a
        .gcs
        .strip_prefix("udpin:")
        .and_then(|x| x.parse().ok())
        .ok_or_else(|| CliError::Usage(format!("--gcs {}: expected udpin:IP:PORT", a.gcs)))?;
    if let Some(s) = &a.swarm {
        super::endpoint::swarm("--swarm", s).map_err(CliError::Usage)?;
    }
    let swarm: Option<std::net::SocketAddr> = a
        .swarm
        .as_deref()
        .and_then(|s| s.strip_prefix("udpout:"))
        .and_then(|s| s.parse().ok());
    if let Some(d) = a.duration {
        if !(d > 0.0 && d.is_finite()) {
            return Err(CliError::Usage(format!(
                "--duration must be > 0 seconds, got {d}"
            )));
        }
    }
    let plan = match &a.mission {
        Some(path) => {
            let m = crate::model::Mission::load(path)?;
            let inst = crate::coalition::Instance::generate(&m, m.mission.seed);
            Plan::of(&m, &inst)
        }
        None => Plan::default(),
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    rt.block_on(async move {
        let mut stop_signal =
            crate::shutdown::listen().context("listen for SIGINT and SIGTERM")?;
        let sock = UdpSocket::bind(gcs)
            .await
            .map_err(|e| CliError::Usage(format!("--gcs {}: cannot listen: {e}", a.gcs)))?;
        let swarm_sock = match swarm {
            Some(_) => Some(
                UdpSocket::bind(("0.0.0.0", 0))
                    .await
                    .context("bind the swarm socket")?,
            ),
            None => None,
        };
        let (tx, rx) = watch::channel(Picture::default());
        let outputs = start(&a.picture, endpoints, rx).await?;
        let mut watch = Watch::new(plan);
        let start_at = Instant::now();
        let mut buf = vec![0u8; 65_536];
        let mut swarm_buf = vec![0u8; 65_536];
        let mut tick = tokio::time::interval(Duration::from_millis(500));
        let mut heartbeat_at = Instant::now();
        let interrupted = loop {
            let t = start_at.elapsed().as_secs_f64();
            tokio::select! {
                r = stop_signal.recv() => {
                    r.context("wait for SIGINT or SIGTERM")?;
                    break true;
                }
                r = sock.recv(&mut buf) => {
                    let n = r.context("read the ground-station stream")?;
                    watch.feed(&buf[..n], t);
                }
                r = async { swarm_sock.as_ref().expect("guarded").recv(&mut swarm_buf).await }, if swarm_sock.is_some() => {
                    if let Ok(n) = r {
                        watch.feed(&swarm_buf[..n], t);
                    }
                }
                _ = tick.tick() => {
                    tx.send_replace(watch.picture(t));
                    if let (Some(s), Some(to)) = (&swarm_sock, swarm) {
                        if heartbeat_at.elapsed() >= Duration::from_secs(1) {
                            heartbeat_at = Instant::now();
                            let _ = s.send_to(&gcs_heartbeat(), to).await;
                        }
                    }
                    if a.duration.is_some_and(|d| t >= d) {
                        break false;
                    }
                }
            }
        };
        outputs.finish().await;
        if interrupted {
            Err(CliError::Interrupted {
                wall_s: start_at.elapsed().as_secs_f64(),
                written: String::new(),
            })
        } else {
            Ok(())
        }
    })
}

/// A ground station's HEARTBEAT (MAV_TYPE_GCS), so that a router hears
/// this listener.
fn gcs_heartbeat() -> Vec<u8> {
    use mavlink::dialects::ardupilotmega as apm;
    let mut b = Vec::new();
    let h = mavlink::MavHeader {
        system_id: GCS_SYSTEM.into(),
        component_id: 190,
        sequence: 0,
    };
    let msg = apm::MavMessage::HEARTBEAT(apm::HEARTBEAT_DATA {
        mavtype: apm::MavType::MAV_TYPE_GCS,
        autopilot: apm::MavAutopilot::MAV_AUTOPILOT_INVALID,
        ..Default::default()
    });
    let _ = mavlink::write_v2_msg(&mut b, h, &msg);
    b
}
