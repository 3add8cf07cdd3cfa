//! One throw at a glance (`throw.png`, `throw.svg`): the flight seen from above and from
//! the side, with the gate, the gantry's path and the true and predicted passage, and the
//! gate plane itself, where the gripper met (or missed) the ball.

use std::path::Path;

use super::canvas::{Canvas, Rgb};
use super::plot::{Axes, FIG_H, Mark, frame, legend, nice_range};
use crate::StudyError;

/// What the throw figure shows; positions in the world frame (x downrange, y
/// horizontal, z up), m.
#[derive(Clone, Debug, Default)]
pub struct ThrowFigure {
    /// The figure's title (scene, seed, verdict).
    pub title: String,
    /// The true flight, in time order.
    pub trajectory_m: Vec<[f64; 3]>,
    /// The ball's positions estimated from its detections (eq. 5–12).
    pub estimated_m: Vec<[f64; 3]>,
    /// The gate (gripper) plane, x.
    pub gate_x_m: f64,
    /// The gantry's workspace in the gate plane: ([y_min, y_max], [z_min, z_max]).
    pub workspace_m: ([f64; 2], [f64; 2]),
    /// The gripper's path in the gate plane, (y, z), in time order.
    pub gantry_m: Vec<[f64; 2]>,
    /// The true passage (y, z).
    pub pass_true_m: Option<[f64; 2]>,
    /// The predicted passage (y, z).
    pub pass_pred_m: Option<[f64; 2]>,
    /// The gripper when the ball crossed the plane (y, z).
    pub gripper_at_pass_m: Option<[f64; 2]>,
    /// The gripper's tolerance, full width.
    pub tolerance_m: f64,
}

/// Width of one of the figure's three panels, canvas units.
const PANEL_W: f64 = 460.0;
const MM: f64 = 1000.0;
const TRUE: Rgb = Rgb::BLUE;
const PRED: Rgb = Rgb::RED;
const GANTRY: Rgb = Rgb(44, 160, 44);
const ESTIMATE: Rgb = Rgb(255, 127, 14);

/// Room above the panels for the figure's own title, canvas units.
const TITLE_H: f64 = 30.0;

/// The plot area of panel k (0, 1, 2 from the left).
fn panel_axes(k: usize, x: (f64, f64), y: (f64, f64)) -> Axes {
    let mut a = Axes::new(x, y);
    let shift = k as f64 * PANEL_W;
    a.left += shift;
    a.right = shift + PANEL_W - (super::plot::FIG_W - a.right);
    a.top += TITLE_H;
    a.bottom += TITLE_H;
    a
}

fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
    nice_range(lo, hi)
}

/// A panel of the flight: downrange x against `axis` (1: y, from above; 2: z, from the
/// side), with the gate and the gripper's travel on it.
fn flight_panel(c: &mut Canvas, k: usize, f: &ThrowFigure, axis: usize) {
    let span = if axis == 1 {
        f.workspace_m.0
    } else {
        f.workspace_m.1
    };
    let x_range = range_of(
        f.trajectory_m
            .iter()
            .map(|p| p[0])
            .chain([f.gate_x_m, f.trajectory_m.first().map_or(0.0, |p| p[0])]),
    );
    let y_range = range_of(
        f.trajectory_m
            .iter()
            .chain(&f.estimated_m)
            .map(|p| p[axis])
            .chain(span),
    );
    let a = panel_axes(k, x_range, y_range);
    let (title, ylabel) = if axis == 1 {
        ("From above", "horizontal y (m)")
    } else {
        ("From the side", "height z (m)")
    };
    frame(c, &a, title, "downrange x (m)", ylabel, None, false);
    let (g0, g1) = (a.p(f.gate_x_m, span[0]), a.p(f.gate_x_m, span[1]));
    c.line(g0, g1, Rgb::DARK_GREY, 3.0);
    c.data_at(g0, g1, 2.0);
    let path: Vec<(f64, f64)> = f.trajectory_m.iter().map(|p| a.p(p[0], p[axis])).collect();
    c.polyline(&path, TRUE, 1.5);
    for w in path.windows(2) {
        c.data_at(w[0], w[1], 1.0);
    }
    for p in &f.estimated_m {
        let q = a.p(p[0], p[axis]);
        c.circle(q, 3.0, ESTIMATE, 1.2);
        c.data_at(q, q, 4.0);
    }
    // The gripper travels along the gate line: its path's extent there.
    let i = axis - 1;
    let (lo, hi) = f
        .gantry_m
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), g| (l.min(g[i]), h.max(g[i])));
    if lo <= hi {
        let (p, q) = (a.p(f.gate_x_m, lo), a.p(f.gate_x_m, hi));
        c.line(p, q, GANTRY, 5.0);
        c.data_at(p, q, 3.0);
    }
    if let Some(t) = f.pass_true_m {
        let q = a.p(f.gate_x_m, t[i]);
        c.cross(q, 5.0, TRUE, 2.0);
        c.data_at(q, q, 6.0);
    }
    if let Some(t) = f.pass_pred_m {
        let q = a.p(f.gate_x_m, t[i]);
        c.circle(q, 6.0, PRED, 2.0);
        c.data_at(q, q, 7.0);
    }
    legend(
        c,
        &a,
        &[
            (Mark::Line(TRUE), "true flight".to_owned()),
            (Mark::Circle(ESTIMATE), "estimated (detections)".to_owned()),
            (Mark::Line(Rgb::DARK_GREY), "gate (workspace)".to_owned()),
            (Mark::Line(GANTRY), "gripper's travel".to_owned()),
        ],
    );
}

