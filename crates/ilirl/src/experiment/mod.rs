//! Experiment pipelines: validated configuration in, results out. Runs learner seeds in
//! parallel (rayon), each with its own random streams, gathered in seed order so that results
//! are bit-identical at any thread count.

pub mod claims;
pub mod paper;
pub mod paper_fit;
pub mod rerun_log;
pub mod run;
pub mod shard;
pub mod spec;
pub mod summary;
pub mod sweep;
pub mod sweep_rerun;

pub use ilirl_core::env::EnvName;
pub use run::{Experiment, ExperimentParams, ExperimentResult, run, run_on_task};
