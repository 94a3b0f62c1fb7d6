//! A generated incident's fire: grown by the fire model
//! ([`crate::model::growth`]) from a small ignition under a wind that
//! shifts from step to step, over fuel that burns faster in some places
//! than in others, until it reaches the area drawn.
//!
//! The wind's speed (0 to 10 m/s) and direction are drawn, then wander
//! by up to 15 degrees and 0.7 m/s a step; the fuel is a sum of a few
//! plane waves of 300 m to 3 km (a ridge, a drainage, a change of fuel
//! type), and before each step every vertex of the front is pushed
//! outward by up to 10 % of the step's head-fire advance where the fuel
//! is heaviest: the fire fingers out along it, as real perimeters do.
//! The model's step keeps the front a valid polygon and never unburns
//! anything. The front's resolution is set at each step so that it ends
//! with about the vertex count drawn (real perimeters of a few hundred to
//! a few thousand vertices).

use geo::{Coord, Euclidean, Length, LineString, MultiPolygon, Polygon};
use rand::{Rng, RngExt};

use crate::model::geometry::{from_bearing, Vec2};
use crate::model::growth::{self, Resolution, Spread};
use crate::model::FireZone;

/// Steps the growth may take before it stops short of the area drawn.
const MAX_STEPS: usize = 1500;

/// Vertices of the front while it grows (the model's step costs its
/// vertices and their crossings); the final front is refined to the count
/// drawn ([`refine`]).
const GROWTH_VERTICES: f64 = 300.0;

/// The fire as grown.
#[derive(Debug, Clone)]
pub struct Grown {
    /// The final front, local metres around the ignition.
    pub zone: FireZone,
    /// The front when it had about half the final area (30 % to 80 %):
    /// an earlier mapping flight's perimeter.
    pub earlier: FireZone,
    /// The wind at the ignition, m/s.
    pub wind_mps: f64,
    /// Where it blew from at the ignition, compass degrees.
    pub wind_from_deg: f64,
    /// The head fire's rate of spread, m/s.
    pub head_ros_mps: f64,
    /// Steps of the model taken.
    pub steps: usize,
    /// Simulated hours since the ignition.
    pub hours: f64,
}

/// The fuel's effect on the spread at a point, 0 (light) to 1 (heavy).
struct Fuel {
    waves: Vec<(Vec2, f64, f64)>,
}

impl Fuel {
    fn draw<R: Rng + ?Sized>(rng: &mut R) -> Fuel {
        let waves = (0..5)
            .map(|_| {
                let wavelength = rng.random_range(300.0..3000.0);
                let k = from_bearing(rng.random_range(0.0..std::f64::consts::TAU))
                    * (std::f64::consts::TAU / wavelength);
                (
                    k,
                    rng.random_range(0.0..std::f64::consts::TAU),
                    rng.random_range(0.3..1.0),
                )
            })
            .collect();
        Fuel { waves }
    }

    fn at(&self, p: Vec2) -> f64 {
        let total: f64 = self.waves.iter().map(|w| w.2).sum();
        let s: f64 = self
            .waves
            .iter()
            .map(|(k, ph, a)| a * (k.dot(&p) + ph).sin())
            .sum();
        0.5 + 0.5 * s / total
    }
}

/// Grow a fire of about `target_m2` whose front ends with about
/// `vertices` vertices.
pub fn grow<R: Rng + ?Sized>(rng: &mut R, target_m2: f64, vertices: usize) -> Grown {
    let wind_mps = rng.random_range(0.0..=10.0);
    let wind_from_deg: f64 = rng.random_range(0.0..360.0);
    let head_ros_mps = rng.random_range(0.05..1.5);
    let fuel = Fuel::draw(rng);
    let earlier_m2 = target_m2 * rng.random_range(0.3..0.8);
    // The ignition: a ragged ring of 20-40 m.
    let r0 = rng.random_range(20.0..40.0);
    let ring: Vec<Vec2> = (0..16)
        .map(|i| {
            let a = i as f64 / 16.0 * std::f64::consts::TAU;
            Vec2::new(a.cos(), a.sin()) * r0 * rng.random_range(0.8..1.2)
        })
        .collect();
    let mut zone = FireZone::from_ring(&ring);
    let mut earlier = None;
    let (mut wind, mut from) = (wind_mps, wind_from_deg);
    let mut steps = 0;
    let mut t = 0.0;
    while steps < MAX_STEPS {
        let area = zone.area_m2();
        if area >= target_m2 {
            break;
        }
        if earlier.is_none() && area >= earlier_m2 {
            earlier = Some(zone.clone());
        }
        let length: f64 = zone
            .area
            .0
            .iter()
            .map(|p| Euclidean.length(p.exterior()))
            .sum();
        let segment = (length / GROWTH_VERTICES).clamp(4.0, 400.0);
        let res = Resolution {
            max_segment_m: segment,
            min_segment_m: segment / 4.0,
        };
        // A step of a twelfth of the fire's radius, at most one segment:
        // a front advanced by many segments at once crosses itself in its
        // concave parts so often that the union after the step can take
        // minutes (i_overlay's segment splitting).
        let r_eq = (area / std::f64::consts::PI).sqrt();
        let advance = (0.08 * r_eq).min(segment).max(2.0);
        let dt = advance / head_ros_mps;
        let pushed = push_out(&zone, &fuel, 0.1 * advance);
        let spread = Spread {
            head_ros_mps,
            wind_mps: wind,
            toward_rad: (from + 180.0).rem_euclid(360.0).to_radians(),
        };
        zone = growth::step(&pushed, &spread, dt, &res);
        t += dt;
        steps += 1;
        from = (from + rng.random_range(-15.0..15.0)).rem_euclid(360.0);
        wind = (wind + rng.random_range(-0.7..0.7)).clamp(0.0, 10.0);
    }
    let zone = refine(&zone, vertices, rng);
    Grown {
        earlier: earlier.unwrap_or_else(|| zone.clone()),
        zone,
        wind_mps,
        wind_from_deg,
        head_ros_mps,
        steps,
        hours: t / 3600.0,
    }
}