/// The gate plane (mm): the workspace, the gripper's path and its tolerance square at
/// the passage, and the true and predicted passage.
fn gate_panel(c: &mut Canvas, k: usize, f: &ThrowFigure) {
    let (ws_y, ws_z) = f.workspace_m;
    let pts = f
        .gantry_m
        .iter()
        .copied()
        .chain(f.pass_true_m)
        .chain(f.pass_pred_m)
        // A margin around the workspace, so that its outline clears the frame.
        .chain([
            [
                ws_y[0] - 0.1 * (ws_y[1] - ws_y[0]),
                ws_z[0] - 0.1 * (ws_z[1] - ws_z[0]),
            ],
            [
                ws_y[1] + 0.1 * (ws_y[1] - ws_y[0]),
                ws_z[1] + 0.1 * (ws_z[1] - ws_z[0]),
            ],
        ]);
    let pts: Vec<[f64; 2]> = pts.collect();
    let a = panel_axes(
        k,
        range_of(pts.iter().map(|p| p[0] * MM)),
        range_of(pts.iter().map(|p| p[1] * MM)),
    );
    frame(
        c,
        &a,
        "The gate plane",
        "horizontal y (mm)",
        "height z (mm)",
        None,
        false,
    );
    let mm = |p: [f64; 2]| a.p(p[0] * MM, p[1] * MM);
    let (w0, w1) = (mm([ws_y[0], ws_z[1]]), mm([ws_y[1], ws_z[0]]));
    c.rect(
        (w0.0, w0.1, w1.0 - w0.0, w1.1 - w0.1),
        None,
        Some(Rgb::DARK_GREY),
    );
    // The workspace's outline only: its inside is where everything else is drawn.
    for (p, q) in [
        (w0, (w1.0, w0.1)),
        ((w1.0, w0.1), w1),
        (w1, (w0.0, w1.1)),
        ((w0.0, w1.1), w0),
    ] {
        c.data_at(p, q, 1.0);
    }
    let path: Vec<(f64, f64)> = f.gantry_m.iter().map(|g| mm(*g)).collect();
    c.polyline(&path, GANTRY, 2.0);
    for w in path.windows(2) {
        c.data_at(w[0], w[1], 1.5);
    }
    if let Some(g) = f.gripper_at_pass_m {
        let h = 0.5 * f.tolerance_m;
        let (p, q) = (mm([g[0] - h, g[1] + h]), mm([g[0] + h, g[1] - h]));
        c.rect(
            (p.0, p.1, q.0 - p.0, q.1 - p.1),
            Some((GANTRY, 0.25)),
            Some(GANTRY),
        );
        c.data_at(p, q, 1.0);
    }
    if let Some(t) = f.pass_true_m {
        let q = mm(t);
        c.cross(q, 5.0, TRUE, 2.0);
        c.data_at(q, q, 6.0);
    }
    if let Some(t) = f.pass_pred_m {
        let q = mm(t);
        c.circle(q, 6.0, PRED, 2.0);
        c.data_at(q, q, 7.0);
    }
    legend(
        c,
        &a,
        &[
            (Mark::Cross(TRUE), "true passage".to_owned()),
            (Mark::Circle(PRED), "predicted passage".to_owned()),
            (Mark::Line(GANTRY), "gripper's path".to_owned()),
            (Mark::Box(GANTRY, 0.25), "gripper at the passage".to_owned()),
            (Mark::Line(Rgb::DARK_GREY), "workspace".to_owned()),
        ],
    );
}

/// The figure's canvas: three panels side by side, a title above them.
pub(crate) fn throw_canvas(f: &ThrowFigure) -> Canvas {
    let mut c = Canvas::new(3.0 * PANEL_W, FIG_H + TITLE_H);
    c.text(
        (1.5 * PANEL_W, 22.0),
        &f.title,
        17.0,
        super::canvas::Anchor::Middle,
    );
    flight_panel(&mut c, 0, f, 1);
    flight_panel(&mut c, 1, f, 2);
    gate_panel(&mut c, 2, f);
    c
}

/// Writes `DIR/STEM.png` and `DIR/STEM.svg`.
pub fn write_throw_figure(dir: &Path, stem: &str, f: &ThrowFigure) -> Result<(), StudyError> {
    throw_canvas(f).save(dir, stem)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::canvas::overlaps;

    /// A throw like the paper scene's: the three legends cover none of the data.
    #[test]
    fn throw_figure_legends_hide_no_data() {
        let trajectory_m: Vec<[f64; 3]> = (0..=100)
            .map(|i| {
                let t = f64::from(i) * 0.0035;
                [0.2 + 8.6 * t, 0.01 * t, 1.0 + 2.0 * t - 4.905 * t * t]
            })
            .collect();
        let f = ThrowFigure {
            title: "seed 1: MISSED".to_owned(),
            estimated_m: trajectory_m.iter().step_by(10).take(8).copied().collect(),
            trajectory_m,
            gate_x_m: 3.2,
            workspace_m: ([-0.2, 0.2], [0.9, 1.3]),
            gantry_m: (0..=50)
                .map(|i| [0.0004 * f64::from(i), 1.1 + 0.001 * f64::from(i)])
                .collect(),
            pass_true_m: Some([0.0035, 1.14]),
            pass_pred_m: Some([0.02, 1.15]),
            gripper_at_pass_m: Some([0.02, 1.15]),
            tolerance_m: 0.025,
        };
        let c = throw_canvas(&f);
        assert_eq!(c.legend_boxes.len(), 3);
        assert!(c.data_boxes.len() > 100);
        for l in &c.legend_boxes {
            for d in &c.data_boxes {
                assert!(!overlaps(*l, *d), "legend {l:?} covers {d:?}");
            }
        }
    }
}
