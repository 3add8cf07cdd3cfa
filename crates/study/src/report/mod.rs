//! summary.json and the report (figures as PNG and SVG, and index.html), both computed
//! from throws.csv alone, so that they are the same for any threads, shards or resume.

mod canvas;
mod fit_fig;
mod font;
mod page;
mod plot;
mod throw_fig;

pub use throw_fig::{ThrowFigure, write_throw_figure};

pub use fit_fig::write_fit_figures;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::csvio::{THROWS_FILE, ThrowsReader};
use crate::error::io_err;
use crate::manifest::{StudyManifest, write_durably};
use crate::stats::{GroupAcc, GroupSummary, Grouper, catch_rate_at, tolerance_grid_m};
use crate::{Provenance, StudyError, Summary};

use plot::{BandCurve, BarSeries};

/// The name of the summary file.
pub const SUMMARY_FILE: &str = "summary.json";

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
fn numeric_sweeps(groups: &[GroupSummary]) -> Vec<(String, Vec<BandCurve>)> {
    let keys: Vec<&String> = groups
        .first()
        .map_or(Vec::new(), |g| g.swept.keys().collect());
    let mut out = Vec::new();
    for key in keys {
        let value = |g: &GroupSummary| g.swept.get(key).and_then(|v| v.parse::<f64>().ok());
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

/// The catch rate against the gripper tolerance (mm), with its 95 % Wilson band: one
/// point (tolerance, rate, low, high) per tolerance of [`tolerance_grid_m`].
type ToleranceCurve = Vec<(f64, f64, f64, f64)>;

/// Each group's catch rate against the gripper tolerance, from its required tolerances.
fn tolerance_curves(groups: &[GroupAcc]) -> Vec<ToleranceCurve> {
    groups
        .iter()
        .map(|g| {
            let mut req = g.required.clone();
            req.sort_by(f64::total_cmp);
            tolerance_grid_m()
                .into_iter()
                .map(|t| {
                    let (r, lo, hi) = catch_rate_at(&req, g.throws, t);
                    (t * MM, r, lo, hi)
                })
                .collect()
        })
        .collect()
}

/// One figure of the report: the stem of its `.png` and `.svg`, the title drawn on it
/// (the image's title on the page), and its caption (the image's alt text too).
struct Figure {
    stem: String,
    title: String,
    caption: String,
}

/// The report's figures, written into its folder as they are drawn.
struct Figures {
    dir: PathBuf,
    list: Vec<Figure>,
}

impl Figures {
    /// Draws figure `stem` under `title`, writes its PNG and SVG, and lists it.
    fn add(
        &mut self,
        stem: String,
        title: String,
        caption: String,
        draw: impl FnOnce(&str) -> canvas::Canvas,
    ) -> Result<(), StudyError> {
        draw(&title).save(&self.dir, &stem)?;
        self.list.push(Figure {
            stem,
            title,
            caption,
        });
        Ok(())
    }
}

fn write_report(dir: &Path) -> Result<(Summary, PathBuf), StudyError> {
    let (groups, data) = read_groups(dir)?;
    let curves = tolerance_curves(&groups);
    let summary = Summary::of_groups(groups.into_iter().map(GroupAcc::finish).collect());
    write_summary(dir, &summary)?;

    let rdir = dir.join(REPORT_DIR);
    std::fs::create_dir_all(&rdir).map_err(io_err(&rdir))?;
    let mut figures = Figures {
        dir: rdir.clone(),
        list: Vec::new(),
    };
    let several = summary.groups.len() > 1;
    for (g, curve) in summary.groups.iter().zip(&curves).take(MAX_GROUP_FIGURES) {
        group_figures(&mut figures, dir, g, curve, &data, several)?;
    }
    comparison_figures(&mut figures, &Grid::of(&summary), &curves)?;

    let index = rdir.join("index.html");
    let manifest = StudyManifest::read(dir).ok();
    let misses = page::gallery(dir)?;
    let html = page::index_html(&summary, &figures.list, &misses, manifest.as_ref());
    std::fs::write(&index, html).map_err(io_err(&index))?;
    Ok((summary, index))
}

/// One group's own figures: Fig. 7a, 7b and 7c and its catch rate against the gripper
/// tolerance.
fn group_figures(
    figures: &mut Figures,
    dir: &Path,
    g: &GroupSummary,
    curve: &ToleranceCurve,
    data: &ScatterData,
    several: bool,
) -> Result<(), StudyError> {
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
    figures.add(
        format!("fig7a_{suffix}"),
        format!("Fig. 7a: predicted vs actual passage positions{tag}"),
        format!(
            "Fig. 7a{tag}: predicted (red circles) and actual (blue crosses) passage positions"
        ),
        |title| plot::passage_scatter(title, &d.pred_mm, &d.true_mm),
    )?;
    let (ey, ez) = errors_mm(dir, g.sweep_point, &g.estimator)?;
    for (fig, direction, errors) in [("7b", "horizontal", ey), ("7c", "vertical", ez)] {
        figures.add(
            format!("fig{fig}_{suffix}"),
            format!("Fig. {fig}: {direction} prediction error{tag}"),
            format!("Fig. {fig}{tag}: {direction} errors"),
            |title| {
                plot::histogram(
                    title,
                    &format!("{direction} error, predicted - true (mm)"),
                    &errors,
                    crate::stats::WITHIN_M * MM,
                )
            },
        )?;
    }
    tolerance_figure(figures, g, curve, &tag, &suffix)
}

/// A group's catch rate against the gripper tolerance, marked where it reaches 95 % and
/// 99 %.
fn tolerance_figure(
    figures: &mut Figures,
    g: &GroupSummary,
    curve: &ToleranceCurve,
    tag: &str,
    suffix: &str,
) -> Result<(), StudyError> {
    let mut marks = Vec::new();
    if let Some(t) = g.tolerance_for_95pct_m {
        marks.push((t * MM, format!("95% catches at {:.1} mm", t * MM)));
    }
    if let Some(t) = g.tolerance_for_99pct_m {
        marks.push((t * MM, format!("99% catches at {:.1} mm", t * MM)));
    }
    let curves = [BandCurve {
        name: format!("catch rate, {} throws", g.throws),
        points: curve.clone(),
    }];
    figures.add(
        format!("tolerance_{suffix}"),
        format!("Catch rate vs gripper tolerance{tag}"),
        format!(
            "Catch rate against gripper tolerance{tag}, from the gripper errors at the passage"
        ),
        |title| plot::rate_curve(title, TOLERANCE_AXIS, &curves, &marks),
    )
}

/// The x axis of the tolerance figures.
const TOLERANCE_AXIS: &str = "gripper tolerance, full width (mm)";

/// The estimators and sweep points of a summary, each in order of first appearance.
struct Grid<'a> {
    summary: &'a Summary,
    estimators: Vec<String>,
    points: Vec<(u32, BTreeMap<String, String>)>,
}

impl Grid<'_> {
    fn of(summary: &Summary) -> Grid<'_> {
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
        Grid {
            summary,
            estimators,
            points,
        }
    }

    /// The group of estimator `e` at sweep point `p`.
    fn find(&self, p: u32, e: &str) -> Option<&GroupSummary> {
        self.summary
            .groups
            .iter()
            .find(|g| g.sweep_point == p && g.estimator == e)
    }
}

