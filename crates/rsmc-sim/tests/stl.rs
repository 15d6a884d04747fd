//! Requirements in STL: the parser's tree and its located errors, the robustness semantics on
//! hand-worked traces, and the O(n) windows against the definition evaluated naively on
//! seeded random traces and formulas (every operator, every window, cut by the trace's end).

use rand::{Rng, SeedableRng};
use rsmc_sim::stl::{parse, robustness, Cmp, Formula, Interval, Monitor, Term};

fn sig(cols: &[(&str, &[f64])]) -> Vec<(String, Vec<f64>)> {
    cols.iter()
        .map(|(n, v)| (n.to_string(), v.to_vec()))
        .collect()
}

fn rho0(spec: &str, cols: &[(&str, &[f64])], dt: f64) -> f64 {
    let s = sig(cols);
    let n = s[0].1.len();
    robustness(&parse(spec).unwrap(), &s, n, dt).unwrap()[0]
}

#[test]
fn the_issue_s_example_parses_to_its_tree() {
    let f = parse("always[2,5](abs(e) <= 2e-3) and always(abs(u) <= 20)").unwrap();
    let abs = |s: &str| Term::Abs(Box::new(Term::Signal(s.into())));
    assert_eq!(
        f,
        Formula::And(
            Box::new(Formula::Always(
                Interval { a: 2.0, b: 5.0 },
                Box::new(Formula::Cmp(Cmp::Le, abs("e"), Term::Const(2e-3)))
            )),
            Box::new(Formula::Always(
                Interval {
                    a: 0.0,
                    b: f64::INFINITY
                },
                Box::new(Formula::Cmp(Cmp::Le, abs("u"), Term::Const(20.0)))
            ))
        )
    );
    assert_eq!(f.signals(), ["e", "u"]);
    // precedence: * over +, comparison over not, and over or, or over implies
    let g = parse("not x + 2 * y > 1 or z < 0 and joints[1].u >= -3 -> eventually[0,1] (x == 1)")
        .unwrap();
    assert!(matches!(g, Formula::Implies(..)));
    assert_eq!(g.signals(), ["x", "y", "z", "joints[1].u"]);
    // parentheses around a term and around a formula
    assert!(parse("(e + 1) <= 3").is_ok());
    assert!(parse("always ((e <= 1) and not (u > 2))").is_ok());
    assert!(parse("e <= 1 until[0, 0.5] u >= 2").is_ok());
}

#[test]
fn parse_errors_name_the_column_the_token_and_what_was_expected() {
    let e = |s: &str| parse(s).unwrap_err().to_string();
    assert_eq!(
        e("always[2,5](abs(e) <= )"),
        "column 23: `)`: expected a signal, a number, abs( or ("
    );
    assert_eq!(
        e("always[2 5](e <= 1)"),
        "column 10: `5`: expected `,` between the interval's bounds"
    );
    assert_eq!(
        e("e <= 1 and"),
        "column 11: at the end: expected a signal, a number, abs( or ("
    );
    assert_eq!(
        e("e <= 1 u"),
        "column 8: `u`: expected and, or, implies or the end of the requirement"
    );
    assert!(e("e ~ 1").starts_with("column 3: `~`: is not part of a requirement"));
    assert!(e("always[5,2](e <= 1)").contains("an interval needs 0 <= a <= b"));
    assert!(e("e").contains("expected a comparison"));
    assert_eq!(
        e("always <= 1"),
        "column 8: `<=`: expected a signal, a number, abs( or ("
    );
    assert_eq!(
        e("until <= 1"),
        "column 1: `until`: expected a signal, a number, abs( or ( — not a keyword"
    );
    assert_eq!(e(""), "column 1: at the end: expected a requirement");
}

