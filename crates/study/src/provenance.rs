//! Which code and which GPU made a result: recorded in study.json, summary.json and
//! throw.json, and checked by `--resume` and `merge`, which refuse to mix results of
//! another commit or another adapter unless told to (`--allow-mixed`, recorded).

use serde::{Deserialize, Serialize};

/// What `commit` reads when the build had no git (a source tarball, say).
pub const UNKNOWN: &str = "unknown";

/// The code and the device behind a result. Two results of one build on one adapter
/// have equal provenance, so it does not disturb the byte-for-byte comparisons of runs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The git commit the binary was built from ([`UNKNOWN`] without git).
    pub git_commit: String,
    /// Whether tracked files differed from that commit when it was built.
    pub git_dirty: bool,
    /// `rustc --version` of the build.
    pub rustc: String,
    /// The wgpu adapter that rendered (its name; [`UNKNOWN`] where none was used).
    pub adapter: String,
    /// Its wgpu backend (`Vulkan`, `Gl`, ...).
    pub backend: String,
    /// Its driver and driver version, as wgpu reports them.
    pub driver: String,
}

impl Default for Provenance {
    fn default() -> Self {
        Provenance {
            git_commit: UNKNOWN.to_owned(),
            git_dirty: false,
            rustc: UNKNOWN.to_owned(),
            adapter: UNKNOWN.to_owned(),
            backend: UNKNOWN.to_owned(),
            driver: UNKNOWN.to_owned(),
        }
    }
}

impl Provenance {
    /// The code, as `commit` or `commit (dirty)`.
    pub fn code(&self) -> String {
        if self.git_dirty {
            format!("{} (dirty)", self.git_commit)
        } else {
            self.git_commit.clone()
        }
    }

    /// The device, as `adapter (backend, driver)`.
    pub fn device(&self) -> String {
        format!("{} ({}, {})", self.adapter, self.backend, self.driver)
    }

    /// What makes `self` and `other` results of different code or devices: the commit
    /// (with the dirty flag) and the adapter (name, backend and driver). The rustc
    /// version is recorded, not compared (Rust does not reassociate floating point).
    pub fn differences(&self, other: &Provenance) -> Vec<String> {
        let mut d = Vec::new();
        if self.git_commit != other.git_commit || self.git_dirty != other.git_dirty {
            d.push(format!("commit {} vs {}", self.code(), other.code()));
        }
        if self.adapter != other.adapter
            || self.backend != other.backend
            || self.driver != other.driver
        {
            d.push(format!("adapter {} vs {}", self.device(), other.device()));
        }
        d
    }
}
