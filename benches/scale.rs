//! Scale figures of the coalition engine (plain timings, one run each):
//! the centralized solver at 1,000 places x 1,000 followers, 1,000 places
//! x 10,000 followers and 1,000 places x 700 followers with Euclidean costs, the global method and the
//! auction at N = 1,000, C = 100, S = 5, and 100 scenarios of paper_fig4.
//!
//! `cargo bench --bench scale` prints the figures and writes the solver's
//! matrices to `target/scale/` so that `benches/scipy_lsap.py` times
//! `scipy.optimize.linear_sum_assignment` on the very same matrices
//! (`benches/compare_scipy.sh` runs both). Figures: docs/benchmarks.md.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use firewatch::coalition::evaluate::{evaluate, EvalOptions};
use firewatch::coalition::protocol::network::LinkModel;
use firewatch::coalition::protocol::run::{run, Distributed, RunConfig};
use firewatch::coalition::protocol::{Time, Timing};
use firewatch::coalition::value::Requirement;
use firewatch::coalition::{centralized, solver, Instance};
use firewatch::model::mission::ProtocolSection;
use firewatch::model::{Follower, GeoOrigin, Identity, Mission, Vec2};
use rand::{RngExt, SeedableRng};

const FIELD: f64 = 100_000.0;

/// `coalitions x sectors` places and `followers` followers uniformly in a
/// 100 km field, all eligible (Euclidean costs).
fn synthetic(coalitions: usize, sectors: usize, followers: usize, seed: u64) -> Instance {
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
    let mut pt = || {
        Vec2::new(
            rng.random_range(0.0..FIELD) as f32 as f64,
            rng.random_range(0.0..FIELD) as f32 as f64,
        )
    };
    let requirement = Requirement {
        properties: vec![],
        resources: vec![],
        mission_time_s: 900.0,
        min_stint_s: None,
        return_speed_mps: None,
    };
    let centres: Vec<Vec2> = (0..coalitions).map(|_| pt()).collect();
    let followers = (0..followers)
        .map(|id| Follower {
            id,
            pos: pt(),
            speed_mps: 15.0,
            flight_time_s: 1e6,
            identity: Identity::default(),
        })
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
        900.0,
        sectors,
        requirement,
        30.0,
    )
}

fn write_matrix(path: &Path, rows: usize, cols: usize, cost: &[f64]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    f.write_all(&(rows as u64).to_le_bytes())?;
    f.write_all(&(cols as u64).to_le_bytes())?;
    for c in cost {
        f.write_all(&c.to_le_bytes())?;
    }
    f.flush()
}

fn main() -> std::io::Result<()> {
    if std::env::args().any(|a| a == "--list") {
        return Ok(());
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("scale");
    std::fs::create_dir_all(&dir)?;
    let mut report = Vec::new();
    // The last case has fewer followers than places: the matrix is square
    // with 300 padding columns of one cost (a place left empty), many ties.
    for (name, c, s, n) in [
        ("lsap_1000x1000", 200, 5, 1_000),
        ("lsap_1000x10000", 200, 5, 10_000),
        ("lsap_1000x700_padded", 200, 5, 700),
    ] {
        let inst = synthetic(c, s, n, 7);
        let (rows, cols, cost, _) = centralized::lsap_matrix(&inst);
        write_matrix(&dir.join(format!("{name}.bin")), rows, cols, &cost)?;
        // Best of three, as the scipy script does: the solver on the matrix,
        // then the whole centralized solve (matrix, feasibility, result).
        let mut secs = f64::INFINITY;
        let mut dense = f64::INFINITY;
        let mut whole = f64::INFINITY;
        let mut filled = 0;
        let mut totals = (0.0, 0.0);
        for _ in 0..3 {
            let t = Instant::now();
            let pairs = solver::solve(rows, cols, &cost).expect("finite matrix");
            secs = secs.min(t.elapsed().as_secs_f64());
            totals.0 = pairs.iter().map(|(i, j)| cost[i * cols + j]).sum();
            let t = Instant::now();
            totals.1 = lsap::get_assigned_cost(rows, cols, &cost, false).expect("finite matrix");
            dense = dense.min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            filled = centralized::solve_lsap(&inst)
                .expect("finite matrix")
                .filled();
            whole = whole.min(t.elapsed().as_secs_f64());
        }
        assert!(
            (totals.0 - totals.1).abs() <= 1e-9 * totals.1,
            "{name}: the solver's total {} is not the dense optimum {}",
            totals.0,
            totals.1
        );
        println!("{name}: {rows} places x {n} followers: solver {secs:.4} s, lsap crate (dense Jonker-Volgenant) {dense:.4} s, whole centralized solve {whole:.4} s (best of 3), {filled} filled, same total as lsap");
        report.push(format!("\"{name}\": {secs}"));
    }

    let inst = synthetic(100, 5, 1_000, 11);
    let cfg = RunConfig {
        // The methods at scale on an ideal channel (docs/medium.md: one
        // 64 kbit/s channel cannot carry 1,100 drones over 100 km).
        link: LinkModel {
            bit_rate_bps: 1e12,
            ..LinkModel::default()
        },
        timing: Timing::from_section(&ProtocolSection::default()),
        seed: 3,
        limit: Time::from_secs(36_000.0),
    };
    let best = centralized::solve_lsap(&inst)
        .expect("finite matrix")
        .total_distance(&inst);
    for (name, method) in [
        ("global", Distributed::Global),
        ("auction", Distributed::Auction),
    ] {
        let t = Instant::now();
        let r = run(&inst, method, &cfg);
        let secs = t.elapsed().as_secs_f64();
        let got = r.assignment.total_distance(&inst);
        println!(
            "{name} N=1000 C=100 S=5: {:.2} s wall, {:.1} s virtual, {} frames ({:.1} per follower), {} rounds, {} filled, gap {:.4} %, leader-to-leader {}",
            secs,
            r.formation_time_s,
            r.stats.frames(),
            r.stats.frames() as f64 / 1000.0,
            r.rounds,
            r.assignment.filled(),
            (got - best) / best * 100.0,
            r.stats.leader_to_leader
        );
    }

    let m = Mission::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/paper_fig4.toml"),
    )
    .expect("bundled mission");
    let opts = EvalOptions::from_mission(&m);
    let t = Instant::now();
    for seed in 1..=100 {
        evaluate(&Instance::generate(&m, seed), &opts).expect("evaluates");
    }
    println!(
        "paper_fig4, 100 scenarios, all methods and the MILP check, one thread: {:.2} s",
        t.elapsed().as_secs_f64()
    );
    std::fs::write(
        dir.join("rust_times.json"),
        format!("{{{}}}", report.join(", ")),
    )?;
    Ok(())
}
