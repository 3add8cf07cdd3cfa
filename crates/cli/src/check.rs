//! `catchbench check`: validate a scene and print its resolved values.

use clap::Args;

use crate::common::{Failure, SceneArgs, load};

/// `catchbench check`'s flags.
#[derive(Args, Debug)]
pub(crate) struct CheckArgs {
    #[command(flatten)]
    scene: SceneArgs,
}

/// Runs `catchbench check`.
pub(crate) fn run(args: CheckArgs) -> Result<(), Failure> {
    let CheckArgs { scene } = args;
    let s = load(&scene)?;
    catchbench_bench::dry_run(&s).map_err(|e| Failure {
        status: 2,
        error: anyhow::anyhow!(
            "{}: every value is in range, but {e}",
            scene.scene.display()
        ),
    })?;
    print!("{}", s.to_toml()?);
    eprintln!("{}: ok", scene.scene.display());
    Ok(())
}
