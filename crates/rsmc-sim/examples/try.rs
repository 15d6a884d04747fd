fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sc = rsmc_sim::Scenario::from_file(std::path::Path::new(&args[0]))
        .unwrap_or_else(|e| panic!("{e}"));
    let r = rsmc_sim::run(&sc);
    println!("{}", r.metrics_json());
    let every = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(50usize);
    for row in r.output.trace.rows.iter().step_by(every) {
        println!("t={:6.2} q={:+.5} e={:+.2e} x̂2={:+.4} f={:+.3} f̂={:+.3} ĝ={:+.4} u={:+8.3} s={:+.2e} ỹ={:+.1e}", row.t, row.q, row.e, row.x_hat2, row.f, row.f_hat, row.g_hat, row.u, row.s, row.y_tilde);
    }
}
