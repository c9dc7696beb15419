//! Figures: SVG drawn with plotters, and PNG rasterised from that SVG with resvg in the one
//! font [`FIGURE_FONT`] (Debian's fonts-dejavu-core). A figure is a grid of panels, each a list of
//! layers in data coordinates.

use std::path::Path;

use plotters::prelude::*;

/// The figure font is missing or unusable (found once per process, so it is shared).
#[derive(Debug, Clone, thiserror::Error)]
pub enum FontError {
    /// The font file cannot be read.
    #[error("the figure font {path} cannot be read ({source}): install Debian's fonts-dejavu-core (./scripts/setup does), or set SIMPLE_FONT to a .ttf file")]
    Missing {
        /// The font file looked for.
        path: std::path::PathBuf,
        /// Why it could not be read.
        #[source]
        source: std::sync::Arc<std::io::Error>,
    },
    /// The font file holds no face.
    #[error("{path} holds no usable font face")]
    NoFace {
        /// The font file.
        path: std::path::PathBuf,
    },
}

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// plotters failed to draw into the SVG string.
    #[error("cannot draw the figure: {0}")]
    Draw(#[from] DrawingAreaErrorKind<std::io::Error>),
    /// The figure font is missing or unusable.
    #[error(transparent)]
    Font(#[from] FontError),
    /// resvg could not read the SVG it was given.
    #[error("cannot rasterise the figure: {0}")]
    Svg(#[from] resvg::usvg::Error),
    /// A figure of zero size.
    #[error("the figure is empty")]
    Empty,
    /// PNG encoding failed.
    #[error("cannot encode the PNG: {0}")]
    Png(#[from] png::EncodingError),
    /// Writing a file failed.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// Red, darkened so that thin lines stay legible on white.
pub const RED: Rgb = (200, 30, 30);
/// Near-black rather than pure black, so that it stays distinct from the axes.
pub const BLACK: Rgb = (20, 20, 20);
/// Blue, the second colour beside [`RED`].
pub const BLUE: Rgb = (30, 90, 200);
/// Green, the third colour.
pub const GREEN: Rgb = (20, 150, 60);
/// Grey, for uncertainty bands and de-emphasised layers.
pub const GREY: Rgb = (150, 150, 150);

/// A heat map's cell: (x0, x1, y0, y1) in data coordinates, its fill colour and the caption
/// drawn at its centre (`\n` separates the caption's lines).
pub type Cell = ((f64, f64, f64, f64), Rgb, String);

/// One thing drawn in a panel.
#[derive(Debug, Clone)]
pub enum Layer {
    /// A polyline; `dashed` draws it as short segments.
    Line {
        /// Vertices in data coordinates, in drawing order.
        points: Vec<(f64, f64)>,
        /// Stroke colour.
        color: Rgb,
        /// Stroke width, px.
        width: u32,
        /// Draw every other segment between consecutive points only.
        dashed: bool,
        /// Legend entry; `None` keeps the layer out of the legend.
        label: Option<String>,
    },
    /// Dots of radius `size` px.
    Points {
        /// Centres in data coordinates.
        points: Vec<(f64, f64)>,
        /// Fill colour.
        color: Rgb,
        /// Radius, px.
        size: u32,
        /// Legend entry; `None` keeps the layer out of the legend.
        label: Option<String>,
    },
    /// A filled band between `lower` and `upper` over the same abscissae.
    Band {
        /// Abscissae, shared by both edges.
        x: Vec<f64>,
        /// Lower edge, one value per abscissa.
        lower: Vec<f64>,
        /// Upper edge, one value per abscissa.
        upper: Vec<f64>,
        /// Fill colour, drawn at 25 % opacity.
        color: Rgb,
    },
    /// Filled rectangles with a caption each (a heat map's cells).
    Cells {
        /// The cells, drawn in order.
        cells: Vec<Cell>,
    },
    /// Arrows from (x, y) along (u, v), already scaled to data units.
    Arrows {
        /// (x, y, u, v): tail and displacement, data units.
        arrows: Vec<(f64, f64, f64, f64)>,
        /// Stroke colour.
        color: Rgb,
    },
}

/// A panel: title, axis labels, ranges, layers.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption above the panel.
    pub title: String,
    /// Abscissa label, with its unit.
    pub x_label: String,
    /// Ordinate label, with its unit.
    pub y_label: String,
    /// (min, max) of the abscissa, data units.
    pub x_range: (f64, f64),
    /// (min, max) of the ordinate, data units.
    pub y_range: (f64, f64),
    /// What is drawn, bottom layer first.
    pub layers: Vec<Layer>,
}

/// A grid of panels.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Panels per row; rows are added as needed.
    pub columns: usize,
    /// (width, height) of one panel, px.
    pub panel_size: (u32, u32),
    /// The panels, row by row.
    pub panels: Vec<Panel>,
}

/// The captions' colour.
const BLACK_TEXT: RGBColor = RGBColor(20, 20, 20);

/// The colour of a rate in [0, 1] on a heat map: from a light red (0) through white-ish yellow
/// to a light green (1), light enough that black captions stay legible.
pub fn rate_color(rate: f64) -> Rgb {
    let r = rate.clamp(0.0, 1.0);
    let lerp =
        |a: u8, b: u8, t: f64| (f64::from(a) + (f64::from(b) - f64::from(a)) * t).round() as u8;
    let (low, mid, high) = ((240, 130, 120), (250, 240, 170), (130, 210, 140));
    if r < 0.5 {
        let t = r * 2.0;
        (
            lerp(low.0, mid.0, t),
            lerp(low.1, mid.1, t),
            lerp(low.2, mid.2, t),
        )
    } else {
        let t = (r - 0.5) * 2.0;
        (
            lerp(mid.0, high.0, t),
            lerp(mid.1, high.1, t),
            lerp(mid.2, high.2, t),
        )
    }
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

impl Figure {
    /// The SVG text of the figure.
    pub fn to_svg(&self) -> Result<String, FigureError> {
        let rows = self.panels.len().div_ceil(self.columns.max(1));
        let (w, h) = (
            self.panel_size.0 * self.columns as u32,
            self.panel_size.1 * rows as u32,
        );
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
            root.fill(&WHITE)?;
            let areas = root.split_evenly((rows, self.columns.max(1)));
            for (panel, area) in self.panels.iter().zip(areas.iter()) {
                draw_panel(panel, area)?;
            }
            root.present()?;
        }
        Ok(svg)
    }

    /// Writes `<stem>.svg` and `<stem>.png` into `dir`, atomically.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<(), FigureError> {
        let svg = self.to_svg()?;
        let png = svg_to_png(&svg)?;
        crate::io::write_atomic(&dir.join(format!("{stem}.svg")), svg.as_bytes())?;
        crate::io::write_atomic(&dir.join(format!("{stem}.png")), &png)?;
        Ok(())
    }
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(
            panel.x_range.0..panel.x_range.1,
            panel.y_range.0..panel.y_range.1,
        )?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .x_labels(6)
        .y_labels(6)
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(TRANSPARENT)
        .draw()?;
    let mut legend = false;
    for layer in &panel.layers {
        match layer {
            Layer::Band {
                x,
                lower,
                upper,
                color,
            } => {
                let mut poly: Vec<(f64, f64)> =
                    x.iter().copied().zip(upper.iter().copied()).collect();
                poly.extend(x.iter().copied().zip(lower.iter().copied()).rev());
                chart.draw_series(std::iter::once(Polygon::new(
                    poly,
                    rgb(*color).mix(0.25).filled(),
                )))?;
            }
            Layer::Line {
                points,
                color,
                width,
                dashed,
                label,
            } => {
                let style = ShapeStyle::from(&rgb(*color)).stroke_width(*width);
                let series = if *dashed {
                    let segments: Vec<_> = points
                        .windows(2)
                        .enumerate()
                        .filter(|(i, _)| i % 2 == 0)
                        .map(|(_, w)| PathElement::new(vec![w[0], w[1]], style))
                        .collect();
                    chart.draw_series(segments)?
                } else {
                    chart.draw_series(std::iter::once(PathElement::new(points.clone(), style)))?
                };
                if let Some(l) = label {
                    legend = true;
                    let c = rgb(*color);
                    series.label(l.as_str()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                    });
                }
            }
            Layer::Points {
                points,
                color,
                size,
                label,
            } => {
                let c = rgb(*color);
                let series =
                    chart.draw_series(points.iter().map(|&p| Circle::new(p, *size, c.filled())))?;
                if let Some(l) = label {
                    legend = true;
                    let s = *size;
                    series
                        .label(l.as_str())
                        .legend(move |(x, y)| Circle::new((x + 9, y), s + 1, c.filled()));
                }
            }
            Layer::Cells { cells } => {
                for &((x0, x1, y0, y1), color, ref caption) in cells {
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(x0, y0), (x1, y1)],
                        rgb(color).filled(),
                    )))?;
                    let lines: Vec<&str> = caption.lines().collect();
                    let style = TextStyle::from(("sans-serif", 13).into_font())
                        .color(&BLACK_TEXT)
                        .pos(plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Center,
                        ));
                    let n = lines.len() as f64;
                    for (i, line) in lines.iter().enumerate() {
                        // Lines spread about the centre, a sixth of the cell apart.
                        let y = (y0 + y1) / 2.0 + (y1 - y0) * ((n - 1.0) / 2.0 - i as f64) / 6.0;
                        chart.draw_series(std::iter::once(Text::new(
                            (*line).to_owned(),
                            ((x0 + x1) / 2.0, y),
                            style.clone(),
                        )))?;
                    }
                }
            }
            Layer::Arrows { arrows, color } => {
                let style = ShapeStyle::from(&rgb(*color)).stroke_width(1);
                chart.draw_series(arrows.iter().flat_map(|&(x, y, u, v)| {
                    // Shaft plus a two-stroke head at a quarter of the length.
                    let (hx, hy) = (x + u, y + v);
                    let (bx, by) = (-u * 0.3, -v * 0.3);
                    let (px, py) = (-by * 0.5, bx * 0.5);
                    [
                        PathElement::new(vec![(x, y), (hx, hy)], style),
                        PathElement::new(vec![(hx, hy), (hx + bx + px, hy + by + py)], style),
                        PathElement::new(vec![(hx, hy), (hx + bx - px, hy + by - py)], style),
                    ]
                }))?;
            }
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(RGBColor(180, 180, 180))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

