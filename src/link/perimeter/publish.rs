//! The publishing side of FW_PERIMETER: a perimeter made into signed
//! MAVLink 2 frames, one per chunk, from a system that is not a drone (an
//! operator's ground station, or the runner standing in for an incident's
//! mapping flights). One [`Publisher`] per sender keeps its signing
//! timestamps increasing and its frame sequence running across updates.
//! Every update is checked by a [`Reassembler`] as a drone's first, so
//! what the drones would refuse is never sent.

use geo::MultiPolygon;
use mavlink::MavHeader;

use super::{to_chunks, ChunkError, Reassembler, Refused};
use crate::link::dialect::{SwarmMessage, FW_PERIMETER_DATA};
use crate::link::signing::{Key, SignError, Signer, Timestamp};

/// MAV_COMP_ID_MISSIONPLANNER: the component a publisher's frames come
/// from.
pub const GROUND_STATION_COMPONENT: u8 = 190;

/// Why a perimeter cannot be published.
#[derive(Debug, thiserror::Error)]
pub enum PublishError {
    /// The perimeter does not fit FW_PERIMETER.
    #[error(transparent)]
    Chunk(#[from] ChunkError),
    /// The drones would refuse it (degE7 rounding made a polygon invalid).
    #[error("the drones would refuse it: {0}")]
    Refused(#[from] Refused),
    /// A frame could not be signed.
    #[error("cannot sign: {0}")]
    Sign(#[from] SignError),
    /// System id 0 is nobody.
    #[error("system id 0 is nobody: system ids are 1..=255")]
    NoSystem,
}

/// One update made into frames.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frames {
    /// One signed MAVLink 2 frame per chunk, in chunk order.
    pub frames: Vec<Vec<u8>>,
    /// Vertices sent (closing vertices not counted).
    pub vertices: usize,
}

/// A sender of perimeter updates.
#[derive(Debug)]
pub struct Publisher {
    signer: Signer,
    system_id: u8,
    seq: u8,
}

impl Publisher {
    /// A publisher signing with the fleet `key` as system `system_id`
    /// (link id: the system id, as the companions sign).
    pub fn new(key: Key, system_id: u8) -> Result<Publisher, PublishError> {
        if system_id == 0 {
            return Err(PublishError::NoSystem);
        }
        Ok(Publisher {
            signer: Signer::new(key, system_id),
            system_id,
            seq: 0,
        })
    }

    /// Its system id.
    pub fn system_id(&self) -> u8 {
        self.system_id
    }

    /// The chunks of update `update` of `perimeter` (longitude/latitude
    /// degrees), checked by a reassembler as a drone's first.
    pub fn chunks(
        &self,
        update: u32,
        perimeter: &MultiPolygon<f64>,
    ) -> Result<Vec<FW_PERIMETER_DATA>, PublishError> {
        let chunks = to_chunks(update, perimeter)?;
        let mut check = Reassembler::new();
        for c in &chunks {
            check.push(self.system_id, c)?;
        }
        Ok(chunks)
    }

    /// One chunk as a signed frame, stamped `now` (or just after the last
    /// frame signed): a chunk sent again is signed again, so that a drone's
    /// verifier takes it as new.
    pub fn sign(
        &mut self,
        chunk: &FW_PERIMETER_DATA,
        now: Timestamp,
    ) -> Result<Vec<u8>, SignError> {
        let header = MavHeader {
            system_id: self.system_id as _,
            component_id: GROUND_STATION_COMPONENT as _,
            sequence: self.seq,
        };
        self.seq = self.seq.wrapping_add(1);
        self.signer
            .sign(header, &SwarmMessage::FW_PERIMETER(chunk.clone()), now)
    }

    /// The frames of update `update` of `perimeter` (longitude/latitude
    /// degrees), stamped from `now` on.
    pub fn frames(
        &mut self,
        update: u32,
        perimeter: &MultiPolygon<f64>,
        now: Timestamp,
    ) -> Result<Frames, PublishError> {
        let chunks = self.chunks(update, perimeter)?;
        let mut out = Vec::with_capacity(chunks.len());
        for c in &chunks {
            out.push(self.sign(c, now)?);
        }
        Ok(Frames {
            frames: out,
            vertices: chunks.iter().map(|c| c.vertex_count as usize).sum(),
        })
    }
}