/// The front with its segments split until it has about `vertices`
/// vertices, each new vertex moved off the segment by up to a tenth of its
/// length, in or out, as a mapping flight's finer trace of the same front
/// would be; the front as it was, only split, if that made it invalid.
fn refine<R: Rng + ?Sized>(zone: &FireZone, vertices: usize, rng: &mut R) -> FireZone {
    use geo::Validation;
    let have: usize = zone.area.0.iter().map(|p| p.exterior().0.len()).sum();
    let pieces = (vertices as f64 / have.max(1) as f64).round().max(1.0) as usize;
    if pieces == 1 {
        return zone.clone();
    }
    let split = |l: &LineString<f64>, rng: &mut R, jitter: bool| {
        let c = &l.0;
        let mut out = Vec::with_capacity(c.len() * pieces);
        for w in c.windows(2) {
            let (a, b) = (Vec2::new(w[0].x, w[0].y), Vec2::new(w[1].x, w[1].y));
            let d = b - a;
            let normal = Vec2::new(d.y, -d.x);
            out.push(w[0]);
            for k in 1..pieces {
                let off = if jitter {
                    rng.random_range(-0.1..0.1)
                } else {
                    0.0
                };
                let p = a + d * (k as f64 / pieces as f64) + normal * off;
                out.push(Coord { x: p.x, y: p.y });
            }
        }
        if let Some(&last) = c.last() {
            out.push(last);
        }
        LineString::new(out)
    };
    let mut with = |jitter: bool| FireZone {
        area: MultiPolygon::new(
            zone.area
                .0
                .iter()
                .map(|p| {
                    Polygon::new(
                        split(p.exterior(), rng, jitter),
                        p.interiors()
                            .iter()
                            .map(|h| split(h, rng, jitter))
                            .collect(),
                    )
                })
                .collect(),
        ),
    };
    let fine = with(true);
    if fine.area.is_valid() {
        fine
    } else {
        with(false)
    }
}

/// Each exterior vertex pushed out along the front's outward normal by up
/// to `amplitude` metres, as much as the fuel there is heavy (only
/// outward: nothing burnt is unburnt; the step that follows makes the
/// front valid again where the pushes crossed it).
fn push_out(zone: &FireZone, fuel: &Fuel, amplitude: f64) -> FireZone {
    let polygons = zone
        .area
        .0
        .iter()
        .map(|p| {
            let c = &p.exterior().0;
            let pts: Vec<Vec2> = c[..c.len().saturating_sub(1)]
                .iter()
                .map(|c| Vec2::new(c.x, c.y))
                .collect();
            let n = pts.len();
            let mut out: Vec<Coord<f64>> = (0..n)
                .map(|i| {
                    let t = pts[(i + 1) % n] - pts[(i + n - 1) % n];
                    let len = t.norm();
                    let q = if len > 0.0 {
                        // Counter-clockwise: outward is to the right.
                        pts[i] + Vec2::new(t.y, -t.x) / len * amplitude * fuel.at(pts[i])
                    } else {
                        pts[i]
                    };
                    Coord { x: q.x, y: q.y }
                })
                .collect();
            if let Some(&first) = out.first() {
                out.push(first);
            }
            Polygon::new(LineString::new(out), p.interiors().to_vec())
        })
        .collect();
    FireZone {
        area: MultiPolygon::new(polygons),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::Validation;
    use rand::SeedableRng;

    #[test]
    fn a_grown_fire_has_about_the_area_and_the_vertices_drawn_and_is_valid() {
        for (seed, target, vertices) in [(1, 0.5e6, 300), (2, 8e6, 1200), (3, 60e6, 2500)] {
            let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
            let g = grow(&mut rng, target, vertices);
            let a = g.zone.area_m2();
            assert!(
                a >= target && a < 1.4 * target,
                "{seed}: {a} m2 for {target}"
            );
            let n: usize = g.zone.area.0.iter().map(|p| p.exterior().0.len()).sum();
            assert!(
                n > vertices / 3 && n < 3 * vertices,
                "{seed}: {n} vertices for {vertices}"
            );
            assert!(
                g.zone.area.is_valid(),
                "{:?}",
                g.zone.area.validation_errors()
            );
            let e = g.earlier.area_m2();
            assert!(e > 0.2 * a && e < 0.9 * a, "{seed}: earlier {e} of {a}");
            assert!(g.zone.is_non_convex());
        }
    }
}
