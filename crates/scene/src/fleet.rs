//! Per-installation quantities (`[fleet]`): the values that are off by a fixed amount in
//! one real cell (camera A's pose after calibration, the gantry's registration, the
//! barriers' spacing, a ball set's drag, or any numeric field the scene names), drawn
//! once per installation and applied to the scene like `--set` values, before it is
//! validated.
//!
//! The seed rule, the one place it is written: installation `k` of a fleet with seed `s`
//! draws from ChaCha8 seeded with `s` on stream `k`, a standard normal per element, the
//! fields in the sorted order of their keys and each array in its order. The throws'
//! own seeds play no part, so an installation is the same in every command, study and
//! sweep point; a study's `--installations N` sweeps `installation` over 0..N.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use crate::overrides::Override;
use crate::{FleetSpec, Scene};
use catchbench_camera::{Camera, Intrinsics, Pose};

/// The overrides that make `scene` its installation: one per field of `[fleet]`'s
/// `spread_sd`, its value the scene's plus the drawn error. None when the scene declares
/// no fleet, or is already resolved as this installation.
pub(crate) fn installation_overrides(scene: &Scene) -> Result<Vec<Override>, (String, String)> {
    let Some(fleet) = &scene.fleet else {
        return Ok(Vec::new());
    };
    match fleet.resolved_installation {
        Some(k) if k == scene.installation => return Ok(Vec::new()),
        Some(k) => {
            return Err((
                "installation".to_owned(),
                format!(
                    "this scene was written as installation {k} of its fleet (its values hold \
                     that installation's draws); load the scene it was resolved from to get \
                     installation {}",
                    scene.installation
                ),
            ));
        }
        None => {}
    }
    let table = toml::Value::try_from(scene).map_err(|e| ("fleet".to_owned(), e.to_string()))?;
    let mut rng = installation_rng(fleet, scene.installation);
    let mut out = Vec::with_capacity(fleet.spread_sd.len());
    for (key, spread) in &fleet.spread_sd {
        let field = format!("fleet.spread_sd.\"{key}\"");
        let sds = spread.sds();
        let base = numbers_at(&table, key, sds.len()).map_err(|m| (field.clone(), m))?;
        if base.len() != sds.len() {
            return Err((
                field,
                format!(
                    "`{key}` has {} values, the spread {}: give one SD per element",
                    base.len(),
                    sds.len()
                ),
            ));
        }
        let drawn: Vec<f64> = base
            .iter()
            .zip(&sds)
            .map(|(b, sd)| {
                let n: f64 = StandardNormal.sample(&mut rng);
                b + sd * n
            })
            .collect();
        let value = match spread {
            crate::Spread::Scalar(_) => toml::Value::Float(drawn[0]),
            crate::Spread::Array(_) => {
                toml::Value::Array(drawn.into_iter().map(toml::Value::Float).collect())
            }
        };
        let raw = format!(
            "(installation {} of [fleet] seed {}) {key}={value}",
            scene.installation, fleet.seed
        );
        out.push(Override {
            path: key.clone(),
            value,
            raw,
            origin: None,
        });
    }
    Ok(out)
}

/// The generator of installation `k`'s draws.
fn installation_rng(fleet: &FleetSpec, k: u32) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(fleet.seed);
    rng.set_stream(u64::from(k));
    rng
}

/// The numbers at dotted `key` of the scene's table: a number, an array of numbers, or,
/// for an optional field left unset, `len` zeros.
fn numbers_at(table: &toml::Value, key: &str, len: usize) -> Result<Vec<f64>, String> {
    let mut cur = Some(table);
    for k in key.split('.') {
        cur = cur.and_then(|v| v.get(k));
    }
    let number = |v: &toml::Value| match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let not_numeric = || format!("`{key}` is not a numeric field of the scene");
    match cur {
        None => Ok(vec![0.0; len]),
        Some(toml::Value::Array(a)) => a
            .iter()
            .map(|v| number(v).ok_or_else(not_numeric))
            .collect(),
        Some(v) => number(v).map(|f| vec![f]).ok_or_else(not_numeric),
    }
}

