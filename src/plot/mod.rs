//! Figures for comparing the model with telemetry and for looking at optimised laps, written
//! as SVG (by this module, no dependency) and PNG (the same SVG rasterised by `resvg` with the
//! embedded DejaVu Sans, so no system font is needed).
//!
//! A [`Figure`] is a title over one or more stacked [`Panel`]s. A panel has an x and a y
//! [`Axis`] (label and unit, drawn as `label [unit]`), linear scales with ticks on 1, 2, 5 ×
//! 10^k ([`ticks::nice_ticks`]), a legend, and either [`Line`]s (x, y pairs) or bars
//! ([`Content::Bars`]: categories with one or more groups, such as measured/model or
//! before/after; [`Content::SignedBars`]: one value per category, coloured by sign).
//!
//! Non-finite values are skipped: a NaN or infinite point breaks a line, a NaN bar is left
//! out. [`Figure::validate`] rejects what cannot be drawn (no panel, no series, a series with
//! no finite point, x and y of different lengths, a bad size), and every writer calls it.
//! Bad data is an [`Error::InvalidTable`] (or [`Error::InvalidParameter`] for a size or a
//! style) whose context names the figure, the panel and the series; a rendering failure is an
//! [`Error::Simulation`]; a file that cannot be written is an [`Error::Io`] with its path.
//!
//! Labels are laid out with the widths of DejaVu Sans. The SVG asks for `DejaVu Sans,
//! Verdana, sans-serif`, so a browser without DejaVu draws it in a font of similar width.
//!
//! ```
//! use ecotwin::plot::{Axis, Figure, Line, Panel};
//!
//! let time_s = [0.0, 1.0, 2.0, 3.0];
//! let panel = Panel::lines(
//!     Axis::new("time", "s"),
//!     Axis::new("speed", "m/s"),
//!     vec![Line::new("measured", &time_s, &[0.0, 1.2, 2.1, f64::NAN])],
//! );
//! let figure = Figure::new("Trip 1").with_panel(panel);
//! let svg = figure.to_svg();
//! assert!(svg.contains("speed [m/s]"));
//! let png = figure.to_png_bytes()?;
//! assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
//! # Ok::<(), ecotwin::Error>(())
//! ```
//!
//! The builders in [`builders`] make the figures of the CLI: [`measured_vs_model`],
//! [`residual_by_regime`], [`before_after`] and [`lap_comparison`]; [`pareto`] draws Pareto
//! fronts ([`pareto_front`]).

pub mod builders;
pub mod pareto;
mod png;
pub mod run;
mod svg;
mod text;
pub mod ticks;
pub mod track_map;

use std::path::Path;

use crate::error::{Error, Result};

pub use builders::{
    before_after, explain_steps, forward_fit, lap_comparison, measured_vs_model,
    residual_by_regime, ForwardRun, LapRun,
};
pub use pareto::{pareto_front, ObjectiveAxis};
pub use run::run_over_time;
pub(crate) use text::escape;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Series colours, in the order they are assigned: the Okabe–Ito palette, distinguishable
/// with the common colour-vision deficiencies (Okabe & Ito, "Color Universal Design", 2008).
pub const PALETTE: [Rgb; 7] = [
    Rgb(0x00, 0x72, 0xb2), // blue
    Rgb(0xd5, 0x5e, 0x00), // vermillion
    Rgb(0x00, 0x9e, 0x73), // bluish green
    Rgb(0xcc, 0x79, 0xa7), // reddish purple
    Rgb(0xe6, 0x9f, 0x00), // orange
    Rgb(0x56, 0xb4, 0xe9), // sky blue
    Rgb(0x00, 0x00, 0x00), // black
];

/// Grey for the "before" or reference member of a pair.
pub const GREY: Rgb = Rgb(0x9a, 0x9a, 0x9a);

/// Dash pattern of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dash {
    #[default]
    Solid,
    /// 7 px on, 4 px off.
    Dashed,
    /// 2 px on, 3 px off.
    Dotted,
}

/// One axis: its label and unit, and optionally a fixed range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// What is plotted, e.g. `speed`.
    pub label: String,
    /// Unit, e.g. `m/s`; empty for a dimensionless or categorical axis.
    pub unit: String,
    /// Fixed range `[lo, hi]`, widened to the enclosing ticks. Default: from the data.
    pub range: Option<(f64, f64)>,
    /// Extend the data range to include zero (always done for bars). Default: false.
    pub include_zero: bool,
    /// Own ticks (value, label) instead of the nice ones, e.g. lanes of a strip chart. The
    /// range is then `range`, or else spans the ticks and the data. Default: `None`.
    pub ticks: Option<Vec<(f64, String)>>,
}