/// The figures across sweep points and estimators.
fn comparison_figures(
    figures: &mut Figures,
    grid: &Grid,
    curves: &[ToleranceCurve],
) -> Result<(), StudyError> {
    if grid.points.len() > 1 {
        sweep_bars(figures, grid)?;
    }
    if grid.points.len() > 1 && grid.points.len() <= MAX_CURVES {
        for e in &grid.estimators {
            tolerance_by_sweep(figures, grid.summary, curves, e)?;
        }
    }
    for (key, curves) in numeric_sweeps(&grid.summary.groups) {
        figures.add(
            format!("catch_rate_vs_{}", stem_part(&key)),
            format!("Catch rate vs {key}"),
            format!(
                "Catch rate against {key}, one line per estimator and other swept value, with 95% Wilson bands (same throws at every value)"
            ),
            |title| plot::sweep_curves(title, &key, &curves, &[]),
        )?;
    }
    if grid.estimators.len() > 1 {
        for (p, swept) in grid.points.iter().take(MAX_GROUP_FIGURES) {
            estimator_bars(figures, grid, *p, swept)?;
        }
    }
    Ok(())
}

/// The catch rate per sweep point, one bar per estimator.
fn sweep_bars(figures: &mut Figures, grid: &Grid) -> Result<(), StudyError> {
    let cats: Vec<String> = grid.points.iter().map(|(_, s)| point_label(s)).collect();
    let series: Vec<BarSeries> = grid
        .estimators
        .iter()
        .map(|e| BarSeries {
            name: e.clone(),
            values: grid
                .points
                .iter()
                .map(|(p, _)| {
                    grid.find(*p, e).map_or((0.0, 0.0, 0.0), |g| {
                        (g.catch_rate, g.catch_rate_ci95[0], g.catch_rate_ci95[1])
                    })
                })
                .collect(),
        })
        .collect();
    let keys: Vec<&str> = grid.points[0].1.keys().map(String::as_str).collect();
    figures.add(
        "catch_rate_by_sweep".to_owned(),
        "Catch rate per sweep value".to_owned(),
        "Catch rate per sweep value, with 95% Wilson intervals".to_owned(),
        |title| plot::grouped_bars(title, &keys.join(", "), &cats, &series),
    )
}

