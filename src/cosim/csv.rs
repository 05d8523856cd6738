//! The CSV the master writes (`--csv`, [`super::master::Run::write_csv`]): a header line of the
//! column names, each quoted as RFC 4180 has it where it holds a comma, a double quote, CR or LF
//! (the names are the FMUs' own: a controller's outputs, a hull's), then one line per row, every
//! value in Rust's shortest round-trip form, so that a reader gets the very same numbers. Lines
//! end in LF.
//!
//! [`CsvFile`] writes the rows as they come, so that a run keeps none: a run of the most steps
//! there may be ([`crate::grid::MAX_STEPS`]) writes its CSV in the memory of one row.

use std::borrow::Cow;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// One field of the header: as it is, or quoted with its quotes doubled.
pub fn field(name: &str) -> Cow<'_, str> {
    if name.contains([',', '"', '\r', '\n']) {
        Cow::Owned(format!("\"{}\"", name.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(name)
    }
}

/// The header line of `columns`, without its line end.
pub fn header(columns: &[String]) -> String {
    columns.iter().map(|c| field(c)).collect::<Vec<_>>().join(",")
}

/// One row as a line, with its line end.
pub fn write_row(out: &mut dyn Write, row: &[f64]) -> std::io::Result<()> {
    let mut sep = "";
    for x in row {
        write!(out, "{sep}{x:?}")?;
        sep = ",";
    }
    writeln!(out)
}

/// A CSV file written row by row, the header first: into `<path>.partial` beside `path`, which
/// becomes `path` when the run completes ([`CsvFile::commit`]) and is removed otherwise, so that
/// a run that fails leaves no CSV (and an earlier one at `path` as it was).
pub struct CsvFile {
    path: PathBuf,
    partial: PathBuf,
    out: Option<BufWriter<File>>,
    /// The first write that failed.
    error: Option<String>,
}

impl CsvFile {
    pub fn create(path: &Path) -> Result<CsvFile, String> {
        let err = |e: std::io::Error| format!("{}: {e}", path.display());
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(err)?;
        }
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let file = File::create(&partial).map_err(|e| format!("{}: {e}", partial.display()))?;
        Ok(CsvFile { path: path.to_path_buf(), partial, out: Some(BufWriter::new(file)), error: None })
    }

    fn write(&mut self, line: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) {
        if let (Some(out), None) = (self.out.as_mut(), &self.error) {
            if let Err(e) = line(out) {
                self.error = Some(format!("{}: {e}", self.partial.display()));
            }
        }
    }

    /// The header line of `columns`; a failed write is reported by [`CsvFile::commit`].
    pub fn columns(&mut self, columns: &[String]) {
        let line = header(columns);
        self.write(|out| writeln!(out, "{line}"));
    }

    /// One row; a failed write is reported by [`CsvFile::commit`].
    pub fn row(&mut self, row: &[f64]) {
        self.write(|out| write_row(out, row));
    }

    /// The rows written: the file is now at its path.
    pub fn commit(mut self) -> Result<(), String> {
        let out = self.out.take().ok_or("the CSV is closed")?;
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        out.into_inner().map_err(|e| format!("{}: {}", self.partial.display(), e.error()))?;
        std::fs::rename(&self.partial, &self.path).map_err(|e| format!("{}: {e}", self.path.display()))
    }
}

impl Drop for CsvFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_fields_are_quoted_as_rfc_4180_has_it() {
        let columns = ["time", "a,b", "say \"hi\"", "two\nlines", "cr\r", "plain_x"].map(String::from);
        assert_eq!(header(&columns), "time,\"a,b\",\"say \"\"hi\"\"\",\"two\nlines\",\"cr\r\",plain_x");
        assert_eq!(header(&["time".into(), "x".into()]), "time,x", "our own names stay as they are");
    }

    #[test]
    fn the_file_is_at_its_path_only_once_the_run_completes() {
        let dir = std::env::temp_dir().join(format!("uuv-fmi-csv-{}", std::process::id()));
        let path = dir.join("run.csv");
        let mut csv = CsvFile::create(&path).unwrap();
        csv.columns(&["time".into(), "x,y".into()]);
        csv.row(&[0.0, 1e-5]);
        csv.row(&[0.01, -2.5]);
        assert!(!path.exists());
        csv.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "time,\"x,y\"\n0.0,1e-5\n0.01,-2.5\n");
        let mut failed = CsvFile::create(&path).unwrap();
        failed.columns(&["time".into()]);
        drop(failed);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no partial file left");
        assert!(std::fs::read_to_string(&path).unwrap().starts_with("time,\"x,y\""), "the earlier CSV as it was");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
