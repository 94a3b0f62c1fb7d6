//! The fire zone: the burning area in the field's local frame, either a
//! random non-convex polygon drawn from the mission's seed (the paper's
//! scenarios) or an incident's reported perimeter (one polygon or several,
//! spot fires, with holes for unburnt islands), and how much of a coalition
//! zone (a disc) lies over it.

use geo::{Area, BooleanOps, Contains, Coord, LineString, MultiPolygon, Point, Polygon};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::geometry::{from_bearing, GeoOrigin, Vec2};

/// Segments used to draw a disc as a polygon (area error below 0.2 %).
pub const DISC_SEGMENTS: usize = 96;

/// A fire zone in the local frame (east/north metres).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FireZone {
    /// The burning area: its polygons, exterior rings counter-clockwise.
    pub area: MultiPolygon<f64>,
}

impl FireZone {
    /// Draw a star-shaped, non-convex fire of `n` vertices around a random
    /// centre that keeps the whole fire inside a field of side `field`.
    pub fn random<R: Rng + ?Sized>(
        rng: &mut R,
        field: f64,
        n: usize,
        mean_radius: f64,
        irregularity: f64,
    ) -> FireZone {
        let reach = mean_radius * (1.0 + irregularity);
        let margin = reach.min(field / 2.0);
        let centre = Vec2::new(
            rng.random_range(margin..=field - margin),
            rng.random_range(margin..=field - margin),
        );
        let step = std::f64::consts::TAU / n as f64;
        let mut vertices = Vec::with_capacity(n);
        for i in 0..n {
            // Bearings increase clockwise; walk them backwards for a CCW ring.
            let b = -(i as f64 + rng.random_range(-0.3..0.3)) * step;
            let r = mean_radius * (1.0 + irregularity * rng.random_range(-1.0..1.0));
            let p = centre + from_bearing(b) * r;
            vertices.push(Vec2::new(p.x.clamp(0.0, field), p.y.clamp(0.0, field)));
        }
        FireZone::from_ring(&vertices)
    }

    /// A zone of one polygon without holes: its vertices, counter-clockwise,
    /// not closed.
    pub fn from_ring(vertices: &[Vec2]) -> FireZone {
        FireZone {
            area: MultiPolygon::new(vec![polygon_of(vertices)]),
        }
    }

    /// A reported perimeter (x longitude, y latitude, degrees) in the local
    /// frame of `origin`; exterior rings turned counter-clockwise, holes
    /// clockwise. Longitudes are taken within 180 degrees of the origin's,
    /// so a perimeter across the antimeridian (wrapped or continued past
    /// 180) lies where it burns. A perimeter that is not one valid area
    /// (polygons that overlap, as one sent over the link may be) is the
    /// union of its polygons, so that no ground counts twice;
    /// [`crate::model::perimeter`] repairs a file's perimeter before this.
    pub fn from_perimeter(perimeter: &MultiPolygon<f64>, origin: &GeoOrigin) -> FireZone {
        use geo::{MapCoords, Orient, Validation};
        let local = perimeter.map_coords(|c| {
            let d = c.x - origin.lon;
            let lon = if d > 180.0 {
                c.x - 360.0
            } else if d < -180.0 {
                c.x + 360.0
            } else {
                c.x
            };
            let p = origin.to_local(c.y, lon);
            Coord { x: p.x, y: p.y }
        });
        let area = local.orient(geo::orient::Direction::Default);
        let area = if area.is_valid() {
            area
        } else {
            geo::unary_union(area.0.iter())
        };
        FireZone { area }
    }

    /// The zone as a reported perimeter (x longitude, y latitude,
    /// degrees) of `origin`'s frame: the inverse of
    /// [`FireZone::from_perimeter`], each longitude within +-180 degrees
    /// (as the link carries them).
    pub fn to_perimeter(&self, origin: &GeoOrigin) -> MultiPolygon<f64> {
        use geo::MapCoords;
        self.area.map_coords(|c| {
            let (lat, lon) = origin.to_wgs84(Vec2::new(c.x, c.y));
            Coord {
                x: crate::model::geometry::wrap_lon(lon),
                y: lat,
            }
        })
    }