/// The tolerance curves of every sweep point on one figure, for estimator `e`: which
/// gripper each configuration needs (a fitted scene beside the first-principles one).
fn tolerance_by_sweep(
    figures: &mut Figures,
    summary: &Summary,
    curves: &[ToleranceCurve],
    e: &str,
) -> Result<(), StudyError> {
    let point_curves: Vec<BandCurve> = summary
        .groups
        .iter()
        .zip(curves)
        .filter(|(g, _)| g.estimator == e)
        .map(|(g, c)| BandCurve {
            name: point_label(&g.swept),
            points: c.clone(),
        })
        .collect();
    figures.add(
        format!("tolerance_by_sweep_{}", stem_part(e)),
        format!("Catch rate vs gripper tolerance per sweep value ({e})"),
        format!(
            "Catch rate against gripper tolerance ({e}), one curve per sweep value with its 95% Wilson band (same throws at every value)"
        ),
        |title| plot::rate_curve(title, TOLERANCE_AXIS, &point_curves, &[]),
    )
}

/// The estimators side by side at sweep point `p`: catch rate and error shares.
fn estimator_bars(
    figures: &mut Figures,
    grid: &Grid,
    p: u32,
    swept: &BTreeMap<String, String>,
) -> Result<(), StudyError> {
    let cats: Vec<String> = ESTIMATOR_CATEGORIES
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    let r = |x: &crate::stats::Rate| (x.rate, x.ci95[0], x.ci95[1]);
    let series: Vec<BarSeries> = grid
        .estimators
        .iter()
        .filter_map(|e| grid.find(p, e))
        .map(|g| BarSeries {
            name: g.estimator.clone(),
            values: vec![
                (g.catch_rate, g.catch_rate_ci95[0], g.catch_rate_ci95[1]),
                r(&g.within_12_5mm_y_rate),
                r(&g.within_12_5mm_z_rate),
                r(&g.within_12_5mm_both_rate),
                r(&g.over_20mm_rate),
            ],
        })
        .collect();
    let label = if grid.points.len() > 1 {
        format!(" ({})", point_label(swept))
    } else {
        String::new()
    };
    figures.add(
        format!("estimators_p{p}"),
        format!("Estimators side by side{label}"),
        format!("Estimators side by side{label} (same throws: paired)"),
        |title| {
            plot::grouped_bars(
                title,
                "share of all throws (prediction errors in mm)",
                &cats,
                &series,
            )
        },
    )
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