impl Axis {
    /// An axis with a label and a unit, its range taken from the data.
    pub fn new(label: impl Into<String>, unit: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            unit: unit.into(),
            range: None,
            include_zero: false,
            ticks: None,
        }
    }

    /// Sets a fixed range.
    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }

    /// Sets the axis's own ticks: (value, label) pairs.
    pub fn with_ticks(mut self, ticks: Vec<(f64, String)>) -> Self {
        self.ticks = Some(ticks);
        self
    }

    /// Makes the range include zero.
    pub fn with_zero(mut self) -> Self {
        self.include_zero = true;
        self
    }

    /// `label [unit]`, or `label` alone without a unit.
    pub fn title(&self) -> String {
        if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} [{}]", self.label, self.unit)
        }
    }
}

/// A line through (x, y) points. A non-finite x or y breaks the line there.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend text.
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Colour. Default: the panel's next [`PALETTE`] colour.
    pub colour: Option<Rgb>,
    /// Stroke width \[px\]. Default: 1.8.
    pub width_px: f64,
    pub dash: Dash,
    /// Opacity of a fill between the line and y = `fill_base`, in [0, 1]. Default: 0 (no
    /// fill).
    pub fill_opacity: f64,
    /// Level the fill reaches down (or up) to. Default: 0.
    pub fill_base: f64,
}

impl Line {
    /// A solid line in the next palette colour.
    pub fn new(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Line {
            label: label.into(),
            x: x.to_vec(),
            y: y.to_vec(),
            colour: None,
            width_px: 1.8,
            dash: Dash::Solid,
            fill_opacity: 0.0,
            fill_base: 0.0,
        }
    }

    pub fn with_colour(mut self, colour: Rgb) -> Self {
        self.colour = Some(colour);
        self
    }

    pub fn with_width_px(mut self, width_px: f64) -> Self {
        self.width_px = width_px;
        self
    }

    pub fn with_dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }

    /// Fills between the line and y = 0 with `opacity`.
    pub fn with_fill_opacity(mut self, opacity: f64) -> Self {
        self.fill_opacity = opacity;
        self
    }

    /// Fills between the line and y = `base` with `opacity`.
    pub fn with_fill_to(mut self, base: f64, opacity: f64) -> Self {
        self.fill_base = base;
        self.fill_opacity = opacity;
        self
    }
}

/// One group of bars: one value per category.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// Legend text, e.g. `measured` or `before calibration`.
    pub label: String,
    /// One value per category; NaN leaves the bar out.
    pub values: Vec<f64>,
    /// Colour. Default: the next [`PALETTE`] colour.
    pub colour: Option<Rgb>,
}

impl BarGroup {
    pub fn new(label: impl Into<String>, values: &[f64]) -> Self {
        BarGroup {
            label: label.into(),
            values: values.to_vec(),
            colour: None,
        }
    }

    pub fn with_colour(mut self, colour: Rgb) -> Self {
        self.colour = Some(colour);
        self
    }
}

/// What a panel shows.
#[derive(Debug, Clone, PartialEq)]
pub enum Content {
    /// Lines on linear x and y axes.
    Lines(Vec<Line>),
    /// Bars grouped by category: in each category, one bar per group, side by side.
    Bars {
        categories: Vec<String>,
        groups: Vec<BarGroup>,
        /// Print each bar's value at its end, where it fits.
        value_labels: bool,
    },
    /// One bar per category, up from zero or down to it, coloured by sign (residuals).
    SignedBars {
        categories: Vec<String>,
        values: Vec<f64>,
        /// Legend text and colour of positive bars.
        positive: (String, Rgb),
        /// Legend text and colour of negative bars.
        negative: (String, Rgb),
        value_labels: bool,
    },
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Short heading over the panel, left; empty for none.
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub content: Content,
}

impl Panel {
    /// A panel of lines.
    pub fn lines(x: Axis, y: Axis, lines: Vec<Line>) -> Self {
        Panel {
            title: String::new(),
            x,
            y,
            content: Content::Lines(lines),
        }
    }

    /// A panel of grouped bars (with value labels).
    pub fn bars(x: Axis, y: Axis, categories: Vec<String>, groups: Vec<BarGroup>) -> Self {
        Panel {
            title: String::new(),
            x,
            y,
            content: Content::Bars {
                categories,
                groups,
                value_labels: true,
            },
        }
    }

