//! `sim.svg`: the run drawn with plotters' SVG backend (no font files needed: SVG text is drawn
//! by the viewer).
//!
//! Three panels over time: the tilt (unwrapped, degrees) with the tolerance gate's limits dashed;
//! the arm angle (degrees); the controller's command and the duty on the enable pin, percent
//! (signed by direction).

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

/// The tilt, unwrapped so that a fallen, swinging rod draws as a continuous curve, degrees.
fn unwrapped_tilt(rows: &[crate::sim::TraceRow]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(rows.len());
    let mut offset = 0.0;
    let mut prev: Option<f64> = None;
    for r in rows {
        if let Some(p) = prev {
            let jump = r.tilt - p;
            if jump > std::f64::consts::PI {
                offset -= std::f64::consts::TAU;
            } else if jump < -std::f64::consts::PI {
                offset += std::f64::consts::TAU;
            }
        }
        prev = Some(r.tilt);
        out.push((r.t, (r.tilt + offset).to_degrees()));
    }
    out
}

fn draw(run: &Run, svg: &mut String, width: u32, height: u32) -> Result<(), Box<dyn std::error::Error>> {
    let rows = &run.trace.rows;
    let t_end = run.trace.final_time.max(run.trace.period);
    let root = SVGBackend::with_string(svg, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((3, 1));
    let title = format!("{}: {} loop", run.scenario.name, if run.open_loop { "open" } else { "closed" });

    let gate = run.gate_limit.to_degrees();
    let tilt = unwrapped_tilt(rows);
    let (lo, hi) = span(tilt.iter().map(|p| p.1), gate.min(180.0) * 1.2);
    let mut chart = ChartBuilder::on(&panels[0])
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(25)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart.configure_mesh().y_desc("tilt (°)").draw()?;
    chart
        .draw_series(LineSeries::new(tilt, RED.stroke_width(2)))?
        .label("tilt from upright")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], RED));
    for (i, g) in [gate, -gate].into_iter().enumerate() {
        if g > lo && g < hi {
            let line = chart.draw_series(DashedLineSeries::new([(0.0, g), (t_end, g)], 6, 4, BLACK.into()))?;
            if i == 0 {
                line.label(format!("gate ±{gate:.1}°")).legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK));
            }
        }
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;

    let arm: Vec<(f64, f64)> = rows.iter().map(|r| (r.t, r.arm.to_degrees())).collect();
    let (lo, hi) = span(arm.iter().map(|p| p.1), 10.0);
    let mut chart = ChartBuilder::on(&panels[1])
        .margin(8)
        .x_label_area_size(25)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart.configure_mesh().y_desc("arm angle (°)").draw()?;
    chart
        .draw_series(LineSeries::new(arm, BLUE.stroke_width(2)))?
        .label("arm angle")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLUE));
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
    let mut chart = ChartBuilder::on(&panels[2])
        .margin(8)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, -110.0..110.0)?;
    chart.configure_mesh().x_desc("time (s)").y_desc("%").draw()?;
    if rows.iter().any(|r| r.probe.command.is_some()) {
        let cmd = rows.iter().filter_map(|r| r.probe.command.map(|c| (r.t, (100.0 * c).clamp(-110.0, 110.0))));
        chart
            .draw_series(LineSeries::new(cmd, MAGENTA.stroke_width(3)))?
            .label("command")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], MAGENTA));
    }
    chart
        .draw_series(LineSeries::new(rows.iter().map(|r| (r.t, signed_duty(r))), GREEN.stroke_width(1)))?
        .label("duty, signed by direction")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], GREEN));
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}
