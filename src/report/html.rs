//! HTML building blocks shared by the report and the cue card: the page with its style sheet,
//! tables, number formatting, figures inlined (SVG) or embedded (PNG as a data URI), and any
//! JSON summary turned into tables. Nothing is fetched: the page is one self-contained file.

use std::fmt::Write as _;

use base64::Engine as _;
use serde_json::Value;

pub(crate) use crate::plot::escape;

/// The style sheet of every page: readable on screen, one column, and printable on A4.
const STYLE: &str = r#"
:root { --ink: #222; --muted: #666; --rule: #d8d8d8; --band: #f4f6f8; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", Verdana, sans-serif; color: var(--ink); margin: 0 auto;
       max-width: 1040px; padding: 24px 28px 60px; line-height: 1.45; font-size: 15px; }
h1 { font-size: 24px; margin: 0 0 4px; }
h2 { font-size: 19px; margin: 32px 0 10px; border-bottom: 2px solid var(--rule); padding-bottom: 4px; }
h3 { font-size: 16px; margin: 20px 0 8px; }
h4 { font-size: 15px; margin: 16px 0 6px; }
p.sub { color: var(--muted); margin: 0 0 16px; }
code, pre { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 13px; }
pre { background: var(--band); padding: 10px 12px; overflow-x: auto; white-space: pre-wrap;
      word-break: break-all; border-radius: 4px; }
table { border-collapse: collapse; margin: 6px 0 14px; font-size: 13.5px; }
th, td { border-bottom: 1px solid var(--rule); padding: 4px 10px 4px 0; text-align: left;
         vertical-align: top; }
th { font-weight: bold; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.hash { font-family: "DejaVu Sans Mono", monospace; font-size: 11.5px; word-break: break-all; }
figure.figure { margin: 18px 0 26px; page-break-inside: avoid; }
figure.figure svg, figure.figure img { max-width: 100%; height: auto; display: block;
                                       border: 1px solid var(--rule); }
figcaption { color: var(--muted); font-size: 13px; margin-top: 4px; }
ul.plain { margin: 4px 0 12px; padding-left: 20px; }
p.note { color: var(--muted); font-size: 13px; }
@media print {
  body { max-width: none; padding: 0; font-size: 11pt; }
  h2 { page-break-after: avoid; }
  @page { size: A4; margin: 14mm; }
}
"#;

/// Marks each figure `data-rendered="yes"` once it has been drawn (the browser test reads it)
/// and counts them on `<body data-figures-rendered>`.
const CHECK_SCRIPT: &str = r#"
window.addEventListener('load', function () {
  var drawn = 0;
  document.querySelectorAll('figure.figure').forEach(function (f) {
    var img = f.querySelector('img'), svg = f.querySelector('svg');
    var ok = img ? (img.complete && img.naturalWidth > 0)
                 : (svg !== null && svg.getBoundingClientRect().width > 0);
    f.setAttribute('data-rendered', ok ? 'yes' : 'no');
    if (ok) { drawn += 1; }
  });
  document.body.setAttribute('data-figures-rendered', String(drawn));
});
"#;

/// A whole HTML page: `title`, the shared style sheet plus `extra_css`, and `body` (HTML).
pub(crate) fn page(title: &str, extra_css: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
<title>{}</title>\n<style>{STYLE}{extra_css}</style>\n</head>\n<body>\n{body}\n\
<script>{CHECK_SCRIPT}</script>\n</body>\n</html>\n",
        escape(title)
    )
}

