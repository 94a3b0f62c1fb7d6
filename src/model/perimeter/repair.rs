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
use geo::line_intersection::LineIntersection;
use geo::orient::Direction;
use geo::sweep::{Cross, Intersections};
use geo::validation::{GeometryIndex, InvalidMultiPolygon, InvalidPolygon, RingRole};
use geo::{
    unary_union, Area, BooleanOps, BoundingRect, Contains, Coord, InteriorPoint, Line, LineString,
    MultiPolygon, Orient, Point, Polygon, RemoveRepeatedPoints, Validation,
};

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
fn no_area(p: &Polygon<f64>) -> bool {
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

/// Say what is wrong with the feature's polygons, and where.
fn diagnose(f: &Feature, all: &MultiPolygon<f64>, out: &mut Vec<Repair>) {
    for (polygon, p) in &f.polygons {
        let place = Place {
            feature: f.index,
            polygon: *polygon,
        };
        for e in p.validation_errors() {
            match e {
                // A polygon of no area is told once, by `repair`.
                InvalidPolygon::TooFewPointsInRing(RingRole::Exterior) if no_area(p) => {}
                InvalidPolygon::TooFewPointsInRing(r) => {
                    let c = ring_of(p, r).0.first().copied().unwrap_or_default();
                    out.push(at(place, c, RepairKind::Collapsed(role(r))));
                }
                InvalidPolygon::SelfIntersection(r) => {
                    for (c, proper) in self_meetings(ring_of(p, r)) {
                        let kind = if proper {
                            RepairKind::Crosses(role(r))
                        } else {
                            RepairKind::Touches(role(r))
                        };
                        out.push(at(place, c, kind));
                    }
                }
                InvalidPolygon::InteriorRingNotContainedInExteriorRing(r) => {
                    let shell = Polygon::new(p.exterior().clone(), vec![]);
                    let hole = ring_of(p, r);
                    let c = hole
                        .0
                        .iter()
                        .find(|c| !shell.contains(&Point::from(**c)))
                        .or(hole.0.first())
                        .copied()
                        .unwrap_or_default();
                    out.push(at(place, c, RepairKind::HoleOutside(role(r))));
                }
                InvalidPolygon::IntersectingRingsOnALine(a, b)
                | InvalidPolygon::IntersectingRingsOnAnArea(a, b) => {
                    let c = first_meeting(ring_of(p, a), ring_of(p, b))
                        .unwrap_or_else(|| ring_of(p, b).0.first().copied().unwrap_or_default());
                    out.push(at(place, c, RepairKind::RingsMeet(role(a), role(b))));
                }
                // Checked when read: every coordinate is finite.
                InvalidPolygon::NonFiniteCoord(..) => {}
            }
        }
    }
    if f.polygons.len() < 2 {
        return;
    }
    for e in all.validation_errors() {
        // Invalid members are told above; members that touch along a line
        // merge without changing the area.
        let InvalidMultiPolygon::ElementsOverlaps(GeometryIndex(i), GeometryIndex(j)) = e else {
            continue;
        };
        let (i, j) = (i.min(j), i.max(j));
        let (a, b) = (&f.polygons[i].1, &f.polygons[j].1);
        let common = a.intersection(b);
        let (c, ca, cb) = (common.unsigned_area(), a.unsigned_area(), b.unsigned_area());
        // The overlay rounds to its grid: equal within a millionth.
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-6 * y.abs();
        let name = |k: usize| f.polygons[k].0.unwrap_or(k);
        let (who, kind) = if near(c, ca) && near(c, cb) {
            (j, RepairKind::Repeats { of: name(i) })
        } else if near(c, cb) {
            (j, RepairKind::Island { outer: name(i) })
        } else if near(c, ca) {
            (i, RepairKind::Island { outer: name(j) })
        } else {
            (j, RepairKind::Overlaps { other: name(i) })
        };
        let place = Place {
            feature: f.index,
            polygon: f.polygons[who].0,
        };
        out.push(at(place, inside(&common), kind));
    }
}

fn at(place: Place, c: Coord<f64>, kind: RepairKind) -> Repair {
    Repair {
        place,
        lon: c.x,
        lat: c.y,
        kind,
    }
}

/// A point inside an area (or a corner of it when it has none).
fn inside(mp: &MultiPolygon<f64>) -> Coord<f64> {
    mp.interior_point()
        .map(|p| p.0)
        .or_else(|| mp.0.first().and_then(|p| p.exterior().0.first().copied()))
        .unwrap_or_default()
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

fn role(r: RingRole) -> Ring {
    match r {
        RingRole::Exterior => Ring::Exterior,
        RingRole::Interior(k) => Ring::Hole(k),
    }
}

fn ring_of(p: &Polygon<f64>, r: RingRole) -> &LineString<f64> {
    match r {
        RingRole::Exterior => p.exterior(),
        RingRole::Interior(k) => &p.interiors()[k],
    }
}

/// A segment of a ring, with its place in the ring (or its ring's tag).
#[derive(Debug, Clone)]
struct Seg {
    index: usize,
    line: Line<f64>,
}

impl Cross for Seg {
    type Scalar = f64;

    fn line(&self) -> Line<f64> {
        self.line
    }
}

/// Where a ring meets itself other than at the corners its consecutive
/// sides share: each point once, with whether the sides cross there.
fn self_meetings(ring: &LineString<f64>) -> Vec<(Coord<f64>, bool)> {
    let ring = ring.remove_repeated_points();
    let segs: Vec<Seg> = ring
        .lines()
        .enumerate()
        .map(|(index, line)| Seg { index, line })
        .collect();
    let n = segs.len();
    let mut out: Vec<(Coord<f64>, bool)> = Vec::new();
    for (a, b, x) in Intersections::from_iter(segs) {
        let (i, j) = (a.index.min(b.index), a.index.max(b.index));
        let next = j == i + 1 || (i == 0 && j + 1 == n);
        let (c, proper) = match x {
            LineIntersection::SinglePoint { .. } if next => continue,
            LineIntersection::SinglePoint {
                intersection,
                is_proper,
            } => (intersection, is_proper),
            LineIntersection::Collinear { intersection } => (intersection.start, false),
        };
        if !out.iter().any(|(o, _)| *o == c) {
            out.push((c, proper));
        }
    }
    out
}

/// A point where two rings meet.
fn first_meeting(a: &LineString<f64>, b: &LineString<f64>) -> Option<Coord<f64>> {
    let segs = a
        .lines()
        .map(|line| Seg { index: 0, line })
        .chain(b.lines().map(|line| Seg { index: 1, line }));
    Intersections::from_iter(segs)
        .find(|(s, t, _)| s.index != t.index)
        .map(|(_, _, x)| match x {
            LineIntersection::SinglePoint { intersection, .. } => intersection,
            LineIntersection::Collinear { intersection } => intersection.start,
        })
}
