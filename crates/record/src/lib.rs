//! Rerun recordings: everything an experiment produced, logged to `.rrd` files that open laid
//! out in the stock viewer, and read back for `ilirl check`.
//!
//! The only user of `rerun`. Uses the core (`mdp`, `irl`, `teach`) and `io`; must not import
//! `experiment` or `cli` (those hand it plain data). No wall-clock time is logged: every
//! datum sits on the `step` timeline or is static, and recording ids derive from the command
//! and seed, so reruns give recordings `rerun rrd compare` calls equal.

pub mod atlas;
pub mod check;
pub mod colour;
pub mod log;
pub mod read;
pub mod robot;

pub use log::{ExperimentRecord, Recorder, StrategyRecord};
