//! The task's fixed geometry as plain data: the cup the ball goes into and the obstacle the
//! arm carries it around, in the world frame (z up, the robot base at the origin, the table
//! top the plane z = 0). The planner (`control::plan`) checks its clearance against it and the
//! recordings draw it; the simulator's `SceneParams::workspace` provides it, so nothing here
//! depends on the simulator.
//!
//! Must not import: rapier, rerun, any crate above ilirl-robot.

/// Where the cup and the obstacle stand, metres (world frame; the table top is z = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Centre of the cup's floor (its inside bottom).
    pub cup_floor_center_m: [f64; 3],
    /// Inner radius of the cup.
    pub cup_inner_radius_m: f64,
    /// Height of the cup's wall above its floor.
    pub cup_height_m: f64,
    /// Centre of the obstacle box.
    pub obstacle_center_m: [f64; 3],
    /// Half extents of the obstacle box (axis-aligned).
    pub obstacle_half_extents_m: [f64; 3],
}
