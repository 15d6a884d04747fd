//! Parameter paths: every numeric or enumerated field of a resolved [`Scenario`] by its
//! dotted path (`controller.observer.k1`, `plant.m`, `reference.amplitude`,
//! `simulation.dt`), with its type, unit, allowed range and source.
//!
//! This table is the one description of the parameters: [`crate::scenario::validate`] checks a
//! scenario against its ranges (so a file and a path set give the same messages), the
//! `rsmc params` listing prints it, and studies, Python and the page change scenarios through
//! [`Scenario::set`] without knowing the schema's shape.

use std::borrow::Cow;
use std::fmt;

use rsmc_core::{ReachingLaw, Reference, Switching};
use serde::Serialize;

use crate::scenario::kinds::*;
use crate::scenario::nodes::{BATCH_NODES, SUPPORTED_NODES};
use crate::scenario::spec::*;
use crate::sim::disturbance::Shape;

/// A parameter's value.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Value {
    /// A real number (`inf` for "no limit" where the range says so).
    Float(f64),
    /// A whole number.
    Int(u64),
    /// A flag.
    Bool(bool),
    /// One of a fixed set of names.
    Choice(String),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Float(x) => write!(f, "{x}"),
            Value::Int(x) => write!(f, "{x}"),
            Value::Bool(x) => write!(f, "{x}"),
            Value::Choice(x) => write!(f, "\"{x}\""),
        }
    }
}

impl From<f64> for Value {
    fn from(x: f64) -> Self {
        Value::Float(x)
    }
}
impl From<u64> for Value {
    fn from(x: u64) -> Self {
        Value::Int(x)
    }
}
impl From<usize> for Value {
    fn from(x: usize) -> Self {
        Value::Int(x as u64)
    }
}
impl From<bool> for Value {
    fn from(x: bool) -> Self {
        Value::Bool(x)
    }
}
impl From<&str> for Value {
    fn from(x: &str) -> Self {
        Value::Choice(x.to_string())
    }
}

impl Value {
    /// The value as a real number, if it is one (a whole number counts).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Float(x) => Some(x),
            Value::Int(x) => Some(x as f64),
            _ => None,
        }
    }
}

/// A parameter's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamType {
    /// A real number.
    Float,
    /// A whole number.
    Integer,
    /// `true` / `false`.
    Bool,
    /// One of the names in the range.
    Choice,
}

impl ParamType {
    /// The type's name in listings.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Float => "float",
            ParamType::Integer => "integer",
            ParamType::Bool => "bool",
            ParamType::Choice => "choice",
        }
    }
}

/// The values a parameter may take, and how messages say so.
#[derive(Clone, Debug, PartialEq)]
pub struct Range {
    /// What messages say: `> 0`, `in (0, duration = 10) s`, `one of [3, 5, 7]` (empty for a
    /// choice, whose words [`Self::text`] forms from `names` when a message needs them:
    /// validation builds every parameter's range and reads few of the texts).
    text: Cow<'static, str>,
    /// Lower bound and whether it is excluded.
    pub min: Option<(f64, bool)>,
    /// Upper bound and whether it is excluded.
    pub max: Option<(f64, bool)>,
    /// `+inf` is allowed (a limit that is off).
    pub inf_ok: bool,
    /// The allowed whole numbers (node counts), if only some are.
    pub one_of: Option<Vec<f64>>,
    /// The allowed names, for a choice.
    pub names: Vec<&'static str>,
}

impl Range {
    fn new(text: impl Into<Cow<'static, str>>) -> Self {
        Range {
            text: text.into(),
            min: None,
            max: None,
            inf_ok: false,
            one_of: None,
            names: vec![],
        }
    }
    /// Any finite number.
    pub fn any() -> Self {
        Self::new("any finite value")
    }
    /// A flag.
    pub fn flag() -> Self {
        Self::new("true or false")
    }
    /// `> 0`.
    pub fn positive() -> Self {
        Self::above(0.0, "> 0")
    }
    /// `>= 0`.
    pub fn nonnegative() -> Self {
        Self::at_least(0.0, ">= 0")
    }
    /// `> lo`, said as `text`.
    pub fn above(lo: f64, text: impl Into<Cow<'static, str>>) -> Self {
        Range {
            min: Some((lo, true)),
            ..Self::new(text)
        }
    }
    /// `>= lo`, said as `text`.
    pub fn at_least(lo: f64, text: impl Into<Cow<'static, str>>) -> Self {
        Range {
            min: Some((lo, false)),
            ..Self::new(text)
        }
    }
    /// Between `lo` and `hi`, each bound excluded or not, said as `text`.
    pub fn between(lo: (f64, bool), hi: (f64, bool), text: impl Into<Cow<'static, str>>) -> Self {
        Range {
            min: Some(lo),
            max: Some(hi),
            ..Self::new(text)
        }
    }
    /// Whole numbers `lo..=hi`.
    pub fn ints(lo: u64, hi: u64) -> Self {
        Self::between(
            (lo as f64, false),
            (hi as f64, false),
            format!("in {lo}..={hi}"),
        )
    }
    /// One of `names`.
    pub fn names(names: &[&'static str]) -> Self {
        Range {
            names: names.to_vec(),
            ..Self::new("")
        }
    }

    /// What messages say the allowed values are: `> 0`, `"sign" or "tanh"`,
    /// `one of "a", "b", "c"`.
    pub fn text(&self) -> Cow<'static, str> {
        if !self.text.is_empty() || self.names.is_empty() {
            return self.text.clone();
        }
        let quoted: Vec<String> = self.names.iter().map(|n| format!("\"{n}\"")).collect();
        Cow::Owned(match quoted.len() {
            2 => format!("{} or {}", quoted[0], quoted[1]),
            _ => format!("one of {}", quoted.join(", ")),
        })
    }

    /// `true` when the number `v` is allowed.
    pub fn contains(&self, v: f64) -> bool {
        if v == f64::INFINITY && self.inf_ok {
            return true;
        }
        if !v.is_finite() {
            return false;
        }
        if let Some((lo, open)) = self.min {
            if v < lo || (open && v == lo) {
                return false;
            }
        }
        if let Some((hi, open)) = self.max {
            if v > hi || (open && v == hi) {
                return false;
            }
        }
        match &self.one_of {
            Some(list) => list.contains(&v),
            None => true,
        }
    }

    /// The message for a value outside the range (`= 0: must be > 0`).
    pub fn message(&self, v: &Value) -> String {
        if let Value::Float(x) = v {
            if !(x.is_finite() || self.inf_ok && *x == f64::INFINITY) {
                return if self.text == "any finite value" {
                    format!("= {v}: must be a finite number")
                } else {
                    format!("= {v}: must be a finite number, {}", self.text())
                };
            }
        }
        format!("= {v}: must be {}", self.text())
    }
}

type Get<T> = fn(&mut Scenario) -> Result<&mut T, NotHere>;

/// A rule that involves several fields: `Err` says what is wrong.
type Rule = fn(&Scenario) -> Result<(), String>;

/// How a parameter is read and written.
#[derive(Clone, Copy)]
enum Access {
    F64(Get<f64>),
    /// An optional limit: `None` reads and writes as `inf`.
    Limit(Get<Option<f64>>),
    Usize(Get<usize>),
    U64(Get<u64>),
    Bool(Get<bool>),
    Choice {
        names: &'static [&'static str],
        get: fn(&Scenario) -> Result<&'static str, NotHere>,
        set: fn(&mut Scenario, &str) -> Result<(), String>,
    },
}

