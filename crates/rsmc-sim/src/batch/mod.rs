//! The batched engine: [`LANES`] independent closed loops — the RSMC-NQ, the classic SMC or
//! the PID — advanced together, one trajectory per SIMD lane (structure of arrays), for Monte
//! Carlo, sweeps, tuning and falsification.
//!
//! * **The same arithmetic as the scalar engine**, operation for operation — RK4 with the law
//!   at the sample and u, σ(ỹ) held (docs/model.md §4), or in sampled-data mode the firmware
//!   update (forward Euler or RK4 against the held sample) and the plant alone in its RK4
//!   substeps (`Sampled`), the grid-RBF factorisation, the
//!   pairwise sums of f̂ and ĝ, both halves of the ĝ floor — except that exp, sin, tanh,
//!   the power law's |s|^p and a sine reference's or disturbance's come from [`crate::sim::vmath`]
//!   instead of libm. Tests hold every
//!   metric to 1e-9 relative of the
//!   scalar engine ([`crate::sim::engine`], the reference) on the paper's scenarios and on random
//!   samples.
//! * **Deterministic**: a lane's result depends on its scenario alone — not on the batch it is
//!   in, its position, the instruction set or the thread — because every lane runs the same
//!   IEEE operations (no fused multiply-add, no reductions across lanes). A short batch is
//!   padded with copies of its last scenario.
//! * **Two widths**: [`LANES`] = 32 for large batches, [`NARROW_LANES`] = 4 for short ones
//!   ([`chunk_len`] shares a study out between them); the same generic code, so the same bits.
//!   f32 lanes have the wide kernel only: a short f32 batch is padded to [`LANES`].
//!   A lane that has finished (or pads a short batch) is parked: at a cheap finite state with
//!   dt = 0, doing no bookkeeping, until its batch ends.
//! * **Two adaptive laws**: the published one of eq. (10) (the projection in its closed form),
//!   and the general path of `AdaptiveObserver::derivative_with` for a batch with a robust
//!   option (leakages towards the prior, dead zones, the smooth projection, composite
//!   adaptation, the regressor filter: h̄ N more states), operation for operation, its per-lane
//!   choices made by selects; with either, η fixed or adapted (η̂ one more state). A batch is
//!   of one law (`Shape`).
//! * **Two precisions** for the RSMC: f64 lanes (the default, all of the above) and f32 lanes
//!   (`simulation.precision = "f32"`): the same kernel written once over `precision::Lane`,
//!   with [`vmath32`]'s maths, the bookkeeping in f64 around it; bit-reproducible as the f64
//!   lanes are, and within the agreement docs/performance.md states ("f32 lanes") of them.
//!   The baselines run in f64 lanes only.
//! * **One binary for any x86-64**: the step is compiled three times, for AVX-512, for AVX2 and
//!   for the baseline, and the best the CPU has is chosen at run time ([`Isa::detect`]).
//! * The bookkeeping around the step: the metrics are accumulated in lanes (`metrics`), the
//!   scalar engine's operations on each lane, so the same bits. The inputs of every reference,
//!   disturbance and sensor (quantised and delayed too) are sampled in vector loops, and the
//!   sensors' noise and a white-noise disturbance are drawn in lanes (PCG by
//!   [`crate::sim::pcg`], Philox by [`crate::sim::philox`]). Only where `rand_distr`'s ziggurat cannot be read and some
//!   lane's disturbance is white noise are the inputs sampled per lane with the scalar
//!   engine's own types (a sine's sin and cos still vmath's, so the two paths give the same
//!   bits).
//!   Scenarios the kernel does not support ([`supports`]:
//!   the adaptive solver, an RBF node count other than the paper's [`BATCH_NODES`], the one
//!   the RSMC's kernel is compiled for) run on the scalar engine.
//!
//! The kernel records metrics, counters and the status, not traces. The files: this one, the
//! RSMC's step (both laws) and the dispatch; `baseline`, the classic SMC's and the PID's
//! step; `lanes`, the plant and the per-lane bookkeeping every controller's kernel shares;
//! `metrics`, the performance indices accumulated in lanes;
//! [`vmath`] and [`vmath32`], the lane-wise maths (exp, sin, tanh) they are written in;
//! `precision`, the lanes' scalar.

// Index loops over lanes and nodes read like the equations they implement (as in the core).
#![allow(clippy::needless_range_loop)]

mod baseline;
mod lanes;
mod metrics;
mod precision;
pub mod vmath32;

use crate::sim::vmath;

pub use lanes::ROW_SIGNALS;
use lanes::{ControllerLanes, LaneIo, Lanes};
use precision::Lane;

use rsmc_core::controller::Discretization;
use rsmc_core::observer::ObserverState;
use rsmc_core::{Rbf, ReachingLaw, Switching};

use crate::run::outcome_notes;
use crate::scenario::kinds::{LeakageKind, PrecisionKind, ProjectionKind, SolverKind, SwitchKind};
use crate::scenario::nodes::BATCH_NODES;
use crate::scenario::spec::{ControllerSpec, RsmcSpec, Scenario};
use crate::sim::cancel::Cancel;
use crate::sim::engine::{Mode, RunOutput};
use crate::RunResult;

/// Trajectories per batch: four AVX-512 registers of f64 per quantity (with eight, LLVM
/// unrolls the lane loops before it vectorises them and the SLP vectoriser leaves much
/// scalar).
pub const LANES: usize = 32;

/// The narrow batch: one AVX2 register of f64 per quantity, for batches of at most this many
/// (a CMA-ES generation of 8 over two cores, a short study), which the wide kernel would pad to
/// [`LANES`]. On AVX2 it costs about what the wide kernel costs per trajectory; eight lanes
/// cost twice as much (LLVM unrolls before it vectorises, as above).
pub const NARROW_LANES: usize = 4;

/// A quantity of every lane of an `L`-lane batch, on a 64-byte boundary: a vector load or store
/// of a lane array then never straddles two cache lines (a split access costs the core two, and
/// an `[f64; L]` alone sits wherever the stack or the allocator put its struct).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
struct V<T, const L: usize>([T; L]);

impl<T, const L: usize> std::ops::Deref for V<T, L> {
    type Target = [T; L];
    #[inline(always)]
    fn deref(&self) -> &[T; L] {
        &self.0
    }
}

impl<T, const L: usize> std::ops::DerefMut for V<T, L> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T; L] {
        &mut self.0
    }
}

/// How many of `n` scenarios each of `tasks` parallel tasks should take: enough to keep every
/// task busy; a share of at most half of [`LANES`] goes in batches of [`NARROW_LANES`], which
/// run on the narrow kernel at about the wide one's cost per trajectory (docs/performance.md),
/// rather than in one wide batch padded to [`LANES`]. In f32 lanes (`f32_lanes`, which have
/// the wide kernel only) such a share is one batch, padded once.
pub fn chunk_len(n: usize, tasks: usize, f32_lanes: bool) -> usize {
    let share = n.div_ceil(tasks.max(1)).max(1);
    match (share <= LANES / 2, f32_lanes) {
        (true, false) => share.min(NARROW_LANES),
        (true, true) => share,
        (false, _) => LANES,
    }
}

/// Whether `sc` runs in f32 lanes (`simulation.precision = "f32"`), for [`chunk_len`].
pub fn f32_lanes(sc: &Scenario) -> bool {
    sc.simulation.precision == PrecisionKind::F32
}

/// The instruction set the step runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512 F + DQ.
    Avx512,
    /// AVX2.
    Avx2,
    /// Whatever the target's baseline is (SSE2 on x86-64).
    Portable,
}

impl Isa {
    /// The best the running CPU supports.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }
}

/// Why the batched kernel cannot run `sc` (then the scalar engine does).
pub fn supports(sc: &Scenario) -> Result<(), String> {
    group_of(sc).map(|_| ())
}

/// The batch `sc` can join: the RSMC's [`Shape`] or a baseline's, or why it runs on the
/// scalar engine.
fn group_of(sc: &Scenario) -> Result<Group, String> {
    if sc.simulation.solver != SolverKind::Rk4 {
        return Err("the batched kernel runs the rk4 solver only".into());
    }
    let sampled = (sc.simulation.mode == Mode::Sampled).then(|| Sampled {
        substeps: sc.simulation.plant_substeps.max(1),
        rk4: sc.simulation.discretization == Discretization::Rk4,
    });
    let ControllerSpec::RsmcNq(c) = &sc.controller else {
        if sc.simulation.precision != PrecisionKind::F64 {
            return Err("f32 lanes are the RSMC kernel's only".into());
        }
        let law = baseline::law_of(&sc.controller)?;
        return Ok(Group::Baseline(baseline::BaselineShape { law, sampled }));
    };
    if c.rbf.nodes != BATCH_NODES {
        return Err(format!(
            "the batched kernel is compiled for {BATCH_NODES} RBF nodes, not {}",
            c.rbf.nodes
        ));
    }
    Ok(Group::Rsmc(Shape {
        sampled,
        f32: sc.simulation.precision == PrecisionKind::F32,
        ..shape_of(c)
    }))
}