/// How far below a per-installation value its spread may reach and still be a valid
/// draw: a spread with `value - SPREAD_REACH_SD * sd <= 0` on a quantity that must stay
/// positive (a ball's mass, radius or drag) is refused (a normal draw passes 5 SD
/// 3 times in 10 million).
pub const SPREAD_REACH_SD: f64 = 5.0;

/// The problems of the installation's, the ball set's and the observer's values:
/// (dotted field, message), as `validate` gives them.
pub(crate) fn problems(s: &Scene) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut fail = |field: &str, message: String| out.push((field.to_owned(), message));
    fleet_problems(s, &mut fail);
    ball_problems(s, &mut fail);
    observer_problems(s, &mut fail);
    cell_problems(s, &mut fail);
    out
}

fn fleet_problems(s: &Scene, fail: &mut impl FnMut(&str, String)) {
    let Some(f) = &s.fleet else { return };
    for (key, spread) in &f.spread_sd {
        let field = format!("fleet.spread_sd.\"{key}\"");
        if key == "installation" || key.starts_with("fleet") {
            fail(
                &field,
                "the installation and the fleet itself cannot be drawn".to_owned(),
            );
        }
        if spread.sds().is_empty() {
            fail(&field, "give at least one standard deviation".to_owned());
        }
        for sd in spread.sds() {
            if !(sd.is_finite() && sd >= 0.0) {
                fail(
                    &field,
                    format!("a standard deviation must be a finite number >= 0 (got {sd})"),
                );
            }
        }
    }
}

fn ball_problems(s: &Scene, fail: &mut impl FnMut(&str, String)) {
    let Some(b) = &s.balls else { return };
    if !s.object.kind.is_sphere() {
        fail(
            "balls",
            format!(
                "a ball set needs a spherical object, not a {:?}",
                s.object.kind
            ),
        );
    }
    let n = b.mass_kg.len();
    if n == 0 {
        fail(
            "balls.mass_kg",
            "a ball set needs at least one ball".to_owned(),
        );
    }
    for (name, v) in [
        ("radius_m", &b.radius_m),
        ("drag_coefficient", &b.drag_coefficient),
    ] {
        if v.len() != n {
            fail(
                &format!("balls.{name}"),
                format!(
                    "{} values for {n} balls (balls.mass_kg): give one per ball",
                    v.len()
                ),
            );
        }
    }
    let spread = |name: &str| {
        s.fleet
            .as_ref()
            .and_then(|f| f.spread_sd.get(&format!("balls.{name}")))
            .map(crate::Spread::sds)
    };
    for (name, v, lo, hi, unit) in [
        ("mass_kg", &b.mass_kg, 1e-3, 10.0, "kg"),
        ("radius_m", &b.radius_m, 1e-3, 0.5, "m"),
        ("drag_coefficient", &b.drag_coefficient, 0.0, 3.0, ""),
    ] {
        let field = format!("balls.{name}");
        let sds = spread(name).unwrap_or_default();
        for (i, x) in v.iter().enumerate() {
            if !(x.is_finite() && (lo..=hi).contains(x) && *x > 0.0) {
                fail(
                    &field,
                    format!("ball {i}: must lie in ({lo}, {hi}] {unit} (got {x})"),
                );
            }
            let sd = sds.get(i).or(sds.first()).copied().unwrap_or(0.0);
            if x.is_finite() && *x > 0.0 && x - SPREAD_REACH_SD * sd <= 0.0 {
                fail(
                    &format!("fleet.spread_sd.\"balls.{name}\""),
                    format!(
                        "ball {i}: an SD of {sd} reaches non-positive values of {x} within {SPREAD_REACH_SD} SD"
                    ),
                );
            }
        }
    }
    if let Some(k) = b.ball
        && k as usize >= n.max(1)
    {
        fail("balls.ball", format!("ball {k} of a set of {n}"));
    }
}

