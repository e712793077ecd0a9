//! Reading the vehicle folder's CSV tables: `#` comment lines, a header row, numeric columns.

use crate::error::VehicleDataError;
use std::path::Path;

/// A CSV table read into columns, with its header names.
#[derive(Debug, Clone)]
pub struct CsvTable {
    pub headers: Vec<String>,
    /// `columns[k][row]`.
    pub columns: Vec<Vec<f64>>,
}

impl CsvTable {
    /// Reads `path`; every cell must be a finite number.
    pub fn read(path: &Path) -> Result<Self, VehicleDataError> {
        let bytes = std::fs::read(path).map_err(|source| VehicleDataError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&bytes, path)
    }

    /// Parses CSV text; `path` is only used in error messages.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Self, VehicleDataError> {
        let err = |message: String| VehicleDataError::Csv {
            path: path.to_path_buf(),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(bytes);
        let headers: Vec<String> = reader
            .headers()
            .map_err(|e| err(format!("header: {e}")))?
            .iter()
            .map(str::to_owned)
            .collect();
        let mut columns = vec![Vec::new(); headers.len()];
        for (row, record) in reader.records().enumerate() {
            let record = record.map_err(|e| err(e.to_string()))?;
            for (k, cell) in record.iter().enumerate() {
                let v: f64 = cell.parse().map_err(|_| {
                    err(format!(
                        "data row {} column '{}': '{cell}' is not a number",
                        row + 1,
                        headers[k]
                    ))
                })?;
                if !v.is_finite() {
                    return Err(err(format!(
                        "data row {} column '{}': value must be finite",
                        row + 1,
                        headers[k]
                    )));
                }
                columns[k].push(v);
            }
        }
        Ok(Self { headers, columns })
    }

    /// The column called `name`, or an error listing the columns present.
    pub fn column(&self, name: &str, path: &Path) -> Result<&[f64], VehicleDataError> {
        self.headers
            .iter()
            .position(|h| h == name)
            .map(|k| self.columns[k].as_slice())
            .ok_or_else(|| VehicleDataError::Csv {
                path: path.to_path_buf(),
                message: format!(
                    "missing column '{name}' (columns present: {})",
                    self.headers.join(", ")
                ),
            })
    }
}
