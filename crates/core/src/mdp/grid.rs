//! The paper's three 20x20 gridworlds (its Figure 2 is not in the source, so the maps are ours).
//!
//! Five actions (up, down, left, right, stay); a move off the grid leaves the agent in place.
//! Features are 16 Gaussian radial basis functions centred on a 4x4 lattice of 5x5 blocks
//! (sigma 2.5 cells), normalised to sum to 1 in every cell, so a reward map is a smooth
//! interpolation of 16 block values. The three maps differ in character: one goal region,
//! several goals of different worth, and a goal behind dangerous zones.
//!
//! The features are a choice ([`Features`], default [`Features::Rbf16`], the above): one-hot
//! per cell (400) or one-hot of the cell's 5x5 block (16) are the others, each map's true
//! weights expressed in them ([`GridMap::true_weights_in`]).

use ndarray::{Array2, Array3};

use super::{Mdp, MdpBuilder, MdpError};

pub const SIZE: usize = 20;
/// Actions 0..5: up, down, left, right, stay.
pub const N_ACTIONS: usize = 5;
/// Blocks per side of the feature lattice; d = BLOCKS^2 = 16.
pub const BLOCKS: usize = 4;
pub const RBF_SIGMA_CELLS: f64 = 2.5;
pub const GAMMA: f64 = 0.9;
/// Length of every demonstration (steps t = 0..H-1).
pub const HORIZON: usize = 40;

/// The gridworlds' state features phi(s), and with them what a true weight vector means.
/// The default is the paper-like [`Features::Rbf16`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, PartialOrd, Ord, Hash)]
pub enum Features {
    /// 16 normalised Gaussian RBFs on the 4x4 block lattice ([`state_features`]); w* = the
    /// map's block values with ||w*||_1 = 1 ([`GridMap::true_weights`]).
    #[default]
    Rbf16,
    /// One feature per cell (d = 400, phi(s) = e_s). w*_s = the reward rbf16's w* gives cell s,
    /// <w*_rbf16, phi_rbf16(s)>: the same reward function as [`Features::Rbf16`] (so the same
    /// expert and soft policy of w*), in a basis that can express any reward;
    /// ||w*||_1 = sum_s |r(s)| (not 1: see the task's `w_star_scale`).
    OneHot,
    /// One-hot of the cell's 5x5 block (d = 16, block (i, j) is feature 4 i + j, row-major
    /// as the RBF lattice). w* = the map's block values with ||w*||_1 = 1, the same vector as
    /// rbf16's: the reward is piecewise constant, each cell getting its block's value.
    Blocks16,
}

impl Features {
    pub const ALL: [Features; 3] = [Features::Rbf16, Features::OneHot, Features::Blocks16];

    pub fn name(self) -> &'static str {
        match self {
            Features::Rbf16 => "rbf16",
            Features::OneHot => "onehot",
            Features::Blocks16 => "blocks16",
        }
    }

    /// Parse `rbf16`, `onehot` or `blocks16` (the inverse of [`Features::name`]).
    pub fn parse(name: &str) -> Option<Features> {
        Features::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Number of features d.
    pub fn dim(self) -> usize {
        match self {
            Features::Rbf16 | Features::Blocks16 => BLOCKS * BLOCKS,
            Features::OneHot => SIZE * SIZE,
        }
    }

    /// phi(s) `[S, d]` of these features.
    pub fn state_features(self) -> Array2<f64> {
        match self {
            Features::Rbf16 => state_features(),
            Features::OneHot => Array2::eye(SIZE * SIZE),
            Features::Blocks16 => {
                let mut phi = Array2::zeros((SIZE * SIZE, BLOCKS * BLOCKS));
                for s in 0..SIZE * SIZE {
                    phi[[s, block_of(s)]] = 1.0;
                }
                phi
            }
        }
    }
}

/// The feature lattice's block (row-major, 0..16) of a state's cell.
pub fn block_of(state: usize) -> usize {
    let (r, c) = cell_of(state);
    let side = SIZE / BLOCKS;
    (r / side) * BLOCKS + c / side
}

/// Which of the three reward maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridMap {
    /// One goal region in the lower-right corner; reward falls off with block distance.
    OneGoal,
    /// Three goals of different worth in three corners of the map.
    SeveralGoals,
    /// A goal in the upper-left corner behind a band of dangerous (negative) blocks.
    Dangerous,
}

impl GridMap {
    pub const ALL: [GridMap; 3] = [GridMap::OneGoal, GridMap::SeveralGoals, GridMap::Dangerous];

    /// Block values before normalisation, row-major over the 4x4 lattice (row 0 at the top).
    fn block_values(self) -> [f64; BLOCKS * BLOCKS] {
        let mut v = [0.0; BLOCKS * BLOCKS];
        match self {
            GridMap::OneGoal => {
                for i in 0..BLOCKS {
                    for j in 0..BLOCKS {
                        let dist = (3 - i) + (3 - j);
                        v[i * BLOCKS + j] = if dist == 0 { 1.0 } else { -0.04 * dist as f64 };
                    }
                }
            }
            GridMap::SeveralGoals => {
                v[3] = 0.6; // top right
                v[12] = 0.8; // bottom left
                v[10] = 1.0; // centre-right, lower
            }
            GridMap::Dangerous => {
                v[0] = 1.0; // goal, top left
                for k in [5, 6, 9, 2, 8] {
                    v[k] = -0.5; // a band of danger around the goal's approaches
                }
                v[15] = -0.2;
            }
        }
        v
    }

