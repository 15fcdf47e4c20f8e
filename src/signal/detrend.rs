//! Removing the mean or a least-squares straight line from a signal.
//!
//! Accelerometers carry an offset (gravity, sensor bias) and slow drift; both leak into the
//! lowest spectral lines and into correlation functions unless removed first.

use std::str::FromStr;

use serde::Serialize;

/// What to remove from each channel before analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Detrend {
    /// Leave the signal as it is.
    None,
    /// Subtract the mean.
    #[default]
    Mean,
    /// Subtract the least-squares straight line.
    Linear,
}

impl Detrend {
    /// Applies the detrend in place.
    pub fn apply(self, x: &mut [f64]) {
        match self {
            Self::None => {}
            Self::Mean => detrend_mean(x),
            Self::Linear => detrend_linear(x),
        }
    }
}

impl FromStr for Detrend {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "none" => Ok(Self::None),
            "mean" | "constant" => Ok(Self::Mean),
            "linear" => Ok(Self::Linear),
            other => Err(format!(
                "unknown detrend `{other}`; expected none, mean or linear"
            )),
        }
    }
}

/// Subtracts the mean in place.
pub fn detrend_mean(x: &mut [f64]) {
    if x.is_empty() {
        return;
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter_mut().for_each(|v| *v -= mean);
}

/// Subtracts the least-squares line `a + b k` (k the sample index) in place.
pub fn detrend_linear(x: &mut [f64]) {
    let n = x.len();
    if n < 2 {
        detrend_mean(x);
        return;
    }
    // Centred abscissa makes the normal equations diagonal.
    let kc = (n as f64 - 1.0) / 2.0;
    let mean = x.iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let d = k as f64 - kc;
        sxy += d * (v - mean);
        sxx += d * d;
    }
    let slope = sxy / sxx;
    for (k, v) in x.iter_mut().enumerate() {
        *v -= mean + slope * (k as f64 - kc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_detrend_removes_a_line_exactly_and_keeps_a_sine() {
        let n = 1000;
        let sine: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * 10.0 * k as f64 / n as f64).sin())
            .collect();
        let mut x: Vec<f64> = sine
            .iter()
            .enumerate()
            .map(|(k, s)| s + 3.0 - 0.01 * k as f64)
            .collect();
        detrend_linear(&mut x);
        // The least-squares residual is orthogonal to a constant and to the ramp (the normal
        // equations), and equals the sine minus the sine's own best line.
        let dot1: f64 = x.iter().sum();
        let dotk: f64 = x.iter().enumerate().map(|(k, v)| k as f64 * v).sum();
        assert!(dot1.abs() < 1e-9 && dotk.abs() < 1e-6, "{dot1} {dotk}");
        let mut s = sine.clone();
        detrend_linear(&mut s);
        assert!(x.iter().zip(&s).all(|(a, b)| (a - b).abs() < 1e-12));
        let mut line: Vec<f64> = (0..50).map(|k| 2.0 + 0.5 * k as f64).collect();
        detrend_linear(&mut line);
        assert!(line.iter().all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn mean_detrend_and_parse() {
        let mut x = vec![1.0, 2.0, 3.0];
        Detrend::Mean.apply(&mut x);
        assert_eq!(x, vec![-1.0, 0.0, 1.0]);
        let mut one = vec![5.0];
        detrend_linear(&mut one);
        assert_eq!(one, vec![0.0]);
        assert_eq!("linear".parse::<Detrend>().unwrap(), Detrend::Linear);
        assert!("cubic".parse::<Detrend>().unwrap_err().contains("cubic"));
    }
}