/// One parameter: its path and what is known about it.
#[derive(Clone, Copy)]
pub struct Param {
    /// Dotted path.
    pub path: &'static str,
    /// Unit (empty when dimensionless).
    pub unit: &'static str,
    /// What it is.
    pub doc: &'static str,
    /// Where its default comes from.
    pub source: &'static str,
    access: Access,
    range: fn(&Scenario) -> Range,
    /// A rule that involves other fields, checked after the range.
    extra: Option<Rule>,
}

impl fmt::Debug for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Param({})", self.path)
    }
}

impl Param {
    /// The parameter's type.
    pub fn ty(&self) -> ParamType {
        match self.access {
            Access::F64(_) | Access::Limit(_) => ParamType::Float,
            Access::Usize(_) | Access::U64(_) => ParamType::Integer,
            Access::Bool(_) => ParamType::Bool,
            Access::Choice { .. } => ParamType::Choice,
        }
    }

    /// The allowed values in `sc` (some ranges depend on other fields).
    pub fn range(&self, sc: &Scenario) -> Range {
        (self.range)(sc)
    }

    /// The value in `sc`; `Err` (why) when the parameter does not apply to `sc`.
    pub fn get(&self, sc: &Scenario) -> Result<Value, String> {
        if let Access::Choice { get, .. } = self.access {
            return get(sc).map(Value::from).map_err(String::from);
        }
        self.read(&mut sc.clone()).map_err(String::from)
    }

    /// The value in `c`, read through the accessor (which takes `&mut` and changes nothing):
    /// [`Self::get`] without its copy of the scenario and with why it does not apply left
    /// unworded, for a caller that reads many parameters of one copy.
    fn read(&self, c: &mut Scenario) -> Result<Value, NotHere> {
        Ok(match self.access {
            Access::F64(a) => Value::Float(*a(c)?),
            Access::Limit(a) => Value::Float(a(c)?.unwrap_or(f64::INFINITY)),
            Access::Usize(a) => Value::Int(*a(c)? as u64),
            Access::U64(a) => Value::Int(*a(c)?),
            Access::Bool(a) => Value::Bool(*a(c)?),
            Access::Choice { get, .. } => Value::from(get(c)?),
        })
    }

    /// Writes `v` into `sc` without checking ranges (see [`Scenario::set`]). `Err` when the
    /// parameter does not apply or `v` has the wrong type.
    pub(crate) fn write(&self, sc: &mut Scenario, v: &Value) -> Result<(), String> {
        let wrong = |what: &str| format!("= {v}: must be {what}");
        let whole = |v: &Value| -> Result<u64, String> {
            match *v {
                Value::Int(i) => Ok(i),
                Value::Float(x) if x.fract() == 0.0 && (0.0..1.8e19).contains(&x) => Ok(x as u64),
                _ => Err(wrong("a whole number >= 0")),
            }
        };
        match self.access {
            Access::F64(a) => *a(sc)? = v.as_f64().ok_or_else(|| wrong("a number"))?,
            Access::Limit(a) => {
                let x = v
                    .as_f64()
                    .ok_or_else(|| wrong("a number (inf: no limit)"))?;
                *a(sc)? = if x == f64::INFINITY { None } else { Some(x) };
            }
            Access::Usize(a) => {
                let n = whole(v)?;
                *a(sc)? = usize::try_from(n).map_err(|_| wrong("a smaller whole number"))?;
            }
            Access::U64(a) => *a(sc)? = whole(v)?,
            Access::Bool(a) => match v {
                Value::Bool(b) => *a(sc)? = *b,
                _ => return Err(wrong("true or false")),
            },
            Access::Choice { names, set, .. } => match v {
                Value::Choice(name) if names.contains(&name.as_str()) => set(sc, name)?,
                _ => return Err(Range::names(names).message(v)),
            },
        }
        Ok(())
    }

    /// Parses `text` as a value of this parameter's type (`1e-3`, `inf`, `7`, `true`,
    /// `tanh` or `"tanh"`).
    pub fn parse(&self, text: &str) -> Result<Value, String> {
        let t = text.trim();
        let bad = |what: &str| format!("= {t}: must be {what}");
        match self.ty() {
            ParamType::Float => t
                .parse::<f64>()
                .map(Value::Float)
                .map_err(|_| bad("a number")),
            ParamType::Integer => t
                .parse::<u64>()
                .map(Value::Int)
                .map_err(|_| bad("a whole number >= 0")),
            ParamType::Bool => match t {
                "true" => Ok(Value::Bool(true)),
                "false" => Ok(Value::Bool(false)),
                _ => Err(bad("true or false")),
            },
            ParamType::Choice => Ok(Value::Choice(t.trim_matches('"').to_string())),
        }
    }

    /// Checks the value of this parameter in `sc` (nothing when it does not apply); `copy` is
    /// a copy of `sc` to read it through (one for all the parameters: [`Self::read`]).
    pub(crate) fn check(&self, sc: &Scenario, copy: &mut Scenario) -> Result<(), String> {
        let Ok(v) = self.read(copy) else {
            return Ok(());
        };
        let range = self.range(sc);
        let ok = match &v {
            Value::Float(x) => range.contains(*x),
            Value::Int(n) => range.contains(*n as f64),
            Value::Bool(_) => true,
            Value::Choice(name) => range.names.is_empty() || range.names.contains(&name.as_str()),
        };
        if !ok {
            return Err(range.message(&v));
        }
        match self.extra {
            Some(f) => f(sc),
            None => Ok(()),
        }
    }
}

// ---------------------------------------------------------------- accessors

/// Why a parameter does not apply: the choice `what` has the value `value`. Put into words
/// only when a message needs it — validation asks every parameter, and most of those that do
/// not apply are asked in silence.
#[derive(Clone, Copy, Debug)]
struct NotHere {
    what: &'static str,
    value: &'static str,
}

impl From<NotHere> for String {
    fn from(n: NotHere) -> String {
        format!("does not apply with {} = \"{}\"", n.what, n.value)
    }
}

fn not_with(what: &'static str, value: &'static str) -> NotHere {
    NotHere { what, value }
}

fn rsmc(s: &mut Scenario) -> Result<&mut RsmcSpec, NotHere> {
    match &mut s.controller {
        ControllerSpec::RsmcNq(c) => Ok(c),
        other => Err(not_with("controller.kind", other.kind().name())),
    }
}

fn smc(s: &mut Scenario) -> Result<&mut SmcSpec, NotHere> {
    match &mut s.controller {
        ControllerSpec::Smc(c) => Ok(c),
        other => Err(not_with("controller.kind", other.kind().name())),
    }
}

fn pid(s: &mut Scenario) -> Result<&mut rsmc_core::Pid<f64>, NotHere> {
    match &mut s.controller {
        ControllerSpec::Pid(c) => Ok(c),
        other => Err(not_with("controller.kind", other.kind().name())),
    }
}

/// λ, the reaching law and σ of the sliding-mode controllers.
fn sliding(
    s: &mut Scenario,
) -> Result<(&mut f64, &mut ReachingLaw<f64>, &mut Switching<f64>), NotHere> {
    match &mut s.controller {
        ControllerSpec::RsmcNq(c) => Ok((&mut c.lambda, &mut c.reaching, &mut c.switching)),
        ControllerSpec::Smc(c) => Ok((&mut c.lambda, &mut c.reaching, &mut c.switching)),
        other => Err(not_with("controller.kind", other.kind().name())),
    }
}

