//! MatrixMarket exchange format (NIST, Boisvert, Pozo & Remington 1996): writing sparse and
//! dense matrices so that anyone can check them in scipy (`scipy.io.mmread`), MATLAB or Julia,
//! and reading them back.
//!
//! - Sparse matrices are written in `coordinate real` format, either `symmetric` (only the
//!   lower triangle, `i >= j`, as the format requires; the reader restores both triangles) or
//!   `general` (every stored entry).
//! - Dense matrices are written in `array real general` format (column-major).
//! - Indices are 1-based in the file. Numbers use Rust's shortest round-trip representation,
//!   so a written file reads back bit-identically.
//!
//! This module builds and parses the text (pure data); `crate::report::matrix_market` writes
//! the files (atomically) and the reduced-model reader (`crate::reduce::file`) reads them.

use std::fmt::Write as _;
use std::path::Path;

use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};

use super::pencil::AsSparse;

use crate::error::{Error, Location, Result};

/// How a sparse matrix is stored in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Symmetry {
    /// `symmetric`: the lower triangle only; the matrix must be symmetric.
    Symmetric,
    /// `general`: every stored entry.
    General,
}

/// A matrix read from a MatrixMarket file.
#[derive(Debug, Clone)]
pub enum MatrixMarket {
    /// A `coordinate` file; a `symmetric` one is expanded to both triangles.
    Sparse(SparseColMat<usize, f64>),
    /// An `array` file.
    Dense(Mat<f64>),
}

impl MatrixMarket {
    /// The matrix as sparse (a dense one is converted, dropping exact zeros).
    pub fn into_sparse(self) -> Result<SparseColMat<usize, f64>> {
        match self {
            Self::Sparse(a) => Ok(a),
            Self::Dense(a) => {
                let mut t = Vec::new();
                for j in 0..a.ncols() {
                    for i in 0..a.nrows() {
                        if a[(i, j)] != 0.0 {
                            t.push(Triplet::new(i, j, a[(i, j)]));
                        }
                    }
                }
                SparseColMat::try_new_from_triplets(a.nrows(), a.ncols(), &t)
                    .map_err(|e| Error::analysis(format!("cannot build sparse matrix: {e:?}")))
            }
        }
    }

    /// The matrix as dense.
    pub fn into_dense(self) -> Mat<f64> {
        match self {
            Self::Sparse(a) => a.to_dense(),
            Self::Dense(a) => a,
        }
    }
}

/// The text of a sparse matrix in coordinate format. `comment` lines (may be empty) go after
/// the header, each prefixed with `%`; use them for units and the DOF map's file name.
///
/// With [`Symmetry::Symmetric`] the matrix must be square and symmetric to the tolerance of
/// [`crate::eigen::pencil::check_symmetric`] (it is checked); only `i >= j` is written.
pub fn sparse_text(matrix: impl AsSparse, symmetry: Symmetry, comment: &str) -> Result<String> {
    let matrix = matrix.as_sparse();
    if symmetry == Symmetry::Symmetric {
        super::pencil::check_symmetric("matrix", matrix)?;
    }
    let mut entries: Vec<(usize, usize, f64)> = Vec::with_capacity(matrix.row_idx().len());
    for j in 0..matrix.ncols() {
        let range = matrix.col_range(j);
        for (&i, &v) in matrix.row_idx()[range.clone()]
            .iter()
            .zip(&matrix.val()[range])
        {
            if symmetry == Symmetry::General || i >= j {
                entries.push((i, j, v));
            }
        }
    }
    // Rows sorted within each column: deterministic output for an unsorted input.
    entries.sort_by_key(|e| (e.1, e.0));
    let kind = match symmetry {
        Symmetry::Symmetric => "symmetric",
        Symmetry::General => "general",
    };
    let mut text = String::with_capacity(entries.len() * 32 + 128);
    text.push_str(&format!("%%MatrixMarket matrix coordinate real {kind}\n"));
    push_comment(&mut text, comment);
    let _ = writeln!(
        text,
        "{} {} {}",
        matrix.nrows(),
        matrix.ncols(),
        entries.len()
    );
    for (i, j, v) in entries {
        let _ = writeln!(text, "{} {} {:e}", i + 1, j + 1, v);
    }
    Ok(text)
}

/// The text of a dense matrix in `array real general` format (column-major).
pub fn dense_text(matrix: faer::MatRef<'_, f64>, comment: &str) -> String {
    let mut text = String::with_capacity(matrix.nrows() * matrix.ncols() * 24 + 128);
    text.push_str("%%MatrixMarket matrix array real general\n");
    push_comment(&mut text, comment);
    let _ = writeln!(text, "{} {}", matrix.nrows(), matrix.ncols());
    for j in 0..matrix.ncols() {
        for i in 0..matrix.nrows() {
            let _ = writeln!(text, "{:e}", matrix[(i, j)]);
        }
    }
    text
}

