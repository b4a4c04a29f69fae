//! A JSON file format for any tabular MDP, so users can bring their own and every built-in
//! experiment can be rerun by another tool:
//!
//! ```json
//! {"n_states": S, "n_actions": A, "gamma": g, "features": [S][A][d],
//!  "transitions": [[s, a, s_next, p], ...], "start": [S], "horizon": H or null,
//!  "true_weights": [d], "demonstrations": [[[s, a], ...], ...]}
//! ```
//! `true_weights` and `demonstrations` are optional. A pair (s, a) with no transition row is
//! unavailable. Layers: [`parse`] turns text into a checked [`MdpFile`]; reading a file is the
//! caller's (it names the file in errors).

use ndarray::Array3;
use serde::{Deserialize, Serialize};

use ilirl_core::irl::Horizon;
use ilirl_core::mdp::{Mdp, MdpBuilder, MdpError, Trajectory};

/// The file as written and read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MdpJson {
    pub n_states: usize,
    pub n_actions: usize,
    pub gamma: f64,
    pub features: Vec<Vec<Vec<f64>>>,
    pub transitions: Vec<(usize, usize, usize, f64)>,
    pub start: Vec<f64>,
    pub horizon: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_weights: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demonstrations: Option<Vec<Vec<(usize, usize)>>>,
}

/// A checked MDP file.
#[derive(Debug, Clone)]
pub struct MdpFile {
    pub mdp: Mdp,
    pub horizon: Horizon,
    pub true_weights: Option<Vec<f64>>,
    pub demonstrations: Vec<Trajectory>,
}

/// What is wrong with an MDP file.
#[derive(Debug, thiserror::Error)]
pub enum MdpJsonError {
    #[error("not a valid MDP JSON document: {0}")]
    Syntax(#[from] serde_json::Error),
    #[error("features has {got} rows, n_states is {expected}")]
    FeatureRows { expected: usize, got: usize },
    #[error("features[{state}] has {got} rows, n_actions is {expected}")]
    FeatureActions {
        state: usize,
        expected: usize,
        got: usize,
    },
    #[error("features[{state}][{action}] has {got} entries, features[0][0] has {expected}")]
    FeatureLength {
        state: usize,
        action: usize,
        expected: usize,
        got: usize,
    },
    #[error("horizon must be at least 1 or null")]
    Horizon,
    #[error("true_weights has {got} entries, the features have {expected}")]
    WeightLength { expected: usize, got: usize },
    #[error("true_weights[{index}] is not finite")]
    WeightNotFinite { index: usize },
    #[error(
        "demonstrations[{demo}][{step}] = ({state}, {action}) is not an available state-action pair"
    )]
    DemoStep {
        demo: usize,
        step: usize,
        state: usize,
        action: usize,
    },
    #[error("demonstrations[{demo}] is empty")]
    EmptyDemo { demo: usize },
    #[error(transparent)]
    Mdp(#[from] MdpError),
}

/// Parse and check an MDP file's text.
pub fn parse(text: &str) -> Result<MdpFile, MdpJsonError> {
    let raw: MdpJson = serde_json::from_str(text)?;
    from_json(raw)
}

pub fn from_json(raw: MdpJson) -> Result<MdpFile, MdpJsonError> {
    if raw.features.len() != raw.n_states {
        return Err(MdpJsonError::FeatureRows {
            expected: raw.n_states,
            got: raw.features.len(),
        });
    }
    let d = raw
        .features
        .first()
        .and_then(|r| r.first())
        .map_or(0, Vec::len);
    let mut features = Array3::zeros((raw.n_states, raw.n_actions, d.max(1)));
    for (s, row) in raw.features.iter().enumerate() {
        if row.len() != raw.n_actions {
            return Err(MdpJsonError::FeatureActions {
                state: s,
                expected: raw.n_actions,
                got: row.len(),
            });
        }
        for (a, phi) in row.iter().enumerate() {
            if phi.len() != d {
                return Err(MdpJsonError::FeatureLength {
                    state: s,
                    action: a,
                    expected: d,
                    got: phi.len(),
                });
            }
            for (k, &x) in phi.iter().enumerate() {
                features[[s, a, k]] = x;
            }
        }
    }
    if d == 0 {
        return Err(MdpError::FeatureShape {
            n_states: raw.n_states,
            n_actions: raw.n_actions,
            got: vec![raw.n_states, raw.n_actions, 0],
        }
        .into());
    }
    let horizon = match raw.horizon {
        Some(0) => return Err(MdpJsonError::Horizon),
        Some(h) => Horizon::Finite(h),
        None => Horizon::Infinite,
    };
    let mdp = MdpBuilder {
        n_states: raw.n_states,
        n_actions: raw.n_actions,
        gamma: raw.gamma,
        features,
        transitions: raw.transitions,
        start: raw.start,
    }
    .build()?;
    if let Some(w) = &raw.true_weights {
        if w.len() != d {
            return Err(MdpJsonError::WeightLength {
                expected: d,
                got: w.len(),
            });
        }
        if let Some(index) = w.iter().position(|x| !x.is_finite()) {
            return Err(MdpJsonError::WeightNotFinite { index });
        }
    }
    let mut demonstrations = Vec::new();
    for (i, demo) in raw
        .demonstrations
        .unwrap_or_default()
        .into_iter()
        .enumerate()
    {
        if demo.is_empty() {
            return Err(MdpJsonError::EmptyDemo { demo: i });
        }
        for (t, &(s, a)) in demo.iter().enumerate() {
            if s >= mdp.n_states() || a >= mdp.n_actions() || !mdp.is_available(s, a) {
                return Err(MdpJsonError::DemoStep {
                    demo: i,
                    step: t,
                    state: s,
                    action: a,
                });
            }
        }
        demonstrations.push(Trajectory { steps: demo });
    }
    Ok(MdpFile {
        mdp,
        horizon,
        true_weights: raw.true_weights,
        demonstrations,
    })
}

/// The JSON document of an MDP with its horizon and optional weights and demonstrations.
pub fn to_json(
    mdp: &Mdp,
    horizon: Horizon,
    true_weights: Option<&[f64]>,
    demos: &[Trajectory],
) -> MdpJson {
    let (n, a, d) = mdp.features().dim();
    let f = mdp.features();
    MdpJson {
        n_states: n,
        n_actions: a,
        gamma: mdp.gamma(),
        features: (0..n)
            .map(|s| {
                (0..a)
                    .map(|b| (0..d).map(|k| f[[s, b, k]]).collect())
                    .collect()
            })
            .collect(),
        transitions: mdp.transition_list(),
        start: mdp.start().to_vec(),
        horizon: match horizon {
            Horizon::Finite(h) => Some(h),
            Horizon::Infinite => None,
        },
        true_weights: true_weights.map(<[f64]>::to_vec),
        demonstrations: if demos.is_empty() {
            None
        } else {
            Some(demos.iter().map(|t| t.steps.clone()).collect())
        },
    }
}
