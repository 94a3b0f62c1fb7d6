//! The defects real perimeter feeds have, each behind its own switch:
//! unburnt islands as holes, or as separate polygons laid inside the main
//! one, spot fires, a duplicate or an earlier, smaller second report of
//! the same fire, slivers along the edge, a ring that touches itself at
//! a vertex, and 3D positions. The geometry is in local metres; the
//! writer turns it into GeoJSON.

use std::collections::BTreeMap;

use geo::{
    Area, Centroid, Contains, Coord, Distance, Euclidean, LineString, Point, Polygon, Validation,
};
use rand::{Rng, RngExt};

use crate::model::geometry::Vec2;

/// One kind of defect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Defect {
    /// Unburnt islands as holes of the main polygon.
    Holes,
    /// Unburnt islands as separate polygons inside the main one (a reader
    /// that adds the polygons up counts them burnt, twice).
    Islands,
    /// Small separate polygons outside the main one.
    SpotFires,
    /// The same perimeter again, as a second feature.
    Duplicate,
    /// An earlier, smaller perimeter of the same fire, as a second feature.
    EarlierReport,
    /// Thin polygons along the edge (0.3 to 3 m wide), as an overlay of
    /// two mappings leaves them.
    Slivers,
    /// The main exterior ring touches itself at a vertex (an "inverted
    /// hole": the ring runs into the fire and back to the same vertex).
    SelfTouching,
    /// Positions of three numbers, `[lon, lat, alt]`.
    ThreeD,
}

impl Defect {
    /// Every kind, in the order the generator applies them.
    pub const ALL: [Defect; 8] = [
        Defect::Holes,
        Defect::Islands,
        Defect::SpotFires,
        Defect::Slivers,
        Defect::SelfTouching,
        Defect::Duplicate,
        Defect::EarlierReport,
        Defect::ThreeD,
    ];

    /// The kinds today's perimeter reader refuses
    /// (`crate::model::perimeter` checks each polygon: a self-touching
    /// ring is not a valid polygon); an incident without them loads.
    pub const REFUSED_BY_THE_READER: [Defect; 1] = [Defect::SelfTouching];

    /// Its name on the command line and in `campaign.json`.
    pub fn name(self) -> &'static str {
        match self {
            Defect::Holes => "holes",
            Defect::Islands => "islands",
            Defect::SpotFires => "spot-fires",
            Defect::Duplicate => "duplicate",
            Defect::EarlierReport => "earlier-report",
            Defect::Slivers => "slivers",
            Defect::SelfTouching => "self-touching",
            Defect::ThreeD => "3d",
        }
    }

    /// The chance an incident has it, when it is drawn.
    pub fn probability(self) -> f64 {
        match self {
            Defect::Holes => 0.4,
            Defect::Islands => 0.2,
            Defect::SpotFires => 0.4,
            Defect::Duplicate => 0.15,
            Defect::EarlierReport => 0.15,
            Defect::Slivers => 0.25,
            Defect::SelfTouching => 0.2,
            Defect::ThreeD => 0.3,
        }
    }

    fn index(self) -> usize {
        Defect::ALL.iter().position(|d| *d == self).unwrap_or(0)
    }
}

/// How the generator treats one kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Draw {
    /// Never.
    Off,
    /// With the kind's [`Defect::probability`].
    Drawn,
    /// In every incident.
    Always,
}

/// The switch of every kind.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Defects {
    draws: [Draw; 8],
}

impl Default for Defects {
    /// Every kind drawn.
    fn default() -> Defects {
        Defects::all()
    }
}

impl Defects {
    /// Every kind drawn with its probability (the campaign's default).
    pub fn all() -> Defects {
        Defects {
            draws: [Draw::Drawn; 8],
        }
    }

    /// No defect: one clean polygon per incident (besides what the fire
    /// model gives: it may leave holes and separate polygons itself).
    pub fn none() -> Defects {
        Defects {
            draws: [Draw::Off; 8],
        }
    }

    /// Every kind drawn but those the perimeter reader refuses today
    /// ([`Defect::REFUSED_BY_THE_READER`]).
    pub fn loadable() -> Defects {
        Defect::REFUSED_BY_THE_READER
            .iter()
            .fold(Defects::all(), |d, k| d.with(*k, Draw::Off))
    }

    /// The same with `kind` drawn as `draw` says.
    pub fn with(mut self, kind: Defect, draw: Draw) -> Defects {
        self.draws[kind.index()] = draw;
        self
    }

