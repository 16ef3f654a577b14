//! A small, strict CSV reader for numeric tables with a header row.
//!
//! Every cell of a numeric column must parse as a finite number; an error names the file, the
//! line (1-based, counting the header) and the column. Lines starting with `#` and blank lines
//! are skipped.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

pub use super::decimal::parse_f64;
use super::decimal::{plain_decimal_prefix, word_at, HIGHS, ONES};

/// Most data rows one CSV file may hold (docs/guide.md, "Limits"): a 10 Hz log of 55 hours.
pub const MAX_ROWS: usize = 2_000_000;

/// A parsed numeric CSV: the columns that were asked for, plus the source line of each row.
#[derive(Debug, Clone)]
pub struct NumericCsv {
    pub path: PathBuf,
    pub headers: Vec<String>,
    /// (name, values) of each column read, in header order.
    columns: Vec<(String, Vec<f64>)>,
    /// 1-based line number of each data row in the file.
    pub lines: Vec<usize>,
}

/// A cursor over the lines of a text, for one pass over its bytes.
#[derive(Clone, Copy)]
struct Rows<'a> {
    text: &'a str,
    /// Byte offset of the next line.
    start: usize,
    /// 1-based number of the line at `start`, less one.
    line_no: usize,
}

impl<'a> Rows<'a> {
    fn new(text: &'a str) -> Self {
        Rows {
            text,
            start: 0,
            line_no: 0,
        }
    }

    /// The end of the line that holds offset `from`: the offset of its `\n`, or the text's end.
    fn line_end(&self, from: usize) -> usize {
        let bytes = self.text.as_bytes();
        let from = from.min(bytes.len());
        memchr::memchr(b'\n', &bytes[from..]).map_or(bytes.len(), |e| from + e)
    }

    /// Moves to the next line that holds data or the header — blank lines and `#` comments
    /// are skipped — and returns its (1-based number, byte offset). The caller reads the line
    /// and then calls [`Rows::done`] with its end. Lines are cut at ASCII bytes, so every
    /// slice of the text is valid UTF-8.
    #[inline(always)]
    fn next_start(&mut self) -> Option<(usize, usize)> {
        // the common case first: a line that starts with a digit holds data
        if self
            .text
            .as_bytes()
            .get(self.start)
            .is_some_and(u8::is_ascii_digit)
        {
            self.line_no += 1;
            return Some((self.line_no, self.start));
        }
        self.next_start_skipping()
    }

    /// [`Rows::next_start`] from a line that does not start with a digit: blank lines and
    /// comments are skipped.
    #[inline(never)]
    fn next_start_skipping(&mut self) -> Option<(usize, usize)> {
        let bytes = self.text.as_bytes();
        while self.start < bytes.len() {
            let start = self.start;
            self.line_no += 1;
            // the first byte that is not a blank of `char::is_whitespace` (the ASCII blanks,
            // \r and the vertical tab), or the newline
            let first = bytes[start..]
                .iter()
                .find(|&&b| b == b'\n' || !(b.is_ascii_whitespace() || b == 0x0B));
            let data = match first {
                None | Some(b'\n' | b'#') => false,
                // a non-ASCII first byte may be Unicode whitespace: decide on the characters
                Some(&b) if b >= 0x80 => {
                    let t = self.text[start..self.line_end(start)].trim_start();
                    !(t.is_empty() || t.starts_with('#'))
                }
                Some(_) => true,
            };
            if data {
                return Some((self.line_no, start));
            }
            self.done(self.line_end(start));
        }
        None
    }

    /// Marks the current line read, up to its end `end` (from [`Rows::line_end`]).
    fn done(&mut self, end: usize) {
        self.start = end + 1;
    }

    /// The next data or header line, as (1-based number, content without a trailing `\r`).
    fn next_line(&mut self) -> Option<(usize, &'a str)> {
        let (line_no, start) = self.next_start()?;
        let end = self.line_end(start);
        self.done(end);
        let line = &self.text[start..end];
        Some((line_no, line.strip_suffix('\r').unwrap_or(line)))
    }
}

fn unquote(cell: &str) -> &str {
    cell.trim().trim_matches('"')
}

