//! Running a study: worker threads, the reorder buffer, the append-only throws.csv, and
//! resume.
//!
//! # Work units and order
//! A *unit* is one throw at one sweep point, run for all estimators at once (one call of
//! [`ThrowWorker::run`]). This shard's units are numbered `u = j · P + p` for its j-th
//! throw (study index [`Shard::throw_index`]`(j)`) and sweep point p of P; throws.csv
//! holds them in that order, each unit as one row per estimator in the study's estimator
//! order. So the file is sorted by throw, then sweep point, then estimator.
//!
//! # Threads
//! `threads` workers each build their own [`ThrowWorker`] once (per-thread state such as
//! a renderer lives there) and claim units from a shared counter. A worker may only claim
//! unit u while `u < written + window`, so at most `window` finished units wait in the
//! reorder buffer for an earlier one: memory is flat in the number of throws. The calling
//! thread writes units in order as soon as they are contiguous, so the bytes do not
//! depend on the thread count.
//!
//! # Batches
//! With `batch` K > 1 a worker claims up to K consecutive units at once and runs them in
//! one call of [`ThrowWorker::run_batch`] (the bench renders a batch's throws in lockstep,
//! one submission per stage). A worker's rows must not depend on which units share its
//! batch, so the bytes do not depend on the batch size either.
//!
//! # Durability and resume
//! Rows are appended; after each batch of units written (or, with a
//! `min_sync_interval`, at most that often) the file is `fsync`ed, and only then do the
//! units count as done (progress). A SIGKILL can leave a torn last line or a unit with
//! only some of its estimator rows; `--resume` drops both (truncating the file to the
//! end of the last complete unit), checks that every kept row is the one the study
//! expects at its position (throw, seed, sweep point, estimator), and carries on.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, IsTerminal as _, Write as _};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::{Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

use crate::csvio::{THROWS_FILE, ThrowsReader};
use crate::error::io_err;
use crate::manifest::{MANIFEST_FILE, StudyManifest, StudySpec, sync_dir};
use crate::row::csv_header;
use crate::sidecar;
use crate::{
    Provenance, Shard, StudyError, Summary, SweepPoint, ThrowRow, sweep_points, throw_seed,
};

/// Runs throws. One worker per thread: it is created on its thread and used only there,
/// so it may hold state that is neither `Send` nor `Sync` (a GPU context, scratch buffers).
pub trait ThrowWorker {
    /// Runs throw `index` (seed `seed`) at one sweep point (its overrides) for all the
    /// given estimators, and returns one row per estimator in the given order.
    ///
    /// Must be deterministic in (seed, overrides, estimators). The engine fills in the
    /// rows' `throw`, `seed`, `sweep_point` and `swept`.
    fn run(
        &mut self,
        index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<Vec<ThrowRow>, String>;

    /// Runs several units at once, `units` consecutive in the study's order, and returns
    /// each one's output in that order. Each output must be the one
    /// [`Self::run_unit`] gives for that unit alone. The default runs them one by one.
    fn run_batch(
        &mut self,
        units: &[Unit<'_>],
        estimators: &[String],
    ) -> Vec<Result<UnitOutput, String>> {
        units
            .iter()
            .map(|u| self.run_unit(u.index, u.seed, u.point, estimators))
            .collect()
    }

    /// [`Self::run`] with the unit's sidecar objects ([`RunOptions::sidecars`]: one JSON
    /// object per sidecar file, on one line, without the unit's key, which the engine
    /// writes). The default has none.
    fn run_unit(
        &mut self,
        index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<UnitOutput, String> {
        Ok(UnitOutput {
            rows: self.run(index, seed, point, estimators)?,
            sidecars: Vec::new(),
        })
    }
}

/// One unit of a batch: throw `index` with its seed, at a sweep point.
#[derive(Clone, Copy, Debug)]
pub struct Unit<'a> {
    /// The throw's index in the study.
    pub index: u64,
    /// The throw's seed.
    pub seed: u64,
    /// The sweep point (its overrides).
    pub point: &'a SweepPoint,
}

/// What a worker returns for one unit: a row per estimator, and an object per sidecar.
#[derive(Clone, Debug, Default)]
pub struct UnitOutput {
    /// One row per estimator, in the study's order.
    pub rows: Vec<ThrowRow>,
    /// One JSON object (one line, without the unit's key) per [`RunOptions::sidecars`].
    pub sidecars: Vec<String>,
}

/// Makes one [`ThrowWorker`] per worker thread.
pub trait ThrowRunner: Sync {
    /// Called once on each worker thread, before its first throw.
    fn worker(&self) -> Result<Box<dyn ThrowWorker + '_>, String>;
}

/// A stateless runner from a function (each worker calls the same function).
#[derive(Debug)]
pub struct FnRunner<F>(pub F);

/// The function type [`FnRunner`] wraps.
pub trait ThrowFn:
    Fn(u64, u64, &SweepPoint, &[String]) -> Result<Vec<ThrowRow>, String> + Sync
{
}
impl<F> ThrowFn for F where
    F: Fn(u64, u64, &SweepPoint, &[String]) -> Result<Vec<ThrowRow>, String> + Sync
{
}

struct FnWorker<'a, F>(&'a F);

impl<F: ThrowFn> ThrowWorker for FnWorker<'_, F> {
    fn run(
        &mut self,
        index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<Vec<ThrowRow>, String> {
        (self.0)(index, seed, point, estimators)
    }
}

impl<F: ThrowFn> ThrowRunner for FnRunner<F> {
    fn worker(&self) -> Result<Box<dyn ThrowWorker + '_>, String> {
        Ok(Box::new(FnWorker(&self.0)))
    }
}

