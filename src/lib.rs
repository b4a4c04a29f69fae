//! ilirl: interaction-limited inverse reinforcement learning (Troussard et al., CoRL 2020),
//! as a library of the paper's mathematics plus the experiment pipelines around it.
//! See `ARCHITECTURE.md` for the module layers.

pub mod cli;
pub mod discretise;
pub mod experiment;
pub mod io;
pub mod irl;
pub mod mdp;
pub mod record;
pub mod robot;
pub mod robotics;
pub mod seed;
pub mod sim;
pub mod teach;
