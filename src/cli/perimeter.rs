//! `firewatch perimeter`: an operator pushes a fire perimeter to a running
//! fleet, as an incident's mapping flight would bring it. The GeoJSON file
//! is read by the mission's own loader (same errors, exit code 2), cut into
//! FW_PERIMETER chunks (src/link/perimeter.rs), each signed with the fleet
//! key as a MAVLink 2 frame and sent in a UDP datagram of its own to the
//! swarm endpoint (the fleet's radio medium or router).

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use anyhow::Context;
use geo::MultiPolygon;
use mavlink::MavHeader;

use super::CliError;
use crate::link::dialect::SwarmMessage;
use crate::link::perimeter::{to_chunks, ChunkError, Reassembler, Refused};
use crate::link::signing::{Key, SignError, Signer, Timestamp};
use crate::model::perimeter;

/// MAV_COMP_ID_MISSIONPLANNER: the component the operator's frames come
/// from.
pub const GROUND_STATION_COMPONENT: u8 = 190;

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

/// Why a perimeter cannot be made into frames.
#[derive(Debug, thiserror::Error)]
pub enum PushError {
    /// The perimeter does not fit FW_PERIMETER.
    #[error("{}: {source}", path.display())]
    Chunk {
        /// The file.
        path: PathBuf,
        /// Why.
        source: ChunkError,
    },
    /// The drones would refuse what was read (degE7 rounding made a
    /// polygon invalid).
    #[error("{}: the drones would refuse it: {source}", path.display())]
    Refused {
        /// The file.
        path: PathBuf,
        /// Their reason.
        source: Refused,
    },
    /// A frame could not be signed.
    #[error("cannot sign: {0}")]
    Sign(#[from] SignError),
    /// System id 0 is nobody.
    #[error("--system-id 0: system ids are 1..=255")]
    NoSystem,
}

/// What [`frames`] made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frames {
    /// One signed MAVLink 2 frame per chunk, in chunk order.
    pub frames: Vec<Vec<u8>>,
    /// Vertices sent (closing vertices not counted).
    pub vertices: usize,
}

/// The signed FW_PERIMETER frames of update `update` of `perimeter` (read
/// from `path`, which names it in errors), from system `system_id`,
/// stamped from `now` on; checked first by a reassembler as a drone's.
pub fn frames(
    path: &Path,
    update: u32,
    perimeter: &MultiPolygon<f64>,
    key: Key,
    system_id: u8,
    now: Timestamp,
) -> Result<Frames, PushError> {
    if system_id == 0 {
        return Err(PushError::NoSystem);
    }
    let chunks = to_chunks(update, perimeter).map_err(|source| PushError::Chunk {
        path: path.to_owned(),
        source,
    })?;
    let mut check = Reassembler::new();
    for c in &chunks {
        check
            .push(system_id, c)
            .map_err(|source| PushError::Refused {
                path: path.to_owned(),
                source,
            })?;
    }
    // Link id: the system id, as the companions sign.
    let mut signer = Signer::new(key, system_id);
    let mut out = Vec::with_capacity(chunks.len());
    for (seq, c) in chunks.iter().enumerate() {
        let header = MavHeader {
            system_id: system_id as _,
            component_id: GROUND_STATION_COMPONENT as _,
            sequence: seq as u8,
        };
        out.push(signer.sign(header, &SwarmMessage::FW_PERIMETER(c.clone()), now)?);
    }
    Ok(Frames {
        frames: out,
        vertices: chunks.iter().map(|c| c.vertex_count as usize).sum(),
    })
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
    )
    .map_err(|e| match e {
        PushError::Sign(_) => CliError::Other(e.into()),
        e => CliError::Usage(e.to_string()),
    })?;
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
        "perimeter update {update}: {} chunks, {} vertices in {} polygons, sent to {to} from system {}",
        made.frames.len(),
        made.vertices,
        fire.0.len(),
        a.system_id
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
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
            Err(PushError::NoSystem)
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