/// How to run a study (none of this changes its results).
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Worker threads (≥ 1).
    pub threads: usize,
    /// This process's share.
    pub shard: Shard,
    /// Continue the study already in the folder (or start it if there is none).
    pub resume: bool,
    /// Show progress on stderr: a bar redrawn in place when stderr is a terminal, else
    /// one plain line (done, total, rate, ETA) every `progress_interval`, for the logs
    /// of CI and batch jobs.
    pub progress: bool,
    /// How often the plain progress line is printed off a terminal.
    pub progress_interval: Duration,
    /// Units a worker claims and runs at once ([`ThrowWorker::run_batch`], ≥ 1).
    pub batch: usize,
    /// Units allowed to wait in the reorder buffer; `None`: 4 × threads × batch.
    pub reorder_window: Option<usize>,
    /// fsync at most this often (zero: after every batch of units written). Units
    /// count as done only once synced, whatever this is.
    pub min_sync_interval: Duration,
    /// Write the figures and index.html at the end.
    pub report: bool,
    /// The code and device of this run, recorded in study.json and summary.json.
    pub provenance: Provenance,
    /// On resume, add rows to a study begun by other code or on another device (the
    /// manifest records it); without it that is a [`StudyError::ResumeMismatch`].
    pub allow_mixed: bool,
    /// Sidecar files (paths inside the study folder): one line per unit, in unit order
    /// beside throws.csv, from [`ThrowWorker::run_unit`]; each line starts with its unit's key,
    /// `{"throw":I,"seed":S,"sweep_point":P,`, then the worker's fields.
    /// A study begun with sidecars must be resumed with the same ones.
    pub sidecars: Vec<String>,
}

impl RunOptions {
    /// The units a worker claims at once: `batch`, at least one.
    fn units_per_claim(&self) -> usize {
        self.batch.max(1)
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            threads: 1,
            shard: Shard::WHOLE,
            resume: false,
            progress: true,
            progress_interval: PROGRESS_LINE_EVERY,
            batch: 1,
            reorder_window: None,
            min_sync_interval: Duration::ZERO,
            report: true,
            provenance: Provenance::default(),
            allow_mixed: false,
            sidecars: Vec::new(),
        }
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct StudyOutcome {
    /// Units (throw × sweep point) this run executed.
    pub units_run: u64,
    /// Units found complete in throws.csv on resume.
    pub units_resumed: u64,
    /// The most units that ever waited in the reorder buffer.
    pub max_reorder_buffer: usize,
    /// The bound on that, the window.
    pub reorder_window: usize,
    /// The summary written to summary.json.
    pub summary: Summary,
}

pub(crate) fn validate(spec: &StudySpec) -> Result<Vec<SweepPoint>, StudyError> {
    let bad = |message: String| Err(StudyError::BadConfig { message });
    if spec.estimators.is_empty() {
        return bad("no estimators".to_owned());
    }
    for (i, e) in spec.estimators.iter().enumerate() {
        if e.is_empty() || e.contains([',', '"', '\n', '\r']) {
            return bad(format!(
                "estimator name `{e}` is empty or has , \" or a line break"
            ));
        }
        if spec.estimators[..i].contains(e) {
            return bad(format!("estimator `{e}` is listed twice"));
        }
    }
    sweep_points(&spec.sweeps)
}

/// What the study expects at one unit.
struct Layout<'a> {
    spec: &'a StudySpec,
    shard: Shard,
    points: &'a [SweepPoint],
}

