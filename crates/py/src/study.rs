//! `study(...)`: a Monte Carlo study, run by the study engine into a folder as the CLI
//! runs it, and returned as a `pyarrow.Table` of its throws.csv (the columns of
//! `catchbench_study::table`, typed by their kinds).

use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};

use arrow_array::builder::{
    BooleanBuilder, Float64Builder, StringBuilder, UInt32Builder, UInt64Builder,
};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use catchbench_bench::{BenchRunner, STUDY_BATCH};
use catchbench_recorded::registry::EstimatorRegistry;
use catchbench_study::table::{ThrowsTable, read_throws, row_cells};
use catchbench_study::{
    ColumnKind, ColumnValue, RunOptions, StudyError as RustStudyError, StudySpec, Sweep,
    SweepPoint, ThrowRow, ThrowRunner, ThrowWorker, Unit, UnitOutput,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use pyo3_arrow::PyTable;

use crate::StudyError;
use crate::estimator::{PySpec, RAISED};
use crate::scene::{PyScene, literal, scene_error};

/// Runs a study of `throws` throws of `scene` from `seed` (throw i's seed derived from
/// (seed, i), as the CLI's) with `estimators` (built-in names and Python estimators) on
/// the same throws, at each point of `sweep` (`{"dotted.key": [values]}`, the cartesian
/// product, the last key fastest), and returns throws.csv as a `pyarrow.Table`. With
/// `out`, the study's folder is kept there (it must not exist yet), else it is written to
/// a temporary folder and removed; `report=True` also writes its report there (as the
/// CLI does). A Python estimator's exception stops the study and is
/// raised, with a note naming the throw.
#[pyfunction]
#[pyo3(signature = (scene, throws, seed = 1, estimators = None, threads = None, batch = STUDY_BATCH, sweep = None, progress = false, out = None, report = false))]
#[allow(clippy::too_many_arguments)]
pub fn study<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyScene>,
    throws: u64,
    seed: u64,
    estimators: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
    batch: usize,
    sweep: Option<&Bound<'py, PyDict>>,
    progress: bool,
    out: Option<PathBuf>,
    report: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if throws == 0 {
        return Err(PyValueError::new_err("throws: must be at least 1"));
    }
    if report && out.is_none() {
        return Err(PyValueError::new_err(
            "report=True: needs out=DIR, the folder the report is kept in",
        ));
    }
    if batch == 0 {
        return Err(PyValueError::new_err("batch: must be at least 1"));
    }
    let (names, registry) = estimator_registry(estimators)?;
    let sweeps = match sweep {
        Some(d) => sweeps_of(d)?,
        None => Vec::new(),
    };
    let points = catchbench_study::sweep_points(&sweeps)
        .map_err(|e| PyValueError::new_err(format!("sweep: {e}")))?;
    let scene = scene.get();
    let ctx = crate::gpu()?;
    let provenance = catchbench_study::Provenance {
        adapter: ctx.info.name.clone(),
        backend: ctx.backend_name(),
        driver: ctx.driver(),
        ..catchbench_study::Provenance::default()
    };
    let inner = py
        .detach(|| BenchRunner::new(ctx, &scene.path, &scene.overrides, false, &points))
        .map_err(|e| scene_error(py, &e))?
        .with_registry(registry);
    let spec = StudySpec {
        seed,
        throws,
        sweeps,
        estimators: names,
        scene_digest: catchbench_bench::scene_digest(inner.scenes())
            .map_err(|e| scene_error(py, &e))?,
        code_version: env!("CARGO_PKG_VERSION").to_owned(),
    };
    let opts = RunOptions {
        threads: threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            .max(1),
        batch,
        progress,
        report,
        provenance,
        ..RunOptions::default()
    };
    let runner = PyRunner {
        inner,
        raised: Mutex::new(Vec::new()),
    };
    let (dir, temporary) = match out {
        Some(d) => (d, false),
        None => (temporary_dir(), true),
    };
    let ran = py.detach(|| {
        catchbench_study::run_study(&spec, &opts, &dir, &runner)?;
        read_throws(&dir)
    });
    if temporary {
        let _ = std::fs::remove_dir_all(&dir);
    }
    match ran {
        Ok(table) => arrow_table(py, &table),
        Err(RustStudyError::Runner {
            throw,
            sweep_point,
            message,
        }) => Err(runner.raised_in(py, throw, sweep_point).unwrap_or_else(|| {
            StudyError::new_err(format!(
                "throw {throw} (sweep point {sweep_point}): {message}"
            ))
        })),
        Err(e) => Err(StudyError::new_err(e.to_string())),
    }
}

