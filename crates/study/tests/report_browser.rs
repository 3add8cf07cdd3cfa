//! The report in a real browser: a small study's index.html, with a gallery of kept
//! misses, loaded by headless Chromium (Debian's `chromium`, installed by tools/setup).
//! Every image decodes, has alt text and a title, every link and image is relative and
//! names a file inside the study folder (so the folder can be zipped and mailed), and
//! the page logs nothing to the console.
//!
//! The report carries no test code: a harness page beside the study folder loads it in
//! an iframe, reads the images and links from the iframe's document and writes them into
//! its own DOM, which Chromium prints (`--dump-dom`). `--allow-file-access-from-files`
//! lets a file:// page read a file:// iframe; `--enable-logging=stderr` prints every
//! console message of every frame as a `CONSOLE` line.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use catchbench_study::{
    MISSES_DIR, ThrowFigure, first_missed, miss_dir_name, report, run_study, write_throw_figure,
};
use common::*;

/// The browser the test runs.
const CHROMIUM: &str = "chromium";

/// How long one page may take to load and print.
const BROWSER_TIMEOUT: Duration = Duration::from_secs(90);

/// The harness: loads `PAGE` in an iframe and, once it has loaded (its images too),
/// writes what the page shows as JSON, URI-encoded (so that no character of it needs
/// escaping in the printed DOM), into `<pre id="out">`.
const HARNESS: &str = r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"></head><body>
<pre id="out">not loaded</pre>
<iframe id="page" src="PAGE"></iframe>
<script>
document.getElementById('page').addEventListener('load', function () {
  var out;
  try {
    var d = this.contentDocument;
    out = {
      title: d.title,
      images: Array.from(d.images, function (i) {
        return {src: i.getAttribute('src'), url: i.src, complete: i.complete,
                width: i.naturalWidth, alt: i.getAttribute('alt'), title: i.getAttribute('title')};
      }),
      links: Array.from(d.querySelectorAll('[href]'), function (a) {
        return {href: a.getAttribute('href'), url: a.href};
      })
    };
  } catch (e) {
    out = {error: String(e)};
  }
  document.getElementById('out').textContent = encodeURIComponent(JSON.stringify(out));
});
</script>
</body></html>
"#;

/// What the harness read from the page.
#[derive(Debug, serde::Deserialize)]
struct Seen {
    error: Option<String>,
    #[serde(default)]
    title: String,
    #[serde(default)]
    images: Vec<Image>,
    #[serde(default)]
    links: Vec<Link>,
}

#[derive(Debug, serde::Deserialize)]
struct Image {
    src: Option<String>,
    url: String,
    complete: bool,
    width: u32,
    alt: Option<String>,
    title: Option<String>,
}

#[derive(Debug, serde::Deserialize)]
struct Link {
    href: String,
    url: String,
}

/// The page as Chromium saw it, and the console lines it logged.
struct Loaded {
    seen: Seen,
    console: Vec<String>,
}

/// Loads `page` (a file under `root`) in headless Chromium through the harness.
fn load_in_chromium(root: &Path, page: &str) -> Loaded {
    let harness = root.join("harness.html");
    std::fs::write(&harness, HARNESS.replace("PAGE", page)).unwrap();
    let profile = root.join("chromium-profile");
    let spawned = Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--allow-file-access-from-files",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", harness.display()))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let child = match spawned {
        Ok(c) => c,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => panic!(
            "`{CHROMIUM}` is not installed: run tools/setup (it installs Debian's chromium \
             package, which this test loads the report in)"
        ),
        Err(e) => panic!("cannot start {CHROMIUM}: {e}"),
    };
    let out = wait_with_deadline(child, BROWSER_TIMEOUT);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{CHROMIUM} failed ({}):\n{stderr}",
        out.status
    );
    let encoded = stdout
        .split_once("<pre id=\"out\">")
        .and_then(|(_, rest)| rest.split_once("</pre>"))
        .map(|(text, _)| text)
        .unwrap_or_else(|| panic!("no harness output in the DOM {CHROMIUM} printed:\n{stdout}"));
    let json = percent_decode(encoded);
    let seen: Seen = serde_json::from_str(&json)
        .unwrap_or_else(|e| panic!("the harness wrote {json:?}, not its JSON ({e}):\n{stderr}"));
    let console = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_owned)
        .collect();
    Loaded { seen, console }
}

