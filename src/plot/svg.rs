//! The SVG writer: layout (margins from the measured labels, legend wrapping, tick density
//! that keeps labels apart) and drawing. Coordinates are in pixels, y downwards.

use std::fmt::Write as _;

use super::text::{escape, truncate, truncate_middle, width_px};
use super::ticks::{nice_ticks, Ticks};
use super::{Axis, Content, Dash, Figure, Line, Panel, Rgb, PALETTE};

/// Font sizes \[px\].
const TITLE_SIZE: f64 = 18.0;
const PANEL_TITLE_SIZE: f64 = 14.0;
const AXIS_SIZE: f64 = 14.0;
const TICK_SIZE: f64 = 13.0;
const LEGEND_SIZE: f64 = 13.0;
const VALUE_SIZE: f64 = 11.0;
/// Space between the canvas edge and the y-axis title \[px\].
const PAD: f64 = 14.0;
/// Height of one line of a figure's notes \[px\].
const NOTE_LINE: f64 = super::NOTE_LINE_PX as f64;
/// Space right of the plot area, for the last x tick label \[px\].
const RIGHT_PAD: f64 = 30.0;
const TICK_LEN: f64 = 5.0;
/// Height of one legend row \[px\].
const LEGEND_ROW: f64 = 20.0;
/// Length of a legend swatch \[px\].
const SWATCH: f64 = 22.0;
/// Rotation of category labels that do not fit side by side [degrees]; labels whose slots
/// are too narrow even for that stand upright.
const CATEGORY_ANGLE: f64 = 35.0;
/// Longest category label [characters]; longer ones lose their middle to `…`.
const CATEGORY_CHARS: usize = 30;
/// Largest share of a panel's height the category labels may take.
const CATEGORY_SHARE: f64 = 0.3;
/// Share of a category slot taken by its bars.
const BAR_FILL: f64 = 0.72;
/// Widest bar \[px\].
const BAR_MAX: f64 = 64.0;

const FONT_FAMILY: &str = "DejaVu Sans, Verdana, sans-serif";
const TEXT: &str = "#222222";
const FRAME: &str = "#555555";
const GRID: &str = "#e4e4e4";
const ZERO: &str = "#8a8a8a";

/// A legend entry.
#[derive(Debug, Clone)]
struct LegendItem {
    label: String,
    swatch: Swatch,
}

#[derive(Debug, Clone)]
enum Swatch {
    Line {
        colour: Rgb,
        dash: Dash,
        width_px: f64,
        fill_opacity: f64,
    },
    Box(Rgb),
}

impl LegendItem {
    fn width(&self) -> f64 {
        SWATCH + 6.0 + width_px(&self.label, LEGEND_SIZE, false)
    }
}

/// Space between legend entries \[px\].
const LEGEND_GAP: f64 = 18.0;

/// A linear axis: its range, tick positions and tick labels.
#[derive(Debug, Clone)]
struct Ruler {
    lo: f64,
    hi: f64,
    values: Vec<f64>,
    labels: Vec<String>,
}

impl Ruler {
    fn from_ticks(ticks: &Ticks) -> Self {
        Ruler {
            lo: ticks.lo(),
            hi: ticks.hi(),
            values: ticks.values.clone(),
            labels: ticks.labels(),
        }
    }

    /// The axis's own ticks, over its fixed range or else over the ticks and the data.
    fn custom(axis: &Axis, ticks: &[(f64, String)], data: Option<(f64, f64)>) -> Self {
        let ticks: Vec<&(f64, String)> = ticks.iter().filter(|t| t.0.is_finite()).collect();
        let (lo, hi) = axis.range.unwrap_or_else(|| {
            let (lo, hi) = data.unwrap_or((f64::INFINITY, f64::NEG_INFINITY));
            ticks
                .iter()
                .fold((lo, hi), |(lo, hi), t| (lo.min(t.0), hi.max(t.0)))
        });
        let (lo, hi) = if lo < hi {
            (lo, hi)
        } else {
            (lo - 1.0, lo + 1.0)
        };
        let (lo, hi) = if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (0.0, 1.0)
        };
        let inside: Vec<&&(f64, String)> =
            ticks.iter().filter(|t| t.0 >= lo && t.0 <= hi).collect();
        Ruler {
            lo,
            hi,
            values: inside.iter().map(|t| t.0).collect(),
            labels: inside.iter().map(|t| t.1.clone()).collect(),
        }
    }
}

/// The x axis of a panel.
#[derive(Debug, Clone)]
enum XAxis {
    Linear(Ruler),
    /// Category labels, horizontal (`angle_deg` 0) or rotated.
    Categories {
        labels: Vec<String>,
        angle_deg: f64,
    },
}

/// Where everything of one panel goes.
#[derive(Debug, Clone)]
struct Plan {
    panel_top: f64,
    panel_bottom: f64,
    /// Legend rows; the first shares the row with the panel title when `legend_beside_title`.
    legend_rows: Vec<Vec<LegendItem>>,
    legend_beside_title: bool,
    plot_top: f64,
    plot_bottom: f64,
    x: XAxis,
    y: Ruler,
    /// Height taken below the plot area by the tick or category labels \[px\].
    x_label_extent: f64,
    /// Title of the x axis: the axis's, plus the part that all category labels share when
    /// it was cut from them.
    x_title: String,
    /// Left margin the y tick labels and the first category label need \[px\].
    left_needed: f64,
    /// Width of the widest y tick label \[px\].
    widest_y: f64,
}