/// Scenarios that can share a batch: the same controller, of the same shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Group {
    Rsmc(Shape),
    Baseline(baseline::BaselineShape),
}

/// What the vector code must share across the lanes of a batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Shape {
    /// The reaching law has the −μs term (exponential or power).
    exponential: bool,
    /// The power reaching law: −η|s|^p σ(s) − μs.
    power: bool,
    switching: SwitchKind,
    robust: SwitchKind,
    /// The adaptive law with a robust option (a leakage towards the prior, a dead zone, the
    /// smooth projection, composite adaptation): the general path of
    /// `AdaptiveObserver::derivative_with`, else the published law.
    general: bool,
    /// η of the reaching law adapted (η̂ a state, `EtaAdaptation`), else fixed.
    adaptive_eta: bool,
    /// The regressor filter: h̄ (N more states, h̄̇ = h − a h̄) is the regressor φ of eq. (10)
    /// (on the general path, whose projection keeps h as the core's does).
    filtered: bool,
    /// Sampled-data mode (`Mode::Sampled`), else the continuous one.
    sampled: Option<Sampled>,
    /// f32 lanes (`simulation.precision = "f32"`), else f64.
    f32: bool,
}

/// Sampled-data mode as the engine runs it: the controller's firmware update
/// (`Controller::step`: the law, then its state over dt by forward Euler or by RK4 against the
/// sample held), then the plant alone over dt in `substeps` RK4 steps, u held (ZOH).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Sampled {
    substeps: usize,
    rk4: bool,
}

fn shape_of(c: &RsmcSpec) -> Shape {
    let o = &c.observer;
    Shape {
        exponential: matches!(
            c.reaching,
            ReachingLaw::Exponential { .. } | ReachingLaw::Power { .. }
        ),
        power: matches!(c.reaching, ReachingLaw::Power { .. }),
        switching: crate::scenario::spec::switching_kind(&c.switching),
        robust: o.robust_switch,
        general: o.leakage1 != LeakageKind::EZero
            || o.leakage2 != LeakageKind::EZero
            || o.dead_zone1 != 0.0
            || o.dead_zone2 != 0.0
            || o.projection != ProjectionKind::Hard
            || o.composite != 0.0
            || o.regressor_filter,
        adaptive_eta: c.adaptive_eta,
        filtered: o.regressor_filter,
        sampled: None,
        f32: false,
    }
}

fn rsmc_of(sc: &Scenario) -> &RsmcSpec {
    match &sc.controller {
        ControllerSpec::RsmcNq(c) => c,
        _ => unreachable!("checked by supports()"),
    }
}

/// Runs `scenarios` on the batched kernel, [`LANES`] at a time (a short run of them in
/// batches of [`NARROW_LANES`]; f32 lanes always [`LANES`] at a time) on the given
/// instruction set, in order; a scenario it does not support runs on the scalar engine.
/// Results carry metrics, counters, status and notes, and an empty trace.
///
/// `cancel` is polled as the lanes go; a triggered token ends the remaining runs as
/// interrupted.
pub fn run_many(scenarios: &[Scenario], isa: Isa, cancel: &Cancel) -> Vec<RunResult> {
    run_many_monitored(scenarios, None, isa, cancel)
        .into_iter()
        .map(|(r, _)| r)
        .collect()
}

/// [`run_many`] with requirement `f` monitored on every run's rows, online (the scalar engine's
/// rows: every `simulation.output_every` steps and the final instant): each result with ρ(0)
/// of its rows, `None` where the formula reads a signal outside [`ROW_SIGNALS`], its bounds do
/// not fit the rows' period, or the scenario ran on the scalar engine. A run that did not
/// complete has the ρ of the rows it reached (the caller judges it by its status).
pub fn run_many_monitored(
    scenarios: &[Scenario],
    f: Option<&crate::stl::Formula>,
    isa: Isa,
    cancel: &Cancel,
) -> Vec<(RunResult, Option<f64>)> {
    let mut out = Vec::with_capacity(scenarios.len());
    let mut i = 0;
    while i < scenarios.len() {
        let sc = &scenarios[i];
        let Ok(group) = group_of(sc) else {
            out.push((
                crate::run_guarded_into(sc, &mut crate::sim::record::Discard, cancel),
                None,
            ));
            i += 1;
            continue;
        };
        // the longest run of supported scenarios of one group, at most LANES
        let mut end = i + 1;
        while end < scenarios.len()
            && end - i < LANES
            && group_of(&scenarios[end]).as_ref() == Ok(&group)
        {
            end += 1;
        }
        // a short run in narrow batches, as chunk_len shares out a study
        let f32_group = matches!(group, Group::Rsmc(shape) if shape.f32);
        for chunk in scenarios[i..end].chunks(chunk_len(end - i, 1, f32_group)) {
            out.extend(run_batch(chunk, group, f, isa, cancel));
        }
        i = end;
    }
    out
}

/// Runs the valid entries of `items` by [`run_many`] and puts each result back in its place;
/// an invalid entry keeps its error. The one "run these scenarios, fall back where
/// unsupported, keep order" of the studies (Monte Carlo samples, sweep points, tuning plants).
pub fn run_each<E>(
    items: Vec<Result<Scenario, E>>,
    isa: Isa,
    cancel: &Cancel,
) -> Vec<Result<RunResult, E>> {
    let ok: Vec<Scenario> = items
        .iter()
        .filter_map(|s| s.as_ref().ok().cloned())
        .collect();
    let mut results = run_many(&ok, isa, cancel).into_iter();
    items
        .into_iter()
        .map(|s| {
            s.map(|_| {
                results
                    .next()
                    .expect("run_many returns one result per scenario")
            })
        })
        .collect()
}

/// Runs up to [`LANES`] supported scenarios of one group together.
fn run_batch(
    batch: &[Scenario],
    group: Group,
    f: Option<&crate::stl::Formula>,
    isa: Isa,
    cancel: &Cancel,
) -> Vec<(RunResult, Option<f64>)> {
    let outputs = match group {
        Group::Rsmc(shape) => {
            let job = Job {
                batch,
                f,
                isa,
                shape,
                cancel,
            };
            job.call()
        }
        Group::Baseline(shape) if batch.len() <= NARROW_LANES => {
            baseline::run::<NARROW_LANES>(batch, shape, f, isa, cancel)
        }
        Group::Baseline(shape) => baseline::run::<LANES>(batch, shape, f, isa, cancel),
    };
    batch
        .iter()
        .zip(outputs)
        .map(|(sc, (output, rho))| {
            let mut notes = Vec::new();
            if matches!(group, Group::Rsmc(shape) if shape.robust == SwitchKind::Tanh) {
                notes.push(format!(
                    "robust term: sign(ỹ) smoothed to tanh(ỹ/{:e}) in observer and control law",
                    rsmc_of(sc).observer.robust_eps
                ));
            }
            outcome_notes(&output, &mut notes);
            let r = RunResult {
                scenario: sc.clone(),
                controller: sc.controller.display_name().to_string(),
                output,
                notes,
            };
            (r, rho)
        })
        .collect()
}

struct Job<'a> {
    batch: &'a [Scenario],
    f: Option<&'a crate::stl::Formula>,
    isa: Isa,
    shape: Shape,
    cancel: &'a Cancel,
}

impl Job<'_> {
    fn call(self) -> Vec<(RunOutput, Option<f64>)> {
        match (self.shape.f32, self.batch.len() <= NARROW_LANES) {
            (false, true) => self.run::<f64, NARROW_LANES>(),
            (false, false) => self.run::<f64, LANES>(),
            // a short batch of f32 lanes runs padded to LANES: a narrow f32 kernel took the
            // crate's debug build from 367 to 586 s (docs/performance.md, "f32 lanes")
            (true, _) => self.run::<f32, LANES>(),
        }
    }

    fn run<T: Lane, const L: usize>(self) -> Vec<(RunOutput, Option<f64>)> {
        let mut k = Kernel::<T, BATCH_NODES, L>::new(self.batch, self.shape, self.cancel.clone());
        if let Some(f) = self.f {
            k.p.monitor(self.batch, f);
        }
        k.run(self.isa, self.batch.len());
        k.p.outputs(self.batch.len())
    }
}

