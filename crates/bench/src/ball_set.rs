//! Which ball of the scene's `[balls]` a throw flies: in turn (study throw i flies ball
//! i mod n, `balls.ball` for one throw) or at random from the throw's own stream. The
//! estimators and the tracker keep the nominal `[object]`; only the world and the
//! cameras see the throw's ball.

use catchbench_scene::{Ball, BallOrder, Scene};
use catchbench_study::{Stream, stream};
use rand::RngExt;

/// The ball throw `seed` of `scene` flies, or `None` without a ball set.
pub(crate) fn ball_of_throw(scene: &Scene, seed: u64) -> Option<Ball> {
    let set = scene.balls.as_ref()?;
    let i = match set.order {
        BallOrder::InTurn => set.ball.unwrap_or(0) as usize,
        BallOrder::Random => {
            let mut rng = stream(seed, Stream::Ball);
            rng.random_range(0..set.len().max(1))
        }
    };
    Some(set.ball(i))
}

/// The ball of study throw `index` under a set thrown in turn: `index mod n`; `None`
/// without such a set. The one place of the rule: the study runner and the replay of
/// kept misses both use it.
pub fn in_turn_ball(scene: &Scene, index: u64) -> Option<u32> {
    let set = scene
        .balls
        .as_ref()
        .filter(|b| b.order == BallOrder::InTurn)?;
    u32::try_from(index % set.len().max(1) as u64).ok()
}

/// `scene` as study throw `index` flies it (its ball of a set thrown in turn).
pub fn scene_of_study_throw(scene: &Scene, index: u64) -> Scene {
    let mut s = scene.clone();
    if let (Some(ball), Some(set)) = (in_turn_ball(scene, index), s.balls.as_mut()) {
        set.ball = Some(ball);
    }
    s
}
