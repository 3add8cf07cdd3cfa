//! The robustness table of docs/tracker-vs-hough.md: detection rate and centre error of
//! our tracker (defaults) and of the paper's pipeline as printed, whole frame, radius
//! hint only, on synthetic frames of each case of `tests/common/robust.rs`.
//! Run: `cargo run --release -p catchbench-vision --example robustness [-- N]`.

#![allow(clippy::unwrap_used)] // a tool: panic on bad input

#[path = "../tests/common/robust.rs"]
mod robust;

fn main() {
    let n: u64 = std::env::args().nth(1).map_or(200, |s| s.parse().unwrap());
    println!(
        "| case ({n} frames each) | ours: detected | ours: RMS / max (px) | paper: detected | paper: RMS / max (px) |"
    );
    println!("|---|---|---|---|---|");
    for case in robust::CASES {
        let (o, p) = (
            robust::score(robust::ours(), case, n),
            robust::score(robust::paper(), case, n),
        );
        let cell = |s: &robust::Score| {
            let far = if s.far > 0 {
                format!(" ({} > {} px off)", s.far, robust::FAR_PX)
            } else {
                String::new()
            };
            (
                format!("{}/{}{far}", s.detected, s.n),
                format!("{:.3} / {:.2}", s.rms_px, s.max_px),
            )
        };
        let ((od, oe), (pd, pe)) = (cell(&o), cell(&p));
        println!("| {case:?} | {od} | {oe} | {pd} | {pe} |");
    }
}
