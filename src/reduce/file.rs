//! Reading an exported reduced model back: the `enterprise-modal/reduced/v1` sidecar and the
//! MatrixMarket matrices it names (written by `crate::report::reduce::write_reduced_model`).

use std::path::Path;

use faer::Mat;

use crate::eigen::matrix_market;
use crate::error::{Error, Result};
use crate::files;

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
    // Bounded reads: a sidecar or matrix named by a hostile or careless file (a device, a
    // multi-gigabyte log) is refused by size instead of read until memory runs out.
    let text = files::read_text(&sidecar_path, files::TEXT_LIMIT_BYTES)?;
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
        let text = files::read_text(&p, files::MODEL_LIMIT_BYTES)?;
        Ok(matrix_market::parse(&text, &p)?.into_dense())
    };
    let stiffness = read(&sidecar.matrices.stiffness)?;
    let mass = read(&sidecar.matrices.mass)?;
    let damping = match &sidecar.matrices.damping {
        Some(f) => Some(read(f)?),
        None => None,
    };
    let context = sidecar_path.display().to_string();
    let inertia_info = sidecar.inertia.clone();
    let mut model = ReducedModel::from_sidecar(sidecar, stiffness, mass, damping, &context)?;
    if let Some(info) = inertia_info {
        let matrices = info
            .translational_mass_files
            .iter()
            .map(|f| read(f))
            .collect::<Result<Vec<_>>>()?;
        model.inertia = Some(info.to_inertia(matrices, model.dim(), &context)?);
    }
    Ok(model)
}