    /// The true weights w* in the rbf16 features, normalised so that ||w*||_1 = 1.
    pub fn true_weights(self) -> Vec<f64> {
        let v = self.block_values();
        let l1: f64 = v.iter().map(|x| x.abs()).sum();
        v.iter().map(|x| x / l1).collect()
    }

    /// The true weights in `features` (see [`Features`]): rbf16 and blocks16 take
    /// [`GridMap::true_weights`] itself, onehot the reward rbf16's w* gives each cell (the
    /// entries of [`reward_map`] in state order).
    pub fn true_weights_in(self, features: Features) -> Vec<f64> {
        let w = self.true_weights();
        match features {
            Features::Rbf16 | Features::Blocks16 => w,
            Features::OneHot => reward_map(&w).iter().copied().collect(),
        }
    }
}

pub fn state_of(row: usize, col: usize) -> usize {
    row * SIZE + col
}

pub fn cell_of(state: usize) -> (usize, usize) {
    (state / SIZE, state % SIZE)
}

/// The next cell of a move; moves off the grid stay.
pub fn step(state: usize, action: usize) -> usize {
    let (r, c) = cell_of(state);
    let (r, c) = match action {
        0 if r > 0 => (r - 1, c),
        1 if r + 1 < SIZE => (r + 1, c),
        2 if c > 0 => (r, c - 1),
        3 if c + 1 < SIZE => (r, c + 1),
        _ => (r, c),
    };
    state_of(r, c)
}

/// State features phi(s) `[S, 16]`: normalised Gaussian RBFs on the block lattice.
pub fn state_features() -> Array2<f64> {
    let d = BLOCKS * BLOCKS;
    let mut phi = Array2::zeros((SIZE * SIZE, d));
    let block = SIZE as f64 / BLOCKS as f64;
    for s in 0..SIZE * SIZE {
        let (r, c) = cell_of(s);
        let mut total = 0.0;
        for i in 0..BLOCKS {
            for j in 0..BLOCKS {
                let (cr, cc) = (
                    (i as f64 + 0.5) * block - 0.5,
                    (j as f64 + 0.5) * block - 0.5,
                );
                let d2 = (r as f64 - cr).powi(2) + (c as f64 - cc).powi(2);
                let v = (-d2 / (2.0 * RBF_SIGMA_CELLS * RBF_SIGMA_CELLS)).exp();
                phi[[s, i * BLOCKS + j]] = v;
                total += v;
            }
        }
        phi.row_mut(s).mapv_inplace(|v| v / total);
    }
    phi
}

/// The 100 demonstration start cells: a regular 10x10 lattice, (2i + 1, 2j + 1).
pub fn demo_starts() -> Vec<usize> {
    let mut out = Vec::with_capacity(100);
    for i in 0..10 {
        for j in 0..10 {
            out.push(state_of(2 * i + 1, 2 * j + 1));
        }
    }
    out
}

/// The gridworld MDP (deterministic moves), with start distribution uniform over
/// [`demo_starts`]. The reward map is chosen by the weights, see [`GridMap::true_weights`].
pub fn gridworld() -> Result<Mdp, MdpError> {
    gridworld_with(Features::Rbf16)
}

/// [`gridworld`] with the state features `features` (the weights then mean what
/// [`GridMap::true_weights_in`] says).
pub fn gridworld_with(features: Features) -> Result<Mdp, MdpError> {
    let phi = features.state_features();
    let d = phi.ncols();
    let n = SIZE * SIZE;
    let mut features = Array3::zeros((n, N_ACTIONS, d));
    let mut transitions = Vec::with_capacity(n * N_ACTIONS);
    for s in 0..n {
        for a in 0..N_ACTIONS {
            features
                .slice_mut(ndarray::s![s, a, ..])
                .assign(&phi.row(s));
            transitions.push((s, a, step(s, a), 1.0));
        }
    }
    let starts = demo_starts();
    let mut start = vec![0.0; n];
    for &s in &starts {
        start[s] = 1.0 / starts.len() as f64;
    }
    MdpBuilder {
        n_states: n,
        n_actions: N_ACTIONS,
        gamma: GAMMA,
        features,
        transitions,
        start,
    }
    .build()
}

/// The reward map r(cell) = <w, phi(cell)> of the rbf16 features as a `[20, 20]` array (row
/// 0 at the top).
pub fn reward_map(w: &[f64]) -> Array2<f64> {
    reward_map_in(Features::Rbf16, w)
}

/// [`reward_map`] of weights `w` in the features `features`.
pub fn reward_map_in(features: Features, w: &[f64]) -> Array2<f64> {
    let phi = features.state_features();
    let mut map = Array2::zeros((SIZE, SIZE));
    for s in 0..SIZE * SIZE {
        let (r, c) = cell_of(s);
        map[[r, c]] = phi.row(s).iter().zip(w).map(|(x, y)| x * y).sum();
    }
    map
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_l1_normalised_and_maps_differ() {
        let maps: Vec<Vec<f64>> = GridMap::ALL.iter().map(|m| m.true_weights()).collect();
        for w in &maps {
            let l1: f64 = w.iter().map(|x| x.abs()).sum();
            assert!((l1 - 1.0).abs() < 1e-12);
        }
        assert_ne!(maps[0], maps[1]);
        assert_ne!(maps[1], maps[2]);
    }

    #[test]
    fn moves_stay_on_the_grid() {
        assert_eq!(step(state_of(0, 5), 0), state_of(0, 5));
        assert_eq!(step(state_of(0, 5), 1), state_of(1, 5));
        assert_eq!(step(state_of(3, 19), 3), state_of(3, 19));
        assert_eq!(step(state_of(3, 0), 2), state_of(3, 0));
        let starts = demo_starts();
        let mut sorted = starts.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), 100);
    }
}