/// The one font the figures use: Debian's DejaVu Sans (package `fonts-dejavu-core`, installed
/// by `scripts/setup`). `SIMPLE_FONT` may name another TrueType file.
pub const FIGURE_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// The figure font, read into memory once per process: resvg then never touches the file
/// system again (a system font database opens every font file at start, and a file-backed
/// face is reopened for every glyph run, about 3,000 `openat` per figure-writing process).
fn figure_fonts() -> Result<std::sync::Arc<resvg::usvg::fontdb::Database>, FontError> {
    use std::sync::{Arc, OnceLock};
    type Fonts = Result<Arc<resvg::usvg::fontdb::Database>, FontError>;
    static FONTS: OnceLock<Fonts> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let path = std::env::var_os("SIMPLE_FONT")
                .map_or_else(|| std::path::PathBuf::from(FIGURE_FONT), Into::into);
            let bytes = std::fs::read(&path).map_err(|e| FontError::Missing {
                path: path.clone(),
                source: Arc::new(e),
            })?;
            let mut db = resvg::usvg::fontdb::Database::new();
            db.load_font_data(bytes);
            let family = db
                .faces()
                .next()
                .and_then(|f| f.families.first().map(|(n, _)| n.clone()))
                .ok_or_else(|| FontError::NoFace { path: path.clone() })?;
            // plotters writes the generic family "sans-serif"; every family resolves to the
            // one face loaded.
            db.set_sans_serif_family(family.clone());
            db.set_serif_family(family.clone());
            db.set_monospace_family(family);
            Ok(Arc::new(db))
        })
        .clone()
}

/// Checks that the figure font can be loaded, so that a process that writes figures can stop
/// before any work when it cannot (the message names the file).
pub fn check_figure_font() -> Result<(), FontError> {
    figure_fonts().map(|_| ())
}

/// Rasterises an SVG (at its own size) to PNG bytes.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, FigureError> {
    use resvg::{tiny_skia, usvg};
    let options = usvg::Options {
        fontdb: figure_fonts()?,
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options)?;
    let size = tree.size().to_int_size();
    let mut pixmap =
        tiny_skia::Pixmap::new(size.width(), size.height()).ok_or(FigureError::Empty)?;
    resvg::render(
        &tree,
        tiny_skia::Transform::identity(),
        &mut pixmap.as_mut(),
    );
    Ok(pixmap.encode_png()?)
}
