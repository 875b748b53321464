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

/// One line of a panel.
pub struct Series {
    pub label: String,
    pub values: Vec<f64>,
    /// Sliders 4–6 are dashed and thinner: on a symmetric rig they lie on top of 1–3.
    pub dashed: bool,
}

/// One chart of a picture.
pub struct Panel {
    pub title: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// The six slider series of `rows`, `pick(row)` the six values at a sample, named `{name}{i}`.
pub fn slider_series<R>(name: &str, rows: &[R], pick: impl Fn(&R) -> [f64; 6]) -> Vec<Series> {
    (0..6)
        .map(|i| Series {
            label: format!("{name}{}", i + 1),
            values: rows.iter().map(|r| pick(r)[i]).collect(),
            dashed: i >= 3,
        })
        .collect()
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
    let panel = Panel {
        title: title.to_string(),
        y_label: y_label.to_string(),
        series: slider_series(series_name, rows, pick),
    };
    panels(path, None, &samples.time, &[panel], false)
}

/// One PNG of panels side by side over `time`, each with its own caption, under an overall
/// `title` if given; with `shared_y` every panel has the same value range, so that they compare
/// by eye.
pub fn panels(path: &Path, title: Option<&str>, time: &[f64], panels: &[Panel], shared_y: bool) -> Result<(), String> {
    if time.len() < 2 {
        return Err(format!("{}: a plot needs two samples or more, the motion has one", path.display()));
    }
    let error = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut ranges = Vec::with_capacity(panels.len());
    for panel in panels {
        let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
        for series in &panel.series {
            for (t, &v) in time.iter().zip(&series.values) {
                if !v.is_finite() {
                    return Err(format!(
                        "{}: {} is {v} at t = {}",
                        path.display(),
                        series.label,
                        psu6_model::display_time(*t)
                    ));
                }
                low = low.min(v);
                high = high.max(v);
            }
        }
        ranges.push((low, high));
    }
    if shared_y {
        let low = ranges.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        let high = ranges.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
        ranges.iter_mut().for_each(|r| *r = (low, high));
    }
    font()?;
    let (t0, t1) = (time[0], *time.last().expect("two samples"));
    let root = BitMapBackend::new(path, (1000 * panels.len() as u32, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(&e))?;
    let root = match title {
        Some(title) => root.titled(title, ("sans-serif", 28)).map_err(|e| error(&e))?,
        None => root,
    };
    for ((area, panel), (low, high)) in root.split_evenly((1, panels.len())).iter().zip(panels).zip(ranges) {
        // A constant series still gets a visible band around it.
        let margin = 0.05 * (high - low).max(1e-6 * high.abs().max(low.abs()).max(1.0));
        let (y0, y1) = (low - margin, high + margin);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(90)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(|e| error(&e))?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(&panel.y_label)
            .label_style(("sans-serif", 16))
            .x_label_formatter(&|t| tick_label(*t, t1 - t0))
            .y_label_formatter(&|v| tick_label(*v, y1 - y0))
            .draw()
            .map_err(|e| error(&e))?;
        for (i, series) in panel.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            let points: Vec<(f64, f64)> = time.iter().copied().zip(series.values.iter().copied()).collect();
            let label = series.label.clone();
            if series.dashed {
                chart
                    .draw_series(DashedLineSeries::new(points, 10, 8, color.stroke_width(2)))
                    .map_err(|e| error(&e))?
                    .label(label)
                    .legend(move |(x, y)| {
                        plotters::element::DashedPathElement::new(
                            vec![(x, y), (x + 20, y)],
                            7,
                            5,
                            color.stroke_width(2),
                        )
                    });
            } else {
                chart
                    .draw_series(LineSeries::new(points, color.stroke_width(4)))
                    .map_err(|e| error(&e))?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(4)));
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
    }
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
