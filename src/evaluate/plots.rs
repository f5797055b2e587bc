//! Evaluation PNGs (plotters, the bundled font): a grouped bar chart of the rates per scenario,
//! and both arms' link segments along a task's trajectory in top and side views.

use std::path::Path;

use dual_arm_env::DualArmRobot;
use dual_arm_env::planners::EpisodeRecord;
use dual_arm_env::task::Task;
use plotters::prelude::*;

use super::results::ScenarioResults;
use crate::train::plots::{PlotError, register_font};

const METRICS: [&str; 5] = [
    "success",
    "self-collision",
    "joint limit",
    "reach",
    "singularity",
];
pub(super) const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

pub(super) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Draws into a temporary PNG and renames it to `path`.
pub(super) fn draw_png(
    path: &Path,
    draw: impl FnOnce(&Path) -> DrawResult,
) -> Result<(), PlotError> {
    register_font();
    let err = |message: String| PlotError {
        path: path.display().to_string(),
        message,
    };
    let tmp = path.with_extension("tmp.png");
    draw(&tmp).map_err(|e| err(e.to_string()))?;
    crate::durable::rename_into_place(&tmp, path).map_err(|e| err(e.to_string()))
}

/// `rates.png`: per scenario, the five rates (%) grouped by metric, one bar per planner.
pub fn write_rate_chart(path: &Path, scenarios: &[ScenarioResults]) -> Result<(), PlotError> {
    let height = 360 * scenarios.len().max(1) as u32;
    draw_png(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1100, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((scenarios.len().max(1), 1));
        for (area, s) in areas.iter().zip(scenarios) {
            let n = s.summaries.len().max(1) as f64;
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{} ({} tasks)", s.scenario.name(), s.tasks.len()),
                    ("sans-serif", 20),
                )
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..METRICS.len() as f64, 0.0..105.0)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(METRICS.len() * 2 + 1)
                .x_label_formatter(&|x| {
                    let k = x.floor() as usize;
                    if (x - k as f64 - 0.5).abs() < 0.26 && k < METRICS.len() {
                        METRICS[k].to_string()
                    } else {
                        String::new()
                    }
                })
                .y_desc("% of tasks")
                .draw()?;
            for (p, m) in s.summaries.iter().enumerate() {
                let values = [
                    m.success_pct,
                    m.self_collision_pct,
                    m.joint_limit_pct,
                    m.reach_pct,
                    m.singularity_pct,
                ];
                let color = COLORS[p % COLORS.len()];
                let width = 0.8 / n;
                chart
                    .draw_series(values.iter().enumerate().map(|(k, v)| {
                        let x0 = k as f64 + 0.1 + p as f64 * width;
                        Rectangle::new([(x0, 0.0), (x0 + width * 0.9, *v)], color.filled())
                    }))?
                    .label(m.planner.clone())
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled())
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        root.present()?;
        Ok(())
    })
}

/// The chain shoulder → elbow → wrist → tool of one arm (world frame, m).
fn chain(robot: &DualArmRobot, right: bool, q: &[f64; 7]) -> [[f64; 3]; 4] {
    let arm = if right { &robot.right } else { &robot.left };
    let fk = arm.fk(q);
    let t = fk.tool.translation.vector;
    [
        [fk.shoulder.x, fk.shoulder.y, fk.shoulder.z],
        [fk.elbow.x, fk.elbow.y, fk.elbow.z],
        [fk.wrist.x, fk.wrist.y, fk.wrist.z],
        [t.x, t.y, t.z],
    ]
}

/// A trajectory picture: both arms' link segments at evenly spaced cycles (fading in with
/// time), the tool paths and the targets (with moving targets, `target_paths` [right, left]: the
/// targets' positions cycle by cycle, drawn wide and pale), top view (x–y) and side view (x–z).
pub fn write_trajectory_picture(
    path: &Path,
    robot: &DualArmRobot,
    record: &EpisodeRecord,
    task: &Task,
    target_paths: Option<&[Vec<[f64; 3]>; 2]>,
) -> Result<(), PlotError> {
    let Some(traj) = record.trajectory.as_ref() else {
        return Ok(());
    };
    let e = &record.events;
    let kinds: Vec<&str> = [
        (e.self_collision, "self-collision"),
        (e.joint_limit, "joint limit"),
        (e.reach, "reach"),
        (e.singularity, "singularity"),
    ]
    .into_iter()
    .filter_map(|(on, name)| on.then_some(name))
    .collect();
    let title = format!(
        "task {}: {} after {} cycles; events: {}",
        record.task_index,
        if record.success {
            "reached"
        } else {
            "not reached"
        },
        record.cycles,
        if kinds.is_empty() {
            "none".to_string()
        } else {
            kinds.join(", ")
        }
    );

    let marks =
        [task.right.target_tool, task.left.target_tool].map(|t| t.translation.vector.into());
    write_paths_picture(path, robot, &title, traj, &marks, target_paths)
}

