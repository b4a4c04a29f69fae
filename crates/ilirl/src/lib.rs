//! ilirl: interaction-limited inverse reinforcement learning (Troussard et al., CoRL 2020).
//! The binary's library: the command line (`cli`) and the two pipelines over the library
//! crates, the paper's experiments (`experiment`) and the robot experiment (`robot_experiment`).
//! See `ARCHITECTURE.md` for the crates and their layers.

pub mod cli;
pub mod experiment;
pub mod robot_experiment;
