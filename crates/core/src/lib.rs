//! ilirl-core: the mathematics of *Interaction-limited Inverse Reinforcement Learning*
//! (Troussard et al., CoRL 2020): tabular MDPs with sparse transitions and the paper's
//! environments (`mdp`, `env`), soft value iteration, feature expectations and the online
//! MaxEnt learner (`irl`), teachers, SPIRL and the training loop (`teach`), named random
//! streams (`seed`) and paired statistics (`stats`).
//!
//! Layer "core": depends on std, ndarray, rand, rand_xoshiro, serde (derives only) and
//! thiserror; never on rerun, rapier, linfa, mcap or urdf-rs. It opens no file, reads no clock
//! and no environment variable.

pub mod env;
pub mod irl;
pub mod mdp;
pub mod seed;
pub mod stats;
pub mod teach;
