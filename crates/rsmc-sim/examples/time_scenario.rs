//! Times a scenario in-process: `time_scenario FILE [REPEATS]` runs it REPEATS times (default
//! 21) and prints one JSON line with the median and minimum wall time, the step metrics and the
//! number of steps.
//! Used by `bench/compare/run.sh` for the side-by-side with Python and Octave, and by
//! `bench/scalar-ab.sh` for a revision against the working tree.

use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: time_scenario FILE [REPEATS]");
        std::process::exit(2);
    };
    let repeats: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(21);
    let sc = match rsmc_sim::Scenario::from_file(std::path::Path::new(path)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(e.exit_code());
        }
    };
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let r = rsmc_sim::run(&sc);
        times.push(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    let r = last.expect("at least one run");
    let m = &r.output.metrics;
    println!(
        "{{\"median_s\": {:e}, \"min_s\": {:e}, \"repeats\": {}, \"rise_time_s\": {:e}, \"settling_time_s\": {:e}, \"overshoot_pct\": {:e}, \"iae\": {:e}, \"ise\": {:e}, \"steps\": {}}}",
        times[times.len() / 2],
        times[0],
        times.len(),
        m.rise_time_s.unwrap_or(f64::NAN),
        m.settling_time_s.unwrap_or(f64::NAN),
        m.overshoot_pct.unwrap_or(f64::NAN),
        m.iae,
        m.ise,
        r.output.counters.steps
    );
}
