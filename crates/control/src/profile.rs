//! The time-optimal one-axis profile under acceleration and velocity limits.

use crate::AxisLimits;

/// One phase of constant acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Phase {
    duration_s: f64,
    accel_m_s2: f64,
}

/// A planned move of one axis: phases of constant acceleration from a start state,
/// ending at rest on the target.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisPlan {
    t_start_s: f64,
    p0_m: f64,
    v0_m_s: f64,
    phases: Vec<Phase>,
    target_m: f64,
    arrival_s: f64,
}

impl AxisPlan {
    /// At rest at `p_m` forever.
    pub fn hold(p_m: f64, t_s: f64) -> Self {
        Self {
            t_start_s: t_s,
            p0_m: p_m,
            v0_m_s: 0.0,
            phases: Vec::new(),
            target_m: p_m,
            arrival_s: t_s,
        }
    }

    /// The time-optimal move from position `p0_m` with velocity `v0_m_s` to rest at
    /// `target_m`, starting at `t_start_s`.
    ///
    /// From rest this is the textbook profile: accelerate at `a_max` to the peak speed
    /// `v_p = min(v_max, sqrt(a_max * |d|))`, cruise at `v_max` if it was reached, and
    /// brake at `a_max`. Moving duration: `2 sqrt(|d| / a_max)` (bang-bang), or
    /// `|d| / v_max + v_max / a_max` (trapezoid). From a non-zero velocity the axis first
    /// brakes to `v_max` if faster, then accelerates towards the side it must finish on
    /// (the target's side of its stopping point), to the peak speed
    /// `v_p = min(v_max, sqrt(a_max |d| + v0^2 / 2))`, cruises, and brakes.
    pub fn time_optimal(
        p0_m: f64,
        v0_m_s: f64,
        target_m: f64,
        t_start_s: f64,
        limits: &AxisLimits,
    ) -> Self {
        let a_max = limits.accel_max_m_s2;
        let v_max = limits.vel_max_m_s;
        let mut phases = Vec::new();
        let (mut p, mut v) = (p0_m, v0_m_s);
        if v.abs() > v_max {
            let a = -v.signum() * a_max;
            let dur = (v.abs() - v_max) / a_max;
            p += v * dur + 0.5 * a * dur * dur;
            v = v.signum() * v_max;
            phases.push(Phase {
                duration_s: dur,
                accel_m_s2: a,
            });
        }
        let d = target_m - p;
        let stopping_m = v * v.abs() / (2.0 * a_max);
        let sign = if d >= stopping_m { 1.0 } else { -1.0 };
        // Work in the mirrored frame where the move is towards +.
        let (d, v) = (sign * d, sign * v);
        let vp_free = (a_max * d + 0.5 * v * v).max(0.0).sqrt();
        let vp = vp_free.min(v_max).max(v);
        let t1 = (vp - v) / a_max;
        let d1 = (vp * vp - v * v) / (2.0 * a_max);
        let t3 = vp / a_max;
        let d3 = vp * vp / (2.0 * a_max);
        let d2 = (d - d1 - d3).max(0.0);
        let t2 = if vp > 0.0 { d2 / vp } else { 0.0 };
        for (duration_s, accel_m_s2) in [(t1, sign * a_max), (t2, 0.0), (t3, -sign * a_max)] {
            if duration_s > 0.0 {
                phases.push(Phase {
                    duration_s,
                    accel_m_s2,
                });
            }
        }
        let arrival_s = t_start_s + phases.iter().map(|ph| ph.duration_s).sum::<f64>();
        Self {
            t_start_s,
            p0_m,
            v0_m_s,
            phases,
            target_m,
            arrival_s,
        }
    }

    /// Position (m), velocity (m/s) and acceleration (m/s^2) at `t_s`.
    ///
    /// Before the start the axis moves at its start velocity (holds still, for a move from
    /// rest); after arrival it rests exactly on the target.
    pub fn state_at(&self, t_s: f64) -> (f64, f64, f64) {
        if t_s <= self.t_start_s {
            return (
                self.p0_m + self.v0_m_s * (t_s - self.t_start_s),
                self.v0_m_s,
                0.0,
            );
        }
        if t_s >= self.arrival_s {
            return (self.target_m, 0.0, 0.0);
        }
        let (mut p, mut v) = (self.p0_m, self.v0_m_s);
        let mut t0 = self.t_start_s;
        for ph in &self.phases {
            let tau = t_s - t0;
            let a = ph.accel_m_s2;
            if tau < ph.duration_s {
                return (p + v * tau + 0.5 * a * tau * tau, v + a * tau, a);
            }
            let dt = ph.duration_s;
            p += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
            t0 += dt;
        }
        (self.target_m, 0.0, 0.0)
    }

    /// When the axis arrives at rest on its target, s.
    pub fn arrival_time_s(&self) -> f64 {
        self.arrival_s
    }

    /// When the move starts, s.
    pub fn start_time_s(&self) -> f64 {
        self.t_start_s
    }

    /// The (clamped) target, m.
    pub fn target_m(&self) -> f64 {
        self.target_m
    }

    /// Duration of the move, s.
    pub fn duration_s(&self) -> f64 {
        self.arrival_s - self.t_start_s
    }
}
