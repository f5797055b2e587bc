//! PNG learning curves (plotters): success and event rates (and the evaluation's success at each
//! checkpoint), curriculum, losses, over steps.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use super::metrics::IntervalRow;

/// DejaVu Sans (Bitstream Vera licence, `src/assets/DejaVuSans.LICENSE`): plotters needs a font
/// for its labels, and a bundled one keeps the plots independent of the system's fonts.
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

pub(crate) fn register_font() {
    REGISTER.call_once(|| {
        // The bundled font is valid; a failure would only cost the labels.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A plotting failure, as text (plotters' errors are generic over the backend).
#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {message}")]
pub struct PlotError {
    /// The PNG being written.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

type Series<'a> = (&'a str, RGBColor, Box<dyn Fn(&IntervalRow) -> f64 + 'a>);

/// A series of points of its own (not one per metrics row): label and (step, value).
pub type Points = (String, Vec<(u64, f64)>);

/// Colours of the [`Points`] series, in order.
const POINT_COLORS: [RGBColor; 3] = [
    RGBColor(0, 100, 0),
    RGBColor(120, 0, 0),
    RGBColor(0, 0, 120),
];

fn panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    title: &str,
    rows: &[IntervalRow],
    series: Vec<Series>,
    y_range: Option<(f64, f64)>,
    points: &[Points],
) -> Result<(), Box<dyn std::error::Error>> {
    let x_max = rows.last().map_or(1, |r| r.step).max(1) as f64;
    let (lo, hi) = y_range.unwrap_or_else(|| {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (_, _, f) in &series {
            for r in rows {
                let v = f(r);
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-9 {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
        }
    });
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("vector steps (8 ms cycles of every env)")
        .draw()?;
    for (name, color, f) in series {
        chart
            .draw_series(LineSeries::new(
                rows.iter().map(|r| (r.step as f64, f(r))),
                color.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
            });
    }
    for ((name, p), color) in points.iter().zip(POINT_COLORS.iter().cycle()) {
        let color = *color;
        let at = |&(s, v): &(u64, f64)| (s as f64, v);
        chart
            .draw_series(LineSeries::new(p.iter().map(at), color.stroke_width(1)))?
            .label(name.as_str())
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, color.filled()));
        chart.draw_series(p.iter().map(|q| Circle::new(at(q), 3, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// The top panel: recent rounds' success and event rates.
fn rate_series() -> Vec<Series<'static>> {
    vec![
        (
            "success",
            GREEN,
            Box::new(|r: &IntervalRow| r.recent.success),
        ),
        (
            "self-collision",
            RED,
            Box::new(|r: &IntervalRow| r.recent.self_collision),
        ),
        (
            "joint limit",
            BLUE,
            Box::new(|r: &IntervalRow| r.recent.joint_limit),
        ),
        ("reach", MAGENTA, Box::new(|r: &IntervalRow| r.recent.reach)),
        (
            "singularity",
            RGBColor(230, 140, 0),
            Box::new(|r: &IntervalRow| r.recent.singularity),
        ),
    ]
}

/// The middle panel: the curriculum's tolerances and task range.
fn curriculum_series() -> Vec<Series<'static>> {
    vec![
        (
            "pos tolerance ×10 (m)",
            BLUE,
            Box::new(|r: &IntervalRow| 10.0 * r.curriculum[0]),
        ),
        (
            "quat tolerance",
            RED,
            Box::new(|r: &IntervalRow| r.curriculum[1]),
        ),
        ("S", GREEN, Box::new(|r: &IntervalRow| r.curriculum[2])),
    ]
}

/// The bottom panel: each agent's mean reward per cycle and its policy entropy.
fn reward_series() -> Vec<Series<'static>> {
    vec![
        (
            "right reward",
            RED,
            Box::new(|r: &IntervalRow| r.mean_reward[0]),
        ),
        (
            "left reward",
            BLUE,
            Box::new(|r: &IntervalRow| r.mean_reward[1]),
        ),
        (
            "right entropy / 10",
            MAGENTA,
            Box::new(|r: &IntervalRow| r.losses[0][7] / 10.0),
        ),
        (
            "left entropy / 10",
            CYAN,
            Box::new(|r: &IntervalRow| r.losses[1][7] / 10.0),
        ),
    ]
}

/// Writes `learning_curves.png`: rates (with `evaluations`, shares in [0, 1], on the same panel),
/// curriculum, and both agents' losses.
pub fn write_learning_curves(
    path: &Path,
    rows: &[IntervalRow],
    evaluations: &[Points],
) -> Result<(), PlotError> {
    register_font();
    let err = |e: Box<dyn std::error::Error>| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    // A hidden temporary that a resume cleans up (`durable::recover_folder`), `.png` last for
    // plotters' format choice.
    let name = path
        .file_name()
        .map_or_else(|| "plot".into(), |n| n.to_string_lossy());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}.png", std::process::id()));
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(&tmp, (1200, 1200)).into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((3, 1));
        let title = "Recent rounds: success and events (share of rounds); evaluation: success";
        panel(
            &areas[0],
            title,
            rows,
            rate_series(),
            Some((0.0, 1.05)),
            evaluations,
        )?;
        let title = "Curriculum: tolerances and task range S";
        panel(
            &areas[1],
            title,
            rows,
            curriculum_series(),
            Some((0.0, 1.05)),
            &[],
        )?;
        let title = "Mean reward per cycle and entropy";
        panel(&areas[2], title, rows, reward_series(), None, &[])?;
        root.present()?;
        Ok(())
    };
    draw().map_err(err)?;
    crate::durable::rename_into_place(&tmp, path).map_err(|e| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}
