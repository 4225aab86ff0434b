//! `sim.svg`: the run drawn with plotters' SVG backend (no font files needed: SVG text is drawn
//! by the viewer).
//!
//! Top panel: tilt and arm angle, degrees, with the tolerance gate's limits dashed. Bottom panel:
//! the controller's command and the duty on the enable pin, percent (signed by direction).

use plotters::prelude::*;

use crate::sim::report::Run;

/// Draws `run` as an SVG document, `width` × `height` pixels.
///
/// # Errors
/// A message from the drawing backend (it only writes into a string, so this is not expected).
pub fn plot(run: &Run, width: u32, height: u32) -> Result<String, String> {
    let mut svg = String::new();
    draw(run, &mut svg, width, height).map_err(|e| format!("cannot draw the plot: {e}"))?;
    Ok(svg)
}

fn span(values: impl Iterator<Item = f64>, floor: f64) -> (f64, f64) {
    let (lo, hi) = values.filter(|v| v.is_finite()).fold((-floor, floor), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn draw(run: &Run, svg: &mut String, width: u32, height: u32) -> Result<(), Box<dyn std::error::Error>> {
    let rows = &run.trace.rows;
    let t_end = run.trace.final_time.max(run.trace.period);
    let root = SVGBackend::with_string(svg, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(height * 3 / 5);
    let title = format!(
        "{} — {} loop{}",
        run.scenario.name,
        if run.open_loop { "open" } else { "closed" },
        run.scenario.description.as_ref().map_or(String::new(), |d| format!(": {d}"))
    );

    let gate = run.gate_limit.to_degrees();
    let angles = rows.iter().flat_map(|r| [r.tilt.to_degrees(), r.arm.to_degrees()]);
    let (lo, hi) = span(angles, gate.min(180.0) * 1.1);
    let mut chart = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart.configure_mesh().x_desc("time (s)").y_desc("angle (°)").draw()?;
    chart
        .draw_series(LineSeries::new(rows.iter().map(|r| (r.t, r.tilt.to_degrees())), RED.stroke_width(2)))?
        .label("tilt")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], RED));
    chart
        .draw_series(LineSeries::new(rows.iter().map(|r| (r.t, r.arm.to_degrees())), BLUE))?
        .label("arm angle")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLUE));
    for g in [gate, -gate] {
        if g > lo && g < hi {
            chart.draw_series(DashedLineSeries::new([(0.0, g), (t_end, g)], 6, 4, BLACK.into()))?;
        }
    }
    chart
        .draw_series(std::iter::once(PathElement::new([(0.0, 0.0), (0.0, 0.0)], BLACK)))?
        .label(format!("gate ±{gate:.1}° (dashed)"));
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;

    let signed_duty = |r: &crate::sim::TraceRow| {
        let a = &r.actuation;
        let sign = match (a.in1, a.in2) {
            (true, false) => 1.0,
            (false, true) => -1.0,
            _ => 0.0,
        };
        100.0 * sign * a.duty
    };
    let mut chart = ChartBuilder::on(&bottom)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_end, -110.0..110.0)?;
    chart.configure_mesh().x_desc("time (s)").y_desc("%").draw()?;
    chart
        .draw_series(LineSeries::new(rows.iter().map(|r| (r.t, signed_duty(r))), GREEN.stroke_width(2)))?
        .label("duty, signed by direction")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], GREEN));
    if rows.iter().any(|r| r.probe.command.is_some()) {
        let cmd = rows.iter().filter_map(|r| r.probe.command.map(|c| (r.t, (100.0 * c).clamp(-110.0, 110.0))));
        chart
            .draw_series(LineSeries::new(cmd, MAGENTA))?
            .label("command")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], MAGENTA));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}
