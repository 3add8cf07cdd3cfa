//! `catchbench track` on recorded frames: a sequence of synthetic 8-bit grey frames with
//! a known truth (an anti-aliased disc over a textured background with σ = 2 DN sensor
//! noise, `vision::synthetic`), written as PNG and PGM with the timestamps in their file
//! names, plus a truncated PNG and a PGM of the wrong size.
//!
//! What must hold:
//! - the bad frames are named on stderr and left out of `detections.csv`, the rest of
//!   the sequence runs and the exit status is 0;
//! - each ball frame is detected within 0.5 px of the true centre, and the RMS over the
//!   sequence is within the tracker's 0.3 px target (the tracker's own tests give ≤ 0.3 px RMS at
//!   σ = 2.5–3 DN on 128 px frames; 0.5 px per frame leaves room for a single frame's
//!   noise);
//! - the frame without the ball is answered "no ball";
//! - `t_s` is the time in the file name, or the one in `--times`;
//! - the same seed gives the same bytes, with and without the search window;
//! - the same frames at 16 bits (Mono12 PGM, 16-bit PNG) give the same bytes;
//! - with `--camera CAMERA.toml --scene SCENE` the radius hint comes from the scene's
//!   nominal flight: frames of the paper scene's camera A with the ball where throw 1's
//!   physics puts it (projected through the true camera, written as CAMERA.toml) are
//!   tracked to the same tolerance.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};

use catchbench_camera::{Frame, Roi};
use catchbench_vision::synthetic::{self, Disc, Texture};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

mod common;
use common::{catchbench, made_dir};

/// Sensor noise of frames and background, DN.
const NOISE_DN: f64 = 2.0;
/// Per-frame centre tolerance, px (see the module docs).
const TOL_PX: f64 = 0.5;
/// The tracker's RMS target, px.
const RMS_TOL_PX: f64 = 0.3;
/// Arguments as owned strings.
fn args<S: AsRef<OsStr>>(items: impl IntoIterator<Item = S>) -> Vec<OsString> {
    items.into_iter().map(|s| s.as_ref().to_owned()).collect()
}

/// `track FRAMES... --background BG --radius-px 9 --out OUT`.
fn track_args(frames: &[PathBuf], bg: &Path, out: &Path) -> Vec<OsString> {
    let mut a = args(["track"]);
    a.extend(args(frames));
    a.extend(args([
        "--background".as_ref(),
        bg.as_os_str(),
        "--radius-px".as_ref(),
        "9".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]));
    a
}

fn save(path: &Path, pixels: Vec<u8>, w: u32, h: u32) {
    if path.extension().unwrap() == "pgm" {
        catchbench_vision::save_grey(path, &pixels, w, h).unwrap();
    } else {
        let f = Frame {
            camera: "test".to_owned(),
            t_mid_s: 0.0,
            roi: Roi::full(w, h),
            pixels,
        };
        catchbench_render::write_png_grey(&f, path).unwrap();
    }
}

/// `detections.csv` as (frame, t_s, detected, u, v).
fn read_csv(path: &Path) -> Vec<(String, f64, bool, Option<[f64; 2]>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("frame,t_s,detected,u_px,v_px,confidence")
    );
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), 6, "{l}");
            let det = c[2] == "1";
            let uv = det.then(|| [c[3].parse().unwrap(), c[4].parse().unwrap()]);
            if !det {
                assert_eq!(&c[3..], ["", "", ""], "{l}");
            }
            (c[0].to_owned(), c[1].parse().unwrap(), det, uv)
        })
        .collect()
}

struct Truth {
    name: String,
    t_s: f64,
    center: Option<[f64; 2]>,
}

