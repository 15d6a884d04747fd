//! The online STL monitor's overhead, side by side in one run: the 10-s paper step case
//! (dt = 1e-4) without rows kept, and with a four-clause requirement (a 0.5-s response window
//! among them) monitored on its rows — every step, and every 10th (the default) — alternated
//! 30 times; the fastest of each is printed with the ratio (the minimum is the figure least
//! disturbed by a shared machine). Run: `cargo bench -p rsmc-sim --bench monitor_ab`.

use std::hint::black_box;
use std::time::Instant;

use rsmc_sim::sim::record::Discard;
use rsmc_sim::studies::requirement::Requirement;
use rsmc_sim::{Cancel, Scenario};

fn main() {
    let p =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-step.toml");
    let base = Scenario::from_file(&p).expect("the paper's scenario");
    let req = Requirement::parse(
        "always[1.5,10](abs(e) <= 0.002) and always(q <= 0.102) and always(abs(u) <= 50) \
         and always(abs(e) >= 0.002 -> eventually[0,0.5](abs(e) <= 0.002))",
    )
    .expect("the requirement");
    let cancel = Cancel::never();
    for every in [1usize, 10] {
        let mut sc = base.clone();
        sc.simulation.output_every = every;
        let (mut plain, mut monitored) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..30 {
            let t = Instant::now();
            black_box(rsmc_sim::run_guarded_into(&sc, &mut Discard, &cancel));
            plain = plain.min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            black_box(req.run(&sc, false, &cancel).expect("a monitorable run"));
            monitored = monitored.min(t.elapsed().as_secs_f64());
        }
        println!(
            "rows every {every:>2} step(s): no rows kept {:.2} ms, monitored {:.2} ms, ratio {:.3}",
            plain * 1e3,
            monitored * 1e3,
            monitored / plain
        );
    }
}
