//! The robot experiment (Appendix C) as a pipeline: simulate the recordings (`ilirl_sim::demo`)
//! and write them as ROS 2 MCAP and Rerun (`demos`), read them back, discretise them and train
//! every strategy on the robot task (`task`, `pipeline`), roll the learned rewards out in the
//! simulator (`rollouts`), summarise the run (`summary`) and record it (`rerun_log`).
//!
//! Layer "pipelines": may use everything below (core, models, edges) and `experiment`; must
//! not import `cli`.

pub mod demos;
pub mod pipeline;
pub mod rerun_log;
pub mod rollouts;
pub mod summary;
pub mod task;
