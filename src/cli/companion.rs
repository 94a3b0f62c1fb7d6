//! `firewatch companion`: the onboard program of one drone, for a real
//! vehicle or SITL. The mission file is the fire report every drone holds:
//! the drone derives the same placed scenario as every other drone, and its
//! instance number gives its role and system id, as `firewatch emulate
//! --mission` and SITL number them: instance i has system id i + 1, the C
//! leaders are instances 0..C (leader k leads coalition k), follower j is
//! instance C + j.

use std::path::PathBuf;

use anyhow::Context;

use super::{endpoint, preflight, CliError};
use crate::clock::SimClock;
use crate::coalition::protocol::Timing;
use crate::coalition::Instance;
use crate::companion::{self, CompanionConfig, CompanionError};
use crate::drone::{Flight, Role};
use crate::link::signing::Key;
use crate::link::swarm::SwarmIds;
use crate::model::{Mission, Scenario};

/// The role asked for on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RoleArg {
    /// A coalition leader.
    Leader,
    /// An observer.
    Follower,
}

/// Arguments of `firewatch companion`.
#[derive(Debug, clap::Args)]
pub struct CompanionArgs {
    /// The autopilot: udpin:HOST:PORT, udpout:HOST:PORT, tcpin:HOST:PORT,
    /// tcpout:HOST:PORT or serial:DEVICE:BAUD, e.g. tcpout:127.0.0.1:5760
    /// (ArduPilot SITL), udpin:0.0.0.0:14540 (PX4 SITL),
    /// serial:/dev/ttyAMA0:921600.
    #[arg(long, value_name = "ENDPOINT")]
    autopilot: String,
    /// The swarm link: udpout:IP:PORT (a radio medium or MAVLink router).
    #[arg(long, value_name = "ENDPOINT")]
    swarm: String,
    /// This drone's instance number in the mission, as SITL's `-I`: the C
    /// leaders are 0..C, follower j is C + j; system id instance + 1.
    #[arg(long, required_unless_present = "sysid", conflicts_with = "sysid")]
    instance: Option<usize>,
    /// This drone's system id (its autopilot's SYSID_THISMAV / MAV_SYS_ID):
    /// its entry in the mission's roster ([[fleet.drones]]) gives its role;
    /// without a roster, instance sysid - 1.
    #[arg(long)]
    sysid: Option<u8>,
    /// A check: the role the instance must have in the mission (the
    /// instance alone decides it).
    #[arg(long, value_enum)]
    role: Option<RoleArg>,
    /// The mission file (the fire report).
    #[arg(long)]
    mission: PathBuf,
    /// Fleet key for the swarm link: 64 hex characters or 32 bytes.
    #[arg(long)]
    key: PathBuf,
    /// Simulated time per wall time of the vehicle (SITL's --speedup).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    speedup: f64,
    /// Seconds a takeoff waits for the vehicle to become armable and take
    /// off before the drone reports FAILED and its leader recruits another;
    /// default the mission's `[fleet] takeoff_deadline_s` (180 s unless set).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    takeoff_deadline: Option<f64>,
    /// Fly a mission even the optimum cannot fill whole (the coalitions
    /// fill what they can). Without it, such a mission is refused before
    /// the autopilot link opens (exit 4).
    #[arg(long)]
    partial: bool,
}

/// The role of `instance` in a mission of `c` leaders and `n` followers.
fn role_of(instance: usize, c: usize, n: usize) -> Result<Role, String> {
    if instance < c {
        Ok(Role::Leader(instance))
    } else if instance < c + n {
        Ok(Role::Follower(instance - c))
    } else {
        Err(format!(
            "--instance {instance}: the mission has {} drones, instances 0..{} (leaders 0..{c}, followers {c}..{})",
            c + n,
            c + n,
            c + n
        ))
    }
}

/// The instance of system id `id`: its roster entry's, or `id - 1`.
fn instance_of_sysid(mission: &Mission, id: u8, path: &std::path::Path) -> Result<usize, String> {
    if id == 0 {
        return Err("--sysid 0: system ids are 1..=255".into());
    }
    let roster = &mission.fleet.drones;
    if !roster.is_empty() && !roster.iter().any(|d| d.sysid == id) {
        let ids: Vec<String> = roster.iter().map(|d| d.sysid.to_string()).collect();
        return Err(format!(
            "--sysid {id}: no drone of the roster in {} has it (system ids {})",
            path.display(),
            ids.join(", ")
        ));
    }
    Ok(usize::from(id) - 1)
}

