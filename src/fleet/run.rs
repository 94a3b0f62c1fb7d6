//! The mission runner: emulated fleet, radio medium and companions started
//! together on loopback in one simulated clock; the runner watches the
//! companions' reports until its end rule says the mission is over (the
//! goal held, every leader lapped, faults and watch past: [`End::Done`]),
//! or the wall-time limit cuts it short, or a signal interrupts it;
//! records each vehicle's frames as tlog files, relays vehicles' and
//! companions' frames to a ground station, and reports.

use std::collections::BTreeMap;
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use tokio::net::UdpSocket;
use tokio::sync::{mpsc, watch};

use super::progress::RunProgress;
use super::radio::{self, RadioStats};
use super::report::{End, Goal, RunReport, Tracker};
use crate::clock::SimClock;
use crate::coalition::centralized::solve_lsap;
use crate::coalition::protocol::Timing;
use crate::coalition::Instance;
use crate::companion::{self, CompanionConfig};
use crate::drone::{Flight, Role, Status};
use crate::emulate::{mission as fleet_of, Fleet, FleetConfig};
use crate::link::signing::Key;
use crate::link::swarm::SwarmIds;
use crate::medium::LinkModel;
use crate::model::{Mission, Scenario};

/// Simulated seconds the fleet keeps flying with full coverage and every
/// leader on station for at least one full lap (and after the last injected
/// fault), so that a ground station sees the orbits and the loiters.
pub const HOLD_AFTER_COVERAGE_S: f64 = 20.0;

/// Wall time between two operating pictures.
const PICTURE_EVERY: std::time::Duration = std::time::Duration::from_millis(500);

/// How to fly it.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Simulated time per wall time.
    pub speedup: f64,
    /// Relay every vehicle's and companion's frames to this `udpout:HOST:PORT`.
    pub gcs: Option<String>,
    /// Where tlogs go (the runner writes `tlog/<system id>.tlog`).
    pub out: PathBuf,
    /// Stop after this many seconds of wall time, cutting the mission
    /// short ([`End::WallLimit`]) if it has not ended by then.
    pub wall_limit_s: f64,
    /// The places to cover; none: every place. (`firewatch run --partial`
    /// makes it the places an infeasible mission can fill.)
    pub goal: Option<Goal>,
    /// Station altitudes, speeds, radii.
    pub flight: Flight,
    /// One `firewatch companion` process per drone instead of tasks.
    pub processes: Option<super::processes::Processes>,
    /// Where the runner publishes its progress on every tick (and once at
    /// the end), for a display.
    pub progress: Option<watch::Sender<RunProgress>>,
    /// Where the runner publishes the operating picture (twice a second
    /// of wall time, and once at the end) for the Cursor on Target feed
    /// and the live page: built from the same frames a ground station
    /// hears (the vehicles' mirror, the swarm).
    pub picture: Option<watch::Sender<crate::cot::Picture>>,
}

/// Why the run could not happen.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The emulated fleet did not start.
    #[error(transparent)]
    Emulate(#[from] crate::emulate::EmulateError),
    /// A socket or file failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The `--gcs` endpoint is not `udpout:HOST:PORT`.
    #[error("--gcs {0}: the runner relays to udpout:HOST:PORT")]
    Gcs(String),
    /// The centralized optimum failed.
    #[error(transparent)]
    Centralized(#[from] crate::coalition::centralized::CentralizedError),
    /// A companion process did not start.
    #[error(transparent)]
    Spawn(#[from] super::processes::SpawnError),
}

fn io(what: &str) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        what: what.to_owned(),
        source,
    }
}

/// The fleet key of a run: derived from the mission seed so that a run can
/// be replayed (pymavlink monitors read signed frames without it; a monitor
/// that verifies needs it, see docs/monitor.md).
pub fn run_key(seed: u64) -> Key {
    let mut k = [0u8; 32];
    for (i, b) in k.iter_mut().enumerate() {
        *b = (seed.rotate_left(i as u32 * 7) as u8) ^ (i as u8).wrapping_mul(151);
    }
    Key::new(k)
}

