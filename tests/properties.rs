//! Invariants of every allocation method on small random instances, against
//! a brute force over every partial assignment.

use firewatch::coalition::evaluate::{evaluate, EvalOptions};
use firewatch::coalition::protocol::network::LinkModel;
use firewatch::coalition::protocol::run::{fill_value, run, Distributed, RunConfig};
use firewatch::coalition::protocol::{Time, Timing};
use firewatch::coalition::value::{Requirement, Score};
use firewatch::coalition::{centralized, Assigned, Assignment, Instance};
use firewatch::medium::GilbertElliott;
use firewatch::model::mission::ProtocolSection;
use firewatch::model::{Follower, GeoOrigin, Identity, Vec2};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};

const FIELD: f64 = 4_000.0;

#[derive(Debug, Clone)]
struct Small {
    coalitions: Vec<(f64, f64)>,
    sectors: usize,
    followers: Vec<(f64, f64, f64, f64)>,
    need: f64,
}

fn small() -> impl Strategy<Value = Small> {
    (1usize..=2, 1usize..=3, 1usize..=6).prop_flat_map(|(c, s, n)| {
        (
            prop::collection::vec((0.0..FIELD, 0.0..FIELD), c),
            Just(s),
            prop::collection::vec((0.0..FIELD, 0.0..FIELD, 400.0..1200.0f64, 0.0..3.0f64), n),
            0.0..2.0f64,
        )
            .prop_map(|(coalitions, sectors, followers, need)| Small {
                coalitions,
                sectors,
                followers,
                need,
            })
    })
}

fn instance(s: &Small) -> Instance {
    let q = |x: f64| x as f32 as f64;
    let followers = s
        .followers
        .iter()
        .enumerate()
        .map(|(id, (x, y, ft, class))| Follower {
            id,
            pos: Vec2::new(q(*x), q(*y)),
            speed_mps: 10.0,
            flight_time_s: q(*ft),
            identity: Identity {
                properties: vec![class.round()],
                resources: vec![],
            },
        })
        .collect();
    let requirement = Requirement {
        properties: vec![s.need.round()],
        resources: vec![],
        mission_time_s: 300.0,
        min_stint_s: None,
        return_speed_mps: None,
    };
    let centres: Vec<Vec2> = s
        .coalitions
        .iter()
        .map(|(x, y)| Vec2::new(*x, *y))
        .collect();
    let origin = GeoOrigin {
        lat: 35.0,
        lon: -111.0,
        alt_m: 0.0,
    };
    Instance::placed(
        FIELD,
        origin,
        followers,
        &centres,
        300.0,
        s.sectors,
        requirement,
        20.0,
    )
}

/// The lexicographic optimum by trying every partial assignment.
fn brute_force(inst: &Instance) -> Score {
    let places = inst.places();
    let n = inst.followers().len();
    let mut best: Option<Score> = None;
    let mut current = Vec::new();
    fn go(
        inst: &Instance,
        p: usize,
        used: &mut Vec<bool>,
        current: &mut Vec<Assigned>,
        best: &mut Option<Score>,
        n: usize,
    ) {
        let places = inst.places();
        if p == places.len() {
            let s = Assignment::new(current.clone()).score(inst);
            if best.as_ref().is_none_or(|b| !b.at_least(&s, 1e-9)) {
                *best = Some(s);
            }
            return;
        }
        go(inst, p + 1, used, current, best, n);
        for j in 0..n {
            if !used[j] && inst.eligible(j, places[p].coalition) {
                used[j] = true;
                current.push(Assigned {
                    coalition: places[p].coalition,
                    sector: places[p].sector,
                    drone: j,
                });
                go(inst, p + 1, used, current, best, n);
                current.pop();
                used[j] = false;
            }
        }
    }
    let _ = places;
    go(inst, 0, &mut vec![false; n], &mut current, &mut best, n);
    best.expect("the empty assignment always exists")
}

