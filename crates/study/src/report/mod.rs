//! summary.json and the report (figures as PNG and SVG, and index.html), both computed
//! from throws.csv alone, so that they are the same for any threads, shards or resume.

mod canvas;
mod fit_fig;
mod font;
mod plot;
mod throw_fig;

pub use throw_fig::{ThrowFigure, write_throw_figure};

pub use fit_fig::write_fit_figures;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::csvio::ThrowsReader;
use crate::engine::{MANIFEST_FILE, SUMMARY_FILE, THROWS_FILE};
use crate::error::io_err;
use crate::manifest::{StudyManifest, write_durably};
use crate::stats::{GroupAcc, Grouper, Z_95, catch_rate_at, tolerance_grid_m, wilson_interval};
use crate::{Provenance, StudyError, Summary};

use plot::{BandCurve, BarSeries};

/// The report's folder inside a study folder.
pub const REPORT_DIR: &str = "report";

/// Points drawn per scatter plot (the first ones in throw order); a study of a million
/// throws would otherwise give an SVG nobody can open.
pub const MAX_SCATTER_POINTS: usize = 5_000;

/// Groups (sweep point × estimator) that get their own Fig. 7a/7b/7c and tolerance
/// figures; the summary table and the comparison figures cover all groups.
pub const MAX_GROUP_FIGURES: usize = 24;

const MM: f64 = 1000.0;

/// The bars of "Estimators side by side", per estimator, in order.
pub(crate) const ESTIMATOR_CATEGORIES: [&str; 5] = [
    "caught",
    "y within 12.5",
    "z within 12.5",
    "both within",
    "over 20 mm",
];

/// The folder of a study's kept missed throws (`study --keep-misses N`): one subfolder
/// per throw and sweep point ([`miss_dir_name`]) with its `throw.png` and `throw.gif`.
pub const MISSES_DIR: &str = "misses";

/// The subfolder of throw `throw` at sweep point `point` in [`MISSES_DIR`].
pub fn miss_dir_name(throw: u64, point: u32) -> String {
    format!("throw_{throw:06}_p{point}")
}

/// The first `n` units (throw, seed, sweep point) of `dir/throws.csv`, in its order, in
/// which at least one estimator missed.
pub fn first_missed(dir: &Path, n: usize) -> Result<Vec<(u64, u64, u32)>, StudyError> {
    let mut reader = ThrowsReader::open(&dir.join(THROWS_FILE))?;
    let mut out: Vec<(u64, u64, u32)> = Vec::new();
    while out.len() < n
        && let Some(line) = reader.next_line()?
    {
        let r = &line.row;
        let unit = (r.throw, r.seed, r.sweep_point);
        if !r.caught && !out.contains(&unit) {
            out.push(unit);
        }
    }
    Ok(out)
}

/// The kept missed throws with a `throw.png`, by folder name, each with its caption:
/// every estimator's verdict on it, from throws.csv.
fn gallery(dir: &Path) -> Result<Vec<(String, String)>, StudyError> {
    let mdir = dir.join(MISSES_DIR);
    let Ok(entries) = std::fs::read_dir(&mdir) else {
        return Ok(Vec::new());
    };
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|e| e.path().join("throw.png").is_file())
        .filter_map(|e| e.file_name().into_string().ok())
        .collect();
    names.sort();
    let mut captions: BTreeMap<String, Vec<String>> = BTreeMap::new();
    if names.is_empty() {
        return Ok(Vec::new());
    }
    let mut reader = ThrowsReader::open(&dir.join(THROWS_FILE))?;
    while let Some(line) = reader.next_line()? {
        let r = &line.row;
        let name = miss_dir_name(r.throw, r.sweep_point);
        if !names.contains(&name) {
            continue;
        }
        let verdict = if r.caught {
            format!("{} caught", r.estimator)
        } else {
            format!(
                "{} missed ({}; error y {}, z {} mm)",
                r.estimator,
                r.miss_reason.as_deref().unwrap_or("unknown"),
                mm(r.err_y_m),
                mm(r.err_z_m)
            )
        };
        captions
            .entry(name)
            .or_insert_with(|| {
                vec![format!(
                    "Throw {} (seed {}), sweep point {}",
                    r.throw, r.seed, r.sweep_point
                )]
            })
            .push(verdict);
    }
    Ok(names
        .into_iter()
        .map(|n| {
            let c = captions
                .get(&n)
                .map_or_else(|| n.clone(), |v| format!("{}: {}", v[0], v[1..].join("; ")));
            (n, c)
        })
        .collect())
}

