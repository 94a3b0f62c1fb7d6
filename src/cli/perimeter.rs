//! `firewatch perimeter`: an operator pushes a fire perimeter to a running
//! fleet, as an incident's mapping flight would bring it, and learns who
//! holds it. The GeoJSON file is read by the mission's own loader (same
//! errors, exit code 2), simplified to fit FW_PERIMETER if it has too many
//! vertices ([`crate::link::perimeter::fit`], the area change printed, at
//! most 1 %), cut into FW_PERIMETER chunks (src/link/perimeter.rs) and
//! delivered by
//! [`crate::link::perimeter::delivery`]: each chunk signed with the fleet
//! key as a MAVLink 2 frame, in a UDP datagram of its own to the swarm
//! endpoint (the fleet's radio medium or router), paced within the
//! operator's share of the channel, resent until every live drone says it
//! holds the update (FW_PERIMETER_ACK) or the deadline passes. Exit 0 when
//! every live drone holds it, [`super::NOT_CONFIRMED`] otherwise.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use super::CliError;
use crate::fleet::report::count;
use crate::link::perimeter::delivery::{Delivery, Pacing, Report};
use crate::link::perimeter::{fit, PublishError, Publisher};
use crate::link::signing::{Key, Timestamp};
use crate::model::mission::NetworkSection;
use crate::model::{perimeter, Mission};
use anyhow::Context;

/// `n` with `one` or `many` as the count asks.
fn plural(n: usize, one: &str, many: &str) -> String {
    if n == 1 {
        format!("1 {one}")
    } else {
        format!("{n} {many}")
    }
}

/// Arguments of `firewatch perimeter`.
#[derive(Debug, clap::Args)]
pub struct PerimeterArgs {
    /// The perimeter: a GeoJSON (RFC 7946) Polygon, MultiPolygon, Feature
    /// or FeatureCollection in WGS84.
    file: PathBuf,
    /// Where the fleet listens, HOST:PORT (UDP; `udpout:HOST:PORT` as the
    /// companions write it works too). The fleet's frames come back to the
    /// socket the chunks leave from.
    #[arg(long, value_name = "ENDPOINT")]
    swarm: String,
    /// Fleet key for the swarm link: 64 hex characters or 32 bytes.
    #[arg(long)]
    key: PathBuf,
    /// Update number (drones apply only a number above the last they
    /// applied); default seconds since the Unix epoch, so a later push is
    /// newer.
    #[arg(long, value_name = "N")]
    update: Option<u32>,
    /// System id the frames come from (255: a ground station).
    #[arg(long, default_value_t = 255, value_name = "ID")]
    system_id: u8,
    /// The fleet's mission file: the pacing follows its `[network]`
    /// (`bit_rate_bps`, `operator_share`); without it, a 64 kbit/s channel
    /// and a share of 0.25.
    #[arg(long, value_name = "FILE")]
    mission: Option<PathBuf>,
    /// Simplify a perimeter of more vertices than this (at most 4096, what
    /// FW_PERIMETER carries), topology preserved, to fit; refused if its
    /// area would change by more than 1 %.
    #[arg(long, default_value_t = crate::link::perimeter::MAX_VERTICES, value_name = "N")]
    max_vertices: usize,
    /// Give up after this many seconds of the fleet's clock if some live
    /// drone still does not hold the update.
    #[arg(long, default_value_t = 120.0, value_name = "S")]
    deadline: f64,
    /// The fleet's clock runs this many times the wall clock (`firewatch
    /// run --speedup`); 1 for real vehicles.
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    speedup: f64,
}

/// The signed FW_PERIMETER frames of update `update` of `perimeter`
/// (read from `path`, which names it in errors), from system
/// `system_id`, stamped from `now` on.
#[cfg(test)]
pub fn frames(
    path: &Path,
    update: u32,
    perimeter: &geo::MultiPolygon<f64>,
    key: Key,
    system_id: u8,
    now: Timestamp,
) -> Result<crate::link::perimeter::Frames, CliError> {
    let bad = |e: PublishError| match e {
        PublishError::Sign(_) => CliError::Other(e.into()),
        PublishError::NoSystem => CliError::Usage(format!("--system-id {system_id}: {e}")),
        e => CliError::Usage(format!("{}: {e}", path.display())),
    };
    let mut publisher = Publisher::new(key, system_id).map_err(bad)?;
    publisher.frames(update, perimeter, now).map_err(bad)
}

