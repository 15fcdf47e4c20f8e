//! Reading an exported reduced model back: the `enterprise-modal/reduced/v1` sidecar and the
//! MatrixMarket matrices it names (written by `crate::report::reduce::write_reduced_model`).

use std::path::Path;

use faer::Mat;

use crate::eigen::matrix_market;
use crate::error::{Error, Result};

use super::ReducedModel;
use super::export::Sidecar;

/// File name of the sidecar inside an export directory.
pub const SIDECAR_FILE: &str = "reduced.json";

/// Reads a reduced model: `path` is the sidecar or a directory containing [`SIDECAR_FILE`];
/// the matrices are found relative to the sidecar.
pub fn read_reduced_model(path: &Path) -> Result<ReducedModel> {
    let sidecar_path = if path.is_dir() {
        path.join(SIDECAR_FILE)
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&sidecar_path).map_err(|e| Error::io(&sidecar_path, e))?;
    let sidecar: Sidecar = serde_json::from_str(&text).map_err(|e| {
        Error::input(
            crate::error::Location::file(&sidecar_path)
                .line(e.line())
                .column(e.column()),
            e.to_string(),
        )
    })?;
    let dir = sidecar_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let read = |file: &str| -> Result<Mat<f64>> {
        let p = dir.join(file);
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        Ok(matrix_market::parse(&text, &p)?.into_dense())
    };
    let stiffness = read(&sidecar.matrices.stiffness)?;
    let mass = read(&sidecar.matrices.mass)?;
    let damping = match &sidecar.matrices.damping {
        Some(f) => Some(read(f)?),
        None => None,
    };
    let context = sidecar_path.display().to_string();
    ReducedModel::from_sidecar(sidecar, stiffness, mass, damping, &context)
}
