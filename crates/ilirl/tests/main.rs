//! Integration tests of the pipelines, the edges and the binary, one binary with a module per
//! topic (the core's own tests are in `crates/core/tests`).

// Tests may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

mod cli;
mod common;
mod demo;
mod determinism;
mod discretise;
mod kinematics;
mod mcap;
mod mdp_json;
mod record;
mod robot_experiment;
mod rollout;
mod scene;
mod shard;