#[test]
fn robustness_on_hand_worked_traces() {
    let x: &[f64] = &[0.0, 1.0, 3.0, 2.0, -1.0];
    let u: &[f64] = &[5.0, 5.0, 5.0, 5.0, 5.0];
    let c = [("x", x), ("u", u)];
    // predicates: signed distances
    assert_eq!(rho0("x <= 2", &c, 1.0), 2.0);
    assert_eq!(rho0("x >= 2", &c, 1.0), -2.0);
    assert_eq!(rho0("x == 1", &c, 1.0), -1.0);
    assert_eq!(rho0("abs(x - 1) * 2 != 0", &c, 1.0), 2.0);
    // always over the whole trace: the worst margin, at sample 2 (x = 3)
    assert_eq!(rho0("always(x <= 4)", &c, 1.0), 1.0);
    // a window in seconds at dt = 0.5: [0.5, 1.0] s = samples 1..=2
    assert_eq!(rho0("always[0.5,1](x <= 4)", &c, 0.5), 1.0);
    assert_eq!(rho0("eventually[0.5,1](x >= 2)", &c, 0.5), 1.0);
    // a window cut by the end: samples 3..=9 of 5 → 3, 4
    assert_eq!(rho0("always[3,9](x <= 2)", &c, 1.0), 0.0);
    // entirely past the end: □ is +∞, ◇ is −∞ (rtamt's convention)
    assert_eq!(rho0("always[7,9](x <= 2)", &c, 1.0), f64::INFINITY);
    assert_eq!(rho0("eventually[7,9](x <= 2)", &c, 1.0), f64::NEG_INFINITY);
    // boolean connectives
    assert_eq!(rho0("x <= 2 and u <= 6", &c, 1.0), 1.0);
    assert_eq!(rho0("x >= 2 or u <= 6", &c, 1.0), 1.0);
    assert_eq!(rho0("not x <= 2", &c, 1.0), -2.0);
    assert_eq!(rho0("x >= 2 -> u <= 4", &c, 1.0), 2.0);
    // until: x stays >= 0 until x >= 3 (at sample 2): min(ψ_2 = 0, min(φ_0, φ_1) = 0) = 0
    assert_eq!(rho0("x >= 0 until x >= 3", &c, 1.0), 0.0);
    assert_eq!(rho0("x >= 0 until[1,1] x >= 3", &c, 1.0), -2.0);
    // a bound that is not a whole number of periods is refused
    let s = sig(&c);
    let e = robustness(&parse("always[0.3,1](x <= 4)").unwrap(), &s, 5, 0.5)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("0.3 s is not a whole number of sampling periods"),
        "{e}"
    );
    let e = robustness(&parse("always(y <= 4)").unwrap(), &s, 5, 0.5)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "unknown signal `y`; the trace has x, u");
}

/// The definition, evaluated naively (rtamt's padding: +∞ under □, −∞ under ◇ past the end).
fn naive(f: &Formula, x: &[f64], y: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    fn value(t: &Term, x: &[f64], y: &[f64]) -> Vec<f64> {
        match t {
            Term::Signal(s) if s == "x" => x.to_vec(),
            Term::Signal(_) => y.to_vec(),
            Term::Const(c) => vec![*c; x.len()],
            Term::Neg(a) => value(a, x, y).iter().map(|v| -v).collect(),
            _ => unreachable!("the random formulas use signals and (signed) constants"),
        }
    }
    let t = |a: &Term| value(a, x, y);
    let k_of = |s: f64| (s / dt).round() as usize;
    let win = |iv: &Interval, k: usize| {
        let lo = k + k_of(iv.a);
        let hi = if iv.b.is_infinite() {
            n
        } else {
            k + k_of(iv.b)
        };
        (lo, hi)
    };
    match f {
        Formula::Cmp(Cmp::Le, a, b) => t(a).iter().zip(t(b)).map(|(p, q)| q - p).collect(),
        Formula::Cmp(Cmp::Ge, a, b) => t(a).iter().zip(t(b)).map(|(p, q)| p - q).collect(),
        Formula::Not(p) => naive(p, x, y, dt).iter().map(|v| -v).collect(),
        Formula::And(p, q) => naive(p, x, y, dt)
            .iter()
            .zip(naive(q, x, y, dt))
            .map(|(a, b)| a.min(b))
            .collect(),
        Formula::Or(p, q) => naive(p, x, y, dt)
            .iter()
            .zip(naive(q, x, y, dt))
            .map(|(a, b)| a.max(b))
            .collect(),
        Formula::Always(iv, p) | Formula::Eventually(iv, p) => {
            let r = naive(p, x, y, dt);
            let always = matches!(f, Formula::Always(..));
            (0..n)
                .map(|k| {
                    let (lo, hi) = win(iv, k);
                    let vals = (lo..=hi).filter(|&j| j < n).map(|j| r[j]);
                    if always {
                        vals.fold(f64::INFINITY, f64::min)
                    } else {
                        vals.fold(f64::NEG_INFINITY, f64::max)
                    }
                })
                .collect()
        }
        Formula::Until(iv, p, q) => {
            let (rp, rq) = (naive(p, x, y, dt), naive(q, x, y, dt));
            (0..n)
                .map(|k| {
                    let (lo, hi) = win(iv, k);
                    (lo..=hi)
                        .filter(|&j| j < n)
                        .map(|j| rq[j].min((k..j).map(|i| rp[i]).fold(f64::INFINITY, f64::min)))
                        .fold(f64::NEG_INFINITY, f64::max)
                })
                .collect()
        }
        _ => unreachable!(),
    }
}

