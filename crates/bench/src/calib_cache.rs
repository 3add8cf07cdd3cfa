//! The on-disk cache of camera A's checkerboard calibration.
//!
//! Calibrating from 21 rendered views takes about 15 s on a CPU-only machine, and every
//! `throw`, `study`, `range` and `budget` process needs it before its first throw. The
//! result depends only on the calibration-relevant scene values (camera A's intrinsics,
//! pose and sensor, the stage, the gate and the gantry's centre: the `key`) and on the
//! build that computed it. It is kept in one small TOML file per key:
//!
//! ```toml
//! format = 1
//! key = "..."        # the calibration-relevant scene values, exactly (Debug of f64)
//! build = "..."      # the executable's content hash: any rebuild is another build
//! checksum = "..."   # FNV-1a of format, key, build and the camera's TOML text
//! [camera]
//! ...
//! ```
//!
//! A file that does not parse, has another format, key or build, or whose checksum does
//! not match is reported on stderr, ignored and rewritten: a cache is never trusted.
//! Files are written to a temporary name and renamed, so a killed process leaves either
//! the old file or the new one.
//!
//! The directory is `--cache-dir DIR`, else `$CATCHBENCH_CACHE`, else
//! `$XDG_CACHE_HOME/catchbench`, else `~/.cache/catchbench`; `--no-cache` neither reads
//! nor writes it.

use std::path::{Path, PathBuf};
use std::sync::{OnceLock, RwLock};

use catchbench_camera::Camera;
use serde::{Deserialize, Serialize};

/// The version of the cache file's layout.
const FORMAT: u32 = 1;
/// Environment variable naming the cache directory.
pub const CACHE_ENV: &str = "CATCHBENCH_CACHE";

/// Where (and whether) calibrations are cached on disk.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum CacheConfig {
    /// `$CATCHBENCH_CACHE`, else `$XDG_CACHE_HOME/catchbench`, else `~/.cache/catchbench`.
    #[default]
    UserDefault,
    /// This directory.
    Dir(PathBuf),
    /// No disk cache: calibrate in every process.
    Off,
}

static CONFIG: OnceLock<RwLock<CacheConfig>> = OnceLock::new();

fn config_lock() -> &'static RwLock<CacheConfig> {
    CONFIG.get_or_init(|| RwLock::new(CacheConfig::default()))
}

/// Sets where this process caches calibrations (the CLI's `--cache-dir`, `--no-cache`).
pub fn configure_calibration_cache(config: CacheConfig) {
    if let Ok(mut c) = config_lock().write() {
        *c = config;
    }
}

/// The cache directory this process uses, if any.
pub fn calibration_cache_dir() -> Option<PathBuf> {
    let config = config_lock()
        .read()
        .map(|c| c.clone())
        .unwrap_or(CacheConfig::Off);
    let env = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    match config {
        CacheConfig::Off => None,
        CacheConfig::Dir(d) => Some(d),
        CacheConfig::UserDefault => env(CACHE_ENV)
            .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("catchbench")))
            .or_else(|| env("HOME").map(|d| d.join(".cache").join("catchbench"))),
    }
}

/// FNV-1a, 64 bit: a stable hash (the standard library's may change between releases).
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// The file whose bytes identify the build, where it is not the running executable
/// ([`identify_build_by`]).
static BUILD_FILE: OnceLock<PathBuf> = OnceLock::new();

/// Identifies this build by `file`'s bytes instead of the running executable's: for a
/// library loaded into another program (the Python extension module in the Python
/// interpreter), whose own file is what a rebuild changes. Only the first call counts,
/// and only before the first calibration is looked up.
pub fn identify_build_by(file: PathBuf) {
    let _ = BUILD_FILE.set(file);
}

/// The build's identity: the content hash of the running executable (or of the file
/// [`identify_build_by`] named), so that any rebuild (another commit, or a local edit) is
/// another build. Read once per process.
fn build_id() -> &'static str {
    static ID: OnceLock<String> = OnceLock::new();
    ID.get_or_init(|| {
        let exe = match BUILD_FILE.get() {
            Some(file) => std::fs::read(file),
            None => std::env::current_exe().and_then(std::fs::read),
        };
        match exe {
            Ok(bytes) => format!(
                "{}-{:016x}",
                env!("CARGO_PKG_VERSION"),
                fnv1a(&bytes, FNV_OFFSET)
            ),
            // Without its own bytes the build cannot be told apart: never match a file.
            Err(e) => format!("unknown ({e})"),
        }
    })
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CacheFile {
    format: u32,
    key: String,
    build: String,
    checksum: String,
    camera: Camera,
}

fn checksum(format: u32, key: &str, build: &str, camera: &Camera) -> Result<String, String> {
    let text = toml::to_string(camera).map_err(|e| e.to_string())?;
    let mut h = FNV_OFFSET;
    for part in [format.to_string().as_str(), key, build, text.as_str()] {
        h = fnv1a(part.as_bytes(), h);
        h = fnv1a(&[0], h);
    }
    Ok(format!("{h:016x}"))
}

