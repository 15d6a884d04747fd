//! Benchmarks of the hot path, from one RBF evaluation to the whole 10-s paper step case.
//! Run: `cargo bench -p rsmc-sim --bench hot_loop` (docs/performance.md has the results).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use rsmc_core::controller::{Controller, Measurement};
use rsmc_core::{
    closed_loop_rk4_step, IdealInputs, Rbf, Real, RefSample, Reference, RsmcNq, Sampled, SingleLink,
};
use rsmc_sim::Scenario;

fn x_hat<T: Real>() -> [T; 2] {
    [T::lit(0.07), T::lit(-0.2)]
}

fn rbf(c: &mut Criterion) {
    let net = Rbf::<f64, 7>::paper();
    c.bench_function("rbf_h/f64/factored", |b| {
        b.iter(|| net.h(black_box(x_hat())))
    });
    c.bench_function("rbf_h/f64/direct", |b| {
        b.iter(|| net.h_direct(black_box(x_hat())))
    });
    let net32 = Rbf::<f32, 7>::paper();
    c.bench_function("rbf_h/f32/factored", |b| {
        b.iter(|| net32.h(black_box(x_hat())))
    });
}

fn observer_and_law(c: &mut Criterion) {
    let ctl = RsmcNq::<f64, 7>::paper(0.5);
    let x = ctl.initial_state();
    let m = Measurement {
        y: 0.071,
        q_dot: 0.0,
    };
    let r = RefSample {
        r: 0.1,
        ..Default::default()
    };
    c.bench_function("observer_derivative/f64", |b| {
        b.iter(|| {
            ctl.observer
                .derivative(black_box(&x), black_box(0.071), 1.3, 1.0, 0.0)
        })
    });
    c.bench_function("controller_output/f64", |b| {
        b.iter(|| ctl.output(black_box(&x), black_box(&m), black_box(&r)))
    });
}

/// The surroundings of the step benchmarks: an ideal sensor, no disturbance, the paper's step
/// to 0.1 rad at t = 0.
fn paper_step_inputs(plant: &SingleLink<f64>) -> (IdealInputs<f64>, &SingleLink<f64>) {
    let reference = Reference::Step {
        amplitude: 0.1,
        t0: 0.0,
    };
    (IdealInputs { reference }, plant)
}

/// One RK4 step of the full closed loop (plant 2 + x̂ 2 + Ŵ1 7 + Ŵ2 7 = 18 states), as the
/// engine takes it: the law and the first stage share h(x̂), u and σ(ỹ) are held.
fn closed_loop_step(c: &mut Criterion) {
    let plant = SingleLink::<f64>::textbook();
    let ctl = RsmcNq::<f64, 7>::paper(0.5);
    let inputs = paper_step_inputs(&plant);
    let x0 = ([0.03, 0.2], ctl.initial_state());
    let m0 = Measurement {
        y: 0.03,
        q_dot: 0.2,
    };
    let r0 = inputs.0.reference.sample(0.5);
    c.bench_function("closed_loop_rk4_step/f64", |b| {
        b.iter(|| {
            let mut x = *black_box(&x0);
            closed_loop_rk4_step(&plant, &ctl, &inputs, &mut x, &m0, r0, 0.5, 1e-4);
            x
        })
    });
}

/// One trajectory's steps as a chain (each step needs the last), against two independent
/// trajectories advanced in the same loop: if two cost less than twice one, one chain waits on
/// its own latency, and two chains' time per step is nearer the throughput bound. Both copies
/// are compiled for AVX2 and FMA as the engine's dispatched copy is; 1 000 steps per iteration.
fn step_chains(c: &mut Criterion) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        type X = ([f64; 2], <RsmcNq<f64, 7> as Controller<f64>>::State);
        let plant = SingleLink::<f64>::textbook();
        let ctl = RsmcNq::<f64, 7>::paper(0.5);
        let inputs = paper_step_inputs(&plant);
        #[target_feature(enable = "avx2,fma")]
        fn chains<const N: usize>(
            plant: &SingleLink<f64>,
            ctl: &RsmcNq<f64, 7>,
            inputs: &(IdealInputs<f64>, &SingleLink<f64>),
            x: &mut [X; N],
        ) {
            let dt = 1e-4;
            for k in 0..1000 {
                let t = k as f64 * dt;
                let r0 = inputs.0.reference.sample(t);
                for xi in x.iter_mut() {
                    let m0 = Measurement {
                        y: xi.0[0],
                        q_dot: xi.0[1],
                    };
                    closed_loop_rk4_step(plant, ctl, inputs, xi, &m0, r0, t, dt);
                }
            }
        }
        let x0: X = ([0.0, 0.0], ctl.initial_state());
        let x1: X = ([0.01, 0.0], ctl.initial_state());
        let mut g = c.benchmark_group("step_chains_1000");
        g.bench_function("one", |b| {
            b.iter(|| {
                let mut x = [*black_box(&x0)];
                // SAFETY: AVX2 and FMA checked above.
                unsafe { chains(&plant, &ctl, &inputs, &mut x) };
                x
            })
        });
        g.bench_function("two_interleaved", |b| {
            b.iter(|| {
                let mut x = [*black_box(&x0), *black_box(&x1)];
                // SAFETY: AVX2 and FMA checked above.
                unsafe { chains(&plant, &ctl, &inputs, &mut x) };
                x
            })
        });
        g.finish();
    }
}

