//! Integration tests of the pipelines, the edges and the binary, one binary with a module per
//! topic (the core's own tests are in `crates/core/tests`).

// Tests may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

mod cli;
mod common;
mod custom_mdp;
mod demo;
mod determinism;
mod discretise;
mod fuzz_regressions;
mod kinematics;
mod mcap;
mod mdp_json;
mod output_files;
mod parameters;
mod record;
mod robot_experiment;
mod robustness;
mod rollout;
mod rrd_integrity;
mod scene;
mod shard;
mod sweep;
mod sweep_rrd;
mod user_recordings;