/// The study's estimator names and the registry that makes them: the built-ins by name,
/// each Python estimator under its `name`.
fn estimator_registry(
    estimators: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vec<String>, EstimatorRegistry)> {
    let mut registry = EstimatorRegistry::builtin();
    let Some(list) = estimators else {
        return Ok((vec!["paper".to_owned()], registry));
    };
    if list.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(
            "estimators=: a list of names and estimator objects, not one str",
        ));
    }
    let mut names = Vec::new();
    for item in list.try_iter()? {
        let item = item?;
        let name = if let Ok(name) = item.extract::<String>() {
            if !EstimatorRegistry::builtin().contains(&name) {
                return Err(PyValueError::new_err(format!(
                    "estimators=: unknown estimator `{name}` (built in: {})",
                    EstimatorRegistry::builtin().names().join(", ")
                )));
            }
            name
        } else {
            let spec = Arc::new(PySpec::of(&item)?);
            if registry.contains(spec.name) {
                return Err(PyValueError::new_err(format!(
                    "estimators=: a Python estimator is named `{}`, as another estimator of the study is",
                    spec.name
                )));
            }
            let name = spec.name.to_owned();
            registry.register(&name, move |scene| spec.estimator(scene));
            name
        };
        if names.contains(&name) {
            return Err(PyValueError::new_err(format!(
                "estimators=: `{name}` is given twice"
            )));
        }
        names.push(name);
    }
    if names.is_empty() {
        return Err(PyValueError::new_err("estimators=: at least one"));
    }
    Ok((names, registry))
}

/// `{"k": [v, ...]}` as the sweeps `--sweep k=v,...` (each value as `--set` takes it).
fn sweeps_of(d: &Bound<'_, PyDict>) -> PyResult<Vec<Sweep>> {
    d.iter()
        .map(|(k, vs)| {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err("sweep=: every key is a dotted scene path (a str)")
            })?;
            if vs.is_instance_of::<PyString>() {
                return Err(PyTypeError::new_err(format!(
                    "sweep={key}: a list of values, not one str"
                )));
            }
            let values = vs
                .try_iter()
                .map_err(|_| PyTypeError::new_err(format!("sweep={key}: a list of values")))?
                .map(|v| {
                    literal(&v?).map_err(|e| PyTypeError::new_err(format!("sweep={key}: {e}")))
                })
                .collect::<PyResult<Vec<String>>>()?;
            if values.is_empty() {
                return Err(PyValueError::new_err(format!("sweep={key}: no values")));
            }
            Ok(Sweep { key, values })
        })
        .collect()
}