/// Fly `mission`; the report and the placed instance.
pub async fn run(mission: &Mission, opts: &RunOptions) -> Result<(RunReport, Instance), RunError> {
    let wall = Instant::now();
    // Ctrl-C or SIGTERM ends the run as the wall-time limit does:
    // companions stopped, report written with what was flown so far. Heard
    // from now on, while the fleet starts too.
    let mut stop_signal = crate::shutdown::listen().map_err(io("listen for SIGINT and SIGTERM"))?;
    let scenario = Scenario::generate(mission, mission.mission.seed);
    let inst = Arc::new(Instance::build(mission, scenario));
    let c = inst.coalitions.len();
    let n = inst.followers().len();
    let ids = SwarmIds::new(c as u16);
    let gcs = match &opts.gcs {
        Some(g) => Some(
            g.strip_prefix("udpout:")
                .and_then(|a| a.parse::<SocketAddr>().ok())
                .ok_or_else(|| RunError::Gcs(g.clone()))?,
        ),
        None => None,
    };
    let (stop_tx, stop_rx) = watch::channel(false);
    // A clock the runner may slow down (src/fleet/pace.rs): only when
    // every vehicle and companion runs in this process on it. Companion
    // processes and real autopilots keep their own clocks at the speedup
    // asked, so the runner only measures its lag then.
    let paced = opts.processes.is_none() && mission.fleet.real_endpoints().is_empty();
    let clock = if paced {
        SimClock::paced(opts.speedup)
    } else {
        SimClock::new(opts.speedup)
    };
    let pacer = tokio::spawn(pace_the_clock(clock, paced, stop_rx.clone()));
    let loopback = IpAddr::from([127, 0, 0, 1]);

    // The vehicles' frames come back to the runner (tlogs, relay).
    let mirror = UdpSocket::bind((loopback, 0))
        .await
        .map_err(io("bind the mirror socket"))?;
    let vehicles = fleet_of::vehicles(mission, &inst.scenario);
    let ardupilot_udp = mission.fleet.ardupilot_link == crate::model::mission::ArdupilotLink::Udp;
    // Ports go by instance number (a drone on a real endpoint leaves a gap).
    let nv = vehicles.iter().map(|v| v.instance + 1).max().unwrap_or(0);
    let cfg = FleetConfig {
        udp_base_port: free_block(4030 + nv, px4_ports(nv), udp_free)
            .map_err(io("find free UDP ports for PX4"))?,
        vehicles,
        speedup: opts.speedup,
        bind: loopback,
        // ArduPilot vehicles listen on (TCP) or send to (UDP) base + 10 i: a
        // block free right now, not 0 (which puts instance i on port 10 i, a
        // privileged port that another run or a system service may hold).
        base_port: free_block(
            10 * nv,
            ardupilot_ports(nv),
            if ardupilot_udp { udp_free } else { tcp_free },
        )
        .map_err(io("find free ports for ArduPilot"))?,
        ardupilot_udp,
        // No PX4 GCS links: the runner hears every vehicle through the
        // mirror, and 24 PX4 GCS links at 50 Hz would only load the machine.
        udp_gcs_port: Some(0),
        params: Vec::new(),
        faults: mission.fleet.parsed_faults(),
        boot: mission.fleet.emulator_boot,
        gcs: Some(format!(
            "udpout:{}",
            mirror.local_addr().map_err(io("mirror address"))?
        )),
    };
    let fleet = Fleet::start_with_clock(&cfg, clock, stop_rx.clone()).await?;

    // The radio medium.
    let radio_sock = UdpSocket::bind((loopback, 0))
        .await
        .map_err(io("bind the radio medium"))?;
    let radio_addr = radio_sock.local_addr().map_err(io("radio address"))?;
    let net = &mission.network;
    let model = LinkModel::from_section(net);
    let positions: radio::Positions = Arc::new(Mutex::new(BTreeMap::new()));
    let (obs_tx, mut obs_rx) = mpsc::channel::<Vec<u8>>(65_536);
    let radio_task = tokio::spawn(radio::serve(
        radio_sock,
        model,
        clock,
        mission.mission.seed,
        positions.clone(),
        obs_tx,
        stop_rx.clone(),
    ));

    // One companion per drone.
    let key = run_key(mission.mission.seed);
    let timing = Timing::from_section(&mission.protocol);
    let (status_tx, mut status_rx) = mpsc::channel::<(u8, Status)>(4096);
    let mut companions = Vec::new();
    let mut children = Vec::new();
    // The children read the fleet key from a file, as on a drone, and an
    // operator signs what it pushes to the fleet with it (`firewatch
    // perimeter --swarm ENDPOINT --key OUT/fleet.key`).
    let key_file = opts.out.join("fleet.key");
    // A secret: mode 0600.
    write_secret(&key_file, &key.to_hex()).map_err(io("write fleet.key"))?;
    let swarm_file = opts.out.join("swarm.endpoint");
    std::fs::write(&swarm_file, format!("udpout:{radio_addr}\n"))
        .map_err(io("write swarm.endpoint"))?;
    tracing::info!(swarm = %radio_addr, key = %key_file.display(), "swarm medium");
    // The fire as it grows, published to the fleet on the medium.
    let mut fire = super::fire::Growing::new(mission, inst.scenario.fire.clone(), key.clone());
    // Every perimeter in force, grown or pushed, and who holds it.
    let mut perimeter_log = super::perimeters::PerimeterLog::new(key.clone(), inst.scenario.origin);
    let fire_sock = UdpSocket::bind((loopback, 0))
        .await
        .map_err(io("bind the perimeter socket"))?;
    // Emulated vehicles by instance, and the mission's real endpoints.
    let mut endpoints: BTreeMap<usize, String> = cfg
        .vehicles
        .iter()
        .zip(&fleet.endpoints)
        .map(|(v, e)| (v.instance, e.clone()))
        .collect();
    endpoints.extend(mission.fleet.real_endpoints());
    for (&i, endpoint) in &endpoints {
        let role = if i < c {
            Role::Leader(i)
        } else {
            Role::Follower(i - c)
        };
        let swarm = format!("udpout:{radio_addr}");
        if let Some(p) = &opts.processes {
            children.push(super::processes::spawn(
                p,
                i,
                role,
                endpoint,
                &swarm,
                &key_file,
                opts.speedup,
            )?);
            continue;
        }
        let cc = CompanionConfig {
            autopilot: endpoint.clone(),
            swarm,
            role,
            instance: inst.clone(),
            timing,
            flight: opts.flight,
            key: key.clone(),
            ids: ids.clone(),
        };
        companions.push(tokio::spawn(companion::run(
            cc,
            clock,
            Some(status_tx.clone()),
            stop_rx.clone(),
        )));
    }
    drop(status_tx);

    let relay = UdpSocket::bind((loopback, 0))
        .await
        .map_err(io("bind the relay socket"))?;
    let mut tlogs = super::tlog::Tlogs::new(opts.out.join("tlog")).map_err(io("create tlog/"))?;
    let mut tracker = Tracker::new(&inst);
    let mut observer = super::observe::SwarmObserver::new(ids);
    let mut separation =
        super::separation::SeparationWatch::new(inst.scenario.origin, mission.fleet.separation_m);
    let mut buf = vec![0u8; 4096];
    let last_fault = mission
        .fleet
        .parsed_faults()
        .iter()
        .map(|f| f.at_s)
        .fold(0.0, f64::max);
    let watch_end = mission.watch_end_s();
    let mut tick = tokio::time::interval(std::time::Duration::from_millis(200));
    let places = inst.places().len();
    let goal = opts
        .goal
        .clone()
        .unwrap_or_else(|| Goal::every_place(&inst));
    // Since when every place of the goal is covered (for every place, the
    // tracker's own full coverage).
    let mut goal_since: Option<f64> = None;
    let end: End;
    let mut speed = super::pace::Flown::new(opts.speedup);
    let mut picture = opts
        .picture
        .as_ref()
        .map(|_| crate::cot::Watch::new(crate::cot::Plan::of(mission, &inst)));
    let mut pictured = Instant::now();
    let show = |picture: &mut Option<crate::cot::Watch>, now: f64| {
        if let (Some(w), Some(tx)) = (picture.as_mut(), &opts.picture) {
            tx.send_replace(w.picture(now));
        }
    };
    let publish = |tracker: &Tracker, now: f64| {
        if let Some(p) = &opts.progress {
            p.send_replace(
                RunProgress::of(tracker, places, now, wall.elapsed().as_secs_f64())
                    .at_rate(opts.speedup, clock.rate()),
            );
        }
    };
    loop {
        tokio::select! {
            r = stop_signal.recv() => {
                r.map_err(io("wait for Ctrl-C or SIGTERM"))?;
                tracing::warn!("interrupted; stopping the fleet");
                end = End::Interrupted;
                break;
            }
            Some((sysid, s)) = status_rx.recv() => {
                tracker.observe(&inst, clock.now(), sysid, s);
                if let Ok(mut p) = positions.lock() {
                    p.clone_from(tracker.positions());
                }
            }
            Some(frame) = obs_rx.recv() => {
                if let Some(w) = picture.as_mut() {
                    w.feed(&frame, clock.now());
                }
                let statuses = observer.observe(&frame, clock.now());
                if matches!(
                    super::radio::frame_message_id(&frame),
                    Some(super::perimeters::FW_PERIMETER_ID | super::perimeters::FW_PERIMETER_ACK_ID)
                ) {
                    let stamp = crate::link::signing::Timestamp::from_system_time(std::time::SystemTime::now());
                    perimeter_log.observe(&frame, clock.now(), stamp, || tracker.zones(&inst));
                }
                // Companion processes are heard on the medium only.
                if opts.processes.is_some() && !statuses.is_empty() {
                    for (sysid, w) in statuses {
                        if let Some(s) = crate::link::status::from_wire(sysid, &w, c as u16, &inst) {
                            tracker.observe(&inst, clock.now(), sysid, s);
                        }
                    }
                    if let Ok(mut p) = positions.lock() {
                        p.clone_from(tracker.positions());
                    }
                }
                if let Some(to) = gcs {
                    let _ = relay.try_send_to(&frame, to);
                }
            }
            r = mirror.recv(&mut buf) => {
                let n = r.map_err(io("read the vehicles' mirror"))?;
                tlogs.write(&buf[..n], clock.now()).map_err(io("write a tlog"))?;
                separation.feed(&buf[..n], clock.now());
                if let Some(w) = picture.as_mut() {
                    w.feed(&buf[..n], clock.now());
                }
                if let Some(to) = gcs {
                    let _ = relay.try_send_to(&buf[..n], to);
                }
            }
            _ = tick.tick() => {
                let now = clock.now();
                speed.sample(wall.elapsed().as_secs_f64(), now);
                tracker.tick(now);
                if let Some(f) = fire.as_mut().filter(|f| now >= f.next_s) {
                    let stamp = crate::link::signing::Timestamp::from_system_time(std::time::SystemTime::now());
                    match f.publish(now, &inst.scenario.origin, stamp, &tracker.zones(&inst)) {
                        Ok(frames) => {
                            for frame in frames {
                                fire_sock
                                    .send_to(&frame, radio_addr)
                                    .await
                                    .map_err(io("send a perimeter update"))?;
                            }
                        }
                        Err(e) => {
                            tracing::warn!(error = %e, t = now, "perimeter update not published");
                            if let Some(w) = picture.as_mut() {
                                w.perimeter_not_delivered(format!("the update at {now:.0} s was not published: {e}"));
                            }
                        }
                    }
                }
                publish(&tracker, now);
                if pictured.elapsed() >= PICTURE_EVERY {
                    pictured = Instant::now();
                    show(&mut picture, now);
                }
                // The goal covered now, for a while, past the last injected
                // fault, every coalition's leader on station for at least
                // a lap, and the watch (if any) over.
                goal_since = if goal.partial {
                    let flown = tracker.flown();
                    let covered = goal.places.iter().all(|g| {
                        flown.iter().any(|a| a.coalition == g.coalition && a.sector == g.sector)
                    });
                    covered.then(|| goal_since.unwrap_or(now))
                } else {
                    tracker.full_since
                };
                let held = |since: Option<f64>| since.is_some_and(|t| now >= t + HOLD_AFTER_COVERAGE_S);
                let done = held(goal_since)
                    && tracker.leaders_lapped()
                    && now >= last_fault + HOLD_AFTER_COVERAGE_S
                    && watch_end.is_none_or(|end| now >= end);
                if done {
                    end = End::Done;
                    break;
                }
                if wall.elapsed().as_secs_f64() > opts.wall_limit_s {
                    tracing::warn!(wall_limit_s = opts.wall_limit_s, t = now, "wall-time limit: the mission is cut short");
                    end = End::WallLimit;
                    break;
                }
            }
        }
    }
    publish(&tracker, clock.now());
    show(&mut picture, clock.now());
    speed.sample(wall.elapsed().as_secs_f64(), clock.now());
    let _ = stop_tx.send(true);
    let _ = pacer.await;
    let companion_processes = children.len();
    let mut rejected = if children.is_empty() {
        0
    } else {
        tokio::task::spawn_blocking(move || super::processes::stop_all(children))
            .await
            .map_err(|e| RunError::Io {
                what: "stop the companion processes".into(),
                source: std::io::Error::other(e),
            })?
    };
    for t in companions {
        if let Ok(Ok(counters)) = t.await {
            rejected += counters.rejected();
        }
    }
    let radio: RadioStats = radio_task
        .await
        .map_err(|e| RunError::Io {
            what: "radio medium".into(),
            source: std::io::Error::other(e),
        })?
        .map_err(io("radio medium"))?;
    fleet.join().await.map_err(io("emulated fleet"))?;
    tlogs.flush().map_err(io("write a tlog"))?;

    let flown = tracker.flown();
    let assignment = crate::coalition::assignment::Assignment::new(flown.clone());
    // Distances and the optimum from where the vehicles said they were.
    let reported = observer.as_reported(&inst);
    let centralized = solve_lsap(&reported)?;
    let members = tracker.members();
    let drones = tracker.drone_reports();
    let followers_flown_m = drones
        .iter()
        .filter(|d| matches!(d.role, Role::Follower(_)))
        .map(|d| d.flown_m)
        .sum();
    let report = RunReport {
        mission: mission.mission.name.clone(),
        speedup: speed.speedup(),
        // Ended by the end rule: the goal held (whatever failed on the
        // way); not when a limit or a signal cut the mission short.
        goal_met: end == End::Done,
        goal,
        end: Some(end),
        interrupted: end == End::Interrupted,
        full_coverage_s: tracker.full_at,
        formation_s: tracker.formed_at,
        wall_s: wall.elapsed().as_secs_f64(),
        coverage: tracker.coverage_report(),
        handovers: tracker.handovers.clone(),
        members,
        places: tracker.places(),
        flown_assignment_m: assignment.total_distance(&reported),
        centralized_m: centralized.total_distance(&reported),
        flown,
        followers_flown_m,
        radio,
        frames_per_follower: observer.follower_frames as f64 / n.max(1) as f64,
        leader_to_leader: observer.leader_to_leader,
        swarm_rejected: rejected,
        restorations: tracker.restorations.clone(),
        successions: tracker.successions.clone(),
        companion_processes,
        leader_loiter_radius_m: mission.leaders.loiter_radius_m,
        leader_flown_radius_m: super::report::leader_flown_radius(
            mission.fleet.leader_autopilot,
            mission.leaders.loiter_radius_m,
            inst.scenario.origin.alt_m + mission.fleet.leader_alt_m,
        ),
        separation: separation.report(),
        drones,
        perimeters: perimeter_log.records(&fire.map(|f| f.records).unwrap_or_default()),
        tracks: tracker.tracks.clone(),
    };
    let inst = Arc::try_unwrap(inst).unwrap_or_else(|a| (*a).clone());
    Ok((report, inst))
}

