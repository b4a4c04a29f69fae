//! Integration tests of the core, one binary with a module per topic.

// Tests may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

mod axes;
mod common;
mod irl;
mod limits;
mod mdp;
mod shapes;
mod teach;
