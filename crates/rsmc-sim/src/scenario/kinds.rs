//! The names a scenario chooses between — reference shapes, controllers, reaching laws,
//! switching functions, disturbances, solvers — shared by the file schema and the resolved
//! spec. Each enum knows its TOML name and the full list of names (for the parameter listing
//! and for messages).

use serde::{Deserialize, Serialize};

macro_rules! kind_enum {
    ($(#[$m:meta])* $name:ident { $($(#[$vm:meta])* $v:ident = $s:literal),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Hash)]
        #[serde(rename_all = "snake_case")]
        pub enum $name { $($(#[$vm])* $v),+ }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$v),+];
            /// Every variant's TOML name.
            pub const NAMES: &'static [&'static str] = &[$($s),+];
            /// The TOML name.
            pub fn name(self) -> &'static str {
                match self { $($name::$v => $s),+ }
            }
            /// The variant with TOML name `s`.
            pub fn from_name(s: &str) -> Option<Self> {
                match s { $($s => Some($name::$v),)+ _ => None }
            }
        }
    };
}

kind_enum!(
    /// Kinds of reference x1d(t).
    ReferenceKind {
        /// `amplitude` from `t0` on.
        Step = "step",
        /// `offset + amplitude sin(omega t + phase)`.
        Sine = "sine",
        /// Quintic smooth step of `amplitude` over `transition` seconds from `t0`.
        QuinticStep = "quintic_step",
    }
);

kind_enum!(
    /// Kinds of controller.
    ControllerKind {
        /// The paper's RSMC-NQ-ARBFNN-O (eq. 38).
        RsmcNq = "rsmc_nq",
        /// The model-based "traditional SMC" baseline.
        Smc = "smc",
        /// PID with derivative filter and anti-windup.
        Pid = "pid",
    }
);

kind_enum!(
    /// Reaching laws (eq. 35).
    ReachingKind {
        /// ṡ = −η σ(s).
        Constant = "constant",
        /// ṡ = −η σ(s) − μ s.
        Exponential = "exponential",
        /// ṡ = −η |s|^p σ(s) − μ s.
        Power = "power",
    }
);

kind_enum!(
    /// The leakage of an adaptive law (eq. 10 and its robust modifications, docs/model.md §2).
    LeakageKind {
        /// κ|ỹ|Ŵ: e-modification towards zero (the default).
        EZero = "e_zero",
        /// σ(Ŵ − W⁰): fixed σ-modification towards the initial weights.
        Sigma = "sigma",
        /// switching σ: σ₀(‖Ŵ − W⁰‖/M₀ − 1) clipped to [0, σ₀], times (Ŵ − W⁰).
        SwitchingSigma = "switching_sigma",
        /// ν|ỹ|(Ŵ − W⁰): e-modification towards the initial weights.
        EPrior = "e_prior",
    }
);

kind_enum!(
    /// How ĝ is kept inside its bounds (docs/model.md §2).
    ProjectionKind {
        /// ĝ ≥ g_min: the discontinuous projection and the per-sample reset (the default).
        Hard = "hard",
        /// g_min ≤ ĝ ≤ g_max: the smooth projection operator (Lavretsky et al.).
        Smooth = "smooth",
    }
);

kind_enum!(
    /// Switching functions σ (eq. 37).
    SwitchKind {
        /// sign(s).
        Sign = "sign",
        /// tanh(s / width).
        Tanh = "tanh",
        /// sat(s / width).
        Saturation = "saturation",
    }
);

kind_enum!(
    /// Kinds of disturbance d(t) (an acceleration, entering as `b (f + g u + d)` in eq. 3).
    DisturbanceKind {
        /// d = 0 (the paper).
        None = "none",
        /// d = value.
        Constant = "constant",
        /// d = value for t ≥ t0.
        Step = "step",
        /// d = value · sin(omega t).
        Sine = "sine",
        /// White noise of standard deviation `value`, held over each step, seeded.
        WhiteNoise = "white_noise",
    }
);

kind_enum!(
    /// How the loop is simulated.
    ModeKind {
        /// Plant and controller integrated together as one ODE (u and σ(ỹ) held over a step).
        Continuous = "continuous",
        /// The controller ticks every `dt` (firmware update); the plant is integrated with
        /// `plant_substeps` RK4 steps in between, u held.
        Sampled = "sampled",
    }
);

kind_enum!(
    /// The sensor's noise generator (scenarios/README.md, `sensor.noise_stream`).
    NoiseStreamKind {
        /// PCG-64 with the ziggurat normal, in sequence (the default; every shipped result).
        Pcg = "pcg",
        /// Philox4x32-10 and Box–Muller: sample k a function of (seed, k), drawn in lanes.
        Philox = "philox",
    }
);

kind_enum!(
    /// Integrators.
    SolverKind {
        /// Fixed-step RK4 (the hot loop).
        Rk4 = "rk4",
        /// Adaptive Dormand–Prince 8(5,3) from `differential-equations` (continuous mode,
        /// rsmc_nq only): u evaluated continuously, sign(ỹ) replaced by tanh(ỹ/smooth_eps).
        Adaptive = "adaptive",
    }
);

kind_enum!(
    /// Controller discretisation in sampled mode (docs/model.md §4 on why forward Euler is
    /// the default).
    DiscretizationKind {
        /// Forward Euler: the discrete observer on consistent samples.
        Euler = "euler",
        /// RK4 with the sample held over the stages.
        Rk4 = "rk4",
    }
);

kind_enum!(
    /// The batched engine's arithmetic (docs/performance.md, "f32 lanes").
    PrecisionKind {
        /// f64 lanes: the scalar engine's arithmetic, operation for operation.
        F64 = "f64",
        /// f32 lanes: twice the lanes per instruction, for studies where f32 suffices (the
        /// RSMC's kernel; the scalar engine computes in f64 and refuses it).
        F32 = "f32",
    }
);

kind_enum!(
    /// The files `rsmc run` writes the trace to (library runs keep it in memory).
    TraceFormatKind {
        /// `trace.csv`: ten significant digits, a header line.
        Csv = "csv",
        /// `trace.npy`: a NumPy structured array, every bit.
        Npy = "npy",
        /// Both files.
        Both = "both",
        /// No trace file (metrics and figures only).
        None = "none",
    }
);

impl TraceFormatKind {
    /// `true` when `trace.csv` is written.
    pub fn csv(self) -> bool {
        matches!(self, Self::Csv | Self::Both)
    }
    /// `true` when `trace.npy` is written.
    pub fn npy(self) -> bool {
        matches!(self, Self::Npy | Self::Both)
    }
}

#[allow(clippy::derivable_impls)] // the derive list is the macro's
impl Default for DisturbanceKind {
    fn default() -> Self {
        DisturbanceKind::None
    }
}
