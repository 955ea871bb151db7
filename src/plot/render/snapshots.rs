//! Drawing one frame of collision snapshots: the grains as discs in pixel coordinates, the
//! recording height, the axes in mm.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axes::fmt_tick;
use super::{
    draw_err, font, mask_outside, titled, u, ui, Area, DESC_FONT, MARGIN, TICK_FONT, X_LABEL_AREA,
    Y_LABEL_AREA,
};
use crate::plot::{Disk, GrainRole, PlotError, Snapshots};

/// Frame `i` of `snaps` in `cell`, its title above.
pub(super) fn draw_frame(cell: &Area, snaps: &Snapshots, i: usize) -> Result<(), PlotError> {
    let frame = &snaps.frames[i];
    let area = titled(cell, &frame.title)?;
    let mm = |v: f64| v * 1e3;
    let (x0, x1) = (mm(snaps.x_range.0), mm(snaps.x_range.1));
    let (z0, z1) = (mm(snaps.z_range.0), mm(snaps.z_range.1));
    let mut chart = ChartBuilder::on(&area)
        .margin(u(MARGIN as f64))
        .x_label_area_size(u(X_LABEL_AREA as f64))
        .y_label_area_size(u(Y_LABEL_AREA as f64))
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(draw_err)?;
    // Grains are drawn on the panel area in pixel coordinates: through the chart, plotters
    // would pull the centre of a grain straddling the window's edge onto that edge.
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (bx, by) = area.get_base_pixel();
    let sx = (px.end - px.start) as f64 / (x1 - x0);
    let sz = (py.end - py.start) as f64 / (z1 - z0);
    let to_px = |x: f64, z: f64| {
        (
            (px.start - bx) + ((mm(x) - x0) * sx).round() as i32,
            (py.start - by) + ((z1 - mm(z)) * sz).round() as i32,
        )
    };
    let visible = |g: &&Disk| {
        let r = g.d / 2.0;
        g.x + r >= snaps.x_range.0
            && g.x - r <= snaps.x_range.1
            && g.z + r >= snaps.z_range.0
            && g.z - r <= snaps.z_range.1
    };
    let outline = RGBColor(60, 60, 60).stroke_width(u(0.6));

    // Bed grains first, then ejecta, then the incident grain on top.
    for role in [GrainRole::Bed, GrainRole::Ejected, GrainRole::Incident] {
        let fill = match role {
            GrainRole::Bed => None,
            GrainRole::Ejected => Some(RGBColor(150, 150, 150).filled()),
            GrainRole::Incident => Some(BLACK.filled()),
        };
        for g in frame
            .grains
            .iter()
            .filter(|g| g.role == role)
            .filter(visible)
        {
            let c = to_px(g.x, g.z);
            let r = mm(g.d) / 2.0 * sx;
            if let Some(f) = fill {
                area.draw(&Circle::new(c, r, f)).map_err(draw_err)?;
            }
            if role != GrainRole::Incident {
                area.draw(&Circle::new(c, r, outline)).map_err(draw_err)?;
            }
        }
    }
    if let Some(h) = frame.z0 {
        let blue = RGBColor(0, 114, 178).stroke_width(u(1.25));
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, mm(h)), (x1, mm(h))],
                ui(6.0),
                ui(4.0),
                blue,
            ))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                "z₀".to_owned(),
                (x0 + 0.01 * (x1 - x0), mm(h)),
                font(TICK_FONT)
                    .color(&RGBColor(0, 114, 178))
                    .pos(Pos::new(HPos::Left, VPos::Bottom)),
            )))
            .map_err(draw_err)?;
    }

    mask_outside(&area, chart.plotting_area().get_pixel_range())?;
    let fmt = |v: &f64| fmt_tick(*v, false, false);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(8)
        .y_labels(6)
        .x_desc("x (mm)")
        .y_desc("z (mm)")
        .label_style(font(TICK_FONT))
        .axis_desc_style(font(DESC_FONT))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .set_all_tick_mark_size(ui(4.0))
        .axis_style(BLACK.stroke_width(u(1.0)))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}
