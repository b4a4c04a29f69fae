//! From mixture components to the MDP's state graph: Gaussian overlaps, the adjacency threshold,
//! the goal state, the reward weights and the per-episode state sequences.

use super::DiscretiseError;
use super::MatrixName;
use super::linalg::{DIM, LN_2PI, Mat7, cholesky, half_log_det, mahalanobis_sq};

/// ln of the overlap integral of two Gaussian densities,
/// ln ∫ N(x; mu_a, S_a) N(x; mu_b, S_b) dx = ln N(mu_a; mu_b, S_a + S_b),
/// computed in log space (far-apart components have overlaps far below f64's range).
///
/// Errors with [`DiscretiseError::NotPositiveDefinite`] (naming components `a` and `b`) if
/// `S_a + S_b` is not positive definite.
pub fn log_gaussian_overlap(
    mean_a: &[f64; DIM],
    cov_a: &Mat7,
    mean_b: &[f64; DIM],
    cov_b: &Mat7,
) -> Result<f64, DiscretiseError> {
    log_overlap_indexed(mean_a, cov_a, mean_b, cov_b, 0, 0)
}

fn log_overlap_indexed(
    mean_a: &[f64; DIM],
    cov_a: &Mat7,
    mean_b: &[f64; DIM],
    cov_b: &Mat7,
    a: usize,
    b: usize,
) -> Result<f64, DiscretiseError> {
    let mut sum = [[0.0; DIM]; DIM];
    let mut r = [0.0; DIM];
    for i in 0..DIM {
        for j in 0..DIM {
            sum[i][j] = cov_a[i][j] + cov_b[i][j];
        }
        r[i] = mean_a[i] - mean_b[i];
    }
    let l = cholesky(&sum).map_err(|e| DiscretiseError::NotPositiveDefinite {
        matrix: MatrixName::OverlapSum { a, b },
        pivot: e.pivot,
        value: e.value,
    })?;
    Ok(-0.5 * (DIM as f64 * LN_2PI + mahalanobis_sq(&l, &r)) - half_log_det(&l))
}

/// The symmetric K x K matrix of [`log_gaussian_overlap`] between all component pairs. The
/// upper triangle is computed and mirrored, so symmetry is exact.
pub(crate) fn log_overlap_matrix(
    means: &[[f64; DIM]],
    covs: &[Mat7],
) -> Result<Vec<Vec<f64>>, DiscretiseError> {
    let k = means.len();
    let mut lo = vec![vec![0.0; k]; k];
    for a in 0..k {
        for b in a..k {
            let v = log_overlap_indexed(&means[a], &covs[a], &means[b], &covs[b], a, b)?;
            lo[a][b] = v;
            lo[b][a] = v;
        }
    }
    Ok(lo)
}

/// The paper's "historical lowest value": min of `log_overlap[c_t][c_{t+1}]` over consecutive
/// samples of every episode (labels are most-likely components). `None` if no episode has two
/// samples.
pub(crate) fn transition_threshold(labels: &[Vec<usize>], log_overlap: &[Vec<f64>]) -> Option<f64> {
    labels
        .iter()
        .flat_map(|ep| ep.windows(2).map(|w| log_overlap[w[0]][w[1]]))
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))))
}

/// `log_overlap >= threshold`, with every state adjacent to itself (staying put is always an
/// action, even for a component whose self-overlap happens to be below the threshold).
pub(crate) fn adjacency(log_overlap: &[Vec<f64>], threshold: f64) -> Vec<Vec<bool>> {
    log_overlap
        .iter()
        .enumerate()
        .map(|(i, row)| {
            row.iter()
                .enumerate()
                .map(|(j, &v)| i == j || v >= threshold)
                .collect()
        })
        .collect()
}

/// The most common label among `last_labels`; ties go to the lowest index. `None` if empty.
pub(crate) fn most_common(last_labels: &[usize], k: usize) -> Option<usize> {
    if last_labels.is_empty() {
        return None;
    }
    let mut counts = vec![0usize; k];
    for &l in last_labels {
        counts[l] += 1;
    }
    let mut best = 0;
    for (i, &c) in counts.iter().enumerate() {
        if c > counts[best] {
            best = i;
        }
    }
    Some(best)
}

