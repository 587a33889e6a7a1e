//! Incremental CSV writer for time series (loads, energies, ...).
//!
//! The header is written and flushed on creation, and every row goes to the operating system as
//! one complete line, so the file is a valid CSV (header plus whole rows) whenever the process
//! is killed.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// How `CsvWriter` formats numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FloatFormat {
    /// Shortest text that parses back to the same `f64`: plain decimal for
    /// `1e-4 <= |x| < 1e15` (and zero), scientific (`1.5e-7`) otherwise.
    #[default]
    Shortest,
    /// Scientific notation with the given digits after the point, e.g. `{:.9e}` for 9.
    Scientific(usize),
}

/// Appends `x` to `out` in the given format. Non-finite values are written as `NaN`, `inf`
/// and `-inf`.
pub(crate) fn push_float(out: &mut String, x: f64, format: FloatFormat) {
    match format {
        FloatFormat::Shortest => push_shortest(out, x, x.abs()),
        // Writing into a String cannot fail.
        FloatFormat::Scientific(digits) if x.is_finite() => {
            let _ = write!(out, "{x:.digits$e}");
        }
        FloatFormat::Scientific(_) => {
            let _ = write!(out, "{x}");
        }
    }
}

/// Shortest round-trip text of `x` (any float type; `abs` is `|x|` as `f64`): plain decimal
/// for `1e-4 <= |x| < 1e15` and zero, scientific otherwise.
pub(crate) fn push_shortest<T>(out: &mut String, x: T, abs: f64)
where
    T: std::fmt::Display + std::fmt::LowerExp,
{
    let _ = if !abs.is_finite() || abs == 0.0 || (1e-4..1e15).contains(&abs) {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// Writes a CSV file with a header line and rows of `f64`.
///
/// Column names should carry their unit, e.g. `t_s`, `fx_n`. Rows are flushed to the operating
/// system every [`flush_every`](CsvWriter::with_flush_every) rows (default: every row).
#[derive(Debug)]
pub struct CsvWriter {
    path: PathBuf,
    out: BufWriter<File>,
    columns: usize,
    format: FloatFormat,
    flush_every: usize,
    unflushed: usize,
    rows: u64,
    line: String,
}

impl CsvWriter {
    /// Creates (truncates) `path` and writes and flushes the header line.
    ///
    /// Column names must be non-empty and may not contain commas, quotes or line breaks.
    pub fn create<S: AsRef<str>>(path: impl AsRef<Path>, columns: &[S]) -> io::Result<Self> {
        Self::create_with_format(path, columns, FloatFormat::default())
    }

    /// Like [`create`](Self::create) with an explicit number format.
    pub fn create_with_format<S: AsRef<str>>(
        path: impl AsRef<Path>,
        columns: &[S],
        format: FloatFormat,
    ) -> io::Result<Self> {
        if columns.is_empty() {
            return Err(invalid("a CSV file needs at least one column"));
        }
        let mut header = String::new();
        for (i, c) in columns.iter().enumerate() {
            let c = c.as_ref();
            if c.is_empty() || c.contains([',', '"', '\n', '\r']) {
                return Err(invalid(format!("invalid CSV column name {c:?}")));
            }
            if i > 0 {
                header.push(',');
            }
            header.push_str(c);
        }
        header.push('\n');
        let path = path.as_ref().to_path_buf();
        let mut out = BufWriter::with_capacity(1 << 16, File::create(&path)?);
        out.write_all(header.as_bytes())?;
        out.flush()?;
        Ok(Self {
            path,
            out,
            columns: columns.len(),
            format,
            flush_every: 1,
            unflushed: 0,
            rows: 0,
            line: String::new(),
        })
    }

    /// Reopens a CSV file written by an earlier `CsvWriter` to continue it after row `rows`:
    /// the header must match `columns`, the file must hold at least `rows` complete data rows,
    /// and everything after them (rows written after a checkpoint, or a torn last line) is cut
    /// off before appending.
    pub fn resume<S: AsRef<str>>(
        path: impl AsRef<Path>,
        columns: &[S],
        rows: u64,
        format: FloatFormat,
    ) -> io::Result<Self> {
        let path = path.as_ref().to_path_buf();
        let text = std::fs::read(&path)?;
        let header: Vec<&str> = columns.iter().map(|c| c.as_ref()).collect();
        let header = format!("{}\n", header.join(","));
        if !text.starts_with(header.as_bytes()) {
            return Err(invalid(format!(
                "{}: its header is not {:?}",
                path.display(),
                header.trim_end()
            )));
        }
        // Byte offset just past the header and `rows` newline-terminated rows.
        let mut end = header.len();
        for k in 0..rows {
            match text[end..].iter().position(|&b| b == b'\n') {
                Some(p) => end += p + 1,
                None => {
                    return Err(invalid(format!(
                        "{}: holds {k} complete rows, the checkpoint needs {rows}",
                        path.display()
                    )))
                }
            }
        }
        let file = std::fs::OpenOptions::new().write(true).open(&path)?;
        file.set_len(end as u64)?;
        file.sync_data()?;
        let file = std::fs::OpenOptions::new().append(true).open(&path)?;
        Ok(Self {
            path,
            out: BufWriter::with_capacity(1 << 16, file),
            columns: columns.len(),
            format,
            flush_every: 1,
            unflushed: 0,
            rows,
            line: String::new(),
        })
    }

    /// Flushes to the operating system every `k` rows (`k = 0` is treated as 1). Rows are
    /// always handed over whole, so a killed process leaves at most the last `k - 1` rows
    /// unwritten, never half a row.
    pub fn with_flush_every(mut self, k: usize) -> Self {
        self.flush_every = k.max(1);
        self
    }

    /// Writes one row; its length must equal the number of columns.
    pub fn write_row(&mut self, values: &[f64]) -> io::Result<()> {
        if values.len() != self.columns {
            return Err(invalid(format!(
                "CSV row has {} values, header has {} columns",
                values.len(),
                self.columns
            )));
        }
        self.line.clear();
        for (i, &v) in values.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            push_float(&mut self.line, v, self.format);
        }
        self.line.push('\n');
        // One write_all per line: BufWriter only ever hands whole lines to the OS.
        self.out.write_all(self.line.as_bytes())?;
        self.rows += 1;
        self.unflushed += 1;
        if self.unflushed >= self.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    /// Flushes buffered rows to the operating system.
    pub fn flush(&mut self) -> io::Result<()> {
        self.unflushed = 0;
        self.out.flush()
    }

    /// Flushes and fsyncs the file (durable against power loss, not only process death).
    pub fn sync(&mut self) -> io::Result<()> {
        self.flush()?;
        self.out.get_ref().sync_data()
    }

    /// Number of data rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Number of columns.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, fsyncs and closes the file.
    pub fn finish(mut self) -> io::Result<()> {
        self.sync()
    }
}

fn invalid(msg: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg.into())
}

/// The named columns of a CSV written by [`CsvWriter`] (a header line, then numbers), one
/// `Vec` per name in the order asked. A last row where one of them is missing or not a number
/// (torn by a crash) is skipped; such a row anywhere else is an error, as are an unreadable
/// file and a missing column. The message names the file, and the line or the columns.
pub fn read_columns_checked<const N: usize>(
    path: &Path,
    names: [&str; N],
) -> Result<[Vec<f64>; N], String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines
        .next()
        .ok_or_else(|| format!("{}: empty file", path.display()))?
        .split(',')
        .collect();
    let mut idx = [0usize; N];
    for (i, n) in idx.iter_mut().zip(names) {
        *i = head.iter().position(|h| *h == n).ok_or_else(|| {
            format!(
                "{}: no column {n}; columns: {}",
                path.display(),
                head.join(", ")
            )
        })?;
    }
    let rows: Vec<&str> = lines.collect();
    let mut cols: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
    for (k, l) in rows.iter().enumerate() {
        let cells: Vec<&str> = l.split(',').collect();
        let mut row = [0.0; N];
        let bad = idx
            .iter()
            .zip(&mut row)
            .zip(names)
            .find_map(
                |((&i, v), n)| match cells.get(i).and_then(|c| c.parse::<f64>().ok()) {
                    Some(x) => {
                        *v = x;
                        None
                    }
                    None => Some(n),
                },
            );
        match bad {
            None => {
                for (c, v) in cols.iter_mut().zip(row) {
                    c.push(v);
                }
            }
            Some(_) if k + 1 == rows.len() => {}
            Some(n) => {
                return Err(format!(
                    "{} line {}: no number in column {n}",
                    path.display(),
                    k + 2
                ))
            }
        }
    }
    Ok(cols)
}

