//! The gantry planner against the closed forms of time-optimal moves (paper Section II-B):
//! bang-bang durations `2 sqrt(d / a)`, trapezoid durations `d / v + v / a`, limits never
//! exceeded on a dense sample, and arrival exactly on the (clamped) target.

use catchbench_control::{
    AxisLimits, Gantry, GantryLimits, GantryPlan, GantryState, plan_move, try_plan_move,
};

/// Slack on sampled limit checks (rounding of the closed-form evaluation).
const LIMIT_EPS: f64 = 1e-9;

fn limits() -> GantryLimits {
    GantryLimits::paper(0.0, 1.0)
}

/// Samples the plan densely and checks |a| <= a_max, |v| <= v_max, positions in the
/// workspace, and continuity of position and velocity.
fn check_trace(plan: &GantryPlan, lim: &GantryLimits) {
    // Moving starts extrapolate backwards before the start: sample from the start on.
    let t0 = plan.start_time_s();
    let t1 = plan.arrival_time_s() + 0.05;
    let n = 20_000;
    let dt = (t1 - t0) / f64::from(n);
    let mut prev: Option<GantryState> = None;
    for i in 0..=n {
        let s = plan.state_at(t0 + dt * f64::from(i));
        for (p, v, a, l) in [
            (s.y_m, s.vy_m_s, s.ay_m_s2, &lim.y),
            (s.z_m, s.vz_m_s, s.az_m_s2, &lim.z),
        ] {
            assert!(a.abs() <= l.accel_max_m_s2 + LIMIT_EPS, "a = {a}");
            assert!(v.abs() <= l.vel_max_m_s + LIMIT_EPS, "v = {v}");
            assert!(
                p >= l.min_m - LIMIT_EPS && p <= l.max_m + LIMIT_EPS,
                "p = {p}"
            );
        }
        if let Some(q) = prev {
            assert_continuous(&q, &s, dt, lim);
        }
        prev = Some(s);
    }
}

/// Between two states `dt` apart: |dp| <= v_max dt and |dv| <= a_max dt on each axis.
fn assert_continuous(q: &GantryState, s: &GantryState, dt: f64, lim: &GantryLimits) {
    let axes = [
        (s.y_m - q.y_m, s.vy_m_s - q.vy_m_s, &lim.y),
        (s.z_m - q.z_m, s.vz_m_s - q.vz_m_s, &lim.z),
    ];
    for (dp, dv, l) in axes {
        assert!(dp.abs() <= l.vel_max_m_s * dt + 1e-9, "{q:?} -> {s:?}");
        assert!(dv.abs() <= l.accel_max_m_s2 * dt + 1e-9, "{q:?} -> {s:?}");
    }
}

/// "Starting from the centre the robot covers 200 mm within 180 ms" holds vertically:
/// bang-bang at 25 m/s^2 takes 2 sqrt(0.2 / 25) = 178.9 ms.
#[test]
fn vertical_200_mm_in_179_ms() {
    let lim = limits();
    let plan = plan_move(GantryState::at_rest(0.0, 1.0), 0.0, 1.2, 0.5, &lim);
    let expect = 2.0 * (0.2_f64 / 25.0).sqrt();
    assert!((plan.z.duration_s() - expect).abs() < 1e-12);
    assert!((expect - 0.178_885).abs() < 1e-6);
    assert!((plan.arrival_time_s() - 0.5 - expect).abs() < 1e-12);
    let end = plan.state_at(plan.arrival_time_s());
    assert_eq!((end.y_m, end.z_m, end.vz_m_s), (0.0, 1.2, 0.0));
    // Peak speed sqrt(a d) = 2.236 m/s < 4 m/s: no cruise.
    let mid = plan.state_at(0.5 + expect / 2.0);
    assert!((mid.vz_m_s - (25.0_f64 * 0.2).sqrt()).abs() < 1e-9);
    assert!((mid.z_m - 1.1).abs() < 1e-9);
    check_trace(&plan, &lim);
}

/// Horizontally at 15 m/s^2 the same 200 mm take 2 sqrt(0.2 / 15) = 230.9 ms.
#[test]
fn horizontal_200_mm_in_231_ms() {
    let lim = limits();
    let plan = plan_move(GantryState::at_rest(0.0, 1.0), -0.2, 1.0, 0.0, &lim);
    let expect = 2.0 * (0.2_f64 / 15.0).sqrt();
    assert!((plan.y.duration_s() - expect).abs() < 1e-12);
    assert!((expect - 0.230_940).abs() < 1e-6);
    assert_eq!(plan.state_at(1.0).y_m, -0.2);
    check_trace(&plan, &lim);
}

