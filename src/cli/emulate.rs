//! `firewatch emulate`: vehicles that speak MAVLink like ArduPilot SITL.

use std::net::IpAddr;

use anyhow::Context;

use super::CliError;
use crate::emulate::faults::Fault;
use crate::emulate::{mission, row, EmulateError, Fleet, FleetConfig, Profile, VehicleSpec};
use crate::model::mission::EmulatorBoot;
use crate::model::{GeoOrigin, Mission, Scenario};

/// Arguments of `firewatch emulate`.
#[derive(Debug, clap::Args)]
pub struct EmulateArgs {
    /// Autopilot personality: arducopter or arduplane (TCP 5760 + 10 i), or
    /// px4 (UDP: API link to 14540 + i, GCS link to 14550).
    #[arg(long, value_enum, default_value = "arducopter")]
    profile: Profile,
    /// Number of vehicles (system ids 1..=N).
    #[arg(long, default_value_t = 1)]
    vehicles: usize,
    /// One vehicle as SITL instance N (`-I N`), at --home: system id N + 1,
    /// the ports of instance N (ArduPilot TCP base + 10 N; PX4 API link to
    /// base + N from base + 40 + N, GCS link from base + 4030 + N).
    #[arg(long, value_name = "N", conflicts_with_all = ["vehicles", "spacing"])]
    instance: Option<usize>,
    /// Home of the first vehicle: LAT,LON,ALT (degrees, degrees, metres AMSL).
    #[arg(
        long,
        default_value = "35.1000,-111.7500,2100",
        allow_hyphen_values = true
    )]
    home: String,
    /// Distance between homes, metres.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    spacing: f64,
    /// Simulated time per wall time (like SITL's --speedup).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    speedup: f64,
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    bind: IpAddr,
    /// First port: ArduPilot instance i listens on TCP base + 10 i (default
    /// 5760), or with --udp sends to UDP base + 10 i (default 14550); PX4
    /// instance i sends its API link to UDP base + i (default 14540) from
    /// base + 40 + i and its GCS link to base + 10 from base + 4030 + i, as
    /// PX4 SITL does.
    #[arg(long)]
    base_port: Option<u16>,
    /// ArduPilot vehicles on UDP, as SITL run with `--serial0
    /// udpclient:127.0.0.1:PORT`: instance i sends to base + 10 i (listen
    /// there: `mavproxy.py --master udpin:127.0.0.1:14550`) and answers
    /// whoever last wrote to it. Also `fleet.ardupilot_link = "udp"` in a
    /// mission.
    #[arg(long)]
    udp: bool,
    /// Battery flight time, seconds.
    #[arg(long, default_value_t = 1200.0, allow_negative_numbers = true)]
    flight_time: f64,
    /// Boot timeline: strict (default: as the autopilots boot on SITL, e.g.
    /// ArduCopter arms in GUIDED about 38 s after boot) or quick (a position
    /// estimate after 3 s, for experiments). Also `fleet.emulator_boot` in a
    /// mission.
    #[arg(long, value_enum)]
    boot: Option<EmulatorBoot>,
    /// Set a parameter at boot, NAME=VALUE (repeatable), like a SITL
    /// defaults file; e.g. SR0_POSITION=10 streams positions at 10 Hz.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// Inject a fault, T:INSTANCE:KIND[:ARG] in simulated seconds (repeatable):
    /// die, reboot (the autopilot resets), battery:K (drains K times faster), gps, link:SECONDS, loss:PERCENT.
    #[arg(long = "fault", value_name = "T:INSTANCE:KIND[:ARG]")]
    faults: Vec<String>,
    /// Also mirror every vehicle's frames to this ground-station endpoint, in
    /// the mavlink crate's address syntax (e.g. udpout:127.0.0.1:14550).
    #[arg(long, value_name = "ENDPOINT")]
    gcs: Option<String>,
    /// Print every 5 s: frames per second, largest wake-up lag, CPU per
    /// vehicle, bad input dropped; and the link counters at exit.
    #[arg(long)]
    stats: bool,
    /// Stop after this many seconds of wall time (default: run until
    /// stopped; SIGINT or SIGTERM before the duration is up exits 130).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Emulate the fleet of a mission file instead: leaders first, then the
    /// followers on the scenario's pads, autopilots, batteries and faults
    /// from the mission (`[fleet]`).
    #[arg(long, value_name = "MISSION.toml", conflicts_with_all = ["vehicles", "instance", "home", "spacing", "profile", "flight_time"])]
    mission: Option<std::path::PathBuf>,
}

/// Where ArduPilot instance 0 sends with `--udp` (SITL users listen on
/// 14550).
const ARDUPILOT_UDP_BASE_PORT: u16 = 14550;