/// A cell without surrounding ASCII blanks and quotes.
#[inline]
fn unquote_bytes(mut c: &[u8]) -> &[u8] {
    while let [b' ' | b'\t' | b'\r' | b'"', rest @ ..] = c {
        c = rest;
    }
    while let [rest @ .., b' ' | b'\t' | b'\r' | b'"'] = c {
        c = rest;
    }
    c
}

/// The finite number in a (trimmed, unquoted) cell, or what is wrong with it.
#[inline]
fn number_cell(cell: &[u8]) -> std::result::Result<f64, String> {
    let shown = || String::from_utf8_lossy(cell);
    match parse_f64(cell) {
        Some(v) if v.is_finite() => Ok(v),
        Some(_) => Err(format!("`{}` is not a finite number", shown())),
        None if cell.is_empty() => Err("empty cell, expected a number".into()),
        None => Err(format!("`{}` is not a number", shown())),
    }
}

/// The high bit of each byte of `w` that equals `b` (exact up to the first such byte, which
/// is all the callers read).
#[inline]
fn bytes_equal(w: u64, b: u8) -> u64 {
    let x = w ^ (ONES * u64::from(b));
    x.wrapping_sub(ONES) & !x & HIGHS
}

/// The offset of the first `delim` or `\n` in `bytes` from `j`, or the text's end: where a
/// cell that is not read ends.
#[inline]
fn cell_end(bytes: &[u8], mut j: usize, delim: u8) -> usize {
    while let Some(w) = word_at(bytes, j) {
        let hits = bytes_equal(w, delim) | bytes_equal(w, b'\n');
        if hits != 0 {
            return j + (hits.trailing_zeros() / 8) as usize;
        }
        j += 8;
    }
    while bytes.get(j).is_some_and(|&c| c != delim && c != b'\n') {
        j += 1;
    }
    j
}

/// The first index `i` where `bad(a[i], b[i])` holds (`a` and `b` of one length). Eight
/// pairs at a time, with no early exit inside the eight (a loop the compiler vectorises),
/// then one by one in the eight that holds it.
#[inline]
fn first_where(a: &[f64], b: &[f64], bad: impl Fn(f64, f64) -> bool) -> Option<usize> {
    const CHUNK: usize = 8;
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut start = 0;
    for (ca, cb) in a.chunks_exact(CHUNK).zip(b.chunks_exact(CHUNK)) {
        if ca
            .iter()
            .zip(cb)
            .fold(false, |any, (&x, &y)| any | bad(x, y))
        {
            break;
        }
        start += CHUNK;
    }
    (start..n).find(|&i| bad(a[i], b[i]))
}

/// Reads rows with [`plain_row`] for as long as they are plain (and fewer than [`MAX_ROWS`]),
/// pushing each row's values and line; stops before the first row that is not, which
/// `rows` then returns next, for the general reader. In a function of its own, the loop
/// keeps its state in registers.
#[inline(never)]
fn read_plain_rows(
    rows: &mut Rows,
    delim: u8,
    slot_of: &[Option<usize>],
    columns: &mut [(String, Vec<f64>)],
    lines: &mut Vec<usize>,
) {
    let bytes = rows.text.as_bytes();
    loop {
        let before = *rows;
        let Some((line_no, start)) = rows.next_start() else {
            return;
        };
        if lines.len() == MAX_ROWS {
            *rows = before;
            return;
        }
        match plain_row(bytes, start, delim, slot_of, columns) {
            Some(end) => {
                rows.done(end);
                lines.push(line_no);
            }
            None => {
                for (_, column) in columns.iter_mut() {
                    column.truncate(lines.len());
                }
                *rows = before;
                return;
            }
        }
    }
}