/// Waits for `child`, killing it after `limit`.
fn wait_with_deadline(mut child: std::process::Child, limit: Duration) -> std::process::Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("{CHROMIUM} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

/// Undoes `encodeURIComponent` (UTF-8 bytes as %XX).
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).unwrap();
            out.push(u8::from_str_radix(hex, 16).unwrap());
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).unwrap()
}

/// The file a `file://` URL names.
fn url_path(url: &str) -> Option<PathBuf> {
    url.strip_prefix("file://")
        .map(|p| PathBuf::from(percent_decode(p.split(['?', '#']).next().unwrap_or(p))))
}

/// What is wrong with the page `seen` shows of the folder `folder`: each image that did
/// not decode or lacks alt text or a title, each link or image that is not relative or
/// names no file inside `folder`, and each console line.
fn problems(loaded: &Loaded, folder: &Path) -> Vec<String> {
    let folder = folder.canonicalize().unwrap();
    let mut out: Vec<String> = Vec::new();
    let mut reference = |what: &str, attr: &str, url: &str| {
        if attr.starts_with('/') || attr.contains(':') {
            out.push(format!("{what} {attr}: not a relative link"));
        }
        match url_path(url).map(|p| p.canonicalize()) {
            Some(Ok(p)) if p.starts_with(&folder) => {}
            Some(Ok(p)) => out.push(format!(
                "{what} {attr}: {} is outside the folder",
                p.display()
            )),
            _ => out.push(format!("{what} {attr}: {url} does not exist")),
        }
    };
    for l in &loaded.seen.links {
        reference("link", &l.href, &l.url);
    }
    for i in &loaded.seen.images {
        reference("image", i.src.as_deref().unwrap_or(""), &i.url);
    }
    for i in &loaded.seen.images {
        let src = i.src.as_deref().unwrap_or("");
        if !i.complete || i.width == 0 {
            out.push(format!(
                "image {src}: did not load (naturalWidth {})",
                i.width
            ));
        }
        if i.alt.as_deref().is_none_or(str::is_empty) {
            out.push(format!("image {src}: no alt text"));
        }
        if i.title.as_deref().is_none_or(str::is_empty) {
            out.push(format!("image {src}: no title"));
        }
    }
    out.extend(loaded.console.iter().map(|l| format!("console: {l}")));
    out
}

/// A small study (40 throws, one numeric sweep, two estimators) with its report and two
/// kept missed throws, as `study --keep-misses 2` leaves them: each one's throw.png
/// (the real figure, of a made-up flight), the first one's throw.gif too (a replay
/// without camera A's frames has none, and the page must not link one).
fn study_with_gallery(root: &Path) -> PathBuf {
    let dir = root.join("study");
    let mut s = spec(40);
    s.sweeps.truncate(1);
    run_study(&s, &opts(2), &dir, &runner(false)).unwrap();
    let missed = first_missed(&dir, 2).unwrap();
    assert_eq!(missed.len(), 2, "the fake study should miss at least twice");
    for (k, (throw, seed, point)) in missed.into_iter().enumerate() {
        let mdir = dir.join(MISSES_DIR).join(miss_dir_name(throw, point));
        std::fs::create_dir_all(&mdir).unwrap();
        write_throw_figure(&mdir, "throw", &made_up_flight(seed)).unwrap();
        if k == 0 {
            std::fs::write(mdir.join("throw.gif"), ONE_PIXEL_GIF).unwrap();
        }
    }
    report(&dir).unwrap();
    dir
}

/// A 1 × 1 GIF.
const ONE_PIXEL_GIF: &[u8] = b"GIF89a\x01\x00\x01\x00\x80\x00\x00\x00\x00\x00\xff\xff\xff!\xf9\x04\x01\x00\x00\x00\x00,\x00\x00\x00\x00\x01\x00\x01\x00\x00\x02\x02D\x01\x00;";