fn push_comment(text: &mut String, comment: &str) {
    for line in comment.lines() {
        text.push('%');
        if !line.is_empty() {
            text.push(' ');
            text.push_str(line);
        }
        text.push('\n');
    }
}

/// Parses MatrixMarket text: `coordinate` (`real`, `integer` or `pattern`; `general`,
/// `symmetric` or `skew-symmetric`) or `array` (`real` or `integer`; `general` or
/// `symmetric`). Complex and Hermitian files are refused. Duplicate coordinate entries are
/// summed (as scipy does). `path` is only used in error messages.
pub fn parse(text: &str, path: &Path) -> Result<MatrixMarket> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::input(at(path, 1), "empty file, expected a %%MatrixMarket header"))?;
    let header = Header::parse(header, path)?;
    // Skip comments and blank lines up to the size line.
    let mut data = lines.filter(|(_, l)| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with('%')
    });
    let (size_line, size) = data
        .next()
        .ok_or_else(|| Error::input(at(path, 1), "missing the size line after the header"))?;
    let dims = header.size(size_line, size, path)?;
    if header.format == "array" {
        parse_array(&header, (dims[0], dims[1]), data, path).map(MatrixMarket::Dense)
    } else {
        let size = CoordinateSize {
            nrows: dims[0],
            ncols: dims[1],
            entries: dims[2],
        };
        parse_coordinate(&header, size, data, path).map(MatrixMarket::Sparse)
    }
}

/// The `line` of the file `path`.
fn at(path: &Path, line: usize) -> Location {
    Location::file(path).line(line)
}

/// The header line's `format`, `field` and `symmetry` words, lower case and checked.
struct Header {
    format: String,
    field: String,
    symmetry: String,
}