/// One group's data for the figures.
#[derive(Debug, Default)]
struct Data {
    pred_mm: Vec<(f64, f64)>,
    true_mm: Vec<(f64, f64)>,
}

/// Scatter data per (sweep point, estimator).
type ScatterData = BTreeMap<(u32, String), Data>;

/// Reads throws.csv once: the per-group accumulators and the scatter data.
fn read_groups(dir: &Path) -> Result<(Vec<GroupAcc>, ScatterData), StudyError> {
    let mut reader = ThrowsReader::open(&dir.join(THROWS_FILE))?;
    let mut grouper = Grouper::default();
    let mut data = ScatterData::new();
    while let Some(line) = reader.next_line()? {
        let r = &line.row;
        grouper.add(r);
        let d = data
            .entry((r.sweep_point, r.estimator.clone()))
            .or_default();
        if d.pred_mm.len() < MAX_SCATTER_POINTS
            && let (Some(y), Some(z)) = (r.pred_y_m, r.pred_z_m)
        {
            d.pred_mm.push((y * MM, z * MM));
        }
        if d.true_mm.len() < MAX_SCATTER_POINTS
            && let (Some(y), Some(z)) = (r.pass_y_m, r.pass_z_m)
        {
            d.true_mm.push((y * MM, z * MM));
        }
    }
    Ok((grouper.into_groups(), data))
}

/// summary.json: the summary, with the folder's format and study.json's provenance.
#[derive(serde::Serialize)]
struct SummaryFile<'a> {
    format: u32,
    provenance: Provenance,
    #[serde(skip_serializing_if = "nothing_mixed")]
    mixed: &'a [Provenance],
    #[serde(flatten)]
    summary: &'a Summary,
}

fn nothing_mixed(mixed: &&[Provenance]) -> bool {
    mixed.is_empty()
}

fn write_summary(dir: &Path, summary: &Summary) -> Result<(), StudyError> {
    let path = dir.join(SUMMARY_FILE);
    let manifest = StudyManifest::read_if_any(dir);
    let file = SummaryFile {
        format: crate::FORMAT_VERSION,
        provenance: manifest
            .as_ref()
            .map(|m| m.provenance.clone())
            .unwrap_or_default(),
        mixed: manifest.as_ref().map_or(&[][..], |m| m.mixed.as_slice()),
        summary,
    };
    let text = serde_json::to_string_pretty(&file).map_err(|source| StudyError::Json {
        path: path.clone(),
        source,
    })? + "\n";
    write_durably(&path, text.as_bytes())
}

/// Writes a scatter plot of passage positions (mm), as `DIR/STEM.png` and `.svg`: the
/// range experiment's figure (Section II).
pub fn write_passage_scatter(
    dir: &Path,
    stem: &str,
    title: &str,
    passages_mm: &[(f64, f64)],
) -> Result<(), StudyError> {
    plot::passage_scatter(title, &[], passages_mm).save(dir, stem)
}

/// Computes summary.json from `dir/throws.csv` and writes it; returns it.
pub fn summarize_dir(dir: &Path) -> Result<Summary, StudyError> {
    let (groups, _) = read_groups(dir)?;
    let summary = Summary::of_groups(groups.into_iter().map(GroupAcc::finish).collect());
    write_summary(dir, &summary)?;
    Ok(summary)
}

/// Writes summary.json and, if `report`, the report; returns the summary.
pub(crate) fn finish_dir(dir: &Path, report: bool) -> Result<Summary, StudyError> {
    #[cfg(feature = "parquet")]
    crate::parquet_out::write_throws_parquet(dir)?;
    if report {
        write_report(dir).map(|(s, _)| s)
    } else {
        summarize_dir(dir)
    }
}