/// Repeatedly the feasible (place, follower) pair of least distance among
/// the free ones (ties: lower follower, then lower place).
fn greedy(inst: &Instance) -> Assignment {
    let places = inst.places();
    let n = inst.followers().len();
    let (mut free_p, mut free_j) = (vec![true; places.len()], vec![true; n]);
    let mut out = Vec::new();
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for (p, place) in places.iter().enumerate().filter(|(p, _)| free_p[*p]) {
            for j in (0..n).filter(|j| free_j[*j] && inst.eligible(*j, place.coalition)) {
                let d = inst.distance(j, place);
                if best.is_none_or(|(b, bj, bp)| d < b || (d == b && (j, p) < (bj, bp))) {
                    best = Some((d, j, p));
                }
            }
        }
        let Some((_, j, p)) = best else { break };
        free_p[p] = false;
        free_j[j] = false;
        out.push(Assigned {
            coalition: places[p].coalition,
            sector: places[p].sector,
            drone: j,
        });
    }
    Assignment::new(out)
}

fn options(loss: f64) -> EvalOptions {
    EvalOptions {
        link: LinkModel {
            loss: GilbertElliott::independent(loss),
            duplicate: 0.1,
            ..LinkModel::default()
        },
        timing: Timing::from_section(&ProtocolSection::default()),
        verify: true,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn centralized_equals_brute_force(s in small()) {
        let inst = instance(&s);
        let best = brute_force(&inst);
        for a in [centralized::solve_lsap(&inst).unwrap(), centralized::solve_milp(&inst).unwrap()] {
            a.validate(&inst).unwrap();
            let got = a.score(&inst);
            prop_assert_eq!(got.filled, best.filled);
            prop_assert!((got.distance_m - best.distance_m).abs() < 1e-6, "{:?} vs {:?}", got, best);
        }
    }

    #[test]
    fn distributed_methods_are_valid_and_never_beat_the_optimum(s in small(), loss in 0.0..0.3f64) {
        let inst = instance(&s);
        let best = brute_force(&inst);
        // evaluate() validates every method's result: each follower in at most
        // one place, each place filled at most once, every member feasible.
        let rec = evaluate(&inst, &options(loss)).unwrap();
        for m in [&rec.methods.paper, &rec.methods.cbba, &rec.methods.auction, &rec.methods.global] {
            prop_assert_eq!(m.leader_to_leader_messages, 0);
            let score = Score { filled: m.filled, resource_value: 0.0, distance_m: m.total_distance_m };
            prop_assert!(best.at_least(&score, 1e-6), "{:?} beat the optimum {:?}", score, best);
            let mut drones: Vec<usize> = m.assignment.iter().map(|a| a.drone).collect();
            drones.sort();
            drones.dedup();
            prop_assert_eq!(drones.len(), m.assignment.len());
            prop_assert!(m.completed);
        }
    }

    #[test]
    fn global_is_the_optimum_even_with_loss(s in small(), loss in 0.0..0.3f64) {
        let inst = instance(&s);
        let best = brute_force(&inst);
        let rec = evaluate(&inst, &options(loss)).unwrap();
        let g = &rec.methods.global;
        prop_assert_eq!(g.filled, best.filled);
        prop_assert!((g.total_distance_m - best.distance_m).abs() < 1e-6, "{} vs {:?}", g.total_distance_m, best);
    }

    #[test]
    fn cbba_without_loss_is_the_sequential_greedy_assignment(s in small()) {
        // Choi, Brunet and How (2009): with consistent scores and a connected
        // network, CBAA converges to the sequential greedy assignment.
        let inst = instance(&s);
        let rec = evaluate(&inst, &options(0.0)).unwrap();
        let mut got = rec.methods.cbba.assignment.clone();
        got.sort();
        prop_assert_eq!(got, greedy(&inst).0);
    }

    #[test]
    fn auction_without_loss_is_within_places_times_its_epsilon(s in small()) {
        let inst = instance(&s);
        let best = brute_force(&inst);
        let rec = evaluate(&inst, &options(0.0)).unwrap();
        let a = &rec.methods.auction;
        let eps = ProtocolSection::default().auction_epsilon_m;
        prop_assert!(a.completed);
        prop_assert_eq!(a.filled, best.filled);
        // epsilon, or the larger increment of a price war it went through.
        prop_assert!(a.epsilon_m <= fill_value(&inst).max_step_m.max(eps));
        prop_assert!(a.total_distance_m <= best.distance_m + inst.places().len() as f64 * a.epsilon_m + 1e-6);
    }
}

/// The scale bound: N = 1,000 followers, C = 100 coalitions of
/// S = 5 sectors in a 100 km field (as `benches/scale.rs`), no loss: the
/// `global` method fills the optimum's places at the optimum's distance
/// with at most 50 frames per follower.
#[test]
fn global_at_a_thousand_followers_costs_at_most_50_frames_each() {
    let field = 100_000.0;
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
    let mut pt = || {
        Vec2::new(
            rng.random_range(0.0..field) as f32 as f64,
            rng.random_range(0.0..field) as f32 as f64,
        )
    };
    let centres: Vec<Vec2> = (0..100).map(|_| pt()).collect();
    let followers = (0..1000)
        .map(|id| Follower {
            id,
            pos: pt(),
            speed_mps: 15.0,
            flight_time_s: 1e6,
            identity: Identity::default(),
        })
        .collect();
    let requirement = Requirement {
        properties: vec![],
        resources: vec![],
        mission_time_s: 900.0,
        min_stint_s: None,
        return_speed_mps: None,
    };
    let origin = GeoOrigin {
        lat: 35.0,
        lon: -111.0,
        alt_m: 0.0,
    };
    let inst = Instance::placed(
        field,
        origin,
        followers,
        &centres,
        900.0,
        5,
        requirement,
        30.0,
    );
    // The method's message count at scale, on an ideal channel: 1,100
    // drones over 100 km on one 64 kbit/s channel (a SiK radio reaches a
    // few km) would need 15 s of air for one round of identities.
    let cfg = RunConfig {
        link: LinkModel {
            bit_rate_bps: 1e12,
            ..options(0.0).link
        },
        timing: Timing::from_section(&ProtocolSection::default()),
        seed: 3,
        limit: Time::from_secs(3600.0),
    };
    let r = run(&inst, Distributed::Global, &cfg);
    let best = centralized::solve_lsap(&inst).unwrap();
    assert!(r.completed);
    assert_eq!(r.assignment.filled(), 500);
    assert_eq!(r.stats.leader_to_leader, 0);
    let (got, opt) = (
        r.assignment.total_distance(&inst),
        best.total_distance(&inst),
    );
    assert!((got - opt).abs() < 1e-6 * opt, "{got} vs {opt}");
    let per = r.stats.frames() as f64 / 1000.0;
    assert!(per <= 50.0, "{per} frames per follower");
}

/// More places than followers and two leaders 58 m apart: a price war over
/// the whole fill value, which at epsilon increments ran into the hour's
/// limit with no place filled (a CI run's shrunk proptest case, 619,828
/// frames). Doubling a losing sector's increment ends it.
#[test]
fn a_price_war_between_two_leaders_side_by_side_ends_with_the_optimum_places() {
    let s = Small {
        coalitions: vec![
            (435.2176932305448, 1554.7075763750227),
            (490.0898034727501, 1574.6979220819533),
        ],
        sectors: 3,
        followers: vec![
            (0.0, 0.0, 400.0, 0.0),
            (2090.182978907351, 3480.041539397257, 1170.405876834209, 0.0),
            (0.0, 3029.360601195474, 798.6277664686406, 0.0),
            (
                2481.258816829569,
                3945.5328608584027,
                833.5916390257397,
                0.0,
            ),
            (0.0, 3230.247142568762, 1092.7670385084223, 0.0),
        ],
        need: 0.0,
    };
    let inst = instance(&s);
    let best = brute_force(&inst);
    let rec = evaluate(&inst, &options(0.0)).unwrap();
    let a = &rec.methods.auction;
    eprintln!(
        "auction: filled {} of {}, {:.1} m against {:.1} m, {} frames, {} rounds, {:.1} s, epsilon {:.2} m",
        a.filled, best.filled, a.total_distance_m, best.distance_m, a.messages, a.rounds, a.formation_time_s, a.epsilon_m
    );
    assert!(a.completed);
    assert_eq!(a.filled, best.filled);
    assert!(
        a.total_distance_m <= best.distance_m + inst.places().len() as f64 * a.epsilon_m + 1e-6
    );
    assert!(a.messages < 20_000, "{} frames", a.messages);
}
