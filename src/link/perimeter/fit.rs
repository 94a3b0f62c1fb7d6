//! A perimeter made to fit FW_PERIMETER: one over the vertex budget (at
//! most [`MAX_VERTICES`] vertices, [`MAX_CHUNKS`] chunks, or fewer
//! vertices if the operator asks) is simplified with georust's
//! topology-preserving Visvalingam-Whyatt ([`SimplifyVwPreserve`]), as
//! little as fits: the smallest area threshold that brings it within the
//! budget and leaves every polygon valid, found by bisection. The area may
//! change by at most [`MAX_AREA_CHANGE`]; past that the perimeter is
//! refused rather than sent as another fire. Pure.
//!
//! The threshold is an area in square metres: the perimeter is simplified
//! in a local equirectangular frame around the centre of its bounds (the
//! vertices kept are mapped back to degrees), so a vertex of a sliver is
//! judged alike at any latitude.

use geo::{Area, BoundingRect, Coord, MapCoords, MultiPolygon, SimplifyVwPreserve, Validation};

use super::{open_ring, CHUNK_VERTICES, MAX_CHUNKS, MAX_VERTICES};

/// The largest change of area a simplification may make, as a fraction.
pub const MAX_AREA_CHANGE: f64 = 0.01;

/// Metres per degree of latitude (mean).
const M_PER_DEG: f64 = 111_195.0;

/// Bisection steps on the threshold (log scale).
const STEPS: usize = 60;

/// A perimeter that fits.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    /// The perimeter to send (the one given when it fitted).
    pub perimeter: MultiPolygon<f64>,
    /// Vertices before (closing vertices not counted).
    pub vertices_before: usize,
    /// Vertices after.
    pub vertices_after: usize,
    /// Area before, square metres.
    pub area_before_m2: f64,
    /// Area after, square metres.
    pub area_after_m2: f64,
}

impl Fitted {
    /// True when it was simplified.
    pub fn simplified(&self) -> bool {
        self.vertices_after != self.vertices_before
    }

    /// The change of area, a signed fraction of the area before.
    pub fn area_change(&self) -> f64 {
        if self.area_before_m2 > 0.0 {
            self.area_after_m2 / self.area_before_m2 - 1.0
        } else {
            0.0
        }
    }
}

/// Why a perimeter cannot be made to fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fitting it would change its area too much.
    #[error("the perimeter has {vertices} vertices; simplified to the {budget} FW_PERIMETER carries, its area would change by {change_pct:+.2} % (at most {max_pct} %): send fewer polygons or a coarser survey")]
    AreaChange {
        /// Its vertices.
        vertices: usize,
        /// The budget.
        budget: usize,
        /// The change, percent.
        change_pct: f64,
        /// [`MAX_AREA_CHANGE`], percent.
        max_pct: f64,
    },
    /// No simplification brings it within the budget as valid polygons.
    #[error("the perimeter has {vertices} vertices in {chunks} chunks; no topology-preserving simplification brings it within {budget} vertices and {MAX_CHUNKS} chunks as valid polygons")]
    NoFit {
        /// Its vertices.
        vertices: usize,
        /// Its chunks.
        chunks: usize,
        /// The budget.
        budget: usize,
    },
}

/// Vertices and chunks of `p` as FW_PERIMETER counts them.
pub fn size(p: &MultiPolygon<f64>) -> (usize, usize) {
    let mut vertices = 0;
    let mut chunks = 0;
    for poly in &p.0 {
        for ring in std::iter::once(poly.exterior()).chain(poly.interiors()) {
            let n = open_ring(ring).len();
            vertices += n;
            chunks += n.div_ceil(CHUNK_VERTICES);
        }
    }
    (vertices, chunks)
}