fn u_max(s: &mut Scenario) -> Result<&mut Option<f64>, NotHere> {
    Ok(match &mut s.controller {
        ControllerSpec::RsmcNq(c) => &mut c.u_max,
        ControllerSpec::Smc(c) => &mut c.u_max,
        ControllerSpec::Pid(c) => &mut c.u_max,
    })
}

fn reach_eta(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    Ok(match sliding(s)?.1 {
        ReachingLaw::Constant { eta }
        | ReachingLaw::Exponential { eta, .. }
        | ReachingLaw::Power { eta, .. } => eta,
    })
}

fn reach_mu(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    match sliding(s)?.1 {
        ReachingLaw::Exponential { mu, .. } | ReachingLaw::Power { mu, .. } => Ok(mu),
        ReachingLaw::Constant { .. } => Err(not_with("controller.reaching", "constant")),
    }
}

fn reach_p(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    match sliding(s)?.1 {
        ReachingLaw::Power { p, .. } => Ok(p),
        r => Err(not_with("controller.reaching", reaching_kind(r).name())),
    }
}

fn switch_width(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    match sliding(s)?.2 {
        Switching::Tanh { width } | Switching::Saturation { width } => Ok(width),
        Switching::Sign => Err(not_with("controller.switching", "sign")),
    }
}

fn nominal(s: &mut Scenario, which: usize) -> Result<&mut f64, NotHere> {
    let c = smc(s)?;
    Ok(match which {
        0 => &mut c.nominal_j,
        1 => &mut c.nominal_m,
        _ => &mut c.nominal_l,
    })
}

fn observer(s: &mut Scenario) -> Result<&mut ObserverSpec, NotHere> {
    Ok(&mut rsmc(s)?.observer)
}

fn rbf(s: &mut Scenario) -> Result<&mut RbfSpec, NotHere> {
    Ok(&mut rsmc(s)?.rbf)
}

fn ref_amplitude(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    Ok(match &mut s.reference {
        Reference::Step { amplitude, .. }
        | Reference::Sine { amplitude, .. }
        | Reference::QuinticStep { amplitude, .. } => amplitude,
    })
}

fn ref_t0(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    match &mut s.reference {
        Reference::Step { t0, .. } | Reference::QuinticStep { t0, .. } => Ok(t0),
        Reference::Sine { .. } => Err(not_with("reference.kind", "sine")),
    }
}

fn ref_sine(s: &mut Scenario, which: usize) -> Result<&mut f64, NotHere> {
    let k = reference_kind(&s.reference);
    match &mut s.reference {
        Reference::Sine {
            omega,
            phase,
            offset,
            ..
        } => Ok(match which {
            0 => omega,
            1 => phase,
            _ => offset,
        }),
        _ => Err(not_with("reference.kind", k.name())),
    }
}

fn ref_transition(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    let k = reference_kind(&s.reference);
    match &mut s.reference {
        Reference::QuinticStep { duration, .. } => Ok(duration),
        _ => Err(not_with("reference.kind", k.name())),
    }
}

fn dist_value(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    match &mut s.disturbance {
        Shape::Constant { value } | Shape::Step { value, .. } | Shape::Sine { value, .. } => {
            Ok(value)
        }
        Shape::WhiteNoise { std, .. } => Ok(std),
        Shape::None => Err(not_with("disturbance.kind", "none")),
    }
}

fn dist_t0(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    let k = disturbance_kind(&s.disturbance);
    match &mut s.disturbance {
        Shape::Step { t0, .. } => Ok(t0),
        _ => Err(not_with("disturbance.kind", k.name())),
    }
}

fn dist_omega(s: &mut Scenario) -> Result<&mut f64, NotHere> {
    let k = disturbance_kind(&s.disturbance);
    match &mut s.disturbance {
        Shape::Sine { omega, .. } => Ok(omega),
        _ => Err(not_with("disturbance.kind", k.name())),
    }
}

fn dist_seed(s: &mut Scenario) -> Result<&mut u64, NotHere> {
    let k = disturbance_kind(&s.disturbance);
    match &mut s.disturbance {
        Shape::WhiteNoise { seed, .. } => Ok(seed),
        _ => Err(not_with("disturbance.kind", k.name())),
    }
}

// ---------------------------------------------------------------- choices

fn set_controller_kind(s: &mut Scenario, name: &str) -> Result<(), String> {
    let k = ControllerKind::from_name(name).ok_or("unknown controller")?;
    if k != s.controller_kind() {
        s.controller = ControllerSpec::default_of(k);
    }
    Ok(())
}

fn get_reaching(s: &Scenario) -> Result<&'static str, NotHere> {
    match &s.controller {
        ControllerSpec::RsmcNq(c) => Ok(reaching_kind(&c.reaching).name()),
        ControllerSpec::Smc(c) => Ok(reaching_kind(&c.reaching).name()),
        ControllerSpec::Pid(_) => Err(not_with("controller.kind", "pid")),
    }
}

fn set_reaching(s: &mut Scenario, name: &str) -> Result<(), String> {
    let k = ReachingKind::from_name(name).ok_or("unknown reaching law")?;
    let (_, law, _) = sliding(s)?;
    let mu = match *law {
        ReachingLaw::Exponential { mu, .. } | ReachingLaw::Power { mu, .. } => Some(mu),
        ReachingLaw::Constant { .. } => None,
    };
    let p = match *law {
        ReachingLaw::Power { p, .. } => Some(p),
        _ => None,
    };
    *law = reaching_of(k, law.eta(), mu, p);
    Ok(())
}

fn get_switching(s: &Scenario) -> Result<&'static str, NotHere> {
    match &s.controller {
        ControllerSpec::RsmcNq(c) => Ok(switching_kind(&c.switching).name()),
        ControllerSpec::Smc(c) => Ok(switching_kind(&c.switching).name()),
        ControllerSpec::Pid(_) => Err(not_with("controller.kind", "pid")),
    }
}

fn set_switching(s: &mut Scenario, name: &str) -> Result<(), String> {
    let k = SwitchKind::from_name(name).ok_or("unknown switching function")?;
    let (_, _, sw) = sliding(s)?;
    *sw = switching_of(k, switching_width(sw));
    Ok(())
}

fn get_leakage1(s: &Scenario) -> Result<&'static str, NotHere> {
    match &s.controller {
        ControllerSpec::RsmcNq(c) => Ok(c.observer.leakage1.name()),
        other => Err(not_with("controller.kind", other.kind().name())),
    }
}

fn set_leakage1(s: &mut Scenario, name: &str) -> Result<(), String> {
    observer(s)?.leakage1 = LeakageKind::from_name(name).ok_or("unknown leakage")?;
    Ok(())
}

fn get_leakage2(s: &Scenario) -> Result<&'static str, NotHere> {
    match &s.controller {
        ControllerSpec::RsmcNq(c) => Ok(c.observer.leakage2.name()),
        other => Err(not_with("controller.kind", other.kind().name())),
    }
}

fn set_leakage2(s: &mut Scenario, name: &str) -> Result<(), String> {
    observer(s)?.leakage2 = LeakageKind::from_name(name).ok_or("unknown leakage")?;
    Ok(())
}

