//! File handling at the edge: atomic writes and the JSON format for tabular MDPs.

pub mod atomic;
pub mod mdp_json;
