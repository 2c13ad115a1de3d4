//! [`Matrix`]: the dense row-major `f32` table every classifier takes (features, one row
//! per window) and returns (probabilities or scores, one row per window, one column per
//! class). Deliberately minimal: owned `Vec<f32>`, shape, row access, validation.

use crate::error::{ModelError, Result};
use serde::{Deserialize, Serialize};

/// Dense row-major `rows × cols` matrix of `f32`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Matrix {
    rows: usize,
    cols: usize,
    data: Vec<f32>,
}

/// A feature matrix: `n` windows × `d` features, row-major.
pub type FeatureMatrix = Matrix;

impl Matrix {
    /// Wraps `data` (row-major); errors when `data.len() != rows * cols`.
    pub fn new(rows: usize, cols: usize, data: Vec<f32>) -> Result<Self> {
        if data.len() != rows * cols {
            return Err(ModelError::LengthMismatch {
                what: "matrix data (rows * cols)",
                expected: rows * cols,
                got: data.len(),
            });
        }
        Ok(Self { rows, cols, data })
    }
    /// An all-zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            data: vec![0.0; rows * cols],
        }
    }
    /// Stacks equally long rows; errors on ragged input.
    pub fn from_rows<R: AsRef<[f32]>>(rows: &[R]) -> Result<Self> {
        let cols = rows.first().map_or(0, |r| r.as_ref().len());
        let mut data = Vec::with_capacity(rows.len() * cols);
        for r in rows {
            let r = r.as_ref();
            if r.len() != cols {
                return Err(ModelError::LengthMismatch {
                    what: "matrix row",
                    expected: cols,
                    got: r.len(),
                });
            }
            data.extend_from_slice(r);
        }
        Ok(Self {
            rows: rows.len(),
            cols,
            data,
        })
    }
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// Row `i` (panics when `i >= rows`, like slice indexing).
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }
    /// Mutable row `i`.
    pub fn row_mut(&mut self, i: usize) -> &mut [f32] {
        &mut self.data[i * self.cols..(i + 1) * self.cols]
    }
    /// Element `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> f32 {
        self.data[i * self.cols + j]
    }
    /// The row-major data.
    pub fn as_slice(&self) -> &[f32] {
        &self.data
    }
    /// The row-major data, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        &mut self.data
    }

    /// Consumes the matrix, returning its row-major values.
    pub fn into_vec(self) -> Vec<f32> {
        self.data
    }
    /// Iterator over rows.
    pub fn iter_rows(&self) -> impl Iterator<Item = &[f32]> {
        self.data.chunks_exact(self.cols.max(1)).take(self.rows)
    }
    /// Errors on the first NaN/inf, naming `what` and its position.
    pub fn check_finite(&self, what: &'static str) -> Result<()> {
        match self.data.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(p) => Err(ModelError::NonFinite {
                what,
                row: p / self.cols.max(1),
                col: p % self.cols.max(1),
            }),
        }
    }
    /// Errors when the rows are not `expected` wide (the width a model was fitted on or
    /// is configured for).
    pub fn check_width(&self, expected: usize) -> Result<()> {
        if self.cols == expected {
            Ok(())
        } else {
            Err(ModelError::FeatureLength {
                expected,
                got: self.cols,
            })
        }
    }
    /// [`Matrix::check_width`], then [`Matrix::check_finite`]: the checks of feature rows
    /// a model reads (`what` names them in the error).
    pub fn check_features(&self, expected: usize, what: &'static str) -> Result<()> {
        self.check_width(expected)?;
        self.check_finite(what)
    }
    /// The rows `rows` (any order, repeats allowed), as a new matrix.
    pub fn select_rows(&self, rows: &[usize]) -> Matrix {
        let mut data = Vec::with_capacity(rows.len() * self.cols);
        for &r in rows {
            data.extend_from_slice(self.row(r));
        }
        Matrix {
            rows: rows.len(),
            cols: self.cols,
            data,
        }
    }

    /// Columns `lo..hi` of every row, as a new matrix.
    pub fn select_columns(&self, lo: usize, hi: usize) -> Matrix {
        let mut data = Vec::with_capacity(self.rows * (hi - lo));
        for r in self.iter_rows() {
            data.extend_from_slice(&r[lo..hi]);
        }
        Matrix {
            rows: self.rows,
            cols: hi - lo,
            data,
        }
    }

    /// Row-wise argmax (first maximum wins), `None` for an empty row.
    pub fn argmax_rows(&self) -> Vec<Option<u16>> {
        self.iter_rows()
            .map(|r| (!r.is_empty()).then(|| argmax(r) as u16))
            .collect()
    }
}

/// Index of the largest value of `v`, the first of equal ones (0 for an empty `v`).
pub(crate) fn argmax<T: PartialOrd>(v: &[T]) -> usize {
    let mut best = 0;
    for (j, x) in v.iter().enumerate() {
        if *x > v[best] {
            best = j;
        }
    }
    best
}
