//! SVG figures (plotters' SVG backend), shared by every command that draws.
//!
//! A [`Figure`] is a title, two axis labels and a list of [`Series`]; the axis
//! ranges come from the data (with a small margin), optionally with equal scales
//! on both axes (for paths and arms in the plane). Series kinds:
//! [`Kind::Line`] (one polyline), [`Kind::Points`] (dots), [`Kind::Circles`]
//! (centre and radius in data units, e.g. obstacles) and [`Kind::Polylines`]
//! (several polylines in one colour, e.g. arm snapshots). Labelled series appear
//! in the legend. [`Figure::log_x`] puts the x axis on a log10 scale (for
//! percentile curves in HdrHistogram style).
//!
//! ```no_run
//! use pursuit_client::plot::{Figure, palette};
//! let mut fig = Figure::new("path", "x (mm)", "y (mm)").equal_aspect(true);
//! fig.line("truth", palette(0), vec![(0.0, 0.0), (10.0, 5.0)]);
//! fig.circles("obstacles", palette(1), vec![((5.0, 5.0), 2.0)]);
//! fig.write_svg(std::path::Path::new("out.svg")).expect("writes");
//! ```

use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A colour, 8 bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    fn plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// Ten distinguishable colours (Tableau 10), cycled by index.
pub fn palette(i: usize) -> Rgb {
    const P: [Rgb; 10] = [
        Rgb(31, 119, 180),
        Rgb(255, 127, 14),
        Rgb(44, 160, 44),
        Rgb(214, 39, 40),
        Rgb(148, 103, 189),
        Rgb(140, 86, 75),
        Rgb(227, 119, 194),
        Rgb(127, 127, 127),
        Rgb(188, 189, 34),
        Rgb(23, 190, 207),
    ];
    P[i % P.len()]
}

/// What a series draws.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// One polyline through the points.
    Line(Vec<(f64, f64)>),
    /// A dot at each point.
    Points(Vec<(f64, f64)>),
    /// Circle outlines: (centre, radius), data units.
    Circles(Vec<((f64, f64), f64)>),
    /// Several polylines in the same style.
    Polylines(Vec<Vec<(f64, f64)>>),
}

/// One series: a kind, a colour and an optional legend label.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (none: not in the legend).
    pub label: Option<String>,
    /// Colour.
    pub color: Rgb,
    /// What to draw.
    pub kind: Kind,
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing finite to draw.
    #[error("figure {path}: no finite data to draw")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The backend failed (I/O or drawing).
    #[error("cannot write figure {path}: {message}")]
    Draw {
        /// The file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

/// Where the legend goes (inside the plot area).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// Upper left corner (default).
    #[default]
    UpperLeft,
    /// Upper right corner.
    UpperRight,
    /// Lower left corner.
    LowerLeft,
    /// Lower right corner.
    LowerRight,
}

/// A 2-D figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Caption.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Same scale on both axes.
    pub equal_aspect: bool,
    /// Pixel size (width, height); default 800 x 600.
    pub size: (u32, u32),
    /// Fixed y range (default: from the data), e.g. to leave room for the legend.
    pub y_range: Option<(f64, f64)>,
    /// Legend corner.
    pub legend: Legend,
    /// Logarithmic (base 10) x axis: non-positive x values are dropped, ticks are
    /// labelled with the values themselves (1, 10, 100, ...).
    pub log_x: bool,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

const MARGIN: u32 = 15;
const X_LABEL_AREA: u32 = 45;
const Y_LABEL_AREA: u32 = 65;
const CAPTION: u32 = 40;
/// Segments per drawn circle.
const CIRCLE_SEGMENTS: usize = 72;