/// Renders the figure. Never fails: a panel without drawable data shows "no data".
pub(crate) fn render(fig: &Figure) -> String {
    let (w, h) = fig.size_px();
    let (w, h) = (f64::from(w), f64::from(h));
    let mut out = String::with_capacity(16 * 1024);
    let _ = write!(
        out,
        r##"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="{FONT_FAMILY}" fill="{TEXT}">
<title>{}</title>
<rect x="0" y="0" width="{w}" height="{h}" fill="#ffffff"/>
"##,
        escape(&fig.title)
    );
    let title_h = if fig.title.is_empty() { 8.0 } else { 42.0 };
    if !fig.title.is_empty() {
        // bold is about 10 % wider than the widths `fit` measures
        let (title, size) = fit(&fig.title, TITLE_SIZE, (w - 2.0 * PAD) / 1.1);
        let _ = writeln!(
            out,
            r#"<text class="title" x="{:.1}" y="{:.1}" font-size="{size:.1}" font-weight="bold" text-anchor="middle">{}</text>"#,
            w / 2.0,
            12.0 + TITLE_SIZE * 0.8,
            escape(&title)
        );
    }
    let n = fig.panels.len().max(1) as f64;
    let notes_h = if fig.notes.is_empty() {
        0.0
    } else {
        NOTE_LINE * fig.notes.len() as f64 + 8.0
    };
    let panel_h = ((h - title_h - 4.0 - notes_h) / n).max(1.0);
    let plot_right = w - RIGHT_PAD;

    // The left margin depends on the y tick labels, which depend on the plot height, which
    // depends on the legend rows, which depend on the plot width: iterate to a fixed point.
    let plans_at = |left: f64| -> Vec<Plan> {
        fig.panels
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let top = title_h + i as f64 * panel_h;
                plan(p, top, top + panel_h, left, plot_right)
            })
            .collect()
    };
    let mut left = PAD + AXIS_SIZE + 60.0;
    let mut plans = plans_at(left);
    for _ in 0..3 {
        let needed = plans
            .iter()
            .map(|p| p.left_needed)
            .fold(PAD + AXIS_SIZE + 20.0, f64::max)
            .min(w / 3.0);
        if (needed - left).abs() < 0.5 {
            break;
        }
        left = needed;
        plans = plans_at(left);
    }
    // y-axis titles of all panels in one column, just left of the widest tick label; a
    // rotated title's glyphs reach 0.76 em left of its baseline and 0.24 em right
    let widest_y = plans.iter().map(|p| p.widest_y).fold(0.0, f64::max);
    let title_x =
        (left - TICK_LEN - 12.0 - widest_y - 0.24 * AXIS_SIZE).max(PAD + 0.76 * AXIS_SIZE);
    for (i, (panel, plan)) in fig.panels.iter().zip(&plans).enumerate() {
        draw_panel(&mut out, i, panel, plan, left, title_x, plot_right);
    }
    for (k, line) in fig.notes.iter().enumerate() {
        let (line, size) = fit(line, TICK_SIZE, w - 2.0 * PAD);
        let _ = writeln!(
            out,
            r#"<text class="note" x="{PAD:.1}" y="{:.1}" font-size="{size:.1}">{}</text>"#,
            h - notes_h + NOTE_LINE * (k as f64 + 0.8),
            escape(&line)
        );
    }
    out.push_str("</svg>\n");
    out
}

/// Finite (x, y) points of a line.
fn finite_points(line: &Line) -> impl Iterator<Item = (f64, f64)> + '_ {
    line.x
        .iter()
        .zip(&line.y)
        .map(|(&x, &y)| (x, y))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

/// `[lo, hi]` of `values`, with zero if asked, or the axis's fixed range.
fn data_range(
    axis: &Axis,
    values: impl Iterator<Item = f64>,
    with_zero: bool,
) -> Option<(f64, f64)> {
    if let Some(r) = axis.range {
        return Some(r);
    }
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return None;
    }
    if with_zero || axis.include_zero {
        Some((lo.min(0.0), hi.max(0.0)))
    } else {
        Some((lo, hi))
    }
}

/// Ticks for a y axis `length_px` tall: about one per 36 px, or the axis's own.
fn y_ruler(axis: &Axis, range: Option<(f64, f64)>, length_px: f64) -> Ruler {
    if let Some(ticks) = &axis.ticks {
        return Ruler::custom(axis, ticks, range);
    }
    let (lo, hi) = range.unwrap_or((0.0, 1.0));
    let max = ((length_px / 36.0).floor() as usize).clamp(1, 8);
    Ruler::from_ticks(&nice_ticks(lo, hi, max))
}

/// Ticks for an x axis `length_px` wide, or the axis's own. Of the nice tick sets whose
/// labels stay 14 px apart (at most one per 60 px), the one that wastes the least of the
/// axis beyond the data, with a small penalty per tick: 0–1603 gets 0, 200, …, 1800 rather
/// than 0, 500, …, 2000.
fn x_ruler(axis: &Axis, range: Option<(f64, f64)>, length_px: f64) -> Ruler {
    if let Some(ticks) = &axis.ticks {
        return Ruler::custom(axis, ticks, range);
    }
    let (lo, hi) = range.unwrap_or((0.0, 1.0));
    let max = ((length_px / 60.0).floor() as usize).clamp(1, 16);
    let mut best: Option<(f64, Ruler)> = None;
    for m in (1..=max).rev() {
        let ruler = Ruler::from_ticks(&nice_ticks(lo, hi, m));
        let intervals = (ruler.values.len().max(2) - 1) as f64;
        let widest = ruler
            .labels
            .iter()
            .map(|l| width_px(l, TICK_SIZE, false))
            .fold(0.0, f64::max);
        if length_px / intervals < widest + 14.0 && m > 1 {
            continue;
        }
        let span = ruler.hi - ruler.lo;
        let waste = if span > 0.0 {
            1.0 - (hi - lo).abs() / span
        } else {
            0.0
        };
        let score = waste + 0.01 * intervals;
        let better = match &best {
            Some((s, _)) => score < *s,
            None => true,
        };
        if better {
            best = Some((score, ruler));
        }
    }
    match best {
        Some((_, ruler)) => ruler,
        None => Ruler::from_ticks(&nice_ticks(lo, hi, 1)),
    }
}