/// A parabola from the thrower to a gate 2 m downrange.
fn made_up_flight(seed: u64) -> ThrowFigure {
    let trajectory_m = (0..=50)
        .map(|k| {
            let t = f64::from(k) * 0.01;
            [4.0 * t, 0.02 * t, 1.0 + 2.0 * t - 4.905 * t * t]
        })
        .collect();
    ThrowFigure {
        title: format!("fake scene, seed {seed}: paper: missed"),
        trajectory_m,
        gate_x_m: 2.0,
        workspace_m: ([-0.1, 0.1], [0.9, 1.1]),
        gantry_m: vec![[0.0, 1.0], [0.01, 1.0]],
        pass_true_m: Some([0.01, 0.98]),
        pass_pred_m: Some([0.02, 0.99]),
        gripper_at_pass_m: Some([0.015, 0.99]),
        tolerance_m: 0.02,
        ..ThrowFigure::default()
    }
}

#[test]
fn the_report_loads_in_chromium_with_every_image_and_link() {
    let root = scratch("report_browser");
    let dir = study_with_gallery(&root);
    let loaded = load_in_chromium(&root, "study/report/index.html");
    let seen = &loaded.seen;
    assert_eq!(seen.error, None, "the harness could not read the report");
    assert_eq!(seen.title, "catchbench study report");
    let found = problems(&loaded, &dir);
    assert!(
        found.is_empty(),
        "the report in {CHROMIUM}:\n{}",
        found.join("\n")
    );

    // Every figure of the report's folder is on the page, and both kept misses.
    let mut pngs: Vec<String> = std::fs::read_dir(dir.join("report"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".png"))
        .collect();
    pngs.sort();
    let mut shown: Vec<String> = seen
        .images
        .iter()
        .filter_map(|i| i.src.clone())
        .filter(|s| !s.starts_with("../"))
        .collect();
    shown.sort();
    assert_eq!(shown, pngs);
    assert!(pngs.len() >= 10, "{pngs:?}");
    let gallery = seen.images.len() - pngs.len();
    assert_eq!(gallery, 2, "the kept misses' throw.png");
    // The summary, throws.csv, study.json, each figure's SVG, each miss's folder and the
    // one GIF.
    assert_eq!(seen.links.len(), 3 + pngs.len() + gallery + 1);
}

/// The checks catch what they look for: a page with a missing image, an image without
/// alt text or title, an absolute link, a link out of the folder, a link to nothing and
/// a console error has each reported.
#[test]
fn a_broken_page_is_caught() {
    let root = scratch("report_browser_broken");
    let folder = root.join("site");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(root.join("outside.txt"), "not in the folder").unwrap();
    std::fs::write(folder.join("ok.gif"), ONE_PIXEL_GIF).unwrap();
    let absolute = folder.join("ok.gif");
    std::fs::write(
        folder.join("index.html"),
        format!(
            "<!DOCTYPE html><html><body>\
             <img src=\"ok.gif\" alt=\"a pixel\" title=\"a pixel\">\
             <img src=\"gone.png\" alt=\"gone\" title=\"gone\">\
             <img src=\"ok.gif\">\
             <a href=\"{}\">absolute</a>\
             <a href=\"../outside.txt\">outside</a>\
             <a href=\"nothing.json\">nothing</a>\
             <script>console.error('broken')</script></body></html>",
            absolute.display()
        ),
    )
    .unwrap();
    let found = problems(&load_in_chromium(&root, "site/index.html"), &folder);
    let expect = [
        "image gone.png: did not load",
        "gone.png does not exist",
        "image ok.gif: no alt text",
        "image ok.gif: no title",
        "ok.gif: not a relative link",
        "outside.txt is outside the folder",
        "nothing.json does not exist",
        "console: ",
    ];
    for e in expect {
        assert!(
            found.iter().any(|f| f.contains(e)),
            "{e:?} not reported; found:\n{}",
            found.join("\n")
        );
    }
    assert_eq!(found.len(), 8, "{}", found.join("\n"));
}
