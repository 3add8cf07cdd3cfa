//! The estimators a study may evaluate, by name: the built-in `paper`, `lsq` and `ekf`,
//! and any `Box<dyn Estimator>` a Rust caller registers (crates/bench/examples/
//! own_estimator.rs adds one).

use std::fmt;

use catchbench_predict::Estimator;
use catchbench_scene::{EstimatorKind, Scene};

use crate::params::estimator_of;

/// Makes an estimator for a resolved scene (each sweep point's scene may differ).
pub type EstimatorFactory = Box<dyn Fn(&Scene) -> Box<dyn Estimator> + Send + Sync>;

/// Estimators by name, in the order registered.
pub struct EstimatorRegistry {
    entries: Vec<(String, EstimatorFactory)>,
}

impl fmt::Debug for EstimatorRegistry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}

impl Default for EstimatorRegistry {
    fn default() -> Self {
        Self::builtin()
    }
}

impl EstimatorRegistry {
    /// The built-in estimators: `paper`, `lsq` and `ekf`, configured from the scene.
    pub fn builtin() -> Self {
        let mut r = EstimatorRegistry {
            entries: Vec::new(),
        };
        for (name, kind) in [
            ("paper", EstimatorKind::Paper),
            ("lsq", EstimatorKind::Lsq),
            ("ekf", EstimatorKind::Ekf),
        ] {
            r.entries.push((
                name.to_owned(),
                Box::new(move |scene: &Scene| estimator_of(scene, kind)),
            ));
        }
        r
    }

    /// Adds (or replaces) the estimator `name`. Its records carry `name`; the factory's
    /// estimator should report the same [`Estimator::name`].
    pub fn register(
        &mut self,
        name: &str,
        factory: impl Fn(&Scene) -> Box<dyn Estimator> + Send + Sync + 'static,
    ) -> &mut Self {
        let factory: EstimatorFactory = Box::new(factory);
        match self.entries.iter_mut().find(|(n, _)| n == name) {
            Some(e) => e.1 = factory,
            None => self.entries.push((name.to_owned(), factory)),
        }
        self
    }

    /// The names, in the order registered.
    pub fn names(&self) -> Vec<&str> {
        self.entries.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// Whether `name` is registered.
    pub fn contains(&self, name: &str) -> bool {
        self.entries.iter().any(|(n, _)| n == name)
    }

    /// The estimators `names` for `scene`, in that order; the error names the first
    /// unknown one (listing the known), or one whose [`Estimator::name`] is not the name
    /// it was registered under (its records would not be the study's).
    pub fn make(&self, names: &[String], scene: &Scene) -> Result<Vec<Box<dyn Estimator>>, String> {
        names.iter().map(|n| self.make_one(n, scene)).collect()
    }

    fn make_one(&self, name: &str, scene: &Scene) -> Result<Box<dyn Estimator>, String> {
        let (_, factory) = self
            .entries
            .iter()
            .find(|(e, _)| e == name)
            .ok_or_else(|| {
                format!(
                    "unknown estimator `{name}` (known: {})",
                    self.names().join(", ")
                )
            })?;
        let est = factory(scene);
        if est.name() == name {
            Ok(est)
        } else {
            Err(format!(
                "the estimator registered as `{name}` calls itself `{}`",
                est.name()
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use catchbench_camera::Camera;
    use catchbench_predict::{Measurements, PredictError, Prediction};

    use super::*;

    /// An estimator that never predicts.
    struct Never;

    impl Estimator for Never {
        fn name(&self) -> &'static str {
            "never"
        }
        fn predict(&self, _: &Camera, _: &Measurements) -> Result<Prediction, PredictError> {
            Err(PredictError::NoSpeed)
        }
    }

    /// The registry makes the built-ins under their names, in the order asked for, and a
    /// registered estimator beside them; an unknown name is an error listing the known,
    /// and so is an estimator registered under another name than its own.
    #[test]
    fn names_make_their_estimators() {
        let scene = catchbench_scene::load_scene(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../scenes/paper-device-a.toml"),
            &[],
        )
        .unwrap();
        let mut r = EstimatorRegistry::builtin();
        r.register("never", |_: &Scene| Box::new(Never));
        assert_eq!(r.names(), ["paper", "lsq", "ekf", "never"]);
        let names: Vec<String> = ["ekf", "paper", "never"].map(String::from).to_vec();
        let made: Vec<&str> = r
            .make(&names, &scene)
            .unwrap()
            .iter()
            .map(|e| e.name())
            .collect();
        assert_eq!(made, ["ekf", "paper", "never"]);
        let e = r.make(&["nope".to_owned()], &scene).err().unwrap();
        assert!(
            e.contains("`nope`") && e.contains("paper, lsq, ekf, never"),
            "{e}"
        );
        r.register("alias", |_: &Scene| Box::new(Never));
        let e = r.make(&["alias".to_owned()], &scene).err().unwrap();
        assert!(e.contains("`alias` calls itself `never`"), "{e}");
    }
}
