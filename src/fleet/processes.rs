//! `firewatch run --processes`: one `firewatch companion` OS process per
//! drone, as on a fleet where each drone runs its own companion, instead of
//! tokio tasks in the runner. Each child gets its drone's autopilot
//! endpoint, the radio medium as its swarm endpoint, the mission file (the
//! fire report every drone holds), the fleet key as a file and the speedup.
//! The runner then learns the companions' state from their FW_STATUS on the
//! medium, as a ground station does.
//!
//! Children stop on SIGTERM (as under systemd) and print their swarm
//! counters on stdout as they exit; a child that does not stop within
//! [`STOP_WAIT_S`] is killed.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::drone::Role;

/// Wall seconds a companion gets to stop after SIGTERM.
pub const STOP_WAIT_S: f64 = 5.0;

/// How to start the companions as processes.
#[derive(Debug, Clone)]
pub struct Processes {
    /// The `firewatch` executable.
    pub exe: PathBuf,
    /// The mission file the children read.
    pub mission: PathBuf,
    /// Pass `--partial`: the runner flies an infeasible mission's
    /// fillable places (each child would refuse it otherwise).
    pub partial: bool,
}

/// A running companion process.
pub struct CompanionProcess {
    /// Its drone's system id.
    pub sysid: u8,
    child: Child,
}

/// Why the companions could not start.
#[derive(Debug, thiserror::Error)]
#[error("cannot start `{exe} companion` for instance {instance}: {source}")]
pub struct SpawnError {
    /// The executable.
    pub exe: String,
    /// The drone instance.
    pub instance: usize,
    /// Cause.
    pub source: std::io::Error,
}

/// One companion for drone `instance` with `role`.
#[allow(clippy::too_many_arguments)]
pub fn spawn(
    p: &Processes,
    instance: usize,
    role: Role,
    autopilot: &str,
    swarm: &str,
    key_file: &Path,
    speedup: f64,
) -> Result<CompanionProcess, SpawnError> {
    let role_arg = match role {
        Role::Leader(_) => "leader",
        Role::Follower(_) => "follower",
    };
    let child = Command::new(&p.exe)
        .arg("companion")
        .args([
            "--autopilot",
            autopilot,
            "--swarm",
            swarm,
            "--role",
            role_arg,
        ])
        .arg("--instance")
        .arg(instance.to_string())
        .arg("--mission")
        .arg(&p.mission)
        .arg("--key")
        .arg(key_file)
        .arg("--speedup")
        .arg(speedup.to_string())
        .args(p.partial.then_some("--partial"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|source| SpawnError {
            exe: p.exe.display().to_string(),
            instance,
            source,
        })?;
    Ok(CompanionProcess {
        sysid: (instance + 1).min(255) as u8,
        child,
    })
}

/// Stop every companion; the swarm frames they rejected, summed from the
/// counters each printed (a child killed after [`STOP_WAIT_S`] prints none).
pub fn stop_all(children: Vec<CompanionProcess>) -> u64 {
    let mut children = children;
    for c in &mut children {
        terminate(&mut c.child);
    }
    let deadline = Instant::now() + Duration::from_secs_f64(STOP_WAIT_S);
    let mut rejected = 0;
    for mut c in children {
        loop {
            match c.child.try_wait() {
                Ok(Some(_)) => break,
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                _ => {
                    tracing::warn!(sysid = c.sysid, "companion did not stop; killing it");
                    let _ = c.child.kill();
                    let _ = c.child.wait();
                    break;
                }
            }
        }
        let mut out = String::new();
        if let Some(mut s) = c.child.stdout.take() {
            let _ = s.read_to_string(&mut out);
        }
        rejected += parse_rejected(&out).unwrap_or(0);
    }
    rejected
}

/// SIGTERM where there are signals (through POSIX `kill`: the crate has no
/// unsafe code), a kill elsewhere.
fn terminate(child: &mut Child) {
    if cfg!(unix) {
        let sent = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .stdout(Stdio::null())
            .status();
        match sent {
            Ok(s) if s.success() => return,
            Ok(s) => tracing::warn!(pid = child.id(), %s, "kill -TERM failed"),
            Err(e) => tracing::warn!(pid = child.id(), error = %e, "cannot run kill -TERM"),
        }
    }
    let _ = child.kill();
}

/// The rejected count of a companion's last words,
/// `swarm: N sent, M received, R rejected`.
pub fn parse_rejected(out: &str) -> Option<u64> {
    let line = out.lines().rev().find(|l| l.starts_with("swarm: "))?;
    let before = line.strip_suffix(" rejected")?;
    before.rsplit(", ").next()?.trim().parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_counters_line() {
        assert_eq!(
            parse_rejected("swarm: 120 sent, 3000 received, 7 rejected\n"),
            Some(7)
        );
        assert_eq!(parse_rejected("nothing here"), None);
    }
}
