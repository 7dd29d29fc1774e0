//! PNG plots of a recorded session for `glovetwin eval --plots DIR`: the hand's path against
//! the tool's (side view), and the tracking errors over time.
//!
//! Text needs a font (see [`crate::render::font`]): DejaVu Sans from the system (Debian's
//! `fonts-dejavu-core`, on the stock image) or the file in `GLOVETWIN_FONT`. Without one the
//! plots are drawn without text.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use plotters::prelude::*;

use super::replay;
use crate::record::{self, HandEstimateMsg, HandTruthMsg, JointStateMsg, Recording};
use crate::render;

/// A plot that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("plotting {path}: {message}")]
pub struct PlotError {
    /// The PNG file (or the recording) concerned.
    pub path: String,
    /// What went wrong (from plotters, or a missing topic).
    pub message: String,
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64| {
        let m = ((b - a) * 0.08).max(1e-3);
        (a - m, b + m)
    };
    (pad(x0, x1), pad(y0, y1))
}

/// A named line: its label, colour and points.
pub(crate) type Series = (String, RGBColor, Vec<(f64, f64)>);

/// A line chart of `series` written to `path` as PNG.
pub(crate) fn chart(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let text = render::register_font();
    let root = BitMapBackend::new(path, (960, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let ((x0, x1), (y0, y1)) = bounds(series.iter().flat_map(|s| s.2.iter().copied()));
    let mut builder = ChartBuilder::on(&root);
    builder.margin(16);
    if text {
        builder
            .caption(title, (render::FAMILY, 22))
            .x_label_area_size(44)
            .y_label_area_size(64);
    }
    let mut c = builder
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let mut mesh = c.configure_mesh();
    if text {
        mesh.x_desc(x_desc).y_desc(y_desc);
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(|e| err(&e))?;
    for (name, color, points) in series {
        let color = *color;
        let drawn = c
            .draw_series(LineSeries::new(
                points.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(|e| err(&e))?;
        if text {
            drawn.label(name.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
        }
    }
    if text {
        c.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Writes `<stem>-trajectory.png` and `<stem>-error.png` into `dir`; returns their paths.
pub fn plot_session(rec: &Recording, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let stem = Path::new(&rec.path)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "session".into());
    let fail = |m: String| PlotError {
        path: rec.path.clone(),
        message: m,
    };
    std::fs::create_dir_all(dir).map_err(|e| fail(e.to_string()))?;
    let robot = replay::recorded_robot(rec).map_err(|e| fail(e.to_string()))?;
    let joints: Vec<JointStateMsg> = rec
        .json(record::topics_names::JOINTS)
        .map_err(|e| fail(e.to_string()))?;
    let tool = super::eval::tool_path(&joints, &robot);
    let targets = super::eval::tool_targets(rec);
    let hand: Vec<HandEstimateMsg> = rec
        .json(record::topics_names::HAND_ESTIMATE)
        .map_err(|e| fail(e.to_string()))?;
    let truth: Vec<HandTruthMsg> = rec
        .json(record::topics_names::GLOVE_TRUTH)
        .map_err(|e| fail(e.to_string()))?;
    let origin = tool.first().map(|t| t.1).unwrap_or_else(Vector3::zeros);

    // Side view (x forward, z up) in the base frame; the hand drawn from the tool's start.
    let mut series: Vec<Series> = vec![
        (
            "tool (achieved)".into(),
            RGBColor(20, 90, 200),
            tool.iter().map(|(_, p)| (p.x, p.z)).collect(),
        ),
        (
            "tool target".into(),
            RGBColor(240, 140, 0),
            targets.iter().map(|p| (p.x, p.z)).collect(),
        ),
    ];
    if !hand.is_empty() {
        series.push((
            "hand (estimated)".into(),
            RGBColor(30, 160, 60),
            hand.iter()
                .map(|h| (origin.x + h.position[0], origin.z + h.position[2]))
                .collect(),
        ));
    }
    if !truth.is_empty() {
        series.push((
            "hand (truth)".into(),
            RGBColor(120, 120, 120),
            truth
                .iter()
                .map(|h| (origin.x + h.position[0], origin.z + h.position[2]))
                .collect(),
        ));
    }
    let trajectory = dir.join(format!("{stem}-trajectory.png"));
    chart(
        &trajectory,
        &format!("{stem}: hand and tool, side view"),
        "x (m, base frame)",
        "z (m)",
        &series,
    )?;

    let mut errors: Vec<Series> = vec![(
        "tool tracking (mm)".into(),
        RGBColor(20, 90, 200),
        tool.iter()
            .zip(&targets)
            .map(|((t, p), q)| (*t, (p - q).norm() * 1e3))
            .collect(),
    )];
    if truth.len() == hand.len() && !hand.is_empty() {
        errors.push((
            "hand vs truth (mm)".into(),
            RGBColor(30, 160, 60),
            hand.iter()
                .zip(&truth)
                .filter(|(h, _)| h.calibrated)
                .map(|(h, t)| {
                    (
                        h.t,
                        (Vector3::from(h.position) - Vector3::from(t.position)).norm() * 1e3,
                    )
                })
                .collect(),
        ));
    }
    let error = dir.join(format!("{stem}-error.png"));
    chart(
        &error,
        &format!("{stem}: tracking error over time"),
        "session time (s)",
        "error (mm)",
        &errors,
    )?;
    Ok(vec![trajectory, error])
}