fn get_projection(s: &Scenario) -> Result<&'static str, NotHere> {
    match &s.controller {
        ControllerSpec::RsmcNq(c) => Ok(c.observer.projection.name()),
        other => Err(not_with("controller.kind", other.kind().name())),
    }
}

fn set_projection(s: &mut Scenario, name: &str) -> Result<(), String> {
    observer(s)?.projection = ProjectionKind::from_name(name).ok_or("unknown projection")?;
    Ok(())
}

fn get_robust(s: &Scenario) -> Result<&'static str, NotHere> {
    match &s.controller {
        ControllerSpec::RsmcNq(c) => Ok(c.observer.robust_switch.name()),
        other => Err(not_with("controller.kind", other.kind().name())),
    }
}

fn set_robust(s: &mut Scenario, name: &str) -> Result<(), String> {
    observer(s)?.robust_switch = SwitchKind::from_name(name).ok_or("unknown switch")?;
    Ok(())
}

fn set_reference_kind(s: &mut Scenario, name: &str) -> Result<(), String> {
    let k = ReferenceKind::from_name(name).ok_or("unknown reference")?;
    if k != reference_kind(&s.reference) {
        let a = *ref_amplitude(s)?;
        s.reference = default_reference(k, a);
    }
    Ok(())
}

fn set_disturbance_kind(s: &mut Scenario, name: &str) -> Result<(), String> {
    let k = DisturbanceKind::from_name(name).ok_or("unknown disturbance")?;
    if k != disturbance_kind(&s.disturbance) {
        let v = dist_value(s).map(|v| *v).unwrap_or(0.0);
        s.disturbance = default_disturbance(k, v);
    }
    Ok(())
}

// ---------------------------------------------------------------- cross-field rules

fn steps_rule(s: &Scenario) -> Result<(), String> {
    let steps = s.duration / s.simulation.dt;
    if steps > 2e9 {
        return Err(format!(
            "= {}: gives {steps:.3e} steps for duration {}; at most 2e9 are allowed",
            s.simulation.dt, s.duration
        ));
    }
    Ok(())
}

