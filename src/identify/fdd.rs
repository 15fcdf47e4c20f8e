//! Frequency-domain decomposition: the singular values and vectors of the output spectral
//! density matrix, line by line (Brincker, Zhang & Andersen 2001, "Modal identification of
//! output-only systems using frequency domain decomposition", Smart Mater. Struct. 10(3)).
//!
//! Near a natural frequency the spectral matrix is dominated by one mode, `G(f) ~ s1 u1 u1^H`:
//! the first singular value `s1(f)` peaks and the first singular vector `u1` is the mode
//! shape. Two modes at the same frequency show as peaks of `s1` and `s2` together.

use realfft::num_complex::Complex64;

use crate::signal::SpectralMatrix;

use super::hermitian::{FixedEigen, hermitian_eigen};

/// Singular values and first singular vectors of a spectral matrix on every line.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularValueSpectrum {
    /// Frequencies in Hz.
    pub frequencies_hz: Vec<f64>,
    /// Number of channels (singular values per line).
    pub channels: usize,
    /// Line-major singular values, descending on each line (unit^2/Hz).
    pub values: Vec<f64>,
    /// Line-major first singular vectors, unit length, largest component real positive.
    pub first_vectors: Vec<Complex64>,
}

impl SingularValueSpectrum {
    /// The `r`-th singular value (0 = largest) on every line.
    pub fn singular_value(&self, r: usize) -> Vec<f64> {
        self.values
            .chunks(self.channels)
            .map(|line| line[r])
            .collect()
    }

    /// The first singular vector at line `k`.
    pub fn first_vector(&self, k: usize) -> &[Complex64] {
        &self.first_vectors[k * self.channels..(k + 1) * self.channels]
    }

    /// Number of lines.
    pub fn lines(&self) -> usize {
        self.frequencies_hz.len()
    }
}