fn endpoint(s: &str) -> Result<SocketAddr, CliError> {
    let hostport = s
        .strip_prefix("udpout:")
        .or_else(|| s.strip_prefix("udp:"))
        .unwrap_or(s);
    hostport
        .to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .ok_or_else(|| CliError::Usage(format!("--swarm {s}: not a HOST:PORT")))
}

/// The fleet's clock as the sender reckons it, seconds since it started:
/// the drones' own (FW_STATUS `time_boot_ms`, the time since each
/// companion started, simulated in `firewatch run`, whose pace drops on a
/// busy host) while they are heard, the wall clock times `--speedup`
/// while none is (before the first status, or a fleet fallen silent, so
/// that a deadline passes).
struct FleetClock {
    speedup: f64,
    t: f64,
    last_wall: f64,
    /// The newest fleet time the statuses told, and the wall time it was
    /// heard at.
    heard: f64,
    heard_wall: f64,
    /// Per system: the fleet time it was first heard at, its first and
    /// last `time_boot_ms`.
    drones: std::collections::BTreeMap<u8, (f64, u32, u32)>,
}

/// Wall seconds without a newer status after which the clock runs on its
/// own.
const SILENT_WALL_S: f64 = 2.0;

/// How far the clock runs ahead of the newest status heard, fleet seconds
/// (a drone's status period).
const STATUS_PERIOD_S: f64 = crate::onboard::STATUS_EVERY_S;

impl FleetClock {
    fn new(speedup: f64) -> FleetClock {
        FleetClock {
            speedup,
            t: 0.0,
            last_wall: 0.0,
            heard: f64::NEG_INFINITY,
            heard_wall: f64::NEG_INFINITY,
            drones: Default::default(),
        }
    }

    /// The fleet time at wall time `wall` (seconds since the start).
    fn now(&mut self, wall: f64) -> f64 {
        let heard = self
            .drones
            .values()
            .map(|&(at, first, last)| at + last.saturating_sub(first) as f64 / 1000.0)
            .fold(f64::NEG_INFINITY, f64::max);
        if heard > self.heard {
            self.heard = heard;
            self.heard_wall = wall;
        }
        let since = (wall - self.heard_wall).max(0.0);
        self.t = if self.heard.is_finite() && since < SILENT_WALL_S {
            // On from the newest status at the speedup, at most a status
            // period ahead of it.
            let ahead = (since * self.speedup).min(STATUS_PERIOD_S);
            self.t.max(self.heard + ahead)
        } else {
            self.t + (wall - self.last_wall).max(0.0) * self.speedup
        };
        self.last_wall = wall;
        self.t
    }

    /// The statuses of a datagram heard at wall time `wall`.
    fn hear(&mut self, datagram: &[u8], wall: f64) {
        use crate::link::dialect::SwarmMessage;
        let mut d = crate::link::Deframer::<SwarmMessage>::new();
        d.push(datagram);
        d.finish();
        for (h, _, m) in d {
            let SwarmMessage::FW_STATUS(st) = m else {
                continue;
            };
            let t = self.now(wall);
            let e = self.drones.entry(h.system_id as u8).or_insert((
                t,
                st.time_boot_ms,
                st.time_boot_ms,
            ));
            // A companion that restarted begins again from now.
            if st.time_boot_ms < e.2 {
                *e = (t, st.time_boot_ms, st.time_boot_ms);
            }
            e.2 = st.time_boot_ms;
        }
    }
}

/// The pacing of `--mission`'s `[network]`, or the defaults.
fn pacing(mission: Option<&Path>) -> Result<Pacing, CliError> {
    Ok(match mission {
        Some(p) => Pacing::of(&Mission::load(p)?.network),
        None => Pacing::of(&NetworkSection::default()),
    })
}