/// Reads the row at `start` when it is plain: every wanted cell a plain decimal of 1 to 15
/// digits (no blanks, quotes or exponents) ending at the delimiter or the line's end (`\n`,
/// `\r\n` or the text's end). Pushes the values onto their columns (by slot) and returns the
/// offset of the row's end (for [`Rows::done`]); `None` sends the row to the general reader
/// (the caller first drops what this row pushed), which gives the same values for a plain
/// row (a trimmed, unquoted cell through [`parse_f64`]) and the error for a bad one. The
/// delimiter must not be a byte of a number.
#[inline]
fn plain_row(
    bytes: &[u8],
    start: usize,
    delim: u8,
    slot_of: &[Option<usize>],
    columns: &mut [(String, Vec<f64>)],
) -> Option<usize> {
    let mut j = start;
    let (last, wanted) = slot_of.split_last()?;
    for slot in wanted {
        match slot {
            Some(slot) => {
                let (v, used) = plain_decimal_prefix(&bytes[j..]);
                columns[*slot].1.push(v?);
                j += used;
            }
            // a cell that is not read is only split
            None => j = cell_end(bytes, j, delim),
        }
        if bytes.get(j) != Some(&delim) {
            return None;
        }
        j += 1;
    }
    // the last cell read: wanted (it is the last wanted one)
    let (v, used) = plain_decimal_prefix(&bytes[j..]);
    columns[(*last)?].1.push(v?);
    j += used;
    match bytes.get(j) {
        // the rest of the line past the last wanted cell is not read
        Some(&c) if c == delim => {
            Some(memchr::memchr(b'\n', &bytes[j..]).map_or(bytes.len(), |e| j + e))
        }
        Some(b'\r') if matches!(bytes.get(j + 1), None | Some(b'\n')) => Some(j + 1),
        None | Some(b'\n') => Some(j),
        _ => None,
    }
}

impl NumericCsv {
    /// Parses `text` (the content of `path`), reading the named columns. `required` must all
    /// be present; `optional` are read when present. Other columns are ignored. `expected`
    /// describes the schema for error messages. A wanted column that appears twice in the
    /// header is an error (which one was meant?). The column positions are resolved once from
    /// the header; each row is split in place, with no allocation per row or cell.
    pub fn parse(
        path: &Path,
        text: &str,
        delimiter: char,
        required: &[&str],
        optional: &[&str],
        expected: &str,
    ) -> Result<Self> {
        Self::parse_rows(path, text, delimiter, (required, optional), expected, true)
    }

    /// [`NumericCsv::parse`]; `plain_rows` lets plain rows take the one-pass reader
    /// [`plain_row`] (off only in the test that checks both readers agree).
    fn parse_rows(
        path: &Path,
        text: &str,
        delimiter: char,
        (required, optional): (&[&str], &[&str]),
        expected: &str,
        plain_rows: bool,
    ) -> Result<Self> {
        let mut rows = Rows::new(text);
        let Some((header_no, header_line)) = rows.next_line() else {
            return Err(Error::EmptyFile {
                path: path.into(),
                expected: expected.into(),
            });
        };
        let headers: Vec<String> = header_line
            .split(delimiter)
            .map(|h| unquote(h).to_string())
            .collect();
        for r in required {
            if !headers.iter().any(|h| h == r) {
                return Err(Error::MissingColumn {
                    path: path.into(),
                    column: (*r).into(),
                    expected: expected.into(),
                });
            }
        }
        // slot of each header position (None: not read), resolved once
        let mut slot_of: Vec<Option<usize>> = vec![None; headers.len()];
        let mut columns: Vec<(String, Vec<f64>)> = Vec::new();
        for (i, h) in headers.iter().enumerate() {
            if !(required.contains(&h.as_str()) || optional.contains(&h.as_str())) {
                continue;
            }
            if let Some(first) = headers.iter().position(|x| x == h).filter(|&f| f < i) {
                return Err(Error::BadValue {
                    path: path.into(),
                    line: header_no,
                    column: h.clone(),
                    message: format!(
                        "the header names this column twice (columns {} and {}): expected each \
                         column once ({expected})",
                        first + 1,
                        i + 1
                    ),
                });
            }
            slot_of[i] = Some(columns.len());
            columns.push((h.clone(), Vec::new()));
        }
        let last_wanted = slot_of.iter().rposition(Option::is_some);
        let Ok(delim) = u8::try_from(delimiter) else {
            return Err(Error::Parse {
                path: path.into(),
                message: format!("delimiter {delimiter:?}: expected an ASCII character"),
            });
        };
        // one allocation per column: at most one row per newline
        let capacity = (memchr::memchr_iter(b'\n', text.as_bytes()).count() + 1).min(MAX_ROWS);
        for (_, values) in &mut columns {
            values.reserve_exact(capacity);
        }
        let mut lines = Vec::with_capacity(capacity);
        let bytes = text.as_bytes();
        // cells past the last wanted one are not split
        let n_cells = last_wanted.map_or(0, |l| l + 1);
        let plain_rows = plain_rows
            && n_cells > 0
            && !(delim.is_ascii_digit() || matches!(delim, b'.' | b'+' | b'-' | b'\r' | b'\n'));
        loop {
            if plain_rows {
                read_plain_rows(
                    &mut rows,
                    delim,
                    &slot_of[..n_cells],
                    &mut columns,
                    &mut lines,
                );
            }
            let Some((line_no, start)) = rows.next_start() else {
                break;
            };
            if lines.len() == MAX_ROWS {
                return Err(Error::TooLarge {
                    context: format!("{}:{line_no}", path.display()),
                    what: "data rows".into(),
                    size: (MAX_ROWS + 1) as f64,
                    limit: MAX_ROWS,
                    hint: "split the file".into(),
                });
            }
            let bad = |idx: usize, message: String| Error::BadValue {
                path: path.into(),
                line: line_no,
                column: headers[idx].clone(),
                message,
            };
            // one pass over the row: each wanted cell is parsed where its delimiter is found
            let (mut col, mut cell_start, mut j) = (0usize, start, start);
            while col < n_cells {
                // the text's end acts as a newline
                let c = bytes.get(j).copied().unwrap_or(b'\n');
                if c != delim && c != b'\n' {
                    j += 1;
                    continue;
                }
                if let Some(slot) = slot_of[col] {
                    let cell = unquote_bytes(&bytes[cell_start..j]);
                    columns[slot]
                        .1
                        .push(number_cell(cell).map_err(|m| bad(col, m))?);
                }
                col += 1;
                cell_start = j + 1;
                if c == b'\n' {
                    break;
                }
                j += 1;
            }
            // a wanted cell past the row's end is empty
            if let Some(idx) = (col..n_cells).find(|&i| slot_of[i].is_some()) {
                return Err(bad(idx, "empty cell, expected a number".into()));
            }
            rows.done(rows.line_end(j));
            lines.push(line_no);
        }
        if lines.is_empty() {
            return Err(Error::EmptyFile {
                path: path.into(),
                expected: format!("data rows after the header ({expected})"),
            });
        }
        Ok(NumericCsv {
            path: path.into(),
            headers,
            columns,
            lines,
        })
    }

