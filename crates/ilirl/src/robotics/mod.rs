//! The robot experiment as a pipeline: simulate the recordings (`sim::demo`), write and read
//! them as ROS 2 MCAP (`io::mcap_ros2`), and hand them to the recorder.
//!
//! Layer "pipelines": may use everything below (core, models, edges); must not import `cli`.

pub mod mdp;
pub mod pipeline;
pub mod recordings;
pub mod rollouts;