/// A folder name for a study that is not kept: in the system's temporary folder, unique
/// to this process and call.
fn temporary_dir() -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    std::env::temp_dir().join(format!(
        "catchbench-study-{}-{}-{nanos}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// throws.csv's rows as a `pyarrow.Table`: one Arrow column per table column, u64 and
/// u32 unsigned, nullable where the column is optional.
fn arrow_table<'py>(py: Python<'py>, table: &ThrowsTable) -> PyResult<Bound<'py, PyAny>> {
    let columns = table.columns();
    let swept: Vec<ColumnKind> = columns[catchbench_study::COLUMNS.len()..]
        .iter()
        .map(|c| c.1)
        .collect();
    let mut builders: Vec<Builder> = columns.iter().map(|c| Builder::new(c.1)).collect();
    for row in &table.rows {
        let cells = row_cells(row, &swept);
        for (b, cell) in builders.iter_mut().zip(cells) {
            b.push(cell);
        }
    }
    let fields: Vec<Field> = columns
        .iter()
        .map(|&(name, kind, optional)| Field::new(name, data_type(kind), optional))
        .collect();
    let schema = Arc::new(Schema::new(fields));
    let arrays: Vec<ArrayRef> = builders.into_iter().map(Builder::finish).collect();
    let batch = RecordBatch::try_new(schema.clone(), arrays)
        .map_err(|e| StudyError::new_err(format!("the table's columns: {e}")))?;
    PyTable::try_new(vec![batch], schema)?.into_pyarrow(py)
}

fn data_type(kind: ColumnKind) -> DataType {
    match kind {
        ColumnKind::U64 => DataType::UInt64,
        ColumnKind::U32 => DataType::UInt32,
        ColumnKind::Str => DataType::Utf8,
        ColumnKind::Bool => DataType::Boolean,
        ColumnKind::F64 => DataType::Float64,
    }
}

/// One column's Arrow builder, by kind.
enum Builder {
    U64(UInt64Builder),
    U32(UInt32Builder),
    Str(StringBuilder),
    Bool(BooleanBuilder),
    F64(Float64Builder),
}

impl Builder {
    fn new(kind: ColumnKind) -> Self {
        match kind {
            ColumnKind::U64 => Self::U64(UInt64Builder::new()),
            ColumnKind::U32 => Self::U32(UInt32Builder::new()),
            ColumnKind::Str => Self::Str(StringBuilder::new()),
            ColumnKind::Bool => Self::Bool(BooleanBuilder::new()),
            ColumnKind::F64 => Self::F64(Float64Builder::new()),
        }
    }

    /// Appends a cell; a null for `None` or for a value of another kind (which
    /// `row_cells` never gives).
    fn push(&mut self, cell: Option<ColumnValue<'_>>) {
        match (self, cell) {
            (Self::U64(b), Some(ColumnValue::U64(x))) => b.append_value(x),
            (Self::U32(b), Some(ColumnValue::U32(x))) => b.append_value(x),
            (Self::Str(b), Some(ColumnValue::Str(x))) => b.append_value(x),
            (Self::Bool(b), Some(ColumnValue::Bool(x))) => b.append_value(x),
            (Self::F64(b), Some(ColumnValue::F64(x))) => b.append_value(x),
            (Self::U64(b), _) => b.append_null(),
            (Self::U32(b), _) => b.append_null(),
            (Self::Str(b), _) => b.append_null(),
            (Self::Bool(b), _) => b.append_null(),
            (Self::F64(b), _) => b.append_null(),
        }
    }

    fn finish(self) -> ArrayRef {
        match self {
            Self::U64(mut b) => Arc::new(b.finish()),
            Self::U32(mut b) => Arc::new(b.finish()),
            Self::Str(mut b) => Arc::new(b.finish()),
            Self::Bool(mut b) => Arc::new(b.finish()),
            Self::F64(mut b) => Arc::new(b.finish()),
        }
    }
}

/// An exception a Python estimator raised, and where.
#[derive(Debug)]
struct Raised {
    throw: u64,
    seed: u64,
    sweep_point: u32,
    estimator: String,
    error: PyErr,
    /// Whether running the throw alone raised it again (else it was raised somewhere in
    /// the batch `throws`, and not again alone).
    alone: bool,
    batch: (u64, u64),
}

/// The bench's runner, with what its workers' Python estimators raised.
#[derive(Debug)]
struct PyRunner {
    inner: BenchRunner,
    raised: Mutex<Vec<Raised>>,
}