/// The pacer: wakes every [`crate::clock::BEAT`] of wall time, tells
/// the clock it is alive (a paced clock skips the stalls in between) and
/// how late it woke to [`super::pace::Pace`], which lowers the clock's
/// rate while the host cannot keep up (only when `paced`: else it says so
/// and the clock keeps its speedup), until `stop`.
async fn pace_the_clock(clock: SimClock, paced: bool, mut stop: watch::Receiver<bool>) {
    use crate::clock::BEAT;
    let asked = clock.asked();
    let mut pace = super::pace::Pace::new(asked);
    let start = tokio::time::Instant::now();
    let mut due = start + BEAT;
    let mut warned = false;
    loop {
        tokio::select! {
            _ = tokio::time::sleep_until(due) => {}
            _ = stop.changed() => break,
        }
        let w = tokio::time::Instant::now();
        clock.beat(w, true);
        let late = w.saturating_duration_since(due).as_secs_f64();
        due = (due + BEAT).max(w + BEAT / 2);
        let Some(rate) = pace.woke(w.duration_since(start).as_secs_f64(), late) else {
            continue;
        };
        if !paced {
            if !warned {
                tracing::warn!(asked, could = rate, "the host cannot keep up with the speedup asked, and companion processes or real autopilots keep it: lower --speedup");
                warned = true;
            }
            continue;
        }
        let stalled_s = clock.stalled_s();
        clock.set_rate(rate);
        if rate < asked && !warned {
            tracing::warn!(asked, rate, stalled_s, "the host cannot keep up: the clock slows down (the progress line and report.json say how much)");
            warned = true;
        } else {
            tracing::info!(asked, rate, stalled_s, "clock rate");
        }
    }
    clock.beat(tokio::time::Instant::now(), false);
}