    /// A panel of signed bars (with value labels): positive bars in vermillion, negative in
    /// blue.
    pub fn signed_bars(
        x: Axis,
        y: Axis,
        categories: Vec<String>,
        values: Vec<f64>,
        positive_label: impl Into<String>,
        negative_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: String::new(),
            x,
            y,
            content: Content::SignedBars {
                categories,
                values,
                positive: (positive_label.into(), PALETTE[1]),
                negative: (negative_label.into(), PALETTE[0]),
                value_labels: true,
            },
        }
    }

    pub fn with_title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Number of drawn series: one per line, per bar group, and two for signed bars (one per
    /// sign). The SVG has one `class="series"` path for each.
    pub fn series_count(&self) -> usize {
        match &self.content {
            Content::Lines(lines) => lines.len(),
            Content::Bars { groups, .. } => groups.len(),
            Content::SignedBars { .. } => 2,
        }
    }
}

/// Smallest and largest figure side \[px\].
pub const SIZE_RANGE_PX: (u32, u32) = (240, 8192);
/// Smallest panel height \[px\]: below it, tick labels collide.
pub const MIN_PANEL_HEIGHT_PX: u32 = 140;
/// Height of one line of a figure's notes \[px\].
pub const NOTE_LINE_PX: u32 = 18;

/// A titled stack of panels, drawn one above the other at the same width.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Heading over the figure; empty for none.
    pub title: String,
    /// Width \[px\] of the SVG canvas and of the PNG. Default: 960.
    pub width_px: u32,
    /// Height \[px\]. Default (`None`): 60 + 300 per panel.
    pub height_px: Option<u32>,
    pub panels: Vec<Panel>,
    /// Lines of text under the panels (a caption, e.g. the fitted values behind the bars);
    /// each is cut with `…` if it is wider than the figure.
    pub notes: Vec<String>,
}

impl Figure {
    /// An empty figure, 960 px wide.
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            width_px: 960,
            height_px: None,
            panels: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Adds a line of text under the panels.
    pub fn with_note(mut self, line: impl Into<String>) -> Self {
        self.notes.push(line.into());
        self
    }

    /// Adds a panel at the bottom.
    pub fn with_panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets the width and height \[px\]; the panels share the height.
    pub fn with_size(mut self, width_px: u32, height_px: u32) -> Self {
        self.width_px = width_px;
        self.height_px = Some(height_px);
        self
    }

    /// Width and height \[px\].
    pub fn size_px(&self) -> (u32, u32) {
        let n = u32::try_from(self.panels.len().max(1)).unwrap_or(u32::MAX);
        let auto = 60u32.saturating_add(n.saturating_mul(300));
        (self.width_px, self.height_px.unwrap_or(auto))
    }

    /// Checks that the figure can be drawn; the error names the panel and the series.
    pub fn validate(&self) -> Result<()> {
        let context = format!("plot `{}`", self.title);
        let (w, h) = self.size_px();
        for (key, v) in [("width_px", w), ("height_px", h)] {
            if v < SIZE_RANGE_PX.0 || v > SIZE_RANGE_PX.1 {
                return Err(Error::param(
                    &context,
                    key,
                    f64::from(v),
                    format!("expected {} to {} px", SIZE_RANGE_PX.0, SIZE_RANGE_PX.1),
                ));
            }
        }
        if self.panels.is_empty() {
            return Err(table_err(&context, "the figure has no panel"));
        }
        let notes_px = u32::try_from(self.notes.len())
            .unwrap_or(u32::MAX)
            .saturating_mul(NOTE_LINE_PX);
        let per_panel = (h.saturating_sub(60).saturating_sub(notes_px)) / self.panels.len() as u32;
        if per_panel < MIN_PANEL_HEIGHT_PX {
            return Err(Error::param(
                &context,
                "height_px",
                f64::from(h),
                format!(
                    "expected at least 60 + {MIN_PANEL_HEIGHT_PX} px per panel for {} panels \
                     and {NOTE_LINE_PX} px per line of notes ({})",
                    self.panels.len(),
                    self.notes.len()
                ),
            ));
        }
        for (i, panel) in self.panels.iter().enumerate() {
            let context = format!("{context}, panel {} ({})", i + 1, panel.y.title());
            panel.validate(&context)?;
        }
        Ok(())
    }

