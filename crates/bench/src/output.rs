//! Writing one throw's files: throw.json, trajectory.csv, observations.csv, gantry.csv
//! and, with `--frames`, frames/a_0000.png..., the background frames/a_background.png,
//! the frames' exposure mid-times frames/times.csv (what `catchbench track --times`
//! reads) and the frames with the detection drawn, frames/annotated/a_0000.png....

use std::fmt::Write as _;
use std::path::Path;

use catchbench_study::Provenance;

use crate::BenchError;
use crate::throw::ThrowOutcome;
use catchbench_recorded::RecordedError;
use catchbench_recorded::track::TIMES_COLUMNS;

/// The frames' exposure mid-times, written beside them with `--frames`.
const FRAME_TIMES_FILE: &str = "times.csv";
/// Its columns: those `track --times` reads, and the camera.
const FRAME_TIMES_COLUMNS: [&str; 3] = [TIMES_COLUMNS[0], "camera", TIMES_COLUMNS[1]];

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| {
        BenchError::from(RecordedError::Io {
            path: path.to_owned(),
            source,
        })
    }
}

/// The header of `trajectory.csv` (docs/formats.md).
pub const TRAJECTORY_HEADER: &str = "t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s";
/// The header of `observations.csv` (docs/formats.md).
pub const OBSERVATIONS_HEADER: &str = "t_s,camera,detected,u_px,v_px,u_true_px,v_true_px,x_est_m,y_est_m,z_est_m,x_true_m,y_true_m,z_true_m,confidence";
/// The header of `gantry.csv` (docs/formats.md).
pub const GANTRY_HEADER: &str = "t_s,y_m,z_m,vy_m_s,vz_m_s,ay_m_s2,az_m_s2";

/// The column of [`OBSERVATIONS_HEADER`] that is text (the camera's name); the others are
/// numbers ([`observation_cells`]).
pub const OBSERVATION_CAMERA: usize = 1;

/// An observations.csv row's cells in [`OBSERVATIONS_HEADER`]'s order, as numbers
/// (`detected` 1 or 0; `None` an empty cell, and the camera's name, column
/// [`OBSERVATION_CAMERA`], which is text).
pub fn observation_cells(o: &crate::ObservationRow) -> [Option<f64>; 14] {
    let uv = |p: Option<[f64; 2]>, i: usize| p.map(|a| a[i]);
    let est = |i: usize| o.est_m.map(|a| a[i]);
    [
        Some(o.t_s),
        None,
        Some(f64::from(u8::from(o.detected))),
        uv(o.uv_px, 0),
        uv(o.uv_px, 1),
        uv(o.uv_true_px, 0),
        uv(o.uv_true_px, 1),
        est(0),
        est(1),
        est(2),
        Some(o.true_m[0]),
        Some(o.true_m[1]),
        Some(o.true_m[2]),
        o.confidence,
    ]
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

    let mut csv = format!("{TRAJECTORY_HEADER}\n");
    for s in &outcome.trajectory {
        let [x, y, z] = s.position_m;
        let [vx, vy, vz] = s.velocity_m_s;
        let _ = writeln!(csv, "{},{x},{y},{z},{vx},{vy},{vz}", s.t_s);
    }
    let p = dir.join("trajectory.csv");
    std::fs::write(&p, csv).map_err(io(&p))?;

    let mut csv = format!("{OBSERVATIONS_HEADER}\n");
    for o in &outcome.observations {
        let cells: Vec<String> = observation_cells(o)
            .iter()
            .enumerate()
            .map(|(i, &c)| match i {
                OBSERVATION_CAMERA => o.camera.to_owned(),
                _ => opt(c),
            })
            .collect();
        let _ = writeln!(csv, "{}", cells.join(","));
    }
    let p = dir.join("observations.csv");
    std::fs::write(&p, csv).map_err(io(&p))?;

    let mut csv = format!("{GANTRY_HEADER}\n");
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

/// How much slower than real time `throw.gif` plays (camera A's 87 fps would flash by
/// in half a second).
pub const GIF_SLOW_MOTION: f64 = 10.0;
/// `throw.gif`'s frames are camera A's, halved in each direction (a 2 × 2 mean): a
/// throw's 40-odd full frames stay a few MB.
const GIF_DOWNSCALE: u32 = 2;

/// Writes the views of a throw into `dir`: `throw.png` and `throw.svg` (the flight from
/// above and from the side, the gate, the gantry's path, the true and predicted passage
/// and the gate plane) and, when the outcome kept its frames, `throw.gif` (camera A's
/// frames annotated as in `frames/annotated/`, in time order, played
/// [`GIF_SLOW_MOTION`] times slower than real time).
pub fn write_throw_views(
    outcome: &ThrowOutcome,
    scene: &catchbench_scene::Scene,
    dir: &Path,
) -> Result<(), BenchError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    catchbench_study::write_throw_figure(dir, "throw", &throw_figure(outcome, scene))?;
    if outcome.frames.iter().any(|f| f.camera == "a") {
        write_gif(outcome, 1.0 / scene.cameras.a.fps, &dir.join("throw.gif"))?;
    }
    Ok(())
}

