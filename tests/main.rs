//! Integration tests, one binary with a module per topic.

mod cli;
mod common;
mod determinism;
mod discretise;
mod irl;
mod mcap;
mod mdp;
mod record;
mod robot;
mod teach;
