//! Resumable studies: the work split into chunks, each written to `parts/` and recorded in the
//! result directory's manifest as it finishes, so that an interrupted study keeps what it
//! finished and the same call resumes where it stopped; and shards, contiguous slices of a
//! study's samples that separate processes (Slurm array tasks) run and a merge joins.

use std::collections::BTreeSet;
use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::io::output::ResultDir;
use crate::Cancel;

/// `K/N`: shard K (1-based) of N.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 1 … n.
    pub k: u64,
    /// Shards in all.
    pub n: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard {s}: expected K/N, e.g. 2/4"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| format!("--shard {s}: K must be a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| format!("--shard {s}: N must be a whole number"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!("--shard {s}: must have 1 <= K <= N"));
        }
        Ok(Shard { k, n })
    }
}

impl Shard {
    /// The sample indices of this shard: contiguous, the same split for any run.
    pub fn range(&self, samples: u64) -> Range<u64> {
        let lo = (self.k - 1) as u128 * samples as u128 / self.n as u128;
        let hi = self.k as u128 * samples as u128 / self.n as u128;
        lo as u64..hi as u64
    }
}

/// What a shard's `shard.json` records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// Which shard.
    pub shard: Shard,
    /// Its first sample index.
    pub first: u64,
    /// One past its last.
    pub end: u64,
}

/// Reads a part file's results back: (its text, its path for messages).
pub type ReadPart<'a, T> = &'a (dyn Fn(&str, &str) -> Result<Vec<T>, Error> + Sync);

/// How a study's chunks are stored and run.
pub struct Chunks<'a, T> {
    /// Units per chunk: the unit of progress, of resumption and of what an interruption keeps.
    pub size: u64,
    /// Digits of a chunk's file name (`parts/0000002048.csv`).
    pub digits: usize,
    /// Runs one chunk's indices.
    pub run: &'a (dyn Fn(Range<u64>) -> Vec<T> + Sync),
    /// Whether a result finished (an interrupted one is neither written nor kept).
    pub finished: &'a (dyn Fn(&T) -> bool + Sync),
    /// A chunk's results as the CSV text of its part file.
    pub write: &'a (dyn Fn(&[T]) -> String + Sync),
    /// A part file's results (text, its path for messages).
    pub read: ReadPart<'a, T>,
}

/// What [`run_chunks`] did.
#[derive(Debug)]
pub struct ChunkRun<T> {
    /// Every finished result, in index order (those of an interrupted chunk that finished
    /// included).
    pub results: Vec<T>,
    /// Results read back from chunks an earlier call finished.
    pub resumed: usize,
    /// The text `Chunks::write` gives of each whole chunk of `results`, in order: the one
    /// written to its part file, or for a chunk read back, its results written again (so that
    /// it is this build's text). A chunk an interruption cut short has none.
    pub texts: Vec<String>,
    /// Stopped by `cancel` before the range was done.
    pub interrupted: bool,
}