impl PyRunner {
    /// The exception raised in `throw` at `sweep_point`, with a note naming the throw.
    fn raised_in(&self, py: Python<'_>, throw: u64, sweep_point: u32) -> Option<PyErr> {
        let mut raised = self.raised.lock().unwrap_or_else(PoisonError::into_inner);
        let k = raised
            .iter()
            .position(|r| r.throw == throw && r.sweep_point == sweep_point)?;
        let r = raised.swap_remove(k);
        let note = if r.alone {
            format!(
                "raised by estimator `{}` in throw {} (seed {}, sweep point {}) of the study",
                r.estimator, r.throw, r.seed, r.sweep_point
            )
        } else {
            format!(
                "raised by estimator `{}` in one of throws {}..={} (sweep point {}) of the \
                 study, run together; none of them raised it again run alone",
                r.estimator, r.batch.0, r.batch.1, r.sweep_point
            )
        };
        crate::add_note(py, &r.error, note);
        Some(r.error)
    }
}

impl ThrowRunner for PyRunner {
    fn worker(&self) -> Result<Box<dyn ThrowWorker + '_>, String> {
        Ok(Box::new(PyWorker {
            inner: self.inner.worker()?,
            raised: &self.raised,
        }))
    }
}

struct PyWorker<'a> {
    inner: Box<dyn ThrowWorker + 'a>,
    raised: &'a Mutex<Vec<Raised>>,
}

/// What this thread's Python estimators raised, taken.
fn take_raised() -> Option<(String, PyErr)> {
    RAISED.with(|r| r.borrow_mut().take())
}

impl PyWorker<'_> {
    fn keep(&self, u: &Unit<'_>, estimator: String, error: PyErr, alone: bool, batch: (u64, u64)) {
        self.raised
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(Raised {
                throw: u.index,
                seed: u.seed,
                sweep_point: u.point.index,
                estimator,
                error,
                alone,
                batch,
            });
    }
}

/// The message a unit's error carries in the study engine.
fn raised_message(estimator: &str) -> String {
    format!("Python estimator `{estimator}` raised an exception")
}

impl ThrowWorker for PyWorker<'_> {
    fn run(
        &mut self,
        index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<Vec<ThrowRow>, String> {
        Ok(self.run_unit(index, seed, point, estimators)?.rows)
    }

    fn run_unit(
        &mut self,
        index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<UnitOutput, String> {
        let out = self.inner.run_unit(index, seed, point, estimators);
        match take_raised() {
            Some((estimator, error)) => {
                let message = raised_message(&estimator);
                let u = Unit { index, seed, point };
                self.keep(&u, estimator, error, true, (index, index));
                Err(message)
            }
            None => out,
        }
    }

    /// The batch in lockstep; where a Python estimator raised, its units again one by
    /// one, to find the throw that raises: the units before it keep their rows.
    fn run_batch(
        &mut self,
        units: &[Unit<'_>],
        estimators: &[String],
    ) -> Vec<Result<UnitOutput, String>> {
        let out = self.inner.run_batch(units, estimators);
        let Some((estimator, error)) = take_raised() else {
            return out;
        };
        let batch = (
            units.first().map_or(0, |u| u.index),
            units.last().map_or(0, |u| u.index),
        );
        let mut results = Vec::with_capacity(units.len());
        let mut stopped = false;
        for u in units {
            if stopped {
                results.push(Err(
                    "not run: a Python estimator raised before it".to_owned()
                ));
                continue;
            }
            let r = self.run_unit(u.index, u.seed, u.point, estimators);
            stopped = r.is_err();
            results.push(r);
        }
        if !stopped && let Some(first) = units.first() {
            // Not raised again alone: the exception is the batch's.
            let message = raised_message(&estimator);
            self.keep(first, estimator, error, false, batch);
            results[0] = Err(message);
        }
        results
    }
}
