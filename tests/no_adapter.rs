//! No GPU adapter at all: with every Vulkan ICD and every EGL vendor hidden
//! from the loaders (environment variables pointing at an empty folder, in a spawned
//! process), `auto` finds neither backend; the commands that render exit 3 with a
//! message naming what to install for either, and never hang or panic.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

fn hidden_drivers(args: &[&str]) -> Output {
    let empty = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no_drivers");
    std::fs::create_dir_all(&empty).unwrap();
    let none = empty.join("none.json");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .args(args)
        .arg(&scene)
        // Vulkan loader: no ICD manifests, no implicit layers.
        .env("VK_ICD_FILENAMES", &none)
        .env("VK_DRIVER_FILES", &none)
        .env("VK_LAYER_PATH", &empty)
        // GLVND's EGL: no vendor libraries; Mesa: no DRI drivers.
        .env("__EGL_VENDOR_LIBRARY_FILENAMES", &none)
        .env("__EGL_VENDOR_LIBRARY_DIRS", &empty)
        .env("LIBGL_DRIVERS_PATH", &empty)
        .env("CATCHBENCH_WGPU_BACKEND", "auto")
        .env("NODEVICE_SELECT", "1")
        .output()
        .unwrap()
}

fn assert_no_adapter(o: &Output) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    for fix in ["mesa-vulkan-drivers", "libgl1-mesa-dri", "libegl1"] {
        assert!(
            stderr.contains(fix),
            "the message must name {fix}: {stderr}"
        );
    }
    assert!(
        stderr.contains("neither a Vulkan nor an OpenGL driver"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn throw_without_any_adapter_exits_3_naming_the_packages() {
    assert_no_adapter(&hidden_drivers(&["throw"]));
}

#[test]
fn study_without_any_adapter_exits_3_and_writes_nothing() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no_adapter_study");
    let _ = std::fs::remove_dir_all(&out);
    let out_s = out.display().to_string();
    assert_no_adapter(&hidden_drivers(&[
        "study", "--throws", "2", "--out", &out_s,
    ]));
    assert!(!out.join("throws.csv").exists());
}