/// Writes the background `bg.pgm`, ball frames alternately as PNG (time in s) and PGM
/// (time in ms), one frame without the ball, a truncated PNG and a PGM of another size.
fn write_sequence(d: &Path) -> (Vec<PathBuf>, Vec<Truth>) {
    let (w, h) = (320, 240);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let texture = Texture::new(w, h, 90.0, 25.0, &mut rng);
    let still = synthetic::Scene {
        noise_sigma_dn: NOISE_DN,
        ..synthetic::Scene::default()
    };
    save(
        &d.join("bg.pgm"),
        synthetic::render(&texture, &still, &mut rng),
        w,
        h,
    );
    let mut files = Vec::new();
    let mut truth = Vec::new();
    for k in 0..10u32 {
        let kf = f64::from(k);
        let t = 0.1 + kf / 87.0;
        // The ball comes closer: it moves right and down and grows.
        let center = [40.3 + 24.17 * kf, 50.6 + 13.9 * kf];
        let radius = 8.0 + 0.3 * kf;
        let name = match k {
            4 => format!("frame_{k:04}_t{t:.6}s.png"), // no ball in this one
            _ if k % 2 == 0 => format!("frame_{k:04}_t{t:.6}s.png"),
            _ => format!("frame_{k:04}_{:.4}ms.pgm", 1e3 * t),
        };
        let scene = synthetic::Scene {
            disc: (k != 4).then_some(Disc {
                center_px: center,
                radius_px: radius,
                dn: 200.0,
                shading_dn: 10.0,
            }),
            noise_sigma_dn: NOISE_DN,
            ..synthetic::Scene::default()
        };
        let path = d.join(&name);
        save(&path, synthetic::render(&texture, &scene, &mut rng), w, h);
        let t_name: f64 = if name.ends_with("ms.pgm") {
            format!("{:.4}", 1e3 * t).parse::<f64>().unwrap() * 1e-3
        } else {
            format!("{t:.6}").parse().unwrap()
        };
        truth.push(Truth {
            name,
            t_s: t_name,
            center: (k != 4).then_some(center),
        });
        files.push(path);
    }
    // A truncated PNG (a valid one, cut in half) and a PGM of another size, in the middle.
    let bytes = std::fs::read(&files[2]).unwrap(); // a PNG (even k)
    let cut = d.join("frame_0099_t0.5s.png");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let small = d.join("frame_0098_t0.6s.pgm");
    catchbench_vision::save_grey(&small, &vec![90u8; 200 * 150], 200, 150).unwrap();
    files.insert(3, cut);
    files.insert(7, small);
    (files, truth)
}

fn check_detections(rows: &[(String, f64, bool, Option<[f64; 2]>)], truth: &[Truth]) {
    assert_eq!(rows.len(), truth.len(), "one row per good frame: {rows:?}");
    let mut se = 0.0;
    let mut n = 0;
    for (row, t) in rows.iter().zip(truth) {
        assert_eq!(row.0, t.name);
        assert!(
            (row.1 - t.t_s).abs() <= 1e-12,
            "{}: t {} vs {}",
            t.name,
            row.1,
            t.t_s
        );
        match (t.center, row.3) {
            (Some(c), Some(uv)) => {
                let e = (uv[0] - c[0]).hypot(uv[1] - c[1]);
                eprintln!("{}: error {e:.3} px", t.name);
                assert!(e <= TOL_PX, "{}: {uv:?} is {e} px from {c:?}", t.name);
                se += e * e;
                n += 1;
            }
            (None, None) => {}
            (c, uv) => panic!("{}: truth {c:?}, detection {uv:?}", t.name),
        }
    }
    let rms = (se / f64::from(n)).sqrt();
    eprintln!("centre error RMS {rms:.3} px over {n} frames");
    assert!(rms <= RMS_TOL_PX, "RMS {rms} px");
}

#[test]
fn tracks_a_recorded_sequence_and_skips_bad_frames() {
    let d = made_dir("track_e2e", "track_e2e");
    let (files, truth) = write_sequence(&d);
    let bg = d.join("bg.pgm");
    let mut runs = Vec::new();
    for (i, roi) in [None, Some("40")].into_iter().enumerate() {
        for rep in 0..2 {
            let out = d.join(format!("out_{i}_{rep}"));
            let mut a = track_args(&files, &bg, &out);
            if let Some(r) = roi {
                a.extend(args(["--roi-px", r]));
            }
            let o = catchbench(&a);
            let stderr = String::from_utf8_lossy(&o.stderr);
            eprintln!("{stderr}");
            assert!(o.status.success(), "exit {:?}: {stderr}", o.status);
            for bad in ["frame_0099_t0.5s.png", "frame_0098_t0.6s.pgm"] {
                assert!(
                    stderr
                        .lines()
                        .any(|l| l.contains("skipped") && l.contains(bad)),
                    "stderr must name {bad}: {stderr}"
                );
            }
            assert!(stderr.contains("2 skipped"), "{stderr}");
            let csv = out.join("detections.csv");
            check_detections(&read_csv(&csv), &truth);
            runs.push(std::fs::read(&csv).unwrap());
        }
    }
    assert_eq!(runs[0], runs[1], "same seed, same bytes (whole frame)");
    assert_eq!(runs[2], runs[3], "same seed, same bytes (search window)");
}

