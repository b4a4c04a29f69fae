//! Tower of Hanoi with 4 disks and 3 rods: 3^4 = 81 states, a sparse reward at the goal.
//!
//! A state gives each disk's rod (disk 0 is the smallest): `state = sum_k rod(k) * 3^k`.
//! Action `i -> j` moves the top disk of rod i onto rod j. Illegal moves (from an empty rod, or
//! onto a smaller disk) are unavailable actions: the policy never puts mass on them. The goal,
//! every disk on the last rod, is absorbing: once solved the puzzle stays solved, so every
//! legal move from it leaves the state unchanged. Features are one-hot over the 81 states and
//! w* is the goal's indicator (||w*||_1 = 1).

use ndarray::Array3;

use super::{Mdp, MdpBuilder, MdpError};

pub const DISKS: usize = 4;
pub const RODS: usize = 3;
pub const N_STATES: usize = 81;
/// Moves `(from, to)` in action order.
pub const MOVES: [(usize, usize); 6] = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];
pub const GAMMA: f64 = 0.9;
/// Demonstration length: the longest optimal solution has 2^4 - 1 = 15 moves.
pub const HORIZON: usize = 20;

/// Each disk's rod.
pub fn rods_of(state: usize) -> [usize; DISKS] {
    let mut rods = [0; DISKS];
    let mut x = state;
    for r in rods.iter_mut() {
        *r = x % RODS;
        x /= RODS;
    }
    rods
}

pub fn state_of(rods: &[usize; DISKS]) -> usize {
    rods.iter().rev().fold(0, |acc, &r| acc * RODS + r)
}

/// The goal configuration: every disk on the last rod.
pub fn goal_state() -> usize {
    state_of(&[RODS - 1; DISKS])
}

/// The state reached by a legal move, or `None` if the move is illegal.
pub fn apply_move(state: usize, action: usize) -> Option<usize> {
    let (from, to) = *MOVES.get(action)?;
    let mut rods = rods_of(state);
    let top = |rod: usize| rods.iter().position(|&r| r == rod);
    let moving = top(from)?;
    if let Some(blocking) = top(to)
        && blocking < moving
    {
        return None;
    }
    rods[moving] = to;
    Some(state_of(&rods))
}

/// The Hanoi MDP with a uniform start distribution over all 81 states.
pub fn hanoi() -> Result<Mdp, MdpError> {
    let goal = goal_state();
    let mut features = Array3::zeros((N_STATES, MOVES.len(), N_STATES));
    let mut transitions = Vec::new();
    for s in 0..N_STATES {
        for a in 0..MOVES.len() {
            if let Some(next) = apply_move(s, a) {
                let next = if s == goal { goal } else { next };
                transitions.push((s, a, next, 1.0));
                features[[s, a, s]] = 1.0;
            }
        }
    }
    let start = vec![1.0 / N_STATES as f64; N_STATES];
    MdpBuilder {
        n_states: N_STATES,
        n_actions: MOVES.len(),
        gamma: GAMMA,
        features,
        transitions,
        start,
    }
    .build()
}

/// w*: reward 1 at the goal, 0 elsewhere.
pub fn true_weights() -> Vec<f64> {
    let mut w = vec![0.0; N_STATES];
    w[goal_state()] = 1.0;
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_available_move_is_legal() {
        let m = hanoi().unwrap();
        for s in 0..N_STATES {
            let rods = rods_of(s);
            for a in m.available_actions(s) {
                let (from, to) = MOVES[a];
                let moving = rods
                    .iter()
                    .position(|&r| r == from)
                    .expect("source rod has a disk");
                assert!(
                    rods.iter()
                        .position(|&r| r == to)
                        .is_none_or(|b| b > moving)
                );
            }
            // Three rods always allow 2 or 3 legal moves.
            let n = m.available_actions(s).count();
            assert!(n == 2 || n == 3, "state {s} has {n} moves");
        }
    }
}
