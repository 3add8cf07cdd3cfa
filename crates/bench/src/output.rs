//! Writing one throw's files: throw.json, trajectory.csv, observations.csv, gantry.csv
//! and, with `--frames`, frames/a_0000.png..., the background frames/a_background.png,
//! the frames' exposure mid-times frames/times.csv (what `catchbench track --times`
//! reads) and the frames with the detection drawn, frames/annotated/a_0000.png....

use std::fmt::Write as _;
use std::path::Path;

use crate::BenchError;
use crate::throw::ThrowOutcome;
use crate::track::TIMES_COLUMNS;

/// The frames' exposure mid-times, written beside them with `--frames`.
const FRAME_TIMES_FILE: &str = "times.csv";
/// Its columns: those `track --times` reads, and the camera.
const FRAME_TIMES_COLUMNS: [&str; 3] = [TIMES_COLUMNS[0], "camera", TIMES_COLUMNS[1]];

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| BenchError::Io {
        path: path.to_owned(),
        source,
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x}"))
}

/// Writes every output file of a throw into `dir` (created if needed).
pub fn write_outputs(outcome: &ThrowOutcome, dir: &Path) -> Result<(), BenchError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let json = serde_json::to_string_pretty(&outcome.records.first()).map_err(|source| {
        BenchError::Json {
            what: "throw.json",
            source,
        }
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
        // The annotated frames in their own folder, so that `frames/a_*.png` is camera
        // A's recording alone (with its background, which `track` leaves out); camera
        // A's triggered shot is `a-shot_NNNN.png`, out of that glob, since it is compared
        // with a background without the gripper.
        let adir = fdir.join("annotated");
        std::fs::create_dir_all(&adir).map_err(io(&adir))?;
        let mut times = format!("{}\n", FRAME_TIMES_COLUMNS.join(","));
        for (i, f) in outcome.frames.iter().enumerate() {
            let name = format!("{}_{i:04}.png", f.camera.replace('_', "-"));
            catchbench_render::write_png_grey(f, fdir.join(&name))?;
            let _ = writeln!(times, "{name},{},{}", f.camera, f.t_mid_s);
            // The same frame with the detection (green) and the truth (red) drawn.
            let obs = outcome.observations.get(i);
            let det = obs.and_then(|o| o.uv_px.zip(o.radius_px));
            let p = adir.join(&name);
            crate::annotate::write_annotated_png(f, det, obs.and_then(|o| o.uv_true_px), &p)?;
        }
        let p = fdir.join(FRAME_TIMES_FILE);
        std::fs::write(&p, times).map_err(io(&p))?;
    }
    Ok(())
}
