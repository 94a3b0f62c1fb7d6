//! The operator of a simulated mission: perimeters pushed as
//! `firewatch perimeter` pushes them (simplified to fit FW_PERIMETER if
//! need be), one after the other, each a
//! [`Delivery`] (paced within `network.operator_share`, resent until
//! every live drone holds it or [`PUSH_DEADLINE_S`] passed) from system
//! [`OPERATOR_SYSID`] on the world's medium, in virtual time.

use std::collections::VecDeque;

use geo::MultiPolygon;
use serde::Serialize;

use crate::link::perimeter::delivery::{Delivery, Pacing, Report};
use crate::link::perimeter::Publisher;
use crate::link::signing::{Key, Timestamp};

/// The system id (and medium node) of the simulated operator's ground
/// station: not a drone's, not the mapping flights' (255).
pub const OPERATOR_SYSID: u8 = 254;

/// How long a push may take before the operator gives up, simulated s
/// (`firewatch perimeter`'s default `--deadline`).
pub const PUSH_DEADLINE_S: f64 = 120.0;

/// The first update number the operator pushes (above any the growing
/// fire reaches).
const FIRST_UPDATE: u32 = 1_000_000;

/// One push as it ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PushRecord {
    /// When it started, simulated seconds.
    pub at_s: f64,
    /// Its update number.
    pub update: u32,
    /// Polygons of the perimeter.
    pub polygons: usize,
    /// Its vertices (closing vertices not counted).
    pub vertices: usize,
    /// Its chunks.
    pub chunks: usize,
    /// System ids that held it at the end.
    pub held_by: Vec<u8>,
    /// Live drones that did not.
    pub not_held_by: Vec<u8>,
    /// Seconds from its start until every live drone held it.
    pub all_held_after_s: Option<f64>,
    /// Rounds of chunks sent.
    pub rounds: u32,
    /// Frames sent.
    pub frames: u64,
    /// Bytes sent.
    pub bytes: u64,
}

/// A push that cannot start or go on.
#[derive(Debug, thiserror::Error)]
pub enum PushError {
    /// Its perimeter cannot be simplified to fit FW_PERIMETER.
    #[error("perimeter push at {at_s} s: {error}")]
    Fit {
        /// When it was due.
        at_s: f64,
        /// Why.
        error: crate::link::perimeter::fit::FitError,
    },
    /// Its chunks cannot be made or signed.
    #[error("perimeter push at {at_s} s: {error}")]
    Publish {
        /// When it was due.
        at_s: f64,
        /// Why.
        error: crate::link::perimeter::PublishError,
    },
}

/// The operator's pushes.
pub struct Operator {
    key: Key,
    pacing: Pacing,
    due: VecDeque<(f64, MultiPolygon<f64>)>,
    active: Option<(f64, usize, usize, Delivery)>,
    update: u32,
    /// The pushes that ended.
    pub records: Vec<PushRecord>,
}

impl Operator {
    /// An operator signing with `key`, paced by `pacing`.
    pub fn new(key: Key, pacing: Pacing) -> Operator {
        Operator {
            key,
            pacing,
            due: VecDeque::new(),
            active: None,
            update: FIRST_UPDATE,
            records: Vec::new(),
        }
    }

    /// Push `perimeter` (longitude/latitude degrees) at `at_s` (after the
    /// ones before it ended).
    pub fn push(&mut self, at_s: f64, perimeter: MultiPolygon<f64>) {
        let i = self.due.partition_point(|d| d.0 <= at_s);
        self.due.insert(i, (at_s, perimeter));
    }

    /// True while a push is on, or one is due.
    pub fn busy(&self) -> bool {
        self.active.is_some() || !self.due.is_empty()
    }

    /// When it next needs a look, from `now`.
    pub fn poll_timeout(&self, now: f64) -> Option<f64> {
        match &self.active {
            Some((.., d)) => Some(d.poll_timeout(now)),
            None => self.due.front().map(|d| d.0),
        }
    }

