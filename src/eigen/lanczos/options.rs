//! Options of the shift-invert Lanczos solver: what to compute and how hard to try.

use crate::error::{Error, Result};

use super::{
    DEFAULT_BLOCK_SIZE, DEFAULT_MAX_ITERATIONS, DEFAULT_SHIFT, DEFAULT_STURM_TOLERANCE,
    DEFAULT_TOLERANCE,
};

/// Which modes to compute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The `count` lowest eigenvalues above the shift.
    Lowest {
        /// Number of modes.
        count: usize,
    },
    /// Every mode with natural frequency in `[low_hz, high_hz]`; the number is found from the
    /// inertia at both ends. `low_hz = 0` includes rigid-body modes.
    Band {
        /// Lower frequency limit in Hz (>= 0).
        low_hz: f64,
        /// Upper frequency limit in Hz (> `low_hz`).
        high_hz: f64,
    },
}

/// Options of [`shift_invert_lanczos`](super::shift_invert_lanczos). Build with [`LanczosOptions::lowest`] or
/// [`LanczosOptions::band`] and the validating `with_*` methods.
#[derive(Debug, Clone, PartialEq)]
pub struct LanczosOptions {
    pub(super) target: Target,
    pub(super) shift: f64,
    pub(super) tolerance: f64,
    pub(super) block_size: usize,
    pub(super) max_iterations: usize,
    pub(super) basis_size: Option<usize>,
    pub(super) sturm_check: bool,
    pub(super) sturm_tolerance: f64,
    pub(super) seed: u64,
}

impl Default for LanczosOptions {
    /// The 10 lowest modes above [`DEFAULT_SHIFT`].
    fn default() -> Self {
        Self {
            target: Target::Lowest { count: 10 },
            shift: DEFAULT_SHIFT,
            tolerance: DEFAULT_TOLERANCE,
            block_size: DEFAULT_BLOCK_SIZE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            basis_size: None,
            sturm_check: true,
            sturm_tolerance: DEFAULT_STURM_TOLERANCE,
            seed: 0x5eed_1a2c_705e_0001,
        }
    }
}

impl LanczosOptions {
    /// The `count` lowest modes above the shift (`count >= 1`).
    pub fn lowest(count: usize) -> Result<Self> {
        if count == 0 {
            return Err(Error::parameter("count", "must be at least 1"));
        }
        Ok(Self {
            target: Target::Lowest { count },
            ..Self::default()
        })
    }

    /// Every mode with frequency in `[low_hz, high_hz]` Hz (`0 <= low_hz < high_hz`, finite).
    pub fn band(low_hz: f64, high_hz: f64) -> Result<Self> {
        if !(low_hz.is_finite() && low_hz >= 0.0) {
            return Err(Error::parameter(
                "band low frequency",
                format!("must be finite and >= 0 Hz, got {low_hz}"),
            ));
        }
        if !(high_hz.is_finite() && high_hz > low_hz) {
            return Err(Error::parameter(
                "band high frequency",
                format!("must be finite and above the low frequency {low_hz} Hz, got {high_hz}"),
            ));
        }
        Ok(Self {
            target: Target::Band { low_hz, high_hz },
            ..Self::default()
        })
    }

    /// The shift `sigma` in rad^2/s^2 (finite). Lowest-mode searches return the eigenvalues
    /// just above it. Band searches choose their own shifts and ignore it.
    pub fn with_shift(mut self, shift: f64) -> Result<Self> {
        if !shift.is_finite() {
            return Err(Error::parameter(
                "shift",
                format!("must be finite (rad^2/s^2), got {shift}"),
            ));
        }
        self.shift = shift;
        Ok(self)
    }

    /// Convergence tolerance on `||Op y - theta y||_M / |theta|`, in `[1e-15, 1e-2]`.
    pub fn with_tolerance(mut self, tolerance: f64) -> Result<Self> {
        self.tolerance = check_tolerance(tolerance)?;
        Ok(self)
    }