impl Layout<'_> {
    fn units(&self) -> u64 {
        self.shard.len(self.spec.throws) * self.points.len() as u64
    }

    /// (throw index, seed, sweep point) of unit u.
    fn unit(&self, u: u64) -> (u64, u64, &SweepPoint) {
        let p = self.points.len() as u64;
        let i = self.shard.throw_index(u / p);
        (
            i,
            throw_seed(self.spec.seed, i),
            &self.points[(u % p) as usize],
        )
    }
}

/// Runs (or, with `resume`, continues) a study into `out`: study.json, throws.csv,
/// summary.json and, with `opts.report`, the report. See the module docs for how.
pub fn run_study(
    spec: &StudySpec,
    opts: &RunOptions,
    out: &Path,
    runner: &dyn ThrowRunner,
) -> Result<StudyOutcome, StudyError> {
    let points = validate(spec)?;
    if opts.threads == 0 {
        return Err(StudyError::BadConfig {
            message: "threads must be at least 1".to_owned(),
        });
    }
    let layout = Layout {
        spec,
        shard: opts.shard,
        points: &points,
    };
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let manifest = StudyManifest::new(spec, opts.shard, &opts.provenance);
    let csv_path = out.join(THROWS_FILE);
    let keys: Vec<String> = spec.sweeps.iter().map(|s| s.key.clone()).collect();
    let header = csv_header(&keys);

    let exists = csv_path.exists() || out.join(MANIFEST_FILE).exists();
    let (file, start, sidecars) = if exists && !opts.resume {
        return Err(StudyError::OutputExists {
            path: out.to_owned(),
        });
    } else if exists && csv_path.exists() {
        let found = StudyManifest::read(out).map_err(|e| StudyError::ResumeMismatch {
            path: out.to_owned(),
            message: format!("cannot read its study.json: {e}"),
        })?;
        let diff = found.differences(&manifest);
        if !diff.is_empty() {
            return Err(StudyError::ResumeMismatch {
                path: out.to_owned(),
                message: format!("it is a different study ({})", diff.join("; ")),
            });
        }
        admit_run(found, opts, out)?;
        let (mut valid_len, mut units) = scan_for_resume(&csv_path, &header, &layout, None)?;
        let sidecars = resume_sidecars(out, &opts.sidecars, &layout, units)?;
        if sidecars.units < units {
            // Killed between a unit's sidecar lines and its rows: run it again.
            (valid_len, units) =
                scan_for_resume(&csv_path, &header, &layout, Some(sidecars.units))?;
        }
        let file = cut_for_append(&csv_path, valid_len)?;
        (file, units, sidecars.files)
    } else {
        manifest.write(out)?;
        let mut file = File::create(&csv_path).map_err(io_err(&csv_path))?;
        file.write_all(header.as_bytes())
            .map_err(io_err(&csv_path))?;
        file.sync_all().map_err(io_err(&csv_path))?;
        sync_dir(&csv_path);
        (file, 0, create_sidecars(out, &opts.sidecars)?)
    };

    let window = opts
        .reorder_window
        .unwrap_or(4 * opts.threads * opts.units_per_claim())
        .max(1);
    let files = Outputs {
        csv: file,
        csv_path: &csv_path,
        sidecars,
    };
    let (units_run, max_buf) = execute(&layout, opts, window, start, files, runner)?;
    let summary = crate::report::finish_dir(out, opts.report)?;
    Ok(StudyOutcome {
        units_run,
        units_resumed: start,
        max_reorder_buffer: max_buf,
        reorder_window: window,
        summary,
    })
}

