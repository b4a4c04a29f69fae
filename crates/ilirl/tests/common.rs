//! Shared test helpers: temporary directories, the binary, random small MDPs.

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

/// A random MDP (`ilirl_core::mdp::random`), valid by construction.
pub fn random_mdp(seed: u64, n: usize, a: usize, d: usize, gamma: f64) -> ilirl_core::mdp::Mdp {
    ilirl_core::mdp::random::random_mdp(seed, n, a, d, gamma).unwrap()
}
