//! Optimal assignment (linear sum assignment) by the Hungarian method with potentials.
//!
//! Kuhn (Naval Res. Logist. Q. 2, 1955) and Munkres (J. SIAM 5, 1957); this is the
//! shortest-augmenting-path form with row and column potentials (Jonker & Volgenant,
//! Computing 38, 1987), `O(n^2 m)` for `n` rows and `m >= n` columns. For the handful of
//! target modes of an update job it takes microseconds, and unlike a greedy "best MAC first"
//! pairing it finds the globally cheapest one-to-one assignment, which matters when two
//! targets compete for the same model mode.

use crate::error::{Error, Result};

/// Assigns every row of the `rows x cols` cost matrix (row-major, `rows <= cols`, all entries
/// finite) to a distinct column, minimising the total cost. Returns the column of each row.
pub fn assign_min_cost(cost: &[f64], rows: usize, cols: usize) -> Result<Vec<usize>> {
    if cost.len() != rows * cols {
        return Err(Error::parameter(
            "cost",
            format!("has {} entries, expected {rows} x {cols}", cost.len()),
        ));
    }
    if rows > cols {
        return Err(Error::parameter(
            "cost",
            format!("needs at least as many columns as rows, got {rows} x {cols}"),
        ));
    }
    if let Some(c) = cost.iter().find(|c| !c.is_finite()) {
        return Err(Error::parameter(
            "cost",
            format!("entries must be finite, got {c}"),
        ));
    }
    if rows == 0 {
        return Ok(Vec::new());
    }
    let a = |i: usize, j: usize| cost[(i - 1) * cols + (j - 1)];
    // 1-based arrays with a virtual column 0 (the classic formulation).
    let mut u = vec![0.0; rows + 1];
    let mut v = vec![0.0; cols + 1];
    let mut p = vec![0usize; cols + 1]; // p[j]: row matched to column j
    let mut way = vec![0usize; cols + 1];
    for i in 1..=rows {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; cols + 1];
        let mut used = vec![false; cols + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=cols {
                if used[j] {
                    continue;
                }
                let cur = a(i0, j) - u[i0] - v[j];
                if cur < minv[j] {
                    minv[j] = cur;
                    way[j] = j0;
                }
                if minv[j] < delta {
                    delta = minv[j];
                    j1 = j;
                }
            }
            for j in 0..=cols {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out = vec![0; rows];
    for j in 1..=cols {
        if p[j] != 0 {
            out[p[j] - 1] = j - 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_force(cost: &[f64], rows: usize, cols: usize) -> f64 {
        fn go(
            cost: &[f64],
            rows: usize,
            cols: usize,
            i: usize,
            used: &mut Vec<bool>,
            acc: f64,
        ) -> f64 {
            if i == rows {
                return acc;
            }
            let mut best = f64::INFINITY;
            for j in 0..cols {
                if !used[j] {
                    used[j] = true;
                    best = best.min(go(cost, rows, cols, i + 1, used, acc + cost[i * cols + j]));
                    used[j] = false;
                }
            }
            best
        }
        go(cost, rows, cols, 0, &mut vec![false; cols], 0.0)
    }

    #[test]
    fn matches_brute_force_on_pseudo_random_matrices() {
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64) / ((1u64 << 53) as f64)
        };
        for (rows, cols) in [(1, 1), (2, 3), (3, 3), (4, 6), (5, 5), (3, 7)] {
            for _ in 0..20 {
                let cost: Vec<f64> = (0..rows * cols).map(|_| next()).collect();
                let a = assign_min_cost(&cost, rows, cols).unwrap();
                let total: f64 = a.iter().enumerate().map(|(i, &j)| cost[i * cols + j]).sum();
                let mut cols_used = a.clone();
                cols_used.sort();
                cols_used.dedup();
                assert_eq!(cols_used.len(), rows, "columns not distinct");
                assert!((total - brute_force(&cost, rows, cols)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn greedy_would_fail_here() {
        // Row 0 prefers column 0 slightly; row 1 needs column 0 badly.
        let cost = [0.1, 0.2, 0.15, 10.0];
        assert_eq!(assign_min_cost(&cost, 2, 2).unwrap(), vec![1, 0]);
    }

    #[test]
    fn bad_shapes_are_errors() {
        assert!(assign_min_cost(&[1.0, 2.0], 2, 2).is_err());
        assert!(assign_min_cost(&[1.0, 2.0], 2, 1).is_err());
        assert!(assign_min_cost(&[f64::NAN], 1, 1).is_err());
        assert_eq!(assign_min_cost(&[], 0, 3).unwrap(), Vec::<usize>::new());
    }
}
