//! The area a perimeter file means, as OGC `make_valid` and a union make
//! it: the rule of docs/model.md ("Fire"), in shapely's terms
//! `unary_union([make_valid(shape(f.geometry), method="linework") for f in features])`.
//!
//! - Within one feature (a Polygon, or a MultiPolygon with all its
//!   members), every ring is linework: each distinct ring counts once (a
//!   ring given twice, from another start or the other way round, is one),
//!   and a point burns when a ray from it crosses that linework an odd
//!   number of times (even-odd). A bow-tie keeps both lobes, a ring that
//!   touches itself keeps each lobe, a loop turned inwards is a hole, a
//!   member inside another member is an unburnt island, two overlapping
//!   members lose their common part (as `make_valid` does), a ring without
//!   area is dropped. Where two rings share a stretch of boundary,
//!   `make_valid` nodes the shared stretch once and may keep more than the
//!   parity does; see docs/model.md.
//! - Features are then merged by union (`geo`'s `unary_union`, `i_overlay`
//!   behind it): a perimeter given twice counts once, consecutive daily
//!   perimeters count their common part once.
//!
//! A feature that `geo`'s [`Validation`] accepts is kept as it is, and so
//! are features that do not overlap: a valid perimeter reads exactly as
//! before. Every repair is returned as a [`Repair`] naming the feature, the
//! polygon and a longitude/latitude where it was made.

use geo::bool_ops::FillRule;
use geo::orient::Direction;
use geo::{
    unary_union, Area, BooleanOps, BoundingRect, Coord, LineString, MultiPolygon, Orient, Polygon,
    RemoveRepeatedPoints, Validation,
};

use super::diagnose::{diagnose, inside};
use super::{Place, Ring};

/// One change the repair made to a perimeter, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct Repair {
    /// The feature and polygon it concerns.
    pub place: Place,
    /// Longitude of the spot, degrees (continued past 180 across the
    /// antimeridian, as the perimeter's are).
    pub lon: f64,
    /// Latitude of the spot, degrees.
    pub lat: f64,
    /// What was wrong and what the repair made of it.
    pub kind: RepairKind,
}

/// What a [`Repair`] mended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RepairKind {
    /// The ring crosses itself: each lobe is kept (even-odd).
    Crosses(Ring),
    /// The ring touches itself at a point or runs back along itself.
    Touches(Ring),
    /// Two rings of the polygon cross or meet along a line.
    RingsMeet(Ring, Ring),
    /// A hole that is not inside its exterior ring.
    HoleOutside(Ring),
    /// A ring of fewer than 3 distinct corners: no area, dropped.
    Collapsed(Ring),
    /// The polygon lies inside polygon `outer` of the same feature: an
    /// unburnt island, a hole of it.
    Island {
        /// The polygon it lies in.
        outer: usize,
    },
    /// The polygon repeats polygon `of` of the same feature: counted once.
    Repeats {
        /// The polygon it repeats.
        of: usize,
    },
    /// The polygon overlaps polygon `other` of the same feature: their
    /// common part is not burning (`make_valid`'s parity).
    Overlaps {
        /// The other polygon.
        other: usize,
    },
    /// The feature overlaps feature `other`: merged by union.
    FeaturesOverlap {
        /// The other feature (None: the file is one feature).
        other: Option<usize>,
    },
}

impl std::fmt::Display for Repair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = format!("[{:.6}, {:.6}]", self.lon, self.lat);
        write!(f, "{}: ", self.place)?;
        match self.kind {
            RepairKind::Crosses(r) => {
                write!(f, "the {r} crosses itself at {at}: each lobe kept")
            }
            RepairKind::Touches(r) => write!(
                f,
                "the {r} touches or runs back along itself at {at}: split there"
            ),
            RepairKind::RingsMeet(a, b) => write!(
                f,
                "the {a} and the {b} cross or meet along a line at {at}: their linework taken even-odd"
            ),
            RepairKind::HoleOutside(r) => write!(
                f,
                "{r} is not inside the exterior ring (at {at}): its linework taken even-odd"
            ),
            RepairKind::Collapsed(r) => {
                write!(f, "the {r} has no area (at {at}): dropped")
            }
            RepairKind::Island { outer } => write!(
                f,
                "lies inside polygon {outer} (at {at}): an unburnt island, a hole of it"
            ),
            RepairKind::Repeats { of } => {
                write!(f, "repeats polygon {of} (at {at}): counted once")
            }
            RepairKind::Overlaps { other } => write!(
                f,
                "overlaps polygon {other} (at {at}): their common part counted unburnt, as make_valid does"
            ),
            RepairKind::FeaturesOverlap { other } => match other {
                Some(o) => write!(f, "overlaps feature {o} (at {at}): merged by union"),
                None => write!(f, "overlaps another feature (at {at}): merged by union"),
            },
        }
    }
}

