//! PNG plots of slider displacements and driving forces, one line per slider (the paper's
//! Figures 6–9).

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use crate::simulate::{Row, Samples};

/// Fonts tried for labels, first found wins (Debian's fonts-dejavu-core ships the first).
const FONTS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Registers a TrueType font as "sans-serif" once (`PSU6_FONT` names another one).
fn font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let candidates: Vec<String> =
                std::env::var("PSU6_FONT").into_iter().chain(FONTS.map(String::from)).collect();
            let bytes = candidates.iter().find_map(|path| std::fs::read(path).ok()).ok_or_else(|| {
                format!("no TrueType font for the plot labels: tried {} (set PSU6_FONT)", candidates.join(", "))
            })?;
            register_font("sans-serif", FontStyle::Normal, Box::leak(bytes.into_boxed_slice()))
                .map_err(|_| "the plot font could not be read".to_string())
        })
        .clone()
}

/// Tick labels with as many decimals as the ticks' spacing needs (about ten over `span`), so
/// that no float noise (`0.30000000000000004`) reaches the axis.
fn tick_label(value: f64, span: f64) -> String {
    let decimals = (-(span / 10.0).log10()).ceil().clamp(0.0, 12.0) as usize;
    let text = format!("{value:.decimals$}");
    // No "-0" for a tick at zero.
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// One PNG: `pick(row)` gives the six slider values at a sample. Sliders 4–6 are dashed.
pub fn six_lines(
    path: &Path,
    title: &str,
    y_label: &str,
    series_name: &str,
    samples: &Samples,
    rows: &[Row],
    pick: impl Fn(&Row) -> [f64; 6],
) -> Result<(), String> {
    if samples.time.len() < 2 {
        return Err(format!("{}: a plot needs two samples or more, the motion has one", path.display()));
    }
    let error = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for (t, row) in samples.time.iter().zip(rows) {
        for (i, v) in pick(row).into_iter().enumerate() {
            if !v.is_finite() {
                return Err(format!(
                    "{}: {series_name}{} is {v} at t = {}",
                    path.display(),
                    i + 1,
                    psu6_model::display_time(*t)
                ));
            }
            low = low.min(v);
            high = high.max(v);
        }
    }
    font()?;
    let (t0, t1) = (samples.time[0], *samples.time.last().expect("two samples"));
    // A constant series still gets a visible band around it.
    let margin = 0.05 * (high - low).max(1e-6 * high.abs().max(low.abs()).max(1.0));
    let (y0, y1) = (low - margin, high + margin);
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(|e| error(&e))?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_label)
        .label_style(("sans-serif", 16))
        .x_label_formatter(&|t| tick_label(*t, t1 - t0))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .draw()
        .map_err(|e| error(&e))?;
    for i in 0..6 {
        let color = Palette99::pick(i).to_rgba();
        let points: Vec<(f64, f64)> = samples.time.iter().zip(rows).map(|(t, row)| (*t, pick(row)[i])).collect();
        let label = format!("{series_name}{}", i + 1);
        // Sliders 4-6 dashed and thinner: on a symmetric rig they lie on top of 1-3.
        if i < 3 {
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(4)))
                .map_err(|e| error(&e))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(4)));
        } else {
            chart
                .draw_series(DashedLineSeries::new(points, 10, 8, color.stroke_width(2)))
                .map_err(|e| error(&e))?
                .label(label)
                .legend(move |(x, y)| {
                    plotters::element::DashedPathElement::new(vec![(x, y), (x + 20, y)], 7, 5, color.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| error(&e))?;
    root.present().map_err(|e| error(&e))
}

#[cfg(test)]
mod tests {
    use super::tick_label;

    #[test]
    fn tick_labels_have_the_decimals_of_their_spacing() {
        assert_eq!(tick_label(0.30000000000000004, 2.0), "0.3");
        assert_eq!(tick_label(1.5, 2.0), "1.5");
        assert_eq!(tick_label(-45.21486972, 60.0), "-45");
        assert_eq!(tick_label(0.8481599999999996, 0.2), "0.85");
        assert_eq!(tick_label(-0.0000001, 0.2), "0.00");
        assert_eq!(tick_label(120.0, 300.0), "120");
    }
}