    /// Block size in `1..=16` (at least the largest multiplicity expected; 4 by default).
    pub fn with_block_size(mut self, block_size: usize) -> Result<Self> {
        if !(1..=16).contains(&block_size) {
            return Err(Error::parameter(
                "block size",
                format!("must be in 1..=16, got {block_size}"),
            ));
        }
        self.block_size = block_size;
        Ok(self)
    }

    /// Maximum number of block steps, `>= 1`.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Result<Self> {
        if max_iterations == 0 {
            return Err(Error::parameter("max iterations", "must be at least 1"));
        }
        self.max_iterations = max_iterations;
        Ok(self)
    }

    /// Maximum basis size before a thick restart; at least `count + 3 * block size` (checked
    /// when solving). The default is `max(2 count + 2 b, 8 b)`, capped at the dimension.
    pub fn with_basis_size(mut self, basis_size: usize) -> Result<Self> {
        if basis_size < 2 {
            return Err(Error::parameter("basis size", "must be at least 2"));
        }
        self.basis_size = Some(basis_size);
        Ok(self)
    }

    /// Whether to run the Sturm-sequence check (one extra numeric factorisation; on by
    /// default).
    pub fn with_sturm_check(mut self, on: bool) -> Self {
        self.sturm_check = on;
        self
    }

    /// Relative margin of the Sturm check's upper shift above the highest returned
    /// eigenvalue, in `[1e-12, 1e-2]`: eigenvalues within this margin count as found only if
    /// the solver converged them.
    pub fn with_sturm_tolerance(mut self, tolerance: f64) -> Result<Self> {
        self.sturm_tolerance = Error::require(
            "sturm tolerance",
            tolerance,
            (1e-12..=1e-2).contains(&tolerance),
            "in [1e-12, 1e-2]",
        )?;
        Ok(self)
    }

    /// Seed of the random start block (results agree to the tolerance for any seed).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The target.
    pub fn target(&self) -> Target {
        self.target
    }

    /// The shift in rad^2/s^2.
    pub fn shift(&self) -> f64 {
        self.shift
    }

    /// The tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// The block size.
    pub fn block_size(&self) -> usize {
        self.block_size
    }

    /// The maximum number of block steps.
    pub fn max_iterations(&self) -> usize {
        self.max_iterations
    }

    /// The requested basis size (`None`: automatic).
    pub fn basis_size(&self) -> Option<usize> {
        self.basis_size
    }

    /// Whether the Sturm check runs.
    pub fn sturm_check(&self) -> bool {
        self.sturm_check
    }

    /// The Sturm check's relative margin.
    pub fn sturm_tolerance(&self) -> f64 {
        self.sturm_tolerance
    }
}

/// `tolerance` if it is a usable Lanczos convergence tolerance, in `[1e-15, 1e-2]`.
pub fn check_tolerance(tolerance: f64) -> Result<f64> {
    Error::require(
        "tolerance",
        tolerance,
        (1e-15..=1e-2).contains(&tolerance),
        "in [1e-15, 1e-2]",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builders_validate_and_name_the_parameter() {
        let e = LanczosOptions::lowest(0).unwrap_err();
        assert!(e.to_string().contains("`count`"), "{e}");
        assert!(LanczosOptions::band(-1.0, 2.0).is_err());
        assert!(LanczosOptions::band(3.0, 2.0).is_err());
        assert!(LanczosOptions::band(0.0, f64::INFINITY).is_err());
        let o = LanczosOptions::lowest(5).unwrap();
        let e = o.clone().with_tolerance(0.5).unwrap_err();
        assert!(e.to_string().contains("tolerance") && e.to_string().contains("[1e-15, 1e-2]"));
        let e = o.clone().with_block_size(0).unwrap_err();
        assert!(e.to_string().contains("block size") && e.to_string().contains("1..=16"));
        assert!(o.clone().with_block_size(17).is_err());
        assert!(o.clone().with_shift(f64::NAN).is_err());
        assert!(o.clone().with_max_iterations(0).is_err());
        assert!(o.clone().with_basis_size(1).is_err());
        assert!(o.clone().with_sturm_tolerance(1.0).is_err());
        let o = o.with_block_size(2).unwrap().with_shift(-3.0).unwrap();
        assert_eq!((o.block_size(), o.shift()), (2, -3.0));
    }
}