/// The lines that say who holds update `r.update`.
pub(super) fn tell(r: &Report, what: &str) -> String {
    let ids = |v: &[u8]| {
        v.iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut out = String::new();
    let live_holders = r.live.len() - r.missing.len();
    if r.delivered() {
        out += &format!(
            "{what}: held by all {} live drones after {:.1} s ({}, {}, {} bytes)\n",
            r.live.len(),
            r.all_held_after_s.unwrap_or(0.0),
            count(r.rounds as usize, "round"),
            count(r.frames as usize, "frame"),
            r.bytes
        );
    } else if live_holders == 0 {
        out += &format!(
            "{what}: nobody holds it ({} live drones heard; {}, {} sent)\n",
            r.live.len(),
            count(r.rounds as usize, "round"),
            count(r.frames as usize, "frame"),
        );
    } else {
        out += &format!(
            "{what}: held by {live_holders} of {} live drones ({}, {} sent)\n",
            r.live.len(),
            count(r.rounds as usize, "round"),
            count(r.frames as usize, "frame"),
        );
    }
    out += &format!("  held by: {}\n", ids(&r.holders));
    if !r.missing.is_empty() {
        out += &format!("  not held by: {}\n", ids(&r.missing));
    }
    if r.live.is_empty() {
        out += "  no drone heard: is --swarm the fleet's endpoint?\n";
    } else if r.verified == 0 && r.unverified > 0 {
        out += &format!(
            "  none of the {} frames heard verified with this key: is --key the fleet's key?\n",
            r.unverified
        );
    }
    out
}

pub(super) fn run(a: PerimeterArgs) -> Result<(), CliError> {
    let fire = perimeter::load(&a.file)?;
    let key = Key::load(&a.key).map_err(|e| CliError::Usage(format!("--key: {e}")))?;
    let to = endpoint(&a.swarm)?;
    if !(a.deadline.is_finite() && a.deadline > 0.0) {
        return Err(CliError::Usage(format!(
            "--deadline must be > 0 seconds, got {}",
            a.deadline
        )));
    }
    if !(a.speedup.is_finite() && a.speedup > 0.0) {
        return Err(CliError::Usage(format!(
            "--speedup must be > 0, got {}",
            a.speedup
        )));
    }
    let pacing = pacing(a.mission.as_deref())?;
    let now = SystemTime::now();
    let update = a.update.unwrap_or_else(|| {
        let secs = now
            .duration_since(SystemTime::UNIX_EPOCH)
            .unwrap_or_default()
            .as_secs();
        u32::try_from(secs).unwrap_or(u32::MAX)
    });
    let bad = |e: PublishError| match e {
        PublishError::Sign(_) => CliError::Other(e.into()),
        PublishError::NoSystem => CliError::Usage(format!("--system-id {}: {e}", a.system_id)),
        e => CliError::Usage(format!("{}: {e}", a.file.display())),
    };
    let fitted = fit::fit(&fire, a.max_vertices)
        .map_err(|e| CliError::Usage(format!("{}: {e}", a.file.display())))?;
    if fitted.simplified() {
        println!(
            "perimeter simplified to fit (topology preserved): {} -> {} vertices, area {:.0} -> {:.0} m² ({:+.3} %)",
            fitted.vertices_before,
            fitted.vertices_after,
            fitted.area_before_m2,
            fitted.area_after_m2,
            fitted.area_change() * 100.0
        );
    }
    let fire = fitted.perimeter;
    let publisher = Publisher::new(key.clone(), a.system_id).map_err(bad)?;
    let chunks = publisher.chunks(update, &fire).map_err(bad)?;
    let vertices: usize = chunks.iter().map(|c| c.vertex_count as usize).sum();
    let what = format!("perimeter update {update}");
    println!(
        "{what}: {}, {} in {}, to {to} from system {}, paced at {:.0} % of {:.0} bit/s",
        count(chunks.len(), "chunk"),
        plural(vertices, "vertex", "vertices"),
        count(fire.0.len(), "polygon"),
        a.system_id,
        pacing.share * 100.0,
        pacing.bit_rate_bps,
    );
    let bind: SocketAddr = if to.is_ipv4() {
        ([0, 0, 0, 0], 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    let socket = UdpSocket::bind(bind).context("cannot open a UDP socket")?;
    let start = Instant::now();
    let wall = || start.elapsed().as_secs_f64();
    let mut clock = FleetClock::new(a.speedup);
    let mut d = Delivery::new(publisher, key, chunks, pacing, 0.0, a.deadline);
    let mut buf = vec![0u8; 4096];
    let mut rounds = 1;
    loop {
        let now = clock.now(wall());
        let ts = Timestamp::from_system_time(SystemTime::now());
        while let Some(f) = d.poll_transmit(now, ts).context("cannot sign a chunk")? {
            socket
                .send_to(&f, to)
                .with_context(|| format!("cannot send to {to}"))?;
        }
        if d.finished(now) {
            break;
        }
        let r = d.report(now);
        if r.rounds > rounds {
            rounds = r.rounds;
            eprintln!(
                "{what}: round {rounds} at {now:.1} s, held by {} of {} live drones",
                r.live.len() - r.missing.len(),
                r.live.len()
            );
        }
        // Wake for the next frame or judgement, and at least every 50 ms
        // of wall time for what the fleet says.
        let wait = ((d.poll_timeout(now) - now) / a.speedup).clamp(0.001, 0.05);
        socket
            .set_read_timeout(Some(Duration::from_secs_f64(wait)))
            .context("cannot wait on the UDP socket")?;
        match socket.recv_from(&mut buf) {
            Ok((n, _)) => {
                clock.hear(&buf[..n], wall());
                d.handle_datagram(
                    &buf[..n],
                    clock.now(wall()),
                    Timestamp::from_system_time(SystemTime::now()),
                )
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            // A closed port on loopback answers with ICMP: nobody there
            // yet; go on listening until the deadline.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {}
            Err(e) => {
                return Err(CliError::Other(
                    anyhow::Error::new(e).context("cannot receive from the swarm"),
                ))
            }
        }
    }
    let r = d.report(clock.now(wall()));
    print!("{}", tell(&r, &what));
    if r.delivered() {
        Ok(())
    } else {
        Err(CliError::NotConfirmed(format!(
            "{what}: not held by every live drone within {} s",
            a.deadline
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::dialect::SwarmMessage;
    use crate::link::perimeter::GROUND_STATION_COMPONENT;
    use crate::link::signing::Verifier;
    use crate::link::Deframer;

    #[test]
    fn frames_are_signed_fw_perimeter_chunks_from_the_system_given() {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/mission_configs/incident_example.geojson"
        ));
        let fire = perimeter::load(path).unwrap();
        let key = Key::new([3; 32]);
        let now = Timestamp::from_units(1_000_000);
        let made = frames(path, 42, &fire, key.clone(), 255, now).unwrap();
        assert_eq!(made.vertices, 28 + 10 + 12);
        let mut v = Verifier::new(key.clone());
        let mut d = Deframer::<SwarmMessage>::new();
        let mut got = Vec::new();
        for f in &made.frames {
            v.feed(&mut d, f, now, |(h, _, m), _| got.push((h, m)));
        }
        assert_eq!(got.len(), made.frames.len());
        assert!(got.iter().all(|(h, m)| h.system_id == 255
            && h.component_id == GROUND_STATION_COMPONENT
            && matches!(m, SwarmMessage::FW_PERIMETER(c) if c.update == 42)));
        assert!(matches!(
            frames(path, 42, &fire, key, 0, now),
            Err(CliError::Usage(m)) if m.contains("--system-id 0")
        ));
    }

    fn status(sysid: u8, time_boot_ms: u32) -> Vec<u8> {
        let h = mavlink::MavHeader {
            system_id: sysid as _,
            component_id: 191,
            sequence: 0,
        };
        let mut out = Vec::new();
        mavlink::write_versioned_msg(
            &mut out,
            mavlink::MavlinkVersion::V2,
            h,
            &SwarmMessage::FW_STATUS(crate::link::dialect::FW_STATUS_DATA {
                time_boot_ms,
                ..Default::default()
            }),
        )
        .unwrap();
        out
    }

    #[test]
    fn the_fleet_clock_follows_the_drones_and_runs_on_its_own_without_them() {
        fn at(c: &mut FleetClock, wall: f64, want: f64, why: &str) {
            let t = c.now(wall);
            assert!(
                (t - want).abs() < 1e-9,
                "at {wall}: {t}, want {want}: {why}"
            );
        }
        let mut c = FleetClock::new(20.0);
        at(&mut c, 0.5, 10.0, "nobody heard: wall times speedup");
        c.hear(&status(3, 40_000), 0.5);
        // A fleet slowed to 2x: 1 s of wall, 2 s of its clock.
        c.hear(&status(3, 42_000), 1.5);
        at(&mut c, 1.5, 12.0, "as the drone says");
        at(&mut c, 1.525, 12.5, "between statuses at the speedup");
        at(&mut c, 1.6, 13.0, "at most a status period ahead");
        c.hear(&status(4, 90_000), 1.6);
        c.hear(&status(4, 92_000), 2.0);
        at(
            &mut c,
            2.0,
            15.0,
            "the most advanced: drone 4, heard at 13, 2 s on",
        );
        at(&mut c, 5.0, 15.0 + 3.0 * 20.0, "silent: the speedup again");
    }

    #[test]
    fn an_endpoint_is_host_port_with_or_without_udpout() {
        assert_eq!(
            endpoint("udpout:127.0.0.1:14550").unwrap(),
            "127.0.0.1:14550".parse().unwrap()
        );
        assert_eq!(
            endpoint("127.0.0.1:9").unwrap(),
            "127.0.0.1:9".parse().unwrap()
        );
        assert!(endpoint("nowhere").is_err());
    }
}