/// On resume: this run's provenance must be the study's, or `--allow-mixed` given (then
/// study.json records it before any row is added).
fn admit_run(mut found: StudyManifest, opts: &RunOptions, out: &Path) -> Result<(), StudyError> {
    let before = found.mixed.len();
    found
        .admit([&opts.provenance], opts.allow_mixed)
        .map_err(|diff| StudyError::ResumeMismatch {
            path: out.to_owned(),
            message: format!(
                "its rows were made by other code or on another device ({}); pass \
                 --allow-mixed to add this run's rows anyway (study.json records it)",
                diff.join("; ")
            ),
        })?;
    if found.mixed.len() != before {
        found.write(out)?;
    }
    Ok(())
}

/// The files a run appends to: throws.csv and the sidecars (each with its path).
struct Outputs<'p> {
    csv: File,
    csv_path: &'p Path,
    sidecars: Vec<(File, PathBuf)>,
}

/// A fresh study's sidecar files, empty (their folders made).
fn create_sidecars(out: &Path, names: &[String]) -> Result<Vec<(File, PathBuf)>, StudyError> {
    names
        .iter()
        .map(|name| {
            let path = out.join(name);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(io_err(parent))?;
            }
            let file = File::create(&path).map_err(io_err(&path))?;
            file.sync_all().map_err(io_err(&path))?;
            sync_dir(&path);
            Ok((file, path))
        })
        .collect()
}

/// The sidecars of a resumed study, each cut to the units all of them and throws.csv
/// (`csv_units`) hold complete, and that number of units.
struct ResumedSidecars {
    files: Vec<(File, PathBuf)>,
    units: u64,
}

fn resume_sidecars(
    out: &Path,
    names: &[String],
    layout: &Layout,
    csv_units: u64,
) -> Result<ResumedSidecars, StudyError> {
    let keys = |n: u64| {
        (0..n).map(|u| {
            let (i, seed, p) = layout.unit(u);
            (i, seed, p.index)
        })
    };
    // Each existing sidecar's (byte length, units) of its complete prefix.
    let mut scans = Vec::with_capacity(names.len());
    for name in names {
        let path = out.join(name);
        if !path.exists() {
            if csv_units == 0 {
                scans.push(None);
                continue;
            }
            return Err(StudyError::ResumeMismatch {
                path,
                message: "it is missing: the study was begun without it (resume it as it \
                          was begun, or start a new study)"
                    .to_owned(),
            });
        }
        scans.push(Some(sidecar::scan(&path, keys(csv_units))?));
    }
    let units = scans
        .iter()
        .flatten()
        .map(|s| s.1)
        .fold(csv_units, u64::min);
    let mut files = Vec::with_capacity(names.len());
    for (name, scan) in names.iter().zip(scans) {
        let path = out.join(name);
        let Some((len, held)) = scan else {
            files.extend(create_sidecars(out, std::slice::from_ref(name))?);
            continue;
        };
        // Scanned again only when another file holds fewer units than this one.
        let len = if held == units {
            len
        } else {
            sidecar::scan(&path, keys(units))?.0
        };
        files.push((cut_for_append(&path, len)?, path));
    }
    Ok(ResumedSidecars { files, units })
}

/// Cuts the file at `path` to its first `len` bytes (synced) and opens it for appending.
fn cut_for_append(path: &Path, len: u64) -> Result<File, StudyError> {
    let file = OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(io_err(path))?;
    file.set_len(len).map_err(io_err(path))?;
    file.sync_all().map_err(io_err(path))?;
    OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(io_err(path))
}