fn legend_items(panel: &Panel) -> Vec<LegendItem> {
    match &panel.content {
        Content::Lines(lines) => lines
            .iter()
            .enumerate()
            .filter(|(_, l)| !l.label.is_empty())
            .map(|(i, l)| LegendItem {
                label: truncate(&l.label, 60),
                swatch: Swatch::Line {
                    colour: line_colour(l, i),
                    dash: l.dash,
                    width_px: l.width_px,
                    fill_opacity: l.fill_opacity,
                },
            })
            .collect(),
        Content::Bars { groups, .. } => groups
            .iter()
            .enumerate()
            .filter(|(_, g)| !g.label.is_empty())
            .map(|(i, g)| LegendItem {
                label: truncate(&g.label, 60),
                swatch: Swatch::Box(g.colour.unwrap_or(PALETTE[i % PALETTE.len()])),
            })
            .collect(),
        Content::SignedBars {
            positive, negative, ..
        } => [positive, negative]
            .into_iter()
            .filter(|(label, _)| !label.is_empty())
            .map(|(label, colour)| LegendItem {
                label: truncate(label, 60),
                swatch: Swatch::Box(*colour),
            })
            .collect(),
    }
}

fn line_colour(line: &Line, index: usize) -> Rgb {
    line.colour.unwrap_or(PALETTE[index % PALETTE.len()])
}

/// Splits the legend into rows no wider than `width`.
fn wrap_legend(items: Vec<LegendItem>, width: f64) -> Vec<Vec<LegendItem>> {
    let mut rows: Vec<Vec<LegendItem>> = Vec::new();
    let mut used = f64::INFINITY;
    for item in items {
        let w = item.width();
        if used + LEGEND_GAP + w > width {
            rows.push(Vec::new());
            used = -LEGEND_GAP;
        }
        used += LEGEND_GAP + w;
        if let Some(row) = rows.last_mut() {
            row.push(item);
        }
    }
    rows
}

fn row_width(row: &[LegendItem]) -> f64 {
    row.iter().map(|i| i.width()).sum::<f64>() + LEGEND_GAP * row.len().saturating_sub(1) as f64
}

fn plan(panel: &Panel, top: f64, bottom: f64, left: f64, right: f64) -> Plan {
    let pw = (right - left).max(10.0);
    // header: panel title and legend
    let items = legend_items(panel);
    let title_w = if panel.title.is_empty() {
        0.0
    } else {
        width_px(&panel.title, PANEL_TITLE_SIZE, true) + 24.0
    };
    let total: f64 = row_width(&items);
    let (legend_rows, beside) = if items.is_empty() {
        (Vec::new(), true)
    } else if title_w + total <= pw {
        (vec![items], true)
    } else {
        (wrap_legend(items, pw), panel.title.is_empty())
    };
    let mut rows = legend_rows.len().max(1);
    if !beside {
        rows += 1;
    }
    let header = 8.0 + rows as f64 * LEGEND_ROW + 4.0;

    // x axis
    let mut x_title = panel.x.title();
    let (x, x_label_extent, first_label_w) = match &panel.content {
        Content::Lines(lines) => {
            let range = data_range(
                &panel.x,
                lines.iter().flat_map(finite_points).map(|p| p.0),
                false,
            );
            (
                XAxis::Linear(x_ruler(&panel.x, range, pw)),
                TICK_LEN + 4.0 + TICK_SIZE,
                0.0,
            )
        }
        Content::Bars { categories, .. } | Content::SignedBars { categories, .. } => {
            let slot = pw / categories.len().max(1) as f64;
            let widest = |labels: &[String]| {
                labels
                    .iter()
                    .map(|l| width_px(l, TICK_SIZE, false))
                    .fold(0.0, f64::max)
            };
            // labels that do not fit side by side lose what they all share (trip files
            // `bus_2024-03-04.csv`, `bus_2024-03-05.csv` → `04`, `05`), named in the title
            let mut labels = categories.clone();
            if widest(&labels) > slot - 8.0 {
                if let Some((prefix, suffix, rest)) = strip_common(categories) {
                    x_title = format!("{x_title} ({prefix}*{suffix})");
                    labels = rest;
                }
            }
            let mut labels: Vec<String> = labels
                .iter()
                .map(|c| truncate_middle(c, CATEGORY_CHARS))
                .collect();
            let angle_deg = if widest(&labels) <= slot - 8.0 {
                0.0
            } else if slot * CATEGORY_ANGLE.to_radians().sin() >= TICK_SIZE + 2.0 {
                CATEGORY_ANGLE
            } else {
                90.0
            };
            let (sin, cos) = angle_deg.to_radians().sin_cos();
            if angle_deg > 0.0 {
                // rotated labels may take a share of the panel's height: shorten the rest
                let max_w = ((CATEGORY_SHARE * (bottom - top) - TICK_SIZE * cos) / sin).max(30.0);
                for label in &mut labels {
                    let mut n = label.chars().count();
                    while n > 4 && width_px(label, TICK_SIZE, false) > max_w {
                        n -= 1;
                        *label = truncate_middle(label, n);
                    }
                }
            }
            let w = widest(&labels);
            let extent = if angle_deg > 0.0 {
                6.0 + w * sin + TICK_SIZE * cos
            } else {
                TICK_LEN + 4.0 + TICK_SIZE
            };
            // a label at 35° reaches left of its slot centre by w·cos
            let first = if angle_deg > 0.0 && angle_deg < 90.0 {
                let w0 = labels
                    .first()
                    .map_or(0.0, |l| width_px(l, TICK_SIZE, false));
                (w0 * cos - slot / 2.0).max(0.0)
            } else {
                0.0
            };
            (XAxis::Categories { labels, angle_deg }, extent, first)
        }
    };
    let below = x_label_extent + 10.0 + AXIS_SIZE + 6.0;
    let plot_top = top + header;
    let plot_bottom = (bottom - below).max(plot_top + 20.0);
    let ph = plot_bottom - plot_top;

    // y axis
    let y_range = match &panel.content {
        Content::Lines(lines) => {
            // a filled line's range reaches its fill base
            let bases = lines
                .iter()
                .filter(|l| l.fill_opacity > 0.0 && finite_points(l).next().is_some())
                .map(|l| l.fill_base);
            let ys = lines.iter().flat_map(finite_points).map(|p| p.1);
            data_range(&panel.y, ys.chain(bases).filter(|v| v.is_finite()), false)
        }
        Content::Bars {
            groups,
            value_labels,
            ..
        } => bar_range(
            &panel.y,
            groups.iter().flat_map(|g| g.values.iter().copied()),
            *value_labels,
        ),
        Content::SignedBars {
            values,
            value_labels,
            ..
        } => bar_range(&panel.y, values.iter().copied(), *value_labels),
    };
    let y = y_ruler(&panel.y, y_range, ph);
    let widest_y = y
        .labels
        .iter()
        .map(|l| width_px(l, TICK_SIZE, false))
        .fold(0.0, f64::max);
    let left_needed =
        (PAD + AXIS_SIZE + 10.0 + widest_y + 4.0 + TICK_LEN + 2.0).max(4.0 + first_label_w);
    Plan {
        panel_top: top,
        panel_bottom: bottom,
        legend_rows,
        legend_beside_title: beside,
        plot_top,
        plot_bottom,
        x,
        y,
        x_label_extent,
        x_title,
        left_needed,
        widest_y,
    }
}

