//! Where a perimeter's polygons are wrong, for the repairs to say: the
//! validation errors of `geo`'s [`Validation`], each placed at a
//! longitude/latitude (where a ring crosses or touches itself, found with
//! `geo`'s sweep of segment intersections).

use geo::line_intersection::LineIntersection;
use geo::sweep::{Cross, Intersections};
use geo::validation::{GeometryIndex, InvalidMultiPolygon, InvalidPolygon, RingRole};
use geo::{
    Area, BooleanOps, Contains, Coord, InteriorPoint, Line, LineString, MultiPolygon, Point,
    Polygon, RemoveRepeatedPoints, Validation,
};

use super::repair::{at, no_area, Feature, Repair, RepairKind};
use super::{Place, Ring};

/// Say what is wrong with the feature's polygons, and where.
pub(super) fn diagnose(f: &Feature, all: &MultiPolygon<f64>, out: &mut Vec<Repair>) {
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

/// A point inside an area (or a corner of it when it has none).
pub(super) fn inside(mp: &MultiPolygon<f64>) -> Coord<f64> {
    mp.interior_point()
        .map(|p| p.0)
        .or_else(|| mp.0.first().and_then(|p| p.exterior().0.first().copied()))
        .unwrap_or_default()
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