    /// Reads and parses a file.
    pub fn read(
        path: &Path,
        delimiter: char,
        required: &[&str],
        optional: &[&str],
        expected: &str,
    ) -> Result<Self> {
        let text = super::read_text(path)?;
        Self::parse(path, &text, delimiter, required, optional, expected)
    }

    /// The header names of CSV `text` (the first line that is neither blank nor a `#`
    /// comment), without reading the rows: to choose the columns before parsing.
    pub fn header_names(text: &str, delimiter: char) -> Vec<String> {
        text.split('\n')
            .map(|l| l.trim_start())
            .find(|l| !l.is_empty() && !l.starts_with('#'))
            .map(|l| l.split(delimiter).map(|h| unquote(h).to_string()).collect())
            .unwrap_or_default()
    }

    /// A column that was read, if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// A column that was read, moved out (no copy); None when absent or already taken.
    pub fn take_column(&mut self, name: &str) -> Option<Vec<f64>> {
        let (_, values) = self.columns.iter_mut().find(|(n, _)| n == name)?;
        let values = std::mem::take(values);
        self.columns.retain(|(n, _)| n != name);
        Some(values)
    }

    /// Checks that every value of a column lies in `[lo, hi]`, naming the first offending
    /// line; `what` says what the column holds ("an elevation [m]").
    pub fn check_range(&self, name: &str, lo: f64, hi: f64, what: &str) -> Result<()> {
        if let Some(col) = self.column(name) {
            if let Some(i) = first_where(col, col, |v, _| !(lo..=hi).contains(&v)) {
                return Err(Error::BadValue {
                    path: self.path.clone(),
                    line: self.lines[i],
                    column: name.into(),
                    message: format!(
                        "{} is out of range: expected {what} in [{}, {}]",
                        crate::error::short_number(col[i]),
                        crate::error::short_number(lo),
                        crate::error::short_number(hi)
                    ),
                });
            }
        }
        Ok(())
    }