/// The prefix and suffix that all `labels` share, cut at a separator (`_ - . space /`), and
/// the labels without them; `None` if they share under 4 characters or a label would be
/// left empty.
fn strip_common(labels: &[String]) -> Option<(String, String, Vec<String>)> {
    if labels.len() < 2 {
        return None;
    }
    let chars: Vec<Vec<char>> = labels.iter().map(|l| l.chars().collect()).collect();
    let shortest = chars.iter().map(Vec::len).min()?;
    let is_sep = |c: char| matches!(c, '_' | '-' | '.' | ' ' | '/');
    let same_at = |k: usize, from_end: bool| {
        let pick = |c: &Vec<char>| if from_end { c[c.len() - 1 - k] } else { c[k] };
        chars.iter().all(|c| pick(c) == pick(&chars[0]))
    };
    // longest common prefix, then back to just after its last separator
    let mut p = (0..shortest).take_while(|&k| same_at(k, false)).count();
    while p > 0 && !is_sep(chars[0][p - 1]) {
        p -= 1;
    }
    let mut q = (0..shortest - p).take_while(|&k| same_at(k, true)).count();
    let first = &chars[0];
    while q > 0 && !is_sep(first[first.len() - q]) {
        q -= 1;
    }
    if p + q < 4 || chars.iter().any(|c| c.len() <= p + q) {
        return None;
    }
    let prefix: String = first[..p].iter().collect();
    let suffix: String = first[first.len() - q..].iter().collect();
    let rest = chars
        .iter()
        .map(|c| c[p..c.len() - q].iter().collect())
        .collect();
    Some((prefix, suffix, rest))
}

/// Range of bar values, always with zero, and with room for the value labels.
fn bar_range(axis: &Axis, values: impl Iterator<Item = f64>, labels: bool) -> Option<(f64, f64)> {
    let (lo, hi) = data_range(axis, values.filter(|v| v.is_finite()), true)?;
    if axis.range.is_some() || !labels {
        return Some((lo, hi));
    }
    let room = 0.12 * (hi - lo);
    Some((
        if lo < 0.0 { lo - room } else { lo },
        if hi > 0.0 { hi + room } else { hi },
    ))
}

/// Linear map from data to pixels.
#[derive(Debug, Clone, Copy)]
struct Scale {
    lo: f64,
    hi: f64,
    p0: f64,
    p1: f64,
}

impl Scale {
    fn new(ruler: &Ruler, p0: f64, p1: f64) -> Self {
        let (lo, hi) = (ruler.lo, ruler.hi);
        let hi = if hi > lo { hi } else { lo + 1.0 };
        Scale { lo, hi, p0, p1 }
    }

    /// Pixel of `v`, kept within ±10⁵ px of the plot so that a far-off point cannot overflow
    /// a renderer.
    fn px(&self, v: f64) -> f64 {
        let p = self.p0 + (v - self.lo) / (self.hi - self.lo) * (self.p1 - self.p0);
        p.clamp(-1e5, 1e5)
    }
}

