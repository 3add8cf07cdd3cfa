//! The report's page, `index.html`: the study, the summary table, the figures and the
//! gallery of kept missed throws. Every link is relative and stays inside the study
//! folder, so the folder can be moved or zipped whole.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::canvas::esc;
use super::{Figure, MISSES_DIR, MM, SUMMARY_FILE, miss_dir_name, point_label};
use crate::csvio::{THROWS_FILE, ThrowsReader};
use crate::manifest::{MANIFEST_FILE, StudyManifest};
use crate::stats::{GroupSummary, Rate, Z_95};
use crate::{StudyError, Summary, ThrowRow};

/// A kept missed throw of the gallery: its folder's name, what its figure shows (the
/// image's title), and its caption (the image's alt text too).
pub(super) struct Kept {
    name: String,
    title: String,
    caption: String,
    /// Whether the folder holds camera A's frames as `throw.gif`.
    gif: bool,
}

/// The kept missed throws with a `throw.png`, by folder name, each captioned with every
/// estimator's verdict on it, from throws.csv.
pub(super) fn gallery(dir: &Path) -> Result<Vec<Kept>, StudyError> {
    let names = kept_names(dir);
    if names.is_empty() {
        return Ok(Vec::new());
    }
    let mut captions: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut reader = ThrowsReader::open(&dir.join(THROWS_FILE))?;
    while let Some(line) = reader.next_line()? {
        let r = &line.row;
        let name = miss_dir_name(r.throw, r.sweep_point);
        if names.contains(&name) {
            captions
                .entry(name)
                .or_insert_with(|| vec![unit_label(r)])
                .push(verdict(r));
        }
    }
    Ok(names
        .into_iter()
        .map(|name| {
            let (label, caption) = captions.get(&name).map_or_else(
                || (name.clone(), name.clone()),
                |v| (v[0].clone(), format!("{}: {}", v[0], v[1..].join("; "))),
            );
            Kept {
                gif: dir.join(MISSES_DIR).join(&name).join("throw.gif").is_file(),
                title: format!(
                    "{label}, replayed: the flight from above and from the side, and the gate plane"
                ),
                name,
                caption,
            }
        })
        .collect())
}

/// The folders in `dir/misses` that hold a `throw.png`, sorted.
fn kept_names(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir.join(MISSES_DIR)) else {
        return Vec::new();
    };
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|e| e.path().join("throw.png").is_file())
        .filter_map(|e| e.file_name().into_string().ok())
        .collect();
    names.sort();
    names
}

fn unit_label(r: &ThrowRow) -> String {
    format!(
        "Throw {} (seed {}), sweep point {}",
        r.throw, r.seed, r.sweep_point
    )
}

/// One estimator's verdict on a throw.
fn verdict(r: &ThrowRow) -> String {
    if r.caught {
        format!("{} caught", r.estimator)
    } else {
        format!(
            "{} missed ({}; error y {}, z {} mm)",
            r.estimator,
            r.miss_reason.as_deref().unwrap_or("unknown"),
            mm(r.err_y_m),
            mm(r.err_z_m)
        )
    }
}

