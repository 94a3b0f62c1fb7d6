//! A fire perimeter on the swarm link: a `geo` MultiPolygon of
//! longitude/latitude degrees (as [`crate::model::perimeter::load`] reads
//! it) cut into FW_PERIMETER chunks ([`to_chunks`]), and the
//! [`Reassembler`] that puts the chunks of an update together again on the
//! receiving side. Pure: no socket, no clock.
//!
//! A perimeter has hundreds of vertices and a MAVLink 2 payload at most 255
//! bytes, so each chunk carries up to [`CHUNK_VERTICES`] vertices of one
//! ring of one polygon, in degE7; a ring is the concatenation of its chunks
//! in chunk order, without its closing vertex (the receiver closes it).
//! Every chunk repeats the update number, the chunk count and the total
//! vertex count, so a receiver knows from any one chunk when the set is
//! complete.
//!
//! The reassembler hands out a perimeter only once every chunk of its update
//! has arrived (in any order, repeats harmless), its update number is above
//! the last one it applied from any sender, and its rings make valid
//! polygons; everything else is dropped and counted
//! ([`PerimeterCounters`]). Memory is bounded: at most
//! [`MAX_IN_PROGRESS`] updates in progress, each of at most
//! [`MAX_VERTICES`] vertices.
//!
//! ```
//! use firewatch::link::perimeter::{to_chunks, Reassembler};
//! use geo::{polygon, MultiPolygon};
//!
//! let fire = MultiPolygon::new(vec![polygon![
//!     (x: -111.70, y: 35.10),
//!     (x: -111.60, y: 35.10),
//!     (x: -111.60, y: 35.20),
//!     (x: -111.70, y: 35.20),
//! ]]);
//! let chunks = to_chunks(7, &fire).unwrap();
//! assert_eq!(chunks.len(), 1);
//! let mut r = Reassembler::new();
//! let got = r.push(255, &chunks[0]).unwrap().expect("one chunk is all of it");
//! assert_eq!((got.update, got.sender), (7, 255));
//! assert_eq!(got.perimeter, fire);
//! assert_eq!(r.counters().accepted, 1);
//! // The same update again is stale.
//! assert!(r.push(255, &chunks[0]).is_err());
//! assert_eq!(r.counters().stale, 1);
//! ```

use std::collections::BTreeMap;

use geo::{Coord, LineString, MultiPolygon, Polygon, Validation};

use super::dialect::FW_PERIMETER_DATA;

pub mod delivery;
pub mod fit;
pub mod publish;
pub use publish::{Frames, PublishError, Publisher, GROUND_STATION_COMPONENT};

/// Vertices one FW_PERIMETER carries: 4 (update) + 2 x 30 x 4 (lat, lon)
/// + 2 (total) + 5 one-byte fields = 251 bytes of payload.
pub const CHUNK_VERTICES: usize = 30;

/// The most vertices a perimeter may have (every ring, closing vertices
/// not counted).
pub const MAX_VERTICES: usize = 4096;

/// The most chunks an update may have (the chunk count is one byte).
pub const MAX_CHUNKS: usize = 255;

/// Updates a reassembler keeps in progress at once.
pub const MAX_IN_PROGRESS: usize = 4;

/// Why a perimeter cannot be sent as FW_PERIMETER chunks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChunkError {
    /// No polygon.
    #[error("the perimeter has no polygon")]
    Empty,
    /// More vertices than a receiver takes.
    #[error("the perimeter has {vertices} vertices; FW_PERIMETER carries at most {MAX_VERTICES}")]
    TooManyVertices {
        /// Vertices of the perimeter.
        vertices: usize,
    },
    /// More chunks than the one-byte chunk count holds.
    #[error("the perimeter needs {chunks} chunks; FW_PERIMETER counts at most {MAX_CHUNKS}")]
    TooManyChunks {
        /// Chunks it would take.
        chunks: usize,
    },
    /// More polygons, or rings in a polygon, than a one-byte index numbers.
    #[error("polygon {polygon}: {what} past the 256 a one-byte index numbers")]
    TooManyParts {
        /// The polygon.
        polygon: usize,
        /// "polygons" or "rings".
        what: &'static str,
    },
    /// A ring of fewer than 3 vertices.
    #[error("polygon {polygon}, ring {ring}: {vertices} vertices, a ring needs at least 3")]
    ShortRing {
        /// The polygon.
        polygon: usize,
        /// The ring (0 the exterior).
        ring: usize,
        /// Its vertices, the closing one not counted.
        vertices: usize,
    },
    /// A vertex that is not a WGS84 longitude/latitude.
    #[error("polygon {polygon}, ring {ring}, vertex {index}: ({lon}, {lat}) is not a longitude within 180 and a latitude within 90 degrees")]
    OutOfRange {
        /// The polygon.
        polygon: usize,
        /// The ring.
        ring: usize,
        /// The vertex.
        index: usize,
        /// Its longitude.
        lon: f64,
        /// Its latitude.
        lat: f64,
    },
}

