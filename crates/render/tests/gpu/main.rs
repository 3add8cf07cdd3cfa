//! GPU tests of the renderer, headless on whatever adapter `CATCHBENCH_WGPU_BACKEND`
//! picks (lavapipe in CI). A missing adapter fails every test with the fix in the message.
//!
//! One test binary (modules below) so the wgpu-heavy link happens once.

mod batch;
mod common;
mod determinism;
mod golden;
mod noise;
mod projection;
