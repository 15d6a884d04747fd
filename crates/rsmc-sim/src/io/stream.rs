//! Streaming a run's trace to disk while it runs, in memory that does not grow with the run.
//!
//! [`Streamed`] is a [`Recorder`]: the engine's rows are gathered into chunks of [`CHUNK`]
//! rows and handed over a bounded channel to a writer thread, which formats `trace.csv` and
//! `trace.npy` into temporaries beside their targets and keeps the rows' [`Envelope`] for the
//! figures. At most `CHANNEL + 2` chunks are alive at a time (one filling, the channel's,
//! one being written), so memory is a few megabytes whatever the duration; when the disk is
//! slower than the run, the run waits. The formatting runs beside the simulation, on another
//! core.
//!
//! [`Streamed::finish`] renames the files into place — a partial file never replaces a good
//! one — and returns the envelope's rows. Dropped without `finish` (an error elsewhere), the
//! temporaries are removed; on a signal, [`crate::io::output::remove_temporaries`] does it. A write
//! error stops the run at its next row ([`crate::sim::record::REFUSED`]) and `finish` returns the
//! error, naming the file.

use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

use crate::error::Error;
use crate::io::envelope::Envelope;
use crate::io::output::{finish_temporary, temporary_for};
use crate::sim::record::Recorder;
use crate::sim::trace::{csv_row, npy_header, npy_row, Trace, TraceRow, COLUMNS};

/// Rows handed to the writer at a time (512 KiB).
pub const CHUNK: usize = 4096;
/// Chunks waiting in the channel at most.
pub const CHANNEL: usize = 2;

/// The envelope of a run's rows, as the figures keep it.
pub type RowEnvelope = Envelope<TraceRow, 15>;

/// Which trace files to write (`None`: not that format).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TraceFiles {
    /// `trace.csv`, ten significant digits.
    pub csv: Option<PathBuf>,
    /// `trace.npy`, every bit.
    pub npy: Option<PathBuf>,
}

/// A file being written under a temporary name.
struct Pending {
    tmp: PathBuf,
    target: PathBuf,
}

impl Pending {
    fn open(target: &Path) -> Result<(Self, File), Error> {
        let dir = target.parent().unwrap_or_else(|| Path::new("."));
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let tmp = temporary_for(target);
        match File::create(&tmp) {
            Ok(f) => Ok((
                Pending {
                    tmp,
                    target: target.to_path_buf(),
                },
                f,
            )),
            Err(e) => {
                finish_temporary(&tmp);
                Err(Error::io(target, e))
            }
        }
    }

    fn commit(&self) -> Result<(), Error> {
        let r = std::fs::rename(&self.tmp, &self.target).map_err(|e| Error::io(&self.target, e));
        self.abandon();
        r
    }

    fn abandon(&self) {
        let _ = std::fs::remove_file(&self.tmp);
        finish_temporary(&self.tmp);
    }
}

/// What the writer thread ends with.
struct Written {
    envelope: Option<RowEnvelope>,
}

/// The writer thread's files.
struct Sinks {
    csv: Option<(csv::Writer<BufWriter<File>>, PathBuf)>,
    npy: Option<(BufWriter<File>, PathBuf)>,
    envelope: Option<RowEnvelope>,
}

fn csv_error(path: &Path, e: csv::Error) -> Error {
    Error::io(path, std::io::Error::other(e))
}

