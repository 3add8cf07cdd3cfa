//! Section V's measurement of a throw (`[observer]`): a second camera photographs the
//! gate plane every `frame_interval_s`, and on the picture nearest the ball's crossing
//! the ball's centre and the disc on the gantry are clicked by hand and mapped to the
//! plane through the camera's calibration against the gantry's traverse. The error the
//! paper reports is the disc minus the ball so measured: the estimator's error plus the
//! gantry's registration, the picture's timing (the ball up to half a frame interval
//! from the plane, seen where its ray meets the plane: the perspective error) and the
//! clicks. With `ball_stops_at_disc`, a ball that hits the disc stays at the plane and
//! the first picture after the crossing shows it where it crossed.

use catchbench_camera::{Camera, Point3};
use catchbench_physics::Flight;
use catchbench_scene::Scene;
use catchbench_study::{Stream, stream};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

/// What the observer makes of one throw, the same for every estimator of it (one
/// picture sequence, one click on the ball); each estimator's disc is clicked with the
/// same error. Which picture an estimator's error is measured on depends on its disc
/// only where the ball can stop at it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ObserverPicture {
    /// The picture nearest the crossing, of a ball flying on.
    flying: Shot,
    /// A ball the disc stops; `None` where no ball stops (`ball_stops_at_disc` off).
    stopped: Option<Stopped>,
    /// The click error on the disc, px.
    disc_click_px: [f64; 2],
    /// The gate plane's X, m.
    gate_x_m: f64,
}

/// One picture of the ball: its time, and the ball's centre as clicked, mapped to the
/// gate plane.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Shot {
    t_s: f64,
    ball_m: [f64; 2],
}

/// A ball the disc stops at the plane where it crossed, if it hits it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Stopped {
    /// The first picture after the crossing.
    shot: Shot,
    /// The ball's centre where it crosses the plane, [y, z] m, and when, s.
    crossing_m: [f64; 2],
    crossing_t_s: f64,
    /// How near the disc's centre (in the plane) the ball's centre must cross to hit
    /// it: the disc's radius and the ball's, m.
    reach_m: f64,
}

impl Stopped {
    /// Whether the ball hits a disc at world `disc_m` as it crosses.
    fn hits(&self, disc_m: [f64; 3]) -> bool {
        let dy = self.crossing_m[0] - disc_m[1];
        let dz = self.crossing_m[1] - disc_m[2];
        dy.hypot(dz) < self.reach_m
    }
}

impl ObserverPicture {
    /// The observer's pictures of throw `seed`, or `None` without an observer or
    /// without a crossing. Every value is drawn whether used or not (its own stream).
    pub fn take(scene: &Scene, flight: &Flight, seed: u64) -> Option<(Self, Camera)> {
        let cam = catchbench_scene::observer_camera(scene)?;
        let o = scene.observer?;
        let mut rng = stream(seed, Stream::Observer);
        let phase = rng.random::<f64>() * o.frame_interval_s;
        let click = |rng: &mut rand_chacha::ChaCha8Rng| {
            let x: f64 = StandardNormal.sample(rng);
            let y: f64 = StandardNormal.sample(rng);
            [x * o.click_sd_px, y * o.click_sd_px]
        };
        let ball_click = click(&mut rng);
        let disc_click_px = click(&mut rng);
        let crossing = flight.gate()?;
        let gate_x = scene.gate.x_m;
        let frames = (crossing.t_s - phase) / o.frame_interval_s;
        let t_nearest = phase + frames.round() * o.frame_interval_s;
        let ball = flight.state_at(t_nearest).position_m;
        let flying = Shot {
            t_s: t_nearest,
            ball_m: clicked_on_plane(&cam, gate_x, ball, ball_click)?,
        };
        let p = crossing.position_m;
        let stopped = if o.ball_stops_at_disc {
            let shot = Shot {
                t_s: phase + frames.ceil() * o.frame_interval_s,
                ball_m: clicked_on_plane(&cam, gate_x, p, ball_click)?,
            };
            Some(Stopped {
                shot,
                crossing_m: [p[1], p[2]],
                crossing_t_s: crossing.t_s,
                reach_m: scene.gantry.gripper_radius_m + flight.object_radius_m(),
            })
        } else {
            None
        };
        Some((
            Self {
                flying,
                stopped,
                disc_click_px,
                gate_x_m: gate_x,
            },
            cam,
        ))
    }