    /// The zone moved by `by` metres.
    pub fn translated(&self, by: Vec2) -> FireZone {
        use geo::Translate;
        FireZone {
            area: self.area.translate(by.x, by.y),
        }
    }

    /// The zone as a `geo` multipolygon.
    pub fn polygon(&self) -> MultiPolygon<f64> {
        self.area.clone()
    }

    /// The exterior vertices of every polygon, each ring without its
    /// closing point.
    pub fn vertices(&self) -> Vec<Vec2> {
        self.area
            .0
            .iter()
            .flat_map(|p| {
                let c = &p.exterior().0;
                c[..c.len().saturating_sub(1)]
                    .iter()
                    .map(|c| Vec2::new(c.x, c.y))
            })
            .collect()
    }

    /// Each polygon's rings (exterior first, then holes) as local points,
    /// without the closing point: for drawing and for GeoJSON.
    pub fn rings(&self) -> Vec<Vec<Vec<Vec2>>> {
        let ring = |l: &LineString<f64>| {
            let c = &l.0;
            c[..c.len().saturating_sub(1)]
                .iter()
                .map(|c| Vec2::new(c.x, c.y))
                .collect::<Vec<_>>()
        };
        self.area
            .0
            .iter()
            .map(|p| {
                std::iter::once(ring(p.exterior()))
                    .chain(p.interiors().iter().map(ring))
                    .collect()
            })
            .collect()
    }

    /// Area in square metres: the polygons' areas added up, which is the
    /// burning ground's since a zone's polygons do not overlap (a
    /// perimeter's are its repaired union, [`FireZone::from_perimeter`]).
    pub fn area_m2(&self) -> f64 {
        self.area.unsigned_area()
    }

    /// Mean of the exterior vertices (of a one-polygon zone: its vertices).
    pub fn centre(&self) -> Vec2 {
        let v = self.vertices();
        v.iter().sum::<Vec2>() / v.len().max(1) as f64
    }

    /// South-west and north-east corners of the bounding box.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        self.vertices().iter().fold(
            (
                Vec2::new(f64::INFINITY, f64::INFINITY),
                Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
            ),
            |(lo, hi), v| (lo.inf(v), hi.sup(v)),
        )
    }

    /// True when the point is inside the zone.
    pub fn contains(&self, p: Vec2) -> bool {
        self.area.contains(&Point::new(p.x, p.y))
    }

    /// Fraction of the disc (`centre`, `radius`) that lies over the fire.
    pub fn overlap(&self, centre: Vec2, radius: f64) -> f64 {
        overlap_of(&self.area, centre, radius)
    }

    /// True when some edge of the first polygon turns the other way: the
    /// zone is not convex.
    pub fn is_non_convex(&self) -> bool {
        let Some(first) = self.rings().into_iter().next() else {
            return false;
        };
        let vertices = &first[0];
        let n = vertices.len();
        let mut signs = (false, false);
        for i in 0..n {
            let a = vertices[i];
            let b = vertices[(i + 1) % n];
            let c = vertices[(i + 2) % n];
            let cross = (b - a).perp(&(c - b));
            if cross > 0.0 {
                signs.0 = true;
            } else if cross < 0.0 {
                signs.1 = true;
            }
        }
        signs.0 && signs.1
    }
}

/// Fraction of the disc that lies over `fire`.
pub fn overlap_of(fire: &MultiPolygon<f64>, centre: Vec2, radius: f64) -> f64 {
    let disc = disc(centre, radius);
    let inter = disc.intersection(fire).unsigned_area();
    (inter / disc.unsigned_area()).clamp(0.0, 1.0)
}

/// A disc as a polygon of [`DISC_SEGMENTS`] sides.
pub fn disc(centre: Vec2, radius: f64) -> Polygon<f64> {
    let pts: Vec<Vec2> = (0..DISC_SEGMENTS)
        .map(|i| {
            let a = i as f64 / DISC_SEGMENTS as f64 * std::f64::consts::TAU;
            centre + Vec2::new(a.cos(), a.sin()) * radius
        })
        .collect();
    polygon_of(&pts)
}

