//! Figures: data in, SVG and PNG files out.
//!
//! This module owns the study's figures and nothing else: it reads no file and knows no stage
//! and no CLI. A caller builds a [`Figure`] — by hand from [`Panel`]s and [`Series`], with one of
//! the builders in [`figures`] (collision snapshots, ejection-angle histograms, the v*
//! histogram with its fitted curves, the angle–speed scatter, splash-function lines with error
//! bars), or from the results as `io` reads them: [`study`] (Fig 1–4, the time windows' tails,
//! the splash-function overview, from the fits, the weighted distributions and the injections)
//! and [`splash_function`] (the `sf_*` figures of a splash-function file) — and hands it to
//! [`write_figure`], which writes `STEM.svg` and `STEM.png`, each atomically (a temporary file in
//! the same folder, then a rename).
//!
//! How it draws: `plotters` writes the SVG; the PNG is that SVG rendered by `resvg` with the
//! DejaVu Sans font compiled into the program (`DejaVuSans.ttf` beside this file, licence in
//! `LICENSE-DejaVu.txt`), so no system font is needed and the PNG's text is the SVG's text.
//! (plotters' own bitmap text path misplaces glyphs horizontally.) The SVG names the same family.
//!
//! Sizes are in logical pixels ([`Figure::panel_size`]); the PNG is rendered at
//! [`Figure::png_scale`] times that. Internally the SVG is drawn on a canvas
//! [`SUPERSAMPLE`] times larger (its `viewBox`) so that circle radii and line positions are not
//! rounded to whole logical pixels.

pub mod figures;
mod png;
mod render;
pub mod splash_function;
pub mod study;
#[cfg(test)]
mod tests;

use std::ffi::OsString;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

pub use png::svg_to_png;
pub use render::render_svg;

/// Factor between the SVG's internal drawing units and its logical size (see the module doc).
pub const SUPERSAMPLE: u32 = 4;

/// The font family written into the SVG and loaded, embedded, for the PNG.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// What went wrong while making a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The data handed in cannot be drawn (mismatched lengths, no panel, empty window…).
    #[error("cannot draw figure: {0}")]
    InvalidData(String),
    /// plotters failed while drawing.
    #[error("drawing the figure failed: {0}")]
    Draw(String),
    /// The SVG could not be parsed for rendering (a bug in this module if it happens).
    #[error("rendering the SVG to PNG failed: {0}")]
    Render(String),
    /// Writing a file failed.
    #[error("cannot write {path}: {source} (check that the folder exists and is writable)")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// A colour, 8 bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Black.
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    /// Mid grey.
    pub const GREY: Rgb = Rgb(128, 128, 128);
    /// A qualitative palette (colour-blind safe, Okabe–Ito), for series without a colour of their own.
    pub const PALETTE: [Rgb; 7] = [
        Rgb(0, 114, 178),
        Rgb(213, 94, 0),
        Rgb(0, 158, 115),
        Rgb(204, 121, 167),
        Rgb(230, 159, 0),
        Rgb(86, 180, 233),
        Rgb(0, 0, 0),
    ];

    /// The `i`-th palette colour, cycling.
    pub fn palette(i: usize) -> Rgb {
        Self::PALETTE[i % Self::PALETTE.len()]
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid polyline through the points.
    Line,
    /// A dashed polyline through the points.
    Dashed,
    /// A marker (filled disc) at each point.
    Points,
    /// Filled bars: `x` holds the bin edges (one more than `y`).
    Bars,
    /// A histogram outline: `x` holds the bin edges (one more than `y`).
    Steps,
}

/// One data series of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry; `None` leaves the series out of the legend.
    pub label: Option<String>,
    /// Abscissae, or bin edges for [`Style::Bars`] and [`Style::Steps`].
    pub x: Vec<f64>,
    /// Ordinates (one per point or per bin).
    pub y: Vec<f64>,
    /// Optional symmetric error of each `y`, drawn as vertical error bars.
    pub y_err: Option<Vec<f64>>,
    /// How it is drawn.
    pub style: Style,
    /// Its colour.
    pub color: Rgb,
    /// Line width, or marker radius for [`Style::Points`], in logical pixels.
    pub width: f64,
    /// Opacity, 0..=1 (bars and markers; lines are drawn opaque).
    pub opacity: f64,
}

impl Series {
    /// A series of points `(x, y)` with a style, black, width 1.5 (markers radius 2.5).
    pub fn new(label: Option<&str>, points: &[(f64, f64)], style: Style) -> Series {
        Series {
            label: label.map(str::to_owned),
            x: points.iter().map(|p| p.0).collect(),
            y: points.iter().map(|p| p.1).collect(),
            y_err: None,
            style,
            color: Rgb::BLACK,
            width: if style == Style::Points { 2.5 } else { 1.5 },
            opacity: if style == Style::Bars { 0.35 } else { 1.0 },
        }
    }

    /// A histogram (`edges.len() == values.len() + 1`) drawn as [`Style::Steps`] or [`Style::Bars`].
    pub fn histogram(label: Option<&str>, edges: &[f64], values: &[f64], style: Style) -> Series {
        Series {
            x: edges.to_vec(),
            y: values.to_vec(),
            ..Series::new(label, &[], style)
        }
    }

    /// Sets the colour.
    pub fn color(mut self, color: Rgb) -> Series {
        self.color = color;
        self
    }