    /// Checks that a column is strictly increasing, naming the first offending line.
    pub fn check_increasing(&self, name: &str) -> Result<()> {
        let Some(col) = self.column(name) else {
            return Ok(());
        };
        let (prev, next) = (
            &col[..col.len().saturating_sub(1)],
            col.get(1..).unwrap_or(&[]),
        );
        match first_where(next, prev, |v, before| v <= before) {
            None => Ok(()),
            Some(k) => Err(Error::BadValue {
                path: self.path.clone(),
                line: self.lines[k + 1],
                column: name.into(),
                message: format!(
                    "{} does not increase (previous row {}): expected strictly increasing values",
                    col[k + 1],
                    col[k]
                ),
            }),
        }
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// True when there are no data rows (never, after a successful parse).
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<NumericCsv> {
        NumericCsv::parse(Path::new("t.csv"), text, ',', &["a"], &["b"], "a[, b]")
    }

    #[test]
    fn reads_columns_and_skips_comments() {
        let c = parse("# note\na,b,c\n1,2,x\n\n3,4,y\n").unwrap();
        assert_eq!(c.column("a").unwrap(), &[1.0, 3.0]);
        assert_eq!(c.column("b").unwrap(), &[2.0, 4.0]);
        assert_eq!(c.lines, vec![3, 5]);
        assert!(c.column("c").is_none());
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let e = parse("a,b\n1,2\n1,NaN\n").unwrap_err().to_string();
        assert_eq!(e, "t.csv:3: column `b`: `NaN` is not a finite number");
        let e = parse("b\n1\n").unwrap_err().to_string();
        assert!(e.starts_with("t.csv: missing column `a`"), "{e}");
        let e = parse("").unwrap_err().to_string();
        assert!(e.contains("t.csv: the file is empty"), "{e}");
        let e = parse("a,b\n1,2\n0,3\n")
            .unwrap()
            .check_increasing("a")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:3: column `a`: 0 does not increase"),
            "{e}"
        );
    }

    #[test]
    fn checks_find_the_first_bad_row_eight_at_a_time() {
        // columns of 0 to 40 rows with one or two bad values anywhere (chunk edges included):
        // the line named is the first bad one's, as a row-by-row scan finds it
        for n in 0..40usize {
            for bad in 0..n {
                for second in [None, Some(n - 1), Some(bad / 2)] {
                    let mut a: Vec<f64> = (0..n).map(|i| i as f64).collect();
                    let mut b = vec![1.0; n];
                    a[bad] = -1.0;
                    b[bad] = 7.0;
                    if let Some(j) = second {
                        a[j] = -1.0;
                        b[j] = 7.0;
                    }
                    let rows: String = a
                        .iter()
                        .zip(&b)
                        .map(|(x, y)| format!("{x},{y}\n"))
                        .collect();
                    let c = parse(&format!("a,b\n{rows}")).unwrap();
                    let line = |e: Error| match e {
                        Error::BadValue { line, .. } => line,
                        e => panic!("{e}"),
                    };
                    let first_range = (0..n).find(|&i| b[i] > 5.0).unwrap();
                    let e = c.check_range("b", 0.0, 5.0, "b").unwrap_err();
                    assert_eq!(line(e), first_range + 2, "{n} {bad} {second:?}");
                    let first_drop = (1..n).find(|&i| a[i] <= a[i - 1]);
                    match (c.check_increasing("a"), first_drop) {
                        (Ok(()), None) => {}
                        (Err(e), Some(i)) => assert_eq!(line(e), i + 2, "{n} {bad} {second:?}"),
                        (r, f) => panic!("{n} {bad} {second:?}: {r:?} vs {f:?}"),
                    }
                }
            }
        }
    }