fn polygon_of(pts: &[Vec2]) -> Polygon<f64> {
    let mut ring: Vec<Coord<f64>> = pts.iter().map(|p| Coord { x: p.x, y: p.y }).collect();
    if let Some(&first) = ring.first() {
        ring.push(first);
    }
    Polygon::new(LineString::from(ring), vec![])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn random_fires_stay_in_the_field_and_are_non_convex() {
        let mut non_convex = 0;
        for seed in 0..50 {
            let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
            let f = FireZone::random(&mut rng, 10_000.0, 14, 2_500.0, 0.4);
            assert!(f
                .vertices()
                .iter()
                .all(|v| (0.0..=10_000.0).contains(&v.x) && (0.0..=10_000.0).contains(&v.y)));
            assert!(f.area_m2() > 1e6);
            non_convex += f.is_non_convex() as usize;
        }
        assert!(
            non_convex >= 48,
            "only {non_convex} of 50 fires are non-convex"
        );
    }

    #[test]
    fn a_perimeter_of_overlapping_polygons_counts_its_ground_once() {
        let square = |lon: f64| {
            Polygon::new(
                LineString::from(vec![
                    (lon, 35.0),
                    (lon + 0.01, 35.0),
                    (lon + 0.01, 35.01),
                    (lon, 35.01),
                    (lon, 35.0),
                ]),
                vec![],
            )
        };
        let origin = GeoOrigin {
            lat: 35.0,
            lon: -111.0,
            alt_m: 0.0,
        };
        let one = FireZone::from_perimeter(&MultiPolygon::new(vec![square(-111.0)]), &origin);
        let twice = FireZone::from_perimeter(
            &MultiPolygon::new(vec![square(-111.0), square(-111.0)]),
            &origin,
        );
        let shifted = FireZone::from_perimeter(
            &MultiPolygon::new(vec![square(-111.0), square(-110.995)]),
            &origin,
        );
        assert!((twice.area_m2() / one.area_m2() - 1.0).abs() < 1e-6);
        assert!((shifted.area_m2() / one.area_m2() - 1.5).abs() < 1e-6);
    }

    #[test]
    fn a_perimeter_across_the_antimeridian_lies_by_its_origin() {
        let origin = GeoOrigin {
            lat: -17.0,
            lon: 179.99,
            alt_m: 0.0,
        };
        // Wrapped (-179.99) or continued (180.01): the same 2.1 km east.
        for east in [-179.99, 180.01] {
            let p = MultiPolygon::new(vec![Polygon::new(
                LineString::from(vec![
                    (179.99, -17.0),
                    (east, -17.0),
                    (east, -16.99),
                    (179.99, -16.99),
                    (179.99, -17.0),
                ]),
                vec![],
            )]);
            let zone = FireZone::from_perimeter(&p, &origin);
            let (lo, hi) = zone.bounds();
            assert!((hi.x - lo.x - 2129.0).abs() < 5.0, "{lo:?} {hi:?}");
            let back = zone.to_perimeter(&origin);
            assert!(back.0[0].exterior().0.iter().all(|c| c.x.abs() <= 180.0));
        }
    }

    #[test]
    fn overlap_of_a_disc_inside_a_square_is_one_and_half_on_an_edge() {
        let square = FireZone::from_ring(&[
            Vec2::new(0.0, 0.0),
            Vec2::new(100.0, 0.0),
            Vec2::new(100.0, 100.0),
            Vec2::new(0.0, 100.0),
        ]);
        let inside = square.overlap(Vec2::new(50.0, 50.0), 10.0);
        assert!((inside - 1.0).abs() < 1e-6, "{inside}");
        assert!((square.overlap(Vec2::new(100.0, 50.0), 10.0) - 0.5).abs() < 1e-3);
        assert_eq!(square.overlap(Vec2::new(500.0, 50.0), 10.0), 0.0);
    }
}