impl Sinks {
    fn work(mut self, rx: Receiver<Vec<TraceRow>>) -> Result<Written, Error> {
        if let Some((w, p)) = &mut self.csv {
            w.write_record(COLUMNS).map_err(|e| csv_error(p, e))?;
        }
        if let Some((w, p)) = &mut self.npy {
            w.write_all(&npy_header(0)).map_err(|e| Error::io(&*p, e))?;
        }
        let mut cell = String::with_capacity(24);
        let mut bytes = Vec::with_capacity(CHUNK * crate::sim::trace::NPY_ROW_BYTES);
        let mut rows = 0u64;
        for chunk in rx {
            if let Some((w, p)) = &mut self.csv {
                for r in &chunk {
                    csv_row(w, &mut cell, r).map_err(|e| csv_error(p, e))?;
                }
            }
            if let Some((w, p)) = &mut self.npy {
                bytes.clear();
                for r in &chunk {
                    npy_row(&mut bytes, r);
                }
                w.write_all(&bytes).map_err(|e| Error::io(&*p, e))?;
            }
            if let Some(env) = &mut self.envelope {
                for r in &chunk {
                    env.push(*r);
                }
            }
            rows += chunk.len() as u64;
        }
        if let Some((w, p)) = self.csv {
            w.into_inner()
                .map_err(|e| Error::io(&p, std::io::Error::other(e.to_string())))?
                .into_inner()
                .map_err(|e| Error::io(&p, e.into_error()))?;
        }
        if let Some((w, p)) = self.npy {
            // the header again, now with the row count (same length: see `npy_header`)
            let mut f = w.into_inner().map_err(|e| Error::io(&p, e.into_error()))?;
            f.seek(SeekFrom::Start(0))
                .and_then(|_| f.write_all(&npy_header(rows)))
                .map_err(|e| Error::io(&p, e))?;
        }
        Ok(Written {
            envelope: self.envelope,
        })
    }
}

/// A recorder that streams the rows to trace files on a writer thread (module docs).
pub struct Streamed {
    chunk: Vec<TraceRow>,
    tx: Option<SyncSender<Vec<TraceRow>>>,
    worker: Option<JoinHandle<Result<Written, Error>>>,
    pending: Vec<Pending>,
}

impl Streamed {
    /// Opens the files' temporaries (an error names the file) and starts the writer;
    /// `envelope` (if any) is fed every row.
    pub fn start(files: &TraceFiles, envelope: Option<RowEnvelope>) -> Result<Self, Error> {
        let mut pending = Vec::new();
        let mut open = |target: &Option<PathBuf>| -> Result<Option<(File, PathBuf)>, Error> {
            match target {
                None => Ok(None),
                Some(t) => {
                    let (p, f) = Pending::open(t)?;
                    pending.push(p);
                    Ok(Some((f, t.clone())))
                }
            }
        };
        let opened = open(&files.csv).and_then(|csv| Ok((csv, open(&files.npy)?)));
        let (csv, npy) = match opened {
            Ok(x) => x,
            Err(e) => {
                pending.iter().for_each(Pending::abandon);
                return Err(e);
            }
        };
        let sinks = Sinks {
            csv: csv.map(|(f, p)| {
                (
                    csv::Writer::from_writer(BufWriter::with_capacity(1 << 20, f)),
                    p,
                )
            }),
            npy: npy.map(|(f, p)| (BufWriter::with_capacity(1 << 20, f), p)),
            envelope,
        };
        let (tx, rx) = sync_channel(CHANNEL);
        let worker = std::thread::Builder::new()
            .name("rsmc-trace-writer".into())
            .spawn(move || sinks.work(rx));
        let worker = match worker {
            Ok(w) => w,
            Err(e) => {
                pending.iter().for_each(Pending::abandon);
                return Err(Error::io("the trace writer thread", e));
            }
        };
        Ok(Self {
            chunk: Vec::with_capacity(CHUNK),
            tx: Some(tx),
            worker: Some(worker),
            pending,
        })
    }

    fn send(&mut self) -> bool {
        let chunk = std::mem::replace(&mut self.chunk, Vec::with_capacity(CHUNK));
        match &self.tx {
            Some(tx) => tx.send(chunk).is_ok(),
            None => false,
        }
    }