/// An RSMC batch: its per-lane parameters and observer state, around the shared plant and
/// bookkeeping ([`Lanes`]).
struct Kernel<T, const N: usize, const L: usize> {
    /// The plant and the bookkeeping.
    p: Lanes<T, L>,
    /// x̂, Ŵ1, Ŵ2.
    st: ObserverLanes<T, N, L>,
    // controller
    lambda: V<T, L>,
    eta: V<T, L>,
    mu: V<T, L>,
    /// The power reaching law's exponent p (1 for the other laws, unused there).
    p_exp: V<T, L>,
    width: V<T, L>,
    u_max: V<T, L>,
    k1: V<T, L>,
    k2: V<T, L>,
    dsum: V<T, L>,
    f1: V<T, L>,
    f2: V<T, L>,
    kappa1: V<T, L>,
    kappa2: V<T, L>,
    g_min: V<T, L>,
    robust_eps: V<T, L>,
    // the general adaptive law (Shape::general), per weight vector: the dead zone's d₀, the
    // leakage's coefficient (κ, σ, σ₀ or ν), 1 where it scales with |ε| (e_zero, e_prior), 1
    // for switching σ, its M₀, the prior W⁰ (uniform over the nodes; 0 for e_zero); and the
    // projection: 1 for the smooth one, its g_max and band δ
    dz: [V<T, L>; 2],
    leak_c: [V<T, L>; 2],
    leak_scaled: [V<T, L>; 2],
    leak_switching: [V<T, L>; 2],
    m0: [V<T, L>; 2],
    prior: [V<T, L>; 2],
    smooth: V<T, L>,
    g_max: V<T, L>,
    band: V<T, L>,
    // composite adaptation's γ_c (0: none)
    composite: V<T, L>,
    // the regressor filter's pole a (Shape::filtered)
    filter_a: V<T, L>,
    // η's adaptation (Shape::adaptive_eta): γ, the band ε, η_min, η_max
    eta_gamma: V<T, L>,
    eta_band: V<T, L>,
    eta_min: V<T, L>,
    eta_max: V<T, L>,
    // the grid RBF: k = 1/(2b²), first centre, spacing, γ_j = exp(−2k c_j²)
    rk: V<T, L>,
    c0: V<T, L>,
    delta: V<T, L>,
    gamma: [V<T, L>; N],
    rbf: Vec<Rbf<T, N>>,
    shape: Shape,
}

/// The observer's state in lanes, η̂ (η where it is not adapted) and the filtered regressor h̄
/// (0 without the filter).
struct ObserverLanes<T, const N: usize, const L: usize> {
    xh1: V<T, L>,
    xh2: V<T, L>,
    w1: [V<T, L>; N],
    w2: [V<T, L>; N],
    eta_hat: V<T, L>,
    hb: [V<T, L>; N],
}

impl<T: Lane, const N: usize, const L: usize> ControllerLanes for ObserverLanes<T, N, L> {
    fn finite(&self, l: usize) -> bool {
        self.xh1[l].is_finite()
            && self.xh2[l].is_finite()
            && self.eta_hat[l].is_finite()
            && (0..N).all(|jn| {
                self.w1[jn][l].is_finite()
                    && self.w2[jn][l].is_finite()
                    && self.hb[jn][l].is_finite()
            })
    }

    /// x̂ = 0, Ŵ = 0, η̂ = 0, h̄ = 0: inside the grid factorisation's range, so that a parked lane
    /// never sends the batch down the direct-formula path.
    fn park(&mut self, l: usize) {
        self.xh1[l] = T::zero();
        self.xh2[l] = T::zero();
        self.eta_hat[l] = T::zero();
        for jn in 0..N {
            self.w1[jn][l] = T::zero();
            self.w2[jn][l] = T::zero();
            self.hb[jn][l] = T::zero();
        }
    }
}

/// Everything of the law at the sample that the stages hold.
struct Held<T, const L: usize> {
    u: V<T, L>,
    sigma_y: V<T, L>,
}

/// The derivative of every lane's state: plant, x̂, Ŵ1, Ŵ2, η̂ (written only where η is
/// adapted), h̄ (written only with the regressor filter).
struct Deriv<T, const N: usize, const L: usize> {
    p: [V<T, L>; 2],
    o: [V<T, L>; 2],
    w1: [V<T, L>; N],
    w2: [V<T, L>; N],
    eta: V<T, L>,
    hb: [V<T, L>; N],
}

impl<T: Lane, const N: usize, const L: usize> Deriv<T, N, L> {
    #[inline(always)]
    fn zero() -> Self {
        Deriv {
            p: [splat(T::zero()); 2],
            o: [splat(T::zero()); 2],
            w1: [splat(T::zero()); N],
            w2: [splat(T::zero()); N],
            eta: splat(T::zero()),
            hb: [splat(T::zero()); N],
        }
    }
}

/// Buffers the step writes in full before it reads them, kept across steps (zeroing them at
/// every step cost an eighth of the instructions).
struct Scratch<T, const N: usize, const L: usize> {
    k1: Deriv<T, N, L>,
    k2: Deriv<T, N, L>,
    k3: Deriv<T, N, L>,
    k4: Deriv<T, N, L>,
    h0: [V<T, L>; N],
}

impl<T: Lane, const N: usize, const L: usize> Scratch<T, N, L> {
    fn new() -> Box<Self> {
        Box::new(Scratch {
            k1: Deriv::zero(),
            k2: Deriv::zero(),
            k3: Deriv::zero(),
            k4: Deriv::zero(),
            h0: [splat(T::zero()); N],
        })
    }
}

/// What the later stages read from the sample, and x1d, ẋ1d at the stage's time (read by
/// composite adaptation and η's adaptation).
#[derive(Clone, Copy)]
struct StageInputs<'a, T, const L: usize> {
    r: &'a V<T, L>,
    r_dot: &'a V<T, L>,
    y: &'a V<T, L>,
    noise: &'a V<T, L>,
    transparent: &'a [bool; L],
    u_applied: &'a V<T, L>,
    held: &'a Held<T, L>,
}

#[inline(always)]
fn splat<T: Copy, const L: usize>(x: T) -> V<T, L> {
    V([x; L])
}

/// A lane vector of `f(l)` for every lane, rounded to the lanes' precision (exact in f64).
fn lanes<T: Lane, const L: usize>(f: impl Fn(usize) -> f64) -> V<T, L> {
    V(std::array::from_fn(|l| T::lit(f(l))))
}

/// One component of the RK4 combination x + h/6 (k1 + 2 (k2 + k3) + k4), `six` = h/6, in the
/// order of `OdeState::rk4_combine`.
#[inline(always)]
fn rk4_comb<T: Lane>(x: T, six: T, a: T, b: T, c: T, d: T) -> T {
    x + six * (a + T::lit(2.0) * (b + c) + d)
}

#[inline(always)]
fn sign<T: Lane>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// `rsmc_core::observer::dead_zone`: the continuous dead zone of width `d0` (none for 0).
#[inline(always)]
fn dead_zone<T: Lane>(e: T, d0: T) -> T {
    let (above, below) = (e - d0, e + d0);
    let lower = if e < -d0 { below } else { T::zero() };
    let outside = if e > d0 { above } else { lower };
    if d0 > T::zero() {
        outside
    } else {
        e
    }
}

/// F1 or F2 as the kernel uses it: 0 for a frozen network (as `setup::rsmc` builds it).
fn gain(o: &crate::scenario::spec::ObserverSpec, f: f64) -> f64 {
    if o.adapt {
        f
    } else {
        0.0
    }
}

/// `rsmc_core::real::finite_or_zero`.
#[inline(always)]
fn finite_or_zero<T: Lane>(x: T) -> T {
    if x.is_nan() {
        T::zero()
    } else if x.is_infinite() {
        if x > T::zero() {
            T::max_value()
        } else {
            T::min_value()
        }
    } else {
        x
    }
}

/// `finish_u` and the actuator, from a law's raw output: (the finite command, u after the
/// controller's limit, u applied after the actuator's, saturated by either, non-finite raw).
/// max/min, not clamp: clamp's min ≤ max assertion is a branch, which keeps a lane loop
/// scalar; for the finite command and a limit > 0 (validated) the two give the same value.
#[inline(always)]
#[allow(clippy::manual_clamp)]
fn finish<T: Lane>(raw: T, u_max: T, act_max: T) -> (T, T, T, bool, bool) {
    let cmd = finite_or_zero(raw);
    let uu = if u_max == T::infinity() {
        cmd
    } else {
        cmd.max(-u_max).min(u_max)
    };
    let ua = if act_max == T::infinity() {
        uu
    } else {
        uu.max(-act_max).min(act_max)
    };
    (cmd, uu, ua, (uu != cmd) | (ua != uu), !raw.is_finite())
}