    /// The figure as an SVG document. It never fails: an invalid figure (see
    /// [`Figure::validate`]) is drawn as far as it can be, with "no data" in an empty panel.
    pub fn to_svg(&self) -> String {
        svg::render(self)
    }

    /// Validates the figure and writes its SVG to `path` (atomically).
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        self.validate()?;
        crate::io::write_atomic(path, self.to_svg().as_bytes())
    }

    /// Validates the figure and renders it as a PNG of [`Figure::size_px`] pixels.
    pub fn to_png_bytes(&self) -> Result<Vec<u8>> {
        self.validate()?;
        let (w, h) = self.size_px();
        png::render(&self.to_svg(), w, h).map_err(|e| {
            Error::Simulation(format!("plot `{}`: PNG rendering failed: {e}", self.title))
        })
    }

    /// Validates the figure and writes it as a PNG to `path` (atomically).
    pub fn to_png(&self, path: &Path) -> Result<()> {
        let bytes = self.to_png_bytes()?;
        crate::io::write_atomic(path, &bytes)
    }
}

fn table_err(context: &str, message: impl Into<String>) -> Error {
    Error::InvalidTable {
        context: context.to_string(),
        message: message.into(),
    }
}

fn check_axis(context: &str, name: &str, axis: &Axis) -> Result<()> {
    if let Some((lo, hi)) = axis.range {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(table_err(
                context,
                format!("{name} axis range [{lo}, {hi}]: expected finite lo < hi"),
            ));
        }
    }
    Ok(())
}

fn check_categories(context: &str, categories: &[String]) -> Result<()> {
    if categories.is_empty() {
        return Err(table_err(context, "no categories (the bar chart is empty)"));
    }
    Ok(())
}

fn check_values(context: &str, what: &str, n: usize, values: &[f64]) -> Result<()> {
    if values.len() != n {
        return Err(table_err(
            context,
            format!("{what}: {} values for {n} categories", values.len()),
        ));
    }
    Ok(())
}

impl Panel {
    fn validate(&self, context: &str) -> Result<()> {
        check_axis(context, "x", &self.x)?;
        check_axis(context, "y", &self.y)?;
        match &self.content {
            Content::Lines(lines) => {
                if lines.is_empty() {
                    return Err(table_err(context, "no series (the panel is empty)"));
                }
                for line in lines {
                    let name = format!("series `{}`", line.label);
                    if line.x.len() != line.y.len() {
                        return Err(table_err(
                            context,
                            format!(
                                "{name}: {} x values but {} y values",
                                line.x.len(),
                                line.y.len()
                            ),
                        ));
                    }
                    if !line
                        .x
                        .iter()
                        .zip(&line.y)
                        .any(|(x, y)| x.is_finite() && y.is_finite())
                    {
                        return Err(table_err(
                            context,
                            format!("{name}: no finite point (it is empty or all NaN/infinite)"),
                        ));
                    }
                    if !(line.width_px.is_finite() && line.width_px > 0.0) {
                        return Err(Error::param(
                            context,
                            "width_px",
                            line.width_px,
                            "expected > 0",
                        ));
                    }
                    if !line.fill_base.is_finite() {
                        return Err(Error::param(
                            context,
                            "fill_base",
                            line.fill_base,
                            "expected a finite value",
                        ));
                    }
                    if !(0.0..=1.0).contains(&line.fill_opacity) {
                        return Err(Error::param(
                            context,
                            "fill_opacity",
                            line.fill_opacity,
                            "expected a value in [0, 1]",
                        ));
                    }
                }
            }
            Content::Bars {
                categories, groups, ..
            } => {
                check_categories(context, categories)?;
                if groups.is_empty() {
                    return Err(table_err(context, "no bar group (the panel is empty)"));
                }
                for g in groups {
                    check_values(
                        context,
                        &format!("group `{}`", g.label),
                        categories.len(),
                        &g.values,
                    )?;
                }
                if !groups.iter().flat_map(|g| &g.values).any(|v| v.is_finite()) {
                    return Err(table_err(context, "no finite bar value (all NaN/infinite)"));
                }
            }
            Content::SignedBars {
                categories, values, ..
            } => {
                check_categories(context, categories)?;
                check_values(context, "bars", categories.len(), values)?;
                if !values.iter().any(|v| v.is_finite()) {
                    return Err(table_err(context, "no finite bar value (all NaN/infinite)"));
                }
            }
        }
        Ok(())
    }
}
