//! The paper's error metrics, both from the distribution of the demonstrations' start states:
//! the feature-expectation error ||mu_pi_w - mu_pi*||_2 and the expected-reward error
//! <w*, mu_pi* - mu_pi_w>.

/// ||mu_w - mu_star||_2.
pub fn feature_error(mu_w: &[f64], mu_star: &[f64]) -> f64 {
    mu_w.iter()
        .zip(mu_star)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

/// <w*, mu_star - mu_w>: how much expected true reward the learner's policy loses.
pub fn reward_error(w_star: &[f64], mu_star: &[f64], mu_w: &[f64]) -> f64 {
    w_star
        .iter()
        .zip(mu_star.iter().zip(mu_w))
        .map(|(w, (a, b))| w * (a - b))
        .sum()
}