/// A number in a message: as written for ordinary magnitudes, in exponent form for the very
/// large and the very small (`1e308`, not 309 digits).
pub(crate) fn show(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-3..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// f32 lanes exist for the RSMC's kernel, on the fixed-step solver.
fn precision_rule(s: &Scenario) -> Result<(), String> {
    if s.simulation.precision != PrecisionKind::F32 {
        return Ok(());
    }
    if s.controller_kind() != ControllerKind::RsmcNq {
        return Err(
            "= \"f32\": f32 lanes are available for controller kind = \"rsmc_nq\" only \
             (the smc and pid baselines run in f64; use precision = \"f64\")"
                .into(),
        );
    }
    if s.simulation.solver != SolverKind::Rk4 {
        return Err("= \"f32\": needs solver = \"rk4\" (the adaptive solver runs in f64)".into());
    }
    if let ControllerSpec::RsmcNq(c) = &s.controller {
        let n = BATCH_NODES;
        if c.rbf.nodes != n {
            return Err(format!(
                "= \"f32\": needs controller.rbf.nodes = {n} (f32 lanes are compiled for the \
                 paper's node count; this scenario has {}; use precision = \"f64\")",
                c.rbf.nodes
            ));
        }
    }
    Ok(())
}

fn adaptive_rule(s: &Scenario) -> Result<(), String> {
    if s.simulation.solver != SolverKind::Adaptive {
        return Ok(());
    }
    if s.simulation.mode != crate::sim::engine::Mode::Continuous {
        return Err("= \"adaptive\": needs mode = \"continuous\"".into());
    }
    let sn = &s.sensor;
    let offending = [
        ("sensor.noise_std", sn.noise_std),
        ("sensor.velocity_noise_std", sn.velocity_noise_std),
        ("sensor.bias", sn.bias.abs()),
        ("sensor.quantization", sn.quantization),
        ("sensor.delay_samples", sn.delay_samples as f64),
    ]
    .into_iter()
    .find(|(_, v)| *v > 0.0);
    if let Some((path, v)) = offending {
        return Err(format!(
            "= \"adaptive\": needs a noise-free, unquantised, undelayed sensor, but {path} = \
             {} (set it to 0, or use solver = \"rk4\")",
            show(v)
        ));
    }
    if matches!(s.disturbance, Shape::WhiteNoise { .. }) {
        return Err(
            "= \"adaptive\": needs no white-noise disturbance, but disturbance.kind = \
                    \"white_noise\" (use solver = \"rk4\")"
                .into(),
        );
    }
    if s.controller_kind() != ControllerKind::RsmcNq {
        return Err("= \"adaptive\": is available for controller kind = \"rsmc_nq\" only".into());
    }
    Ok(())
}

// ---------------------------------------------------------------- the table

const HURWITZ: &str = "> 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)";

macro_rules! param {
    ($path:literal, $unit:literal, $doc:literal, $source:expr, $access:expr, $range:expr) => {
        Param {
            path: $path,
            unit: $unit,
            doc: $doc,
            source: $source,
            access: $access,
            range: $range,
            extra: None,
        }
    };
    ($path:literal, $unit:literal, $doc:literal, $source:expr, $access:expr, $range:expr, $extra:expr) => {
        Param {
            path: $path,
            unit: $unit,
            doc: $doc,
            source: $source,
            access: $access,
            range: $range,
            extra: Some($extra),
        }
    };
}

const PAPER: &str = "paper §3";
const TEXTBOOK: &str = "textbook (Liu, ch. 11 single-link program); not in the paper";
const OURS: &str = "ours (docs/model.md §5)";

/// Every parameter, in the order a scenario is checked.
pub static PARAMS: &[Param] = &[
    param!(
        "duration",
        "s",
        "simulated time",
        "ours: 10 s when left out, the span of the paper's figures",
        Access::F64(|s| Ok(&mut s.duration)),
        |_| Range::between((0.0, true), (1e7, false), "in (0, 1e7] s")
    ),
    // plant (eqs. 1-3)
    param!(
        "plant.J",
        "kg·m²",
        "moment of inertia J (eq. 1)",
        TEXTBOOK,
        Access::F64(|s| Ok(&mut s.plant.model.j)),
        |_| Range::positive()
    ),
    param!(
        "plant.m",
        "kg",
        "mass m (eq. 1; the payload test sets 2)",
        TEXTBOOK,
        Access::F64(|s| Ok(&mut s.plant.model.m)),
        |_| Range::positive()
    ),
    param!(
        "plant.l",
        "m",
        "link length l (eq. 1)",
        TEXTBOOK,
        Access::F64(|s| Ok(&mut s.plant.model.l)),
        |_| Range::positive()
    ),
    param!(
        "plant.g",
        "m/s²",
        "gravitational acceleration (eq. 1)",
        TEXTBOOK,
        Access::F64(|s| Ok(&mut s.plant.model.gravity)),
        |_| Range::nonnegative()
    ),
    param!(
        "plant.q0",
        "rad",
        "initial angle q(0)",
        OURS,
        Access::F64(|s| Ok(&mut s.plant.x0[0])),
        |_| Range::any()
    ),
    param!(
        "plant.qdot0",
        "rad/s",
        "initial rate q̇(0)",
        OURS,
        Access::F64(|s| Ok(&mut s.plant.x0[1])),
        |_| Range::any()
    ),
    // reference
    param!(
        "reference.kind",
        "",
        "shape of x1d(t)",
        "required in a file",
        Access::Choice {
            names: ReferenceKind::NAMES,
            get: |s| Ok(reference_kind(&s.reference).name()),
            set: set_reference_kind
        },
        |_| Range::names(ReferenceKind::NAMES)
    ),
    param!(
        "reference.amplitude",
        "rad",
        "step height or sine amplitude",
        "paper, Figures 1 and 4",
        Access::F64(ref_amplitude),
        |_| Range::any()
    ),
    param!(
        "reference.t0",
        "s",
        "start time (step, quintic_step)",
        OURS,
        Access::F64(ref_t0),
        |_| Range::nonnegative()
    ),
    param!(
        "reference.omega",
        "rad/s",
        "ω of the sine",
        "paper, Figure 4 (sin t)",
        Access::F64(|s| ref_sine(s, 0)),
        |_| Range::nonnegative()
    ),
    param!(
        "reference.phase",
        "rad",
        "phase of the sine",
        OURS,
        Access::F64(|s| ref_sine(s, 1)),
        |_| Range::any()
    ),
    param!(
        "reference.offset",
        "rad",
        "offset of the sine",
        OURS,
        Access::F64(|s| ref_sine(s, 2)),
        |_| Range::any()
    ),
    param!(
        "reference.transition",
        "s",
        "transition time of the quintic step",
        OURS,
        Access::F64(ref_transition),
        |_| Range::positive()
    ),
    // controller
    param!(
        "controller.kind",
        "",
        "the control law",
        "paper (rsmc_nq)",
        Access::Choice {
            names: ControllerKind::NAMES,
            get: |s| Ok(s.controller_kind().name()),
            set: set_controller_kind
        },
        |_| Range::names(ControllerKind::NAMES)
    ),
    param!(
        "controller.lambda",
        "1/s",
        "λ, slope of the sliding surface (eq. 28)",
        "paper §3 (RsmcNq::paper; ClassicSmc::baseline)",
        Access::F64(|s| Ok(sliding(s)?.0)),
        |_| Range::positive()
    ),
    param!(
        "controller.reaching",
        "",
        "reaching law (eq. 35)",
        "paper: exponential; SMC baseline: constant",
        Access::Choice {
            names: ReachingKind::NAMES,
            get: get_reaching,
            set: set_reaching
        },
        |_| Range::names(ReachingKind::NAMES)
    ),
    param!(
        "controller.eta",
        "rad/s²",
        "η, switching gain of the reaching law (the SMC's k)",
        "paper §3 (η = 0.1); SMC: k = 2.6 (ours, fits Table 1's SMC timings)",
        Access::F64(reach_eta),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.mu",
        "1/s",
        "μ, linear rate of the reaching law",
        PAPER,
        Access::F64(reach_mu),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.p",
        "",
        "exponent of the power reaching law",
        OURS,
        Access::F64(reach_p),
        |_| Range::between((0.0, true), (1.0, true), "in (0, 1)")
    ),
    param!(
        "controller.switching",
        "",
        "σ(s) in the reaching law (eq. 37)",
        "paper: tanh; SMC baseline: sign",
        Access::Choice {
            names: SwitchKind::NAMES,
            get: get_switching,
            set: set_switching
        },
        |_| Range::names(SwitchKind::NAMES)
    ),
    param!(
        "controller.width",
        "rad/s",
        "α of tanh(s/α), φ of sat(s/φ)",
        "paper §3 (α = 0.1)",
        Access::F64(switch_width),
        |_| Range::positive()
    ),
    param!(
        "controller.u_max",
        "N·m",
        "controller-side limit |u| ≤ u_max (inf: none)",
        "none (the paper's u_d has no value)",
        Access::Limit(u_max),
        |_| Range {
            inf_ok: true,
            ..Range::above(0.0, "> 0 (inf: no limit)")
        }
    ),
    param!(
        "controller.adaptive_eta",
        "",
        "adapt η of the reaching law: η̂̇ = γ|s|sign(|s| − ε) in [η_min, η_max], η̂(0) = η",
        "ours (Plestan et al. 2010; the paper's η is fixed)",
        Access::Bool(|s| Ok(&mut rsmc(s)?.adaptive_eta)),
        |_| Range::flag()
    ),
    param!(
        "controller.eta_gamma",
        "1/s",
        "γ of η̂'s law (rate per unit of |s|)",
        "ours; used with adaptive_eta",
        Access::F64(|s| Ok(&mut rsmc(s)?.eta_gamma)),
        |_| Range::positive()
    ),
    param!(
        "controller.eta_band",
        "rad/s",
        "ε of η̂'s law: η̂ grows while |s| > ε and decays inside",
        "ours; used with adaptive_eta",
        Access::F64(|s| Ok(&mut rsmc(s)?.eta_band)),
        |_| Range::positive()
    ),
    param!(
        "controller.eta_min",
        "rad/s²",
        "lower bound of η̂",
        "ours (the paper's η = 0.1); used with adaptive_eta",
        Access::F64(|s| Ok(&mut rsmc(s)?.eta_min)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.eta_max",
        "rad/s²",
        "upper bound of η̂",
        "ours; used with adaptive_eta",
        Access::F64(|s| Ok(&mut rsmc(s)?.eta_max)),
        |s| {
            let lo = match &s.controller {
                ControllerSpec::RsmcNq(c) => c.eta_min,
                _ => 0.0,
            };
            Range::at_least(lo, format!(">= controller.eta_min = {}", show(lo)))
        }
    ),
    param!(
        "controller.nominal_j",
        "kg·m²",
        "SMC nominal model Ĵ",
        TEXTBOOK,
        Access::F64(|s| nominal(s, 0)),
        |_| Range::positive()
    ),
    param!(
        "controller.nominal_m",
        "kg",
        "SMC nominal model m̂",
        TEXTBOOK,
        Access::F64(|s| nominal(s, 1)),
        |_| Range::positive()
    ),
    param!(
        "controller.nominal_l",
        "m",
        "SMC nominal model l̂",
        TEXTBOOK,
        Access::F64(|s| nominal(s, 2)),
        |_| Range::positive()
    ),
    param!(
        "controller.kp",
        "N·m/rad",
        "PID proportional gain",
        "ours (Pid::baseline)",
        Access::F64(|s| Ok(&mut pid(s)?.kp)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.ki",
        "N·m/(rad·s)",
        "PID integral gain",
        "ours (Pid::baseline)",
        Access::F64(|s| Ok(&mut pid(s)?.ki)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.kd",
        "N·m·s/rad",
        "PID derivative gain",
        "ours (Pid::baseline)",
        Access::F64(|s| Ok(&mut pid(s)?.kd)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.tau",
        "s",
        "PID derivative filter time constant",
        "ours (Pid::baseline)",
        Access::F64(|s| Ok(&mut pid(s)?.tau)),
        |_| Range::positive()
    ),
    param!(
        "controller.kt",
        "1/s",
        "PID anti-windup back-calculation gain",
        "ours (Pid::baseline)",
        Access::F64(|s| Ok(&mut pid(s)?.kt)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.derivative_on_measurement",
        "",
        "PID differentiates −y instead of e",
        "ours (Pid::baseline)",
        Access::Bool(|s| Ok(&mut pid(s)?.derivative_on_measurement)),
        |_| Range::flag()
    ),
    // observer (eqs. 8-10)
    param!(
        "controller.observer.k1",
        "1/s",
        "K1, output injection into x̂1 (eq. 8)",
        PAPER,
        Access::F64(|s| Ok(&mut observer(s)?.k1)),
        |_| Range::above(0.0, HURWITZ)
    ),
    param!(
        "controller.observer.k2",
        "1/s²",
        "K2, output injection into x̂2 (eq. 8)",
        PAPER,
        Access::F64(|s| Ok(&mut observer(s)?.k2)),
        |_| Range::above(0.0, HURWITZ)
    ),
    param!(
        "controller.observer.d1",
        "rad/s²",
        "D1, robust-term gain (eq. 9; the paper's D)",
        PAPER,
        Access::F64(|s| Ok(&mut observer(s)?.d1)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.observer.d2",
        "rad/s²",
        "D2, robust-term gain (eq. 9; the paper's D)",
        PAPER,
        Access::F64(|s| Ok(&mut observer(s)?.d2)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.observer.f1",
        "",
        "diag(F1), adaptation gain of Ŵ1 (eq. 10)",
        "ours (not in the paper; docs/model.md §5)",
        Access::F64(|s| Ok(&mut observer(s)?.f1)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.f2",
        "",
        "diag(F2), adaptation gain of Ŵ2 (eq. 10)",
        "ours (the textbook's 0.5 leaves cm-level sine errors)",
        Access::F64(|s| Ok(&mut observer(s)?.f2)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.kappa1",
        "",
        "κ1, e-modification leakage of Ŵ1 (eq. 10)",
        OURS,
        Access::F64(|s| Ok(&mut observer(s)?.kappa1)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.observer.kappa2",
        "",
        "κ2, e-modification leakage of Ŵ2 (eq. 10)",
        OURS,
        Access::F64(|s| Ok(&mut observer(s)?.kappa2)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.observer.g_min",
        "1/(kg·m²)",
        "floor kept under ĝ by projection",
        OURS,
        Access::F64(|s| Ok(&mut observer(s)?.g_min)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.leakage1",
        "",
        "leakage of Ŵ1's law: e_zero (κ1|ỹ|Ŵ1), sigma, switching_sigma or e_prior (towards Ŵ1(0))",
        "ours (docs/model.md §2; e_zero is the default)",
        Access::Choice {
            names: LeakageKind::NAMES,
            get: get_leakage1,
            set: set_leakage1
        },
        |_| Range::names(LeakageKind::NAMES)
    ),
    param!(
        "controller.observer.sigma1",
        "",
        "σ (sigma), σ₀ (switching_sigma) or ν (e_prior) of Ŵ1's leakage",
        "ours; unused with leakage1 = e_zero",
        Access::F64(|s| Ok(&mut observer(s)?.sigma1)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.m0_1",
        "",
        "M₀ of Ŵ1's switching σ: no leakage while ‖Ŵ1 − Ŵ1(0)‖ ≤ M₀",
        "ours; used with leakage1 = switching_sigma",
        Access::F64(|s| Ok(&mut observer(s)?.m0_1)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.dead_zone1",
        "rad",
        "d₀ of the continuous dead zone on ỹ in Ŵ1's law (0: none)",
        "ours (Ioannou & Sun §8.5.4)",
        Access::F64(|s| Ok(&mut observer(s)?.dead_zone1)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.observer.leakage2",
        "",
        "leakage of Ŵ2's law: e_zero (κ2|ỹ|Ŵ2), sigma, switching_sigma or e_prior (towards Ŵ2(0))",
        "ours (docs/model.md §2; e_zero is the default)",
        Access::Choice {
            names: LeakageKind::NAMES,
            get: get_leakage2,
            set: set_leakage2
        },
        |_| Range::names(LeakageKind::NAMES)
    ),
    param!(
        "controller.observer.sigma2",
        "",
        "σ (sigma), σ₀ (switching_sigma) or ν (e_prior) of Ŵ2's leakage",
        "ours; unused with leakage2 = e_zero",
        Access::F64(|s| Ok(&mut observer(s)?.sigma2)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.m0_2",
        "",
        "M₀ of Ŵ2's switching σ: no leakage while ‖Ŵ2 − Ŵ2(0)‖ ≤ M₀",
        "ours; used with leakage2 = switching_sigma",
        Access::F64(|s| Ok(&mut observer(s)?.m0_2)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.dead_zone2",
        "rad",
        "d₀ of the continuous dead zone on ỹ in Ŵ2's law (0: none)",
        "ours (Ioannou & Sun §8.5.4)",
        Access::F64(|s| Ok(&mut observer(s)?.dead_zone2)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.observer.robust_switch",
        "",
        "σ(ỹ) in the robust term (eq. 9)",
        "paper: sign",
        Access::Choice {
            names: SwitchKind::NAMES,
            get: get_robust,
            set: set_robust
        },
        |_| Range::names(&["sign", "tanh"])
    ),
    param!(
        "controller.observer.robust_eps",
        "rad",
        "ε of tanh(ỹ/ε) (robust_switch = tanh)",
        OURS,
        Access::F64(|s| Ok(&mut observer(s)?.robust_eps)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.composite",
        "",
        "γ_c of composite adaptation: Ŵ1 driven by ỹ + γ_c s_y, s_y = λ(y − x1d) + x̂2 − ẋ1d (0: none)",
        "ours (Lewis-type tracking term; docs/model.md §2)",
        Access::F64(|s| Ok(&mut observer(s)?.composite)),
        |_| Range::nonnegative()
    ),
    param!(
        "controller.observer.projection",
        "",
        "how ĝ is kept in its bounds: hard (floor, per-sample reset) or smooth (Lavretsky et al.)",
        "ours (docs/model.md §2; hard is the default)",
        Access::Choice {
            names: ProjectionKind::NAMES,
            get: get_projection,
            set: set_projection
        },
        |_| Range::names(ProjectionKind::NAMES)
    ),
    param!(
        "controller.observer.projection_band",
        "1/(kg·m²)",
        "δ of the smooth projection: the band inside each bound of ĝ where its outward rate fades",
        "ours; used with projection = smooth",
        Access::F64(|s| Ok(&mut observer(s)?.projection_band)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.g_max",
        "1/(kg·m²)",
        "upper bound of ĝ under the smooth projection (inf: none)",
        "ours; used with projection = smooth",
        Access::F64(|s| Ok(&mut observer(s)?.g_max)),
        |s| {
            let lo = match &s.controller {
                ControllerSpec::RsmcNq(c) => c.observer.g_min + 2.0 * c.observer.projection_band,
                _ => 0.0,
            };
            // said to 12 digits: 0.05 + 2·0.05 reads 0.15, not 0.15000000000000002
            let lo_said: f64 = format!("{lo:.11e}").parse().unwrap_or(lo);
            Range {
                inf_ok: true,
                ..Range::above(
                    lo,
                    format!(
                        "> controller.observer.g_min + 2·controller.observer.projection_band = {} (inf: no upper bound)",
                        show(lo_said)
                    ),
                )
            }
        }
    ),
    param!(
        "controller.observer.regressor_filter",
        "",
        "adapt on the filtered regressor h̄",
        "ours (eq. 7 uses h)",
        Access::Bool(|s| Ok(&mut observer(s)?.regressor_filter)),
        |_| Range::flag()
    ),
    param!(
        "controller.observer.adapt",
        "",
        "adapt Ŵ by eq. (10); false holds Ŵ at its initial value (the ablation)",
        "ours (the paper adapts)",
        Access::Bool(|s| Ok(&mut observer(s)?.adapt)),
        |_| Range::flag()
    ),
    param!(
        "controller.observer.filter_a",
        "1/s",
        "a of h̄̇ = h − a h̄",
        "textbook",
        Access::F64(|s| Ok(&mut observer(s)?.filter_a)),
        |_| Range::positive()
    ),
    param!(
        "controller.observer.x_hat0.0",
        "rad",
        "x̂1(0)",
        OURS,
        Access::F64(|s| Ok(&mut observer(s)?.x_hat0[0])),
        |_| Range::any()
    ),
    param!(
        "controller.observer.x_hat0.1",
        "rad/s",
        "x̂2(0)",
        OURS,
        Access::F64(|s| Ok(&mut observer(s)?.x_hat0[1])),
        |_| Range::any()
    ),
    param!(
        "controller.observer.g_hat0",
        "1/(kg·m²)",
        "ĝ(0), set by a uniform Ŵ2(0)",
        "ours: 1/J of the textbook plant",
        Access::F64(|s| Ok(&mut observer(s)?.g_hat0)),
        |s| {
            let g_min = match &s.controller {
                ControllerSpec::RsmcNq(c) => c.observer.g_min,
                _ => 0.0,
            };
            Range::at_least(
                g_min,
                format!(">= controller.observer.g_min = {}", show(g_min)),
            )
        }
    ),
    param!(
        "controller.observer.w1_0",
        "",
        "every component of Ŵ1(0)",
        "textbook (Ŵ1(0) = 0)",
        Access::F64(|s| Ok(&mut observer(s)?.w1_0)),
        |_| Range::any()
    ),
    // network (eqs. 5, 7)
    param!(
        "controller.rbf.nodes",
        "",
        "node count N",
        PAPER,
        Access::Usize(|s| Ok(&mut rbf(s)?.nodes)),
        |_| Range {
            one_of: Some(SUPPORTED_NODES.iter().map(|&n| n as f64).collect()),
            ..Range::new(format!("one of {SUPPORTED_NODES:?}"))
        }
    ),
    param!(
        "controller.rbf.centre_min",
        "",
        "first centre (both coordinates)",
        "paper §3 (c = (1/3)[−3 … 3])",
        Access::F64(|s| Ok(&mut rbf(s)?.centre_min)),
        |_| Range::any()
    ),
    param!(
        "controller.rbf.centre_max",
        "",
        "last centre (both coordinates)",
        "paper §3 (c = (1/3)[−3 … 3])",
        Access::F64(|s| Ok(&mut rbf(s)?.centre_max)),
        |s| {
            let lo = match &s.controller {
                ControllerSpec::RsmcNq(c) => c.rbf.centre_min,
                _ => 0.0,
            };
            Range::above(lo, format!("> controller.rbf.centre_min = {}", show(lo)))
        }
    ),
    param!(
        "controller.rbf.b",
        "",
        "width b of every Gaussian (eq. 5)",
        PAPER,
        Access::F64(|s| Ok(&mut rbf(s)?.b)),
        |_| Range::positive()
    ),
    // sensor
    param!(
        "sensor.noise_std",
        "rad",
        "std of white noise on y",
        "paper: noise-free except Figure 7",
        Access::F64(|s| Ok(&mut s.sensor.noise_std)),
        |_| Range::nonnegative()
    ),
    param!(
        "sensor.velocity_noise_std",
        "rad/s",
        "std of white noise on the measured rate (SMC)",
        OURS,
        Access::F64(|s| Ok(&mut s.sensor.velocity_noise_std)),
        |_| Range::nonnegative()
    ),
    param!(
        "sensor.bias",
        "rad",
        "constant offset of y (a miscalibrated encoder; the bias sweep of docs/studies.md)",
        "ours (0: none)",
        Access::F64(|s| Ok(&mut s.sensor.bias)),
        |_| Range::any()
    ),
    param!(
        "sensor.seed",
        "",
        "seed of the sensor's noise",
        OURS,
        Access::U64(|s| Ok(&mut s.sensor.seed)),
        |_| Range::new("any whole number >= 0")
    ),
    param!(
        "sensor.noise_stream",
        "",
        "noise generator: pcg (sequential, the default) or philox (counter-based, drawn in the batched engine's lanes)",
        OURS,
        Access::Choice {
            names: NoiseStreamKind::NAMES,
            get: |s| Ok(noise_stream_kind(s.sensor.noise_stream).name()),
            set: |s, n| {
                s.sensor.noise_stream =
                    noise_stream_of(NoiseStreamKind::from_name(n).ok_or("noise_stream")?);
                Ok(())
            }
        },
        |_| Range::names(NoiseStreamKind::NAMES)
    ),
    param!(
        "sensor.quantization",
        "rad",
        "quantisation step of y (0: off)",
        OURS,
        Access::F64(|s| Ok(&mut s.sensor.quantization)),
        |_| Range::nonnegative()
    ),
    param!(
        "sensor.delay_samples",
        "",
        "measurement delay in samples",
        OURS,
        Access::Usize(|s| Ok(&mut s.sensor.delay_samples)),
        |_| Range::ints(0, 100_000)
    ),
    // disturbance
    param!(
        "disturbance.kind",
        "",
        "shape of d(t) (eq. 3)",
        "paper: none",
        Access::Choice {
            names: DisturbanceKind::NAMES,
            get: |s| Ok(disturbance_kind(&s.disturbance).name()),
            set: set_disturbance_kind
        },
        |_| Range::names(DisturbanceKind::NAMES)
    ),
    param!(
        "disturbance.value",
        "rad/s²",
        "level, amplitude or (white_noise) std of d",
        OURS,
        Access::F64(dist_value),
        |s| if matches!(s.disturbance, Shape::WhiteNoise { .. }) {
            Range::nonnegative()
        } else {
            Range::any()
        }
    ),
    param!(
        "disturbance.t0",
        "s",
        "time of the disturbance step",
        OURS,
        Access::F64(dist_t0),
        |_| Range::nonnegative()
    ),
    param!(
        "disturbance.omega",
        "rad/s",
        "ω of a sine disturbance",
        OURS,
        Access::F64(dist_omega),
        |_| Range::nonnegative()
    ),
    param!(
        "disturbance.seed",
        "",
        "seed of white-noise disturbance",
        OURS,
        Access::U64(dist_seed),
        |_| Range::new("any whole number >= 0")
    ),
    // actuator
    param!(
        "actuator.u_max",
        "N·m",
        "physical torque limit (inf: none)",
        "none (the paper gives none)",
        Access::Limit(|s| Ok(&mut s.actuator_u_max)),
        |_| Range {
            inf_ok: true,
            ..Range::above(0.0, "> 0 (inf: no limit)")
        }
    ),
    // simulation
    param!(
        "simulation.mode",
        "",
        "continuous (one ODE) or sampled (firmware update)",
        OURS,
        Access::Choice {
            names: ModeKind::NAMES,
            get: |s| Ok(mode_kind(s.simulation.mode).name()),
            set: |s, n| {
                s.simulation.mode = mode_of(ModeKind::from_name(n).ok_or("mode")?);
                Ok(())
            }
        },
        |_| Range::names(ModeKind::NAMES)
    ),
    param!(
        "simulation.dt",
        "s",
        "integration step (continuous) or controller period (sampled)",
        OURS,
        Access::F64(|s| Ok(&mut s.simulation.dt)),
        |s| Range::between(
            (0.0, true),
            (s.duration, true),
            format!("in (0, duration = {}) s", s.duration)
        ),
        steps_rule
    ),
    param!(
        "simulation.plant_substeps",
        "",
        "plant RK4 steps per controller period (sampled)",
        OURS,
        Access::Usize(|s| Ok(&mut s.simulation.plant_substeps)),
        |_| Range::ints(1, 10_000)
    ),
    param!(
        "simulation.discretization",
        "",
        "controller update in sampled mode",
        "ours (Euler: docs/model.md §4)",
        Access::Choice {
            names: DiscretizationKind::NAMES,
            get: |s| Ok(discretization_kind(s.simulation.discretization).name()),
            set: |s, n| {
                s.simulation.discretization =
                    discretization_of(DiscretizationKind::from_name(n).ok_or("discretization")?);
                Ok(())
            }
        },
        |_| Range::names(DiscretizationKind::NAMES)
    ),
    param!(
        "simulation.output_every",
        "",
        "keep every n-th step in the trace",
        OURS,
        Access::Usize(|s| Ok(&mut s.simulation.output_every)),
        |_| Range::at_least(1.0, ">= 1 (keep every n-th step)")
    ),
    param!(
        "simulation.trace_format",
        "",
        "the trace files of `rsmc run` (csv: ten digits; npy: every bit)",
        OURS,
        Access::Choice {
            names: TraceFormatKind::NAMES,
            get: |s| Ok(s.simulation.trace_format.name()),
            set: |s, n| {
                s.simulation.trace_format = TraceFormatKind::from_name(n).ok_or("trace_format")?;
                Ok(())
            }
        },
        |_| Range::names(TraceFormatKind::NAMES)
    ),
    param!(
        "simulation.metrics_tail",
        "s",
        "tail window of rmse_tail",
        "ours: min(2 s, duration/5)",
        Access::F64(|s| Ok(&mut s.simulation.metrics_tail)),
        |s| Range::between(
            (0.0, true),
            (s.duration, false),
            format!("in (0, duration = {}] s", s.duration)
        )
    ),
    param!(
        "simulation.rtol",
        "",
        "adaptive solver: relative tolerance",
        OURS,
        Access::F64(|s| Ok(&mut s.simulation.rtol)),
        |_| Range::between((0.0, true), (1.0, true), "in (0, 1)")
    ),
    param!(
        "simulation.atol",
        "",
        "adaptive solver: absolute tolerance",
        OURS,
        Access::F64(|s| Ok(&mut s.simulation.atol)),
        |_| Range::positive()
    ),
    param!(
        "simulation.smooth_eps",
        "rad",
        "adaptive solver: ε of tanh(ỹ/ε) for sign(ỹ)",
        OURS,
        Access::F64(|s| Ok(&mut s.simulation.smooth_eps)),
        |_| Range::positive()
    ),
    param!(
        "simulation.state_bound",
        "",
        "|q| or |q̇| above this fails the run",
        OURS,
        Access::F64(|s| Ok(&mut s.simulation.state_bound)),
        |_| Range::positive()
    ),
    param!(
        "simulation.solver",
        "",
        "rk4 (fixed step) or adaptive (DOP853 oracle)",
        OURS,
        Access::Choice {
            names: SolverKind::NAMES,
            get: |s| Ok(s.simulation.solver.name()),
            set: |s, n| {
                s.simulation.solver = SolverKind::from_name(n).ok_or("solver")?;
                Ok(())
            }
        },
        |_| Range::names(SolverKind::NAMES),
        adaptive_rule
    ),
    param!(
        "simulation.precision",
        "",
        "the batched engine's lanes: f64, or f32 (twice the lanes, RSMC only)",
        OURS,
        Access::Choice {
            names: PrecisionKind::NAMES,
            get: |s| Ok(s.simulation.precision.name()),
            set: |s, n| {
                s.simulation.precision = PrecisionKind::from_name(n).ok_or("precision")?;
                Ok(())
            }
        },
        |_| Range::names(PrecisionKind::NAMES),
        precision_rule
    ),
];

/// The parameter at `path`.
pub fn find(path: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.path == path)
}

/// The message for a path that does not exist, with the closest known paths.
pub(crate) fn unknown_path(path: &str) -> String {
    let last = path.rsplit('.').next().unwrap_or(path);
    let near: Vec<&str> = PARAMS
        .iter()
        .map(|p| p.path)
        .filter(|p| p.rsplit('.').next() == Some(last) || p.starts_with(path))
        .take(6)
        .collect();
    if near.is_empty() {
        "unknown parameter path (`rsmc params` lists them)".into()
    } else {
        format!(
            "unknown parameter path; did you mean {}? (`rsmc params` lists them)",
            near.join(", ")
        )
    }
}

/// What the listing shows about one parameter of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParamInfo {
    /// Dotted path.
    pub path: &'static str,
    /// float | integer | bool | choice.
    #[serde(rename = "type")]
    pub ty: ParamType,
    /// The value in this scenario.
    pub value: Value,
    /// The default for a scenario of the same kinds (`None`: required).
    pub default: Option<Value>,
    /// The allowed values.
    pub range: String,
    /// The range's lower bound, where it has one (a slider's end).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// The range's upper bound, where it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Unit.
    pub unit: &'static str,
    /// What it is.
    pub doc: &'static str,
    /// Where the default comes from.
    pub source: &'static str,
}

/// The selector paths: choosing them decides which other paths exist.
const SELECTORS: [&str; 5] = [
    "reference.kind",
    "controller.kind",
    "controller.reaching",
    "controller.switching",
    "disturbance.kind",
];

/// A scenario with the same name, duration and selector choices as `sc` (less `except`) and
/// every other field at its default.
fn defaults_like(sc: &Scenario, except: &str) -> Scenario {
    let mut d = Scenario::minimal(&sc.name, sc.duration, reference_kind(&sc.reference));
    for path in SELECTORS.iter().filter(|&&p| p != except) {
        if let Some(p) = find(path) {
            if let Ok(v) = p.get(sc) {
                let _ = p.write(&mut d, &v);
            }
        }
    }
    d
}

/// Every parameter that applies to `sc`, with its value, default, range, unit and source.
pub fn list(sc: &Scenario) -> Vec<ParamInfo> {
    let base = defaults_like(sc, "");
    PARAMS
        .iter()
        .filter_map(|p| {
            let value = p.get(sc).ok()?;
            let default = if p.path == "reference.kind" || p.path == "duration" {
                None
            } else if SELECTORS.contains(&p.path) {
                p.get(&defaults_like(sc, p.path)).ok()
            } else {
                p.get(&base).ok()
            };
            let range = p.range(sc);
            Some(ParamInfo {
                path: p.path,
                ty: p.ty(),
                value,
                default,
                range: range.text().into_owned(),
                min: range.min.map(|b| b.0).filter(|x| x.is_finite()),
                max: range.max.map(|b| b.0).filter(|x| x.is_finite()),
                unit: p.unit,
                doc: p.doc,
                source: p.source,
            })
        })
        .collect()
}
