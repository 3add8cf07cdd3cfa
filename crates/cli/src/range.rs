//! `catchbench range`: the range experiment (Section II), N throws through the gate and
//! no catching.

use std::path::PathBuf;

use catchbench_render::{GpuContext, Renderer};
use clap::Args;

use crate::common::{CacheArgs, Failure, SceneArgs, backend, bad_flag, load};

/// `catchbench range`'s flags.
#[derive(Args, Debug)]
pub(crate) struct RangeArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Throws.
    #[arg(long)]
    throws: u64,
    /// Seed; throw i is physically throw i of a study with the same seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Directory for passages.csv, range.json and range.png/svg.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also measure each passage the paper's way: camera B triggers camera A, whose
    /// calibrated ray meets the gate plane (extra columns in passages.csv, the
    /// measurement's error in range.json).
    #[arg(long)]
    observe: bool,
    /// wgpu backend (with --observe): auto, vulkan or gl.
    #[arg(long)]
    backend: Option<String>,
    #[command(flatten)]
    cache: CacheArgs,
}

/// Runs `catchbench range`.
pub(crate) fn run(args: RangeArgs) -> Result<(), Failure> {
    args.cache.configure();
    let RangeArgs {
        scene,
        throws,
        seed,
        out,
        observe,
        backend: backend_flag,
        ..
    } = args;
    if throws == 0 {
        return Err(bad_flag("--throws", "must be at least 1"));
    }
    let s = load(&scene)?;
    if observe && s.cameras.b.is_none() {
        return Err(bad_flag(
            "--observe",
            format!("{} has no [cameras.b]", scene.scene.display()),
        ));
    }
    if observe && !s.object.kind.is_sphere() {
        return Err(bad_flag(
            "--observe",
            format!(
                "the renderer and the tracker handle spheres only, not a {:?}",
                s.object.kind
            ),
        ));
    }
    let mut renderer = if observe {
        let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
        Some(Renderer::new(&ctx, &catchbench_bench::render_geometry(&s))?)
    } else {
        None
    };
    let started = std::time::Instant::now();
    let (passages, summary) =
        catchbench_bench::range_experiment(&s, throws, seed, renderer.as_mut())?;
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{}: {} passages ({} lost); mean (y, z) = ({:.1}, {:.1}) mm; range_y {:.1} mm, range_z {:.1} mm (eq. 1); {:.0} throws/s",
        s.name,
        summary.throws,
        summary.lost,
        1e3 * summary.mean_y_m,
        1e3 * summary.mean_z_m,
        1e3 * summary.range_y_m,
        1e3 * summary.range_z_m,
        throws as f64 / secs.max(1e-9)
    );
    if let Some(m) = &summary.measurement {
        println!(
            "measured (B's trigger, A's shot): {} of {} triggered, {} measured; error y {:+.1} +- {:.1} mm, z {:+.1} +- {:.1} mm; trigger {:+.2} +- {:.2} ms after the crossing; B's crossing time {:+.3} +- {:.3} ms",
            m.triggered,
            summary.throws,
            m.measured,
            1e3 * m.err_y_m.mean,
            1e3 * m.err_y_m.sd,
            1e3 * m.err_z_m.mean,
            1e3 * m.err_z_m.sd,
            1e3 * m.trigger_delay_s.mean,
            1e3 * m.trigger_delay_s.sd,
            1e3 * m.err_t_pass_s.mean,
            1e3 * m.err_t_pass_s.sd
        );
    }
    if let Some(dir) = out {
        catchbench_bench::write_range(&dir, &s, &passages, &summary)?;
        eprintln!("wrote {}", dir.display());
    }
    Ok(())
}