/// A pixel-aligned coordinate for a 1 px line.
fn crisp(p: f64) -> f64 {
    p.round() + 0.5
}

fn draw_panel(
    out: &mut String,
    index: usize,
    panel: &Panel,
    plan: &Plan,
    left: f64,
    y_title_x: f64,
    right: f64,
) {
    let (top, bottom) = (plan.plot_top, plan.plot_bottom);
    let (pw, ph) = (right - left, bottom - top);
    let ys = Scale::new(&plan.y, bottom, top);
    let _ = writeln!(
        out,
        r#"<g class="panel" id="panel-{index}">
<defs><clipPath id="clip-{index}"><rect x="{left:.1}" y="{top:.1}" width="{pw:.1}" height="{ph:.1}"/></clipPath></defs>"#
    );

    // horizontal grid at the y ticks
    let mut grid = String::new();
    for &v in &plan.y.values {
        let _ = write!(grid, "M{left:.1} {:.1}H{right:.1}", crisp(ys.px(v)));
    }
    if let XAxis::Linear(ruler) = &plan.x {
        let xs = Scale::new(ruler, left, right);
        for &v in &ruler.values {
            let _ = write!(grid, "M{:.1} {top:.1}V{bottom:.1}", crisp(xs.px(v)));
        }
    }
    let _ = writeln!(
        out,
        r#"<path class="grid" d="{grid}" stroke="{GRID}" stroke-width="1" fill="none"/>"#
    );

    let has_data = match &panel.content {
        Content::Lines(lines) => lines.iter().any(|l| finite_points(l).next().is_some()),
        Content::Bars { groups, .. } => {
            groups.iter().flat_map(|g| &g.values).any(|v| v.is_finite())
        }
        Content::SignedBars { values, .. } => values.iter().any(|v| v.is_finite()),
    };
    let zero_inside = plan.y.lo < 0.0 && plan.y.hi > 0.0;
    match (&panel.content, &plan.x) {
        (Content::Lines(lines), XAxis::Linear(ruler)) => {
            let xs = Scale::new(ruler, left, right);
            if zero_inside {
                let _ = writeln!(
                    out,
                    r#"<path class="zero" d="M{left:.1} {y:.1}H{right:.1}" stroke="{ZERO}" stroke-width="1"/>"#,
                    y = crisp(ys.px(0.0))
                );
            }
            draw_lines(out, index, lines, xs, ys, pw);
        }
        (
            Content::Bars {
                groups,
                value_labels,
                ..
            },
            XAxis::Categories { labels, .. },
        ) => {
            let n = labels.len().max(1);
            let slot = pw / n as f64;
            let bw = (slot * BAR_FILL / groups.len().max(1) as f64).min(BAR_MAX);
            let signs = groups.iter().flat_map(|g| &g.values).any(|v| *v < 0.0);
            let decimals = value_decimals(groups.iter().flat_map(|g| &g.values));
            for (g, group) in groups.iter().enumerate() {
                let colour = group.colour.unwrap_or(PALETTE[g % PALETTE.len()]);
                let offset = (slot - bw * groups.len() as f64) / 2.0 + g as f64 * bw;
                let bars: Vec<(usize, f64)> = group.values.iter().copied().enumerate().collect();
                draw_bars(
                    out,
                    index,
                    &group.label,
                    colour,
                    &bars,
                    left,
                    slot,
                    offset,
                    bw,
                    ys,
                );
                if *value_labels {
                    draw_value_labels(out, &bars, left, slot, offset, bw, ys, decimals, signs);
                }
            }
            draw_baseline(out, left, right, ys);
        }
        (
            Content::SignedBars {
                values,
                positive,
                negative,
                value_labels,
                ..
            },
            XAxis::Categories { labels, .. },
        ) => {
            let slot = pw / labels.len().max(1) as f64;
            let bw = (slot * BAR_FILL).min(BAR_MAX);
            let offset = (slot - bw) / 2.0;
            for (label, colour, sign) in [
                (&positive.0, positive.1, 1.0),
                (&negative.0, negative.1, -1.0),
            ] {
                let bars: Vec<(usize, f64)> = values
                    .iter()
                    .copied()
                    .enumerate()
                    .filter(|(_, v)| {
                        (v.is_finite() && *v * sign > 0.0) || (sign > 0.0 && *v == 0.0)
                    })
                    .collect();
                draw_bars(out, index, label, colour, &bars, left, slot, offset, bw, ys);
            }
            if *value_labels {
                let bars: Vec<(usize, f64)> = values.iter().copied().enumerate().collect();
                draw_value_labels(
                    out,
                    &bars,
                    left,
                    slot,
                    offset,
                    bw,
                    ys,
                    value_decimals(values.iter()),
                    true,
                );
            }
            draw_baseline(out, left, right, ys);
        }
        _ => {}
    }
    if !has_data {
        let _ = writeln!(
            out,
            r##"<text class="no-data" x="{:.1}" y="{:.1}" font-size="{AXIS_SIZE}" text-anchor="middle" fill="#888888">no data</text>"##,
            left + pw / 2.0,
            top + ph / 2.0
        );
    }

    // frame
    let _ = writeln!(
        out,
        r#"<rect class="frame" x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="{FRAME}" stroke-width="1"/>"#,
        crisp(left),
        crisp(top),
        (right.round() - left.round()),
        (bottom.round() - top.round())
    );

    draw_y_axis(out, panel, plan, left, y_title_x, ys);
    draw_x_axis(out, plan, left, right);
    draw_header(out, panel, plan, left, right);
    out.push_str("</g>\n");
}