/// A table. `header` cells are text (escaped here); `rows` cells are HTML, with `num`
/// cells right-aligned.
pub(crate) fn table(header: &[String], rows: &[Vec<Cell>]) -> String {
    let mut out = String::from("<table>\n");
    if !header.is_empty() {
        out.push_str("<thead><tr>");
        for h in header {
            let _ = write!(out, "<th>{}</th>", escape(h));
        }
        out.push_str("</tr></thead>\n");
    }
    out.push_str("<tbody>\n");
    for row in rows {
        out.push_str("<tr>");
        for c in row {
            let _ = match c.class {
                Some(class) => write!(out, "<td class=\"{class}\">{}</td>", c.html),
                None => write!(out, "<td>{}</td>", c.html),
            };
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody>\n</table>\n");
    out
}

/// One table cell: its HTML and an optional class (`num`, `hash`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cell {
    pub html: String,
    pub class: Option<&'static str>,
}

impl Cell {
    /// A text cell (escaped).
    pub fn text(text: &str) -> Self {
        Cell {
            html: escape(text),
            class: None,
        }
    }
    /// A right-aligned number.
    pub fn num(v: f64) -> Self {
        Cell {
            html: escape(&fmt_number(v)),
            class: Some("num"),
        }
    }
    /// A cell of inline code.
    pub fn code(text: &str) -> Self {
        Cell {
            html: format!("<code>{}</code>", escape(text)),
            class: None,
        }
    }
    pub fn with_class(mut self, class: &'static str) -> Self {
        self.class = Some(class);
        self
    }
}

/// A number for a table: integers as they are, others to six significant digits without
/// trailing zeros, very small or very large magnitudes in exponent form.
pub(crate) fn fmt_number(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    if v == v.trunc() && v.abs() < 1e15 {
        return format!("{v:.0}");
    }
    let a = v.abs();
    if !(1e-3..1e9).contains(&a) {
        return format!("{v:.3e}");
    }
    let digits = a.log10().floor() as i32 + 1;
    let decimals = usize::try_from((6 - digits).clamp(0, 6)).unwrap_or(0);
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// An SVG document as an element of the page: the XML declaration dropped and every `id`
/// (and each reference to it) prefixed with `prefix`, so that clip paths of several figures
/// on one page do not collide.
pub(crate) fn inline_svg(svg: &str, prefix: &str) -> String {
    let body = match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    };
    body.replace("id=\"", &format!("id=\"{prefix}-"))
        .replace("url(#", &format!("url(#{prefix}-"))
        .replace("href=\"#", &format!("href=\"#{prefix}-"))
}

/// A PNG as an `<img>` with a data URI.
pub(crate) fn png_img(png: &[u8], alt: &str) -> String {
    format!(
        "<img alt=\"{}\" src=\"data:image/png;base64,{}\">",
        escape(alt),
        base64::engine::general_purpose::STANDARD.encode(png)
    )
}

/// Rows of an array of objects shown before the rest is summarised.
const MAX_ROWS: usize = 200;

fn is_scalar(v: &Value) -> bool {
    !matches!(v, Value::Array(_) | Value::Object(_))
}

fn scalar_cell(v: &Value) -> Cell {
    match v {
        Value::Number(n) => n
            .as_f64()
            .map_or_else(|| Cell::text(&n.to_string()), Cell::num),
        Value::String(s) => Cell::text(s),
        Value::Bool(b) => Cell::text(if *b { "yes" } else { "no" }),
        Value::Null => Cell::text("—"),
        // compact form of a nested value inside a table cell
        other => Cell::code(&other.to_string()),
    }
}

/// Whether an object member goes into the object's key/value table: a scalar, or a list of
/// numbers (a list of strings gets its own heading and list).
fn in_key_table(v: &Value) -> bool {
    match v {
        Value::Array(a) => a.iter().all(is_scalar) && a.iter().any(|x| !x.is_string()),
        other => is_scalar(other),
    }
}

/// A value inside a table cell: a scalar, a list of scalars joined, or compact JSON.
fn cell(v: &Value) -> Cell {
    match v {
        Value::Array(a) if a.iter().all(is_scalar) => {
            let parts: Vec<String> = a
                .iter()
                .map(|x| match x {
                    Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), fmt_number),
                    Value::String(s) => s.clone(),
                    other => other.to_string(),
                })
                .collect();
            Cell::text(&parts.join(", "))
        }
        other => scalar_cell(other),
    }
}

/// A JSON value as HTML: an object's scalar members as a key/value table, then each nested
/// member under its own heading; an array of objects as one table (columns in order of first
/// appearance); an array of strings as a list; a matrix as a grid.
pub(crate) fn json_html(v: &Value, depth: usize) -> String {
    let mut out = String::new();
    match v {
        Value::Object(map) => {
            let rows: Vec<Vec<Cell>> = map
                .iter()
                .filter(|(_, v)| in_key_table(v))
                .map(|(k, v)| vec![Cell::code(k), cell(v)])
                .collect();
            if !rows.is_empty() {
                out += &table(&["key".into(), "value".into()], &rows);
            }
            for (k, v) in map.iter().filter(|(_, v)| !in_key_table(v)) {
                let h = (depth + 3).min(6);
                let _ = writeln!(out, "<h{h}><code>{}</code></h{h}>", escape(k));
                out += &json_html(v, depth + 1);
            }
        }
        Value::Array(a) if a.is_empty() => out.push_str("<p class=\"note\">(none)</p>\n"),
        Value::Array(a) if a.iter().all(Value::is_object) => out += &objects_table(a),
        Value::Array(a) if a.iter().all(Value::is_string) => {
            out.push_str("<ul class=\"plain\">\n");
            for s in a.iter().filter_map(Value::as_str) {
                let _ = writeln!(out, "<li>{}</li>", escape(s));
            }
            out.push_str("</ul>\n");
        }
        Value::Array(a) if a.iter().all(Value::is_array) => {
            let rows: Vec<Vec<Cell>> = a
                .iter()
                .filter_map(Value::as_array)
                .map(|r| r.iter().map(scalar_cell).collect())
                .collect();
            out += &table(&[], &rows);
        }
        other => {
            let _ = writeln!(out, "<p>{}</p>", cell(other).html);
        }
    }
    out
}