fn firmware_tick(c: &mut Criterion) {
    let m64 = Measurement {
        y: 0.071,
        q_dot: 0.0,
    };
    let r64 = RefSample {
        r: 0.1,
        ..Default::default()
    };
    let mut t64 = Sampled::new(RsmcNq::<f64, 7>::paper(0.5), 1e-3);
    c.bench_function("sampled_update/f64/euler", |b| {
        b.iter(|| t64.tick(black_box(&m64), black_box(&r64)))
    });
    let m32 = Measurement {
        y: 0.071f32,
        q_dot: 0.0,
    };
    let r32 = RefSample {
        r: 0.1f32,
        ..Default::default()
    };
    let mut t32 = Sampled::new(RsmcNq::<f32, 7>::paper(0.5), 1e-3);
    c.bench_function("sampled_update/f32/euler", |b| {
        b.iter(|| t32.tick(black_box(&m32), black_box(&r32)))
    });
    t32.method = rsmc_core::controller::Discretization::Rk4;
    c.bench_function("sampled_update/f32/rk4", |b| {
        b.iter(|| t32.tick(black_box(&m32), black_box(&r32)))
    });
}

fn whole_run(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-step.toml");
    let sc = Scenario::from_file(&p).unwrap();
    let mut g = c.benchmark_group("paper_step_10s");
    g.sample_size(20);
    for dt in [1e-4, 1e-3] {
        let mut s = sc.clone();
        s.simulation.dt = dt;
        g.bench_function(format!("dt={dt:e}"), |b| {
            b.iter(|| rsmc_sim::run(black_box(&s)))
        });
    }
    // the engine's two instruction-set copies side by side on the same loop (the dispatched
    // one is the AVX2 + FMA copy on a CPU that has them)
    use rsmc_sim::scenario::{setup, spec::ControllerSpec};
    use rsmc_sim::sim::engine::{rows_of, simulate_into, simulate_into_portable};
    let ControllerSpec::RsmcNq(spec) = &sc.controller else {
        unreachable!("paper-step.toml is the RSMC")
    };
    let (plant, ctl, cfg) = (
        setup::plant(&sc),
        setup::rsmc::<7, 0>(spec),
        setup::loop_config(&sc),
    );
    for portable in [false, true] {
        let name = if portable { "portable" } else { "dispatched" };
        g.bench_function(format!("engine/{name}"), |b| {
            b.iter(|| {
                let mut env = setup::environment(&sc);
                let mut trace = rsmc_sim::sim::trace::Trace::with_capacity(rows_of(&cfg));
                let x0 = setup::plant_x0(&sc);
                if portable {
                    simulate_into_portable(&plant, x0, &ctl, &mut env, &cfg, &mut trace)
                } else {
                    simulate_into(&plant, x0, &ctl, &mut env, &cfg, &mut trace)
                }
            })
        });
    }
    g.finish();
}

/// The online STL monitor's cost: the 10-s paper run without rows kept, and with a requirement
/// monitored on its rows (every step, and every 10th — the default), side by side.
fn monitored_run(c: &mut Criterion) {
    use rsmc_sim::sim::record::Discard;
    use rsmc_sim::studies::requirement::Requirement;
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-step.toml");
    let sc = Scenario::from_file(&p).unwrap();
    let req = Requirement::parse(
        "always[1.5,10](abs(e) <= 0.002) and always(q <= 0.102) and always(abs(u) <= 50) \
         and always(abs(e) >= 0.002 -> eventually[0,0.5](abs(e) <= 0.002))",
    )
    .unwrap();
    let cancel = rsmc_sim::Cancel::never();
    // the monitor alone on 100 001 samples of (e, q, u)
    let f = req.formula().clone();
    c.bench_function("monitor_alone/100001_samples", |b| {
        b.iter(|| {
            let mut m = rsmc_sim::stl::Monitor::new(&f, 1e-4).unwrap();
            for k in 0..100_001 {
                let t = k as f64 * 1e-4;
                let e = 0.1 * (-5.0 * t).exp();
                m.push(black_box(&[e, 0.1 - e, 3.0 * e]));
            }
            m.robustness().unwrap()
        })
    });
    let mut g = c.benchmark_group("monitor_10s");
    g.sample_size(20);
    for every in [1usize, 10] {
        let mut s = sc.clone();
        s.simulation.output_every = every;
        g.bench_function(format!("discard/every={every}"), |b| {
            b.iter(|| rsmc_sim::run_guarded_into(black_box(&s), &mut Discard, &cancel))
        });
        g.bench_function(format!("monitored/every={every}"), |b| {
            b.iter(|| req.run(black_box(&s), false, &cancel).unwrap())
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    monitored_run,
    rbf,
    observer_and_law,
    closed_loop_step,
    step_chains,
    firmware_tick,
    whole_run
);
criterion_main!(benches);
