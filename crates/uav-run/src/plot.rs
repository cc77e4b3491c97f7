//! PNG plots: panels of line series with optional spread bands, drawn with plotters and a
//! bundled font so that no system font library is needed.

use std::path::Path;
use std::sync::Once;

use crate::error::{Context, Result, RunError};
use plotters::prelude::*;
use plotters::style::FontStyle;

/// DejaVu Sans Mono (see `assets/DejaVu-LICENSE`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSansMono.ttf");
const FAMILY: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bundled file is a valid TrueType font; a failure here is a packaging bug.
        if plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            eprintln!("warning: the bundled plot font could not be loaded; plots will have no text");
        }
    });
}

/// One line, with an optional band (e.g. the spread across seeds).
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Lower and upper edges of the band at the same `x` values.
    pub band: Option<(Vec<f64>, Vec<f64>)>,
}

/// One chart.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// X-axis label.
    pub x_label: String,
    /// Y-axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Draw with equal scales on both axes (trajectories seen from above).
    pub equal_axes: bool,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(60, 60, 60),
];

fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if let Some((lo, hi)) = &s.band {
            for v in lo.iter().chain(hi).filter(|v| v.is_finite()) {
                y0 = y0.min(*v);
                y1 = y1.max(*v);
            }
        }
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64| {
        let d = if b - a > 1e-12 { 0.05 * (b - a) } else { 0.5 + a.abs() * 0.05 };
        (a - d, b + d)
    };
    let (mut xr, mut yr) = (pad(x0, x1), pad(y0, y1));
    if panel.equal_axes {
        let (w, h) = (xr.1 - xr.0, yr.1 - yr.0);
        if w > h {
            let c = 0.5 * (yr.0 + yr.1);
            yr = (c - 0.5 * w, c + 0.5 * w);
        } else {
            let c = 0.5 * (xr.0 + xr.1);
            xr = (c - 0.5 * h, c + 0.5 * h);
        }
    }
    (xr, yr)
}

/// Draws `panels` side by side in `columns` columns into a PNG of `width` x `height`
/// pixels at `path` (written through a temporary file and a rename).
pub fn write_png(path: &Path, panels: &[Panel], columns: usize, width: u32, height: u32) -> Result<()> {
    register_font();
    // The encoder picks the format from the extension, so the temporary name ends in .png.
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "plot.png".into());
    let tmp = path.with_file_name(format!(".{name}.partial.png"));
    {
        let root = BitMapBackend::new(&tmp, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| RunError::failed(format!("plot: {e}")))?;
        let columns = columns.max(1);
        let rows = panels.len().div_ceil(columns).max(1);
        let areas = root.split_evenly((rows, columns));
        for (panel, area) in panels.iter().zip(areas) {
            let ((x0, x1), (y0, y1)) = bounds(panel);
            let mut chart = ChartBuilder::on(&area)
                .caption(&panel.title, (FAMILY, 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| RunError::failed(format!("plot: {e}")))?;
            chart
                .configure_mesh()
                .x_desc(&panel.x_label)
                .y_desc(&panel.y_label)
                .label_style((FAMILY, 13))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| RunError::failed(format!("plot: {e}")))?;
            for (i, s) in panel.series.iter().enumerate() {
                let color = COLORS[i % COLORS.len()];
                if let Some((lo, hi)) = &s.band {
                    let mut poly: Vec<(f64, f64)> = s.points.iter().zip(hi).map(|(&(x, _), &h)| (x, h)).collect();
                    poly.extend(s.points.iter().zip(lo).rev().map(|(&(x, _), &l)| (x, l)));
                    chart
                        .draw_series(std::iter::once(Polygon::new(poly, color.mix(0.18))))
                        .map_err(|e| RunError::failed(format!("plot: {e}")))?;
                }
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), color.stroke_width(2)))
                    .map_err(|e| RunError::failed(format!("plot: {e}")))?
                    .label(s.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
            }
            if panel.series.iter().any(|s| !s.label.is_empty()) {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.3))
                    .label_font((FAMILY, 13))
                    .draw()
                    .map_err(|e| RunError::failed(format!("plot: {e}")))?;
            }
        }
        root.present().map_err(|e| RunError::failed(format!("plot: {e}")))?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}

