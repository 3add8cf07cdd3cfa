//! The two light barriers of eq. 2: beams across the flight path, interrupted when the
//! object's surface reaches them, timed by a quantised, jittery timer.

use nalgebra::{Point3, Vector3};
use rand::Rng;
use rand::RngExt;
use rand_distr::{Distribution, Normal};
use rapier3d_f64::parry::query::{Ray, RayCast};
use rapier3d_f64::parry::shape::Ball;
use rapier3d_f64::prelude::Pose;

use crate::flight::Flight;

/// One light barrier: a beam along +Y through `point_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBarrier {
    /// A point of the beam, m.
    pub point_m: [f64; 3],
    /// Half length of the beam (it spans the whole path), m.
    pub half_length_m: f64,
}

impl LightBarrier {
    /// True if the beam is interrupted by a sphere of `radius_m` centred at `center`.
    ///
    /// This is a parry ray cast of the beam against the object's shape.
    pub fn interrupted(&self, center: &Point3<f64>, radius_m: f64) -> bool {
        let ball = Ball::new(radius_m);
        let pose = Pose::from_translation(to_glam(&center.coords));
        let origin = Vector3::new(
            self.point_m[0],
            self.point_m[1] - self.half_length_m,
            self.point_m[2],
        );
        let ray = Ray::new(to_glam(&origin), to_glam(&Vector3::y()));
        ball.intersects_ray(&pose, &ray, 2.0 * self.half_length_m)
    }
}

fn to_glam(v: &Vector3<f64>) -> rapier3d_f64::math::Vector {
    rapier3d_f64::math::Vector::new(v.x, v.y, v.z)
}

/// What the barrier electronics report for one throw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarrierReading {
    /// True (continuous) interruption times, s; `None` if never interrupted.
    pub true_times_s: [Option<f64>; 2],
    /// Timer readings (jittered, quantised), s; `None` if the barrier did not fire.
    pub measured_times_s: [Option<f64>; 2],
    /// Whether each barrier's edge came late (`late_edge_probability`): the truth, for
    /// the referee; the electronics do not know it.
    pub late_edges: [bool; 2],
}

impl BarrierReading {
    /// v0 = spacing / dt (eq. 2: 0.1 / dt0 for the paper's 100 mm), m/s.
    pub fn speed_m_s(&self, spacing_m: f64) -> Option<f64> {
        match self.measured_times_s {
            [Some(t1), Some(t2)] if t2 > t1 => Some(spacing_m / (t2 - t1)),
            _ => None,
        }
    }
}

/// The pair of barriers and their timer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarrierSensor {
    /// The two beams, in flight order.
    pub barriers: [LightBarrier; 2],
    /// Timer tick, s (0: continuous).
    pub timer_resolution_s: f64,
    /// Standard deviation of each trigger's latency jitter, s.
    pub timer_jitter_sd_s: f64,
    /// Probability that a barrier does not fire.
    pub fault_probability: f64,
    /// Probability that a barrier's edge comes late (a slow receiver, a dusty window
    /// that the beam must be cut further for), each barrier on its own.
    pub late_edge_probability: f64,
    /// How late such an edge comes, s.
    pub late_edge_s: f64,
}

/// Bisection steps that locate an interruption within a physics step (2^-40 of h).
const CROSSING_BISECTIONS: usize = 40;

impl BarrierSensor {
    /// Reads the barriers over a flight: faults and jitter from `rng`, late edges from
    /// `late_rng` (drawn only when they can happen, so that switching them on changes
    /// no other draw).
    pub fn read<R: Rng + ?Sized, L: Rng + ?Sized>(
        &self,
        flight: &Flight,
        radius_m: f64,
        rng: &mut R,
        late_rng: &mut L,
    ) -> BarrierReading {
        let mut true_times = [None, None];
        for (i, b) in self.barriers.iter().enumerate() {
            true_times[i] = first_interruption(b, flight, radius_m);
        }
        let jitter = Normal::new(0.0, self.timer_jitter_sd_s.max(0.0)).ok();
        let mut measured = [None, None];
        let mut late_edges = [false; 2];
        for i in 0..2 {
            // Draw in a fixed order, whatever happens, to keep the streams aligned.
            let fault = rng.random::<f64>() < self.fault_probability;
            let j = jitter.map_or(0.0, |n| n.sample(rng));
            let late = if self.late_edge_probability > 0.0
                && late_rng.random::<f64>() < self.late_edge_probability
            {
                self.late_edge_s
            } else {
                0.0
            };
            measured[i] = match true_times[i] {
                Some(t) if !fault => Some(quantise(t + j + late, self.timer_resolution_s)),
                _ => None,
            };
            late_edges[i] = late > 0.0 && measured[i].is_some();
        }
        BarrierReading {
            true_times_s: true_times,
            measured_times_s: measured,
            late_edges,
        }
    }
}

/// A timer that counts whole ticks: the reading is the last tick before the event.
fn quantise(t_s: f64, tick_s: f64) -> f64 {
    if tick_s > 0.0 {
        (t_s / tick_s).floor() * tick_s
    } else {
        t_s
    }
}

fn first_interruption(b: &LightBarrier, flight: &Flight, radius_m: f64) -> Option<f64> {
    let states = flight.states();
    let hit = |t: f64| b.interrupted(&Point3::from(flight.state_at(t).position_m), radius_m);
    let mut prev_t = states.first()?.t_s;
    if hit(prev_t) {
        return Some(prev_t);
    }
    for s in states.iter().skip(1) {
        if b.interrupted(&Point3::from(s.position_m), radius_m) {
            let (mut lo, mut hi) = (prev_t, s.t_s);
            for _ in 0..CROSSING_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if hit(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some(hi);
        }
        prev_t = s.t_s;
    }
    None
}