/// Both arms' link segments at evenly spaced cycles of `traj` (joints [right, left] per cycle,
/// fading in with time), the tool paths, crosses at `marks` [right, left] and, drawn wide and
/// pale, `target_paths`, top view (x–y) and side view (x–z), titled `title`.
pub fn write_paths_picture(
    path: &Path,
    robot: &DualArmRobot,
    title: &str,
    traj: &[[[f64; 7]; 2]],
    marks: &[[f64; 3]; 2],
    target_paths: Option<&[Vec<[f64; 3]>; 2]>,
) -> Result<(), PlotError> {
    draw_png(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1200, 640)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 18))?;
        let views = root.split_evenly((1, 2));
        let body = robot.body;
        for (view, (name, axes)) in views
            .iter()
            .zip([("top view (x–y)", [0usize, 1]), ("side view (x–z)", [0, 2])])
        {
            // The arms reach 0.8 m around shoulders at y = ±0.25, z = 1.0.
            let ranges = if axes[1] == 1 {
                (-0.9..0.9, -0.9..0.9)
            } else {
                (-0.9..0.9, 0.1..1.9)
            };
            let mut chart = ChartBuilder::on(view)
                .caption(name, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(40)
                .build_cartesian_2d(ranges.0, ranges.1)?;
            chart
                .configure_mesh()
                .x_desc("x (m)")
                .y_desc(if axes[1] == 1 { "y (m)" } else { "z (m)" })
                .draw()?;
            let pt = |p: &[f64; 3]| (p[axes[0]], p[axes[1]]);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![
                    (body.a.coords[axes[0]], body.a.coords[axes[1]]),
                    (body.b.coords[axes[0]], body.b.coords[axes[1]]),
                ],
                BLACK.mix(0.3).stroke_width(12),
            )))?;
            // Pale dots every 2 mm under the arms: the bitmap backend drops wide strokes on
            // some segments (vertical ones), dots show on all.
            for (i, paths) in target_paths.iter().flat_map(|p| p.iter()).enumerate() {
                let pale = if i == 0 {
                    RGBColor(255, 190, 190)
                } else {
                    RGBColor(190, 190, 255)
                };
                let dots = paths.windows(2).flat_map(|w| {
                    let (a, b) = (pt(&w[0]), pt(&w[1]));
                    let n = ((b.0 - a.0).hypot(b.1 - a.1) / 0.002).ceil().max(1.0) as usize;
                    (0..=n).map(move |k| {
                        let t = k as f64 / n as f64;
                        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
                    })
                });
                chart.draw_series(dots.map(|p| Circle::new(p, 3, pale.filled())))?;
            }
            let frames = 12.min(traj.len());
            for f in 0..frames {
                let k = if frames > 1 {
                    f * (traj.len() - 1) / (frames - 1)
                } else {
                    0
                };
                let alpha = 0.15 + 0.85 * f as f64 / frames.max(2) as f64;
                for (right, color) in [(true, RED), (false, BLUE)] {
                    let c = chain(robot, right, &traj[k][usize::from(!right)]);
                    chart.draw_series(std::iter::once(PathElement::new(
                        c.iter().map(pt).collect::<Vec<_>>(),
                        color.mix(alpha).stroke_width(2),
                    )))?;
                }
            }
            for (right, color) in [(true, RED), (false, BLUE)] {
                let tool_path: Vec<_> = traj
                    .iter()
                    .map(|q| pt(&chain(robot, right, &q[usize::from(!right)])[3]))
                    .collect();
                chart.draw_series(std::iter::once(PathElement::new(
                    tool_path,
                    color.stroke_width(1),
                )))?;
                let mark = &marks[usize::from(!right)];
                chart.draw_series(std::iter::once(Cross::new(
                    pt(mark),
                    6,
                    color.stroke_width(2),
                )))?;
            }
        }
        root.present()?;
        Ok(())
    })
}