/// A long move reaches the velocity limit and follows the trapezoid: d / v + v / a.
#[test]
fn long_move_is_a_trapezoid() {
    let lim = GantryLimits {
        y: AxisLimits {
            accel_max_m_s2: 15.0,
            vel_max_m_s: 2.4,
            min_m: -2.0,
            max_m: 2.0,
        },
        z: AxisLimits {
            accel_max_m_s2: 25.0,
            vel_max_m_s: 4.0,
            min_m: -2.0,
            max_m: 2.0,
        },
    };
    let plan = plan_move(GantryState::at_rest(-1.5, 1.5), 1.5, -1.5, 0.0, &lim);
    let ty = 3.0 / 2.4 + 2.4 / 15.0;
    let tz = 3.0 / 4.0 + 4.0 / 25.0;
    assert!((plan.y.duration_s() - ty).abs() < 1e-12);
    assert!((plan.z.duration_s() - tz).abs() < 1e-12);
    assert!((plan.arrival_time_s() - ty.max(tz)).abs() < 1e-12);
    let cruise = plan.state_at(ty / 2.0);
    assert!((cruise.vy_m_s - 2.4).abs() < 1e-12 && cruise.ay_m_s2 == 0.0);
    let (ey, ez) = plan.target_m();
    assert!((ey - 1.5).abs() < 1e-15 && (ez + 1.5).abs() < 1e-15);
    check_trace(&plan, &lim);
}

/// A target outside the 400 x 400 mm workspace is clamped and flagged.
#[test]
fn target_is_clamped_into_the_workspace() {
    let lim = limits();
    let plan = plan_move(GantryState::at_rest(0.0, 1.0), 0.5, 0.7, 0.0, &lim);
    assert!(plan.clamped_y && plan.clamped_z);
    let end = plan.state_at(10.0);
    assert!((end.y_m - 0.2).abs() < 1e-15 && (end.z_m - 0.8).abs() < 1e-15);
    let inside = plan_move(GantryState::at_rest(0.0, 1.0), 0.1, 0.9, 0.0, &lim);
    assert!(!inside.clamped_y && !inside.clamped_z);
    check_trace(&plan, &lim);
}

/// Before the start the gantry holds still; a zero move arrives at once.
#[test]
fn holds_before_start_and_zero_move() {
    let lim = limits();
    let plan = plan_move(GantryState::at_rest(0.05, 1.05), 0.05, 1.05, 0.3, &lim);
    assert_eq!(plan.arrival_time_s(), 0.3);
    let plan = plan_move(GantryState::at_rest(0.05, 1.05), -0.1, 1.1, 0.3, &lim);
    let s = plan.state_at(0.1);
    assert_eq!((s.y_m, s.z_m, s.vy_m_s, s.vz_m_s), (0.05, 1.05, 0.0, 0.0));
}

/// Re-planning from a moving state: continuous velocity, limits respected, arrives at the
/// new target at rest; reversing costs more than the rest-to-rest move would.
#[test]
fn replanning_from_current_velocity() {
    let lim = limits();
    let mut g = Gantry::new(lim, 0.0, 1.0, 0.0);
    g.command(0.15, 1.15, 0.0).unwrap();
    let t = 0.08;
    let before = g.state_at(t);
    assert!(before.vy_m_s > 0.5 && before.vz_m_s > 0.5);
    let plan = g.command(-0.15, 0.85, t).unwrap().clone();
    let after = plan.state_at(t + 1e-9);
    assert!((after.vy_m_s - before.vy_m_s).abs() < 1e-6);
    assert!((after.vz_m_s - before.vz_m_s).abs() < 1e-6);
    let end = plan.state_at(plan.arrival_time_s() + 1e-6);
    assert_eq!(
        (end.y_m, end.z_m, end.vy_m_s, end.vz_m_s),
        (-0.15, 0.85, 0.0, 0.0)
    );
    // Lower bound: at least the rest-to-rest time from the current position.
    let rest = plan_move(
        GantryState::at_rest(before.y_m, before.z_m),
        -0.15,
        0.85,
        t,
        &lim,
    );
    assert!(plan.arrival_time_s() > rest.arrival_time_s());
    check_trace(&plan, &lim);
}