const HEAD: &str = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>catchbench study report</title>\n<style>\nbody{font-family:sans-serif;margin:2em;max-width:1100px}\ntable{border-collapse:collapse;font-size:0.9em}\nth,td{border:1px solid #bbb;padding:3px 7px;text-align:right}\nth{background:#eee}\ntd.l{text-align:left}\nfigure{margin:1.5em 0}\nimg{max-width:100%;border:1px solid #ddd}\n</style>\n</head>\n<body>\n<h1>catchbench study report</h1>\n";

const TABLE_HEAD: &str = "<h2>Summary</h2>\n<table>\n<tr><th>sweep point</th><th>estimator</th><th>throws</th><th>caught</th><th>catch rate % [95% CI]</th><th>in reach</th><th>catch rate in reach %</th><th>|err y| ≤ 12.5 mm</th><th>|err z| ≤ 12.5 mm</th><th>both ≤ 12.5 mm</th><th>&gt; 20 mm</th><th>err y mean ± sd (mm)</th><th>err z mean ± sd (mm)</th><th>tolerance for 95 % / 99 % (mm)</th><th>misses</th></tr>\n";

/// index.html.
pub(super) fn index_html(
    summary: &Summary,
    figures: &[Figure],
    misses: &[Kept],
    m: Option<&StudyManifest>,
) -> String {
    let mut h = HEAD.to_owned();
    if let Some(m) = m {
        study_line(&mut h, m);
    }
    let _ = writeln!(
        h,
        "<p>Rates over all throws of a row, with 95 % Wilson intervals (z = {Z_95:.2}). Errors are predicted minus true passage position. Files: <a href=\"../{SUMMARY_FILE}\">{SUMMARY_FILE}</a>, <a href=\"../{THROWS_FILE}\">{THROWS_FILE}</a>, <a href=\"../{MANIFEST_FILE}\">{MANIFEST_FILE}</a>.</p>"
    );
    h.push_str(TABLE_HEAD);
    for g in &summary.groups {
        table_row(&mut h, g);
    }
    h.push_str("</table>\n<h2>Figures</h2>\n");
    for f in figures {
        let _ = writeln!(
            h,
            "<figure><img src=\"{stem}.png\" alt=\"{c}\" title=\"{t}\"><figcaption>{c} (<a href=\"{stem}.svg\">SVG</a>)</figcaption></figure>",
            stem = f.stem,
            c = esc(&f.caption),
            t = esc(&f.title)
        );
    }
    gallery_html(&mut h, misses);
    h.push_str("</body>\n</html>\n");
    h
}

/// The study's seed, throws, estimators, scene and code, from study.json.
fn study_line(h: &mut String, m: &StudyManifest) {
    let _ = writeln!(
        h,
        "<p>Seed {}, {} throws, estimators {}, scene digest <code>{}</code>, code version {}{}.</p>",
        m.spec.seed,
        m.spec.throws,
        esc(&m.spec.estimators.join(", ")),
        esc(&m.spec.scene_digest),
        esc(&m.spec.code_version),
        if m.shard.count > 1 {
            format!(", shard {}/{} only", m.shard.index, m.shard.count)
        } else {
            String::new()
        }
    );
}

/// One group's row of the summary table.
fn table_row(h: &mut String, g: &GroupSummary) {
    let rate = |r: &Rate| format!("{} ({}%)", r.count, pct(r.rate));
    let misses: Vec<String> = g
        .miss_reasons
        .iter()
        .map(|(k, v)| format!("{k}: {v}"))
        .collect();
    let _ = writeln!(
        h,
        "<tr><td class=\"l\">{} {}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{} [{}, {}]</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} ± {}</td><td>{} ± {}</td><td>{} / {}</td><td class=\"l\">{}</td></tr>",
        g.sweep_point,
        esc(&point_label(&g.swept)),
        esc(&g.estimator),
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
        esc(&misses.join(", ")),
    );
}

/// The gallery of kept missed throws, if any: each one's `throw.png`, linked to its GIF
/// (where the folder has one) and its folder.
fn gallery_html(h: &mut String, misses: &[Kept]) {
    if !misses.is_empty() {
        let _ = writeln!(
            h,
            "<h2>Missed throws</h2>\n<p>The first {} units with a miss (<code>--keep-misses</code>), replayed: the flight from above and from the side, the gate plane, and camera A's annotated frames as a GIF.</p>",
            misses.len()
        );
    }
    for k in misses {
        let n = esc(&k.name);
        let gif = if k.gif {
            format!("<a href=\"../{MISSES_DIR}/{n}/throw.gif\">frames as GIF</a>, ")
        } else {
            String::new()
        };
        let _ = writeln!(
            h,
            "<figure><img src=\"../{MISSES_DIR}/{n}/throw.png\" alt=\"{c}\" title=\"{t}\"><figcaption>{c} ({gif}<a href=\"../{MISSES_DIR}/{n}/\">files</a>)</figcaption></figure>",
            c = esc(&k.caption),
            t = esc(&k.title)
        );
    }
}

fn pct(r: f64) -> String {
    format!("{:.1}", r * 100.0)
}

fn mm(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{:.1}", v * MM))
}
