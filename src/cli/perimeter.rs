//! `firewatch perimeter`: an operator pushes a fire perimeter to a running
//! fleet, as an incident's mapping flight would bring it. The GeoJSON file
//! is read by the mission's own loader (same errors, exit code 2), cut into
//! FW_PERIMETER chunks (src/link/perimeter.rs), each signed with the fleet
//! key as a MAVLink 2 frame and sent in a UDP datagram of its own to the
//! swarm endpoint (the fleet's radio medium or router).

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::CliError;
use crate::fleet::report::count;
use crate::link::perimeter::{Frames, PublishError, Publisher};
use crate::link::signing::{Key, Timestamp};
use crate::model::perimeter;
use anyhow::Context;
use geo::MultiPolygon;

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
    /// companions write it works too).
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
}

/// The signed FW_PERIMETER frames of update `update` of `perimeter`
/// (read from `path`, which names it in errors), from system
/// `system_id`, stamped from `now` on.
pub fn frames(
    path: &Path,
    update: u32,
    perimeter: &MultiPolygon<f64>,
    key: Key,
    system_id: u8,
    now: Timestamp,
) -> Result<Frames, CliError> {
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

pub(super) fn run(a: PerimeterArgs) -> Result<(), CliError> {
    let fire = perimeter::load(&a.file)?;
    let key = Key::load(&a.key).map_err(|e| CliError::Usage(format!("--key: {e}")))?;
    let to = endpoint(&a.swarm)?;
    let now = SystemTime::now();
    let update = a.update.unwrap_or_else(|| {
        let secs = now
            .duration_since(SystemTime::UNIX_EPOCH)
            .unwrap_or_default()
            .as_secs();
        u32::try_from(secs).unwrap_or(u32::MAX)
    });
    let made = frames(
        &a.file,
        update,
        &fire,
        key,
        a.system_id,
        Timestamp::from_system_time(now),
    )?;
    let bind: SocketAddr = if to.is_ipv4() {
        ([0, 0, 0, 0], 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    let socket = UdpSocket::bind(bind).context("cannot open a UDP socket")?;
    for f in &made.frames {
        socket
            .send_to(f, to)
            .with_context(|| format!("cannot send to {to}"))?;
    }
    println!(
        "perimeter update {update}: {}, {} in {}, sent to {to} from system {}",
        count(made.frames.len(), "chunk"),
        plural(made.vertices, "vertex", "vertices"),
        count(fire.0.len(), "polygon"),
        a.system_id
    );
    Ok(())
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