/// An object with each member that is itself an object of scalars spread into columns
/// named `member.key` (a front point's `variables` and `objectives`, one column each).
fn flattened(o: &serde_json::Map<String, Value>) -> serde_json::Map<String, Value> {
    let mut out = serde_json::Map::new();
    for (k, v) in o {
        match v {
            Value::Object(inner) if !inner.is_empty() && inner.values().all(is_scalar) => {
                for (ik, iv) in inner {
                    out.insert(format!("{k}.{ik}"), iv.clone());
                }
            }
            other => {
                out.insert(k.clone(), other.clone());
            }
        }
    }
    out
}

fn objects_table(a: &[Value]) -> String {
    let flat: Vec<serde_json::Map<String, Value>> = a
        .iter()
        .filter_map(Value::as_object)
        .map(flattened)
        .collect();
    let mut columns: Vec<String> = Vec::new();
    for o in &flat {
        for k in o.keys() {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
    }
    let rows: Vec<Vec<Cell>> = flat
        .iter()
        .take(MAX_ROWS)
        .map(|o| {
            columns
                .iter()
                .map(|c| o.get(c).map_or_else(|| Cell::text(""), cell))
                .collect()
        })
        .collect();
    let mut out = table(&columns, &rows);
    if a.len() > MAX_ROWS {
        let _ = writeln!(
            out,
            "<p class=\"note\">… and {} more rows in the JSON file.</p>",
            a.len() - MAX_ROWS
        );
    }
    out
}

/// `YYYY-MM-DD HH:MM:SS UTC` of a Unix time (proleptic Gregorian; H. Hinnant's
/// `civil_from_days`).
pub(crate) fn utc_time(unix_s: u64) -> String {
    let days = i64::try_from(unix_s / 86_400).unwrap_or(0);
    let secs = unix_s % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_exact_where_integer() {
        assert_eq!(fmt_number(26683.138813), "26683.1");
        assert_eq!(fmt_number(0.8896), "0.8896");
        assert_eq!(fmt_number(223.77656), "223.777");
        assert_eq!(fmt_number(19700.0), "19700");
        assert_eq!(fmt_number(-47.0934), "-47.0934");
        assert_eq!(fmt_number(2.5e-5), "2.500e-5");
        assert_eq!(fmt_number(f64::NAN), "—");
    }

    #[test]
    fn unix_times_become_dates() {
        assert_eq!(utc_time(0), "1970-01-01 00:00:00 UTC");
        // 2000-02-29 12:34:56 UTC, a leap day
        assert_eq!(utc_time(951_827_696), "2000-02-29 12:34:56 UTC");
    }

    #[test]
    fn svg_ids_are_made_unique_per_figure() {
        let svg = r#"<?xml version="1.0"?><svg><clipPath id="clip-0"/><g clip-path="url(#clip-0)"/></svg>"#;
        let s = inline_svg(svg, "f2");
        assert!(s.starts_with("<svg>"));
        assert!(s.contains(r#"id="f2-clip-0""#) && s.contains("url(#f2-clip-0)"));
    }

    #[test]
    fn json_becomes_tables_lists_and_headings() {
        let v: Value = serde_json::from_str(
            r#"{"energy_j": 1.5, "feasible": true, "note": "a<b",
                "trips": [{"file": "A", "error_pct": -4.25}, {"file": "B", "extra": 1}],
                "warnings": ["w1"], "correlation": [[1.0, 0.5], [0.5, 1.0]]}"#,
        )
        .unwrap();
        let h = json_html(&v, 0);
        assert!(
            h.contains("<code>energy_j</code></td><td class=\"num\">1.5</td>"),
            "{h}"
        );
        assert!(h.contains("<td>yes</td>") && h.contains("a&lt;b"), "{h}");
        assert!(
            h.contains("<th>file</th><th>error_pct</th><th>extra</th>"),
            "{h}"
        );
        assert!(h.contains("<li>w1</li>"), "{h}");
        assert!(h.contains("<h3><code>correlation</code></h3>"), "{h}");
        assert!(h.contains("<td class=\"num\">0.5</td>"), "{h}");
    }
}