fn role_name(r: RoleArg) -> &'static str {
    match r {
        RoleArg::Leader => "leader",
        RoleArg::Follower => "follower",
    }
}

pub(super) fn run(a: CompanionArgs) -> Result<(), CliError> {
    endpoint::autopilot("--autopilot", &a.autopilot).map_err(CliError::Usage)?;
    endpoint::swarm("--swarm", &a.swarm).map_err(CliError::Usage)?;
    let mission = Mission::load(&a.mission)?;
    let c = mission.coalitions.count;
    let n = mission.followers.count;
    let instance = match (a.instance, a.sysid) {
        (Some(i), _) => i,
        (None, Some(id)) => instance_of_sysid(&mission, id, &a.mission).map_err(CliError::Usage)?,
        (None, None) => return Err(CliError::Usage("--instance or --sysid is needed".into())),
    };
    let role = role_of(instance, c, n).map_err(CliError::Usage)?;
    if let Some(asked) = a.role {
        let is = match role {
            Role::Leader(_) => RoleArg::Leader,
            Role::Follower(_) => RoleArg::Follower,
        };
        if asked != is {
            return Err(CliError::Usage(format!(
                "--instance {} --role {}: instance {} is a {} in {} (leaders are instances 0..{c}, followers {c}..{})",
                instance,
                role_name(asked),
                instance,
                role_name(is),
                a.mission.display(),
                c + n
            )));
        }
    }
    if !(a.speedup > 0.0 && a.speedup.is_finite()) {
        return Err(CliError::Usage(format!(
            "--speedup must be > 0, got {}",
            a.speedup
        )));
    }
    let takeoff_deadline_s = a
        .takeoff_deadline
        .unwrap_or(mission.fleet.takeoff_deadline_s);
    if !(takeoff_deadline_s > 0.0 && takeoff_deadline_s.is_finite()) {
        return Err(CliError::Usage(format!(
            "--takeoff-deadline must be > 0 seconds, got {takeoff_deadline_s}"
        )));
    }
    let key = Key::load(&a.key).map_err(|e| CliError::Usage(format!("--key: {e}")))?;
    let scenario = Scenario::generate(&mission, mission.mission.seed);
    let instance = Instance::build(&mission, scenario);
    // Preflight, as `plan` and `run` decide it: before the autopilot link.
    preflight::goal(&instance, a.partial)?;
    let cfg = CompanionConfig {
        autopilot: a.autopilot.clone(),
        swarm: a.swarm.clone(),
        role,
        instance: std::sync::Arc::new(instance),
        timing: Timing::from_section(&mission.protocol),
        flight: Flight {
            takeoff_deadline_s,
            ..Flight::from_mission(&mission)
        },
        key,
        ids: SwarmIds::new(c as u16),
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    rt.block_on(async {
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let mut task = tokio::spawn(companion::run(cfg, SimClock::new(a.speedup), None, stop_rx));
        // Until SIGINT or SIGTERM (its normal end: exit 0), or the
        // companion ends by itself (an error).
        let ended = tokio::select! {
            r = crate::shutdown::requested() => {
                r.context("cannot wait for Ctrl-C or SIGTERM")?;
                let _ = stop_tx.send(true);
                (&mut task).await
            }
            r = &mut task => r,
        };
        let counters = ended
            .context("the companion task failed")?
            .map_err(|e| match e {
                CompanionError::Endpoint(_) | CompanionError::Addr(_) => {
                    CliError::Usage(e.to_string())
                }
                e => CliError::Other(anyhow::Error::new(e).context("the companion failed")),
            })?;
        // On stdout: `firewatch run --processes` reads it.
        println!(
            "swarm: {} sent, {} received, {} rejected",
            counters.sent,
            counters.received,
            counters.rejected()
        );
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leaders_come_first_then_followers_by_instance() {
        assert_eq!(role_of(0, 2, 8), Ok(Role::Leader(0)));
        assert_eq!(role_of(1, 2, 8), Ok(Role::Leader(1)));
        assert_eq!(role_of(2, 2, 8), Ok(Role::Follower(0)));
        assert_eq!(role_of(9, 2, 8), Ok(Role::Follower(7)));
        let e = role_of(10, 2, 8).unwrap_err();
        assert!(e.contains("--instance 10") && e.contains("0..10"), "{e}");
    }
}
