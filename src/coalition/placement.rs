//! Leader placement by greedy displacement (paper section III): each leader
//! moves its coalition centre in small steps until every coalition zone lies
//! at least `min_overlap` over the fire, while the centres stay as far apart as
//! possible.
//!
//! Start: the centres are spread over the fire by farthest-point sampling of a
//! grid of points inside it. Then, for a shrinking step, each leader in turn
//! takes the best of eight compass moves if it improves the objective
//! `sum_k min(overlap_k, target)` (first) and the smallest distance between
//! two centres (second). The step halves when no leader can improve; the walk
//! ends below one metre.
//!
//! When the fire moves ([`replace`]), the same walk starts from where the
//! zones are and moves only those that lie below the target over the new
//! perimeter: a zone still over the fire keeps its members where they are.
//! Every drone computes it from the same perimeter and the same centres, so
//! they all reach the same zones without a message.

use serde::{Deserialize, Serialize};

use crate::model::fire::overlap_of;
use crate::model::{FireZone, Vec2};

/// Where the leaders ended and how well.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Placement {
    /// Coalition centres.
    pub centres: Vec<Vec2>,
    /// Fraction of each coalition zone over the fire.
    pub overlaps: Vec<f64>,
    /// Smallest distance between two centres, metres (0 for one coalition).
    pub min_separation_m: f64,
    /// The overlap that was asked for.
    pub target: f64,
    /// Moves taken.
    pub moves: usize,
}

impl Placement {
    /// True when every zone reaches the target overlap.
    pub fn reached(&self) -> bool {
        self.overlaps.iter().all(|o| *o >= self.target - 1e-9)
    }

    /// A sentence for the user when the target was not reached.
    pub fn shortfall(&self) -> Option<String> {
        if self.reached() {
            return None;
        }
        let worst = self.overlaps.iter().cloned().fold(f64::INFINITY, f64::min);
        Some(format!(
            "the fire is too small or too ragged for {} zones: the worst zone lies {:.1} % over the fire, below the {:.0} % asked (coalitions.min_overlap); shrink coalitions.radius_m or lower the target",
            self.overlaps.len(),
            worst * 100.0,
            self.target * 100.0
        ))
    }
}

/// Place `count` coalition zones of `radius` over `fire` in a field of side `field`.
pub fn place(fire: &FireZone, field: f64, count: usize, radius: f64, target: f64) -> Placement {
    let centres = initial_centres(fire, count);
    let movable = vec![true; count];
    walk(fire, field, centres, &movable, radius, target)
}

/// Re-place zones of `radius` at `centres` over a new `fire`: those below
/// `target` walk from where they are, the others stay.
pub fn replace(
    fire: &FireZone,
    field: f64,
    centres: &[Vec2],
    radius: f64,
    target: f64,
) -> Placement {
    let poly = fire.polygon();
    let overlaps: Vec<f64> = centres
        .iter()
        .map(|c| overlap_of(&poly, *c, radius))
        .collect();
    let movable: Vec<bool> = overlaps.iter().map(|o| *o < target - 1e-9).collect();
    // A zone that no longer touches the fire starts from the point inside
    // it nearest to where it is (the walk needs an overlap to climb).
    let inside = inside_points(fire);
    let start = centres
        .iter()
        .zip(&overlaps)
        .map(|(c, o)| {
            if *o > 0.0 {
                return *c;
            }
            inside
                .iter()
                .copied()
                .min_by(|a, b| (*a - c).norm().total_cmp(&(*b - c).norm()))
                .unwrap_or(*c)
        })
        .collect();
    walk(fire, field, start, &movable, radius, target)
}

/// The greedy displacement of the `movable` zones from `centres`.
fn walk(
    fire: &FireZone,
    field: f64,
    mut centres: Vec<Vec2>,
    movable: &[bool],
    radius: f64,
    target: f64,
) -> Placement {
    let count = centres.len();
    let poly = fire.polygon();
    let mut overlaps: Vec<f64> = centres
        .iter()
        .map(|c| overlap_of(&poly, *c, radius))
        .collect();
    let score = |ov: &[f64], cs: &[Vec2]| -> f64 {
        let cover: f64 = ov.iter().map(|o| o.min(target)).sum();
        cover * 1e6 + min_separation(cs)
    };
    let dirs: Vec<Vec2> = (0..8)
        .map(|i| {
            let a = i as f64 * std::f64::consts::FRAC_PI_4;
            Vec2::new(a.cos(), a.sin())
        })
        .collect();
    let mut step = radius / 2.0;
    let mut moves = 0;
    let mut iterations = 0;
    while step >= 1.0 && iterations < 2_000 {
        iterations += 1;
        let mut improved = false;
        for k in (0..count).filter(|k| movable[*k]) {
            let base = score(&overlaps, &centres);
            let mut best: Option<(f64, Vec2, f64)> = None;
            let old = centres[k];
            let old_ov = overlaps[k];
            for d in &dirs {
                let c = old + d * step;
                let c = Vec2::new(c.x.clamp(0.0, field), c.y.clamp(0.0, field));
                centres[k] = c;
                overlaps[k] = overlap_of(&poly, c, radius);
                let s = score(&overlaps, &centres);
                if s > base + 1e-9 && best.is_none_or(|b| s > b.0) {
                    best = Some((s, c, overlaps[k]));
                }
            }
            match best {
                Some((_, c, ov)) => {
                    centres[k] = c;
                    overlaps[k] = ov;
                    moves += 1;
                    improved = true;
                }
                None => {
                    centres[k] = old;
                    overlaps[k] = old_ov;
                }
            }
        }
        if !improved {
            step /= 2.0;
        }
    }
    Placement {
        min_separation_m: min_separation(&centres),
        centres,
        overlaps,
        target,
        moves,
    }
}