/// A ring's vertices without the closing repeat of the first.
fn open_ring(ring: &LineString<f64>) -> &[Coord<f64>] {
    let c = &ring.0[..];
    match c {
        [first, .., last] if first == last => &c[..c.len() - 1],
        _ => c,
    }
}

fn deg_e7(v: f64) -> i32 {
    (v * 1e7).round() as i32
}

/// The FW_PERIMETER chunks of update `update` of `perimeter` (x longitude,
/// y latitude, degrees), in chunk order: each polygon's exterior, then its
/// holes, polygon after polygon.
pub fn to_chunks(
    update: u32,
    perimeter: &MultiPolygon<f64>,
) -> Result<Vec<FW_PERIMETER_DATA>, ChunkError> {
    if perimeter.0.is_empty() {
        return Err(ChunkError::Empty);
    }
    if perimeter.0.len() > 256 {
        return Err(ChunkError::TooManyParts {
            polygon: 256,
            what: "polygons",
        });
    }
    // (polygon, ring, vertices) of every ring, checked.
    let mut rings = Vec::new();
    for (p, poly) in perimeter.0.iter().enumerate() {
        if poly.interiors().len() >= 256 {
            return Err(ChunkError::TooManyParts {
                polygon: p,
                what: "rings",
            });
        }
        for (r, ring) in std::iter::once(poly.exterior())
            .chain(poly.interiors())
            .enumerate()
        {
            let v = open_ring(ring);
            if v.len() < 3 {
                return Err(ChunkError::ShortRing {
                    polygon: p,
                    ring: r,
                    vertices: v.len(),
                });
            }
            for (index, c) in v.iter().enumerate() {
                if !(c.x.abs() <= 180.0 && c.y.abs() <= 90.0) {
                    return Err(ChunkError::OutOfRange {
                        polygon: p,
                        ring: r,
                        index,
                        lon: c.x,
                        lat: c.y,
                    });
                }
            }
            rings.push((p as u8, r as u8, v));
        }
    }
    let vertices: usize = rings.iter().map(|(_, _, v)| v.len()).sum();
    if vertices > MAX_VERTICES {
        return Err(ChunkError::TooManyVertices { vertices });
    }
    let chunks: usize = rings
        .iter()
        .map(|(_, _, v)| v.len().div_ceil(CHUNK_VERTICES))
        .sum();
    if chunks > MAX_CHUNKS {
        return Err(ChunkError::TooManyChunks { chunks });
    }
    let mut out = Vec::with_capacity(chunks);
    for (polygon, ring, v) in rings {
        for part in v.chunks(CHUNK_VERTICES) {
            let mut c = FW_PERIMETER_DATA {
                update,
                total_vertices: vertices as u16,
                chunk: out.len() as u8,
                chunk_count: chunks as u8,
                polygon,
                ring,
                vertex_count: part.len() as u8,
                ..Default::default()
            };
            for (i, v) in part.iter().enumerate() {
                c.lat[i] = deg_e7(v.y);
                c.lon[i] = deg_e7(v.x);
            }
            out.push(c);
        }
    }
    Ok(out)
}

/// A perimeter put together from every chunk of its update.
#[derive(Debug, Clone, PartialEq)]
pub struct Perimeter {
    /// The update number.
    pub update: u32,
    /// The system id that sent it.
    pub sender: u8,
    /// The perimeter: x longitude, y latitude, degrees; rings closed.
    pub perimeter: MultiPolygon<f64>,
}