    /// How `kind` is drawn.
    pub fn draw(&self, kind: Defect) -> Draw {
        self.draws[kind.index()]
    }

    /// `all`, `none`, or a comma-separated list of kinds (drawn) where
    /// `all` and `-KIND` (not drawn) may appear: `all,-self-touching`.
    pub fn parse(s: &str) -> Result<Defects, String> {
        let mut d = Defects::none();
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            match part {
                "all" => d = Defects::all(),
                "none" => d = Defects::none(),
                _ => {
                    let (name, draw) = match part.strip_prefix('-') {
                        Some(n) => (n, Draw::Off),
                        None => (part, Draw::Drawn),
                    };
                    let kind = Defect::ALL
                        .into_iter()
                        .find(|k| k.name() == name)
                        .ok_or_else(|| {
                            let names: Vec<&str> = Defect::ALL.iter().map(|k| k.name()).collect();
                            format!(
                                "{s}: unknown defect `{name}`; expected all, none or a comma-separated list of {} (a leading - leaves one out)",
                                names.join(", ")
                            )
                        })?;
                    d = d.with(kind, draw);
                }
            }
        }
        Ok(d)
    }

    /// The spec [`Defects::parse`] reads back (`all` for the default).
    pub fn spec(&self) -> String {
        if *self == Defects::all() {
            return "all".into();
        }
        if *self == Defects::none() {
            return "none".into();
        }
        let on: Vec<&str> = Defect::ALL
            .iter()
            .filter(|k| self.draw(**k) != Draw::Off)
            .map(|k| k.name())
            .collect();
        on.join(",")
    }
}

/// A perimeter report: its features, each a list of polygons (local
/// metres; a self-touching ring is no valid polygon, on purpose).
#[derive(Debug, Clone)]
pub struct Report {
    /// The features, the main one first.
    pub features: Vec<Vec<Polygon<f64>>>,
    /// Positions carry an altitude.
    pub three_d: bool,
    /// The kinds applied, and how many of each.
    pub applied: BTreeMap<&'static str, usize>,
}

/// The report of a fire whose front is `zone` (and earlier `earlier`),
/// with the defects `defects` draws; `rng_of(kind)` gives each kind its
/// own generator (switching one kind leaves the others' draws alone).
pub fn apply<R: Rng>(
    zone: &[Polygon<f64>],
    earlier: &[Polygon<f64>],
    defects: &Defects,
    mut rng_of: impl FnMut(Defect) -> R,
) -> Report {
    let mut main = zone.to_vec();
    // The largest polygon is the main fire.
    let m = (0..main.len())
        .max_by(|&a, &b| main[a].unsigned_area().total_cmp(&main[b].unsigned_area()))
        .unwrap_or(0);
    let mut r = Report {
        features: Vec::new(),
        three_d: false,
        applied: BTreeMap::new(),
    };
    let r_eq = (main[m].unsigned_area() / std::f64::consts::PI).sqrt();
    for kind in Defect::ALL {
        let mut rng = rng_of(kind);
        let on = match defects.draw(kind) {
            Draw::Off => false,
            Draw::Always => true,
            Draw::Drawn => rng.random_bool(kind.probability()),
        };
        if !on {
            continue;
        }
        let n = match kind {
            Defect::Holes | Defect::Islands => {
                let count = rng.random_range(1..=4);
                let mut placed = 0;
                for _ in 0..count {
                    let r = rng.random_range(15.0..(0.06 * r_eq).clamp(20.0, 200.0));
                    let Some(c) = inside(&main[m], &mut rng, 1.6 * r, &main) else {
                        continue;
                    };
                    placed += 1;
                    if kind == Defect::Holes {
                        main[m].interiors_push(blob(c, r, &mut rng, false));
                    } else {
                        main.push(Polygon::new(blob(c, r, &mut rng, true), vec![]));
                    }
                }
                placed
            }
            Defect::SpotFires => {
                let count = rng.random_range(1..=4);
                let mut placed = 0;
                for _ in 0..count {
                    let r = rng.random_range(10.0..150.0);
                    let Some(c) = outside(&main, &mut rng, r) else {
                        continue;
                    };
                    main.push(Polygon::new(blob(c, r, &mut rng, true), vec![]));
                    placed += 1;
                }
                placed
            }
            Defect::Slivers => {
                let count = rng.random_range(1..=3);
                let mut placed = 0;
                for _ in 0..count {
                    if let Some(s) = sliver(&main[m], &mut rng) {
                        main.push(s);
                        placed += 1;
                    }
                }
                placed
            }
            Defect::SelfTouching => match self_touching(&main[m], &mut rng) {
                Some(p) => {
                    main[m] = p;
                    1
                }
                None => 0,
            },
            Defect::Duplicate | Defect::EarlierReport | Defect::ThreeD => 1,
        };
        if n > 0 {
            r.applied.insert(kind.name(), n);
        }
    }
    r.features.push(main);
    if r.applied.contains_key(Defect::Duplicate.name()) {
        let again = r.features[0].clone();
        r.features.push(again);
    }
    if r.applied.contains_key(Defect::EarlierReport.name()) {
        r.features.push(earlier.to_vec());
    }
    r.three_d = r.applied.contains_key(Defect::ThreeD.name());
    r
}