fn min_separation(cs: &[Vec2]) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..cs.len() {
        for j in i + 1..cs.len() {
            best = best.min((cs[i] - cs[j]).norm());
        }
    }
    if best.is_finite() {
        best
    } else {
        0.0
    }
}

/// Farthest-point sampling of grid points inside the fire, starting from the
/// point nearest the fire's centre.
fn initial_centres(fire: &FireZone, count: usize) -> Vec<Vec2> {
    let mut inside = inside_points(fire);
    let centre = fire.centre();
    if inside.is_empty() {
        inside.push(centre);
    }
    let first = *inside
        .iter()
        .min_by(|a, b| (*a - centre).norm().total_cmp(&(*b - centre).norm()))
        .expect("at least one point");
    let mut chosen = vec![first];
    while chosen.len() < count {
        let next = *inside
            .iter()
            .max_by(|a, b| {
                let da = chosen
                    .iter()
                    .map(|c| (*a - c).norm())
                    .fold(f64::INFINITY, f64::min);
                let db = chosen
                    .iter()
                    .map(|c| (*b - c).norm())
                    .fold(f64::INFINITY, f64::min);
                da.total_cmp(&db)
            })
            .expect("at least one point");
        chosen.push(next);
    }
    chosen
}

/// The points of a 24 x 24 grid over the fire's bounds that lie inside it.
fn inside_points(fire: &FireZone) -> Vec<Vec2> {
    let (min, max) = fire.bounds();
    let n = 24;
    let mut inside = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let p = Vec2::new(
                min.x + (max.x - min.x) * (i as f64 + 0.5) / n as f64,
                min.y + (max.y - min.y) * (j as f64 + 0.5) / n as f64,
            );
            if fire.contains(p) {
                inside.push(p);
            }
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn zones_reach_the_target_and_spread_out() {
        let mut reached = 0;
        for seed in 0..10 {
            let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
            let fire = FireZone::random(&mut rng, 10_000.0, 14, 2_500.0, 0.4);
            let p = place(&fire, 10_000.0, 3, 800.0, 0.8);
            reached += p.reached() as usize;
            assert!(p.min_separation_m > 800.0, "seed {seed}: {p:?}");
        }
        assert!(reached >= 9, "{reached} of 10 placements reached 80 %");
    }

    #[test]
    fn an_unreachable_target_is_reported() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(1);
        let fire = FireZone::random(&mut rng, 10_000.0, 14, 500.0, 0.4);
        let p = place(&fire, 10_000.0, 3, 2_000.0, 0.8);
        assert!(!p.reached());
        assert!(p.shortfall().unwrap().contains("coalitions.min_overlap"));
    }

    /// The fire moves 1.5 km east: the zones it left walk after it from
    /// where they were and reach the target again; a zone it still covers
    /// stays put; the same inputs give the same zones.
    #[test]
    fn zones_the_fire_left_walk_after_it_and_the_others_stay() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(3);
        let fire = FireZone::random(&mut rng, 10_000.0, 14, 2_500.0, 0.4);
        let before = place(&fire, 10_000.0, 3, 800.0, 0.8);
        assert!(before.reached());
        let moved = fire.translated(Vec2::new(1_500.0, 0.0));
        let after = replace(&moved, 12_000.0, &before.centres, 800.0, 0.8);
        assert!(after.reached(), "{after:?}");
        let poly = moved.polygon();
        for (b, a) in before.centres.iter().zip(&after.centres) {
            if overlap_of(&poly, *b, 800.0) >= 0.8 {
                assert_eq!(a, b);
            } else {
                assert_ne!(a, b);
            }
        }
        assert!(before
            .centres
            .iter()
            .any(|c| overlap_of(&poly, *c, 800.0) < 0.8));
        let again = replace(&moved, 12_000.0, &before.centres, 800.0, 0.8);
        assert_eq!(again.centres, after.centres);
        // A zone the fire left altogether starts from inside the fire.
        let far = fire.translated(Vec2::new(6_000.0, 0.0));
        let jumped = replace(&far, 20_000.0, &before.centres, 800.0, 0.8);
        assert!(jumped.reached(), "{jumped:?}");
    }
}
