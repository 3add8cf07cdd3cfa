//! From the scene and the flight to the renderer's parameters (the tracker's and the estimators' are
//! `catchbench_recorded::params`).

use catchbench_physics::Flight;
use catchbench_render::{
    BallExposure, BallMotion, BallSample, BoxPrim, Disc, Lighting, PlaneMaterial, SceneGeometry,
    SensorModel,
};
use catchbench_scene::{BlurSpec, Scene, SensorSpec};

/// The static geometry the cameras see: floor, wall, device housing, portal frame.
pub fn render_geometry(scene: &Scene) -> SceneGeometry {
    let st = &scene.stage;
    let w = scene.launcher.release_point_m;
    let he = st.device_half_extents_m;
    let mut boxes = Vec::new();
    // The device's housing ends just behind the release point, below the ball.
    boxes.push(BoxPrim {
        center_m: [
            w[0] - he[0] - scene.object.radius_m,
            w[1],
            w[2] - scene.object.radius_m - he[2] + he[2] * 0.5,
        ],
        half_extents_m: he,
        albedo: 0.25,
    });
    // Its stand, down to the floor.
    let stand_top = w[2] - scene.object.radius_m - he[2];
    if stand_top > st.floor_z_m {
        boxes.push(BoxPrim {
            center_m: [
                w[0] - he[0] - scene.object.radius_m,
                w[1],
                0.5 * (stand_top + st.floor_z_m),
            ],
            half_extents_m: [0.03, 0.03, 0.5 * (stand_top - st.floor_z_m)],
            albedo: 0.2,
        });
    }
    // The portal: four beams around the opening, in the gate plane.
    let [cy, cz] = scene.gantry.center_m;
    let [oy, oz] = st.portal_opening_m;
    let b = st.portal_beam_m;
    let x = scene.gate.x_m;
    let depth = 0.5 * b;
    let beam_albedo = 0.55;
    boxes.push(BoxPrim {
        center_m: [x, cy, cz + 0.5 * oz + 0.5 * b],
        half_extents_m: [depth, 0.5 * oy + b, 0.5 * b],
        albedo: beam_albedo,
    });
    let bottom = cz - 0.5 * oz - 0.5 * b;
    if bottom - 0.5 * b > st.floor_z_m {
        boxes.push(BoxPrim {
            center_m: [x, cy, bottom],
            half_extents_m: [depth, 0.5 * oy + b, 0.5 * b],
            albedo: beam_albedo,
        });
    }
    let post_top = cz + 0.5 * oz + b;
    for side in [-1.0, 1.0] {
        boxes.push(BoxPrim {
            center_m: [
                x,
                cy + side * (0.5 * oy + 0.5 * b),
                0.5 * (post_top + st.floor_z_m),
            ],
            half_extents_m: [depth, 0.5 * b, 0.5 * (post_top - st.floor_z_m)],
            albedo: beam_albedo,
        });
    }
    let defaults = SceneGeometry::default();
    SceneGeometry {
        floor_z_m: Some(st.floor_z_m),
        floor: PlaneMaterial {
            albedo: st.floor_albedo as f32,
            ..defaults.floor
        },
        back_wall_x_m: Some(st.back_wall_x_m),
        wall: PlaneMaterial {
            albedo: st.wall_albedo as f32,
            ..defaults.wall
        },
        boxes,
        gripper: gripper_disc(scene),
        lighting: Lighting {
            key_direction: st.key_light_direction,
            key_radiance: st.key_radiance as f32,
            ambient_radiance: st.ambient_radiance as f32,
            ..defaults.lighting
        },
        ..defaults
    }
}

/// The gripper disc as the cameras see it: the scene's radius, 1 cm thick.
pub fn gripper_disc(scene: &Scene) -> Disc {
    Disc {
        radius_m: scene.gantry.gripper_radius_m,
        thickness_m: 0.01,
        albedo: 0.15,
    }
}

/// The renderer's sensor model from the scene's.
pub fn sensor_model(s: &SensorSpec) -> SensorModel {
    SensorModel {
        exposure_s: s.exposure_s,
        full_well_e: s.full_well_e,
        read_noise_e: s.read_noise_e,
        gain_dn_per_e: s.gain_dn_per_e,
        black_level_dn: s.black_level_dn,
        radiance_scale: s.radiance_scale_e_per_s,
        vignetting: s.vignetting,
        noise: s.noise,
    }
}

/// The ball over the exposure of a frame at `t_mid_s` by the sensor `s`: swept from its
/// state at `t_mid_s`, or its poses at the midpoints of `blur_samples` equal
/// sub-intervals of the exposure, as `s.blur` says.
pub fn ball_exposure(flight: &Flight, t_mid_s: f64, s: &SensorSpec) -> BallExposure {
    match s.blur {
        BlurSpec::Swept => {
            let state = flight.state_at(t_mid_s);
            BallExposure::Swept(BallMotion {
                pose: BallSample {
                    center_m: state.position_m,
                    rotation_xyzw: state.rotation_xyzw,
                    radius_m: flight.object_radius_m(),
                },
                velocity_m_s: state.velocity_m_s,
                angular_velocity_rad_s: state.angvel_rad_s,
            })
        }
        BlurSpec::Sampled => {
            BallExposure::Sampled(ball_samples(flight, t_mid_s, s.exposure_s, s.blur_samples))
        }
    }
}

/// The ball's poses at the midpoints of `n` equal sub-intervals of the exposure.
fn ball_samples(flight: &Flight, t_mid_s: f64, exposure_s: f64, n: u32) -> Vec<BallSample> {
    let n = n.max(1);
    (0..n)
        .map(|j| {
            // Midpoints of n equal sub-intervals of the exposure.
            let t = t_mid_s + exposure_s * ((f64::from(j) + 0.5) / f64::from(n) - 0.5);
            let s = flight.state_at(t);
            BallSample {
                center_m: s.position_m,
                rotation_xyzw: s.rotation_xyzw,
                radius_m: flight.object_radius_m(),
            }
        })
        .collect()
}