/// Runs `range` chunk by chunk into `dir`: a chunk the manifest records as done is read back
/// from `parts/`, any other is run, written and recorded. `progress` is told how many of the
/// range are done after each chunk. Stops at a chunk boundary (or inside one, through
/// `run`'s own polling) once `cancel` is triggered.
pub fn run_chunks<T>(
    dir: &mut ResultDir,
    range: Range<u64>,
    chunks: &Chunks<'_, T>,
    cancel: &Cancel,
    progress: &dyn Fn(u64),
) -> Result<ChunkRun<T>, Error> {
    let done: BTreeSet<String> = dir.units().iter().map(|u| u.name.clone()).collect();
    let mut out = ChunkRun {
        results: Vec::with_capacity((range.end - range.start) as usize),
        resumed: 0,
        texts: Vec::new(),
        interrupted: false,
    };
    let mut start = range.start;
    while start < range.end {
        let end = (start + chunks.size).min(range.end);
        let unit = format!("{start:0width$}", width = chunks.digits);
        let part = format!("parts/{unit}.csv");
        if done.contains(&unit) {
            let p = dir.path(&part);
            let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
            let kept = (chunks.read)(&text, &p.display().to_string())?;
            out.resumed += kept.len();
            out.texts.push((chunks.write)(&kept));
            out.results.extend(kept);
        } else {
            if cancel.is_cancelled() {
                out.interrupted = true;
                break;
            }
            let chunk = (chunks.run)(start..end);
            if !chunk.iter().all(|r| (chunks.finished)(r)) || cancel.is_cancelled() {
                out.interrupted = true;
                out.results
                    .extend(chunk.into_iter().filter(|r| (chunks.finished)(r)));
                break;
            }
            let text = (chunks.write)(&chunk);
            dir.write(&part, text.as_bytes())?;
            dir.record(&unit, crate::RunStatus::Completed.name())?;
            out.texts.push(text);
            out.results.extend(chunk);
        }
        progress(end - range.start);
        start = end;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_samples_contiguously_and_completely() {
        for n in 1..=7u64 {
            let mut next = 0;
            for k in 1..=n {
                let r = Shard { k, n }.range(1000);
                assert_eq!(r.start, next);
                next = r.end;
            }
            assert_eq!(next, 1000);
        }
        assert!("0/4".parse::<Shard>().is_err());
        assert!("5/4".parse::<Shard>().is_err());
        assert!("2-4".parse::<Shard>().is_err());
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { k: 2, n: 4 }));
    }

    #[test]
    fn chunks_resume_and_an_interruption_keeps_what_finished() {
        let root = std::env::temp_dir().join(format!("rsmc-chunks-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let runs = std::sync::Mutex::new(Vec::new());
        let cancel = Cancel::new();
        let run = |r: Range<u64>| {
            runs.lock().unwrap().push(r.start);
            if r.start >= 20 {
                cancel.cancel();
            }
            let first = r.start;
            r.map(|i| (i, first < 20)).collect::<Vec<_>>()
        };
        let chunks = Chunks {
            size: 10,
            digits: 4,
            run: &run,
            finished: &|x: &(u64, bool)| x.1,
            write: &|xs: &[(u64, bool)]| xs.iter().map(|x| format!("{}\n", x.0)).collect(),
            read: &|t: &str, _: &str| Ok(t.lines().map(|l| (l.parse().unwrap(), true)).collect()),
        };
        let mut dir = ResultDir::create_or_resume(&root, false, "test", "key").unwrap();
        let a = run_chunks(&mut dir, 0..35, &chunks, &cancel, &|_| {}).unwrap();
        assert!(a.interrupted);
        assert_eq!(a.results.len(), 20, "the two chunks that finished");
        assert!(dir.path("parts/0010.csv").exists());
        assert!(!dir.path("parts/0020.csv").exists());
        drop(dir);
        // resumed: the finished chunks are read back, not run again
        runs.lock().unwrap().clear();
        let fresh = Cancel::new();
        let run2 = |r: Range<u64>| {
            runs.lock().unwrap().push(r.start);
            r.map(|i| (i, true)).collect::<Vec<_>>()
        };
        let chunks2 = Chunks {
            run: &run2,
            ..chunks
        };
        let mut dir = ResultDir::create_or_resume(&root, false, "test", "key").unwrap();
        let b = run_chunks(&mut dir, 0..35, &chunks2, &fresh, &|_| {}).unwrap();
        assert!(!b.interrupted);
        assert_eq!(b.resumed, 20);
        assert_eq!(*runs.lock().unwrap(), vec![20, 30]);
        assert_eq!(
            b.results.iter().map(|x| x.0).collect::<Vec<_>>(),
            (0..35).collect::<Vec<_>>()
        );
        let _ = std::fs::remove_dir_all(&root);
    }
}
