//! GPU tests of the renderer, headless on whatever adapter `CATCHBENCH_WGPU_BACKEND`
//! picks (lavapipe in CI). A missing adapter fails every test with the fix in the message.
//!
//! One test binary (modules below) so the wgpu-heavy link happens once.

// Test helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod batch;
mod cache;
mod common;
mod determinism;
mod golden;
mod gripper;
mod noise;
mod projection;
mod swept;
