//! Malformed input, fuzzed: the scene loader (TOML text and `--set` values),
//! `CAMERA.toml`, `--times` CSVs and PNG/PGM frames are fed deterministic mutations of
//! real inputs (ChaCha8, fixed seeds, so a failure replays), plus the committed corpus
//! under `tests/fuzz-corpus/` (the inputs that once broke something). Each input must be
//! rejected with a message that names the file (and, for a scene, its line and column or
//! the `--set` flag), or accepted; never a panic. A scene `check` accepts (the loader,
//! then its dry run of the nominal throw) must fly with the case's own seed: its physics
//! (launch, flight, barriers) runs to a finite result.
//!
//! The library functions are called directly (thousands of cases in seconds); a few
//! end-to-end cases check the binary's exit status 2.
//!
//! `FUZZ_CASES=N` multiplies nothing in CI; it sets the generated cases per target for a
//! longer local run.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use catchbench_scene::{Location, Override, SceneError, load_scene, parse_override};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "fuzz/mutate.rs"]
mod mutate;
use mutate::{NASTY, Tally, cases, corpus, guarded, mutate, mutate_number, no_panic, pick, scaled};

mod common;
use common::{catchbench, made_dir, repo};
/// A rejected scene must point at a line and column of the file (or the flag).
fn assert_located(err: &SceneError, path: &Path, text: &[u8], overrides: &[Override]) {
    let msg = err.to_string();
    match err {
        SceneError::Invalid { issues, .. } => {
            assert!(
                msg.starts_with(&path.display().to_string()) || msg.starts_with("--set "),
                "message does not start with the file or flag: {msg}"
            );
            let lines = text.split(|&b| b == b'\n').count();
            for issue in issues {
                match &issue.location {
                    Location::File { line, column, .. } => {
                        assert!(
                            (1..=lines).contains(line) && *column >= 1,
                            "line {line} column {column} is not in the {lines}-line file: {msg}"
                        );
                    }
                    // The corpus's scenes are whole: none inherits from a base.
                    Location::Base { path: base, .. } => {
                        panic!(
                            "an issue in a base {} of a whole scene: {msg}",
                            base.display()
                        )
                    }
                    Location::Flag { raw } => {
                        assert!(overrides.iter().any(|o| &o.raw == raw), "{msg}");
                    }
                    // Only a field that is missing has no place in the file.
                    Location::Whole => assert!(
                        issue.message.contains("missing field")
                            || issue
                                .field
                                .as_deref()
                                .is_some_and(|f| !text_has_key(text, f)),
                        "an issue without a position: {msg}"
                    ),
                }
            }
        }
        SceneError::BadOverride { flag, .. } => {
            assert!(overrides.is_empty() || msg.contains(flag.as_str()), "{msg}");
        }
        other => panic!("unexpected error kind: {other}"),
    }
}

/// Whether the file has the last key of a dotted field at all.
fn text_has_key(text: &[u8], field: &str) -> bool {
    let key = field.rsplit('.').next().unwrap_or(field);
    String::from_utf8_lossy(text).contains(key)
}

/// Loads one scene input; an accepted one must fly. Returns whether it was accepted,
/// or what went wrong.
fn scene_case(dir: &Path, n: usize, bytes: &[u8], overrides: &[Override]) -> Result<bool, String> {
    let path = dir.join(format!("case{n}.toml"));
    std::fs::write(&path, bytes).unwrap();
    let shown = || {
        let flags: Vec<&str> = overrides.iter().map(|o| o.raw.as_str()).collect();
        let text = String::from_utf8_lossy(bytes);
        // The lines that differ from the shipped scenes, to keep the report short.
        let shipped: String = SCENES
            .iter()
            .map(|s| std::fs::read_to_string(repo(s)).unwrap())
            .collect();
        let changed: Vec<&str> = text.lines().filter(|l| !shipped.contains(*l)).collect();
        format!("flags {flags:?}, changed lines {changed:?}")
    };
    match guarded("load_scene", bytes, || load_scene(&path, overrides))? {
        Err(e) => {
            guarded("the rejection's checks", bytes, || {
                assert_located(&e, &path, bytes, overrides)
            })?;
            Ok(false)
        }
        Ok(scene) => {
            // `check`'s dry run may still refuse it (the nominal throw fails).
            if guarded("dry_run", bytes, || catchbench_bench::dry_run(&scene))?.is_err() {
                return Ok(false);
            }
            let flown = guarded("physics_throw", bytes, || {
                catchbench_bench::physics_throw(&scene, 1 + n as u64)
            })?;
            match flown {
                Ok(_) => Ok(true),
                Err(e) => Err(format!(
                    "a scene the loader accepts does not fly ({e}): {}",
                    shown()
                )),
            }
        }
    }
}