impl Figure {
    /// An empty figure.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            equal_aspect: false,
            size: (800, 600),
            y_range: None,
            legend: Legend::UpperLeft,
            log_x: false,
            series: Vec::new(),
        }
    }

    /// Same scale on both axes (paths in the plane).
    pub fn equal_aspect(mut self, on: bool) -> Self {
        self.equal_aspect = on;
        self
    }

    /// Pixel size.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// Fixes the y range (ignored with equal aspect).
    pub fn y_range(mut self, y0: f64, y1: f64) -> Self {
        self.y_range = Some((y0, y1));
        self
    }

    /// Logarithmic x axis.
    pub fn log_x(mut self, on: bool) -> Self {
        self.log_x = on;
        self
    }

    /// Places the legend.
    pub fn legend(mut self, corner: Legend) -> Self {
        self.legend = corner;
        self
    }

    /// Adds a series; an empty `label` keeps it out of the legend.
    pub fn add(&mut self, label: &str, color: Rgb, kind: Kind) -> &mut Self {
        self.series.push(Series {
            label: (!label.is_empty()).then(|| label.to_string()),
            color,
            kind,
        });
        self
    }

    /// Adds a polyline.
    pub fn line(&mut self, label: &str, color: Rgb, pts: Vec<(f64, f64)>) -> &mut Self {
        self.add(label, color, Kind::Line(pts))
    }

    /// Adds dots.
    pub fn points(&mut self, label: &str, color: Rgb, pts: Vec<(f64, f64)>) -> &mut Self {
        self.add(label, color, Kind::Points(pts))
    }

    /// Adds circles (centre, radius in data units).
    pub fn circles(&mut self, label: &str, color: Rgb, c: Vec<((f64, f64), f64)>) -> &mut Self {
        self.add(label, color, Kind::Circles(c))
    }

    /// Adds several polylines in one style.
    pub fn polylines(&mut self, label: &str, color: Rgb, p: Vec<Vec<(f64, f64)>>) -> &mut Self {
        self.add(label, color, Kind::Polylines(p))
    }

    /// The data range `(x0, x1, y0, y1)` with a 5 % margin (and equal scales if
    /// asked); `None` without finite data.
    pub fn ranges(&self) -> Option<(f64, f64, f64, f64)> {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let mut grow = |x: f64, y: f64, r: f64| {
            if x.is_finite() && y.is_finite() && r.is_finite() {
                x0 = x0.min(x - r);
                x1 = x1.max(x + r);
                y0 = y0.min(y - r);
                y1 = y1.max(y + r);
            }
        };
        for s in &self.series {
            match &s.kind {
                Kind::Line(p) | Kind::Points(p) => p.iter().for_each(|&(x, y)| grow(x, y, 0.0)),
                Kind::Circles(c) => c.iter().for_each(|&((x, y), r)| grow(x, y, r.abs())),
                Kind::Polylines(ls) => ls.iter().flatten().for_each(|&(x, y)| grow(x, y, 0.0)),
            }
        }
        if x0 > x1 || y0 > y1 {
            return None;
        }
        let pad = |a: f64, b: f64| {
            let d = (b - a).max(1e-9 * (1.0 + a.abs().max(b.abs())));
            (a - 0.05 * d, b + 0.05 * d)
        };
        let ((mut x0, mut x1), (mut y0, mut y1)) = (pad(x0, x1), pad(y0, y1));
        if let Some((a, b)) = self.y_range.filter(|(a, b)| a < b && !self.equal_aspect) {
            (y0, y1) = (a, b);
        }
        if self.equal_aspect {
            let w = f64::from(self.size.0.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1));
            let h = f64::from(
                self.size
                    .1
                    .saturating_sub(2 * MARGIN + X_LABEL_AREA + CAPTION)
                    .max(1),
            );
            let per_px = ((x1 - x0) / w).max((y1 - y0) / h);
            let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            (x0, x1) = (cx - per_px * w / 2.0, cx + per_px * w / 2.0);
            (y0, y1) = (cy - per_px * h / 2.0, cy + per_px * h / 2.0);
        }
        Some((x0, x1, y0, y1))
    }

    /// Writes the figure as SVG to `path`.
    pub fn write_svg(&self, path: &Path) -> Result<(), PlotError> {
        if !self.log_x {
            return self.draw(path, false);
        }
        // Draw log10(x) on a linear axis, labelled with 10^tick.
        let mut lin = self.clone();
        lin.log_x = false;
        let lg = |p: &[(f64, f64)]| -> Vec<(f64, f64)> {
            p.iter()
                .filter(|(x, _)| *x > 0.0)
                .map(|&(x, y)| (x.log10(), y))
                .collect()
        };
        for s in &mut lin.series {
            s.kind = match &s.kind {
                Kind::Line(p) => Kind::Line(lg(p)),
                Kind::Points(p) => Kind::Points(lg(p)),
                Kind::Polylines(ls) => Kind::Polylines(ls.iter().map(|l| lg(l)).collect()),
                Kind::Circles(c) => Kind::Circles(
                    c.iter()
                        .filter(|((x, _), _)| *x > 0.0)
                        .map(|&((x, y), r)| ((x.log10(), y), r))
                        .collect(),
                ),
            };
        }
        lin.draw(path, true)
    }

    fn draw(&self, path: &Path, pow10_labels: bool) -> Result<(), PlotError> {
        let (x0, x1, y0, y1) = self.ranges().ok_or_else(|| PlotError::Empty {
            path: path.to_path_buf(),
        })?;
        let err = |e: &dyn std::fmt::Display| PlotError::Draw {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let root = SVGBackend::new(path, self.size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        let pow10 = |v: &f64| pow10_label(*v);
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(&self.x_label).y_desc(&self.y_label);
        if pow10_labels {
            mesh.x_label_formatter(&pow10);
        }
        mesh.draw().map_err(|e| err(&e))?;
        for s in &self.series {
            let color = s.color.plotters();
            let style = ShapeStyle::from(&color).stroke_width(2);
            let lines: Vec<Vec<(f64, f64)>> = match &s.kind {
                Kind::Line(p) => vec![finite(p)],
                Kind::Polylines(p) => p.iter().map(|l| finite(l)).collect(),
                Kind::Circles(c) => c.iter().map(|&(o, r)| circle_outline(o, r)).collect(),
                Kind::Points(_) => Vec::new(),
            };
            let anno = if let Kind::Points(p) = &s.kind {
                chart
                    .draw_series(
                        finite(p)
                            .into_iter()
                            .map(|q| Circle::new(q, 3, color.filled())),
                    )
                    .map_err(|e| err(&e))?
            } else {
                chart
                    .draw_series(lines.into_iter().map(|l| PathElement::new(l, style)))
                    .map_err(|e| err(&e))?
            };
            if let Some(label) = &s.label {
                let dot = matches!(s.kind, Kind::Points(_));
                anno.label(label.as_str()).legend(move |(x, y)| {
                    if dot {
                        EmptyElement::at((x + 10, y))
                            + Circle::new((0, 0), 3, color.filled())
                            + PathElement::new(vec![], color)
                    } else {
                        EmptyElement::at((x, y))
                            + Circle::new((0, 0), 0, color)
                            + PathElement::new(vec![(0, 0), (20, 0)], color.stroke_width(3))
                    }
                });
            }
        }
        if self.series.iter().any(|s| s.label.is_some()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(match self.legend {
                    Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                    Legend::UpperRight => SeriesLabelPosition::UpperRight,
                    Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
                    Legend::LowerRight => SeriesLabelPosition::LowerRight,
                })
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
        Ok(())
    }
}

/// The label of a log10 axis tick at `v`: `10^v` at whole decades (an integer
/// from 1 up), none between.
fn pow10_label(v: f64) -> String {
    if (v - v.round()).abs() > 1e-9 {
        return String::new();
    }
    let x = 10f64.powf(v.round());
    if v >= 0.0 {
        format!("{}", x.round())
    } else {
        format!("{x}")
    }
}

/// The finite points of `p` (a NaN would corrupt the SVG path).
fn finite(p: &[(f64, f64)]) -> Vec<(f64, f64)> {
    p.iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect()
}

/// A closed polygon approximating the circle `(centre, r)`.
fn circle_outline((cx, cy): (f64, f64), r: f64) -> Vec<(f64, f64)> {
    (0..=CIRCLE_SEGMENTS)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / CIRCLE_SEGMENTS as f64;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("pursuit-plot-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("temp dir");
        d
    }

    #[test]
    fn writes_svg_with_legend_and_all_kinds() {
        let dir = temp_dir("kinds");
        let path = dir.join("f.svg");
        let mut fig = Figure::new("all kinds", "x (mm)", "y (mm)").equal_aspect(true);
        fig.line("a line", palette(0), vec![(0.0, 0.0), (10.0, 5.0)])
            .points("dots", palette(1), vec![(1.0, 1.0), (2.0, 3.0)])
            .circles("obstacle", palette(2), vec![((5.0, 5.0), 2.0)])
            .polylines("", palette(3), vec![vec![(0.0, 0.0), (1.0, 2.0)]]);
        fig.write_svg(&path).expect("writes");
        let svg = std::fs::read_to_string(&path).expect("reads");
        assert!(svg.starts_with("<svg"));
        for text in ["all kinds", "a line", "dots", "obstacle", "x (mm)"] {
            assert!(svg.contains(text), "missing {text}");
        }
        std::fs::remove_dir_all(dir).expect("cleans up");
    }

    #[test]
    fn equal_aspect_gives_equal_scales() {
        let mut fig = Figure::new("t", "x", "y").equal_aspect(true);
        fig.line("", palette(0), vec![(0.0, 0.0), (100.0, 1.0)]);
        let (x0, x1, y0, y1) = fig.ranges().expect("has data");
        let w = f64::from(800 - 2 * MARGIN - Y_LABEL_AREA);
        let h = f64::from(600 - 2 * MARGIN - X_LABEL_AREA - CAPTION);
        assert!(((x1 - x0) / w - (y1 - y0) / h).abs() < 1e-9);
        assert!(x0 < 0.0 && x1 > 100.0 && y0 < 0.0 && y1 > 1.0);
    }

    #[test]
    fn log_x_labels_decades_and_drops_non_positive_x() {
        let dir = temp_dir("logx");
        let path = dir.join("f.svg");
        let mut fig = Figure::new("log", "1/(1-p)", "us").log_x(true);
        fig.line(
            "curve",
            palette(0),
            vec![(0.0, 1.0), (1.0, 1.0), (1000.0, 5.0)],
        );
        fig.write_svg(&path).expect("writes");
        let svg = std::fs::read_to_string(&path).expect("reads");
        let labels: Vec<&str> = svg.lines().map(str::trim).collect();
        for decade in ["1", "10", "100", "1000"] {
            assert!(labels.contains(&decade), "no label {decade}");
        }
        assert_eq!(pow10_label(2.0), "100");
        assert_eq!(pow10_label(-1.0), "0.1");
        assert_eq!(pow10_label(0.5), "");
        std::fs::remove_dir_all(dir).expect("cleans up");
    }

    #[test]
    fn errors_name_the_file() {
        let fig = Figure::new("empty", "x", "y");
        let e = fig
            .write_svg(Path::new("/nonexistent/empty.svg"))
            .expect_err("empty");
        assert!(e.to_string().contains("/nonexistent/empty.svg"));
        let mut fig = Figure::new("t", "x", "y");
        fig.points(
            "",
            palette(0),
            vec![(0.0, 0.0), (f64::NAN, 1.0), (1.0, 1.0)],
        );
        let e = fig
            .write_svg(Path::new("/nonexistent/dir/f.svg"))
            .expect_err("bad dir");
        assert!(e.to_string().contains("/nonexistent/dir/f.svg"), "{e}");
    }
}