    #[test]
    fn the_plain_row_reader_agrees_with_the_general_one() {
        // random tables of plain and awkward cells: blanks, quotes, \r\n, exponents, empty
        // and short rows, comments, long digit strings, non-numbers; the same values, lines
        // and errors either way
        let cells = [
            "0",
            "12.5",
            "-3",
            "1369",
            ".5",
            "5.",
            "+7",
            "-0",
            "1e3",
            " 4",
            "\"6\"",
            "",
            "1234567890123456",
            "123456789012345",
            "x",
            "2.5\r",
            "-",
            "0.000001",
            "7 ",
        ];
        let ends = ["\n", "\r\n", "\n\n", "\n# note\n", ",\n", ",9\n"];
        let mut state: u64 = 0x2545_F491_4F6C_DD1D;
        let mut next = |m: usize| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as usize % m
        };
        let (mut read_ok, mut refused) = (0, 0);
        for case in 0..3000 {
            let header = ["a,b\n", "c,a,b\n", "a,c,b,d\n", "b,a\r\n"][case % 4];
            let n_cols = header.split(',').count();
            let mut text = header.to_string();
            for _ in 0..1 + next(5) {
                let n = if next(8) == 0 {
                    1 + next(n_cols)
                } else {
                    n_cols
                };
                let row: Vec<&str> = (0..n)
                    .map(|_| {
                        if next(3) == 0 {
                            cells[next(cells.len())]
                        } else {
                            cells[next(4)]
                        }
                    })
                    .collect();
                text += &row.join(",");
                text += ends[next(ends.len())];
            }
            if next(4) == 0 {
                text.pop(); // no newline at the end
            }
            let read = |plain| {
                NumericCsv::parse_rows(
                    Path::new("t.csv"),
                    &text,
                    ',',
                    (&["a"], &["b"]),
                    "a, b",
                    plain,
                )
                .map(|c| (c.columns, c.lines))
                .map_err(|e| e.to_string())
            };
            let (fast, general) = (read(true), read(false));
            assert_eq!(format!("{fast:?}"), format!("{general:?}"), "{text:?}");
            if fast.is_ok() {
                read_ok += 1
            } else {
                refused += 1
            }
        }
        assert!(read_ok > 100 && refused > 100, "{read_ok} {refused}");
    }

    #[test]
    fn a_cell_ends_at_the_first_delimiter_or_newline_eight_bytes_at_a_time() {
        // bytes next to the delimiter's and the newline's values (a borrow in the word trick
        // would flag them), high bytes and zeros
        let alphabet = [
            b',', b'\n', b'-', b'+', b'\x0b', b'\t', 0, 0x80, 0xAC, b'1', b';',
        ];
        let mut state: u64 = 0x0123_4567_89AB_CDEF;
        for _ in 0..20_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let len = (state >> 59) as usize + 1;
            let bytes: Vec<u8> = (0..len)
                .map(|k| alphabet[((state >> (2 * k % 56)) % alphabet.len() as u64) as usize])
                .collect();
            for delim in [b',', b';', b'\t'] {
                for j in 0..=len {
                    let naive = (j..len)
                        .find(|&i| bytes[i] == delim || bytes[i] == b'\n')
                        .unwrap_or(len);
                    assert_eq!(cell_end(&bytes, j, delim), naive, "{bytes:?} from {j}");
                }
            }
        }
    }

    #[test]
    fn rows_keep_line_numbers_and_cells_past_the_end_are_empty() {
        let c = parse("a,b\r\n\r\n  # c\n1,2\r\n3\n\x0b\n5,6")
            .unwrap_err()
            .to_string();
        assert_eq!(c, "t.csv:5: column `b`: empty cell, expected a number");
        let c = parse("a,b\r\n\r\n  # c\n1,2\r\n\x0b\n\u{a0}# nbsp\n5,6,7").unwrap();
        assert_eq!(c.column("b").unwrap(), &[2.0, 6.0]);
        assert_eq!(c.lines, vec![4, 7]);
    }

    #[test]
    fn a_repeated_column_is_refused_with_its_positions() {
        let e = parse("a,b,a\n1,2,3\n").unwrap_err().to_string();
        assert!(
            e.starts_with(
                "t.csv:1: column `a`: the header names this column twice (columns 1 and 3)"
            ),
            "{e}"
        );
        // a repeated column that is not read is ignored
        assert!(parse("a,c,c\n1,2,3\n").is_ok());
    }

    #[test]
    fn short_rows_and_ranges_name_the_line() {
        let e = parse("a,b\n1,2\n3\n").unwrap_err().to_string();
        assert_eq!(e, "t.csv:3: column `b`: empty cell, expected a number");
        let c = parse("a,b\n1,2\n3,4e9\n").unwrap();
        let e = c
            .check_range("b", 0.0, 1e6, "a value")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.csv:3: column `b`: 4e9 is out of range: expected a value in [0, 1e6]"
        );
    }
}