impl<T: Lane, const N: usize, const L: usize> Kernel<T, N, L> {
    fn new(batch: &[Scenario], shape: Shape, cancel: Cancel) -> Self {
        // pad to L with copies of the last scenario
        let lane = |l: usize| &batch[l.min(batch.len() - 1)];
        let c = |l: usize| rsmc_of(lane(l));
        let rbf: Vec<Rbf<f64, N>> = (0..L)
            .map(|l| {
                let b = &c(l).rbf;
                Rbf::<f64, N>::grid(b.centre_min, b.centre_max, b.b)
            })
            .collect();
        let rk: V<f64, L> = V(std::array::from_fn(|l| {
            let b = c(l).rbf.b;
            1.0 / (2.0 * b * b)
        }));
        let delta: V<f64, L> = V(std::array::from_fn(|l| {
            let b = &c(l).rbf;
            (b.centre_max - b.centre_min) / (N as f64 - 1.0)
        }));
        let gamma: [V<f64, L>; N] = std::array::from_fn(|jn| {
            V(std::array::from_fn(|l| {
                let cj = rbf[l].centres[jn][0];
                (-2.0 * rk[l] * cj * cj).exp()
            }))
        });
        let initial: Vec<ObserverState<f64, N, 0>> = (0..L)
            .map(|l| {
                let o = &c(l).observer;
                let mut s = ObserverState::<f64, N, 0>::with_g0(&rbf[l], o.x_hat0, o.g_hat0);
                s.w1 = [o.w1_0; N];
                s
            })
            .collect();
        let eta_mu = |l: usize| match c(l).reaching {
            ReachingLaw::Constant { eta } => (eta, 0.0),
            ReachingLaw::Exponential { eta, mu } | ReachingLaw::Power { eta, mu, .. } => (eta, mu),
        };
        let width = |l: usize| match c(l).switching {
            Switching::Sign => 1.0,
            Switching::Tanh { width } | Switching::Saturation { width } => width,
        };
        // the leakage of weight vector i (0: Ŵ1, 1: Ŵ2) of lane l, as `setup::rsmc` builds it
        let leak = |l: usize, i: usize| {
            let o = &c(l).observer;
            let (kind, kappa, sigma, m0) = if i == 0 {
                (o.leakage1, o.kappa1, o.sigma1, o.m0_1)
            } else {
                (o.leakage2, o.kappa2, o.sigma2, o.m0_2)
            };
            let prior = if i == 0 {
                initial[l].w1[0]
            } else {
                initial[l].w2[0]
            };
            // (coefficient, scaled by |ε|, switching σ, M₀, prior)
            match kind {
                LeakageKind::EZero => (kappa, 1.0, 0.0, m0, 0.0),
                LeakageKind::Sigma => (sigma, 0.0, 0.0, m0, prior),
                LeakageKind::SwitchingSigma => (sigma, 0.0, 1.0, m0, prior),
                LeakageKind::EPrior => (sigma, 1.0, 0.0, m0, prior),
            }
        };
        let per_w = |f: &dyn Fn(usize, usize) -> f64| -> [V<T, L>; 2] {
            [lanes(|l| f(l, 0)), lanes(|l| f(l, 1))]
        };
        let composite: V<f64, L> = V(std::array::from_fn(|l| c(l).observer.composite));
        // the direct formula's network (the fallback) in the lanes' precision
        let rbf_t: Vec<Rbf<T, N>> = (0..L)
            .map(|l| {
                let b = &c(l).rbf;
                Rbf::<T, N>::grid(T::lit(b.centre_min), T::lit(b.centre_max), T::lit(b.b))
            })
            .collect();
        let mut p = Lanes::new(batch, cancel);
        // composite adaptation's s_y and η̂'s rate read x1d, ẋ1d at every stage's time
        p.stage_references = shape.adaptive_eta || composite.iter().any(|&g| g != 0.0);
        // in sampled-data mode the stages' plant parts are dropped (d_stage stays 0) and the
        // plant's substeps read d themselves
        p.stage_disturbance = shape.sampled.is_none();
        Kernel {
            p,
            st: ObserverLanes {
                xh1: lanes(|l| initial[l].x_hat[0]),
                xh2: lanes(|l| initial[l].x_hat[1]),
                w1: std::array::from_fn(|jn| lanes(|l| initial[l].w1[jn])),
                w2: std::array::from_fn(|jn| lanes(|l| initial[l].w2[jn])),
                // η̂(0) = η, as `setup::rsmc` starts it
                eta_hat: lanes(|l| c(l).reaching.eta()),
                // h̄(0) = 0 (`ObserverState::with_g0`)
                hb: [splat(T::zero()); N],
            },
            lambda: lanes(|l| c(l).lambda),
            eta: lanes(|l| eta_mu(l).0),
            mu: lanes(|l| eta_mu(l).1),
            p_exp: lanes(|l| match c(l).reaching {
                ReachingLaw::Power { p, .. } => p,
                _ => 1.0,
            }),
            width: lanes(width),
            u_max: lanes(|l| c(l).u_max.unwrap_or(f64::INFINITY)),
            k1: lanes(|l| c(l).observer.k1),
            k2: lanes(|l| c(l).observer.k2),
            dsum: lanes(|l| c(l).observer.d1 + c(l).observer.d2),
            f1: lanes(|l| gain(&c(l).observer, c(l).observer.f1)),
            f2: lanes(|l| gain(&c(l).observer, c(l).observer.f2)),
            kappa1: lanes(|l| c(l).observer.kappa1),
            kappa2: lanes(|l| c(l).observer.kappa2),
            g_min: lanes(|l| c(l).observer.g_min),
            robust_eps: lanes(|l| c(l).observer.robust_eps),
            dz: per_w(&|l, i| {
                let o = &c(l).observer;
                if i == 0 {
                    o.dead_zone1
                } else {
                    o.dead_zone2
                }
            }),
            leak_c: per_w(&|l, i| leak(l, i).0),
            leak_scaled: per_w(&|l, i| leak(l, i).1),
            leak_switching: per_w(&|l, i| leak(l, i).2),
            m0: per_w(&|l, i| leak(l, i).3),
            prior: per_w(&|l, i| leak(l, i).4),
            smooth: lanes(|l| (c(l).observer.projection == ProjectionKind::Smooth) as u8 as f64),
            g_max: lanes(|l| c(l).observer.g_max),
            band: lanes(|l| c(l).observer.projection_band),
            composite: V(composite.map(T::lit)),
            filter_a: lanes(|l| c(l).observer.filter_a),
            eta_gamma: lanes(|l| c(l).eta_gamma),
            eta_band: lanes(|l| c(l).eta_band),
            eta_min: lanes(|l| c(l).eta_min),
            eta_max: lanes(|l| c(l).eta_max),
            rk: V(rk.map(T::lit)),
            c0: lanes(|l| c(l).rbf.centre_min),
            delta: V(delta.map(T::lit)),
            gamma: gamma.map(|g| V(g.map(T::lit))),
            rbf: rbf_t,
            shape,
        }
    }

    /// h(x̂) for every lane: the grid factorisation of `rsmc_core::rbf::Rbf::h`, with its
    /// fallback to the direct formula where the factors could overflow.
    #[inline(always)]
    fn h(&self, x1: &V<T, L>, x2: &V<T, L>, out: &mut [V<T, L>; N]) {
        let mut direct = false;
        let mut a: V<T, L> = splat(T::lit(0.0));
        let mut rho: V<T, L> = splat(T::lit(0.0));
        for l in 0..L {
            let (a_arg, rho_arg, ok) = self.h_args(l, x1[l], x2[l]);
            direct |= !ok;
            a[l] = a_arg;
            rho[l] = rho_arg;
        }
        // the two exps a step at a time across the lanes: independent chains for the core
        T::v_exp_in_range_each(&mut a);
        T::v_exp_in_range_each(&mut rho);
        // the nodes inside the lane loop, not around it: around it, LLVM unrolls the lane loop
        // and vectorises the node loop instead, with gathers (a seventh of the step's time
        // on AVX-512)
        for l in 0..L {
            let h = self.h_from(l, a[l], rho[l]);
            for jn in 0..N {
                out[jn][l] = h[jn];
            }
        }
        if direct {
            self.h_direct_where_needed(x1, x2, out);
        }
    }