/// Checks an existing throws.csv against the study; returns the byte length of its
/// valid prefix (complete units only, at most `limit` of them) and the number of
/// complete units.
fn scan_for_resume(
    path: &Path,
    header: &str,
    layout: &Layout,
    limit: Option<u64>,
) -> Result<(u64, u64), StudyError> {
    let mismatch = |message: String| StudyError::ResumeMismatch {
        path: path.to_owned(),
        message,
    };
    let meta = std::fs::metadata(path).map_err(io_err(path))?;
    if meta.len() < header.len() as u64 {
        // Killed while writing the header: start over.
        let mut f = File::create(path).map_err(io_err(path))?;
        f.write_all(header.as_bytes()).map_err(io_err(path))?;
        f.sync_all().map_err(io_err(path))?;
        return Ok((header.len() as u64, 0));
    }
    let mut reader = ThrowsReader::open(path)?;
    if reader.header != header {
        return Err(mismatch("its header is not this study's".to_owned()));
    }
    let est = &layout.spec.estimators;
    let e_count = est.len() as u64;
    let total_rows = layout.units() * e_count;
    let mut rows = 0u64;
    let mut valid_len = reader.offset;
    let limit_rows = limit.map_or(u64::MAX, |l| l * e_count);
    while let Some(line) = reader.next_line()? {
        if rows >= limit_rows {
            break;
        }
        if rows >= total_rows {
            return Err(mismatch(format!(
                "line {} is past the study's {total_rows} rows",
                reader.line_no()
            )));
        }
        let u = rows / e_count;
        let (i, seed, point) = layout.unit(u);
        let e = &est[(rows % e_count) as usize];
        let r = &line.row;
        if r.throw != i || r.seed != seed || r.sweep_point != point.index || r.estimator != *e {
            return Err(mismatch(format!(
                "line {} holds throw {} seed {} sweep point {} estimator {}, expected throw {i} seed {seed} sweep point {} estimator {e}",
                reader.line_no(),
                r.throw,
                r.seed,
                r.sweep_point,
                r.estimator,
                point.index
            )));
        }
        rows += 1;
        if rows.is_multiple_of(e_count) {
            valid_len = line.end;
        }
    }
    Ok((valid_len, rows / e_count))
}

struct Claims {
    next: u64,
    written: u64,
    abort: bool,
}

type UnitResult = (u64, Result<UnitOutput, String>);

fn lock(m: &Mutex<Claims>) -> std::sync::MutexGuard<'_, Claims> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

fn execute(
    layout: &Layout,
    opts: &RunOptions,
    window: usize,
    start: u64,
    files: Outputs,
    runner: &dyn ThrowRunner,
) -> Result<(u64, usize), StudyError> {
    let end = layout.units();
    if start >= end {
        return Ok((0, 0));
    }
    let claims = Mutex::new(Claims {
        next: start,
        written: start,
        abort: false,
    });
    let cv = Condvar::new();
    let estimators = &layout.spec.estimators;
    let batch = opts.units_per_claim();
    let (tx, rx) = mpsc::channel::<UnitResult>();

    std::thread::scope(|s| {
        for _ in 0..opts.threads {
            let tx = tx.clone();
            let (claims, cv) = (&claims, &cv);
            s.spawn(move || {
                let mut worker = match catch_unwind(AssertUnwindSafe(|| runner.worker())) {
                    Ok(Ok(w)) => w,
                    Ok(Err(m)) => {
                        let u = lock(claims).written;
                        let _ = tx.send((u, Err(format!("could not start a worker: {m}"))));
                        return;
                    }
                    Err(_) => {
                        let u = lock(claims).written;
                        let _ = tx.send((u, Err("the worker factory panicked".to_owned())));
                        return;
                    }
                };
                loop {
                    let (first, last) = {
                        let mut c = lock(claims);
                        while !c.abort && c.next < end && c.next >= c.written + window as u64 {
                            c = cv.wait(c).unwrap_or_else(PoisonError::into_inner);
                        }
                        if c.abort || c.next >= end {
                            return;
                        }
                        let last = (c.next + batch as u64)
                            .min(end)
                            .min(c.written + window as u64);
                        let first = c.next;
                        c.next = last;
                        (first, last)
                    };
                    let units: Vec<Unit> = (first..last)
                        .map(|u| {
                            let (index, seed, point) = layout.unit(u);
                            Unit { index, seed, point }
                        })
                        .collect();
                    let results =
                        catch_unwind(AssertUnwindSafe(|| worker.run_batch(&units, estimators)))
                            .unwrap_or_else(|_| run_alone(worker.as_mut(), &units, estimators));
                    let returned = results.len();
                    let mut results = results.into_iter();
                    for u in first..last {
                        let result = results.next().unwrap_or_else(|| {
                            Err(format!(
                                "the runner returned too few outputs: {returned} for a batch of {} units",
                                units.len()
                            ))
                        });
                        if tx.send((u, result)).is_err() {
                            return;
                        }
                    }
                }
            });
        }
        drop(tx);
        let result = write_in_order(layout, opts, start, files, rx, &claims, &cv);
        lock(&claims).abort = true;
        cv.notify_all();
        result
    })
}