/// Decomposes `g` on every line.
pub fn singular_value_spectrum(g: &SpectralMatrix) -> SingularValueSpectrum {
    let n = g.channels;
    let lines = g.lines();
    let mut values = Vec::with_capacity(lines * n);
    let mut first_vectors = Vec::with_capacity(lines * n);
    macro_rules! fixed {
        ($($k:literal)*) => {
            match n {
                $($k => decompose_lines::<$k>(g, &mut values, &mut first_vectors),)*
                _ => {
                    for k in 0..lines {
                        let e = hermitian_eigen(g.matrix(k), n);
                        values.extend(e.values.iter().map(|v| v.max(0.0)));
                        let mut u = e.vector(0);
                        normalise_phase_in_place(&mut u);
                        first_vectors.extend(u);
                    }
                }
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8);
    SingularValueSpectrum {
        frequencies_hz: g.frequencies_hz.clone(),
        channels: n,
        values,
        first_vectors,
    }
}

/// The line-by-line decomposition for `N` channels, on the stack, two lines at a time.
fn decompose_lines<const N: usize>(
    g: &SpectralMatrix,
    values: &mut Vec<f64>,
    first_vectors: &mut Vec<Complex64>,
) {
    let mut push = |e: FixedEigen<N>| {
        values.extend(e.values.iter().map(|v| v.max(0.0)));
        let mut u = e.vector(0);
        normalise_phase_in_place(&mut u);
        first_vectors.extend_from_slice(&u);
    };
    let lines = g.lines();
    let mut k = 0;
    while k + 1 < lines {
        let (a, b) = FixedEigen::<N>::of_pair(g.matrix(k), g.matrix(k + 1));
        push(a);
        push(b);
        k += 2;
    }
    if k < lines {
        push(FixedEigen::<N>::of(g.matrix(k)));
    }
}

/// The spectral matrix of one rectangular-window segment spanning the whole record,
/// zero-padded to a power of two at least twice its length, is rank one:
/// `G(f) = X(f) X(f)^H`, so `s1 = |X|^2` and `u1 = X / |X|`, with no eigen-decomposition.
/// For a free decay (impulse test) its inverse FFT is the decay's own correlation function,
/// free of the lag window that Welch averaging imposes; eFDD uses it for damping.
/// Returns the spectrum (scaled like a one-sided density) and the FFT length.
pub fn rank_one_spectrum(
    channels: &[&[f64]],
    sample_rate_hz: f64,
) -> (SingularValueSpectrum, usize) {
    let n = channels.first().map_or(0, |c| c.len()).max(1);
    let nfft = (2 * n).next_power_of_two();
    let fft = crate::signal::fft_plans::real_forward(nfft);
    let lines = nfft / 2 + 1;
    let l = channels.len();
    // Each channel's spectrum goes straight into its place in the line-major vectors (one
    // input, output and scratch buffer for all channels), then every line is normalised
    // in place.
    let mut first_vectors = vec![Complex64::new(0.0, 0.0); lines * l];
    let mut input = fft.make_input_vec();
    let mut out = fft.make_output_vec();
    let mut scratch = fft.make_scratch_vec();
    for (ci, c) in channels.iter().enumerate() {
        input[..c.len()].copy_from_slice(c);
        input[c.len()..].fill(0.0);
        // Lengths come from the planner itself, so this cannot fail.
        let _ = fft.process_with_scratch(&mut input, &mut out, &mut scratch);
        for (k, z) in out.iter().enumerate() {
            first_vectors[k * l + ci] = *z;
        }
    }
    let scale = 2.0 / (sample_rate_hz * n as f64);
    let mut values = Vec::with_capacity(lines * l);
    for x in first_vectors.chunks_exact_mut(l.max(1)) {
        let norm2: f64 = x.iter().map(|z| z.norm_sqr()).sum();
        values.push(norm2 * scale);
        values.extend(std::iter::repeat_n(0.0, l - 1));
        let norm = norm2.sqrt();
        if norm > 0.0 {
            x.iter_mut().for_each(|z| *z /= norm);
            normalise_phase_in_place(x);
        }
    }
    let sv = SingularValueSpectrum {
        frequencies_hz: (0..lines)
            .map(|k| k as f64 * sample_rate_hz / nfft as f64)
            .collect(),
        channels: l,
        values,
        first_vectors,
    };
    (sv, nfft)
}

/// Scales a vector so that its largest component is real and positive (length kept).
pub fn normalise_phase(v: &[Complex64]) -> Vec<Complex64> {
    let mut out = v.to_vec();
    normalise_phase_in_place(&mut out);
    out
}

/// [`normalise_phase`] in place.
pub fn normalise_phase_in_place(v: &mut [Complex64]) {
    let big = v
        .iter()
        .copied()
        .max_by(|a, b| a.norm_sqr().total_cmp(&b.norm_sqr()))
        .unwrap_or(Complex64::new(1.0, 0.0));
    if big.norm() == 0.0 {
        return;
    }
    let rot = big.conj() / big.norm();
    v.iter_mut().for_each(|z| *z *= rot);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::{WelchOptions, welch_csd};
    use std::f64::consts::PI;

    #[test]
    fn lines_in_pairs_on_the_stack_agree_with_the_general_solver() {
        // Four noisy channels with a common 3 Hz component; 257 lines (an odd count).
        let fs = 64.0;
        let mut rng = crate::synth::prng::Xoshiro256PlusPlus::seed_from_u64(5);
        let mut noise = move || rng.uniform() - 0.5;
        let chans: Vec<Vec<f64>> = (0..4)
            .map(|c| {
                (0..4096)
                    .map(|k| (c as f64 + 1.0) * (2.0 * PI * 3.0 * k as f64 / fs).sin() + noise())
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        let g = welch_csd(&refs, fs, &WelchOptions::new(512)).unwrap();
        assert_eq!(g.lines() % 2, 1);
        let sv = singular_value_spectrum(&g);
        for k in 0..g.lines() {
            let e = crate::identify::hermitian::hermitian_eigen_general(g.matrix(k), 4);
            let top = e.values[0];
            for (got, want) in sv.values[4 * k..4 * k + 4].iter().zip(&e.values) {
                assert!((got - want.max(0.0)).abs() <= 1e-13 * top, "line {k}");
            }
            // Same direction and the same phase convention (largest component real).
            let want = normalise_phase(&e.vector(0));
            for (a, b) in sv.first_vector(k).iter().zip(&want) {
                assert!((a - b).norm() < 1e-9, "line {k}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn first_singular_vector_is_the_operating_shape() {
        let fs = 64.0;
        let shape = [1.0, -0.5, 0.25];
        let base: Vec<f64> = (0..4096)
            .map(|k| (2.0 * PI * 3.0 * k as f64 / fs).sin())
            .collect();
        let chans: Vec<Vec<f64>> = shape
            .iter()
            .map(|a| base.iter().map(|x| a * x).collect())
            .collect();
        let refs: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        let g = welch_csd(&refs, fs, &WelchOptions::new(512)).unwrap();
        let sv = singular_value_spectrum(&g);
        let k = (3.0 / g.resolution_hz()).round() as usize;
        let u = sv.first_vector(k);
        let norm = (shape.iter().map(|a| a * a).sum::<f64>()).sqrt();
        for (z, a) in u.iter().zip(shape) {
            assert!((z - Complex64::new(a / norm, 0.0)).norm() < 1e-9, "{z}");
        }
        // Rank one: the second singular value is zero to rounding.
        assert!(sv.singular_value(1)[k] < 1e-12 * sv.singular_value(0)[k]);
    }
}