/// One feature's polygons as read, longitude/latitude degrees.
pub(super) struct Feature {
    /// Its index in the collection (None: the file is one feature).
    pub index: Option<usize>,
    /// Its polygons, each with its index in a MultiPolygon (None: a
    /// Polygon).
    pub polygons: Vec<(Option<usize>, Polygon<f64>)>,
}

/// The union of the features, each made valid, and the repairs made.
pub(super) fn repair(features: &[Feature]) -> (MultiPolygon<f64>, Vec<Repair>) {
    let mut repairs = Vec::new();
    let mut areas: Vec<(Option<usize>, MultiPolygon<f64>)> = Vec::new();
    for f in features {
        for (polygon, p) in &f.polygons {
            if no_area(p) {
                let place = Place {
                    feature: f.index,
                    polygon: *polygon,
                };
                let c = p.exterior().0.first().copied().unwrap_or_default();
                repairs.push(at(place, c, RepairKind::Collapsed(Ring::Exterior)));
            }
        }
        let all = MultiPolygon::new(f.polygons.iter().map(|(_, p)| p.clone()).collect());
        let area = if all.is_valid() {
            // Valid, but a polygon of no area (its corners in a line) is
            // no ground: left out.
            MultiPolygon::new(
                all.0
                    .into_iter()
                    .filter(|p| p.unsigned_area() > 0.0)
                    .collect(),
            )
        } else {
            diagnose(f, &all, &mut repairs);
            parity(&all)
        };
        if area.unsigned_area() > 0.0 {
            areas.push((f.index, area));
        }
    }
    let mut overlap = false;
    for i in 1..areas.len() {
        for j in 0..i {
            let (a, b) = (&areas[i], &areas[j]);
            if !boxes_meet(&a.1, &b.1) {
                continue;
            }
            let common = a.1.intersection(&b.1);
            if common.unsigned_area() > 0.0 {
                overlap = true;
                repairs.push(at(
                    Place {
                        feature: a.0,
                        polygon: None,
                    },
                    inside(&common),
                    RepairKind::FeaturesOverlap { other: b.0 },
                ));
            }
        }
    }
    let union = if overlap {
        let oriented: Vec<MultiPolygon<f64>> = areas
            .iter()
            .map(|(_, a)| a.orient(Direction::Default))
            .collect();
        unary_union(oriented.iter())
    } else {
        MultiPolygon::new(areas.into_iter().flat_map(|(_, a)| a.0).collect())
    };
    (union, repairs)
}

/// True when the polygon covers no ground even once repaired (its corners
/// in a line); a bow-tie's signed area may be 0 too, but it has lobes.
pub(super) fn no_area(p: &Polygon<f64>) -> bool {
    p.unsigned_area() == 0.0 && parity(&MultiPolygon::new(vec![p.clone()])).0.is_empty()
}

/// The even-odd area of the distinct rings of `mp` (make_valid's
/// linework rule where no two rings share a stretch).
fn parity(mp: &MultiPolygon<f64>) -> MultiPolygon<f64> {
    let mut seen = std::collections::HashSet::new();
    let mut rings = Vec::new();
    for ring in mp
        .iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
    {
        let key = canonical(ring);
        if key.len() >= 3 && seen.insert(key) {
            rings.push(Polygon::new(ring.clone(), vec![]));
        }
    }
    MultiPolygon::new(rings).union_with_fill_rule(&MultiPolygon::new(vec![]), FillRule::EvenOdd)
}

/// A ring's corners from its least one, in the direction whose second
/// corner is the lesser: equal for the same ring from any start, either way
/// round.
fn canonical(ring: &LineString<f64>) -> Vec<(u64, u64)> {
    let mut c: Vec<Coord<f64>> = ring.remove_repeated_points().0;
    if c.len() > 1 && c.first() == c.last() {
        c.pop();
    }
    let key = |c: &Coord<f64>| (c.x.to_bits(), c.y.to_bits());
    let order = |a: &Coord<f64>, b: &Coord<f64>| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y));
    let Some(start) = (0..c.len()).min_by(|&a, &b| order(&c[a], &c[b])) else {
        return Vec::new();
    };
    c.rotate_left(start);
    if c.len() > 2 && order(&c[c.len() - 1], &c[1]).is_lt() {
        c[1..].reverse();
    }
    c.iter().map(key).collect()
}

pub(super) fn at(place: Place, c: Coord<f64>, kind: RepairKind) -> Repair {
    Repair {
        place,
        lon: c.x,
        lat: c.y,
        kind,
    }
}

fn boxes_meet(a: &MultiPolygon<f64>, b: &MultiPolygon<f64>) -> bool {
    match (a.bounding_rect(), b.bounding_rect()) {
        (Some(a), Some(b)) => {
            a.min().x <= b.max().x
                && b.min().x <= a.max().x
                && a.min().y <= b.max().y
                && b.min().y <= a.max().y
        }
        _ => false,
    }
}
