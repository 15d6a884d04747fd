//! rsmc's step metrics against python-control's `step_info` on recorded responses
//! (fixtures made by `tools/make-step-info-fixtures.sh`, committed).
//!
//! python-control takes the first sample at or past a level and the sample after the last
//! one outside the band; rsmc interpolates between samples. So rsmc's crossing times lie at
//! most one sample interval before python-control's: rise-time differences are below one
//! sample `dt`, and python-control's settling time minus ours lies in `[0, dt]`.

use std::path::Path;

use rsmc_sim::sim::metrics::step_metrics;

fn load(path: &Path) -> (Vec<f64>, Vec<f64>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut t = Vec::new();
    let mut y = Vec::new();
    for line in text.lines().skip(1) {
        let (a, b) = line.split_once(',').unwrap();
        t.push(a.parse().unwrap());
        y.push(b.parse().unwrap());
    }
    (t, y)
}

#[test]
fn step_metrics_match_python_control() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/step_info");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("step_info.json")).unwrap())
            .unwrap();
    let responses = json["responses"].as_object().unwrap();
    assert!(responses.len() >= 5);
    for (name, pc) in responses {
        let (t, y) = load(&dir.join(format!("{name}.csv")));
        let final_value = pc["final_value"].as_f64().unwrap();
        let dt = pc["dt"].as_f64().unwrap();
        let m = step_metrics(&t, &y, 0.0, final_value);
        let rise = m.rise_time_s.unwrap();
        let settling = m.settling_time_s.unwrap();
        let overshoot = m.overshoot_pct.unwrap();
        let pc_rise = pc["RiseTime"].as_f64().unwrap();
        let pc_settling = pc["SettlingTime"].as_f64().unwrap();
        let pc_overshoot = pc["Overshoot"].as_f64().unwrap();
        eprintln!(
            "{name}: rise {rise:.6} vs {pc_rise:.6}, settling {settling:.6} vs {pc_settling:.6}, \
             overshoot {overshoot:.6} vs {pc_overshoot:.6}"
        );
        let tiny = 1e-9; // rounding of the sample times
        assert!((rise - pc_rise).abs() <= dt + tiny, "{name}: rise");
        let ds = pc_settling - settling;
        assert!(
            (-tiny..=dt + tiny).contains(&ds),
            "{name}: settling difference {ds}"
        );
        // both take the largest sample; the CSV keeps 10 significant digits of y
        assert!((overshoot - pc_overshoot).abs() < 1e-6, "{name}: overshoot");
    }
}