/// The reward weights w* (one per state; features are one-hot, so w*_i is state i's reward).
///
/// Built from the overlap with the goal, in three steps:
/// 1. Normalised overlap (the cosine of the two densities in L2):
///    `ln rho_i = lo[i][g] - (lo[i][i] + lo[g][g]) / 2 <= 0`, with equality iff i = g
///    (Cauchy-Schwarz). The raw overlap is *not* maximal at the goal: a narrow component next
///    to the goal can out-score the goal's own self-overlap, so normalising is what makes the
///    goal the best state.
/// 2. A distance d_i = sqrt(-ln rho_i) (for equal covariances this is half the Mahalanobis
///    distance between the means), scaled by its median over the states: delta_i = d_i /
///    median_k d_k (goal 0, median state 1). The square root keeps the reward shaped over the
///    whole state space instead of a spike at the goal (ln rho grows with the *squared*
///    distance); the median (rather than the maximum) keeps one far-off component from
///    squeezing every other state towards the goal's value.
/// 3. w*_i = exp(-sharpness * delta_i) / sum_k exp(-sharpness * delta_k): all positive,
///    ||w*||_1 = 1 exactly, maximal at the goal, and the goal's weight is about
///    exp(sharpness) times the median weight (exactly, when the median falls on one state).
///    The softmax (rather than a linear map) is what lets the goal stand out under the
///    ||w*||_1 <= 1 budget: a linear map spreads the budget over all states, and with gamma 0.9
///    the soft-optimal policy then barely differs from the zero-reward one.
///
/// If every state coincides with the goal (all delta = 0) the weights are uniform.
///
/// Errors with [`DiscretiseError::InvalidParam`] if `log_overlap` is not square, `goal` is not
/// one of its states, or `sharpness` is negative or not finite.
pub fn reward_weights(
    log_overlap: &[Vec<f64>],
    goal: usize,
    sharpness: f64,
) -> Result<Vec<f64>, DiscretiseError> {
    let k = log_overlap.len();
    if log_overlap.iter().any(|row| row.len() != k) {
        return Err(DiscretiseError::InvalidParam {
            field: "log_overlap",
            value: k as f64,
            requirement: "must be a square matrix (rows of equal length = number of rows)",
        });
    }
    if goal >= k {
        return Err(DiscretiseError::InvalidParam {
            field: "goal",
            value: goal as f64,
            requirement: "must be a state index below the number of rows of log_overlap",
        });
    }
    if !(sharpness >= 0.0 && sharpness.is_finite()) {
        return Err(DiscretiseError::InvalidParam {
            field: "reward_sharpness",
            value: sharpness,
            requirement: "must be finite and >= 0",
        });
    }
    let lgg = log_overlap[goal][goal];
    let d: Vec<f64> = (0..k)
        .map(|i| {
            let log_rho = log_overlap[i][goal] - 0.5 * (log_overlap[i][i] + lgg);
            // Rounding can leave ln rho a hair above 0; the true value is <= 0.
            (-log_rho).max(0.0).sqrt()
        })
        .collect();
    let mut sorted = d.clone();
    sorted.sort_by(f64::total_cmp);
    let median = if k % 2 == 1 {
        sorted[k / 2]
    } else {
        0.5 * (sorted[k / 2 - 1] + sorted[k / 2])
    };
    // Median 0 (more than half the states coincide with the goal): fall back to the maximum,
    // and to uniform weights if that is 0 too.
    let scale = if median > 0.0 { median } else { sorted[k - 1] };
    let delta: Vec<f64> = d
        .iter()
        .map(|&x| if scale > 0.0 { x / scale } else { 0.0 })
        .collect();
    let e: Vec<f64> = delta.iter().map(|&x| (-sharpness * x).exp()).collect();
    // The goal's term is exp(0) = 1, so the total is >= 1: no division by zero.
    let total: f64 = e.iter().sum();
    Ok(e.iter().map(|x| x / total).collect())
}

/// Labels with consecutive repeats collapsed: [3, 3, 5, 5, 5, 3] -> [3, 5, 3].
pub(crate) fn collapse(labels: &[usize]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for &l in labels {
        if out.last() != Some(&l) {
            out.push(l);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collapse_and_most_common() {
        assert_eq!(collapse(&[3, 3, 5, 5, 5, 3]), vec![3, 5, 3]);
        assert_eq!(collapse(&[]), Vec::<usize>::new());
        assert_eq!(most_common(&[2, 1, 2, 1], 4), Some(1));
        assert_eq!(most_common(&[3, 3, 0], 4), Some(3));
        assert_eq!(most_common(&[], 4), None);
    }

    #[test]
    fn threshold_is_min_over_consecutive_pairs() {
        let lo = vec![
            vec![0.0, -2.0, -9.0],
            vec![-2.0, 0.0, -3.0],
            vec![-9.0, -3.0, 0.0],
        ];
        let labels = vec![vec![0, 0, 1], vec![1, 2, 2], vec![2]];
        assert_eq!(transition_threshold(&labels, &lo), Some(-3.0));
        assert_eq!(transition_threshold(&[vec![1]], &lo), None);
        let adj = adjacency(&lo, -3.0);
        assert_eq!(adj[0], vec![true, true, false]);
        assert_eq!(adj[2], vec![false, true, true]);
    }
}
