//! `batch_peers B`: the batch of `bench/compare/batch_peers.py` — the paper's step case for
//! 5 s at dt = 1e-3 with B masses m_i = 0.8 + 1.2·i/B — on the batched engine over every
//! core (rayon), timed; prints one JSON line with the wall time and every sample's IAE, so
//! that the Python peers are checked against rsmc's numbers before they are timed.
use std::time::Instant;

use rayon::prelude::*;
use rsmc_sim::batch::{self, Isa, LANES};
use rsmc_sim::paper::Experiment;

fn main() {
    let b: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(4096);
    let repeats: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let mut base = Experiment::Step.scenario().expect("built-in");
    base.set("simulation.metrics_tail", 1.0).unwrap();
    base.set("duration", 5.0).unwrap();
    base.set("simulation.dt", 1e-3).unwrap();
    base.simulation.output_every = usize::MAX / 2;
    let scs: Vec<_> = (0..b)
        .map(|i| {
            let mut s = base.clone();
            s.set("plant.m", 0.8 + 1.2 * i as f64 / b as f64).unwrap();
            s
        })
        .collect();
    let isa = Isa::detect();
    let mut best = f64::INFINITY;
    let mut iae = vec![];
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let r: Vec<_> = scs
            .par_chunks(LANES)
            .flat_map_iter(|c| batch::run_many(c, isa, &rsmc_sim::Cancel::never()))
            .collect();
        best = best.min(t.elapsed().as_secs_f64());
        iae = r.iter().map(|r| r.output.metrics.iae).collect();
    }
    let list: Vec<String> = iae.iter().map(|x| format!("{x:e}")).collect();
    println!(
        "{{\"isa\": \"{}\", \"threads\": {}, \"wall_s\": {best:e}, \"steps\": 5000, \"iae\": [{}]}}",
        isa.name(),
        rayon::current_num_threads(),
        list.join(", ")
    );
}
