//! Test signals of the free-decay tests (and of [`crate::identify::decay_partner`]'s).

use nalgebra::DMatrix;

use crate::synth::prng::Xoshiro256PlusPlus;

/// White noise through a lightly damped oscillator at `f` Hz with damping `zeta` (the
/// ambient response of a mode), `n` samples at `fs` after 2000 of warm-up, scaled to RMS
/// `sigma`.
pub(crate) fn narrow_band_noise(
    rng: &mut Xoshiro256PlusPlus,
    n: usize,
    fs: f64,
    (f, zeta): (f64, f64),
    sigma: f64,
) -> Vec<f64> {
    let (w, dt) = (std::f64::consts::TAU * f, 1.0 / fs);
    let r = (-zeta * w * dt).exp();
    let (a1, a2) = (2.0 * r * (w * dt).cos(), -r * r);
    let mut y = vec![0.0; n + 2000];
    for i in 2..y.len() {
        y[i] = a1 * y[i - 1] + a2 * y[i - 2] + rng.standard_normal();
    }
    let tail = &y[2000..];
    let rms = (tail.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    tail.iter().map(|v| sigma * v / rms).collect()
}

/// `sum_k exp(-zeta w t) (a cos(w_d t) + b sin(w_d t))` at `m` samples of `fs`.
pub(crate) fn decay(m: usize, fs: f64, modes: &[(f64, f64, f64, f64)]) -> Vec<f64> {
    (0..m)
        .map(|i| {
            let t = i as f64 / fs;
            modes
                .iter()
                .map(|&(f, z, a, b)| {
                    let w = std::f64::consts::TAU * f;
                    let wd = w * (1.0 - z * z).sqrt();
                    (-z * w * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin())
                })
                .sum()
        })
        .collect()
}

/// Two windows (two events with other amplitudes) of 154 samples at `fs`, three
/// channels, each the decays of the two poles `truth` plus `noise(samples)`.
pub(crate) fn two_decay_windows(
    fs: f64,
    truth: [(f64, f64); 2],
    mut noise: impl FnMut(usize) -> Vec<f64>,
) -> Vec<DMatrix<f64>> {
    let m = 154;
    [(1.0, -0.4), (0.3, 0.8)]
        .iter()
        .map(|&(g1, g2)| {
            let chans: Vec<Vec<f64>> = [(1.0, 0.5), (-0.7, 1.0), (0.2, -0.9)]
                .iter()
                .map(|&(p1, p2)| {
                    let clean = decay(
                        m,
                        fs,
                        &[
                            (truth[0].0, truth[0].1, g1 * p1, 0.3 * g1 * p1),
                            (truth[1].0, truth[1].1, g2 * p2, -0.5 * g2 * p2),
                        ],
                    );
                    clean.iter().zip(noise(m)).map(|(a, b)| a + b).collect()
                })
                .collect();
            DMatrix::from_fn(m, 3, |t, c| chans[c][t])
        })
        .collect()
}