/// The file that holds the calibration for `key` under this build.
fn file_for(dir: &Path, key: &str) -> PathBuf {
    let h = fnv1a(build_id().as_bytes(), fnv1a(key.as_bytes(), FNV_OFFSET));
    dir.join(format!("calibration-{h:016x}.toml"))
}

/// Why a cache file was not used.
fn check(text: &str, key: &str) -> Result<Camera, String> {
    let f: CacheFile = toml::from_str(text).map_err(|e| format!("corrupt ({e})"))?;
    if f.format != FORMAT {
        return Err(format!("format {} (this build writes {FORMAT})", f.format));
    }
    if f.build != build_id() {
        return Err(format!("written by another build ({})", f.build));
    }
    if f.key != key {
        return Err("written for other scene values".to_owned());
    }
    if checksum(f.format, &f.key, &f.build, &f.camera)? != f.checksum {
        return Err("its checksum does not match its contents".to_owned());
    }
    Ok(f.camera)
}

/// The cached camera for `key`, if a valid file holds it. A file that exists but is
/// unusable is reported on stderr (it will be rewritten).
pub(crate) fn load(key: &str) -> Option<Camera> {
    let path = file_for(&calibration_cache_dir()?, key);
    let text = match std::fs::read(&path) {
        Ok(bytes) => String::from_utf8(bytes).map_err(|_| "corrupt (not UTF-8)".to_owned()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
        Err(e) => Err(format!("unreadable ({e})")),
    };
    match text.and_then(|t| check(&t, key)) {
        Ok(cam) => Some(cam),
        Err(why) => {
            eprintln!(
                "warning: calibration cache {}: {why}; ignored, calibrating again",
                path.display()
            );
            None
        }
    }
}

/// Writes `camera` as the cached calibration for `key`. Failure only costs the next
/// process a calibration, so it is reported on stderr and otherwise ignored.
pub(crate) fn store(key: &str, camera: &Camera) {
    let Some(dir) = calibration_cache_dir() else {
        return;
    };
    if let Err(e) = try_store(&dir, key, camera) {
        eprintln!(
            "warning: cannot write the calibration cache in {}: {e}",
            dir.display()
        );
    }
}

fn try_store(dir: &Path, key: &str, camera: &Camera) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let build = build_id().to_owned();
    let file = CacheFile {
        format: FORMAT,
        checksum: checksum(FORMAT, key, &build, camera)?,
        key: key.to_owned(),
        build,
        camera: *camera,
    };
    let text = format!(
        "# catchbench: camera A as calibrated from rendered checkerboard views (a cache; \
         safe to delete)\n{}",
        toml::to_string(&file).map_err(|e| e.to_string())?
    );
    let path = file_for(dir, key);
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| e.to_string())?;
    std::fs::rename(&tmp, &path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        e.to_string()
    })
}

#[cfg(test)]
mod tests {
    //! The cache file's checks, without a GPU: a file is used only when it is exactly
    //! what this build wrote for these scene values.
    #![allow(clippy::unwrap_used)]

    use super::*;
    use catchbench_camera::{Intrinsics, Pose};

    fn camera() -> Camera {
        Camera {
            intrinsics: Intrinsics::ueye(0.008),
            pose: Pose {
                position_m: [3.5, 0.1, 1.3],
                yaw_rad: 3.1,
                pitch_rad: 0.05,
                roll_rad: -0.01,
            },
        }
    }

    fn written(key: &str) -> String {
        let dir =
            std::env::temp_dir().join(format!("catchbench-calcache-{}-{key}", std::process::id()));
        try_store(&dir, key, &camera()).unwrap();
        let text = std::fs::read_to_string(file_for(&dir, key)).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        text
    }

    #[test]
    fn a_file_written_for_the_key_is_read_back_exactly() {
        let text = written("k1");
        assert_eq!(check(&text, "k1").unwrap(), camera());
    }

    #[test]
    fn another_key_a_truncation_an_edit_or_another_build_is_refused() {
        let text = written("k2");
        assert!(
            check(&text, "k3")
                .unwrap_err()
                .contains("other scene values")
        );
        let cut = &text[..text.len() / 2];
        assert!(check(cut, "k2").unwrap_err().starts_with("corrupt"));
        // Change one digit of the camera: the checksum no longer matches.
        let at = text.find("focal_length_m = ").unwrap() + "focal_length_m = ".len();
        let mut edited = text.clone();
        edited.replace_range(at..=at, if &text[at..=at] == "9" { "8" } else { "9" });
        assert!(check(&edited, "k2").unwrap_err().contains("checksum"));
        let other = text.replace(build_id(), "0.1.0-0000000000000000");
        assert!(check(&other, "k2").unwrap_err().contains("another build"));
        let old = text.replace("format = 1", "format = 0");
        assert!(check(&old, "k2").unwrap_err().contains("format 0"));
    }

    #[test]
    fn the_file_name_depends_on_the_key() {
        let d = Path::new("/c");
        assert_ne!(file_for(d, "a"), file_for(d, "b"));
        assert_eq!(file_for(d, "a"), file_for(d, "a"));
    }
}