/// Why a chunk (or the update it completed) was dropped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refused {
    /// Not a chunk any publisher sends (counted as malformed).
    #[error("malformed FW_PERIMETER: {0}")]
    Malformed(String),
    /// An update not above the last one applied, or older than one its
    /// sender already started: out of order or replayed.
    #[error("FW_PERIMETER update {update} is stale: {why}")]
    Stale {
        /// The chunk's update number.
        update: u32,
        /// What it is not newer than.
        why: String,
    },
    /// A chunk already held.
    #[error("FW_PERIMETER update {update}, chunk {chunk} again")]
    Duplicate {
        /// The update number.
        update: u32,
        /// The chunk index.
        chunk: u8,
    },
    /// The update's chunks are all there but do not make a valid
    /// perimeter.
    #[error("FW_PERIMETER update {update} is not a valid perimeter: {why}")]
    Invalid {
        /// The update number.
        update: u32,
        /// What is wrong.
        why: String,
    },
}

/// What a reassembler did with the chunks it was given. `chunks`,
/// `duplicates`, `malformed` and `stale` count chunks, one each
/// ([`PerimeterCounters::frames`]); `accepted`, `invalid` and
/// `superseded` count updates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PerimeterCounters {
    /// Chunks taken into an update in progress (the one that completes an
    /// update included).
    pub chunks: u64,
    /// Chunks already held: harmless, dropped.
    pub duplicates: u64,
    /// Chunks dropped as malformed: a chunk count of 0, an index not below
    /// the count, a vertex count of 0 or past the array, a total of 0 or
    /// past [`MAX_VERTICES`], a latitude or longitude out of range, a count
    /// or total that disagrees with the update's other chunks, more
    /// vertices than the total.
    pub malformed: u64,
    /// Chunks dropped as stale: an update not above the last applied (from
    /// any sender), or older than one its sender already started.
    pub stale: u64,
    /// Updates complete and handed out.
    pub accepted: u64,
    /// Updates complete but refused: vertex counts that do not add up to
    /// the total, rings out of order, a ring of fewer than 3 distinct
    /// vertices, a polygon that is not valid (self-intersecting rings, a
    /// hole outside its exterior).
    pub invalid: u64,
    /// Incomplete updates discarded: for a newer update of their sender,
    /// once a newer update was applied, or to make room
    /// ([`MAX_IN_PROGRESS`]).
    pub superseded: u64,
}

impl PerimeterCounters {
    /// Chunks counted, each once: taken, duplicate, malformed or stale.
    pub fn frames(&self) -> u64 {
        self.chunks + self.duplicates + self.malformed + self.stale
    }

    /// Chunks refused: malformed or stale.
    pub fn refused(&self) -> u64 {
        self.malformed + self.stale
    }
}

/// One chunk's content: (polygon, ring) and its vertices (lat, lon degE7).
#[derive(Debug, Clone)]
struct Part {
    polygon: u8,
    ring: u8,
    vertices: Vec<(i32, i32)>,
}

/// An update in progress.
#[derive(Debug, Clone)]
struct Pending {
    sender: u8,
    update: u32,
    chunk_count: u8,
    total: u16,
    held_vertices: usize,
    held: usize,
    parts: Vec<Option<Part>>,
}

/// Puts FW_PERIMETER chunks together into perimeters.
#[derive(Debug, Clone, Default)]
pub struct Reassembler {
    applied: Option<u32>,
    newest: BTreeMap<u8, u32>,
    pending: Vec<Pending>,
    counters: PerimeterCounters,
}

impl Reassembler {
    /// A reassembler that has applied nothing yet.
    pub fn new() -> Reassembler {
        Reassembler::default()
    }

    /// Counters so far.
    pub fn counters(&self) -> PerimeterCounters {
        self.counters
    }

    /// The last update applied.
    pub fn applied(&self) -> Option<u32> {
        self.applied
    }

    /// Updates in progress.
    pub fn in_progress(&self) -> usize {
        self.pending.len()
    }