/// Writes an 8-bit grey image again at 16 bits: PGM as Mono12 (maxval 4095,
/// `round(v · 4095 / 255)`, big-endian) and PNG as 16-bit grey (`v · 257`). Scaled back
/// to 8 bits both give `v` exactly.
fn to_sixteen_bits(from: &Path, to: &Path) {
    let (px, w, h) = catchbench_recorded::track::read_grey(from).unwrap();
    if to.extension().unwrap() == "pgm" {
        let mut data = format!("P5\n{w} {h}\n4095\n").into_bytes();
        for v in px {
            let s = ((f64::from(v) * 4095.0 / 255.0).round()) as u16;
            data.extend_from_slice(&s.to_be_bytes());
        }
        std::fs::write(to, data).unwrap();
    } else {
        let raw: Vec<u16> = px.iter().map(|&v| u16::from(v) * 257).collect();
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(w, h, raw)
            .unwrap()
            .save(to)
            .unwrap();
    }
}

/// The same sequence at 16 bits (Mono12 PGM, 16-bit PNG, and a Mono12 background) gives
/// byte-identical detections, and stderr reports the bit depth read.
#[test]
fn sixteen_bit_frames_track_as_their_8_bit_originals() {
    let d = made_dir("track_e2e", "track_e2e_16bit");
    let (files, _) = write_sequence(&d);
    let good: Vec<PathBuf> = files
        .into_iter()
        .filter(|p| !p.to_string_lossy().contains("frame_009"))
        .collect();
    let deep = d.join("16");
    std::fs::create_dir_all(&deep).unwrap();
    let mut deep_files = Vec::new();
    for p in good.iter().chain([&d.join("bg.pgm")]) {
        let q = deep.join(p.file_name().unwrap());
        to_sixteen_bits(p, &q);
        deep_files.push(q);
    }
    let deep_bg = deep_files.pop().unwrap();
    let mut csvs = Vec::new();
    for (frames, bg, bits) in [
        (&good, d.join("bg.pgm"), "8-bit"),
        (&deep_files, deep_bg, "16-bit"),
    ] {
        let out = d.join(format!("out_{bits}"));
        let o = catchbench(&track_args(frames, &bg, &out));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        assert!(
            stderr.contains(&format!("frames read as {bits}")),
            "{stderr}"
        );
        csvs.push(std::fs::read(out.join("detections.csv")).unwrap());
    }
    assert_eq!(
        csvs[0], csvs[1],
        "16-bit frames must track as their 8-bit originals"
    );
}