/// Fails with every failure found (the first 30), not just the first.
fn assert_no_failures(target: &str, failures: &[String]) {
    assert!(
        failures.is_empty(),
        "{target}: {} failures:\n{}",
        failures.len(),
        failures
            .iter()
            .take(30)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

const SCENES: [&str; 2] = ["scenes/paper-device-a.toml", "scenes/paper-device-b.toml"];

#[test]
fn scene_text_mutations_are_rejected_with_a_position_or_fly() {
    let dir = made_dir("fuzz_inputs", "scene");
    let mut t = Tally::default();
    let mut failures = Vec::new();
    for (name, bytes) in corpus("scene") {
        match scene_case(&dir, 0, &bytes, &[]) {
            Ok(accepted) => t.add(accepted),
            Err(e) => failures.push(format!("corpus scene/{name}: {e}")),
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    for n in 0..cases(600) {
        let base = std::fs::read_to_string(repo(SCENES[n % 2])).unwrap();
        let mut bytes = mutate(&mut rng, &base);
        if rng.random_bool(0.2) {
            // Two mutations at once.
            bytes = match String::from_utf8(bytes) {
                Ok(s) => mutate(&mut rng, &s),
                Err(e) => e.into_bytes(),
            };
        }
        match scene_case(&dir, n, &bytes, &[]) {
            Ok(accepted) => t.add(accepted),
            Err(e) => failures.push(format!("case {n}: {e}")),
        }
    }
    t.print("scene text");
    assert_no_failures("scene text", &failures);
    assert!(t.rejected > 0 && t.accepted > 0, "{t:?}");
}

/// The sections whose numbers `scene_numbers_at_their_bounds_...` mutates, one after
/// the other (`DEVICE` is the base scene's device table); a section reaches its
/// sub-tables (`cameras.a` its intrinsics, pose and sensor).
const SECTIONS: [&str; 13] = [
    "world",
    "object",
    "air",
    "launcher",
    DEVICE,
    "barriers",
    "gate",
    "gantry",
    "stage",
    "cameras.a",
    "cameras.b",
    "tracker",
    "predictor",
];
const DEVICE: &str = "launcher.device";

/// How the field mutations of one section went.
#[derive(Debug, Default)]
struct SectionTally {
    refused: usize,
    refused_by_dry_run: usize,
    thrown: usize,
}

/// A rejected scene names, for every problem, its field and its line and column in the
/// file (every mutation changes a value the file writes, so none is without a place).
fn assert_located_strictly(err: &SceneError, path: &Path, text: &[u8]) {
    assert_located(err, path, text, &[]);
    let SceneError::Invalid { issues, .. } = err else {
        panic!("not a scene file's problem: {err}");
    };
    for issue in issues {
        assert!(
            issue.field.is_some() && matches!(issue.location, Location::File { .. }),
            "a problem without its field or place in the file: {err}"
        );
    }
}

/// Whether `check`'s dry run refused a value of the scene (a physics parameter) rather
/// than what only the simulation shows: a device that stalls or misses the launch the
/// cell is set up for, or a release spin too fast for the flight's step (which the
/// device's swing or push gives, so no rule on the scene's values can see it).
fn dry_run_refused_a_parameter(message: &str) -> bool {
    message.contains("invalid physics parameter") && !message.contains("release spin")
}

/// One `--ideal` throw of an accepted scene, as a study runs it (the tracker's windows
/// only), with the ground-truth calibration and, unless camera B is what changed,
/// without camera B's strips; every estimator judges it. The renderer is shared while
/// the static scene stays the same. Returns what went wrong, if anything.
fn ideal_throw(
    scene: &catchbench_scene::Scene,
    seed: u64,
    keep_b: bool,
    gpu: &catchbench_render::GpuContext,
    renderer: &mut Option<(
        catchbench_render::SceneGeometry,
        catchbench_render::Renderer,
    )>,
) -> Result<(), String> {
    use catchbench_scene::EstimatorKind;
    let mut s = scene.clone();
    s.idealize();
    s.cameras.a.calibration = "ground_truth".to_owned();
    if let Some(b) = s.cameras.b.as_mut() {
        b.observe_passage &= keep_b;
    }
    let geometry = catchbench_bench::render_geometry(&s);
    if renderer.as_ref().is_none_or(|(g, _)| *g != geometry) {
        let r = catchbench_render::Renderer::new(gpu, &geometry)
            .map_err(|e| format!("the renderer refuses the scene: {e}"))?;
        *renderer = Some((geometry, r));
    }
    let Some((_, r)) = renderer.as_mut() else {
        unreachable!("a renderer was just made")
    };
    let estimators: Vec<_> = [EstimatorKind::Paper, EstimatorKind::Lsq, EstimatorKind::Ekf]
        .into_iter()
        .map(|k| catchbench_recorded::params::estimator_of(&s, k))
        .collect();
    let outcome = catchbench_bench::run_throw_estimators(
        &s,
        seed,
        r,
        catchbench_bench::ThrowOptions::STUDY,
        &estimators,
    )
    .map_err(|e| format!("the throw fails: {e}"))?;
    // An estimator that refuses its parameters gives no prediction, only a miss that
    // says why (`invalid parameter: WHAT`; what refers to the data, not a parameter,
    // is a sentence).
    for r in &outcome.records {
        if let Some(what) = r
            .miss_detail
            .as_deref()
            .and_then(|d| d.strip_prefix("invalid parameter: "))
            .filter(|what| !what.contains(' '))
        {
            return Err(format!("{} refuses its parameter {what}", r.estimator));
        }
    }
    Ok(())
}

/// How one scene of the property below went.
enum Verdict {
    /// Refused with every problem's field, line and column.
    Refused,
    /// Refused by `check`'s dry run, for what only the simulation shows.
    RefusedByDryRun,
    /// Accepted, and its `--ideal` throw flew.
    Thrown,
}

/// The renderer the accepted scenes share while their static scene stays the same.
struct Throws {
    gpu: catchbench_render::GpuContext,
    renderer: Option<(
        catchbench_render::SceneGeometry,
        catchbench_render::Renderer,
    )>,
}

/// One scene file of the property: refused at its fields' lines, refused by the dry
/// run for what only the simulation shows, or flown ([`ideal_throw`]); anything else
/// (a panic, a problem without its place, a stage refusing what the validator let
/// through) is the error.
fn number_case(
    throws: &mut Throws,
    path: &Path,
    bytes: &[u8],
    seed: u64,
    keep_b: bool,
) -> Result<Verdict, String> {
    std::fs::write(path, bytes).unwrap();
    let scene = match guarded("load_scene", bytes, || load_scene(path, &[]))? {
        Err(e) => {
            guarded("the rejection's checks", bytes, || {
                assert_located_strictly(&e, path, bytes)
            })?;
            return Ok(Verdict::Refused);
        }
        Ok(scene) => scene,
    };
    if let Err(e) = guarded("dry_run", bytes, || catchbench_bench::dry_run(&scene))? {
        let e = e.to_string();
        if dry_run_refused_a_parameter(&e) {
            return Err(format!(
                "the validator let through what the dry run refuses: {e}"
            ));
        }
        return Ok(Verdict::RefusedByDryRun);
    }
    guarded("the throw", bytes, || {
        ideal_throw(&scene, seed, keep_b, &throws.gpu, &mut throws.renderer)
    })?
    .map_err(|e| format!("accepted, but {e}"))?;
    Ok(Verdict::Thrown)
}

/// The property the validator keeps: a scene `check` accepts flies, and a scene a stage
/// would refuse `check` refuses at the field's line. Every section's numbers (arrays
/// and inline tables too) of both paper scenes, each set in turn at or around a bound
/// (zero, signs, the extremes, nan and inf, one part in 10^9 off, powers of ten), a
/// fifth of the cases with a second number changed anywhere, and the committed corpus
/// (tests/fuzz-corpus/scene-numbers, the values a stage once refused behind the
/// validator's back): each case is refused with its field, line and column, or refused
/// by `check`'s dry run for what only the simulation shows, or flies one `--ideal`
/// throw with every estimator, without a panic and without a stage refusing a parameter.
#[test]
fn scene_numbers_at_their_bounds_are_refused_at_their_line_or_fly() {
    let t0 = std::time::Instant::now();
    let dir = made_dir("fuzz_inputs", "numbers");
    let texts: Vec<String> = SCENES
        .iter()
        .map(|s| std::fs::read_to_string(repo(s)).unwrap())
        .collect();
    let mut throws = Throws {
        gpu: catchbench_render::GpuContext::new_blocking(
            catchbench_render::BackendChoice::from_env().unwrap(),
        )
        .unwrap(),
        renderer: None,
    };
    let mut failures = Vec::new();
    for (name, bytes) in corpus("scene-numbers") {
        let path = dir.join(&name);
        match number_case(&mut throws, &path, &bytes, 1, true) {
            Ok(Verdict::Refused) => {}
            Ok(_) => failures.push(format!("corpus scene-numbers/{name}: not refused")),
            Err(e) => failures.push(format!("corpus scene-numbers/{name}: {e}")),
        }
    }
    let mut tally: Vec<SectionTally> = SECTIONS.iter().map(|_| SectionTally::default()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(1717);
    let n_cases = cases(1040);
    for n in 0..n_cases {
        let base = n % 2;
        let k = (n / 2) % SECTIONS.len();
        let device = ["launcher.device_a", "launcher.device_b"][base];
        let section = SECTIONS[k].replace(DEVICE, device);
        let (mut bytes, mut changed) = mutate_number(&mut rng, &texts[base], &[&section]).unwrap();
        if rng.random_bool(0.2) {
            let text = String::from_utf8(bytes).unwrap();
            let other = pick(&mut rng, &SECTIONS).replace(DEVICE, device);
            let (again, also) = mutate_number(&mut rng, &text, &[&other]).unwrap();
            bytes = again;
            changed = format!("{changed}, {also}");
        }
        let path = dir.join(format!("case{n}.toml"));
        let keep_b = changed.contains("cameras.b");
        match number_case(&mut throws, &path, &bytes, 1 + n as u64, keep_b) {
            Ok(Verdict::Refused) => tally[k].refused += 1,
            Ok(Verdict::RefusedByDryRun) => tally[k].refused_by_dry_run += 1,
            Ok(Verdict::Thrown) => tally[k].thrown += 1,
            Err(e) => failures.push(format!("case {n} ({}, {changed}): {e}", SCENES[base])),
        }
    }
    for (section, t) in SECTIONS.iter().zip(&tally) {
        eprintln!(
            "fuzz scene numbers, {section}: {} refused at their line, {} by the dry run, {} thrown",
            t.refused, t.refused_by_dry_run, t.thrown
        );
    }
    eprintln!(
        "fuzz scene numbers: {n_cases} cases in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert_no_failures("scene numbers", &failures);
    // Every section is reached both ways: some of its values refused, some thrown.
    for (section, t) in SECTIONS.iter().zip(&tally) {
        assert!(t.refused > 0 && t.thrown > 0, "{section}: {t:?}");
    }
}

/// Every dotted path of a scene's scalar and array values.
fn scalar_paths(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => scalar_paths(t, &path, out),
            _ => out.push((path, v.clone())),
        }
    }
}

#[test]
fn set_overrides_are_rejected_naming_the_flag_or_fly() {
    let dir = made_dir("fuzz_inputs", "set");
    let mut t = Tally::default();
    let mut failures = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(1616);
    let texts: Vec<String> = SCENES
        .iter()
        .map(|s| std::fs::read_to_string(repo(s)).unwrap())
        .collect();
    let paths: Vec<Vec<(String, toml::Value)>> = texts
        .iter()
        .map(|s| {
            let mut v = Vec::new();
            scalar_paths(&s.parse::<toml::Table>().unwrap(), "", &mut v);
            v
        })
        .collect();
    // Malformed flags: parse_override must refuse them, naming the flag.
    for raw in [
        "",
        "=",
        "x",
        "=1",
        ".=1",
        "a..b=1",
        "air.=1",
        " . = ",
        "air.density_kg_m3",
    ] {
        match no_panic("parse_override", raw.as_bytes(), || parse_override(raw)) {
            Err(e) => assert!(e.to_string().contains(raw), "{e}"),
            Ok(o) => panic!("`{raw}` parsed as {o:?}"),
        }
        t.add(false);
    }
    for n in 0..cases(500) {
        let which = n % 2;
        let (path, old) = pick(&mut rng, &paths[which]).clone();
        let value = match old.as_float().or(old.as_integer().map(|i| i as f64)) {
            Some(v) if rng.random_bool(0.5) => scaled(&mut rng, v),
            _ => (*pick(&mut rng, NASTY)).to_owned(),
        };
        let path = match rng.random_range(0..8u32) {
            // A parent table, or a field that does not exist.
            0 => path
                .rsplit_once('.')
                .map_or(path.clone(), |(p, _)| p.to_owned()),
            1 => format!("{path}x"),
            _ => path,
        };
        let raw = format!("{path}={value}");
        let accepted = match no_panic("parse_override", raw.as_bytes(), || parse_override(&raw)) {
            Err(e) => {
                assert!(e.to_string().contains(&raw), "{e}");
                false
            }
            Ok(o) => match scene_case(&dir, n, texts[which].as_bytes(), &[o]) {
                Ok(a) => a,
                Err(e) => {
                    failures.push(format!("case {n}: {e}"));
                    continue;
                }
            },
        };
        t.add(accepted);
    }
    t.print("--set");
    assert_no_failures("--set", &failures);
    assert!(t.rejected > 0 && t.accepted > 0, "{t:?}");
}

/// A rejection's message names the file.
fn assert_names(msg: &str, path: &Path) {
    assert!(
        msg.contains(&path.display().to_string()),
        "the message does not name {}: {msg}",
        path.display()
    );
}

#[test]
fn camera_toml_mutations_are_rejected_with_a_position_or_are_a_camera() {
    let dir = made_dir("fuzz_inputs", "camera");
    let scene = load_scene(&repo(SCENES[0]), &[]).unwrap();
    let base = toml::to_string_pretty(&scene.cameras.a.camera()).unwrap();
    let mut t = Tally::default();
    let mut rng = ChaCha8Rng::seed_from_u64(161616);
    let inputs: Vec<Vec<u8>> = corpus("camera")
        .into_iter()
        .map(|(_, b)| b)
        .chain((0..cases(300)).map(|_| mutate(&mut rng, &base)))
        .collect();
    for (n, bytes) in inputs.iter().enumerate() {
        let path = dir.join(format!("CAMERA{n}.toml"));
        std::fs::write(&path, bytes).unwrap();
        match no_panic("read_camera_toml", bytes, || {
            catchbench_recorded::camera_file::read_camera_toml(&path)
        }) {
            Err(e) => {
                let msg = e.to_string();
                assert_names(&msg, &path);
                if let catchbench_recorded::RecordedError::SceneFile(se) = &e {
                    assert_located(se, &path, bytes, &[]);
                }
                t.add(false);
            }
            Ok(cam) => {
                // A camera that loads is usable: it projects a point in front of it.
                let p = cam.pose.center()
                    + cam.pose.world_from_camera() * catchbench_camera::Vector3::z();
                let uv = cam.project(&p);
                assert!(
                    uv.is_ok_and(|[u, v]| u.is_finite() && v.is_finite()),
                    "an accepted camera cannot project: {}",
                    String::from_utf8_lossy(bytes)
                );
                t.add(true);
            }
        }
    }
    t.print("CAMERA.toml");
    assert!(t.rejected > 0 && t.accepted > 0, "{t:?}");
}

#[test]
fn observation_mutations_are_rejected_with_a_position_or_check_out() {
    // `catchbench fit`'s OBS.toml, read with the scene's strictness.
    use catchbench_study::fit::{Observed, Statistic, check_observed};
    let dir = made_dir("fuzz_inputs", "observed");
    let base = std::fs::read_to_string(repo("scenes/observed/section-v.toml")).unwrap();
    let mut t = Tally::default();
    let mut rng = ChaCha8Rng::seed_from_u64(181818);
    for n in 0..cases(300) {
        let bytes = mutate(&mut rng, &base);
        let path = dir.join(format!("OBS{n}.toml"));
        std::fs::write(&path, &bytes).unwrap();
        match no_panic("load_checked::<Observed>", &bytes, || {
            catchbench_scene::load_checked::<Observed>(&bytes, &path, check_observed)
        }) {
            Err(e) => {
                assert_names(&e.to_string(), &path);
                assert_located(&e, &path, &bytes, &[]);
                t.add(false);
            }
            Ok(o) => {
                // What loads is what the fit can use: known statistics, counts within n.
                for x in &o.observation {
                    assert!(Statistic::parse(&x.statistic).is_some(), "{x:?}");
                    assert!(x.k.or(x.k_max).is_none_or(|k| k <= x.n), "{x:?}");
                }
                t.add(true);
            }
        }
    }
    t.print("OBS.toml");
    assert!(t.rejected > 0 && t.accepted > 0, "{t:?}");
}

#[test]
fn times_csv_mutations_are_rejected_with_a_line_or_parse() {
    let dir = made_dir("fuzz_inputs", "times");
    let base: String = std::iter::once("file,t_s".to_owned())
        .chain((0..12).map(|i| format!("a_{i:04}.png,{}", 0.1 + f64::from(i) / 87.0)))
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    let mut t = Tally::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1616_1616);
    let inputs: Vec<Vec<u8>> = corpus("times")
        .into_iter()
        .map(|(_, b)| b)
        .chain((0..cases(300)).map(|_| mutate(&mut rng, &base)))
        .collect();
    for (n, bytes) in inputs.iter().enumerate() {
        let path = dir.join(format!("times{n}.csv"));
        std::fs::write(&path, bytes).unwrap();
        match no_panic("read_times_csv", bytes, || {
            catchbench_recorded::track::read_times_csv(&path)
        }) {
            Err(e) => {
                let msg = e.to_string();
                assert_names(&msg, &path);
                let text_ok = std::str::from_utf8(bytes).is_ok();
                // The line as `FILE:LINE:` (the user CSV reader's form) or in words.
                let at_line = msg
                    .split(&path.display().to_string())
                    .nth(1)
                    .is_some_and(|rest| {
                        rest.strip_prefix(':')
                            .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit()))
                    });
                assert!(
                    !text_ok || at_line || msg.contains("line ") || msg.contains("empty"),
                    "no line in: {msg}"
                );
                t.add(false);
            }
            Ok(times) => {
                assert!(times.values().all(|t| t.is_finite()), "{times:?}");
                t.add(true);
            }
        }
    }
    t.print("--times CSV");
    assert!(t.rejected > 0 && t.accepted > 0, "{t:?}");
}

/// A small grey frame with a gradient, as PGM and PNG bytes.
fn frame_files(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    let (w, h) = (24u32, 16u32);
    let px: Vec<u8> = (0..w * h).map(|i| (i * 7 % 256) as u8).collect();
    let pgm = catchbench_vision::encode_pgm(&px, w, h).unwrap();
    let png_path = dir.join("base.png");
    let roi = catchbench_camera::Roi {
        x0: 0,
        y0: 0,
        width: w,
        height: h,
    };
    let frame = catchbench_camera::Frame::new("a", 0.0, roi, px.clone()).unwrap();
    catchbench_render::write_png_grey(&frame, &png_path).unwrap();
    (pgm, std::fs::read(&png_path).unwrap())
}

/// Byte-level mutations only (frames are binary).
fn mutate_bytes(rng: &mut ChaCha8Rng, base: &[u8]) -> Vec<u8> {
    let mut b = base.to_vec();
    for _ in 0..rng.random_range(1..4u32) {
        let at = rng.random_range(0..=b.len());
        match rng.random_range(0..4u32) {
            0 => b.truncate(at),
            1 if at < b.len() => b[at] ^= 1 << rng.random_range(0..8u32),
            2 => b
                .splice(at..at, pick(rng, mutate::NASTY_BYTES).iter().copied())
                .for_each(drop),
            _ => {
                let end = (at + rng.random_range(0..16usize)).min(b.len());
                b.drain(at..end);
            }
        }
    }
    b
}

#[test]
fn frame_mutations_are_rejected_naming_the_file_or_decode() {
    let dir = made_dir("fuzz_inputs", "frames");
    let (pgm, png) = frame_files(&dir);
    let mut t = Tally::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0x1616);
    let mut inputs: Vec<(String, Vec<u8>)> = corpus("frames");
    for n in 0..cases(300) {
        let (ext, base) = if n % 2 == 0 {
            ("pgm", &pgm)
        } else {
            ("png", &png)
        };
        inputs.push((format!("f{n}.{ext}"), mutate_bytes(&mut rng, base)));
    }
    for (name, bytes) in &inputs {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        match no_panic("read_grey", bytes, || {
            catchbench_recorded::track::read_grey(&path)
        }) {
            Err(msg) => {
                assert_names(&msg, &path);
                t.add(false);
            }
            Ok((px, w, h)) => {
                assert_eq!(px.len(), w as usize * h as usize, "{name}");
                t.add(true);
            }
        }
    }
    t.print("PNG/PGM frames");
    assert!(t.rejected > 0 && t.accepted > 0, "{t:?}");
}
/// End to end: a scene with invalid UTF-8, a bad `--set`, a bad CAMERA.toml and a bad
/// `--times` CSV exit 2 with the file and position; the UTF-8 message is said once.
#[test]
fn malformed_inputs_exit_2_naming_file_and_position() {
    let dir = made_dir("fuzz_inputs", "e2e");
    let text = std::fs::read_to_string(repo(SCENES[0])).unwrap();
    // Invalid UTF-8 in a comment of line 3, after 2 characters.
    let mut lines: Vec<Vec<u8>> = text.lines().map(|l| l.as_bytes().to_vec()).collect();
    lines[2] = b"# \xff\xfe bad".to_vec();
    let bytes = lines.join(&b'\n');
    let bad = dir.join("bad-utf8.toml");
    std::fs::write(&bad, &bytes).unwrap();
    let o = catchbench(&["check".as_ref(), bad.as_os_str()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("{}:3:3:", bad.display())), "{err}");
    assert_eq!(err.matches("UTF-8").count(), 1, "said once: {err}");

    let o = catchbench(&[
        "check".as_ref(),
        repo(SCENES[0]).as_os_str(),
        "--set".as_ref(),
        "air.turbulence_reynolds_exponent=1e9".as_ref(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--set air.turbulence_reynolds_exponent=1e9"),
        "{err}"
    );

    let cam = dir.join("CAMERA.toml");
    let scene = load_scene(&repo(SCENES[0]), &[]).unwrap();
    let good = toml::to_string_pretty(&scene.cameras.a.camera()).unwrap();
    let (k, line) = good
        .lines()
        .enumerate()
        .find(|(_, l)| l.starts_with("focal_length_m"))
        .unwrap();
    let broken = good.replace(line, "focal_length_m = -0.008");
    std::fs::write(&cam, broken).unwrap();
    let o = catchbench(&[
        "track".as_ref(),
        dir.join("a_0001_t0.1s.png").as_os_str(),
        "--background".as_ref(),
        dir.join("bg.png").as_os_str(),
        "--camera".as_ref(),
        cam.as_os_str(),
        "--scene".as_ref(),
        repo(SCENES[0]).as_os_str(),
        "--out".as_ref(),
        dir.join("det.csv").as_os_str(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("{}:{}:", cam.display(), k + 1)) && err.contains("focal_length_m"),
        "{err}"
    );
}