impl Header {
    /// Reads and checks the header line (line 1 of `path`).
    fn parse(header: &str, path: &Path) -> Result<Self> {
        let words: Vec<String> = header.split_whitespace().map(str::to_lowercase).collect();
        if words.len() != 5 || words[0] != "%%matrixmarket" || words[1] != "matrix" {
            return Err(Error::input(
                at(path, 1),
                format!(
                    "expected `%%MatrixMarket matrix <coordinate|array> <field> <symmetry>`, \
                     found `{header}`"
                ),
            ));
        }
        let format = words[2].as_str();
        let field = words[3].as_str();
        let symmetry = words[4].as_str();
        if !matches!(format, "coordinate" | "array") {
            return Err(Error::input(
                at(path, 1).column(3),
                format!("format must be `coordinate` or `array`, found `{format}`"),
            ));
        }
        let (allowed_fields, allowed_sym): (&[&str], &[&str]) = if format == "coordinate" {
            (
                &["real", "integer", "pattern"],
                &["general", "symmetric", "skew-symmetric"],
            )
        } else {
            (&["real", "integer"], &["general", "symmetric"])
        };
        for (column, what, word, allowed) in [
            (4, "field", field, allowed_fields),
            (5, "symmetry", symmetry, allowed_sym),
        ] {
            if !allowed.contains(&word) {
                return Err(Error::input(
                    at(path, 1).column(column),
                    format!(
                        "{what} must be one of {} for `{format}` files, found `{word}`",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(Self {
            format: format.to_string(),
            field: field.to_string(),
            symmetry: symmetry.to_string(),
        })
    }

    /// Reads the size line (`line` of `path`): rows and columns, and the number of entries
    /// of a coordinate file.
    fn size(&self, line: usize, size: &str, path: &Path) -> Result<Vec<usize>> {
        let format = &self.format;
        let dims: Vec<usize> = size
            .split_whitespace()
            .enumerate()
            .map(|(c, w)| {
                w.parse::<usize>().map_err(|_| {
                    Error::input(
                        at(path, line).column(c + 1),
                        format!("expected a non-negative integer, found `{w}`"),
                    )
                })
            })
            .collect::<Result<_>>()?;
        let expected = if format == "coordinate" { 3 } else { 2 };
        if dims.len() != expected {
            return Err(Error::input(
                at(path, line),
                format!(
                    "the size line of a `{format}` file has {expected} integers, found {}",
                    dims.len()
                ),
            ));
        }
        let (nrows, ncols) = (dims[0], dims[1]);
        if self.symmetry != "general" && nrows != ncols {
            return Err(Error::input(
                at(path, line),
                format!(
                    "a {} matrix must be square, the size is {nrows} x {ncols}",
                    self.symmetry
                ),
            ));
        }
        Ok(dims)
    }
}

/// The finite number `w` at `line` and `column` of `path`.
fn number(w: &str, path: &Path, line: usize, column: usize) -> Result<f64> {
    let v: f64 = w.parse().map_err(|_| {
        Error::input(
            at(path, line).column(column),
            format!("expected a number, found `{w}`"),
        )
    })?;
    if !v.is_finite() {
        return Err(Error::input(
            at(path, line).column(column),
            format!("value `{w}` is not finite"),
        ));
    }
    Ok(v)
}

/// The values of an `array` file after its size line: column-major, the lower triangle
/// only for a symmetric one.
fn parse_array<'a>(
    header: &Header,
    (nrows, ncols): (usize, usize),
    data: impl Iterator<Item = (usize, &'a str)>,
    path: &Path,
) -> Result<Mat<f64>> {
    let symmetric = header.symmetry == "symmetric";
    let mut a = Mat::<f64>::zeros(nrows, ncols);
    let positions: Vec<(usize, usize)> = if symmetric {
        (0..ncols)
            .flat_map(|j| (j..nrows).map(move |i| (i, j)))
            .collect()
    } else {
        (0..ncols)
            .flat_map(|j| (0..nrows).map(move |i| (i, j)))
            .collect()
    };
    let mut k = 0;
    for (line, l) in data {
        for (c, w) in l.split_whitespace().enumerate() {
            if k >= positions.len() {
                return Err(Error::input(
                    at(path, line).column(c + 1),
                    format!(
                        "more than the {} values the size line announces",
                        positions.len()
                    ),
                ));
            }
            let (i, j) = positions[k];
            let v = number(w, path, line, c + 1)?;
            a[(i, j)] = v;
            if symmetric {
                a[(j, i)] = v;
            }
            k += 1;
        }
    }
    if k != positions.len() {
        return Err(Error::input(
            Location::file(path),
            format!("expected {} values, found {k}", positions.len()),
        ));
    }
    Ok(a)
}

/// The size line of a `coordinate` file.
struct CoordinateSize {
    nrows: usize,
    ncols: usize,
    entries: usize,
}

/// The entries of a `coordinate` file after its size line; a symmetric or skew-symmetric
/// one is expanded to both triangles.
fn parse_coordinate<'a>(
    header: &Header,
    size: CoordinateSize,
    data: impl Iterator<Item = (usize, &'a str)>,
    path: &Path,
) -> Result<SparseColMat<usize, f64>> {
    let CoordinateSize {
        nrows,
        ncols,
        entries: nnz,
    } = size;
    let symmetry = header.symmetry.as_str();
    let pattern = header.field == "pattern";
    let mut triplets = Vec::with_capacity(if symmetry == "general" { nnz } else { 2 * nnz });
    let mut count = 0;
    for (line, l) in data {
        let w: Vec<&str> = l.split_whitespace().collect();
        let want = if pattern { 2 } else { 3 };
        if w.len() != want {
            return Err(Error::input(
                at(path, line),
                format!(
                    "expected {want} fields (row column{}), found {}",
                    if want == 3 { " value" } else { "" },
                    w.len()
                ),
            ));
        }
        let index = |c: usize, limit: usize| -> Result<usize> {
            let v: usize = w[c].parse().map_err(|_| {
                Error::input(
                    at(path, line).column(c + 1),
                    format!("expected a 1-based index, found `{}`", w[c]),
                )
            })?;
            if v == 0 || v > limit {
                return Err(Error::input(
                    at(path, line).column(c + 1),
                    format!("index {v} outside 1..={limit}"),
                ));
            }
            Ok(v - 1)
        };
        let i = index(0, nrows)?;
        let j = index(1, ncols)?;
        let v = if pattern {
            1.0
        } else {
            number(w[2], path, line, 3)?
        };
        if symmetry != "general" && i < j {
            return Err(Error::input(
                at(path, line),
                format!(
                    "a {symmetry} file lists the lower triangle only, found entry ({}, {})",
                    i + 1,
                    j + 1
                ),
            ));
        }
        if symmetry == "skew-symmetric" && i == j {
            return Err(Error::input(
                at(path, line),
                "a skew-symmetric matrix has no diagonal entries",
            ));
        }
        triplets.push(Triplet::new(i, j, v));
        if i != j {
            match symmetry {
                "symmetric" => triplets.push(Triplet::new(j, i, v)),
                "skew-symmetric" => triplets.push(Triplet::new(j, i, -v)),
                _ => {}
            }
        }
        count += 1;
    }
    if count != nnz {
        return Err(Error::input(
            Location::file(path),
            format!("the size line announces {nnz} entries, found {count}"),
        ));
    }
    SparseColMat::try_new_from_triplets(nrows, ncols, &triplets)
        .map_err(|e| Error::analysis(format!("cannot build the sparse matrix: {e:?}")))
}
