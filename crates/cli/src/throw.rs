//! `catchbench throw`: run one closed-loop throw.

use std::path::PathBuf;

use anyhow::Context as _;
use catchbench_bench::{ThrowOptions, run_throw, write_outputs, write_throw_views};
use catchbench_render::{GpuContext, Renderer};
use clap::Args;

use crate::common::{CacheArgs, Failure, SceneArgs, backend, load, needs_rerun, provenance};

/// `catchbench throw`'s flags.
#[derive(Args, Debug)]
pub(crate) struct ThrowArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Seed of the throw.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Directory for throw.json, trajectory.csv, observations.csv, gantry.csv,
    /// throw.png/svg (the flight from above and from the side, the gate plane) and
    /// throw.gif (camera A's annotated frames, 10x slow motion).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the rendered frames as PNG (needs --out).
    #[arg(long)]
    frames: bool,
    /// Write a Rerun recording of the throw (the flight, true and estimated, the
    /// gantry, camera A's and B's frames with the detections, the prediction over
    /// time with its 1-sigma band, the verdict). Needs the cargo feature `rerun`.
    #[arg(long, value_name = "FILE.rrd")]
    rerun: Option<PathBuf>,
    /// wgpu backend: auto, vulkan or gl (default: $CATCHBENCH_WGPU_BACKEND or auto).
    #[arg(long)]
    backend: Option<String>,
    #[command(flatten)]
    cache: CacheArgs,
}

/// Runs `catchbench throw`.
pub(crate) fn run(args: ThrowArgs) -> Result<(), Failure> {
    args.cache.configure();
    let ThrowArgs {
        scene,
        seed,
        out,
        frames,
        rerun,
        backend: backend_flag,
        ..
    } = args;
    if rerun.is_some() {
        needs_rerun("--rerun")?;
    }
    let s = load(&scene)?;
    if frames && out.is_none() {
        return Err(Failure {
            status: 2,
            error: anyhow::anyhow!("--frames needs --out DIR"),
        });
    }
    let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
    let mut renderer = Renderer::new(&ctx, &catchbench_bench::render_geometry(&s))?;
    // throw.gif needs the frames whenever there is an --out.
    let mut outcome = run_throw(
        &s,
        seed,
        &mut renderer,
        ThrowOptions {
            keep_frames: out.is_some() || rerun.is_some(),
            // Without --out only the tracker's windows are rendered: the same
            // records and detections (the window is an exact crop), much sooner;
            // throw.gif, --frames and the Rerun recording want whole frames.
            render_roi: out.is_none() && rerun.is_none(),
            ..ThrowOptions::default()
        },
    )?;
    let r = outcome
        .record()
        .ok_or_else(|| anyhow::anyhow!("the throw produced no record"))?;
    let mm = |v: Option<f64>| v.map_or_else(|| "n/a".to_owned(), |x| format!("{:+.1} mm", x * 1e3));
    let verdict = if r.caught {
        "CAUGHT".to_owned()
    } else {
        format!(
            "MISSED ({})",
            r.miss_reason.map_or("unknown", |m| m.as_str())
        )
    };
    println!(
        "{} seed {}: {verdict}; prediction error y {}, z {}; {} of {} frames detected",
        s.name,
        seed,
        mm(r.err_y_m),
        mm(r.err_z_m),
        r.frames_detected,
        r.frames_rendered
    );
    #[cfg(feature = "rerun")]
    if let Some(path) = &rerun {
        catchbench_bench::write_rerun(path, &s, &outcome, &ctx)
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(dir) = out {
        write_throw_views(&outcome, &s, &dir)
            .with_context(|| format!("writing {}", dir.display()))?;
        if !frames {
            outcome.frames.clear();
            outcome.background = None;
        }
        write_outputs(&outcome, &dir, &provenance(&ctx))
            .with_context(|| format!("writing {}", dir.display()))?;
        eprintln!("wrote {}", dir.display());
    }
    Ok(())
}