    /// The chunks held of update `update` of system `sender` while it is in
    /// progress, as FW_PERIMETER_ACK's bitmap: bit `k % 8` of byte `k / 8`
    /// for chunk `k`. `None` when no such update is in progress.
    pub fn held_chunks(&self, sender: u8, update: u32) -> Option<[u8; 32]> {
        let p = self
            .pending
            .iter()
            .find(|p| p.sender == sender && p.update == update)?;
        let mut bits = [0u8; 32];
        for (k, part) in p.parts.iter().enumerate() {
            if part.is_some() {
                bits[k / 8] |= 1 << (k % 8);
            }
        }
        Some(bits)
    }

    /// One chunk from system `sender`: the perimeter when it completes
    /// its update, `None` while the update is incomplete, or why it was
    /// dropped (counted). No input panics.
    pub fn push(
        &mut self,
        sender: u8,
        c: &FW_PERIMETER_DATA,
    ) -> Result<Option<Perimeter>, Refused> {
        let verdict = self.take(sender, c);
        let n = &mut self.counters;
        match &verdict {
            Ok(Some(_)) => {
                n.chunks += 1;
                n.accepted += 1;
            }
            Ok(None) => n.chunks += 1,
            Err(Refused::Malformed(_)) => n.malformed += 1,
            Err(Refused::Stale { .. }) => n.stale += 1,
            Err(Refused::Duplicate { .. }) => n.duplicates += 1,
            Err(Refused::Invalid { .. }) => {
                n.chunks += 1;
                n.invalid += 1;
            }
        }
        verdict
    }

    fn take(&mut self, sender: u8, c: &FW_PERIMETER_DATA) -> Result<Option<Perimeter>, Refused> {
        let part = check(c).map_err(Refused::Malformed)?;
        let update = c.update;
        if let Some(a) = self.applied.filter(|&a| update <= a) {
            return Err(Refused::Stale {
                update,
                why: format!("update {a} was applied"),
            });
        }
        match self.newest.get(&sender).copied() {
            Some(n) if update < n => {
                return Err(Refused::Stale {
                    update,
                    why: format!("system {sender} already sent update {n}"),
                })
            }
            Some(n) if update == n => {}
            _ => {
                // A newer update's first chunk discards its sender's older
                // incomplete one.
                self.newest.insert(sender, update);
                self.discard(|p| p.sender == sender && p.update < update);
            }
        }
        let i = match self
            .pending
            .iter()
            .position(|p| p.sender == sender && p.update == update)
        {
            Some(i) => i,
            None => {
                if self.pending.len() >= MAX_IN_PROGRESS {
                    if let Some(oldest) = (0..self.pending.len()).min_by_key(|&i| {
                        let p = &self.pending[i];
                        (p.update, p.sender)
                    }) {
                        self.pending.swap_remove(oldest);
                        self.counters.superseded += 1;
                    }
                }
                self.pending.push(Pending {
                    sender,
                    update,
                    chunk_count: c.chunk_count,
                    total: c.total_vertices,
                    held_vertices: 0,
                    held: 0,
                    parts: vec![None; c.chunk_count as usize],
                });
                self.pending.len() - 1
            }
        };
        let p = &mut self.pending[i];
        if c.chunk_count != p.chunk_count || c.total_vertices != p.total {
            return Err(Refused::Malformed(format!(
                "chunk {} of update {update} says {} chunks and {} vertices, its first chunk {} and {}",
                c.chunk, c.chunk_count, c.total_vertices, p.chunk_count, p.total
            )));
        }
        let slot = c.chunk as usize;
        if p.parts[slot].is_some() {
            return Err(Refused::Duplicate {
                update,
                chunk: c.chunk,
            });
        }
        if p.held_vertices + part.vertices.len() > p.total as usize {
            return Err(Refused::Malformed(format!(
                "chunk {} of update {update} brings its vertices past the total of {}",
                c.chunk, p.total
            )));
        }
        p.held_vertices += part.vertices.len();
        p.held += 1;
        p.parts[slot] = Some(part);
        if p.held < p.parts.len() {
            return Ok(None);
        }
        let done = self.pending.swap_remove(i);
        let perimeter = assemble(&done).map_err(|why| Refused::Invalid { update, why })?;
        self.applied = Some(update);
        // What is still in progress at or below it could only be stale.
        self.discard(|p| p.update <= update);
        Ok(Some(Perimeter {
            update,
            sender,
            perimeter,
        }))
    }