/// The trailing moving average over `window` entries (shorter at the start).
pub fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(values.len());
    let mut sum = 0.0;
    for (i, v) in values.iter().enumerate() {
        sum += v;
        if i >= window {
            sum -= values[i - window];
        }
        out.push(sum / (i + 1).min(window) as f64);
    }
    out
}

/// One group of stacked bars (e.g. one controller), its segments bottom to top.
#[derive(Debug, Clone, Default)]
pub struct BarGroup {
    /// Label under the bar.
    pub label: String,
    /// Segment heights, in the order of the chart's segment names.
    pub segments: Vec<f64>,
}

/// One chart of stacked bars.
#[derive(Debug, Clone, Default)]
pub struct BarPanel {
    /// Title above the chart.
    pub title: String,
    /// Y-axis label.
    pub y_label: String,
    /// Names of the segments (the legend), bottom to top.
    pub segment_names: Vec<String>,
    /// The bars, left to right.
    pub groups: Vec<BarGroup>,
    /// Top of the y axis.
    pub y_max: f64,
}

/// Draws stacked bar charts side by side (like the thesis's landing success figures) into
/// a PNG at `path`, through a temporary file and a rename.
pub fn write_bars_png(path: &Path, panels: &[BarPanel], width: u32, height: u32) -> Result<()> {
    register_font();
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "bars.png".into());
    let tmp = path.with_file_name(format!(".{name}.partial.png"));
    {
        let root = BitMapBackend::new(&tmp, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| RunError::failed(format!("plot: {e}")))?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (panel, area) in panels.iter().zip(areas) {
            let n = panel.groups.len().max(1);
            let labels: Vec<String> = panel.groups.iter().map(|g| g.label.clone()).collect();
            let mut chart = ChartBuilder::on(&area)
                .caption(&panel.title, (FAMILY, 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0.0..panel.y_max)
                .map_err(|e| RunError::failed(format!("plot: {e}")))?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n)
                .x_label_formatter(&|x| {
                    let i = x.round();
                    if (x - i).abs() < 1e-6 && i >= 0.0 {
                        labels.get(i as usize).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .y_desc(&panel.y_label)
                .label_style((FAMILY, 13))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| RunError::failed(format!("plot: {e}")))?;
            for (k, seg) in panel.segment_names.iter().enumerate() {
                let color = COLORS[k % COLORS.len()];
                let rects: Vec<Rectangle<(f64, f64)>> = panel
                    .groups
                    .iter()
                    .enumerate()
                    .map(|(i, g)| {
                        let base: f64 = g.segments.iter().take(k).sum();
                        let top = base + g.segments.get(k).copied().unwrap_or(0.0);
                        Rectangle::new([(i as f64 - 0.3, base), (i as f64 + 0.3, top)], color.filled())
                    })
                    .collect();
                chart
                    .draw_series(rects)
                    .map_err(|e| RunError::failed(format!("plot: {e}")))?
                    .label(seg.clone())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled()));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .label_font((FAMILY, 13))
                .draw()
                .map_err(|e| RunError::failed(format!("plot: {e}")))?;
        }
        root.present().map_err(|e| RunError::failed(format!("plot: {e}")))?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_is_trailing() {
        assert_eq!(moving_average(&[1.0, 3.0, 5.0, 7.0], 2), vec![1.0, 2.0, 4.0, 6.0]);
    }

    #[test]
    fn writes_a_non_trivial_png() {
        let dir = std::env::temp_dir().join(format!("uav-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.png");
        let s = Series {
            label: "a".into(),
            points: (0..50).map(|i| (i as f64, (i as f64 / 5.0).sin())).collect(),
            band: Some(((0..50).map(|_| -0.5).collect(), (0..50).map(|_| 0.5).collect())),
        };
        let panel = Panel {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![s],
            ..Default::default()
        };
        write_png(&path, &[panel.clone(), panel], 2, 800, 300).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(bytes.len() > 5_000, "{} bytes", bytes.len());
        std::fs::remove_dir_all(&dir).ok();
    }
}
