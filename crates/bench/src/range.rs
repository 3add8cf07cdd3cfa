//! The range experiment of Section II: N throws through the gate, no catching; where
//! they pass (eq. 1's ranges). Throw i of a range run with seed S is physically the
//! same throw as throw i of a study with seed S.

use std::fmt::Write as _;
use std::path::Path;

use catchbench_scene::Scene;
use catchbench_study::throw_seed;
use serde::Serialize;

use crate::BenchError;
use crate::throw::physics_throw;

/// One passage through the gate plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Passage {
    /// Throw index.
    pub throw: u64,
    /// Crossing time, s.
    pub t_pass_s: f64,
    /// Horizontal crossing position, m.
    pub y_m: f64,
    /// Vertical crossing position, m.
    pub z_m: f64,
    /// True launch speed along X, m/s.
    pub v0_true_m_s: f64,
}

/// Eq. 1's ranges and the mean passage (`range.json`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RangeSummary {
    /// Mean horizontal passage, m.
    pub mean_y_m: f64,
    /// Mean vertical passage, m.
    pub mean_z_m: f64,
    /// |max(Y) - min(Y)|, m (eq. 1).
    pub range_y_m: f64,
    /// |max(Z) - min(Z)|, m (eq. 1).
    pub range_z_m: f64,
    /// Throws that crossed the gate.
    pub throws: u64,
    /// Throws that did not (landed first).
    pub lost: u64,
}

/// Runs `throws` physics-only throws of `scene`.
pub fn range_experiment(
    scene: &Scene,
    throws: u64,
    seed: u64,
) -> Result<(Vec<Passage>, RangeSummary), BenchError> {
    let mut passages = Vec::new();
    let mut lost = 0;
    for i in 0..throws {
        let p = physics_throw(scene, throw_seed(seed, i))?;
        match p.flight.gate() {
            Some(g) => passages.push(Passage {
                throw: i,
                t_pass_s: g.t_s,
                y_m: g.position_m[1],
                z_m: g.position_m[2],
                v0_true_m_s: p.flight.states().first().map_or(0.0, |s| s.velocity_m_s[0]),
            }),
            None => lost += 1,
        }
    }
    let n = passages.len().max(1) as f64;
    let (mut y0, mut y1, mut z0, mut z1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in &passages {
        y0 = y0.min(p.y_m);
        y1 = y1.max(p.y_m);
        z0 = z0.min(p.z_m);
        z1 = z1.max(p.z_m);
    }
    let summary = RangeSummary {
        mean_y_m: passages.iter().map(|p| p.y_m).sum::<f64>() / n,
        mean_z_m: passages.iter().map(|p| p.z_m).sum::<f64>() / n,
        range_y_m: if passages.is_empty() {
            0.0
        } else {
            (y1 - y0).abs()
        },
        range_z_m: if passages.is_empty() {
            0.0
        } else {
            (z1 - z0).abs()
        },
        throws: passages.len() as u64,
        lost,
    };
    Ok((passages, summary))
}

/// Writes passages.csv, range.json and the scatter plot (range.png, range.svg).
pub fn write_range(
    dir: &Path,
    scene: &Scene,
    passages: &[Passage],
    summary: &RangeSummary,
) -> Result<(), BenchError> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| BenchError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut csv = String::from("throw,t_pass_s,y_m,z_m,v0_true_m_s\n");
    for p in passages {
        let _ = writeln!(
            csv,
            "{},{},{},{},{}",
            p.throw, p.t_pass_s, p.y_m, p.z_m, p.v0_true_m_s
        );
    }
    let p = dir.join("passages.csv");
    std::fs::write(&p, csv).map_err(io(&p))?;
    let json = serde_json::to_string_pretty(summary).map_err(|source| BenchError::Json {
        what: "range.json",
        source,
    })?;
    let p = dir.join("range.json");
    std::fs::write(&p, json + "\n").map_err(io(&p))?;
    let pts: Vec<(f64, f64)> = passages
        .iter()
        .map(|p| (1e3 * p.y_m, 1e3 * p.z_m))
        .collect();
    let title = format!(
        "{}: {} passages, range {:.0} x {:.0} mm",
        scene.name,
        summary.throws,
        1e3 * summary.range_y_m,
        1e3 * summary.range_z_m
    );
    catchbench_study::write_passage_scatter(dir, "range", &title, &pts).map_err(|e| {
        BenchError::Io {
            path: dir.join("range.png"),
            source: std::io::Error::other(e.to_string()),
        }
    })
}
