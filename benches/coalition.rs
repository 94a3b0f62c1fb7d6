//! Speed of the coalition engine on the paper's scenarios.
//!
//! `cargo bench --bench coalition` (figures in docs/benchmarks.md).

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use firewatch::coalition::evaluate::{evaluate, EvalOptions};
use firewatch::coalition::protocol::network::LinkModel;
use firewatch::coalition::protocol::run::{run, Distributed, RunConfig};
use firewatch::coalition::protocol::{Time, Timing};
use firewatch::coalition::{centralized, Instance};
use firewatch::model::Mission;

fn mission(name: &str) -> Mission {
    Mission::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("mission_configs")
            .join(name),
    )
    .expect("bundled mission")
}

fn bench(c: &mut Criterion) {
    for name in ["paper_fig4.toml", "paper_fig3.toml"] {
        let m = mission(name);
        let inst = Instance::generate(&m, m.mission.seed);
        let cfg = RunConfig {
            link: LinkModel::from_section(&m.network),
            timing: Timing::from_section(&m.protocol),
            seed: 1,
            limit: Time::from_secs(3600.0),
        };
        let tag = name.trim_end_matches(".toml");
        c.bench_function(&format!("{tag}/scenario_and_placement"), |b| {
            b.iter(|| Instance::generate(&m, m.mission.seed))
        });
        c.bench_function(&format!("{tag}/centralized_lsap"), |b| {
            b.iter(|| centralized::solve_lsap(&inst).unwrap())
        });
        c.bench_function(&format!("{tag}/centralized_milp"), |b| {
            b.iter(|| centralized::solve_milp(&inst).unwrap())
        });
        c.bench_function(&format!("{tag}/paper_protocol"), |b| {
            b.iter(|| run(&inst, Distributed::Paper, &cfg))
        });
        c.bench_function(&format!("{tag}/auction_protocol"), |b| {
            b.iter(|| run(&inst, Distributed::Auction, &cfg))
        });
        let opts = EvalOptions::from_mission(&m);
        c.bench_function(&format!("{tag}/evaluate_all_methods"), |b| {
            b.iter(|| evaluate(&inst, &opts).unwrap())
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
