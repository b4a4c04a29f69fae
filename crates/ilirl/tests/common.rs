//! Shared test helpers: temporary directories, the binary, random small MDPs.

use ilirl_core::mdp::{Mdp, MdpBuilder};
use ndarray::Array3;
use rand::Rng;

/// A fresh directory under the system temp dir, removed when dropped.
pub struct TempDir(std::path::PathBuf);

impl TempDir {
    pub fn path(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Make a [`TempDir`] unique to this process and call.
pub fn tempdir() -> std::io::Result<TempDir> {
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("ilirl-test-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    Ok(TempDir(dir))
}

/// Run the `ilirl` binary with `args`.
pub fn ilirl(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_ilirl"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A random MDP: some unavailable pairs, stochastic rows, random features and start.
pub fn random_mdp(seed: u64, n: usize, a: usize, d: usize, gamma: f64) -> Mdp {
    let mut rng = ilirl_core::seed::stream(seed, "test-mdp", 0);
    let features = Array3::from_shape_fn((n, a, d), |_| rng.gen_range(-1.0..1.0));
    let mut transitions = Vec::new();
    for s in 0..n {
        for b in 0..a {
            // Action 0 is always available; others with probability 0.7.
            if b > 0 && rng.r#gen::<f64>() < 0.3 {
                continue;
            }
            let k = rng.gen_range(1..=3.min(n));
            let mut w: Vec<f64> = (0..k).map(|_| rng.gen_range(0.1..1.0)).collect();
            let total: f64 = w.iter().sum();
            w.iter_mut().for_each(|x| *x /= total);
            for p in w {
                transitions.push((s, b, rng.gen_range(0..n), p));
            }
        }
    }
    let mut start: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..1.0)).collect();
    let total: f64 = start.iter().sum();
    start.iter_mut().for_each(|x| *x /= total);
    MdpBuilder {
        n_states: n,
        n_actions: a,
        gamma,
        features,
        transitions,
        start,
    }
    .build()
    .expect("valid random MDP")
}