fn random_formula(rng: &mut rand_pcg::Pcg64Mcg, depth: u32) -> String {
    random_formula_with(rng, depth, 0.25)
}

/// A random formula whose windows are unbounded with probability `p_unbounded`.
fn random_formula_with(rng: &mut rand_pcg::Pcg64Mcg, depth: u32, p_unbounded: f64) -> String {
    let random_formula =
        |rng: &mut rand_pcg::Pcg64Mcg, d: u32| random_formula_with(rng, d, p_unbounded);
    let atom = |rng: &mut rand_pcg::Pcg64Mcg| {
        let s = if rng.random_bool(0.5) { "x" } else { "y" };
        let op = if rng.random_bool(0.5) { "<=" } else { ">=" };
        format!("{s} {op} {:.2}", rng.random_range(-1.0..1.0))
    };
    if depth == 0 || rng.random_bool(0.2) {
        return atom(rng);
    }
    let iv = |rng: &mut rand_pcg::Pcg64Mcg| {
        if rng.random_bool(p_unbounded) {
            String::new()
        } else {
            let a = rng.random_range(0..6);
            let b = a + rng.random_range(0..8);
            format!("[{}, {}]", a as f64 * 0.1, b as f64 * 0.1)
        }
    };
    match rng.random_range(0..6) {
        0 => format!("not ({})", random_formula(rng, depth - 1)),
        1 => format!(
            "({}) and ({})",
            random_formula(rng, depth - 1),
            random_formula(rng, depth - 1)
        ),
        2 => format!(
            "({}) or ({})",
            random_formula(rng, depth - 1),
            random_formula(rng, depth - 1)
        ),
        3 => format!("always{} ({})", iv(rng), random_formula(rng, depth - 1)),
        4 => format!("eventually{} ({})", iv(rng), random_formula(rng, depth - 1)),
        _ => format!(
            "({}) until{} ({})",
            random_formula(rng, depth - 1),
            iv(rng),
            random_formula(rng, depth - 1)
        ),
    }
}

#[test]
fn the_windows_equal_the_definition_on_random_formulas_and_traces() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(23);
    for case in 0..400 {
        let n = rng.random_range(1..40);
        let x: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let spec = random_formula(&mut rng, 3);
        let f = parse(&spec).unwrap_or_else(|e| panic!("{spec}: {e}"));
        let s = sig(&[("x", &x), ("y", &y)]);
        let got = robustness(&f, &s, n, 0.1).unwrap();
        let want = naive(&f, &x, &y, 0.1);
        // min, max and negation only pick and flip the inputs: equal to the bit
        for k in 0..n {
            assert_eq!(
                got[k].to_bits(),
                want[k].to_bits(),
                "case {case}: {spec} at {k}"
            );
        }
    }
}

/// Feeds the columns to a monitor sample by sample.
fn monitored(mut m: Monitor, x: &[f64], y: &[f64]) -> Vec<f64> {
    let order: Vec<bool> = m.signals().iter().map(|s| s == "x").collect();
    for k in 0..x.len() {
        let sample: Vec<f64> = order
            .iter()
            .map(|&is_x| if is_x { x[k] } else { y[k] })
            .collect();
        m.push(&sample);
    }
    m.finish().unwrap()
}