    /// At `now` (signing timestamp `ts`): start what is due, end what is
    /// done; the frames to put on the air.
    pub fn poll(&mut self, now: f64, ts: Timestamp) -> Result<Vec<Vec<u8>>, PushError> {
        if self.active.is_none() {
            if let Some((at_s, p)) = self.due.front().filter(|d| d.0 <= now).cloned() {
                self.due.pop_front();
                self.update += 1;
                let publisher =
                    Publisher::new(self.key.clone(), OPERATOR_SYSID).expect("a system id above 0");
                let p = crate::link::perimeter::fit::fit(&p, crate::link::perimeter::MAX_VERTICES)
                    .map_err(|error| PushError::Fit { at_s, error })?
                    .perimeter;
                let chunks = publisher
                    .chunks(self.update, &p)
                    .map_err(|error| PushError::Publish { at_s, error })?;
                let vertices = chunks.iter().map(|c| c.vertex_count as usize).sum();
                let d = Delivery::new(
                    publisher,
                    self.key.clone(),
                    chunks,
                    self.pacing,
                    now,
                    PUSH_DEADLINE_S,
                );
                self.active = Some((at_s, p.0.len(), vertices, d));
            }
        }
        let mut out = Vec::new();
        let Some((at_s, polygons, vertices, d)) = self.active.as_mut() else {
            return Ok(out);
        };
        while let Some(f) = d.poll_transmit(now, ts).map_err(|e| PushError::Publish {
            at_s: *at_s,
            error: e.into(),
        })? {
            out.push(f);
        }
        if d.finished(now) {
            let r = d.report(now);
            self.records.push(record(*at_s, *polygons, *vertices, &r));
            self.active = None;
        }
        Ok(out)
    }

    /// A datagram the operator's station heard at `now`.
    pub fn hear(&mut self, datagram: &[u8], now: f64, ts: Timestamp) {
        if let Some((.., d)) = self.active.as_mut() {
            d.handle_datagram(datagram, now, ts);
        }
    }
}

fn record(at_s: f64, polygons: usize, vertices: usize, r: &Report) -> PushRecord {
    PushRecord {
        at_s,
        update: r.update,
        polygons,
        vertices,
        chunks: r.chunks,
        held_by: r.holders.clone(),
        not_held_by: r.missing.clone(),
        all_held_after_s: r.all_held_after_s,
        rounds: r.rounds,
        frames: r.frames,
        bytes: r.bytes,
    }
}

/// `p` with its exteriors cut into `vertices` vertices in all (each edge
/// into as many pieces as its share of the length asks; the same shape),
/// or `p` itself when it has as many already.
pub fn densified(p: &MultiPolygon<f64>, vertices: usize) -> MultiPolygon<f64> {
    use geo::{Euclidean, Length, LineString, Polygon};
    let (have, _) = crate::link::perimeter::fit::size(p);
    if vertices <= have {
        return p.clone();
    }
    let extra = vertices - have;
    let edges: Vec<f64> =
        p.0.iter()
            .flat_map(|q| q.exterior().lines())
            .map(|l| Euclidean.length(&l))
            .collect();
    let total: f64 = edges.iter().sum();
    let mut polygons = Vec::with_capacity(p.0.len());
    let (mut added, mut k, mut upto) = (0, 0, 0.0);
    for q in &p.0 {
        let mut ring = Vec::new();
        for line in q.exterior().lines() {
            upto += edges[k];
            k += 1;
            // Pieces by cumulative length, so that they add up to `extra`.
            let due = if k == edges.len() {
                extra
            } else {
                ((upto / total.max(f64::MIN_POSITIVE)) * extra as f64).floor() as usize
            };
            let n = due.saturating_sub(added);
            added += n;
            for i in 0..=n {
                let f = i as f64 / (n + 1) as f64;
                ring.push((
                    line.start.x + (line.end.x - line.start.x) * f,
                    line.start.y + (line.end.y - line.start.y) * f,
                ));
            }
        }
        polygons.push(Polygon::new(LineString::from(ring), q.interiors().to_vec()));
    }
    MultiPolygon::new(polygons)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{polygon, Area};

    #[test]
    fn a_densified_fire_has_the_vertices_asked_and_its_shape() {
        let p = MultiPolygon::new(vec![polygon![
            (x: -111.70, y: 35.10),
            (x: -111.60, y: 35.10),
            (x: -111.60, y: 35.20),
            (x: -111.70, y: 35.20),
        ]]);
        let d = densified(&p, 1000);
        assert_eq!(crate::link::perimeter::fit::size(&d).0, 1000);
        assert!((d.unsigned_area() - p.unsigned_area()).abs() < 1e-12);
        assert_eq!(densified(&p, 3), p);
    }
}
