//! File handling at the edge: atomic writes, the JSON format for tabular MDPs, and robot joint
//! recordings in MCAP (ROS 2 profile).

pub mod atomic;
pub mod mcap_ros2;
pub mod mdp_json;