fn parse_home(s: &str) -> Result<GeoOrigin, CliError> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| CliError::Usage(format!("--home {s}: {e} (expected LAT,LON,ALT)")))?;
    match v[..] {
        [lat, lon, alt_m] if lat.abs() <= 85.0 && lon.abs() <= 180.0 && alt_m.is_finite() => {
            Ok(GeoOrigin { lat, lon, alt_m })
        }
        _ => Err(CliError::Usage(format!(
            "--home {s}: expected LAT,LON,ALT with |lat| <= 85 and |lon| <= 180"
        ))),
    }
}

pub(super) fn run(a: EmulateArgs) -> Result<(), CliError> {
    let home = parse_home(&a.home)?;
    if let Some(g) = &a.gcs {
        super::endpoint::autopilot("--gcs", g).map_err(CliError::Usage)?;
    }
    if a.vehicles == 0 {
        return Err(CliError::Usage("--vehicles must be at least 1".into()));
    }
    if a.vehicles > 255 {
        eprintln!("warning: more than 255 vehicles: MAVLink system ids repeat (instance i has id i % 255 + 1)");
    }
    if !(a.speedup > 0.0 && a.speedup.is_finite()) {
        return Err(CliError::Usage(format!(
            "--speedup must be > 0, got {}",
            a.speedup
        )));
    }
    if !(a.flight_time > 0.0 && a.flight_time.is_finite()) {
        return Err(CliError::Usage(format!(
            "--flight-time must be > 0 seconds, got {}",
            a.flight_time
        )));
    }
    let mut params = Vec::new();
    for p in &a.params {
        let parsed = p.split_once('=').and_then(|(n, v)| {
            v.trim()
                .parse::<f32>()
                .ok()
                .map(|v| (n.trim().to_owned(), v))
        });
        match parsed {
            Some(kv) => params.push(kv),
            None => {
                return Err(CliError::Usage(format!(
                    "--param {p}: expected NAME=VALUE with a number"
                )))
            }
        }
    }
    let (vehicles, mission_faults, mission_udp, mission_boot) = match &a.mission {
        Some(path) => {
            let m = Mission::load(path)?;
            let scenario = Scenario::generate(&m, m.mission.seed);
            let udp = m.fleet.ardupilot_link == crate::model::mission::ArdupilotLink::Udp;
            (
                mission::vehicles(&m, &scenario),
                m.fleet.parsed_faults(),
                udp,
                m.fleet.emulator_boot,
            )
        }
        None => match a.instance {
            Some(instance) => (
                vec![VehicleSpec {
                    instance,
                    profile: a.profile,
                    home,
                    flight_time_s: a.flight_time,
                    charge: 1.0,
                    turnaround_s: None,
                }],
                Vec::new(),
                false,
                EmulatorBoot::Strict,
            ),
            None => (
                row(a.vehicles, a.profile, home, a.spacing, a.flight_time),
                Vec::new(),
                false,
                EmulatorBoot::Strict,
            ),
        },
    };
    let ardupilot_udp = a.udp || mission_udp;
    let mut faults = mission_faults;
    for f in &a.faults {
        faults.push(Fault::parse(f).map_err(|e| CliError::Usage(format!("--fault {e}")))?);
    }
    let cfg = FleetConfig {
        vehicles,
        speedup: a.speedup,
        bind: a.bind,
        base_port: a.base_port.unwrap_or(if ardupilot_udp {
            ARDUPILOT_UDP_BASE_PORT
        } else {
            Profile::Arducopter.default_base_port()
        }),
        ardupilot_udp,
        udp_base_port: a.base_port.unwrap_or(Profile::Px4.default_base_port()),
        udp_gcs_port: None,
        params,
        gcs: a.gcs.clone(),
        faults,
        boot: a.boot.unwrap_or(mission_boot),
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    rt.block_on(async {
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let fleet = Fleet::start(&cfg, stop_rx).await.map_err(|e| match e {
            // Sockets: a runtime failure; the rest is what was asked.
            EmulateError::Bind { .. } | EmulateError::Mirror(_) => CliError::Other(e.into()),
            e => CliError::Usage(e.to_string()),
        })?;
        for (addr, spec) in fleet.addrs.iter().zip(&cfg.vehicles) {
            let profile = format!("{:?}", spec.profile).to_lowercase();
            let i = spec.instance;
            say(&format!(
                "vehicle {i} (system id {}, {profile}): {addr}",
                i % 255 + 1
            ));
        }
        if a.stats {
            tokio::spawn(print_stats(fleet.stats.clone(), a.speedup));
        }
        // Ctrl-C also ends a run with --duration (and still prints the
        // final stats).
        let duration = async {
            match a.duration {
                Some(d) if d > 0.0 => {
                    tokio::time::sleep(std::time::Duration::from_secs_f64(d)).await
                }
                _ => std::future::pending().await,
            }
        };
        let started = std::time::Instant::now();
        let interrupted = tokio::select! {
            _ = duration => false,
            r = crate::shutdown::requested() => {
                r.context("cannot wait for Ctrl-C or SIGTERM")?;
                true
            }
        };
        let _ = stop_tx.send(true);
        let stats = fleet.stats.clone();
        fleet.join().await.context("a vehicle task failed")?;
        if a.stats {
            say(&final_stats(&stats));
        }
        // Without --duration a signal is how the emulator stops (exit 0);
        // before the duration asked is up, it is an interruption.
        match a.duration {
            Some(d) if interrupted && d > 0.0 => Err(CliError::Interrupted {
                wall_s: started.elapsed().as_secs_f64(),
                written: String::new(),
            }),
            _ => Ok(()),
        }
    })
}

/// CPU seconds this process used so far (user + system), from /proc.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are the
    // 14th and 15th fields, in clock ticks of 1/100 s on Linux.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

async fn print_stats(stats: Vec<std::sync::Arc<crate::emulate::tcp::LinkStats>>, speedup: f64) {
    use std::sync::atomic::Ordering;
    let n = stats.len() as f64;
    // Simulated time the slowest live vehicle has reached, seconds.
    let slowest = || {
        stats
            .iter()
            .map(|s| s.sim_us.load(Ordering::Relaxed))
            .filter(|t| *t != u64::MAX)
            .min()
            .map(|t| t as f64 / 1e6)
    };
    let mut last_sim = slowest();
    let total = |f: &dyn Fn(&crate::emulate::tcp::LinkStats) -> u64| {
        stats.iter().map(|s| f(s)).sum::<u64>()
    };
    let mut last = (
        tokio::time::Instant::now(),
        total(&|s| s.produced.load(Ordering::Relaxed)),
        cpu_seconds().unwrap_or(0.0),
    );
    loop {
        tokio::time::sleep(std::time::Duration::from_secs(5)).await;
        let now = tokio::time::Instant::now();
        let produced = total(&|s| s.produced.load(Ordering::Relaxed));
        let cpu = cpu_seconds().unwrap_or(0.0);
        let wall = now.duration_since(last.0).as_secs_f64();
        let lag = stats
            .iter()
            .map(|s| s.max_lag_us.swap(0, Ordering::Relaxed))
            .max()
            .unwrap_or(0);
        let dropped = total(&|s| s.dropped.load(Ordering::Relaxed));
        let bad_crc = total(&|s| s.bad_crc.load(Ordering::Relaxed));
        let sim = slowest();
        let rtf = match (last_sim, sim) {
            (Some(a), Some(b)) => format!("{:.2}", (b - a) / wall),
            _ => "-".into(),
        };
        last_sim = sim;
        say(&format!(
            "stats: real-time factor {rtf} (asked {speedup}), {:.0} frames/s, largest wake-up lag {:.1} ms, CPU {:.1} % of a core ({:.1} µs per vehicle per second), {} bad frames dropped (bad CRC {})",
            (produced - last.1) as f64 / wall,
            lag as f64 / 1000.0,
            (cpu - last.2) / wall * 100.0,
            (cpu - last.2) / wall / n * 1e6,
            dropped,
            bad_crc
        ));
        last = (now, produced, cpu);
    }
}

/// The link counters of the whole fleet, printed at exit with `--stats`.
fn final_stats(stats: &[std::sync::Arc<crate::emulate::tcp::LinkStats>]) -> String {
    use std::sync::atomic::Ordering;
    let total = |f: &dyn Fn(&crate::emulate::tcp::LinkStats) -> &std::sync::atomic::AtomicU64| {
        stats
            .iter()
            .map(|s| f(s).load(Ordering::Relaxed))
            .sum::<u64>()
    };
    format!(
        "final stats: {} frames received, {} bad frames dropped (bad CRC {}), {} garbage bytes, {} frames produced, {} sent, {} lost to faults",
        total(&|s| &s.received),
        total(&|s| &s.dropped),
        total(&|s| &s.bad_crc),
        total(&|s| &s.garbage_bytes),
        total(&|s| &s.produced),
        total(&|s| &s.sent),
        total(&|s| &s.lost),
    )
}

/// A line on standard output; a closed output (say, piped into `head`) is
/// reported once per line on the log and does not stop the vehicles.
fn say(line: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}").and_then(|_| out.flush()) {
        tracing::warn!(error = %e, "cannot write to standard output");
    }
}
