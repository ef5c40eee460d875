//! Plots (PNG and SVG) with plotters, rendered without system libraries: text uses a TrueType
//! font found at run time (`$HAGA_FONT`, else DejaVu Sans from Debian's `fonts-dejavu-core`,
//! which `.ci/run` installs), bitmaps are encoded with the `image` crate.

use anyhow::{Result, anyhow, bail};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Font files tried when `$HAGA_FONT` is not set.
const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

static FONT: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the plot font once; an error says how to get one.
pub fn ensure_font() -> Result<()> {
    FONT.get_or_init(|| {
        let path: Option<PathBuf> =
            std::env::var_os("HAGA_FONT")
                .map(PathBuf::from)
                .or_else(|| {
                    FONT_CANDIDATES
                        .iter()
                        .map(PathBuf::from)
                        .find(|p| p.exists())
                });
        let Some(path) = path else {
            return Err(
                "no TrueType font for plot labels: install fonts-dejavu-core \
                        (apt-get install fonts-dejavu-core) or set HAGA_FONT to a .ttf file"
                    .into(),
            );
        };
        let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("{}: not a usable TrueType font", path.display()))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// Colours for categories (clusters, series), readable on white.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Colour number `i` (cycling).
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// Draws the whole figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Draws the same figure to `stem.png` and `stem.svg`, each written atomically.
pub fn png_and_svg(stem: &Path, size: (u32, u32), fig: &impl Figure) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        fig.draw(&root)?;
        root.present()
            .map_err(|e| anyhow!("drawing {}: {e:?}", png.display()))?;
    }
    let img = image::RgbImage::from_raw(size.0, size.1, buf)
        .ok_or_else(|| anyhow!("internal: plot buffer has the wrong size"))?;
    crate::cmd::write_output(&png, &crate::images::png_bytes(&img)?)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        fig.draw(&root)?;
        root.present()
            .map_err(|e| anyhow!("drawing {}: {e:?}", svg.display()))?;
    }
    crate::cmd::write_output(&svg, text.as_bytes())?;
    Ok(vec![png, svg])
}

/// A white page with a title across its top (22 px), and the area below it for the panels
/// of a multi-panel figure.
pub fn titled_page<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
    root.fill(&WHITE).map_err(pe)?;
    root.titled(title, ("sans-serif", 22)).map_err(pe)
}

/// Turns a plotters error into anyhow.
pub fn pe<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting: {e:?}")
}

/// A padded range around values (never empty).
pub fn range_of(values: impl Iterator<Item = f64>) -> Result<std::ops::Range<f64>> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        bail!("nothing to plot");
    }
    let pad = ((hi - lo) * 0.06).max(1e-6);
    Ok(lo - pad..hi + pad)
}

/// The indices of the comma-separated DOF names `spec` among `names` (e.g. a model's or a
/// skeleton's joint DOFs, as `haga info` lists them); `what` names the list in the error.
pub fn pick_dofs(names: &[String], spec: &str, what: &str) -> Result<Vec<usize>> {
    let mut picked = Vec::new();
    for name in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let i = names.iter().position(|n| n == name).ok_or_else(|| {
            anyhow!("--dofs: {what} has no joint DOF `{name}` (`haga info --asf FILE` lists them)")
        })?;
        picked.push(i);
    }
    Ok(picked)
}

/// Draws `chart`'s series legend at `position`, in the one style every figure uses.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(pe)
}

/// Draws `points` as a line `width` pixels wide in `col`, with `label` in the legend.
pub fn labelled_line<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    points: impl IntoIterator<Item = CT::From>,
    col: RGBColor,
    width: u32,
    label: impl Into<String>,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
    CT::From: Clone + 'static,
{
    chart
        .draw_series(LineSeries::new(points, col.stroke_width(width)))
        .map_err(pe)?
        .label(label)
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col));
    Ok(())
}