/// A ragged ring of about radius `r` around `c` (at most 1.3 `r` from
/// it), counter-clockwise or clockwise.
fn blob<R: Rng>(c: Vec2, r: f64, rng: &mut R, ccw: bool) -> LineString<f64> {
    let n = rng.random_range(8..=16);
    let mut pts: Vec<Coord<f64>> = (0..n)
        .map(|i| {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            let p = c + Vec2::new(a.cos(), a.sin()) * r * rng.random_range(0.7..1.3);
            Coord { x: p.x, y: p.y }
        })
        .collect();
    if !ccw {
        pts.reverse();
    }
    pts.push(pts[0]);
    LineString::new(pts)
}

/// A point inside `p` (not in a hole) at least `margin` from each of its
/// rings and from every polygon of `others` but `p` itself.
fn inside<R: Rng>(
    p: &Polygon<f64>,
    rng: &mut R,
    margin: f64,
    others: &[Polygon<f64>],
) -> Option<Vec2> {
    let (lo, hi) = bounds(p.exterior());
    for _ in 0..200 {
        let c = Vec2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y));
        let pt = Point::new(c.x, c.y);
        if !p.contains(&pt) {
            continue;
        }
        let clear = std::iter::once(p.exterior())
            .chain(p.interiors())
            .all(|ring| Euclidean.distance(&pt, ring) >= margin);
        // Other polygons (islands placed before) must be clear too.
        let apart = others
            .iter()
            .filter(|o| *o != p)
            .all(|o| Euclidean.distance(&pt, o) >= margin);
        if clear && apart {
            return Some(c);
        }
    }
    None
}

/// The centre of a spot fire of radius `r`: 50 m to 1.5 km beyond the
/// front, clear of every polygon.
fn outside<R: Rng>(polygons: &[Polygon<f64>], rng: &mut R, r: f64) -> Option<Vec2> {
    let main = &polygons[0];
    let centroid = main.centroid().map(|c| Vec2::new(c.x(), c.y()))?;
    let ring = &main.exterior().0;
    for _ in 0..50 {
        let v = ring[rng.random_range(0..ring.len())];
        let v = Vec2::new(v.x, v.y);
        let dir = (v - centroid).try_normalize(1e-9)?;
        let c = v + dir * (rng.random_range(50.0..1500.0) + 1.5 * r);
        let pt = Point::new(c.x, c.y);
        if polygons
            .iter()
            .all(|p| Euclidean.distance(&pt, p) >= 1.5 * r + 20.0)
        {
            return Some(c);
        }
    }
    None
}

/// A thin polygon 0.3 to 3 m wide along 50 to 600 m of `p`'s edge,
/// outside it: the band between the edge and a line just beyond.
fn sliver<R: Rng>(p: &Polygon<f64>, rng: &mut R) -> Option<Polygon<f64>> {
    let c = &p.exterior().0;
    let n = c.len().saturating_sub(1);
    if n < 4 {
        return None;
    }
    let pts: Vec<Vec2> = c[..n].iter().map(|c| Vec2::new(c.x, c.y)).collect();
    for _ in 0..10 {
        let width = rng.random_range(0.3..3.0);
        let want = rng.random_range(50.0..600.0);
        let start = rng.random_range(0..n);
        let mut path = vec![start];
        let mut length = 0.0;
        while length < want && path.len() < n / 2 {
            let i = *path.last().unwrap_or(&start);
            length += (pts[(i + 1) % n] - pts[i]).norm();
            path.push((i + 1) % n);
        }
        if path.len() < 3 {
            continue;
        }
        let normal = |i: usize| {
            let t = pts[(i + 1) % n] - pts[(i + n - 1) % n];
            Vec2::new(t.y, -t.x).try_normalize(1e-12)
        };
        let mut ring: Vec<Coord<f64>> = path
            .iter()
            .map(|&i| Coord {
                x: pts[i].x,
                y: pts[i].y,
            })
            .collect();
        let mut ok = true;
        for &i in path.iter().rev() {
            let Some(nrm) = normal(i) else {
                ok = false;
                break;
            };
            let q = pts[i] + nrm * width;
            ring.push(Coord { x: q.x, y: q.y });
        }
        if !ok {
            continue;
        }
        ring.push(ring[0]);
        // Forward along the edge, back outside it: clockwise; turn it.
        ring.reverse();
        let s = Polygon::new(LineString::new(ring), vec![]);
        if s.is_valid() {
            return Some(s);
        }
    }
    None
}