/// `p` within `max_vertices` (at most [`MAX_VERTICES`]) and
/// [`MAX_CHUNKS`] chunks (see the module).
pub fn fit(p: &MultiPolygon<f64>, max_vertices: usize) -> Result<Fitted, FitError> {
    let budget = max_vertices.min(MAX_VERTICES);
    let (vertices, chunks) = size(p);
    let fits = |q: &MultiPolygon<f64>| {
        let (v, c) = size(q);
        v <= budget && c <= MAX_CHUNKS
    };
    let Some(bounds) = p.bounding_rect() else {
        return Err(FitError::NoFit {
            vertices,
            chunks,
            budget,
        });
    };
    let c0 = bounds.center();
    let k = c0.y.to_radians().cos().max(1e-6) * M_PER_DEG;
    let local = p.map_coords(|c| Coord {
        x: (c.x - c0.x) * k,
        y: (c.y - c0.y) * M_PER_DEG,
    });
    let area_before_m2 = local.unsigned_area();
    let done = |q: MultiPolygon<f64>, local_q: &MultiPolygon<f64>| Fitted {
        vertices_before: vertices,
        vertices_after: size(&q).0,
        perimeter: q,
        area_before_m2,
        area_after_m2: local_q.unsigned_area(),
    };
    if fits(p) {
        return Ok(done(p.clone(), &local));
    }
    let valid = |q: &MultiPolygon<f64>| q.0.iter().all(|poly| poly.is_valid());
    // The smallest threshold (m²) that fits: bisection in log space.
    let (mut lo, mut hi) = (1e-6_f64, area_before_m2.max(1.0));
    if !fits(&local.simplify_vw_preserve(hi)) {
        return Err(FitError::NoFit {
            vertices,
            chunks,
            budget,
        });
    }
    for _ in 0..STEPS {
        let mid = (lo * hi).sqrt();
        if fits(&local.simplify_vw_preserve(mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    // A threshold a little above, should the polygons it leaves be invalid.
    let mut eps = hi;
    for _ in 0..20 {
        let q = local.simplify_vw_preserve(eps);
        if fits(&q) && valid(&q) {
            let back = q.map_coords(|c| Coord {
                x: c0.x + c.x / k,
                y: c0.y + c.y / M_PER_DEG,
            });
            let f = done(back, &q);
            if f.area_change().abs() > MAX_AREA_CHANGE {
                return Err(FitError::AreaChange {
                    vertices,
                    budget,
                    change_pct: f.area_change() * 100.0,
                    max_pct: MAX_AREA_CHANGE * 100.0,
                });
            }
            return Ok(f);
        }
        eps *= 1.25;
    }
    Err(FitError::NoFit {
        vertices,
        chunks,
        budget,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{LineString, Polygon};

    /// A wobbly fire of `outer` vertices around a hole of `inner`, some 3
    /// km across near Flagstaff.
    pub(crate) fn survey(outer: usize, inner: usize) -> MultiPolygon<f64> {
        let ring = |n: usize, r: f64, wobble: f64| {
            let coords: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU;
                    // A deterministic jitter of a few metres.
                    let j = ((i as f64 * 12.9898).sin() * 43_758.545).fract() * 4.0;
                    let rr = r + wobble * (7.0 * a).sin() + j;
                    let (x, y) = (rr * a.cos(), rr * a.sin());
                    (
                        -111.7 + x / (M_PER_DEG * 35.1f64.to_radians().cos()),
                        35.1 + y / M_PER_DEG,
                    )
                })
                .collect();
            LineString::from(coords)
        };
        MultiPolygon::new(vec![Polygon::new(
            ring(outer, 3000.0, 150.0),
            vec![ring(inner, 500.0, 30.0)],
        )])
    }

    #[test]
    fn a_7630_vertex_survey_is_simplified_to_fit_within_a_tenth_of_a_percent() {
        let p = survey(7000, 630);
        assert_eq!(size(&p).0, 7630);
        let f = fit(&p, MAX_VERTICES).unwrap();
        assert!(f.simplified());
        assert_eq!(f.vertices_before, 7630);
        assert!(f.vertices_after <= MAX_VERTICES, "{}", f.vertices_after);
        // As little as fits: near the budget, not far below.
        assert!(
            f.vertices_after > MAX_VERTICES * 9 / 10,
            "{}",
            f.vertices_after
        );
        assert!(f.area_change().abs() < 0.001, "{}", f.area_change());
        assert!(f.perimeter.0.iter().all(|q| q.is_valid()));
        assert_eq!(f.perimeter.0[0].interiors().len(), 1, "the hole kept");
    }

    #[test]
    fn what_fits_is_sent_as_it_is_and_what_cannot_says_why() {
        let p = survey(500, 40);
        let f = fit(&p, MAX_VERTICES).unwrap();
        assert!(!f.simplified());
        assert_eq!(f.perimeter, p);
        // Down to 12 vertices (an octagon and a square hole) the wobble
        // and the roundness go: more than 1 % of the area.
        match fit(&p, 12) {
            Err(FitError::AreaChange { change_pct, .. }) => assert!(change_pct.abs() > 1.0),
            other => panic!("{other:?}"),
        }
    }
}