/// The figure's data from a throw's outcome (its first record) and its scene.
fn throw_figure(
    outcome: &ThrowOutcome,
    scene: &catchbench_scene::Scene,
) -> catchbench_study::ThrowFigure {
    let g = &scene.gantry;
    let half = |i: usize| {
        [
            g.center_m[i] - 0.5 * g.workspace_m[i],
            g.center_m[i] + 0.5 * g.workspace_m[i],
        ]
    };
    let r = outcome.record();
    let yz = |p: [f64; 3]| [p[1], p[2]];
    let verdict = r.map_or_else(String::new, |r| {
        if r.caught {
            format!("{}: caught", r.estimator)
        } else {
            format!(
                "{}: missed ({})",
                r.estimator,
                r.miss_reason.map_or("unknown", |m| m.as_str())
            )
        }
    });
    catchbench_study::ThrowFigure {
        title: format!(
            "{}, seed {}: {verdict}",
            scene.name,
            r.map_or(0, |r| r.seed)
        ),
        trajectory_m: outcome.trajectory.iter().map(|s| s.position_m).collect(),
        estimated_m: outcome
            .observations
            .iter()
            .filter(|o| o.camera == "a")
            .filter_map(|o| o.est_m)
            .collect(),
        gate_x_m: scene.gate.x_m,
        workspace_m: (half(0), half(1)),
        gantry_m: outcome
            .gantry
            .iter()
            .map(|r| [r.state.y_m, r.state.z_m])
            .collect(),
        pass_true_m: r.and_then(|r| r.pass_true_m).map(yz),
        pass_pred_m: r.and_then(|r| r.pass_pred_m).map(yz),
        gripper_at_pass_m: r.and_then(|r| r.gripper_at_pass_m),
        tolerance_m: g.gripper_tolerance_m,
    }
}

/// A 2 × 2 mean of an RGB8 image (odd last rows and columns dropped), as RGBA8.
fn downscale_rgba(w: u32, h: u32, rgb: &[u8]) -> image::RgbaImage {
    let k = GIF_DOWNSCALE;
    let (ow, oh) = ((w / k).max(1), (h / k).max(1));
    let mut out = image::RgbaImage::new(ow, oh);
    for (x, y, px) in out.enumerate_pixels_mut() {
        let mut sum = [0u32; 3];
        for dy in 0..k {
            for dx in 0..k {
                let (sx, sy) = ((x * k + dx).min(w - 1), (y * k + dy).min(h - 1));
                let i = (sy as usize * w as usize + sx as usize) * 3;
                for (s, v) in sum.iter_mut().zip(rgb.get(i..i + 3).unwrap_or(&[0, 0, 0])) {
                    *s += u32::from(*v);
                }
            }
        }
        let n = k * k;
        let c = |v: u32| u8::try_from((v + n / 2) / n).unwrap_or(u8::MAX);
        *px = image::Rgba([c(sum[0]), c(sum[1]), c(sum[2]), 255]);
    }
    out
}

/// Camera A's frames of `outcome`, annotated, one per `period_s` of sim time.
fn write_gif(outcome: &ThrowOutcome, period_s: f64, path: &Path) -> Result<(), BenchError> {
    use image::codecs::gif::{GifEncoder, Repeat};
    let gif_err = |e: image::ImageError| {
        BenchError::from(RecordedError::Io {
            path: path.to_owned(),
            source: std::io::Error::other(e.to_string()),
        })
    };
    let file = std::fs::File::create(path).map_err(io(path))?;
    let mut enc = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
    enc.set_repeat(Repeat::Infinite).map_err(gif_err)?;
    // Frames and observations are in the same order (camera A's first).
    let frames = outcome
        .frames
        .iter()
        .enumerate()
        .filter(|(_, f)| f.camera == "a")
        .map(|(i, f)| (f, outcome.observations.get(i)));
    // GIF delays are whole hundredths of a second; 20 ms is the shortest browsers honour.
    let delay_ms = (period_s * GIF_SLOW_MOTION * 1e3).round().max(20.0) as u32;
    let delay = image::Delay::from_numer_denom_ms(delay_ms, 1);
    for (f, obs) in frames {
        let det = obs.and_then(|o| o.uv_px.zip(o.radius_px));
        let (w, h, rgb) = crate::annotate::annotated_rgb(f, det, obs.and_then(|o| o.uv_true_px));
        enc.encode_frame(image::Frame::from_parts(
            downscale_rgba(w, h, &rgb),
            0,
            0,
            delay,
        ))
        .map_err(gif_err)?;
    }
    Ok(())
}
