//! MatrixMarket files (the format itself is [`crate::eigen::matrix_market`]): writing sparse
//! and dense matrices atomically through [`crate::report::output::write_atomic`], and reading
//! them back.

use std::path::Path;

use crate::eigen::pencil::AsSparse;
use crate::error::{Error, Result};
use crate::report::output::write_atomic;

pub use crate::eigen::matrix_market::{MatrixMarket, Symmetry, parse};
use crate::eigen::matrix_market::{dense_text, sparse_text};

/// Writes a sparse matrix in coordinate format (see [`sparse_text`]).
pub fn write_sparse(
    path: &Path,
    matrix: impl AsSparse,
    symmetry: Symmetry,
    comment: &str,
) -> Result<()> {
    write_atomic(path, sparse_text(matrix, symmetry, comment)?.as_bytes())
}

/// Writes a dense matrix in `array real general` format (column-major).
pub fn write_dense(path: &Path, matrix: faer::MatRef<'_, f64>, comment: &str) -> Result<()> {
    write_atomic(path, dense_text(matrix, comment).as_bytes())
}

/// Reads a MatrixMarket file: `coordinate` (`real`, `integer` or `pattern`; `general`,
/// `symmetric` or `skew-symmetric`) or `array` (`real` or `integer`; `general` or
/// `symmetric`). Complex and Hermitian files are refused. Duplicate coordinate entries are
/// summed (as scipy does).
pub fn read(path: &Path) -> Result<MatrixMarket> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use faer::sparse::{SparseColMat, Triplet};

    fn sample() -> SparseColMat<usize, f64> {
        let t = [
            Triplet::new(0, 0, 4.0),
            Triplet::new(1, 0, -1.25e-7),
            Triplet::new(0, 1, -1.25e-7),
            Triplet::new(2, 1, 1.0 / 3.0),
            Triplet::new(1, 2, 1.0 / 3.0),
            Triplet::new(2, 2, 2.5e10),
        ];
        SparseColMat::try_new_from_triplets(3, 3, &t).unwrap()
    }

    #[test]
    fn symmetric_round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("k.mtx");
        let a = sample();
        write_sparse(
            &path,
            a.as_ref(),
            Symmetry::Symmetric,
            "stiffness, N/m\nDOF map: dofs.csv",
        )
        .unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("%%MatrixMarket matrix coordinate real symmetric\n% stiffness"));
        assert!(text.contains("\n3 3 4\n"), "{text}");
        let b = read(&path).unwrap().into_sparse().unwrap();
        assert_eq!(a.to_dense(), b.to_dense());
    }

    #[test]
    fn general_and_dense_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let a = sample();
        let p1 = dir.path().join("g.mtx");
        write_sparse(&p1, a.as_ref(), Symmetry::General, "").unwrap();
        assert_eq!(read(&p1).unwrap().into_dense(), a.to_dense());
        let d = Mat::from_fn(2, 3, |i, j| (i as f64 + 1.0) * 0.1 - j as f64 * 7e-300);
        let p2 = dir.path().join("d.mtx");
        write_dense(&p2, d.as_ref(), "modes").unwrap();
        assert_eq!(read(&p2).unwrap().into_dense(), d);
    }

    #[test]
    fn asymmetric_matrix_cannot_be_written_as_symmetric() {
        let t = [
            Triplet::new(1, 0, 1.0),
            Triplet::new(0, 0, 1.0),
            Triplet::new(1, 1, 1.0),
        ];
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(2, 2, &t).unwrap();
        let dir = tempfile::tempdir().unwrap();
        assert!(
            write_sparse(
                &dir.path().join("a.mtx"),
                a.as_ref(),
                Symmetry::Symmetric,
                ""
            )
            .is_err()
        );
    }

    #[test]
    fn reader_reports_line_and_column() {
        let p = Path::new("bad.mtx");
        let e = parse(
            "%%MatrixMarket matrix coordinate real general\n2 2 1\n1 x 1.0\n",
            p,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "bad.mtx, line 3, column 2: expected a 1-based index, found `x`"
        );
        let e = parse(
            "%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 1.0\n",
            p,
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("announces 2 entries, found 1"),
            "{e}"
        );
        let e = parse("%%MatrixMarket matrix coordinate complex general\n", p).unwrap_err();
        assert!(e.to_string().contains("column 4"), "{e}");
        let e = parse(
            "%%MatrixMarket matrix coordinate real symmetric\n2 2 1\n1 2 1.0\n",
            p,
        )
        .unwrap_err();
        assert!(e.to_string().contains("lower triangle"), "{e}");
        let e = parse(
            "%%MatrixMarket matrix coordinate real general\n2 2 1\n3 1 1.0\n",
            p,
        )
        .unwrap_err();
        assert!(e.to_string().contains("outside 1..=2"), "{e}");
    }

    #[test]
    fn reader_handles_pattern_skew_and_comments() {
        let p = Path::new("x.mtx");
        let a = parse(
            "%%MatrixMarket matrix coordinate pattern symmetric\n% comment\n\n2 2 2\n1 1\n2 1\n",
            p,
        )
        .unwrap()
        .into_dense();
        assert_eq!(
            a,
            Mat::from_fn(2, 2, |i, j| if i + j < 2 { 1.0 } else { 0.0 })
        );
        let s = parse(
            "%%MatrixMarket matrix coordinate integer skew-symmetric\n2 2 1\n2 1 3\n",
            p,
        )
        .unwrap()
        .into_dense();
        assert_eq!((s[(1, 0)], s[(0, 1)]), (3.0, -3.0));
        let d = parse(
            "%%MatrixMarket matrix array real symmetric\n2 2\n1\n2\n3\n",
            p,
        )
        .unwrap()
        .into_dense();
        assert_eq!(d, Mat::from_fn(2, 2, |i, j| [[1.0, 2.0], [2.0, 3.0]][i][j]));
    }
}