/// `catchbench report DIR`: (re)writes `DIR/summary.json` and the report in
/// `DIR/report/` from `DIR/throws.csv`; returns the path of `index.html`.
pub fn report(dir: &Path) -> Result<PathBuf, StudyError> {
    write_report(dir).map(|(_, p)| p)
}

fn stem_part(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn pct(r: f64) -> String {
    format!("{:.1}", r * 100.0)
}

fn mm(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{:.1}", v * MM))
}

fn point_label(swept: &BTreeMap<String, String>) -> String {
    if swept.is_empty() {
        "all".to_owned()
    } else {
        swept
            .iter()
            .map(|(k, v)| format!("{}={v}", k.rsplit('.').next().unwrap_or(k)))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// For each swept key whose values are all numbers (and more than one): the catch
/// rate against it, one curve per estimator and combination of the other swept
/// values, points in increasing order.
fn numeric_sweeps(groups: &[crate::stats::GroupSummary]) -> Vec<(String, Vec<BandCurve>)> {
    let keys: Vec<&String> = groups
        .first()
        .map_or(Vec::new(), |g| g.swept.keys().collect());
    let mut out = Vec::new();
    for key in keys {
        let value =
            |g: &crate::stats::GroupSummary| g.swept.get(key).and_then(|v| v.parse::<f64>().ok());
        if groups
            .iter()
            .any(|g| value(g).is_none_or(|x| !x.is_finite()))
        {
            continue;
        }
        let mut curves: Vec<BandCurve> = Vec::new();
        for g in groups {
            let mut others = g.swept.clone();
            others.remove(key);
            let name = if others.is_empty() {
                g.estimator.clone()
            } else {
                format!("{}, {}", g.estimator, point_label(&others))
            };
            let point = (
                value(g).unwrap_or_default(),
                g.catch_rate,
                g.catch_rate_ci95[0],
                g.catch_rate_ci95[1],
            );
            match curves.iter_mut().find(|c| c.name == name) {
                Some(c) => c.points.push(point),
                None => curves.push(BandCurve {
                    name,
                    points: vec![point],
                }),
            }
        }
        for c in &mut curves {
            c.points.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        if curves.iter().any(|c| c.points.len() > 1) {
            out.push((key.clone(), curves));
        }
    }
    out
}

/// The most curves one figure holds (its palette's colours).
const MAX_CURVES: usize = canvas::PALETTE.len();

fn write_report(dir: &Path) -> Result<(Summary, PathBuf), StudyError> {
    let (groups, data) = read_groups(dir)?;
    let mut curves = Vec::new();
    for g in &groups {
        let mut req = g.required.clone();
        req.sort_by(f64::total_cmp);
        let pts: Vec<(f64, f64, f64, f64)> = tolerance_grid_m()
            .into_iter()
            .map(|t| {
                let (r, lo, hi) = catch_rate_at(&req, g.throws, t);
                (t * MM, r, lo, hi)
            })
            .collect();
        curves.push(pts);
    }
    let summary = Summary::of_groups(groups.into_iter().map(GroupAcc::finish).collect());
    write_summary(dir, &summary)?;

    let rdir = dir.join(REPORT_DIR);
    std::fs::create_dir_all(&rdir).map_err(io_err(&rdir))?;
    let mut figures: Vec<(String, String)> = Vec::new(); // (stem, caption)
    let several = summary.groups.len() > 1;

    for (gi, (g, curve)) in summary.groups.iter().zip(&curves).enumerate() {
        if gi >= MAX_GROUP_FIGURES {
            break;
        }
        let tag = if several {
            format!(" ({}, {})", g.estimator, point_label(&g.swept))
        } else {
            format!(" ({})", g.estimator)
        };
        let suffix = format!("p{}_{}", g.sweep_point, stem_part(&g.estimator));
        let empty = Data::default();
        let d = data
            .get(&(g.sweep_point, g.estimator.clone()))
            .unwrap_or(&empty);

        let stem = format!("fig7a_{suffix}");
        plot::passage_scatter(
            &format!("Fig. 7a: predicted vs actual passage positions{tag}"),
            &d.pred_mm,
            &d.true_mm,
        )
        .save(&rdir, &stem)?;
        figures.push((
            stem,
            format!(
                "Fig. 7a{tag}: predicted (red circles) and actual (blue crosses) passage positions"
            ),
        ));

        let (ey, ez) = errors_mm(dir, g.sweep_point, &g.estimator)?;
        let stem = format!("fig7b_{suffix}");
        plot::histogram(
            &format!("Fig. 7b: horizontal prediction error{tag}"),
            "horizontal error, predicted - true (mm)",
            &ey,
            crate::stats::WITHIN_M * MM,
        )
        .save(&rdir, &stem)?;
        figures.push((stem, format!("Fig. 7b{tag}: horizontal errors")));
        let stem = format!("fig7c_{suffix}");
        plot::histogram(
            &format!("Fig. 7c: vertical prediction error{tag}"),
            "vertical error, predicted - true (mm)",
            &ez,
            crate::stats::WITHIN_M * MM,
        )
        .save(&rdir, &stem)?;
        figures.push((stem, format!("Fig. 7c{tag}: vertical errors")));

        let mut marks = Vec::new();
        if let Some(t) = g.tolerance_for_95pct_m {
            marks.push((t * MM, format!("95% catches at {:.1} mm", t * MM)));
        }
        if let Some(t) = g.tolerance_for_99pct_m {
            marks.push((t * MM, format!("99% catches at {:.1} mm", t * MM)));
        }
        let stem = format!("tolerance_{suffix}");
        plot::rate_curve(
            &format!("Catch rate vs gripper tolerance{tag}"),
            "gripper tolerance, full width (mm)",
            &[BandCurve {
                name: format!("catch rate, {} throws", g.throws),
                points: curve.clone(),
            }],
            &marks,
        )
        .save(&rdir, &stem)?;
        figures.push((
            stem,
            format!(
                "Catch rate against gripper tolerance{tag}, from the gripper errors at the passage"
            ),
        ));
    }

    // Comparisons across sweep points and estimators.
    let mut estimators: Vec<String> = Vec::new();
    let mut points: Vec<(u32, BTreeMap<String, String>)> = Vec::new();
    for g in &summary.groups {
        if !estimators.contains(&g.estimator) {
            estimators.push(g.estimator.clone());
        }
        if !points.iter().any(|(p, _)| *p == g.sweep_point) {
            points.push((g.sweep_point, g.swept.clone()));
        }
    }
    let find = |p: u32, e: &str| {
        summary
            .groups
            .iter()
            .find(|g| g.sweep_point == p && g.estimator == e)
    };
    if points.len() > 1 {
        let cats: Vec<String> = points.iter().map(|(_, s)| point_label(s)).collect();
        let series: Vec<BarSeries> = estimators
            .iter()
            .map(|e| BarSeries {
                name: e.clone(),
                values: points
                    .iter()
                    .map(|(p, _)| {
                        find(*p, e).map_or((0.0, 0.0, 0.0), |g| {
                            (g.catch_rate, g.catch_rate_ci95[0], g.catch_rate_ci95[1])
                        })
                    })
                    .collect(),
            })
            .collect();
        let keys: Vec<&str> = points[0].1.keys().map(String::as_str).collect();
        plot::grouped_bars(
            "Catch rate per sweep value",
            &keys.join(", "),
            &cats,
            &series,
        )
        .save(&rdir, "catch_rate_by_sweep")?;
        figures.push((
            "catch_rate_by_sweep".to_owned(),
            "Catch rate per sweep value, with 95% Wilson intervals".to_owned(),
        ));
    }
    // The tolerance curves of every sweep point on one figure, per estimator: which
    // gripper each configuration needs (a fitted scene beside the first-principles one).
    if points.len() > 1 && points.len() <= MAX_CURVES {
        for e in &estimators {
            let point_curves: Vec<BandCurve> = summary
                .groups
                .iter()
                .zip(&curves)
                .filter(|(g, _)| g.estimator == *e)
                .map(|(g, c)| BandCurve {
                    name: point_label(&g.swept),
                    points: c.clone(),
                })
                .collect();
            let stem = format!("tolerance_by_sweep_{}", stem_part(e));
            plot::rate_curve(
                &format!("Catch rate vs gripper tolerance per sweep value ({e})"),
                "gripper tolerance, full width (mm)",
                &point_curves,
                &[],
            )
            .save(&rdir, &stem)?;
            figures.push((
                stem,
                format!(
                    "Catch rate against gripper tolerance ({e}), one curve per sweep value with its 95% Wilson band (same throws at every value)"
                ),
            ));
        }
    }
    for (key, curves) in numeric_sweeps(&summary.groups) {
        let stem = format!("catch_rate_vs_{}", stem_part(&key));
        plot::sweep_curves(&format!("Catch rate vs {key}"), &key, &curves, &[])
            .save(&rdir, &stem)?;
        figures.push((
            stem,
            format!(
                "Catch rate against {key}, one line per estimator and other swept value, with 95% Wilson bands (same throws at every value)"
            ),
        ));
    }
    if estimators.len() > 1 {
        for (p, swept) in points.iter().take(MAX_GROUP_FIGURES) {
            let cats: Vec<String> = ESTIMATOR_CATEGORIES
                .iter()
                .map(|s| (*s).to_owned())
                .collect();
            let series: Vec<BarSeries> = estimators
                .iter()
                .filter_map(|e| find(*p, e))
                .map(|g| {
                    let r = |x: &crate::stats::Rate| (x.rate, x.ci95[0], x.ci95[1]);
                    BarSeries {
                        name: g.estimator.clone(),
                        values: vec![
                            (g.catch_rate, g.catch_rate_ci95[0], g.catch_rate_ci95[1]),
                            r(&g.within_12_5mm_y_rate),
                            r(&g.within_12_5mm_z_rate),
                            r(&g.within_12_5mm_both_rate),
                            r(&g.over_20mm_rate),
                        ],
                    }
                })
                .collect();
            let stem = format!("estimators_p{p}");
            let label = if points.len() > 1 {
                format!(" ({})", point_label(swept))
            } else {
                String::new()
            };
            plot::grouped_bars(
                &format!("Estimators side by side{label}"),
                "share of all throws (prediction errors in mm)",
                &cats,
                &series,
            )
            .save(&rdir, &stem)?;
            figures.push((
                stem,
                format!("Estimators side by side{label} (same throws: paired)"),
            ));
        }
    }

    let index = rdir.join("index.html");
    let manifest = StudyManifest::read(dir).ok();
    let misses = gallery(dir)?;
    let page = index_html(&summary, &figures, &misses, manifest.as_ref());
    std::fs::write(&index, page).map_err(io_err(&index))?;
    Ok((summary, index))
}

/// The errors of one group in mm (a second pass over the file keeps the first pass free
/// of per-row storage beyond what the summary needs anyway).
fn errors_mm(dir: &Path, point: u32, estimator: &str) -> Result<(Vec<f64>, Vec<f64>), StudyError> {
    let mut reader = ThrowsReader::open(&dir.join(THROWS_FILE))?;
    let (mut ey, mut ez) = (Vec::new(), Vec::new());
    while let Some(line) = reader.next_line()? {
        let r = &line.row;
        if r.sweep_point == point && r.estimator == estimator {
            ey.extend(r.err_y_m.map(|v| v * MM));
            ez.extend(r.err_z_m.map(|v| v * MM));
        }
    }
    Ok((ey, ez))
}

fn index_html(
    summary: &Summary,
    figures: &[(String, String)],
    misses: &[(String, String)],
    m: Option<&StudyManifest>,
) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>catchbench study report</title>\n<style>\nbody{font-family:sans-serif;margin:2em;max-width:1100px}\ntable{border-collapse:collapse;font-size:0.9em}\nth,td{border:1px solid #bbb;padding:3px 7px;text-align:right}\nth{background:#eee}\ntd.l{text-align:left}\nfigure{margin:1.5em 0}\nimg{max-width:100%;border:1px solid #ddd}\n</style>\n</head>\n<body>\n<h1>catchbench study report</h1>\n");
    if let Some(m) = m {
        let _ = writeln!(
            h,
            "<p>Seed {}, {} throws, estimators {}, scene digest <code>{}</code>, code version {}{}.</p>",
            m.spec.seed,
            m.spec.throws,
            html(&m.spec.estimators.join(", ")),
            html(&m.spec.scene_digest),
            html(&m.spec.code_version),
            if m.shard.count > 1 {
                format!(", shard {}/{} only", m.shard.index, m.shard.count)
            } else {
                String::new()
            }
        );
    }
    let _ = writeln!(
        h,
        "<p>Rates over all throws of a row, with 95 % Wilson intervals (z = {Z_95:.2}). Errors are predicted minus true passage position. Files: <a href=\"../{SUMMARY_FILE}\">{SUMMARY_FILE}</a>, <a href=\"../{THROWS_FILE}\">{THROWS_FILE}</a>, <a href=\"../{MANIFEST_FILE}\">{MANIFEST_FILE}</a>.</p>"
    );
    h.push_str("<h2>Summary</h2>\n<table>\n<tr><th>sweep point</th><th>estimator</th><th>throws</th><th>caught</th><th>catch rate % [95% CI]</th><th>in reach</th><th>catch rate in reach %</th><th>|err y| ≤ 12.5 mm</th><th>|err z| ≤ 12.5 mm</th><th>both ≤ 12.5 mm</th><th>&gt; 20 mm</th><th>err y mean ± sd (mm)</th><th>err z mean ± sd (mm)</th><th>tolerance for 95 % / 99 % (mm)</th><th>misses</th></tr>\n");
    for g in &summary.groups {
        let rate = |r: &crate::stats::Rate| format!("{} ({}%)", r.count, pct(r.rate));
        let misses: Vec<String> = g
            .miss_reasons
            .iter()
            .map(|(k, v)| format!("{k}: {v}"))
            .collect();
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{} {}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{} [{}, {}]</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} ± {}</td><td>{} ± {}</td><td>{} / {}</td><td class=\"l\">{}</td></tr>",
            g.sweep_point,
            html(&point_label(&g.swept)),
            html(&g.estimator),
            g.throws,
            g.caught,
            pct(g.catch_rate),
            pct(g.catch_rate_ci95[0]),
            pct(g.catch_rate_ci95[1]),
            g.in_reach,
            g.catch_rate_in_reach
                .as_ref()
                .map_or_else(|| "–".to_owned(), |r| pct(r.rate)),
            rate(&g.within_12_5mm_y_rate),
            rate(&g.within_12_5mm_z_rate),
            rate(&g.within_12_5mm_both_rate),
            rate(&g.over_20mm_rate),
            mm(g.err_y_m.mean_m),
            mm(g.err_y_m.sd_m),
            mm(g.err_z_m.mean_m),
            mm(g.err_z_m.sd_m),
            mm(g.tolerance_for_95pct_m),
            mm(g.tolerance_for_99pct_m),
            html(&misses.join(", ")),
        );
    }
    h.push_str("</table>\n<h2>Figures</h2>\n");
    for (stem, caption) in figures {
        let _ = writeln!(
            h,
            "<figure><img src=\"{stem}.png\" alt=\"{c}\"><figcaption>{c} (<a href=\"{stem}.svg\">SVG</a>)</figcaption></figure>",
            c = html(caption)
        );
    }
    if !misses.is_empty() {
        let _ = writeln!(
            h,
            "<h2>Missed throws</h2>\n<p>The first {} units with a miss (<code>--keep-misses</code>), replayed: the flight from above and from the side, the gate plane, and camera A's annotated frames as a GIF.</p>",
            misses.len()
        );
    }
    for (name, caption) in misses {
        let _ = writeln!(
            h,
            "<figure><img src=\"../{MISSES_DIR}/{n}/throw.png\" alt=\"{c}\"><figcaption>{c} (<a href=\"../{MISSES_DIR}/{n}/throw.gif\">frames as GIF</a>, <a href=\"../{MISSES_DIR}/{n}/\">files</a>)</figcaption></figure>",
            n = html(name),
            c = html(caption)
        );
    }
    h.push_str("</body>\n</html>\n");
    let _ = wilson_interval; // the intervals above come from the summary
    h
}