/// `p` with its exterior ring run into the fire at one vertex and back
/// to it (a triangle left out): the ring touches itself at that vertex.
fn self_touching<R: Rng>(p: &Polygon<f64>, rng: &mut R) -> Option<Polygon<f64>> {
    let c = &p.exterior().0;
    let n = c.len().saturating_sub(1);
    if n < 4 {
        return None;
    }
    let pts: Vec<Vec2> = c[..n].iter().map(|c| Vec2::new(c.x, c.y)).collect();
    for _ in 0..50 {
        let i = rng.random_range(0..n);
        let Some(t) = (pts[(i + 1) % n] - pts[(i + n - 1) % n]).try_normalize(1e-12) else {
            continue;
        };
        // Counter-clockwise: the fire is to the left.
        let inward = Vec2::new(-t.y, t.x);
        let d = rng.random_range(10.0..60.0);
        let w = d * rng.random_range(0.4..0.8);
        let a = pts[i] + inward * d - t * w;
        let b = pts[i] + inward * d + t * w;
        // The triangle, its tip moved off the vertex, must lie inside the
        // fire, clear of every ring: the loop then only touches at it.
        let tip = pts[i] + inward * (0.05 * d);
        let tri = LineString::new(
            [tip, a, b, tip]
                .iter()
                .map(|v| Coord { x: v.x, y: v.y })
                .collect(),
        );
        let inside = p.contains(&Point::new(a.x, a.y)) && p.contains(&Point::new(b.x, b.y));
        let clear = std::iter::once(p.exterior())
            .chain(p.interiors())
            .all(|ring| Euclidean.distance(&tri, ring) > 0.02 * d);
        if !(inside && clear) {
            continue;
        }
        let mut ring: Vec<Coord<f64>> = Vec::with_capacity(n + 4);
        for (k, v) in pts.iter().enumerate() {
            ring.push(Coord { x: v.x, y: v.y });
            if k == i {
                // P -> A -> B -> P: clockwise, a hole inside the ring.
                ring.push(Coord { x: a.x, y: a.y });
                ring.push(Coord { x: b.x, y: b.y });
                ring.push(Coord { x: v.x, y: v.y });
            }
        }
        ring.push(ring[0]);
        return Some(Polygon::new(LineString::new(ring), p.interiors().to_vec()));
    }
    None
}

fn bounds(l: &LineString<f64>) -> (Vec2, Vec2) {
    l.0.iter().fold(
        (
            Vec2::new(f64::INFINITY, f64::INFINITY),
            Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        ),
        |(lo, hi), c| (lo.inf(&Vec2::new(c.x, c.y)), hi.sup(&Vec2::new(c.x, c.y))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_defect_spec_reads_back() {
        assert_eq!(Defects::parse("all").unwrap(), Defects::all());
        assert_eq!(Defects::parse("none").unwrap(), Defects::none());
        assert_eq!(
            Defects::parse("all,-self-touching").unwrap(),
            Defects::loadable()
        );
        let d = Defects::parse("holes,3d").unwrap();
        assert_eq!(d.draw(Defect::Holes), Draw::Drawn);
        assert_eq!(d.draw(Defect::Islands), Draw::Off);
        assert_eq!(Defects::parse(&d.spec()).unwrap(), d);
        assert_eq!(
            Defects::parse(&Defects::loadable().spec()).unwrap(),
            Defects::loadable()
        );
        let e = Defects::parse("holes,bubbles").unwrap_err();
        assert!(e.contains("unknown defect `bubbles`"), "{e}");
    }
}
