//! Writing one throw's files: throw.json, trajectory.csv, observations.csv, gantry.csv
//! and, with `--frames`, frames/a_0000.png... and the background frames/a_background.png.

use std::fmt::Write as _;
use std::path::Path;

use catchbench_study::Provenance;

use crate::BenchError;
use crate::throw::ThrowOutcome;

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| BenchError::Io {
        path: path.to_owned(),
        source,
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x}"))
}

/// The version of throw.json's fields. 2: `format` and `provenance` beside the record.
pub const THROW_JSON_FORMAT: u32 = 2;

/// throw.json: the record, with its format and provenance.
#[derive(serde::Serialize)]
struct ThrowJson<'a> {
    format: u32,
    provenance: &'a Provenance,
    #[serde(flatten)]
    record: Option<&'a crate::ThrowRecord>,
}

/// Writes every output file of a throw into `dir` (created if needed); throw.json
/// records `provenance`.
pub fn write_outputs(
    outcome: &ThrowOutcome,
    dir: &Path,
    provenance: &Provenance,
) -> Result<(), BenchError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let doc = ThrowJson {
        format: THROW_JSON_FORMAT,
        provenance,
        record: outcome.records.first(),
    };
    let json = serde_json::to_string_pretty(&doc).map_err(|source| BenchError::Json {
        what: "throw.json",
        source,
    })?;
    let p = dir.join("throw.json");
    std::fs::write(&p, json + "\n").map_err(io(&p))?;

    let mut csv = String::from("t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s\n");
    for s in &outcome.trajectory {
        let [x, y, z] = s.position_m;
        let [vx, vy, vz] = s.velocity_m_s;
        let _ = writeln!(csv, "{},{x},{y},{z},{vx},{vy},{vz}", s.t_s);
    }
    let p = dir.join("trajectory.csv");
    std::fs::write(&p, csv).map_err(io(&p))?;

    let mut csv = String::from(
        "t_s,camera,detected,u_px,v_px,u_true_px,v_true_px,x_est_m,y_est_m,z_est_m,x_true_m,y_true_m,z_true_m,confidence\n",
    );
    for o in &outcome.observations {
        let uv = |p: Option<[f64; 2]>, i: usize| opt(p.map(|a| a[i]));
        let est = |i: usize| opt(o.est_m.map(|a| a[i]));
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            o.t_s,
            o.camera,
            u8::from(o.detected),
            uv(o.uv_px, 0),
            uv(o.uv_px, 1),
            uv(o.uv_true_px, 0),
            uv(o.uv_true_px, 1),
            est(0),
            est(1),
            est(2),
            o.true_m[0],
            o.true_m[1],
            o.true_m[2],
            opt(o.confidence),
        );
    }
    let p = dir.join("observations.csv");
    std::fs::write(&p, csv).map_err(io(&p))?;

    let mut csv = String::from("t_s,y_m,z_m,vy_m_s,vz_m_s,ay_m_s2,az_m_s2\n");
    for r in &outcome.gantry {
        let s = &r.state;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            r.t_s, s.y_m, s.z_m, s.vy_m_s, s.vz_m_s, s.ay_m_s2, s.az_m_s2
        );
    }
    let p = dir.join("gantry.csv");
    std::fs::write(&p, csv).map_err(io(&p))?;

    if !outcome.frames.is_empty() {
        let fdir = dir.join("frames");
        std::fs::create_dir_all(&fdir).map_err(io(&fdir))?;
        if let Some(bg) = &outcome.background {
            let p = fdir.join(format!("{}_background.png", bg.camera));
            catchbench_render::write_png_grey(bg, &p)?;
        }
        for (i, f) in outcome.frames.iter().enumerate() {
            let p = fdir.join(format!("{}_{i:04}.png", f.camera));
            catchbench_render::write_png_grey(f, &p)?;
            // The same frame with the detection (green) and the truth (red) drawn.
            let obs = outcome.observations.get(i);
            let det = obs.and_then(|o| o.uv_px.zip(o.radius_px));
            let p = fdir.join(format!("{}_{i:04}-detection.png", f.camera));
            crate::annotate::write_annotated_png(f, det, obs.and_then(|o| o.uv_true_px), &p)?;
        }
    }
    Ok(())
}