    #[cold]
    fn h_direct_where_needed(&self, x1: &V<T, L>, x2: &V<T, L>, out: &mut [V<T, L>; N]) {
        for l in 0..L {
            if !self.h_args(l, x1[l], x2[l]).2 {
                let h = self.rbf[l].h_direct([x1[l], x2[l]]);
                for jn in 0..N {
                    out[jn][l] = h[jn];
                }
            }
        }
    }

    /// f̂ and ĝ: `rsmc_core::rbf::dot2`, lane by lane with the core's pairwise sum (the
    /// products as `[V; N]` arrays, zeroed before they were filled, cost two 1.8-KB `memset`
    /// calls a step).
    #[inline(always)]
    fn dot2(w1: &[V<T, L>; N], w2: &[V<T, L>; N], h: &[V<T, L>; N]) -> (V<T, L>, V<T, L>) {
        let mut f_hat: V<T, L> = splat(T::lit(0.0));
        let mut g_hat: V<T, L> = splat(T::lit(0.0));
        for l in 0..L {
            let pa: [T; N] = std::array::from_fn(|jn| w1[jn][l] * h[jn][l]);
            let pb: [T; N] = std::array::from_fn(|jn| w2[jn][l] * h[jn][l]);
            f_hat[l] = rsmc_core::rbf::tree_sum(pa);
            g_hat[l] = rsmc_core::rbf::tree_sum(pb);
        }
        (f_hat, g_hat)
    }

    /// The arguments of the grid factorisation's two exps of lane `l` at (x1, x2), and whether
    /// they are in range (else the caller redoes the lane with the direct formula); 0 where not.
    #[inline(always)]
    fn h_args(&self, l: usize, x1: T, x2: T) -> (T, T, bool) {
        let k = self.rk[l];
        let s = x1 + x2;
        let two_k = k + k;
        let a_arg = -k * (x1 * x1 + x2 * x2) + two_k * self.c0[l] * s;
        let rho_arg = two_k * self.delta[l] * s;
        // `&`, not `&&`: a short circuit is a branch, and a branch keeps a lane loop scalar
        let ok = (a_arg.abs() < T::lit(60.0)) & ((rho_arg * T::lit(N as f64)).abs() < T::lit(60.0));
        let zero = T::lit(0.0);
        (
            if ok { a_arg } else { zero },
            if ok { rho_arg } else { zero },
            ok,
        )
    }

    /// h of lane `l` from the factorisation's two exps A and ρ: ρ^j by the core's product tree,
    /// scaled by A·γ_j.
    #[inline(always)]
    fn h_from(&self, l: usize, a: T, rho: T) -> [T; N] {
        let mut h = [T::lit(1.0); N];
        if N > 1 {
            h[1] = rho;
        }
        for jn in 2..N {
            h[jn] = h[jn / 2] * h[jn - jn / 2];
        }
        for jn in 0..N {
            h[jn] *= a * self.gamma[jn][l];
        }
        h
    }

    /// x̂ of lane `l` at a later stage: x̂ + c·k.
    #[inline(always)]
    fn stage_xh(&self, l: usize, c: T, k: &Deriv<T, N, L>) -> (T, T) {
        (
            self.st.xh1[l] + c * k.o[0][l],
            self.st.xh2[l] + c * k.o[1][l],
        )
    }