/// Replaces runs of points that fall in one pixel column by their first, lowest, highest and
/// last point, in their order: the drawn envelope is unchanged and the path stays small.
fn decimate(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len().min(4096));
    let mut i = 0;
    while i < points.len() {
        let column = points[i].0.floor();
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j + 1 < points.len() && points[j + 1].0.floor() == column {
            j += 1;
            if points[j].1 < points[lo].1 {
                lo = j;
            }
            if points[j].1 > points[hi].1 {
                hi = j;
            }
        }
        let mut keep = [i, lo, hi, j];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(points[k]);
                last = k;
            }
        }
        i = j + 1;
    }
    out
}

/// The line's finite runs in pixels, each decimated when denser than the pixels.
fn pixel_runs(line: &Line, xs: Scale, ys: Scale, pw: f64) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    for (&x, &y) in line.x.iter().zip(&line.y) {
        if x.is_finite() && y.is_finite() {
            run.push((xs.px(x), ys.px(y)));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    for run in &mut runs {
        if run.len() as f64 > 2.0 * pw {
            *run = decimate(run);
        }
    }
    runs
}

fn dash_attr(dash: Dash) -> &'static str {
    match dash {
        Dash::Solid => "",
        Dash::Dashed => r#" stroke-dasharray="7 4""#,
        Dash::Dotted => r#" stroke-dasharray="2 3""#,
    }
}

fn draw_lines(out: &mut String, index: usize, lines: &[Line], xs: Scale, ys: Scale, pw: f64) {
    let runs: Vec<_> = lines.iter().map(|l| pixel_runs(l, xs, ys, pw)).collect();
    // fills first, so that every line stays visible over every fill
    for (i, (line, runs)) in lines.iter().zip(&runs).enumerate() {
        if line.fill_opacity <= 0.0 || !line.fill_opacity.is_finite() {
            continue;
        }
        let base = if line.fill_base.is_finite() {
            line.fill_base
        } else {
            0.0
        };
        let zero = ys.px(base.clamp(ys.lo, ys.hi));
        let mut d = String::new();
        for run in runs {
            let (first, last) = (run[0], run[run.len() - 1]);
            let _ = write!(d, "M{:.1} {zero:.1}", first.0);
            for (x, y) in run {
                let _ = write!(d, "L{x:.1} {y:.1}");
            }
            let _ = write!(d, "L{:.1} {zero:.1}Z", last.0);
        }
        let _ = writeln!(
            out,
            r#"<path class="area" d="{d}" fill="{}" fill-opacity="{:.2}" stroke="none" clip-path="url(#clip-{index})"/>"#,
            line_colour(line, i).hex(),
            line.fill_opacity
        );
    }
    for (i, (line, runs)) in lines.iter().zip(&runs).enumerate() {
        let mut d = String::new();
        for run in runs {
            for (k, (x, y)) in run.iter().enumerate() {
                let _ = write!(d, "{}{x:.1} {y:.1}", if k == 0 { 'M' } else { 'L' });
            }
            if run.len() == 1 {
                // a lone point: a dot as wide as the line
                d.push_str("h0.01");
            }
        }
        let _ = writeln!(
            out,
            r#"<path class="series" data-series="{}" d="{d}" fill="none" stroke="{}" stroke-width="{:.2}" stroke-linejoin="round" stroke-linecap="round"{} clip-path="url(#clip-{index})"/>"#,
            escape(&line.label),
            line_colour(line, i).hex(),
            if line.width_px.is_finite() && line.width_px > 0.0 {
                line.width_px
            } else {
                1.8
            },
            dash_attr(line.dash)
        );
    }
}

#[allow(clippy::too_many_arguments)] // the geometry of one bar group
fn draw_bars(
    out: &mut String,
    index: usize,
    label: &str,
    colour: Rgb,
    bars: &[(usize, f64)],
    left: f64,
    slot: f64,
    offset: f64,
    bw: f64,
    ys: Scale,
) {
    let zero = ys.px(0.0);
    let mut d = String::new();
    for &(k, v) in bars {
        if !v.is_finite() {
            continue;
        }
        let x = left + k as f64 * slot + offset;
        let y = ys.px(v);
        let (y0, y1) = (zero.min(y), zero.max(y));
        // a zero bar is still drawn, 1 px tall
        let h = (y1 - y0).max(1.0);
        let _ = write!(d, "M{x:.1} {y0:.1}h{bw:.1}v{h:.1}h{:.1}Z", -bw);
    }
    let _ = writeln!(
        out,
        r#"<path class="series" data-series="{}" d="{d}" fill="{}" stroke="none" clip-path="url(#clip-{index})"/>"#,
        escape(label),
        colour.hex()
    );
}

/// Decimals that give the largest of `values` three significant digits (12.4, 0.856, 1500).
fn value_decimals<'a>(values: impl Iterator<Item = &'a f64>) -> usize {
    let max = values
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 {
        return 0;
    }
    usize::try_from(2 - max.log10().floor() as i64)
        .unwrap_or(0)
        .min(6)
}

/// Value printed at the end of a bar, with a sign when `signed`.
fn value_text(v: f64, decimals: usize, signed: bool) -> String {
    let magnitude = format!("{:.decimals$}", v.abs());
    let is_zero = magnitude.chars().all(|c| c == '0' || c == '.');
    let sign = if is_zero {
        ""
    } else if v < 0.0 {
        "−"
    } else if signed {
        "+"
    } else {
        ""
    };
    format!("{sign}{magnitude}")
}