    /// Sets the line width (or marker radius), logical pixels.
    pub fn width(mut self, width: f64) -> Series {
        self.width = width;
        self
    }

    /// Sets the opacity.
    pub fn opacity(mut self, opacity: f64) -> Series {
        self.opacity = opacity;
        self
    }

    /// Adds symmetric y errors (one per point).
    pub fn y_err(mut self, err: &[f64]) -> Series {
        self.y_err = Some(err.to_vec());
        self
    }
}

/// One axis of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The label, with its unit, e.g. "ejection angle θe (deg)".
    pub label: String,
    /// The range shown; `None` fits the data (with a margin).
    pub range: Option<(f64, f64)>,
    /// Logarithmic scale (non-positive values are drawn at the axis' lower end).
    pub log: bool,
}

impl Axis {
    /// A linear axis fitted to the data.
    pub fn linear(label: &str) -> Axis {
        Axis {
            label: label.to_owned(),
            range: None,
            log: false,
        }
    }

    /// A logarithmic axis fitted to the data.
    pub fn log(label: &str) -> Axis {
        Axis {
            log: true,
            ..Axis::linear(label)
        }
    }

    /// Sets the range shown.
    pub fn range(mut self, lo: f64, hi: f64) -> Axis {
        self.range = Some((lo, hi));
        self
    }
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendPos {
    /// No legend.
    None,
    /// The corner where the legend hides the least data.
    Auto,
    /// Inside the plot, upper right corner.
    UpperRight,
    /// Inside the plot, upper left corner.
    UpperLeft,
    /// Inside the plot, lower right corner.
    LowerRight,
    /// Inside the plot, lower left corner.
    LowerLeft,
}

/// One x–y panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the panel, e.g. "(a) rebound".
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Series, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Legend placement.
    pub legend: LegendPos,
}

/// Role of a grain in a snapshot, which sets how it is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GrainRole {
    /// A bed grain that has not been ejected: outlined circle.
    Bed,
    /// The incident (injected) grain: filled black.
    Incident,
    /// A grain ejected from the bed: filled grey.
    Ejected,
}

/// A grain in a snapshot: centre and diameter in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Horizontal centre position (m).
    pub x: f64,
    /// Vertical centre position (m).
    pub z: f64,
    /// Diameter (m).
    pub d: f64,
    /// How it is drawn.
    pub role: GrainRole,
}

/// One time frame of a collision.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Panel title, e.g. "t = 0.5 ms".
    pub title: String,
    /// The grains (those outside the window are clipped).
    pub grains: Vec<Disk>,
    /// The ejection height z0 (m), drawn as a dashed horizontal line.
    pub z0: Option<f64>,
}

/// Snapshots of one collision: frames drawn with equal aspect ratio in a common window.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshots {
    /// The frames, one panel each.
    pub frames: Vec<Frame>,
    /// Horizontal window (m).
    pub x_range: (f64, f64),
    /// Vertical window (m).
    pub z_range: (f64, f64),
}

/// What a figure shows.
#[derive(Debug, Clone, PartialEq)]
pub enum Content {
    /// x–y panels.
    Panels(Vec<Panel>),
    /// Collision snapshots (axes in mm).
    Snapshots(Snapshots),
}

/// A figure: panels laid out on a grid, with an optional overall title.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above all panels.
    pub title: Option<String>,
    /// Panels per row (rows follow).
    pub columns: usize,
    /// Size of one panel, logical pixels. For snapshots only the width counts: the height follows
    /// from the equal aspect ratio.
    pub panel_size: (u32, u32),
    /// PNG pixels per logical pixel.
    pub png_scale: f32,
    /// The panels.
    pub content: Content,
}

impl Figure {
    /// A figure of x–y panels, `columns` per row, 560×400 logical pixels each, PNG at 2×.
    pub fn panels(title: Option<&str>, columns: usize, panels: Vec<Panel>) -> Figure {
        Figure {
            title: title.map(str::to_owned),
            columns,
            panel_size: (560, 400),
            png_scale: 2.0,
            content: Content::Panels(panels),
        }
    }

    /// The figure's logical size (width, height) in pixels, as written into the SVG.
    pub fn size(&self) -> Result<(u32, u32), PlotError> {
        render::layout(self).map(|l| l.size)
    }

    /// The PNG's size in pixels.
    pub fn png_size(&self) -> Result<(u32, u32), PlotError> {
        let (w, h) = self.size()?;
        Ok(png::scaled_size((w, h), self.png_scale))
    }
}

/// Renders `fig` and writes `STEM.svg` and `STEM.png` (each atomically). The folder must exist.
pub fn write_figure(path_stem: &Path, fig: &Figure) -> Result<(), PlotError> {
    let svg = render_svg(fig)?;
    let png = svg_to_png(&svg, fig.png_scale)?;
    write_atomic(&with_suffix(path_stem, ".svg"), svg.as_bytes())?;
    write_atomic(&with_suffix(path_stem, ".png"), &png)?;
    Ok(())
}

/// `stem` with `suffix` appended to its file name (a stem may itself contain dots).
fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s: OsString = stem.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// Writes `bytes` to a temporary file beside `path`, syncs it, then renames it over `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let io_err = |source| PlotError::Io {
        path: path.to_owned(),
        source,
    };
    let name = path
        .file_name()
        .ok_or_else(|| PlotError::InvalidData(format!("{} has no file name", path.display())))?;
    let mut tmp_name = OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(io_err)
}
