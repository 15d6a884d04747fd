//! Runs of any length from the command line: the trace streamed to disk as the run goes, the
//! figures drawn from the rows' envelope, and progress on long runs.
//!
//! Memory does not depend on the duration: the rows go to [`rsmc_sim::io::stream::Streamed`]
//! (chunks to a writer thread) and the figures get an envelope of at most 1 920 bins
//! ([`rsmc_sim::io::envelope`]) — the first, lowest, highest and last sample of every signal in
//! each — which is all a 960-pixel-wide plot of the whole run draws.
//!
//! Progress: after a second of wall time, a bar on a terminal (not for `compare`, whose bar
//! counts its runs), or, when stderr is not a terminal (a log, a Slurm job), a line every
//! `RSMC_PROGRESS_SECONDS` seconds (10 by default; the first line after a second, or sooner
//! when the interval is shorter): the simulated time, the speed as a multiple of real time,
//! and the time left.

use std::io::IsTerminal;
use std::path::Path;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rsmc_sim::io::output::write_atomic;
use rsmc_sim::io::stream::{RowEnvelope, Streamed, TraceFiles};
use rsmc_sim::sim::record::Recorder;
use rsmc_sim::sim::trace::TraceRow;
use rsmc_sim::{Error, RunResult, Scenario};

use crate::plot::PIXEL_COLUMNS;

/// Bins of the figures' envelope: twice the pixel columns, so that a run of any length ends
/// with at least one bin per column.
pub const ENVELOPE_BINS: usize = 2 * PIXEL_COLUMNS;

/// Wall time before progress is shown (short runs print nothing), unless the lines are asked
/// for more often than that.
const QUIET_FOR: Duration = Duration::from_secs(1);

/// Seconds between progress lines when `RSMC_PROGRESS_SECONDS` is not set.
const DEFAULT_EVERY: Duration = Duration::from_secs(10);

/// The interval `RSMC_PROGRESS_SECONDS` asks for (unset: the default); a value that is not a
/// finite number ≥ 0 is an error naming the variable, the value and the allowed range.
pub fn progress_interval(value: Option<&str>) -> Result<Duration, String> {
    let Some(v) = value else {
        return Ok(DEFAULT_EVERY);
    };
    match v.trim().parse::<f64>() {
        Ok(s) if (0.0..=1e9).contains(&s) => Ok(Duration::from_secs_f64(s)),
        _ => Err(format!(
            "RSMC_PROGRESS_SECONDS = {v:?}: must be a number of seconds in [0, 1e9]"
        )),
    }
}

/// The progress of one run (see the module's documentation).
pub struct Progress {
    label: String,
    duration: f64,
    start: Instant,
    last: Instant,
    every: Duration,
    bar: Option<ProgressBar>,
    terminal: bool,
    quiet_on_terminal: bool,
    lines: bool,
}

impl Progress {
    /// Progress of a run of `duration` simulated seconds, labelled `label`.
    pub fn new(label: &str, duration: f64) -> Self {
        let every = progress_interval(std::env::var("RSMC_PROGRESS_SECONDS").ok().as_deref())
            .unwrap_or_else(|bad| {
                crate::warn!("rsmc: {bad}; progress lines every 10 s");
                DEFAULT_EVERY
            });
        let now = Instant::now();
        Self {
            label: label.to_string(),
            duration,
            start: now,
            last: now,
            every,
            bar: None,
            terminal: std::io::stderr().is_terminal(),
            quiet_on_terminal: false,
            lines: false,
        }
    }

    /// Progress as log lines only, and only when stderr is not a terminal (where a command's
    /// own bar already shows, e.g. `compare`'s bar over its runs).
    pub fn lines_only(label: &str, duration: f64) -> Self {
        let mut p = Self::new(label, duration);
        p.quiet_on_terminal = true;
        p
    }

    /// "t = 12.5 / 3600 s (0.3 %), 41.2× real time, 1 h 27 min left"
    pub fn describe(&self, t: f64, elapsed: Duration) -> String {
        let wall = elapsed.as_secs_f64().max(1e-9);
        let speed = t / wall;
        let left = if speed > 0.0 {
            (self.duration - t).max(0.0) / speed
        } else {
            f64::INFINITY
        };
        format!(
            "t = {t:.1} / {:.1} s ({:.1} %), {} real time, {} left",
            self.duration,
            100.0 * t / self.duration.max(f64::MIN_POSITIVE),
            speed_text(speed),
            duration_text(left)
        )
    }