#[allow(clippy::too_many_arguments)] // the geometry of one bar group
fn draw_value_labels(
    out: &mut String,
    bars: &[(usize, f64)],
    left: f64,
    slot: f64,
    offset: f64,
    bw: f64,
    ys: Scale,
    decimals: usize,
    signed: bool,
) {
    for &(k, v) in bars {
        if !v.is_finite() {
            continue;
        }
        let text = value_text(v, decimals, signed);
        if width_px(&text, VALUE_SIZE, false) > bw + 2.0 {
            continue; // it would run into the neighbouring bar's label
        }
        let x = left + k as f64 * slot + offset + bw / 2.0;
        let y = if v >= 0.0 {
            ys.px(v) - 4.0
        } else {
            ys.px(v) + 4.0 + VALUE_SIZE * 0.75
        };
        let _ = writeln!(
            out,
            r#"<text class="value" x="{x:.1}" y="{y:.1}" font-size="{VALUE_SIZE}" text-anchor="middle">{}</text>"#,
            escape(&text)
        );
    }
}

fn draw_baseline(out: &mut String, left: f64, right: f64, ys: Scale) {
    let y = crisp(ys.px(0.0));
    let _ = writeln!(
        out,
        r##"<path class="zero" d="M{left:.1} {y:.1}H{right:.1}" stroke="#333333" stroke-width="1"/>"##
    );
}

/// `text` at `size` or smaller (down to 10 px), cut with `…` if it is still wider than
/// `max_width`: (text, font size).
fn fit(text: &str, size: f64, max_width: f64) -> (String, f64) {
    let w = width_px(text, size, false);
    if w <= max_width {
        return (text.to_string(), size);
    }
    let size = (size * max_width / w).max(10.0);
    let mut text = text.to_string();
    let mut n = text.chars().count();
    while n > 1 && width_px(&text, size, false) > max_width {
        n -= 1;
        text = truncate(&text, n);
    }
    (text, size)
}

/// Draws the y ticks and labels, and the axis title with its baseline at `title_x`.
fn draw_y_axis(out: &mut String, panel: &Panel, plan: &Plan, left: f64, title_x: f64, ys: Scale) {
    let mut marks = String::new();
    let mut last_label = f64::INFINITY;
    for (&v, label) in plan.y.values.iter().zip(&plan.y.labels) {
        let y = ys.px(v);
        let _ = write!(marks, "M{:.1} {:.1}h{TICK_LEN}", left - TICK_LEN, crisp(y));
        // own ticks may be closer than a line: keep the labels apart (nice ticks always are)
        if (last_label - y).abs() < TICK_SIZE + 1.0 {
            continue;
        }
        last_label = y;
        let _ = writeln!(
            out,
            r#"<text class="tick" x="{:.1}" y="{:.1}" font-size="{TICK_SIZE}" text-anchor="end">{}</text>"#,
            left - TICK_LEN - 4.0,
            y + TICK_SIZE * 0.36,
            escape(label)
        );
    }
    let _ = writeln!(
        out,
        r#"<path class="ticks" d="{marks}" stroke="{FRAME}" stroke-width="1"/>"#
    );
    let (x, y) = (title_x, (plan.plot_top + plan.plot_bottom) / 2.0);
    let (title, size) = fit(
        &panel.y.title(),
        AXIS_SIZE,
        plan.plot_bottom - plan.plot_top + 16.0,
    );
    let _ = writeln!(
        out,
        r#"<text class="axis-label" x="{x:.1}" y="{y:.1}" font-size="{size:.1}" text-anchor="middle" transform="rotate(-90 {x:.1} {y:.1})">{}</text>"#,
        escape(&title)
    );
}

fn draw_x_axis(out: &mut String, plan: &Plan, left: f64, right: f64) {
    let bottom = plan.plot_bottom;
    let mut marks = String::new();
    match &plan.x {
        XAxis::Linear(ruler) => {
            let xs = Scale::new(ruler, left, right);
            for (&v, label) in ruler.values.iter().zip(&ruler.labels) {
                let x = xs.px(v);
                let _ = write!(marks, "M{:.1} {:.1}v{TICK_LEN}", crisp(x), bottom);
                let _ = writeln!(
                    out,
                    r#"<text class="tick" x="{x:.1}" y="{:.1}" font-size="{TICK_SIZE}" text-anchor="middle">{}</text>"#,
                    bottom + TICK_LEN + 4.0 + TICK_SIZE * 0.76,
                    escape(label)
                );
            }
        }
        XAxis::Categories { labels, angle_deg } => {
            let angle = *angle_deg;
            let slot = (right - left) / labels.len().max(1) as f64;
            // rotated labels are parallel, slot·sin(angle) apart: label every k-th slot so
            // that they stay a line apart
            let every = if angle > 0.0 {
                let apart = slot * angle.to_radians().sin();
                ((TICK_SIZE + 2.0) / apart.max(1e-3)).ceil().max(1.0) as usize
            } else {
                1
            };
            for (k, label) in labels.iter().enumerate() {
                let x = left + (k as f64 + 0.5) * slot;
                let _ = write!(marks, "M{:.1} {:.1}v{TICK_LEN}", crisp(x), bottom);
                if k % every != 0 {
                    continue;
                }
                if angle > 0.0 {
                    // the anchor is the label's end, on its baseline: for an upright label,
                    // half a cap height right of the tick so that the glyphs centre on it
                    let (ax, ay) = if angle >= 90.0 {
                        (x + TICK_SIZE * 0.36, bottom + TICK_LEN + 3.0)
                    } else {
                        (x + 4.0, bottom + TICK_LEN + TICK_SIZE * 0.8)
                    };
                    let _ = writeln!(
                        out,
                        r#"<text class="tick" x="{ax:.1}" y="{ay:.1}" font-size="{TICK_SIZE}" text-anchor="end" transform="rotate(-{angle} {ax:.1} {ay:.1})">{}</text>"#,
                        escape(label)
                    );
                } else {
                    let _ = writeln!(
                        out,
                        r#"<text class="tick" x="{x:.1}" y="{:.1}" font-size="{TICK_SIZE}" text-anchor="middle">{}</text>"#,
                        bottom + TICK_LEN + 4.0 + TICK_SIZE * 0.76,
                        escape(label)
                    );
                }
            }
        }
    }
    let _ = writeln!(
        out,
        r#"<path class="ticks" d="{marks}" stroke="{FRAME}" stroke-width="1"/>"#
    );
    let y = (bottom + plan.x_label_extent + 10.0 + AXIS_SIZE * 0.8).min(plan.panel_bottom - 4.0);
    let (title, size) = fit(&plan.x_title, AXIS_SIZE, right - left);
    let _ = writeln!(
        out,
        r#"<text class="axis-label" x="{:.1}" y="{y:.1}" font-size="{size:.1}" text-anchor="middle">{}</text>"#,
        (left + right) / 2.0,
        escape(&title)
    );
}