    /// The observer derivative of lane `l` (`AdaptiveObserver::derivative_with`) into `out`:
    /// the published law, or with `G` the general one (a robust option in the batch's shape);
    /// `r` = (x1d, ẋ1d) at the stage's time, for composite adaptation's s_y. With `F` (the
    /// regressor filter, on the general path only) `phi` is h̄ at the stage, the regressor of
    /// eq. (10), and h̄̇ = h − a h̄ is written too; without, `phi` is `h`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn obs_lane<const G: bool, const F: bool>(
        &self,
        l: usize,
        x1: T,
        x2: T,
        w1: &[T; N],
        w2: &[T; N],
        h: &[T; N],
        phi: &[T; N],
        f_hat: T,
        g_hat: T,
        y: T,
        r: (T, T),
        u: T,
        sigma_y: T,
        out: &mut Deriv<T, N, L>,
    ) {
        // eq. (8), with −v1 − v2 = (D1 + D2) σ(ỹ) from eq. (9)
        let yt = y - x1;
        out.o[0][l] = x2 + self.k1[l] * yt;
        out.o[1][l] = f_hat + g_hat * u + self.dsum[l] * sigma_y + self.k2[l] * yt;
        // eq. (10)
        if G {
            // s on the measured angle, s + λỹ (`RsmcNq::stage`; 0 without composite
            // adaptation, as there)
            let s_y = self.lambda[l] * (y - r.0) + (x2 - r.1);
            let s_y = if self.composite[l] != T::lit(0.0) {
                s_y
            } else {
                T::lit(0.0)
            };
            self.weights_general(l, yt, u, s_y, w1, w2, h, phi, g_hat, out);
            if F {
                for jn in 0..N {
                    out.hb[jn][l] = h[jn] - self.filter_a[l] * phi[jn];
                }
            }
        } else {
            self.weights_published(l, yt, u, w1, w2, h, g_hat, out)
        }
    }

    /// The weight rates of the general path of `AdaptiveObserver::derivative_with` for lane `l` (ỹ = `yt`), operation for
    /// operation, with every per-lane choice (the leakage's kind, the projection) made by
    /// selects so that the loop over lanes stays one vector body: the dead zone on ỹ, the
    /// leakage towards the prior (e_zero's prior is 0, and w − 0 is w), switching σ's norm
    /// ‖Ŵ − W⁰‖, the hard or the smooth projection of ĝ, and composite adaptation's term
    /// γ_c·s_y in Ŵ1's law; `phi` the regressor of the rates (h, or h̄ with the filter), the
    /// projection's h the network's.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn weights_general(
        &self,
        l: usize,
        yt: T,
        u: T,
        s_y: T,
        w1: &[T; N],
        w2: &[T; N],
        h: &[T; N],
        phi: &[T; N],
        g_hat: T,
        out: &mut Deriv<T, N, L>,
    ) {
        let e1 = dead_zone(yt, self.dz[0][l]);
        let e2 = dead_zone(yt, self.dz[1][l]);
        let a1 = e1 + self.composite[l] * s_y;
        let a2 = e2 * u;
        let b1 = self.leak_coefficient(l, 0, e1.abs(), w1);
        let b2 = self.leak_coefficient(l, 1, e2.abs(), w2);
        let (p1, p2) = (self.prior[0][l], self.prior[1][l]);
        let mut w2d = [T::lit(0.0); N];
        for jn in 0..N {
            out.w1[jn][l] = self.f1[l] * (phi[jn] * a1 - b1 * (w1[jn] - p1));
            w2d[jn] = self.f2[l] * (phi[jn] * a2 - b2 * (w2[jn] - p2));
        }
        // the projection: Σ Ŵ̇2_j h_j and hᵀF2h as the core sums them
        let mut p = [T::lit(0.0); N];
        for jn in 0..N {
            p[jn] = w2d[jn] * h[jn];
        }
        let g_rate = rsmc_core::rbf::tree_sum(p);
        let f2 = self.f2[l];
        let mut hfh = T::lit(0.0);
        for jn in 0..N {
            hfh += h[jn] * f2 * h[jn];
        }
        let (band, g_min) = (self.band[l], self.g_min[l]);
        // the numerators chosen before the one division each (the same bits as dividing in
        // each branch, in half the divisions)
        let lo = g_min + band - g_hat;
        let hi = g_hat - self.g_max[l] + band;
        let f = (if g_rate < T::lit(0.0) { lo } else { hi }) / band;
        let smooth = self.smooth[l] != T::lit(0.0);
        // `&`, not `&&`: no branch in the lane loop
        let act_smooth = (f > T::lit(0.0)) & (g_rate != T::lit(0.0));
        let act_hard = (g_hat <= g_min) & (g_rate < T::lit(0.0));
        let act = (hfh > T::lit(0.0)) & if smooth { act_smooth } else { act_hard };
        let c = (if smooth { g_rate * f } else { g_rate }) / hfh;
        for jn in 0..N {
            let moved = w2d[jn] - c * f2 * h[jn];
            out.w2[jn][l] = if act { moved } else { w2d[jn] };
        }
    }

    /// `observer::leakage_coefficient` of weight vector `i` of lane `l` at |ε| = `abs_e`.
    #[inline(always)]
    fn leak_coefficient(&self, l: usize, i: usize, abs_e: T, w: &[T; N]) -> T {
        let (c, m0, prior) = (self.leak_c[i][l], self.m0[i][l], self.prior[i][l]);
        let mut r2 = T::lit(0.0);
        for jn in 0..N {
            let d = w[jn] - prior;
            r2 += d * d;
        }
        let r = r2.sqrt();
        // every value first, then selects (a branch here keeps the lane loop scalar)
        let ramp = c * (r / m0 - T::lit(1.0));
        let scaled = c * abs_e;
        let outer = if r <= m0 + m0 { ramp } else { c };
        let switching = if r <= m0 { T::lit(0.0) } else { outer };
        let fixed = if self.leak_scaled[i][l] != T::lit(0.0) {
            scaled
        } else {
            c
        };
        if self.leak_switching[i][l] != T::lit(0.0) {
            switching
        } else {
            fixed
        }
    }

    /// The weight rates of the published law of eq. (10) for lane `l` (ỹ = `yt`;
    /// `derivative_with`'s default path).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn weights_published(
        &self,
        l: usize,
        yt: T,
        u: T,
        w1: &[T; N],
        w2: &[T; N],
        h: &[T; N],
        g_hat: T,
        out: &mut Deriv<T, N, L>,
    ) {
        let ay = yt.abs();
        let (a1, b1) = (yt, self.kappa1[l] * ay);
        let (a2, b2) = (yt * u, self.kappa2[l] * ay);
        // The projection of eq. (10) keeping ĝ ≥ g_min, in closed form for one F2 on every
        // node: with hh = Σ h_j², Σ_j Ŵ̇2_j h_j = F2 (a2·hh − b2·ĝ) and hᵀF2h = F2·hh, so the
        // corrected rate F2 (h_j a2 − b2 Ŵ2_j) − c F2 h_j is F2 (h_j a2' − b2 Ŵ2_j) with
        // a2' = a2 − c = b2·ĝ/hh. The same law as `AdaptiveObserver::derivative_with`, in a
        // third of its operations; it differs from it by rounding only.
        let mut hh = T::lit(0.0);
        for jn in 0..N {
            hh += h[jn] * h[jn];
        }
        let f2 = self.f2[l];
        let g_rate = f2 * (a2 * hh - b2 * g_hat);
        let active = g_hat <= self.g_min[l] && g_rate < T::lit(0.0) && f2 * hh > T::lit(0.0);
        let a2 = if active { b2 * g_hat / hh } else { a2 };
        for jn in 0..N {
            out.w1[jn][l] = self.f1[l] * (h[jn] * a1 - b1 * w1[jn]);
            out.w2[jn][l] = f2 * (h[jn] * a2 - b2 * w2[jn]);
        }
    }

    /// A later RK4 stage of lane `l` (the derivative at x + c·k), all in scalars so that the
    /// loop over lanes that calls it vectorises as one body. `pre` = (A, ρ, sin q), computed
    /// across the lanes beforehand ([`Self::stage_fused`]): h from the factorisation's two exps
    /// A and ρ; with `None`, h from the direct formula and sin q here (the cold path for lanes
    /// outside the factorisation's range).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn stage_lane<const G: bool, const F: bool>(
        &self,
        l: usize,
        c: T,
        k: &Deriv<T, N, L>,
        d: T,
        inputs: &StageInputs<'_, T, L>,
        out: &mut Deriv<T, N, L>,
        pre: Option<(T, T, T)>,
    ) {
        let q = self.p.q[l] + c * k.p[0][l];
        let qd = self.p.qd[l] + c * k.p[1][l];
        let (x1, x2) = self.stage_xh(l, c, k);
        let mut w1 = [T::lit(0.0); N];
        let mut w2 = [T::lit(0.0); N];
        for jn in 0..N {
            w1[jn] = self.st.w1[jn][l] + c * k.w1[jn][l];
            w2[jn] = self.st.w2[jn][l] + c * k.w2[jn][l];
        }
        let mut hb = [T::lit(0.0); N];
        if F {
            for jn in 0..N {
                hb[jn] = self.st.hb[jn][l] + c * k.hb[jn][l];
            }
        }
        let y = if inputs.transparent[l] {
            q + inputs.noise[l]
        } else {
            inputs.y[l]
        };
        let (h, sin_q) = match pre {
            Some((a, rho, sin_q)) => (self.h_from(l, a, rho), sin_q),
            None => (self.rbf[l].h_direct([x1, x2]), T::v_sin(q)),
        };
        // f̂, ĝ: the core's pairwise sums
        let mut pa = [T::lit(0.0); N];
        let mut pb = [T::lit(0.0); N];
        for jn in 0..N {
            pa[jn] = w1[jn] * h[jn];
            pb[jn] = w2[jn] * h[jn];
        }
        let f_hat = rsmc_core::rbf::tree_sum(pa);
        let g_hat = rsmc_core::rbf::tree_sum(pb);
        // the plant
        let f = self.p.f_coef[l] * sin_q;
        out.p[0][l] = qd;
        out.p[1][l] = f + inputs.u_applied[l] * self.p.inv_j[l] + d;
        self.obs_lane::<G, F>(
            l,
            x1,
            x2,
            &w1,
            &w2,
            &h,
            if F { &hb } else { &h },
            f_hat,
            g_hat,
            y,
            (inputs.r[l], inputs.r_dot[l]),
            inputs.held.u[l],
            inputs.held.sigma_y[l],
            out,
        );
    }

    /// A later RK4 stage of every lane, fused into one vectorised loop.
    #[inline(always)]
    fn stage_fused<const G: bool, const F: bool>(
        &self,
        c: &V<T, L>,
        k: &Deriv<T, N, L>,
        d: &V<T, L>,
        inputs: &StageInputs<'_, T, L>,
        out: &mut Deriv<T, N, L>,
    ) {
        // the factorisation's two exps and the plant's sin q first, each a step at a time across
        // the lanes (independent chains for the core), then the rest of the stage in one loop
        let mut all_ok = true;
        let mut a: V<T, L> = splat(T::lit(0.0));
        let mut rho: V<T, L> = splat(T::lit(0.0));
        let mut sin_q: V<T, L> = splat(T::lit(0.0));
        for l in 0..L {
            let (x1, x2) = self.stage_xh(l, c[l], k);
            let (a_arg, rho_arg, ok) = self.h_args(l, x1, x2);
            all_ok &= ok;
            a[l] = a_arg;
            rho[l] = rho_arg;
            sin_q[l] = self.p.q[l] + c[l] * k.p[0][l];
        }
        T::v_exp_in_range_each(&mut a);
        T::v_exp_in_range_each(&mut rho);
        T::v_sin_each(&mut sin_q);
        for l in 0..L {
            let pre = Some((a[l], rho[l], sin_q[l]));
            self.stage_lane::<G, F>(l, c[l], k, d[l], inputs, out, pre);
        }
        if !all_ok {
            self.stage_direct_where_needed::<G, F>(c, k, d, inputs, out);
        }
        if self.shape.adaptive_eta {
            for l in 0..L {
                let x1 = self.st.xh1[l] + c[l] * k.o[0][l];
                let x2 = self.st.xh2[l] + c[l] * k.o[1][l];
                let eta = self.st.eta_hat[l] + c[l] * k.eta[l];
                let s = self.lambda[l] * (x1 - inputs.r[l]) + (x2 - inputs.r_dot[l]);
                out.eta[l] = self.eta_rate(l, s, eta);
            }
        }
    }

    /// `EtaAdaptation::rate` of lane `l`: η̂̇ at sliding variable `s` and gain `eta`, zero
    /// where it would leave [η_min, η_max] (selects, so that the lane loop vectorises).
    #[inline(always)]
    fn eta_rate(&self, l: usize, s: T, eta: T) -> T {
        let (g, a) = (self.eta_gamma[l], s.abs());
        let r = if a > self.eta_band[l] { g * a } else { -g * a };
        let stop = ((r > T::lit(0.0)) & (eta >= self.eta_max[l]))
            | ((r < T::lit(0.0)) & (eta <= self.eta_min[l]));
        if stop {
            T::lit(0.0)
        } else {
            r
        }
    }

    #[cold]
    #[inline(never)]
    fn stage_direct_where_needed<const G: bool, const F: bool>(
        &self,
        c: &V<T, L>,
        k: &Deriv<T, N, L>,
        d: &V<T, L>,
        inputs: &StageInputs<'_, T, L>,
        out: &mut Deriv<T, N, L>,
    ) {
        for l in 0..L {
            let (x1, x2) = self.stage_xh(l, c[l], k);
            if !self.h_args(l, x1, x2).2 {
                self.stage_lane::<G, F>(l, c[l], k, d[l], inputs, out, None);
            }
        }
    }

    /// One RK4 step of every lane from time `t` (the body of `closed_loop_rk4_step` with the
    /// engine's inputs): the sensors' samples, the references and the disturbances of `io`;
    /// returns (u applied, floor flag, saturated, nonfinite).
    #[inline(always)]
    fn step_body<const G: bool, const F: bool>(
        &mut self,
        io: &LaneIo<T, L>,
        scratch: &mut Scratch<T, N, L>,
    ) -> (V<T, L>, [bool; L], [bool; L], [bool; L]) {
        let (y, noise, transparent) = (&io.y, &io.noise, &io.transparent);
        let (r, r_dot, r_ddot, d_stage) = (&io.r, &io.r_dot, &io.r_ddot, &io.d_stage);
        let dt = self.p.dts;
        let Scratch {
            k1,
            k2,
            k3,
            k4,
            h0: h,
        } = scratch;
        // --- the law at the sample (begin_step): estimates, discrete projection, eq. (38)
        self.h(&self.st.xh1, &self.st.xh2, h);
        let (f_hat, g_net) = Self::dot2(&self.st.w1, &self.st.w2, h);
        let mut projected = [false; L];
        // ĝ after the reset, into an array of its own: written over ĝ of the network where
        // kept, it was a masked store in the AVX2 copy
        let mut g_hat: V<T, L> = splat(T::lit(0.0));
        {
            let mut hfh: V<T, L> = splat(T::lit(0.0));
            for jn in 0..N {
                for l in 0..L {
                    hfh[l] += h[jn][l] * self.f2[l] * h[jn][l];
                }
            }
            // the per-sample reset of the hard projection (the smooth one has none): which
            // lanes it moves, in one vector loop (`&` and `|`, not `&&` and `||`: a branch
            // keeps a lane loop scalar) ...
            let mut c: V<T, L> = splat(T::lit(0.0));
            let mut any = false;
            for l in 0..L {
                let g = g_net[l];
                let act = (g < self.g_min[l])
                    & (self.smooth[l] == T::lit(0.0))
                    & !(hfh[l].is_nan() | (hfh[l] <= T::lit(0.0)) | !g.is_finite());
                c[l] = if act {
                    (self.g_min[l] - g) / hfh[l]
                } else {
                    T::lit(0.0)
                };
                g_hat[l] = if act { self.g_min[l] } else { g };
                projected[l] = act;
                any |= act;
            }
            // ... and the move of Ŵ2 in those lanes alone, rare (ĝ below its floor at a
            // sample): a select over every lane here is a masked store, which costs more on
            // some CPUs (AMD's) than the whole loop
            if any {
                for l in 0..L {
                    if projected[l] {
                        for jn in 0..N {
                            self.st.w2[jn][l] += c[l] * self.f2[l] * h[jn][l];
                        }
                    }
                }
            }
        }
        let mut u: V<T, L> = splat(T::lit(0.0));
        let mut u_applied: V<T, L> = splat(T::lit(0.0));
        let mut sigma_y: V<T, L> = splat(T::lit(0.0));
        let mut floor = [false; L];
        let mut saturated = [false; L];
        let mut nonfinite = [false; L];
        // σ(ỹ) and the switching function, each in its own loop with the shape's choice made
        // outside it, so that every loop here vectorises (a `match` inside a lane loop keeps it
        // scalar)
        let shape = self.shape;
        let mut sy: V<T, L> = splat(T::lit(0.0));
        match shape.robust {
            SwitchKind::Tanh => {
                for l in 0..L {
                    sy[l] = T::v_tanh((y[l] - self.st.xh1[l]) / self.robust_eps[l]);
                }
            }
            _ => {
                for l in 0..L {
                    sy[l] = sign(y[l] - self.st.xh1[l]);
                }
            }
        }
        let mut s: V<T, L> = splat(T::lit(0.0));
        for l in 0..L {
            s[l] = self.lambda[l] * (self.st.xh1[l] - r[l]) + (self.st.xh2[l] - r_dot[l]);
        }
        // η of the law: η̂ clamped into [η_min, η_max] at the sample (`begin_step`) where η
        // is adapted, else the fixed one
        let mut eta = self.eta;
        if shape.adaptive_eta {
            for l in 0..L {
                let e = self.st.eta_hat[l].max(self.eta_min[l]).min(self.eta_max[l]);
                self.st.eta_hat[l] = e;
                eta[l] = e;
            }
        }
        let mut sw: V<T, L> = splat(T::lit(0.0));
        match shape.switching {
            SwitchKind::Sign => {
                for l in 0..L {
                    sw[l] = sign(s[l]);
                }
            }
            SwitchKind::Tanh => {
                for l in 0..L {
                    sw[l] = T::v_tanh(s[l] / self.width[l]);
                }
            }
            SwitchKind::Saturation => {
                for l in 0..L {
                    // max/min, not clamp: the core's NaN behaviour (NaN → −1 … 1, never a panic)
                    #[allow(clippy::manual_clamp)]
                    let v = (s[l] / self.width[l]).max(-T::lit(1.0)).min(T::lit(1.0));
                    sw[l] = v;
                }
            }
        }
        let exponential = shape.exponential;
        // the power law's |s|^p (`ReachingLaw::rate`), in its own loop
        let mut pw: V<T, L> = splat(T::lit(1.0));
        if shape.power {
            for l in 0..L {
                pw[l] = T::v_pow_nonneg(s[l].abs(), self.p_exp[l]);
            }
        }
        for l in 0..L {
            let yt = y[l] - self.st.xh1[l];
            let v = -self.dsum[l] * sy[l];
            // `|`, not `||`: this loop vectorises only without branches
            let g_floor = g_hat[l].is_nan() | (g_hat[l] < self.g_min[l]);
            let g_eff = if g_floor { self.g_min[l] } else { g_hat[l] };
            // −η |s|^p σ(s) in the core's order, −η σ(s) without the power
            let reach = if shape.power {
                -eta[l] * pw[l] * sw[l]
            } else {
                -eta[l] * sw[l]
            };
            let rate = if exponential {
                reach - self.mu[l] * s[l]
            } else {
                reach
            };
            let numerator =
                -self.lambda[l] * (self.st.xh2[l] + self.k1[l] * yt - r_dot[l]) - f_hat[l] + v
                    - self.k2[l] * yt
                    + r_ddot[l]
                    + rate;
            let raw = numerator / g_eff;
            let (_, uu, ua, sat, nonfin) = finish(raw, self.u_max[l], self.p.act_max[l]);
            u[l] = uu;
            u_applied[l] = ua;
            sigma_y[l] = sy[l];
            floor[l] = g_floor | projected[l];
            saturated[l] = sat;
            nonfinite[l] = nonfin;
        }
        let held = Held { u, sigma_y };

        // --- RK4 over the step, u and σ(ỹ) held
        let inputs = StageInputs {
            r: &io.r_stage[0],
            r_dot: &io.r_dot_stage[0],
            y,
            noise,
            transparent,
            u_applied: &u_applied,
            held: &held,
        };
        self.p
            .plant_derivative(&self.p.q, &self.p.qd, &d_stage[0], &u_applied, &mut k1.p);
        for l in 0..L {
            let w1: [T; N] = std::array::from_fn(|jn| self.st.w1[jn][l]);
            let w2: [T; N] = std::array::from_fn(|jn| self.st.w2[jn][l]);
            let hl: [T; N] = std::array::from_fn(|jn| h[jn][l]);
            let hb: [T; N] = std::array::from_fn(|jn| self.st.hb[jn][l]);
            self.obs_lane::<G, F>(
                l,
                self.st.xh1[l],
                self.st.xh2[l],
                &w1,
                &w2,
                &hl,
                if F { &hb } else { &hl },
                f_hat[l],
                g_hat[l],
                y[l],
                (r[l], r_dot[l]),
                held.u[l],
                held.sigma_y[l],
                k1,
            );
        }
        if shape.adaptive_eta {
            for l in 0..L {
                k1.eta[l] = self.eta_rate(l, s[l], self.st.eta_hat[l]);
            }
        }
        let mut half: V<T, L> = splat(T::lit(0.0));
        for l in 0..L {
            half[l] = dt[l] * T::lit(0.5);
        }
        // the three later stages: continuous, at the stages' own times; sampled with RK4,
        // against the sample held (y and x1d of the sample; the stages' plant parts are
        // computed and dropped). One stage body in a loop, not three inlined copies: the same
        // speed in a third of the stages' code (docs/performance.md)
        let continuous = shape.sampled.is_none();
        if continuous || matches!(shape.sampled, Some(Sampled { rk4: true, .. })) {
            let held_inputs = StageInputs {
                r,
                r_dot,
                transparent: &[false; L],
                ..inputs
            };
            let mut ks: [&mut Deriv<T, N, L>; 4] = [&mut *k1, &mut *k2, &mut *k3, &mut *k4];
            for stage in 1..4 {
                let at = usize::from(stage == 3);
                let inputs = if continuous {
                    StageInputs {
                        r: &io.r_stage[at],
                        r_dot: &io.r_dot_stage[at],
                        ..inputs
                    }
                } else {
                    held_inputs
                };
                let c = if stage == 3 { &dt } else { &half };
                let (done, rest) = ks.split_at_mut(stage);
                self.stage_fused::<G, F>(c, done[stage - 1], &d_stage[1 + at], &inputs, rest[0]);
            }
            let [k1, k2, k3, k4] = ks;
            // `plant` a literal at each call: a flag read inside the combination's lane loop
            // makes its plant stores masked
            if continuous {
                self.combine(k1, k2, k3, k4, true);
            } else {
                self.combine(k1, k2, k3, k4, false);
            }
        } else {
            self.euler_controller(k1);
        }
        if let Some(Sampled { substeps, .. }) = shape.sampled {
            let (tq, ka, kb, kc) = (&io.t, &mut k2.p, &mut k3.p, &mut k4.p);
            self.p
                .plant_substeps(substeps, tq, &u_applied, [&mut k1.p, ka, kb, kc]);
        }
        (u_applied, floor, saturated, nonfinite)
    }

    /// The RK4 combination x + h/6 (k1 + 2 (k2 + k3) + k4) of the controller state (x̂, η̂
    /// where adapted, Ŵ1, Ŵ2, h̄ with the filter) and, with `plant`, of the plant's, component
    /// by component as `OdeState::rk4_combine`.
    #[inline(always)]
    fn combine(
        &mut self,
        k1: &Deriv<T, N, L>,
        k2: &Deriv<T, N, L>,
        k3: &Deriv<T, N, L>,
        k4: &Deriv<T, N, L>,
        plant: bool,
    ) {
        let dt = self.p.dts;
        for l in 0..L {
            let six = dt[l] / T::lit(6.0);
            let comb = |x: T, a: T, b: T, c: T, d: T| rk4_comb(x, six, a, b, c, d);
            if plant {
                self.p.q[l] = comb(self.p.q[l], k1.p[0][l], k2.p[0][l], k3.p[0][l], k4.p[0][l]);
                self.p.qd[l] = comb(self.p.qd[l], k1.p[1][l], k2.p[1][l], k3.p[1][l], k4.p[1][l]);
            }
            self.st.xh1[l] = comb(
                self.st.xh1[l],
                k1.o[0][l],
                k2.o[0][l],
                k3.o[0][l],
                k4.o[0][l],
            );
            self.st.xh2[l] = comb(
                self.st.xh2[l],
                k1.o[1][l],
                k2.o[1][l],
                k3.o[1][l],
                k4.o[1][l],
            );
        }
        if self.shape.adaptive_eta {
            for l in 0..L {
                let six = dt[l] / T::lit(6.0);
                let (a, b, c, d) = (k1.eta[l], k2.eta[l], k3.eta[l], k4.eta[l]);
                self.st.eta_hat[l] = rk4_comb(self.st.eta_hat[l], six, a, b, c, d);
            }
        }
        // nodes inside the lane loop (as in `h`)
        for l in 0..L {
            let six = dt[l] / T::lit(6.0);
            let comb = |x: T, a: T, b: T, c: T, d: T| rk4_comb(x, six, a, b, c, d);
            for jn in 0..N {
                self.st.w1[jn][l] = comb(
                    self.st.w1[jn][l],
                    k1.w1[jn][l],
                    k2.w1[jn][l],
                    k3.w1[jn][l],
                    k4.w1[jn][l],
                );
                self.st.w2[jn][l] = comb(
                    self.st.w2[jn][l],
                    k1.w2[jn][l],
                    k2.w2[jn][l],
                    k3.w2[jn][l],
                    k4.w2[jn][l],
                );
            }
        }
        if self.shape.filtered {
            for l in 0..L {
                let six = dt[l] / T::lit(6.0);
                for jn in 0..N {
                    let (a, b, c, d) = (k1.hb[jn][l], k2.hb[jn][l], k3.hb[jn][l], k4.hb[jn][l]);
                    self.st.hb[jn][l] = rk4_comb(self.st.hb[jn][l], six, a, b, c, d);
                }
            }
        }
    }

    /// The controller state's forward-Euler update x + dt·k1 (`OdeState::axpy`), the
    /// firmware's default discretisation.
    #[inline(always)]
    fn euler_controller(&mut self, k1: &Deriv<T, N, L>) {
        let dt = self.p.dts;
        for l in 0..L {
            self.st.xh1[l] += dt[l] * k1.o[0][l];
            self.st.xh2[l] += dt[l] * k1.o[1][l];
        }
        if self.shape.adaptive_eta {
            for l in 0..L {
                self.st.eta_hat[l] += dt[l] * k1.eta[l];
            }
        }
        // nodes inside the lane loop (as in `h`)
        for l in 0..L {
            for jn in 0..N {
                self.st.w1[jn][l] += dt[l] * k1.w1[jn][l];
                self.st.w2[jn][l] += dt[l] * k1.w2[jn][l];
            }
        }
        if self.shape.filtered {
            for l in 0..L {
                for jn in 0..N {
                    self.st.hb[jn][l] += dt[l] * k1.hb[jn][l];
                }
            }
        }
    }

    /// Runs the batch's first `live` lanes; the padding is parked from the start.
    fn run(&mut self, isa: Isa, live: usize) {
        for l in live..L {
            self.p.park(l, &mut self.st);
        }
        run_on(self, isa);
    }

    #[inline(always)]
    fn run_law<const G: bool, const F: bool>(&mut self) {
        let max_steps = self.p.max_steps();
        let mut io = LaneIo::default();
        let mut scratch = Scratch::<T, N, L>::new();
        // the padding (parked by run) does no bookkeeping
        let mut done: [bool; L] = std::array::from_fn(|l| self.p.dts[l] == T::lit(0.0));
        for k in 0..max_steps {
            self.p.sample(k, &mut io);
            let (u, floor, saturated, nonfinite) = self.step_body::<G, F>(&io, &mut scratch);
            io.u = u;
            io.floor = floor;
            io.saturated = saturated;
            io.nonfinite = nonfinite;
            if self.p.record_lanes(k, &io, &mut done, &mut self.st) {
                break;
            }
        }
    }
}

