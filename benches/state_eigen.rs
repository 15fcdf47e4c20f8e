//! The nonsymmetric eigenvalue solver of SSI-cov (`identify::state_eigen`) on the sizes one
//! SSI run solves (orders 2, 4, .., 60), against faer's full eigen-decomposition.
//! Release: `cargo bench --bench state_eigen`.
//!
//! The matrices are Gaussian random, scaled by `0.95 / sqrt(n)` so that the eigenvalues fill
//! the unit disc as an SSI state matrix's do (a stand-in: the SSI matrices themselves are
//! internal to one run).

use std::time::Instant;

use enterprise_modal::identify::state_eigen::RealEigen;
use enterprise_modal::synth::prng::Xoshiro256PlusPlus;
use faer::Mat;

/// Median wall ms of `runs` calls of `f`; on a machine shared with other work the median
/// (and the minimum, printed too) are what is meaningful (the thread CPU clock of Linux
/// `schedstat` ticks in milliseconds here, too coarse for these calls).
fn median_ms(runs: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[runs / 2] * 1e3, t[0] * 1e3)
}

fn main() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    let matrices: Vec<Mat<f64>> = (2..=60)
        .step_by(2)
        .map(|n| {
            let s = 0.95 / (n as f64).sqrt();
            Mat::from_fn(n, n, |_, _| s * rng.standard_normal())
        })
        .collect();
    let values = median_ms(41, || {
        for a in &matrices {
            std::hint::black_box(RealEigen::new(a.as_ref()).unwrap());
        }
    });
    let mut vectors_per_sweep = 0;
    let with_vectors = median_ms(41, || {
        vectors_per_sweep = 0;
        for a in &matrices {
            let eig = RealEigen::new(a.as_ref()).unwrap();
            for (k, mu) in eig.values().iter().enumerate() {
                if mu.im > 0.0 {
                    std::hint::black_box(eig.hessenberg_right_vector(k).unwrap());
                    vectors_per_sweep += 1;
                }
            }
        }
    });
    let faer = median_ms(41, || {
        for a in &matrices {
            std::hint::black_box(a.eigen().unwrap());
        }
    });
    println!(
        "state matrices of orders 2..60 (30 matrices): eigenvalues {:.2} ms, with the \
         {vectors_per_sweep} (Hessenberg) eigenvectors of positive imaginary part {:.2} ms; faer eigen() \
         (all vectors) {:.2} ms (wall, medians of 41; minima {:.2}, {:.2}, {:.2})",
        values.0, with_vectors.0, faer.0, values.1, with_vectors.1, faer.1
    );
}
