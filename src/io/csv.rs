//! A small, strict CSV reader for numeric tables with a header row.
//!
//! Every cell of a numeric column must parse as a finite number; an error names the file, the
//! line (1-based, counting the header) and the column. Lines starting with `#` and blank lines
//! are skipped.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A parsed numeric CSV: columns by header name, plus the source line of each row.
#[derive(Debug, Clone)]
pub struct NumericCsv {
    pub path: PathBuf,
    pub headers: Vec<String>,
    columns: HashMap<String, Vec<f64>>,
    /// 1-based line number of each data row in the file.
    pub lines: Vec<usize>,
}

impl NumericCsv {
    /// Parses `text` (the content of `path`), reading the named columns. `required` must all
    /// be present; `optional` are read when present. Other columns are ignored. `expected`
    /// describes the schema for error messages.
    pub fn parse(
        path: &Path,
        text: &str,
        delimiter: char,
        required: &[&str],
        optional: &[&str],
        expected: &str,
    ) -> Result<Self> {
        let mut rows = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((_, header_line)) = rows.next() else {
            return Err(Error::EmptyFile {
                path: path.into(),
                expected: expected.into(),
            });
        };
        let headers: Vec<String> = header_line
            .split(delimiter)
            .map(|h| h.trim().trim_matches('"').to_string())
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
        let wanted: Vec<(usize, &str)> = headers
            .iter()
            .enumerate()
            .filter(|(_, h)| required.contains(&h.as_str()) || optional.contains(&h.as_str()))
            .map(|(i, h)| (i, h.as_str()))
            .collect();
        let mut columns: HashMap<String, Vec<f64>> = wanted
            .iter()
            .map(|(_, h)| (h.to_string(), Vec::new()))
            .collect();
        let mut lines = Vec::new();
        for (line_no, line) in rows {
            let cells: Vec<&str> = line.split(delimiter).collect();
            for &(idx, name) in &wanted {
                let cell = cells
                    .get(idx)
                    .map(|c| c.trim().trim_matches('"'))
                    .unwrap_or("");
                let value: f64 = cell.parse().map_err(|_| Error::BadValue {
                    path: path.into(),
                    line: line_no,
                    column: name.into(),
                    message: if cell.is_empty() {
                        "empty cell, expected a number".into()
                    } else {
                        format!("`{cell}` is not a number")
                    },
                })?;
                if !value.is_finite() {
                    return Err(Error::BadValue {
                        path: path.into(),
                        line: line_no,
                        column: name.into(),
                        message: format!("`{cell}` is not a finite number"),
                    });
                }
                if let Some(col) = columns.get_mut(name) {
                    col.push(value);
                }
            }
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
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.into(),
            source,
        })?;
        Self::parse(path, &text, delimiter, required, optional, expected)
    }

    /// A column that was read, if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.get(name).map(|v| v.as_slice())
    }

    /// Checks that a column is strictly increasing, naming the first offending line.
    pub fn check_increasing(&self, name: &str) -> Result<()> {
        if let Some(col) = self.column(name) {
            for i in 1..col.len() {
                if col[i] <= col[i - 1] {
                    return Err(Error::BadValue {
                        path: self.path.clone(),
                        line: self.lines[i],
                        column: name.into(),
                        message: format!(
                            "{} does not increase (previous row {}): expected strictly increasing values",
                            col[i],
                            col[i - 1]
                        ),
                    });
                }
            }
        }
        Ok(())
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
}
