//! Damaged and hostile inputs: MDP files declaring huge sizes, MCAP recordings with flipped
//! bits, URDFs with non-finite, negative or cyclic descriptions. Each gets a clear error
//! value in bounded time and memory, never a panic, an abort or a hang.

mod joint_ranges;
mod mcap_chunks;
mod mdp_sizes;
mod urdf;
