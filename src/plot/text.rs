//! Text measurement and escaping for the SVG writer.
//!
//! Labels are laid out (legend wrapping, margins, tick spacing) from the advance widths of the
//! embedded DejaVu Sans, read from `fonts/DejaVuSans*.ttf` (2048 units per em). Kerning is
//! ignored: it changes a label's width by well under 2 %.

/// Advance widths of U+0020..=U+007E, DejaVu Sans (Book), in font units.
const BOOK_ASCII: [u16; 95] = [
    651, 821, 942, 1716, 1303, 1946, 1597, 563, 799, 799, 1024, 1716, 651, 739, 651, 690, 1303,
    1303, 1303, 1303, 1303, 1303, 1303, 1303, 1303, 1303, 690, 690, 1716, 1716, 1716, 1087, 2048,
    1401, 1405, 1430, 1577, 1294, 1178, 1587, 1540, 604, 604, 1343, 1141, 1767, 1532, 1612, 1235,
    1612, 1423, 1300, 1251, 1499, 1401, 2025, 1403, 1251, 1403, 799, 690, 799, 1716, 1024, 1024,
    1255, 1300, 1126, 1300, 1260, 721, 1300, 1298, 569, 569, 1186, 569, 1995, 1298, 1253, 1300,
    1300, 842, 1067, 803, 1298, 1212, 1675, 1212, 1212, 1075, 1303, 690, 1303, 1716,
];

/// Advance widths of U+0020..=U+007E, DejaVu Sans Bold, in font units.
const BOLD_ASCII: [u16; 95] = [
    713, 934, 1067, 1716, 1425, 2052, 1786, 627, 936, 936, 1071, 1716, 778, 850, 778, 748, 1425,
    1425, 1425, 1425, 1425, 1425, 1425, 1425, 1425, 1425, 819, 819, 1716, 1716, 1716, 1188, 2048,
    1585, 1561, 1503, 1700, 1399, 1399, 1681, 1714, 762, 762, 1587, 1305, 2038, 1714, 1741, 1501,
    1741, 1577, 1475, 1397, 1663, 1585, 2259, 1579, 1483, 1485, 936, 748, 936, 1716, 1024, 1024,
    1382, 1466, 1214, 1466, 1389, 891, 1466, 1458, 702, 702, 1362, 702, 2134, 1458, 1407, 1466,
    1466, 1010, 1219, 979, 1458, 1335, 1892, 1321, 1335, 1192, 1458, 748, 1458, 1716,
];

/// Advance widths of U+00A0..=U+00FF (Latin-1), DejaVu Sans (Book), in font units.
const BOOK_LATIN1: [u16; 96] = [
    651, 821, 1303, 1303, 1303, 1303, 690, 1024, 1024, 2048, 965, 1253, 1716, 739, 2048, 1024,
    1024, 1716, 821, 821, 1024, 1303, 1303, 651, 1024, 821, 965, 1253, 1985, 1985, 1985, 1087,
    1401, 1401, 1401, 1401, 1401, 1401, 1995, 1430, 1294, 1294, 1294, 1294, 604, 604, 604, 604,
    1587, 1532, 1612, 1612, 1612, 1612, 1612, 1716, 1612, 1499, 1499, 1499, 1499, 1251, 1239, 1290,
    1255, 1255, 1255, 1255, 1255, 1255, 2011, 1126, 1260, 1260, 1260, 1260, 569, 569, 569, 569,
    1253, 1298, 1253, 1253, 1253, 1253, 1253, 1716, 1253, 1298, 1298, 1298, 1298, 1212, 1300, 1212,
];

/// Font units per em of DejaVu Sans.
const UNITS_PER_EM: f64 = 2048.0;

/// Width of one character in font units (Book weight).
fn advance_book(c: char) -> u16 {
    match c {
        ' '..='~' => BOOK_ASCII[c as usize - 0x20],
        '\u{a0}'..='\u{ff}' => BOOK_LATIN1[c as usize - 0xa0],
        // mathematical operators and arrows (−, ≤, ≈, →) share the width of `+`
        '\u{2190}'..='\u{22ff}' => 1716,
        '–' => 1024,
        '—' | '…' | '‰' => 2048,
        // Latin Extended-A and Greek are close to the width of `n`
        _ => 1298,
    }
}

/// Width of `text` in pixels at `size_px`, in the regular or bold weight.
pub(crate) fn width_px(text: &str, size_px: f64, bold: bool) -> f64 {
    let units: u32 = text
        .chars()
        .map(|c| match (bold, c) {
            (true, ' '..='~') => u32::from(BOLD_ASCII[c as usize - 0x20]),
            // bold glyphs outside ASCII are about 8 % wider
            (true, _) => u32::from(advance_book(c)) * 108 / 100,
            (false, _) => u32::from(advance_book(c)),
        })
        .sum();
    f64::from(units) / UNITS_PER_EM * size_px
}

/// Shortens `text` to at most `max_chars` characters, ending it with `…` when cut.
pub(crate) fn truncate(text: &str, max_chars: usize) -> String {
    if text.chars().count() <= max_chars {
        text.to_string()
    } else {
        let mut out: String = text.chars().take(max_chars.saturating_sub(1)).collect();
        out.push('…');
        out
    }
}

/// Shortens `text` to at most `max_chars` characters by cutting its middle, so that both
/// ends of a file name stay readable: `bus_route_12_2024-06-01.csv` → `bus_route_…-06-01.csv` (21).
pub(crate) fn truncate_middle(text: &str, max_chars: usize) -> String {
    let n = text.chars().count();
    if n <= max_chars || max_chars < 3 {
        return truncate(text, max_chars);
    }
    let tail = (max_chars - 1) / 2;
    let head = max_chars - 1 - tail;
    let mut out: String = text.chars().take(head).collect();
    out.push('…');
    out.extend(text.chars().skip(n - tail));
    out
}

/// Escapes `&`, `<`, `>`, `"` and `'` for SVG text and attribute values, and drops control
/// characters that XML 1.0 forbids.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(' '),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_follow_the_font() {
        // "0" is 1303 units: 13 px · 1303/2048 = 8.27 px
        assert!((width_px("0", 13.0, false) - 8.271).abs() < 1e-3);
        assert!(width_px("speed", 13.0, true) > width_px("speed", 13.0, false));
        assert_eq!(width_px("", 13.0, false), 0.0);
    }

    #[test]
    fn escaping_and_truncation() {
        assert_eq!(escape("a<b & \"c\"\u{7}"), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(truncate("abcdef", 4), "abc…");
        assert_eq!(truncate("abc", 4), "abc");
        assert_eq!(
            truncate_middle("bus_route_12_2024-06-01.csv", 21),
            "bus_route_…-06-01.csv"
        );
        assert_eq!(truncate_middle("abc", 4), "abc");
    }
}