    fn tick(&mut self, t: f64) {
        let now = Instant::now();
        let elapsed = now - self.start;
        if elapsed < QUIET_FOR.min(self.every) {
            return;
        }
        if self.terminal && self.quiet_on_terminal {
            return;
        }
        if self.terminal {
            if self.bar.is_some() && now - self.last < Duration::from_millis(100) {
                return;
            }
            let msg = self.describe(t, elapsed);
            let label = &self.label;
            let bar = self.bar.get_or_insert_with(|| {
                let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr());
                bar.set_style(
                    ProgressStyle::with_template("{prefix:>10} [{bar:30}] {msg}")
                        .unwrap_or_else(|_| ProgressStyle::default_bar())
                        .progress_chars("=> "),
                );
                bar.set_prefix(label.clone());
                bar
            });
            bar.set_position((1000.0 * t / self.duration).clamp(0.0, 1000.0) as u64);
            bar.set_message(msg);
            self.last = now;
        } else if now - self.last >= self.every || !self.lines {
            crate::warn!("{}: {}", self.label, self.describe(t, elapsed));
            self.last = now;
            self.lines = true;
        }
    }

    /// Clears the bar (lines stay in the log).
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

fn speed_text(speed: f64) -> String {
    if speed >= 100.0 {
        format!("{speed:.0}×")
    } else {
        format!("{speed:.2}×")
    }
}

/// "45 s", "12 min 5 s", "3 h 20 min".
pub fn duration_text(s: f64) -> String {
    if !s.is_finite() {
        return "unknown time".into();
    }
    let s = s.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, (s % 3600) / 60),
    }
}

/// The streamed files and the progress, as one recorder.
struct WithProgress<'a> {
    stream: &'a mut Streamed,
    progress: Option<&'a mut Progress>,
}

impl Recorder for WithProgress<'_> {
    #[inline]
    fn record(&mut self, row: &TraceRow) -> bool {
        self.stream.record(row)
    }
    fn progress(&mut self, t: f64) {
        if let Some(p) = self.progress.as_deref_mut() {
            p.tick(t);
        }
    }
}

/// Runs `sc` with its trace streamed into `dir` (the files `simulation.trace_format` names),
/// then writes `metrics.json` and the resolved `scenario.toml`. With `envelope` the result's
/// trace holds the rows' envelope (for the figures over the whole run); otherwise it is empty.
/// A failed or interrupted run is written too; a write error is returned (nothing half-written
/// is left).
pub fn stream_run(
    sc: &Scenario,
    dir: &Path,
    envelope: bool,
    progress: Option<&mut Progress>,
) -> Result<RunResult, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let format = sc.simulation.trace_format;
    let files = TraceFiles {
        csv: format.csv().then(|| dir.join("trace.csv")),
        npy: format.npy().then(|| dir.join("trace.npy")),
    };
    let m = &sc.simulation;
    let env =
        envelope.then(|| RowEnvelope::growing(0.0, m.dt * m.output_every as f64, ENVELOPE_BINS));
    let mut stream = Streamed::start(&files, env)?;
    let mut progress = progress;
    let mut r = {
        let mut rec = WithProgress {
            stream: &mut stream,
            progress: progress.as_deref_mut(),
        };
        rsmc_sim::run_guarded_into(sc, &mut rec, crate::interrupt::token())
    };
    if let Some(p) = progress {
        p.finish();
    }
    r.output.trace = stream.finish()?;
    write_summary(&r, dir)?;
    Ok(r)
}

/// `metrics.json` and the resolved `scenario.toml` of a run.
pub fn write_summary(r: &RunResult, dir: &Path) -> Result<(), Error> {
    write_atomic(&dir.join("metrics.json"), r.metrics_json().as_bytes())?;
    write_atomic(&dir.join("scenario.toml"), r.scenario.to_toml().as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_text_says_time_speed_and_time_left() {
        let p = Progress::new("run", 3600.0);
        let s = p.describe(360.0, Duration::from_secs(4));
        assert_eq!(
            s,
            "t = 360.0 / 3600.0 s (10.0 %), 90.00× real time, 36 s left"
        );
        assert_eq!(duration_text(7325.0), "2 h 2 min");
        assert_eq!(duration_text(725.4), "12 min 5 s");
        assert_eq!(duration_text(f64::INFINITY), "unknown time");
        assert_eq!(progress_interval(None), Ok(DEFAULT_EVERY));
        assert_eq!(
            progress_interval(Some(" 0.5")),
            Ok(Duration::from_millis(500))
        );
        for bad in ["ten", "-1", "nan", "inf", ""] {
            let e = progress_interval(Some(bad)).unwrap_err();
            assert!(
                e.contains("RSMC_PROGRESS_SECONDS") && e.contains("[0, 1e9]"),
                "{e}"
            );
        }
    }
}
