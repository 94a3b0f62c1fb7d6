//! `firewatch radio`: the swarm's radio medium as a process of its own, for
//! companions that run as separate processes (on one machine or several):
//! each companion points `--swarm udpout:` at it. The mission's `[network]`
//! gives the medium (src/medium: loss and bursts, duplication, latency,
//! range, the channel's bit rate); positions come from the companions'
//! FW_STATUS.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use anyhow::Context;

use super::CliError;
use crate::clock::SimClock;
use crate::fleet::radio;
use crate::link::dialect::SwarmMessage;
use crate::link::Deframer;
use crate::medium::LinkModel;
use crate::model::Mission;

/// Arguments of `firewatch radio`.
#[derive(Debug, clap::Args)]
pub struct RadioArgs {
    /// Address to listen on, HOST:PORT.
    #[arg(long)]
    listen: SocketAddr,
    /// The mission file (its `[network]` section).
    #[arg(long)]
    mission: PathBuf,
    /// Simulated time per wall time (the vehicles' speedup).
    #[arg(long, default_value_t = 1.0)]
    speedup: f64,
}

pub(super) fn run(a: RadioArgs) -> Result<(), CliError> {
    let mission = Mission::load(&a.mission)?;
    let net = &mission.network;
    let model = LinkModel::from_section(net);
    let origin = mission.area.origin;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    rt.block_on(async {
        let socket = tokio::net::UdpSocket::bind(a.listen)
            .await
            .with_context(|| format!("cannot listen on {}", a.listen))?;
        println!("radio medium on udp:{}", a.listen);
        let positions: radio::Positions = Arc::new(Mutex::new(BTreeMap::new()));
        let (obs_tx, mut obs_rx) = tokio::sync::mpsc::channel::<Vec<u8>>(4096);
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let pos = positions.clone();
        tokio::spawn(async move {
            while let Some(frame) = obs_rx.recv().await {
                let mut d = Deframer::<SwarmMessage>::new();
                d.push(&frame);
                for (h, _, m) in d.by_ref() {
                    if let SwarmMessage::FW_STATUS(s) = m {
                        if s.lat != 0 || s.lon != 0 {
                            let p = origin.to_local(s.lat as f64 / 1e7, s.lon as f64 / 1e7);
                            if let Ok(mut map) = pos.lock() {
                                map.insert(h.system_id as u8, p);
                            }
                        }
                    }
                }
            }
        });
        let medium = tokio::spawn(radio::serve(
            socket,
            model,
            SimClock::new(a.speedup),
            mission.mission.seed,
            positions,
            obs_tx,
            stop_rx,
        ));
        crate::shutdown::requested()
            .await
            .context("cannot wait for Ctrl-C or SIGTERM")?;
        let _ = stop_tx.send(true);
        let stats = medium
            .await
            .context("the radio task failed")?
            .context("the radio socket failed")?;
        println!(
            "radio: {} frames, {} delivered, {} lost, {} out of range; {:.1} s of airtime, busiest second at {:.1} s: {:.1} % airtime, {} frames",
            stats.frames,
            stats.delivered,
            stats.lost,
            stats.out_of_range,
            stats.airtime_s,
            stats.busiest_second.start_s,
            stats.busiest_second.airtime_fraction * 100.0,
            stats.busiest_second.frames
        );
        Ok(())
    })
}