fn draw_header(out: &mut String, panel: &Panel, plan: &Plan, left: f64, right: f64) {
    let row_top = |r: usize| plan.panel_top + 8.0 + r as f64 * LEGEND_ROW;
    if !panel.title.is_empty() {
        let (title, size) = fit(&panel.title, PANEL_TITLE_SIZE, (right - left) / 1.1);
        let _ = writeln!(
            out,
            r#"<text class="panel-title" x="{left:.1}" y="{:.1}" font-size="{size:.1}" font-weight="bold">{}</text>"#,
            row_top(0) + 14.0,
            escape(&title)
        );
    }
    if plan.legend_rows.is_empty() {
        return;
    }
    out.push_str("<g class=\"legend\">\n");
    let first_row = usize::from(!plan.legend_beside_title);
    for (r, row) in plan.legend_rows.iter().enumerate() {
        let top = row_top(first_row + r);
        let mut x = (right - row_width(row)).max(4.0);
        for item in row {
            let mid = top + 9.5;
            match &item.swatch {
                Swatch::Line {
                    colour,
                    dash,
                    width_px: w,
                    fill_opacity,
                } => {
                    if *fill_opacity > 0.0 {
                        let _ = writeln!(
                            out,
                            r#"<rect x="{x:.1}" y="{:.1}" width="{SWATCH}" height="7" fill="{}" fill-opacity="{fill_opacity:.2}"/>"#,
                            mid,
                            colour.hex()
                        );
                    }
                    let _ = writeln!(
                        out,
                        r#"<path d="M{x:.1} {mid:.1}h{SWATCH}" stroke="{}" stroke-width="{:.2}" stroke-linecap="round"{}/>"#,
                        colour.hex(),
                        w.max(2.0),
                        dash_attr(*dash)
                    );
                }
                Swatch::Box(colour) => {
                    let _ = writeln!(
                        out,
                        r#"<rect x="{:.1}" y="{:.1}" width="12" height="12" fill="{}"/>"#,
                        x + (SWATCH - 12.0) / 2.0,
                        mid - 6.0,
                        colour.hex()
                    );
                }
            }
            let _ = writeln!(
                out,
                r#"<text class="legend-label" x="{:.1}" y="{:.1}" font-size="{LEGEND_SIZE}">{}</text>"#,
                x + SWATCH + 6.0,
                mid + LEGEND_SIZE * 0.36,
                escape(&item.label)
            );
            x += item.width() + LEGEND_GAP;
        }
    }
    out.push_str("</g>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(s: &[&str]) -> Vec<String> {
        s.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn common_parts_are_cut_at_separators() {
        let (p, q, rest) = strip_common(&strings(&[
            "depot_route_00_2024-06.csv",
            "depot_route_01_2024-06.csv",
            "depot_route_12_2024-06.csv",
        ]))
        .unwrap();
        assert_eq!((p.as_str(), q.as_str()), ("depot_route_", "_2024-06.csv"));
        assert_eq!(rest, strings(&["00", "01", "12"]));
        // the shared "bus_2024-03-0" is cut back to "bus_2024-03-"
        let (_, _, rest) =
            strip_common(&strings(&["bus_2024-03-04.csv", "bus_2024-03-05.csv"])).unwrap();
        assert_eq!(rest, strings(&["04", "05"]));
        assert_eq!(strip_common(&strings(&["climb", "cruise"])), None);
        assert_eq!(strip_common(&strings(&["a.csv", "a.csv"])), None);
    }

    #[test]
    fn decimation_keeps_the_envelope() {
        let points: Vec<(f64, f64)> = (0..1000)
            .map(|k| (k as f64 / 100.0, (k % 7) as f64))
            .collect();
        let thin = decimate(&points);
        assert!(thin.len() <= 40, "{}", thin.len());
        assert_eq!(thin.first(), points.first());
        assert_eq!(thin.last(), points.last());
        assert!(thin.iter().any(|p| p.1 == 6.0) && thin.iter().any(|p| p.1 == 0.0));
    }
}
