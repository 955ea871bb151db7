//! SVG → PNG through resvg, with the embedded DejaVu Sans as the only font.

use std::sync::{Arc, OnceLock};

use resvg::{tiny_skia, usvg};

use super::{PlotError, FONT_FAMILY};

/// The font compiled into the program.
static DEJAVU_SANS: &[u8] = include_bytes!("DejaVuSans.ttf");

/// A font database holding only the embedded font, which also stands for every generic family.
fn fontdb() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(DEJAVU_SANS.to_vec());
        db.set_sans_serif_family(FONT_FAMILY);
        db.set_serif_family(FONT_FAMILY);
        db.set_monospace_family(FONT_FAMILY);
        db.set_cursive_family(FONT_FAMILY);
        db.set_fantasy_family(FONT_FAMILY);
        Arc::new(db)
    })
    .clone()
}

/// Parses an SVG with the embedded font (used for rendering, and by tests to check validity).
pub(crate) fn parse_svg(svg: &str) -> Result<usvg::Tree, PlotError> {
    let opt = usvg::Options {
        font_family: FONT_FAMILY.to_owned(),
        fontdb: fontdb(),
        ..usvg::Options::default()
    };
    usvg::Tree::from_str(svg, &opt).map_err(|e| PlotError::Render(e.to_string()))
}

/// The PNG size for a logical size and scale.
pub(crate) fn scaled_size(size: (u32, u32), scale: f32) -> (u32, u32) {
    let s = |v: u32| ((v as f32 * scale).round() as u32).max(1);
    (s(size.0), s(size.1))
}

/// Renders an SVG (its width × height, times `scale`) onto a white background and encodes a PNG.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, PlotError> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(PlotError::InvalidData(format!(
            "PNG scale must be positive, got {scale}"
        )));
    }
    let tree = parse_svg(svg)?;
    let size = tree.size();
    let logical = (size.width().round() as u32, size.height().round() as u32);
    let (w, h) = scaled_size(logical, scale);
    let mut pixmap = tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| PlotError::Render(format!("cannot allocate a {w}×{h} image")))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    let transform =
        tiny_skia::Transform::from_scale(w as f32 / size.width(), h as f32 / size.height());
    resvg::render(&tree, transform, &mut pixmap.as_mut());
    pixmap
        .encode_png()
        .map_err(|e| PlotError::Render(e.to_string()))
}