/// [`read_columns_checked`], without the reason.
pub fn read_columns<const N: usize>(path: &Path, names: [&str; N]) -> Option<[Vec<f64>; N]> {
    read_columns_checked(path, names).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_columns_takes_named_columns_and_skips_a_torn_row() {
        let p = std::env::temp_dir().join(format!("icepd-read-columns-{}.csv", std::process::id()));
        std::fs::write(&p, "t_s,a,b\n0,1,2\n0.5,3,4\n1,5").unwrap();
        let [b, t] = read_columns(&p, ["b", "t_s"]).unwrap();
        assert_eq!((b, t), (vec![2.0, 4.0], vec![0.0, 0.5]));
        assert!(read_columns(&p, ["t_s", "c"]).is_none(), "no column c");
        // A bad row before the last is corruption, not a crash's torn line.
        std::fs::write(&p, "t_s,a,b\n0,1,2\n0.5,x,4\n1,5,6\n").unwrap();
        let e = read_columns_checked(&p, ["t_s", "a"]).unwrap_err();
        assert!(e.ends_with("line 3: no number in column a"), "{e}");
        assert_eq!(
            read_columns(&p, ["t_s", "b"]).unwrap()[1],
            vec![2.0, 4.0, 6.0]
        );
        std::fs::remove_file(&p).unwrap();
    }
}
