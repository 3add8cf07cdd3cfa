//! From the scene to the tracker's and the estimators' own parameters: the one place
//! each is built, for the simulated loop and for recorded data alike.

use catchbench_predict::{
    EkfEstimator, EkfParams, Estimator, FlightModel, Geometry, LsqEstimator, LsqParams,
    PaperEstimator, PaperParams,
};
use catchbench_scene::{EstimatorKind, RefineSpec, Scene, VoteSpec};
use catchbench_vision::{Refine, TrackerParams, VoteMode};

/// The tracker's parameters from the scene's.
pub fn tracker_params(scene: &Scene) -> TrackerParams {
    let t = &scene.tracker;
    TrackerParams {
        motion_threshold_dn: t.motion_threshold_dn,
        sample_fraction: t.sample_fraction,
        vote: match t.vote {
            VoteSpec::OneSided => VoteMode::OneSided,
            VoteSpec::TwoSided => VoteMode::TwoSided,
        },
        refine: match t.refine {
            RefineSpec::None => Refine::None,
            RefineSpec::Parabolic => Refine::Parabolic,
            RefineSpec::CircleFit => Refine::CircleFit,
        },
        roi_half_size_px: t.roi_half_size_px,
        min_confidence: t.min_confidence,
        ..TrackerParams::default()
    }
}

/// What every estimator knows of the scene's set-up: the predictor's own model of the
/// object and the air, the release point, the gripper plane and the barriers.
pub fn predictor_geometry(scene: &Scene) -> Geometry {
    let p = &scene.predictor;
    Geometry {
        model: FlightModel {
            mass_kg: scene.object.mass_kg,
            drag_coefficient: p.drag_coefficient,
            air_density_kg_m3: p.air_density_kg_m3,
            frontal_area_m2: scene.object.frontal_area_m2(),
            gravity_m_s2: scene.world.gravity_m_s2,
        },
        rk4_step_s: p.rk4_step_s,
        launch_point_m: scene.launcher.release_point_m,
        gripper_plane_x_m: scene.gate.x_m,
        object_radius_m: scene.object.radius_m,
        barrier_first_m: scene.barriers.first_after_release_m,
        barrier_spacing_m: scene.barriers.spacing_m,
        ..Geometry::default()
    }
}

/// The paper's estimator configured from the scene (the predictor's own model).
pub fn paper_estimator(scene: &Scene) -> PaperEstimator {
    PaperEstimator::new(PaperParams {
        geometry: predictor_geometry(scene),
        ..PaperParams::default()
    })
}

/// The estimator `kind` for `scene`, with the predictor's nominal model.
pub fn estimator_of(scene: &Scene, kind: EstimatorKind) -> Box<dyn Estimator> {
    match kind {
        EstimatorKind::Paper => Box::new(paper_estimator(scene)),
        EstimatorKind::Lsq => Box::new(LsqEstimator::new(LsqParams {
            geometry: predictor_geometry(scene),
            ..LsqParams::default()
        })),
        EstimatorKind::Ekf => Box::new(EkfEstimator::new(ekf_params(scene))),
    }
}

/// The `ekf` estimator's parameters for `scene` (the predictor's nominal model).
pub fn ekf_params(scene: &Scene) -> EkfParams {
    EkfParams {
        geometry: predictor_geometry(scene),
        ..EkfParams::default()
    }
}