/// `units` one by one, after their batch panicked: the error names the unit that
/// panics, and the units before it keep their rows.
fn run_alone(
    worker: &mut dyn ThrowWorker,
    units: &[Unit],
    estimators: &[String],
) -> Vec<Result<UnitOutput, String>> {
    units
        .iter()
        .map(|u| {
            catch_unwind(AssertUnwindSafe(|| {
                worker.run_unit(u.index, u.seed, u.point, estimators)
            }))
            .unwrap_or_else(|_| Err("the runner panicked".to_owned()))
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn write_in_order(
    layout: &Layout,
    opts: &RunOptions,
    start: u64,
    files: Outputs,
    rx: mpsc::Receiver<UnitResult>,
    claims: &Mutex<Claims>,
    cv: &Condvar,
) -> Result<(u64, usize), StudyError> {
    let end = layout.units();
    let mut files = Appender::new(files);
    let mut pending: BTreeMap<u64, UnitOutput> = BTreeMap::new();
    let mut next_write = start;
    let mut max_buf = 0usize;
    let mut last_sync = Instant::now();
    let mut progress = Progress::new(
        opts.progress,
        opts.progress_interval,
        start,
        end,
        layout.points.len() as u64,
    );
    while next_write < end {
        let Ok((u, result)) = rx.recv() else {
            return Err(runner_error(
                layout,
                next_write,
                "the workers stopped early".to_owned(),
            ));
        };
        pending.insert(u, checked_unit(layout, u, result, files.sidecars.len())?);
        max_buf = max_buf.max(pending.len());
        let before = next_write;
        while let Some(unit) = pending.remove(&next_write) {
            files.append(&unit)?;
            next_write += 1;
        }
        if next_write == before {
            continue;
        }
        {
            lock(claims).written = next_write;
            cv.notify_all();
        }
        if next_write == end || last_sync.elapsed() >= opts.min_sync_interval {
            files.sync()?;
            last_sync = Instant::now();
            progress.update(next_write);
        }
    }
    files.sync()?;
    progress.update(next_write);
    progress.finish();
    Ok((next_write - start, max_buf))
}

/// The error of unit `u`'s runner, naming its throw and sweep point.
fn runner_error(layout: &Layout, u: u64, message: String) -> StudyError {
    let (i, _, p) = layout.unit(u);
    StudyError::Runner {
        throw: i,
        sweep_point: p.index,
        message,
    }
}

/// Unit `u` as its worker returned it, checked (one sidecar entry per sidecar file, one
/// row per estimator in the study's order) and completed: the rows get their throw,
/// seed, sweep point and swept values, the sidecar entries become their lines.
fn checked_unit(
    layout: &Layout,
    u: u64,
    result: Result<UnitOutput, String>,
    sidecar_files: usize,
) -> Result<UnitOutput, StudyError> {
    let fail = |message: String| runner_error(layout, u, message);
    let estimators = &layout.spec.estimators;
    let UnitOutput {
        mut rows,
        sidecars: objects,
    } = result.map_err(fail)?;
    if objects.len() != sidecar_files {
        return Err(fail(format!(
            "returned {} sidecar entries, expected {sidecar_files}",
            objects.len()
        )));
    }
    if rows.len() != estimators.len() || rows.iter().zip(estimators).any(|(r, e)| r.estimator != *e)
    {
        let got: Vec<&str> = rows.iter().map(|r| r.estimator.as_str()).collect();
        return Err(fail(format!(
            "returned rows for [{}], expected one per estimator [{}]",
            got.join(","),
            estimators.join(",")
        )));
    }
    let (i, seed, point) = layout.unit(u);
    for r in &mut rows {
        r.throw = i;
        r.seed = seed;
        r.sweep_point = point.index;
        r.swept.clone_from(&point.overrides);
    }
    let sidecars = objects
        .iter()
        .map(|o| sidecar::line(i, seed, point.index, o))
        .collect::<Result<Vec<_>, _>>()
        .map_err(fail)?;
    Ok(UnitOutput { rows, sidecars })
}

/// throws.csv and the sidecars, buffered, as the writer appends units to them.
struct Appender<'p> {
    csv: BufWriter<File>,
    csv_path: &'p Path,
    sidecars: Vec<(BufWriter<File>, PathBuf)>,
}

impl<'p> Appender<'p> {
    fn new(files: Outputs<'p>) -> Appender<'p> {
        Appender {
            csv: BufWriter::new(files.csv),
            csv_path: files.csv_path,
            sidecars: files
                .sidecars
                .into_iter()
                .map(|(f, p)| (BufWriter::new(f), p))
                .collect(),
        }
    }

    /// Appends a checked unit: its sidecar lines, then its rows.
    fn append(&mut self, unit: &UnitOutput) -> Result<(), StudyError> {
        for ((w, p), text) in self.sidecars.iter_mut().zip(&unit.sidecars) {
            w.write_all(text.as_bytes()).map_err(io_err(p))?;
        }
        for r in &unit.rows {
            self.csv
                .write_all(r.to_csv_line().as_bytes())
                .map_err(io_err(self.csv_path))?;
        }
        Ok(())
    }

    /// Flushes and syncs every file, the sidecars first: a unit in throws.csv always
    /// has its sidecar lines.
    fn sync(&mut self) -> Result<(), StudyError> {
        for (w, p) in &mut self.sidecars {
            w.flush().map_err(io_err(p))?;
            w.get_ref().sync_data().map_err(io_err(p))?;
        }
        let path = self.csv_path;
        self.csv.flush().map_err(io_err(path))?;
        self.csv.get_ref().sync_data().map_err(io_err(path))
    }
}

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ProgressStyle {
    Off,
    /// A bar redrawn in place (stderr is a terminal).
    Bar,
    /// One plain line per interval (stderr is a file or a pipe).
    Lines(Duration),
}

/// Progress on stderr: throws done, throws/s, ETA; a bar drawn at most every 200 ms on a
/// terminal, else one line per interval.
struct Progress {
    style: ProgressStyle,
    started: Instant,
    last: Option<Instant>,
    start_units: u64,
    end_units: u64,
    per_throw: u64,
    done: u64,
}

const PROGRESS_EVERY: Duration = Duration::from_millis(200);
/// The default interval of the plain progress line off a terminal.
pub const PROGRESS_LINE_EVERY: Duration = Duration::from_secs(10);
const BAR_WIDTH: usize = 30;

impl Progress {
    fn new(wanted: bool, line_every: Duration, start: u64, end: u64, per_throw: u64) -> Progress {
        let style = match (wanted, std::io::stderr().is_terminal()) {
            (false, _) => ProgressStyle::Off,
            (true, true) => ProgressStyle::Bar,
            (true, false) => ProgressStyle::Lines(line_every),
        };
        Progress {
            style,
            started: Instant::now(),
            last: None,
            start_units: start,
            end_units: end,
            per_throw: per_throw.max(1),
            done: start,
        }
    }

    fn update(&mut self, done_units: u64) {
        self.done = done_units;
        match self.style {
            ProgressStyle::Off => {}
            ProgressStyle::Bar => {
                if self.last.is_none_or(|t| t.elapsed() >= PROGRESS_EVERY) {
                    self.last = Some(Instant::now());
                    self.draw_bar();
                }
            }
            ProgressStyle::Lines(every) => {
                if self.last.unwrap_or(self.started).elapsed() >= every {
                    self.last = Some(Instant::now());
                    eprintln!("progress: {}", self.status());
                }
            }
        }
    }

    /// `done/total throws  rate throws/s  ETA h:mm:ss`.
    fn status(&self) -> String {
        let total = self.end_units / self.per_throw;
        let done = self.done / self.per_throw;
        let secs = self.started.elapsed().as_secs_f64();
        let rate = (self.done - self.start_units) as f64 / self.per_throw as f64 / secs.max(1e-9);
        let eta = if rate > 0.0 {
            let s = ((self.end_units - self.done) as f64 / self.per_throw as f64 / rate) as u64;
            format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
        } else {
            "--:--:--".to_owned()
        };
        format!("{done}/{total} throws  {rate:.2} throws/s  ETA {eta}")
    }

    fn draw_bar(&self) {
        let frac = if self.end_units == 0 {
            1.0
        } else {
            self.done as f64 / self.end_units as f64
        };
        let filled = ((frac * BAR_WIDTH as f64) as usize).min(BAR_WIDTH);
        eprint!(
            "\r[{}{}] {}  ",
            "#".repeat(filled),
            ".".repeat(BAR_WIDTH - filled),
            self.status()
        );
    }

    fn finish(&mut self) {
        if self.style == ProgressStyle::Bar {
            self.draw_bar();
            eprintln!();
        }
    }
}