#[test]
fn times_csv_and_bad_background_and_missing_times() {
    let d = made_dir("track_e2e", "track_e2e_times");
    let (files, truth) = write_sequence(&d);
    // Copies without times in their names, timed by a CSV instead.
    let mut csv = String::from("file,t_s\n");
    let mut renamed = Vec::new();
    let mut shifted = Vec::new();
    for (i, t) in truth.iter().enumerate() {
        let ext = Path::new(&t.name).extension().unwrap().to_str().unwrap();
        let name = format!("a_{i:04}.{ext}");
        std::fs::copy(d.join(&t.name), d.join(&name)).unwrap();
        csv += &format!("{name},{}\n", 1.0 + t.t_s);
        renamed.push(d.join(&name));
        shifted.push(Truth {
            name,
            t_s: 1.0 + t.t_s,
            center: t.center,
        });
    }
    let times = d.join("times.csv");
    std::fs::write(&times, &csv).unwrap();
    let bg = d.join("bg.pgm");
    let out = d.join("out");
    let a = track_args(&renamed, &bg, &out);
    let mut with_times = a.clone();
    with_times.extend(args(["--times".as_ref(), times.as_os_str()]));
    let o = catchbench(&with_times);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    check_detections(&read_csv(&out.join("detections.csv")), &shifted);

    // Without --times, a frame without a time in its name is an error naming it (exit 2).
    let o = catchbench(&a);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("a_0000.png"), "{stderr}");

    // A truncated background is a hard error naming it (exit 2).
    let bad_bg = d.join("bad_bg.pgm");
    let bytes = std::fs::read(&bg).unwrap();
    std::fs::write(&bad_bg, &bytes[..bytes.len() - 100]).unwrap();
    let o = catchbench(&track_args(&files[..1], &bad_bg, &out));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("bad_bg.pgm") && stderr.contains("truncated"),
        "{stderr}"
    );

    // Only bad frames: nothing tracked, exit 2.
    let o = catchbench(&track_args(&files[3..4], &bg, &out));
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn radius_hint_from_the_scenes_nominal_flight() {
    let d = made_dir("track_e2e", "track_e2e_nominal");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scene_path = root.join("scenes/paper-device-a.toml");
    let scene = catchbench_scene::load_scene(&scene_path, &[]).unwrap();
    let cam = scene.cameras.a.camera();
    let camera_toml = d.join("camera.toml");
    std::fs::write(&camera_toml, toml::to_string(&cam).unwrap()).unwrap();
    // Throw 1's true flight (with its launch scatter: the hint is the nominal flight's).
    let flight = catchbench_bench::physics_throw(&scene, 1).unwrap().flight;
    let (w, h) = (cam.intrinsics.width_px, cam.intrinsics.height_px);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let texture = Texture::new(w, h, 90.0, 25.0, &mut rng);
    let still = synthetic::Scene {
        noise_sigma_dn: NOISE_DN,
        ..synthetic::Scene::default()
    };
    let bg = d.join("bg.png");
    save(&bg, synthetic::render(&texture, &still, &mut rng), w, h);
    let a = &scene.cameras.a;
    let t0 = scene.launcher.release_time_s + a.first_frame_after_release_s;
    let mut files = Vec::new();
    let mut truth = Vec::new();
    for k in 0..40u32 {
        let t = t0 + f64::from(k) / a.fps;
        let p = flight.state_at(t).position_m;
        let c = catchbench_camera::Point3::new(p[0], p[1], p[2]);
        let (Ok(uv), Ok(r)) = (
            cam.project(&c),
            cam.apparent_radius_px(&c, scene.object.radius_m),
        ) else {
            continue;
        };
        if !cam.in_view(uv, r + 3.0) || truth.len() >= 6 {
            continue;
        }
        let scene = synthetic::Scene {
            disc: Some(Disc {
                center_px: uv,
                radius_px: r,
                dn: 200.0,
                shading_dn: 10.0,
            }),
            noise_sigma_dn: NOISE_DN,
            ..synthetic::Scene::default()
        };
        let name = format!("a_{k:04}_t{t}s.png");
        let path = d.join(&name);
        save(&path, synthetic::render(&texture, &scene, &mut rng), w, h);
        eprintln!("{name}: truth {uv:?}, r = {r:.2} px");
        files.push(path);
        truth.push(Truth {
            name,
            t_s: t,
            center: Some(uv),
        });
    }
    assert!(truth.len() >= 4, "the ball must be in view in some frames");
    let out = d.join("out");
    let mut cmd = args(["track"]);
    cmd.extend(args(&files));
    cmd.extend(args([
        "--background".as_ref(),
        bg.as_os_str(),
        "--camera".as_ref(),
        camera_toml.as_os_str(),
        "--scene".as_ref(),
        scene_path.as_os_str(),
        "--roi-px".as_ref(),
        "64".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]));
    let o = catchbench(&cmd);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    check_detections(&read_csv(&out.join("detections.csv")), &truth);

    // A CAMERA.toml without a world pose (calibrated from images without world views)
    // cannot give distances: refused, naming the file (exit 2).
    let intr = d.join("intrinsics-only.toml");
    let mut t = toml::Table::new();
    t.insert(
        "intrinsics".to_owned(),
        toml::Value::try_from(cam.intrinsics).unwrap(),
    );
    std::fs::write(&intr, toml::to_string(&t).unwrap()).unwrap();
    let cmd: Vec<OsString> = cmd
        .into_iter()
        .map(|a| {
            if a.as_os_str() == camera_toml.as_os_str() {
                intr.clone().into()
            } else {
                a
            }
        })
        .collect();
    let o = catchbench(&cmd);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("intrinsics-only.toml") && stderr.contains("world pose is unknown"),
        "{stderr}"
    );
}