    fn discard(&mut self, drop: impl Fn(&Pending) -> bool) {
        let before = self.pending.len();
        self.pending.retain(|p| !drop(p));
        self.counters.superseded += (before - self.pending.len()) as u64;
    }
}

/// A chunk's own fields are ones a publisher sends: its vertices.
fn check(c: &FW_PERIMETER_DATA) -> Result<Part, String> {
    if c.chunk_count == 0 {
        return Err("a chunk count of 0".into());
    }
    if c.chunk >= c.chunk_count {
        return Err(format!(
            "chunk {} of {}: the index is not below the count",
            c.chunk, c.chunk_count
        ));
    }
    let n = c.vertex_count as usize;
    if n == 0 || n > CHUNK_VERTICES {
        return Err(format!(
            "chunk {}: {n} vertices, a chunk holds 1 to {CHUNK_VERTICES}",
            c.chunk
        ));
    }
    let total = c.total_vertices as usize;
    if total < c.chunk_count as usize || total > MAX_VERTICES {
        return Err(format!(
            "a total of {total} vertices in {} chunks: from one a chunk to {MAX_VERTICES}",
            c.chunk_count
        ));
    }
    let mut vertices = Vec::with_capacity(n);
    for (i, (&lat, &lon)) in c.lat.iter().zip(&c.lon).take(n).enumerate() {
        if lat.unsigned_abs() > 900_000_000 || lon.unsigned_abs() > 1_800_000_000 {
            return Err(format!(
                "chunk {}, vertex {i}: lat {lat}, lon {lon} degE7 is not a WGS84 position",
                c.chunk
            ));
        }
        vertices.push((lat, lon));
    }
    Ok(Part {
        polygon: c.polygon,
        ring: c.ring,
        vertices,
    })
}

/// The perimeter of a complete update, or why it is not one.
fn assemble(p: &Pending) -> Result<MultiPolygon<f64>, String> {
    if p.held_vertices != p.total as usize {
        return Err(format!(
            "its chunks hold {} vertices, it says {}",
            p.held_vertices, p.total
        ));
    }
    // Polygons of rings of vertices, in chunk order.
    let mut polygons: Vec<Vec<Vec<(i32, i32)>>> = Vec::new();
    for (k, part) in p.parts.iter().enumerate() {
        let Some(part) = part else {
            return Err(format!("chunk {k} is missing"));
        };
        let (pi, ri) = (part.polygon as usize, part.ring as usize);
        let n = polygons.len();
        if pi + 1 == n {
            let rings = &mut polygons[pi];
            if ri + 1 == rings.len() {
                rings[ri].extend_from_slice(&part.vertices);
            } else if ri == rings.len() {
                rings.push(part.vertices.clone());
            } else {
                return Err(format!(
                    "chunk {k} holds ring {ri} of polygon {pi} after ring {}",
                    rings.len() - 1
                ));
            }
        } else if pi == n && ri == 0 {
            polygons.push(vec![part.vertices.clone()]);
        } else {
            return Err(format!(
                "chunk {k} holds ring {ri} of polygon {pi}, after {n} polygons"
            ));
        }
    }
    let mut out = Vec::with_capacity(polygons.len());
    for (pi, rings) in polygons.into_iter().enumerate() {
        let mut lines = Vec::with_capacity(rings.len());
        for (ri, ring) in rings.into_iter().enumerate() {
            let mut distinct = ring.clone();
            distinct.sort_unstable();
            distinct.dedup();
            if distinct.len() < 3 {
                return Err(format!(
                    "polygon {pi}, ring {ri} has {} distinct vertices, a ring needs 3",
                    distinct.len()
                ));
            }
            let mut coords: Vec<Coord<f64>> = ring
                .iter()
                .map(|&(lat, lon)| Coord {
                    x: lon as f64 / 1e7,
                    y: lat as f64 / 1e7,
                })
                .collect();
            coords.push(coords[0]);
            lines.push(LineString::new(coords));
        }
        let exterior = lines.remove(0);
        let polygon = Polygon::new(exterior, lines);
        polygon
            .check_validation()
            .map_err(|e| format!("polygon {pi}: {e}"))?;
        out.push(polygon);
    }
    Ok(MultiPolygon::new(out))
}

#[cfg(test)]
mod tests;
