//! `study.json`: what a study folder holds, so that `--resume` and `merge` can check that
//! the pieces belong together.

use std::io::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::io_err;
use crate::{Provenance, Shard, StudyError, Sweep};

/// The name of the manifest.
pub const MANIFEST_FILE: &str = "study.json";

/// The version of the study folder layout (throws.csv columns, study.json and
/// summary.json fields). 3: study.json and summary.json record their provenance.
pub const FORMAT_VERSION: u32 = 3;

/// What defines a study: two runs with equal specs give byte-identical throws.csv.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StudySpec {
    /// The study seed; throw i uses [`crate::throw_seed`]`(seed, i)`.
    pub seed: u64,
    /// Throws in the whole study (all shards together).
    pub throws: u64,
    /// The sweeps, in the order given (their cartesian product are the sweep points).
    pub sweeps: Vec<Sweep>,
    /// The estimators, in output order.
    pub estimators: Vec<String>,
    /// A digest of the scene and its `--set` overrides, from the caller; resume and merge
    /// refuse to mix studies of different scenes.
    pub scene_digest: String,
    /// The caller's code version; resume and merge refuse to mix versions.
    pub code_version: String,
}

/// The contents of `study.json`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StudyManifest {
    /// [`FORMAT_VERSION`].
    pub format: u32,
    /// The study.
    #[serde(flatten)]
    pub spec: StudySpec,
    /// Which share of it this folder holds ([`Shard::WHOLE`] for a whole or merged study).
    pub shard: Shard,
    /// The code and the device that made the rows (the first run's, for a study resumed
    /// or merged with `--allow-mixed`).
    #[serde(default)]
    pub provenance: Provenance,
    /// Other code or devices whose rows `--allow-mixed` let in (none: the rows are all
    /// of `provenance`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mixed: Vec<Provenance>,
}

impl StudyManifest {
    pub(crate) fn new(spec: &StudySpec, shard: Shard, provenance: &Provenance) -> StudyManifest {
        StudyManifest {
            format: FORMAT_VERSION,
            spec: spec.clone(),
            shard,
            provenance: provenance.clone(),
            mixed: Vec::new(),
        }
    }

    /// Every provenance the rows have: `provenance`, then `mixed`.
    pub fn provenances(&self) -> impl Iterator<Item = &Provenance> {
        std::iter::once(&self.provenance).chain(&self.mixed)
    }

    /// Lets rows of `others` join this study's: without `allow_mixed`, refuses any of
    /// other code or another device, returning how they differ (for the message); with
    /// it, records each new one in `mixed`.
    pub(crate) fn admit<'a>(
        &mut self,
        others: impl IntoIterator<Item = &'a Provenance>,
        allow_mixed: bool,
    ) -> Result<(), Vec<String>> {
        let mut diff = Vec::new();
        for p in others {
            let d = self.provenance.differences(p);
            if d.is_empty() {
                continue;
            }
            for line in d {
                if !diff.contains(&line) {
                    diff.push(line);
                }
            }
            if allow_mixed && !self.mixed.contains(p) {
                self.mixed.push(p.clone());
            }
        }
        if diff.is_empty() || allow_mixed {
            Ok(())
        } else {
            Err(diff)
        }
    }

    /// Reads `dir/study.json`.
    pub fn read(dir: &Path) -> Result<StudyManifest, StudyError> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        serde_json::from_str(&text).map_err(|source| StudyError::Json { path, source })
    }

    /// Reads `dir/study.json` if it is there and readable (for summary.json's provenance).
    pub(crate) fn read_if_any(dir: &Path) -> Option<StudyManifest> {
        Self::read(dir).ok()
    }

    /// Writes `dir/study.json` durably (temporary file, fsync, rename).
    pub(crate) fn write(&self, dir: &Path) -> Result<(), StudyError> {
        let path = dir.join(MANIFEST_FILE);
        let text = serde_json::to_string_pretty(self).map_err(|source| StudyError::Json {
            path: path.clone(),
            source,
        })? + "\n";
        write_durably(&path, text.as_bytes())
    }

    /// The fields in which `self` differs from `other`, for error messages.
    pub(crate) fn differences(&self, other: &StudyManifest) -> Vec<String> {
        let mut d = Vec::new();
        let (a, b) = (&self.spec, &other.spec);
        if self.format != other.format {
            d.push(format!("format {} vs {}", self.format, other.format));
        }
        if a.seed != b.seed {
            d.push(format!("seed {} vs {}", a.seed, b.seed));
        }
        if a.throws != b.throws {
            d.push(format!("throws {} vs {}", a.throws, b.throws));
        }
        if a.sweeps != b.sweeps {
            d.push("the sweeps differ".to_owned());
        }
        if a.estimators != b.estimators {
            d.push(format!(
                "estimators {} vs {}",
                a.estimators.join(","),
                b.estimators.join(",")
            ));
        }
        if a.scene_digest != b.scene_digest {
            d.push(format!(
                "scene digest {} vs {}",
                a.scene_digest, b.scene_digest
            ));
        }
        if a.code_version != b.code_version {
            d.push(format!(
                "code version {} vs {}",
                a.code_version, b.code_version
            ));
        }
        if self.shard != other.shard {
            d.push(format!(
                "shard {}/{} vs {}/{}",
                self.shard.index, self.shard.count, other.shard.index, other.shard.count
            ));
        }
        d
    }
}

/// Writes a whole file so that a kill leaves either the old or the new contents.
pub(crate) fn write_durably(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    let tmp = path.with_extension("tmp");
    {
        let mut f = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
        f.write_all(bytes).map_err(io_err(&tmp))?;
        f.sync_all().map_err(io_err(&tmp))?;
    }
    std::fs::rename(&tmp, path).map_err(io_err(path))?;
    sync_dir(path);
    Ok(())
}

/// Finishes a file written whole under the temporary name `tmp`: flushes and syncs it,
/// then renames it to `path` (and syncs the folder), so that a kill leaves no partial
/// `path`.
pub(crate) fn finish_tmp(
    w: std::io::BufWriter<std::fs::File>,
    tmp: &Path,
    path: &Path,
) -> Result<(), StudyError> {
    let f = w.into_inner().map_err(|e| StudyError::Io {
        path: tmp.to_owned(),
        source: e.into_error(),
    })?;
    f.sync_all().map_err(io_err(tmp))?;
    std::fs::rename(tmp, path).map_err(io_err(path))?;
    sync_dir(path);
    Ok(())
}

/// fsyncs the folder holding `path`, so a new or renamed file's name is durable too.
/// Best effort: not every platform lets a folder be opened for syncing.
pub(crate) fn sync_dir(path: &Path) {
    if let Some(dir) = path.parent()
        && let Ok(d) = std::fs::File::open(dir)
    {
        let _ = d.sync_all();
    }
}