/// Create `path` for a secret: readable and writable by its owner only
/// (mode 0600 where there are modes), truncated if it exists.
pub fn write_secret(path: &Path, text: &str) -> std::io::Result<()> {
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    let mut f = o.open(path)?;
    #[cfg(unix)]
    {
        // An existing file keeps its mode on open: set it.
        use std::os::unix::fs::PermissionsExt;
        f.set_permissions(std::fs::Permissions::from_mode(0o600))?;
    }
    std::io::Write::write_all(&mut f, text.as_bytes())
}

/// Whether a port on loopback is free for UDP, or for TCP.
fn udp_free(p: usize) -> bool {
    std::net::UdpSocket::bind(("127.0.0.1", p as u16)).is_ok()
}
fn tcp_free(p: usize) -> bool {
    std::net::TcpListener::bind(("127.0.0.1", p as u16)).is_ok()
}

/// A port `p` in 20000..65000 - `extent` with every port of `ports(p)`
/// free (as `free` says) on loopback right now.
fn free_block(
    extent: usize,
    ports: impl Fn(usize) -> Vec<usize>,
    free: impl Fn(usize) -> bool,
) -> std::io::Result<u16> {
    for _ in 0..200 {
        let p = std::net::UdpSocket::bind("127.0.0.1:0")?
            .local_addr()?
            .port() as usize;
        if p + extent >= 65_000 || p < 20_000 {
            continue;
        }
        if ports(p).into_iter().all(&free) {
            return Ok(p as u16);
        }
    }
    Err(std::io::Error::other("no free block of ports on loopback"))
}

/// Ports for `n` PX4 instances from `p`: p + i, p + 40 + i, p + 4030 + i.
fn px4_ports(n: usize) -> impl Fn(usize) -> Vec<usize> {
    move |p| {
        (0..n)
            .flat_map(|i| [p + i, p + 40 + i, p + 4030 + i])
            .collect()
    }
}

/// Ports for `n` ArduPilot instances from `p`: p + 10 i (SITL's numbering).
fn ardupilot_ports(n: usize) -> impl Fn(usize) -> Vec<usize> {
    move |p| (0..n).map(|i| p + 10 * i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_secret_is_mode_0600() {
        let d = std::env::temp_dir().join(format!("firewatch-secret-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("fleet.key");
        std::fs::write(&p, "old").unwrap();
        write_secret(&p, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&p).unwrap().permissions().mode();
            assert_eq!(mode & 0o777, 0o600);
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
