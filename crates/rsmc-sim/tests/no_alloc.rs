//! A counting global allocator proves that the simulation loop and the firmware update
//! allocate nothing per step: the number of allocations of a run does not depend on its
//! length, and a controller tick allocates nothing at all.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use rsmc_core::{Measurement, RefSample, RsmcNq, Sampled};
use rsmc_sim::sim::engine::simulate;
use rsmc_sim::{scenario::setup, Scenario};

struct Counting;

thread_local! {
    // per thread, so that tests running in parallel do not count each other
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn rsmc_spec(sc: &Scenario) -> &rsmc_sim::scenario::spec::RsmcSpec {
    match &sc.controller {
        rsmc_sim::scenario::spec::ControllerSpec::RsmcNq(c) => c,
        _ => panic!("an RSMC scenario"),
    }
}

fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(Cell::get);
    f();
    ALLOCS.with(Cell::get) - before
}

fn scenario(file: &str, duration: f64) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    let mut sc = Scenario::from_file(&p).unwrap();
    // the tail window must fit into the shorter run: set it first
    sc.set("simulation.metrics_tail", duration / 5.0).unwrap();
    sc.set("duration", duration).unwrap();
    sc
}

/// Allocations of `simulate` alone (setup done outside), for a run of `duration` seconds.
fn loop_allocations(file: &str, duration: f64) -> usize {
    let sc = scenario(file, duration);
    let plant = setup::plant(&sc);
    let ctl = setup::rsmc::<7, 0>(rsmc_spec(&sc));
    let mut env = setup::environment(&sc);
    let cfg = setup::loop_config(&sc);
    let x0 = setup::plant_x0(&sc);
    allocations(|| {
        let out = simulate(&plant, x0, &ctl, &mut env, &cfg);
        assert_eq!(out.status, rsmc_sim::sim::engine::Status::Completed);
        std::hint::black_box(out);
    })
}

#[test]
fn simulation_loop_allocates_nothing_per_step() {
    // noise-free and noisy (the sensor's RNG must not allocate either); continuous mode
    for file in ["paper-step.toml", "paper-sine-noise.toml"] {
        let short = loop_allocations(file, 0.01); // 100 steps
        let long = loop_allocations(file, 1.0); // 10 000 steps
        assert_eq!(short, long, "{file}: allocations grow with the run length");
        assert!(
            long <= 2,
            "{file}: {long} allocations (the pre-sized trace only)"
        );
    }
}

#[test]
fn sampled_mode_allocates_nothing_per_step() {
    let mut sc = scenario("paper-step.toml", 0.01);
    sc.set("simulation.mode", "sampled").unwrap();
    sc.simulation.dt = 1e-3;
    let run = |sc: &Scenario| {
        let plant = setup::plant(sc);
        let ctl = setup::rsmc::<7, 0>(rsmc_spec(sc));
        let mut env = setup::environment(sc);
        let cfg = setup::loop_config(sc);
        let x0 = setup::plant_x0(sc);
        allocations(|| {
            std::hint::black_box(simulate(&plant, x0, &ctl, &mut env, &cfg));
        })
    };
    let short = run(&sc);
    sc.duration = 2.0;
    assert_eq!(short, run(&sc));
}

#[test]
fn firmware_tick_allocates_nothing() {
    let mut ctl64 = Sampled::new(RsmcNq::<f64, 7>::paper(0.5), 1e-3);
    let mut ctl32 = Sampled::new(RsmcNq::<f32, 7>::paper(0.5), 1e-3);
    let n = allocations(|| {
        for k in 0..10_000 {
            let y = 1e-5 * k as f64;
            let r = RefSample {
                r: 0.1,
                ..Default::default()
            };
            std::hint::black_box(ctl64.tick(&Measurement { y, q_dot: 0.0 }, &r));
            let r32 = RefSample {
                r: 0.1f32,
                ..Default::default()
            };
            std::hint::black_box(ctl32.tick(
                &Measurement {
                    y: y as f32,
                    q_dot: 0.0,
                },
                &r32,
            ));
        }
    });
    assert_eq!(n, 0);
}