#[test]
fn the_online_monitor_equals_the_offline_robustness_bit_for_bit() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(29);
    let (mut at_zero, mut every) = (0, 0);
    for case in 0..600 {
        // some traces span several of the monitor's blocks of 64 samples
        let n = if case % 3 == 0 {
            rng.random_range(60..300)
        } else {
            rng.random_range(1..60)
        };
        let x: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let unbounded = if case % 2 == 0 { 0.0 } else { 0.3 };
        let spec = random_formula_with(&mut rng, 3, unbounded);
        let f = parse(&spec).unwrap();
        let want = robustness(&f, &sig(&[("x", &x), ("y", &y)]), n, 0.1).unwrap();
        // rho(0): every formula whose unbounded windows sit under boolean connectives only
        match Monitor::new(&f, 0.1) {
            Ok(m) => {
                let got = monitored(m, &x, &y);
                assert_eq!(got.len(), 1);
                assert_eq!(got[0].to_bits(), want[0].to_bits(), "case {case}: {spec}");
                at_zero += 1;
            }
            Err(e) => {
                assert!(unbounded > 0.0, "case {case}: {spec}: {e}");
                assert!(e.to_string().contains("bounded memory"), "{e}");
            }
        }
        // rho(k) at every k: bounded windows
        if unbounded == 0.0 {
            let got = monitored(Monitor::at_every_sample(&f, 0.1).unwrap(), &x, &y);
            assert_eq!(got.len(), n);
            for k in 0..n {
                assert_eq!(
                    got[k].to_bits(),
                    want[k].to_bits(),
                    "case {case}: {spec} at {k}"
                );
            }
            every += 1;
        }
    }
    // the unbounded half is not all refused, and the bounded half is all compared
    assert!(at_zero > 400, "{at_zero}");
    assert_eq!(every, 300);
}

#[test]
fn the_online_monitor_holds_its_windows_only() {
    let f = parse(
        "always(x <= 2 implies eventually[0, 0.5](y >= 0)) and (x <= 1 until[0, 0.2] y >= 0.5)",
    )
    .unwrap();
    let mut m = Monitor::new(&f, 0.01).unwrap();
    let mut most = 0;
    for k in 0..100_000 {
        let t = k as f64 * 0.01;
        m.push(&[t.sin(), (3.0 * t).cos()]);
        most = most.max(m.held());
    }
    // the 0.5-s window: at most 51 values in its wedge, the implication's left side waits in a
    // queue for the window's 50-sample delay, and a block of samples gathers (two signals);
    // 100 000 samples went by
    assert!(
        most <= 2 * 51 + 4 + 2 * rsmc_sim::stl::online::BLOCK,
        "{most}"
    );
    let rho = m.finish().unwrap()[0];
    let x: Vec<f64> = (0..100_000).map(|k| (k as f64 * 0.01).sin()).collect();
    let y: Vec<f64> = (0..100_000)
        .map(|k| (3.0 * k as f64 * 0.01).cos())
        .collect();
    let want = robustness(&f, &sig(&[("x", &x), ("y", &y)]), x.len(), 0.01).unwrap()[0];
    assert_eq!(rho.to_bits(), want.to_bits());
}

#[test]
fn the_online_monitor_refuses_an_unbounded_window_below_a_temporal_operator() {
    let f = parse("always(eventually(x >= 0))").unwrap();
    let e = Monitor::new(&f, 0.1).unwrap_err().to_string();
    assert!(
        e.contains("an unbounded `eventually` inside a temporal operator cannot be monitored in bounded memory"),
        "{e}"
    );
    let f = parse("always(x >= 0)").unwrap();
    let e = Monitor::at_every_sample(&f, 0.1).unwrap_err().to_string();
    assert!(e.contains("unbounded `always`"), "{e}");
    let e = Monitor::new(&parse("always[0, 0.15](x >= 0)").unwrap(), 0.1).unwrap_err();
    assert!(
        e.to_string()
            .contains("not a whole number of sampling periods"),
        "{e}"
    );
}
