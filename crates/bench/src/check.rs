//! `catchbench check`'s dry run: a scene whose every value is in range may still not
//! run (a device spring too weak to release the object, or so stiff that the spin
//! breaks the flight step). The nominal throw's physics (the scene with `--ideal`) is
//! simulated, and with a spring device also its strongest and weakest throws (the
//! spring's stiffness at ±4 SD of its energy scatter, which scales it by 1 + eps), so
//! that a scene `check` accepts runs. The device's nominal launch must also match the
//! launch the cell is set up for (`launcher.speed_m_s`, which aligns the barriers and
//! the tracker's first window) within a factor [`SPEED_FACTOR`].

use catchbench_scene::Scene;

use crate::{BenchError, physics_throw};

/// How many standard deviations of the spring energy the dry run covers.
const SPRING_SIGMAS: f64 = 4.0;

/// How far the device's nominal launch speed may lie from `launcher.speed_m_s`.
pub const SPEED_FACTOR: f64 = 2.0;

/// Simulates the physics (launch, flight, barriers) of the nominal throw of `scene`
/// and of its strongest and weakest spring; the error says which failed.
pub fn dry_run(scene: &Scene) -> Result<(), BenchError> {
    let mut nominal = scene.clone();
    nominal.idealize();
    let sd = scene
        .launcher
        .device_a
        .map(|a| a.spring_energy_sd_rel)
        .into_iter()
        .chain(scene.launcher.device_b.map(|b| b.spring_energy_sd_rel))
        .fold(0.0, f64::max);
    let mut cases = vec![("the nominal throw", 1.0)];
    if sd > 0.0 {
        cases.push((
            "the strongest throw (spring energy +4 SD)",
            1.0 + SPRING_SIGMAS * sd,
        ));
        cases.push((
            "the weakest throw (spring energy -4 SD)",
            (1.0 - SPRING_SIGMAS * sd).max(0.0),
        ));
    }
    for (what, factor) in cases {
        let mut s = nominal.clone();
        if let Some(a) = s.launcher.device_a.as_mut() {
            a.spring_stiffness_n_m_rad *= factor;
        }
        if let Some(b) = s.launcher.device_b.as_mut() {
            b.spring_stiffness_n_m *= factor;
        }
        let bad = |reason: String| BenchError::Scene {
            scene: scene.name.clone(),
            reason,
        };
        let flown =
            physics_throw(&s, 0).map_err(|e| bad(format!("{what} cannot be simulated: {e}")))?;
        let nominal_m_s = scene.launcher.speed_m_s;
        let speed_m_s = flown.flight.states().first().map_or(0.0, |st| {
            let [x, y, z] = st.velocity_m_s;
            (x * x + y * y + z * z).sqrt()
        });
        if factor == 1.0
            && !(nominal_m_s / SPEED_FACTOR..=nominal_m_s * SPEED_FACTOR).contains(&speed_m_s)
        {
            return Err(bad(format!(
                "the device launches the object at {speed_m_s:.3} m/s, but the cell is set up \
                 for launcher.speed_m_s = {nominal_m_s} m/s (at most a factor {SPEED_FACTOR} \
                 apart): match the device's spring to the nominal launch"
            )));
        }
    }
    Ok(())
}