fn observer_problems(s: &Scene, fail: &mut impl FnMut(&str, String)) {
    let Some(o) = &s.observer else { return };
    let positive = |v: f64| v.is_finite() && v > 0.0;
    for (name, v) in [
        ("frame_interval_s", o.frame_interval_s),
        ("focal_length_m", o.focal_length_m),
        ("pixel_pitch_m", o.pixel_pitch_m),
    ] {
        if !positive(v) {
            fail(
                &format!("observer.{name}"),
                format!("must be > 0 (got {v})"),
            );
        }
    }
    if !(o.click_sd_px.is_finite() && o.click_sd_px >= 0.0) {
        fail(
            "observer.click_sd_px",
            format!("must be >= 0 (got {})", o.click_sd_px),
        );
    }
    if o.width_px == 0 || o.height_px == 0 {
        fail(
            "observer",
            "width_px and height_px must be at least 1".to_owned(),
        );
    }
    if !o.position_m.iter().all(|v| v.is_finite()) {
        fail("observer.position_m", "must be finite".to_owned());
        return;
    }
    let Some(view) = observer_camera(s) else {
        fail(
            "observer.position_m",
            format!(
                "the observer must stand off the gate plane x = {} m to see it",
                s.gate.x_m
            ),
        );
        return;
    };
    let g = &s.gantry;
    for (dy, dz) in [(-0.5, -0.5), (-0.5, 0.5), (0.5, -0.5), (0.5, 0.5)] {
        let p = [
            s.gate.x_m,
            g.center_m[0] + dy * g.workspace_m[0],
            g.center_m[1] + dz * g.workspace_m[1],
        ];
        let inside = view
            .project(&p.into())
            .is_ok_and(|uv| view.in_view(uv, 0.0));
        if !inside {
            fail(
                "observer",
                format!(
                    "the gantry's workspace corner ({:.3}, {:.3}) m lies outside the observer's {} x {} px picture",
                    p[1], p[2], o.width_px, o.height_px
                ),
            );
            return;
        }
    }
}

fn cell_problems(s: &Scene, fail: &mut impl FnMut(&str, String)) {
    for (name, v) in [
        (
            "gantry.registration_offset_y_m",
            s.gantry.registration_offset_y_m,
        ),
        (
            "gantry.registration_offset_z_m",
            s.gantry.registration_offset_z_m,
        ),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v.abs() <= 0.5)
        {
            fail(name, format!("must lie in [-0.5, 0.5] m (got {v})"));
        }
    }
    if let Some(e) = s.barriers.spacing_error_m
        && !(e.is_finite()
            && s.barriers.spacing_m + e > 0.0
            && e.abs() <= 0.5 * s.barriers.spacing_m)
    {
        fail(
            "barriers.spacing_error_m",
            format!(
                "must lie within half the spacing ({} m) either way (got {e})",
                s.barriers.spacing_m
            ),
        );
    }
}

/// The observer camera (`[observer]`): a pinhole without distortion at its position,
/// looking at the gantry's centre in the gate plane, level; `None` without an observer
/// or with the camera in the plane (it would see the plane edge on).
pub fn observer_camera(s: &Scene) -> Option<Camera> {
    let o = s.observer?;
    let d = [
        s.gate.x_m - o.position_m[0],
        s.gantry.center_m[0] - o.position_m[1],
        s.gantry.center_m[1] - o.position_m[2],
    ];
    if d[0].abs() < 1e-6 {
        return None;
    }
    Some(Camera {
        intrinsics: Intrinsics {
            width_px: o.width_px,
            height_px: o.height_px,
            pixel_pitch_m: o.pixel_pitch_m,
            focal_length_m: o.focal_length_m,
            principal_point_px: None,
            distortion: Default::default(),
        },
        pose: Pose {
            position_m: o.position_m,
            yaw_rad: d[1].atan2(d[0]),
            pitch_rad: (-d[2]).atan2(d[0].hypot(d[1])),
            roll_rad: 0.0,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The draws follow the stated rule: ChaCha8 seeded with the fleet's seed, stream k,
    /// standard normals in the keys' sorted order.
    #[test]
    fn installation_draws_follow_the_seed_rule() {
        let fleet = FleetSpec {
            seed: 7,
            spread_sd: Default::default(),
            resolved_installation: None,
        };
        let mut a = installation_rng(&fleet, 3);
        let mut b = ChaCha8Rng::seed_from_u64(7);
        b.set_stream(3);
        let x: f64 = StandardNormal.sample(&mut a);
        let y: f64 = StandardNormal.sample(&mut b);
        assert_eq!(x, y);
        let mut c = installation_rng(&fleet, 4);
        let z: f64 = StandardNormal.sample(&mut c);
        assert_ne!(x, z, "another installation draws another error");
    }
}