    /// The measured error of a disc (the gripper) at world `disc_at(t)` at time `t`: the
    /// disc as clicked minus the ball as clicked, [y, z] m, on the picture that shows
    /// the ball (stopped at the plane if it hit the disc, else the one nearest the
    /// crossing).
    pub fn error_of(&self, cam: &Camera, disc_at: impl Fn(f64) -> [f64; 3]) -> Option<[f64; 2]> {
        let shot = match self.stopped {
            Some(s) if s.hits(disc_at(s.crossing_t_s)) => s.shot,
            _ => self.flying,
        };
        let disc = clicked_on_plane(cam, self.gate_x_m, disc_at(shot.t_s), self.disc_click_px)?;
        Some([disc[0] - shot.ball_m[0], disc[1] - shot.ball_m[1]])
    }
}

/// Where the observer's ray through the pixel of `p` (plus the click error) meets the
/// gate plane x = `gate_x`, [y, z] m.
fn clicked_on_plane(
    cam: &Camera,
    gate_x: f64,
    p: [f64; 3],
    click_px: [f64; 2],
) -> Option<[f64; 2]> {
    let uv = cam.project(&Point3::from(p)).ok()?;
    let ray = cam.pixel_to_ray(uv[0] + click_px[0], uv[1] + click_px[1]);
    let dir = ray.dir.into_inner();
    if dir.x.abs() < 1e-12 {
        return None;
    }
    let t = (gate_x - ray.origin.x) / dir.x;
    (t > 0.0).then(|| [ray.origin.y + t * dir.y, ray.origin.z + t * dir.z])
}

#[cfg(test)]
mod tests {
    use super::*;
    use catchbench_camera::{Intrinsics, Pose};

    /// A camera 1.5 m behind the plane x = 3 m, looking along -X at (3, 0, 1).
    fn camera() -> Camera {
        Camera {
            intrinsics: Intrinsics::ueye(0.008),
            pose: Pose {
                position_m: [4.5, 0.0, 1.0],
                yaw_rad: std::f64::consts::PI,
                pitch_rad: 0.0,
                roll_rad: 0.0,
            },
        }
    }

    #[test]
    fn a_point_is_seen_where_its_ray_meets_the_plane() {
        let cam = camera();
        // On the plane: itself.
        let on = clicked_on_plane(&cam, 3.0, [3.0, 0.12, 0.93], [0.0, 0.0]).unwrap();
        assert!(
            (on[0] - 0.12).abs() < 1e-9 && (on[1] - 0.93).abs() < 1e-9,
            "{on:?}"
        );
        // 50 mm in front of it: scaled towards the camera's axis by (x_c - gate) / (x_c - x).
        let off = clicked_on_plane(&cam, 3.0, [2.95, 0.12, 0.93], [0.0, 0.0]).unwrap();
        let k = 1.5 / 1.55;
        assert!((off[0] - 0.12 * k).abs() < 1e-9, "{off:?}");
        assert!((off[1] - (1.0 + (0.93 - 1.0) * k)).abs() < 1e-9, "{off:?}");
        // A click 1 px off moves the point by the pixel's footprint at 1.5 m.
        let px = clicked_on_plane(&cam, 3.0, [3.0, 0.0, 1.0], [1.0, 0.0]).unwrap();
        let foot = 1.5 * 6.0e-6 / 0.008;
        assert!((px[0].abs() - foot).abs() < 1e-6, "{px:?}");
    }
}