impl<T: Lane, const N: usize, const L: usize> LaneKernel for Kernel<T, N, L> {
    #[inline(always)]
    fn run_generic(&mut self) {
        // the regressor filter only on the general path (the published path's projection in
        // closed form assumes φ = h)
        match (self.shape.general, self.shape.filtered) {
            (true, true) => self.run_law::<true, true>(),
            (true, false) => self.run_law::<true, false>(),
            _ => self.run_law::<false, false>(),
        }
    }
}

/// A batch's whole run, written once ([`LaneKernel::run_generic`], always inlined) and
/// compiled for each instruction set by the wrappers below.
trait LaneKernel {
    fn run_generic(&mut self);
}

/// Runs `k` on `isa`; an instruction set the CPU lacks is never entered (so [`run_many`] is
/// safe to call with any).
fn run_on<K: LaneKernel>(k: &mut K, isa: Isa) {
    let best = Isa::detect();
    let usable = match isa {
        Isa::Avx512 => best == Isa::Avx512,
        Isa::Avx2 => best != Isa::Portable,
        Isa::Portable => true,
    };
    match (isa, usable) {
        // SAFETY: the CPU has the features these functions are compiled for (checked above)
        #[cfg(target_arch = "x86_64")]
        (Isa::Avx512, true) => unsafe { run_avx512(k) },
        #[cfg(target_arch = "x86_64")]
        (Isa::Avx2, true) => unsafe { run_avx2(k) },
        _ => k.run_generic(),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx2")]
unsafe fn run_avx512<K: LaneKernel>(k: &mut K) {
    k.run_generic()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2<K: LaneKernel>(k: &mut K) {
    k.run_generic()
}
