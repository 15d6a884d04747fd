//! A fixed workload for instruction counting (`bench/instructions.sh` runs it under
//! callgrind): `tick_count KIND N` performs N firmware updates of the paper's controller, or
//! N RK4 steps of the full closed loop. The script subtracts the N = 0 run, so start-up is
//! not counted.
//!
//! KIND: `f32-euler`, `f64-euler`, `f32-rk4`, `f64-rk4` (firmware update), `loop-f64`
//! (closed-loop RK4 step, plant + observer + weights).

use std::hint::black_box;

use rsmc_core::controller::{Controller, Discretization, Measurement};
use rsmc_core::{
    closed_loop_rk4_step, IdealInputs, Real, RefSample, Reference, RsmcNq, Sampled, SingleLink,
};

fn ticks<T: Real>(n: usize, method: Discretization) -> T {
    let mut ctl = Sampled::new(RsmcNq::<T, 7>::paper(T::lit(0.5)), T::lit(1e-3));
    ctl.method = method;
    let r = RefSample {
        r: T::lit(0.1),
        ..Default::default()
    };
    let mut acc = T::zero();
    let mut y = T::zero();
    for _ in 0..n {
        let out = ctl.tick(
            &black_box(Measurement {
                y,
                q_dot: T::zero(),
            }),
            &r,
        );
        // a crude plant so that the inputs move like a real response
        y = y + T::lit(1e-4) * (T::lit(0.1) - y);
        acc = acc + out.u;
    }
    acc
}

fn loop_steps(n: usize) -> f64 {
    let plant = SingleLink::<f64>::textbook();
    let ctl = RsmcNq::<f64, 7>::paper(0.5);
    let inputs = (
        IdealInputs {
            reference: Reference::Step {
                amplitude: 0.1,
                t0: 0.0,
            },
        },
        &plant,
    );
    let mut x = ([0.0, 0.0], ctl.initial_state());
    for k in 0..n {
        let m0 = Measurement {
            y: x.0[0],
            q_dot: x.0[1],
        };
        let t = k as f64 * 1e-4;
        let r0 = inputs.0.reference.sample(t);
        closed_loop_rk4_step(&plant, &ctl, &inputs, &mut x, &m0, r0, t, 1e-4);
    }
    x.0[0]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map(String::as_str).unwrap_or("f32-euler");
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let v = match kind {
        "f32-euler" => ticks::<f32>(n, Discretization::Euler) as f64,
        "f64-euler" => ticks::<f64>(n, Discretization::Euler),
        "f32-rk4" => ticks::<f32>(n, Discretization::Rk4) as f64,
        "f64-rk4" => ticks::<f64>(n, Discretization::Rk4),
        "loop-f64" => loop_steps(n),
        other => {
            eprintln!("unknown kind {other}");
            std::process::exit(2);
        }
    };
    println!("{v}");
}
