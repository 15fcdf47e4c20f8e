//! FFT plans cached per thread. Planning a length (its twiddle factors and the choice of
//! algorithm) costs about as much as several transforms of it, and `identify` asks for the
//! same few lengths once per mode (eFDD's inverse transform, the analytic signals, the lag
//! window); the planners keep every plan they made, so each length is planned once per
//! thread. The plans are the ones a fresh planner makes: results are bit-identical.

use std::cell::RefCell;
use std::sync::Arc;

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

thread_local! {
    static REAL: RefCell<RealFftPlanner<f64>> = RefCell::new(RealFftPlanner::new());
    static COMPLEX: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

/// The real-to-complex forward transform of length `n`.
pub fn real_forward(n: usize) -> Arc<dyn RealToComplex<f64>> {
    REAL.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// The complex-to-real inverse transform of length `n` (unnormalised).
pub fn real_inverse(n: usize) -> Arc<dyn ComplexToReal<f64>> {
    REAL.with(|p| p.borrow_mut().plan_fft_inverse(n))
}

/// The complex forward transform of length `n`.
pub fn complex_forward(n: usize) -> Arc<dyn Fft<f64>> {
    COMPLEX.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// The complex inverse transform of length `n` (unnormalised).
pub fn complex_inverse(n: usize) -> Arc<dyn Fft<f64>> {
    COMPLEX.with(|p| p.borrow_mut().plan_fft_inverse(n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use realfft::num_complex::Complex64;

    /// A cached plan is the same plan (one allocation) and transforms like a fresh one.
    #[test]
    fn cached_plans_are_reused_and_transform_like_fresh_ones() {
        let a = real_forward(96);
        let b = real_forward(96);
        assert!(Arc::ptr_eq(&a, &b));
        let x: Vec<f64> = (0..96).map(|k| ((k * 7) % 11) as f64 - 5.0).collect();
        let fresh = RealFftPlanner::<f64>::new().plan_fft_forward(96);
        let (mut x1, mut x2) = (x.clone(), x.clone());
        let (mut y1, mut y2) = (a.make_output_vec(), fresh.make_output_vec());
        a.process(&mut x1, &mut y1).unwrap();
        fresh.process(&mut x2, &mut y2).unwrap();
        assert_eq!(y1, y2);
        // Inverse of the forward gives the input back (times the length).
        let mut back = real_inverse(96).make_output_vec();
        real_inverse(96).process(&mut y1, &mut back).unwrap();
        for (u, v) in back.iter().zip(&x) {
            assert!((u / 96.0 - v).abs() < 1e-12);
        }
        let mut z = vec![Complex64::new(1.0, 0.0); 8];
        complex_inverse(8).process(&mut z);
        assert!((z[0].re - 8.0).abs() < 1e-12 && z[1].norm() < 1e-12);
    }
}