/// The plant keeps every plan: before a re-plan its state is the earlier plan's (a
/// command sent after a time does not move the gripper at that time), the trace is
/// continuous in position and velocity across the re-plans, and a command before the
/// current plan's start is refused.
#[test]
fn replans_keep_the_history() {
    let lim = limits();
    let mut g = Gantry::new(lim, 0.0, 1.0, 0.0);
    let first = g.command(0.1, 1.1, 0.02).unwrap().clone();
    g.command(0.05, 1.12, 0.09).unwrap();
    g.command(0.06, 1.12, 0.15).unwrap();
    assert_eq!(g.commands(), 3);
    // Before the second command the first plan is in force.
    for t in [0.0, 0.02, 0.05, 0.0899] {
        assert_eq!(g.state_at(t), first.state_at(t), "t = {t}");
    }
    assert_eq!(g.state_at(0.01), GantryState::at_rest(0.0, 1.0));
    // Continuity across 0.09 and 0.15: the steps of a 0.1 ms sample are bounded by the
    // limits, as within one plan.
    let dt = 1e-4;
    let mut prev = g.state_at(0.0);
    for i in 1..=4000 {
        let s = g.state_at(f64::from(i) * dt);
        assert_continuous(&prev, &s, dt, &lim);
        prev = s;
    }
    let end = g.state_at(0.4);
    assert_eq!(
        (end.y_m, end.z_m, end.vy_m_s, end.vz_m_s),
        (0.06, 1.12, 0.0, 0.0)
    );
    assert!(g.command(0.0, 1.0, 0.1).is_err(), "a command in the past");
    assert_eq!(g.commands(), 3);
}

/// Random moves from random moving states: never exceeds a limit, always arrives exactly,
/// and the duration is the closed form for moves from rest.
#[test]
fn random_moves_respect_limits() {
    let lim = limits();
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..200 {
        let (y0, z0) = (0.4 * rnd() - 0.2, 0.8 + 0.4 * rnd());
        let (ty, tz) = (0.6 * rnd() - 0.3, 0.7 + 0.6 * rnd());
        let moving = i % 2 == 1;
        let (vy, vz) = if moving {
            (0.6 * rnd() - 0.3, 0.6 * rnd() - 0.3)
        } else {
            (0.0, 0.0)
        };
        // Keep moving starts whose stopping point is inside the workspace.
        let stop_y = y0 + vy * vy.abs() / (2.0 * 15.0);
        let stop_z = z0 + vz * vz.abs() / (2.0 * 25.0);
        if stop_y.abs() > 0.2 || (stop_z - 1.0).abs() > 0.2 {
            continue;
        }
        let start = GantryState {
            vy_m_s: vy,
            vz_m_s: vz,
            ..GantryState::at_rest(y0, z0)
        };
        let plan = plan_move(start, ty, tz, 1.0, &lim);
        let (cy, cz) = (ty.clamp(-0.2, 0.2), tz.clamp(0.8, 1.2));
        let end = plan.state_at(plan.arrival_time_s());
        assert_eq!((end.y_m, end.z_m), (cy, cz));
        if !moving {
            for (d, l, dur) in [
                ((cy - y0).abs(), &lim.y, plan.y.duration_s()),
                ((cz - z0).abs(), &lim.z, plan.z.duration_s()),
            ] {
                let (a, v) = (l.accel_max_m_s2, l.vel_max_m_s);
                let expect = if d * a <= v * v {
                    2.0 * (d / a).sqrt()
                } else {
                    d / v + v / a
                };
                assert!((dur - expect).abs() < 1e-12, "{dur} vs {expect}");
            }
        }
        check_trace(&plan, &lim);
    }
}

/// Non-finite inputs and invalid limits are typed errors; `plan_move` then holds still.
#[test]
fn invalid_inputs() {
    let lim = limits();
    let start = GantryState::at_rest(0.0, 1.0);
    assert!(try_plan_move(start, f64::NAN, 1.0, 0.0, &lim).is_err());
    let mut bad = lim;
    bad.z.accel_max_m_s2 = 0.0;
    assert!(try_plan_move(start, 0.0, 1.0, 0.0, &bad).is_err());
    let plan = plan_move(start, f64::NAN, 1.1, 0.0, &lim);
    let s = plan.state_at(1.0);
    assert_eq!((s.y_m, s.z_m), (0.0, 1.0));
}