    /// Writes what is left, puts the files in place and returns the envelope's rows (empty
    /// without an envelope). On an error nothing is put in place.
    pub fn finish(mut self) -> Result<Trace, Error> {
        if !self.chunk.is_empty() {
            self.send();
        }
        self.tx = None;
        let written = match self.worker.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(Error::internal(
                "the trace files",
                "the writer thread panicked",
            )),
            None => Err(Error::internal(
                "the trace files",
                "the writer was already finished",
            )),
        };
        let pending = std::mem::take(&mut self.pending);
        let result = written.and_then(|w| {
            for p in &pending {
                p.commit()?;
            }
            Ok(Trace {
                rows: w.envelope.map(|e| e.samples()).unwrap_or_default(),
            })
        });
        pending.iter().for_each(Pending::abandon);
        result
    }
}

impl Recorder for Streamed {
    #[inline]
    fn record(&mut self, row: &TraceRow) -> bool {
        self.chunk.push(*row);
        self.chunk.len() < CHUNK || self.send()
    }
}

impl Drop for Streamed {
    fn drop(&mut self) {
        // not finished: stop the writer and leave nothing behind
        self.tx = None;
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
        self.pending.iter().for_each(Pending::abandon);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(n: usize) -> Vec<TraceRow> {
        (0..n)
            .map(|k| TraceRow {
                t: k as f64 * 1e-3,
                q: (k as f64 * 1e-3).sin(),
                u: if k % 2 == 0 { 3.0 } else { -3.0 },
                s: f64::NAN,
                ..Default::default()
            })
            .collect()
    }

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rsmc-stream-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn streamed_files_equal_the_in_memory_ones_byte_for_byte() {
        let d = dir("equal");
        let files = TraceFiles {
            csv: Some(d.join("trace.csv")),
            npy: Some(d.join("trace.npy")),
        };
        let all = rows(3 * CHUNK + 17);
        let mut s = Streamed::start(&files, Some(RowEnvelope::growing(0.0, 1e-3, 64))).unwrap();
        // nothing is in place while the run goes
        assert!(!d.join("trace.csv").exists());
        for r in &all {
            assert!(s.record(r));
        }
        let env = s.finish().unwrap();
        let mem = Trace { rows: all };
        assert_eq!(
            std::fs::read(d.join("trace.csv")).unwrap(),
            mem.to_csv().as_bytes()
        );
        assert_eq!(std::fs::read(d.join("trace.npy")).unwrap(), mem.to_npy());
        assert!(!env.rows.is_empty() && env.rows.len() < 64 * 8);
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "no temporary left: {names:?}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn an_abandoned_stream_leaves_nothing_and_keeps_the_old_file() {
        let d = dir("abandon");
        std::fs::write(d.join("trace.csv"), b"old").unwrap();
        let files = TraceFiles {
            csv: Some(d.join("trace.csv")),
            npy: None,
        };
        let mut s = Streamed::start(&files, None).unwrap();
        for r in &rows(2 * CHUNK) {
            s.record(r);
        }
        drop(s);
        assert_eq!(std::fs::read(d.join("trace.csv")).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_failed_write_stops_the_recorder_and_names_the_file() {
        // /dev/full accepts the open and fails every write: the writer's error ends the stream
        if !Path::new("/dev/full").exists() {
            return;
        }
        let (tx, rx) = sync_channel(CHANNEL);
        let f = File::options().write(true).open("/dev/full").unwrap();
        let sinks = Sinks {
            csv: None,
            npy: Some((BufWriter::with_capacity(16, f), PathBuf::from("/dev/full"))),
            envelope: None,
        };
        let worker = std::thread::spawn(move || sinks.work(rx));
        let mut s = Streamed {
            chunk: Vec::new(),
            tx: Some(tx),
            worker: Some(worker),
            pending: Vec::new(),
        };
        let refused = rows(100 * CHUNK).iter().any(|r| !s.record(r));
        assert!(refused, "the recorder refuses rows once the writer failed");
        let e = s.finish().expect_err("an error").to_string();
        assert!(e.contains("/dev/full"), "{e}");
    }
}
