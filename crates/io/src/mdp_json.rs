//! A JSON file format for any tabular MDP, so users can bring their own and every built-in
//! experiment can be rerun by another tool:
//!
//! ```json
//! {"n_states": S, "n_actions": A, "gamma": g, "features": [S][A][d],
//!  "transitions": [[s, a, s_next, p], ...], "start": [S], "horizon": H or null,
//!  "true_weights": [d], "demonstrations": [[[s, a], ...], ...]}
//! ```
//! `true_weights` and `demonstrations` are optional. A pair (s, a) with no transition row is
//! unavailable. Layers: [`parse`] turns text into a checked [`MdpFile`]; [`read_file`] reads a
//! file within a budget, its errors naming the file.
//!
//! Sizes are checked before they allocate. The text is parsed only when its parse fits the
//! [`MemoryBudget`] ([`check_text_len`]); the declared `n_states`, `n_actions` and feature
//! dimension must fit in the file's own length (every feature entry takes at least two bytes
//! of text); every row is checked against them before the `[S, A, d]` table exists; and the
//! tables that building and solving the MDP take (`solve_bytes`) must fit the budget.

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

/// The most memory reading and solving an MDP file may take (the CLI's `--max-memory`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryBudget {
    /// Bytes; default [`MemoryBudget::DEFAULT_BYTES`] (4 GiB).
    pub max_bytes: u64,
}

impl MemoryBudget {
    /// 4 GiB: an MDP of a few million state-action pairs, well inside a laptop's memory.
    pub const DEFAULT_BYTES: u64 = 4 << 30;
}

impl Default for MemoryBudget {
    fn default() -> Self {
        MemoryBudget {
            max_bytes: Self::DEFAULT_BYTES,
        }
    }
}

/// Parsing holds at most this many bytes per byte of text: serde's nested vectors cost up to
/// 24 bytes for the four bytes of a one-feature entry `[0],` (a 24-byte vector header with
/// doubling slack and a 32-byte heap block); measured 11x for a whole solve of a one-feature
/// file.
pub const PARSE_BYTES_PER_TEXT_BYTE: u64 = 24;

/// A byte count, printed in binary units with the exact count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bytes(pub u128);

impl std::fmt::Display for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
        let mut x = self.0 as f64;
        let mut unit = None;
        for u in UNITS {
            if x < 1024.0 {
                break;
            }
            x /= 1024.0;
            unit = Some(u);
        }
        match unit {
            Some(u) => write!(f, "{x:.1} {u} ({} bytes)", self.0),
            None => write!(f, "{} bytes", self.0),
        }
    }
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
    #[error(
        "the file is {text}; parsing it may take up to {needed}, above the memory budget of \
         {max} (raise --max-memory)"
    )]
    TextOverBudget {
        text: Bytes,
        needed: Bytes,
        max: Bytes,
    },
    #[error(
        "{field} = {value} cannot be right: the features and start entries it implies take at \
         least {min_bytes} bytes of text, the file has {file_bytes}"
    )]
    TooShort {
        field: &'static str,
        value: usize,
        min_bytes: u128,
        file_bytes: usize,
    },
    #[error(
        "n_states = {n_states}, n_actions = {n_actions}, {n_features} features and \
         {n_transitions} transitions (longest row {longest_row}) need about {needed} to build \
         and solve, most of it for {largest}; above the memory budget of {max} (raise \
         --max-memory)"
    )]
    OverBudget {
        n_states: usize,
        n_actions: usize,
        n_features: usize,
        n_transitions: usize,
        longest_row: usize,
        largest: &'static str,
        needed: Bytes,
        max: Bytes,
    },
    #[error(transparent)]
    Mdp(#[from] MdpError),
}

/// Parse and check an MDP file's text within the default [`MemoryBudget`].
pub fn parse(text: &str) -> Result<MdpFile, MdpJsonError> {
    parse_with_budget(text, MemoryBudget::default())
}

/// Parse and check an MDP file's text; every size is checked before it allocates (module
/// docs).
pub fn parse_with_budget(text: &str, budget: MemoryBudget) -> Result<MdpFile, MdpJsonError> {
    check_text_len(text.len() as u64, budget)?;
    let raw: MdpJson = serde_json::from_str(text)?;
    check_fits_text(&raw, text.len())?;
    from_json_with_budget(raw, budget)
}

/// Why an MDP file could not be read: its path and the cause.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{path}: cannot read")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: bad MDP file")]
    Bad {
        path: String,
        #[source]
        source: MdpJsonError,
    },
}

/// Read and check the MDP file at `path`: its length against `budget` before reading it, then
/// [`parse_with_budget`]. Errors name the file.
pub fn read_file(path: &std::path::Path, budget: MemoryBudget) -> Result<MdpFile, ReadError> {
    let name = || path.display().to_string();
    let io = |source| ReadError::Io {
        path: name(),
        source,
    };
    let bad = |source| ReadError::Bad {
        path: name(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    check_text_len(len, budget).map_err(bad)?;
    let text = std::fs::read_to_string(path).map_err(io)?;
    parse_with_budget(&text, budget).map_err(bad)
}

/// Whether a text of `len` bytes may be parsed within `budget` (callers check a file's length
/// with it before reading the file).
pub fn check_text_len(len: u64, budget: MemoryBudget) -> Result<(), MdpJsonError> {
    let needed = u128::from(len) * u128::from(PARSE_BYTES_PER_TEXT_BYTE);
    if needed > u128::from(budget.max_bytes) {
        return Err(MdpJsonError::TextOverBudget {
            text: Bytes(u128::from(len)),
            needed: Bytes(needed),
            max: Bytes(u128::from(budget.max_bytes)),
        });
    }
    Ok(())
}

/// The fewest bytes of text that hold `features` for `n_states x n_actions` pairs of `d`
/// entries and a `start` of `n_states`: every number takes a digit and a separator or
/// bracket, every pair's and state's list two brackets.
fn min_text_bytes(n_states: usize, n_actions: usize, d: usize) -> u128 {
    let (s, a, d) = (n_states as u128, n_actions as u128, d as u128);
    s.saturating_mul(a)
        .saturating_mul(d.saturating_mul(2).saturating_add(2))
        .saturating_add(s.saturating_mul(4))
}

/// The declared sizes fit in the text they came from, checked field by field so the error
/// names the one that does not.
fn check_fits_text(raw: &MdpJson, file_bytes: usize) -> Result<(), MdpJsonError> {
    let d = raw
        .features
        .first()
        .and_then(|r| r.first())
        .map_or(1, |phi| phi.len().max(1));
    let checks = [
        ("n_states", raw.n_states, min_text_bytes(raw.n_states, 1, 1)),
        (
            "n_actions",
            raw.n_actions,
            min_text_bytes(raw.n_states, raw.n_actions, 1),
        ),
        (
            "the feature dimension (features[0][0])",
            d,
            min_text_bytes(raw.n_states, raw.n_actions, d),
        ),
    ];
    for (field, value, min_bytes) in checks {
        if min_bytes > file_bytes as u128 {
            return Err(MdpJsonError::TooShort {
                field,
                value,
                min_bytes,
                file_bytes,
            });
        }
    }
    Ok(())
}

/// Bytes per state-action pair of the tables building and solving take: the CSR row starts,
/// the solver's Q, policy, reward and mask tables and their transposes, the deterministic
/// next state or the transitions along P_pi's diagonals (at most 16 per pair), the printed
/// policy (as numbers and as text).
const BYTES_PER_PAIR: u128 = 8 * 40;
/// Bytes per transition entry: the parsed tuple, the sorted CSR arrays, the pattern, its
/// transpose and slots, the policy matrix values.
const BYTES_PER_TRANSITION: u128 = 8 * 14;
/// Bytes per feature entry: the parsed lists, the `[S, A, d]` table and its copy.
const BYTES_PER_FEATURE: u128 = 8 * 4;
/// Bytes per state and feature: state-only features, feature-expectation work arrays.
const BYTES_PER_STATE_FEATURE: u128 = 8 * 6;
/// Bytes per state: value, residual and sums vectors, start, pattern starts and the slots of
/// P_pi's diagonals (at most 16 per state).
const BYTES_PER_STATE: u128 = 8 * 64;
/// Bytes per padded slot when the rows are padded to the longest (`[A * width * S]` next
/// states and probabilities).
const BYTES_PER_PADDED_SLOT: u128 = 16;

/// An upper estimate of the memory building an MDP of these sizes and solving it take, and
/// which part dominates.
fn solve_bytes(
    n_states: usize,
    n_actions: usize,
    n_features: usize,
    n_transitions: usize,
    longest_row: usize,
) -> (u128, &'static str) {
    let (s, a, d) = (n_states as u128, n_actions as u128, n_features as u128);
    let pairs = s.saturating_mul(a);
    let parts = [
        (
            pairs.saturating_mul(d).saturating_mul(BYTES_PER_FEATURE),
            "the features [S][A][d]",
        ),
        (
            pairs.saturating_mul(BYTES_PER_PAIR),
            "the state-action tables [S][A]",
        ),
        (
            (n_transitions as u128).saturating_mul(BYTES_PER_TRANSITION),
            "the transitions",
        ),
        (
            s.saturating_mul(d).saturating_mul(BYTES_PER_STATE_FEATURE),
            "the state features [S][d]",
        ),
        (s.saturating_mul(BYTES_PER_STATE), "the state vectors [S]"),
        (
            pairs
                .saturating_mul(longest_row as u128)
                .saturating_mul(BYTES_PER_PADDED_SLOT),
            "the transition rows padded to the longest [S][A][longest row]",
        ),
    ];
    let total = parts
        .iter()
        .fold(0u128, |acc, (b, _)| acc.saturating_add(*b));
    let largest = parts
        .iter()
        .max_by_key(|(b, _)| *b)
        .map_or("the features [S][A][d]", |(_, name)| name);
    (total, largest)
}

/// The most transition entries any one `(s, a)` pair has (repeats counted).
fn longest_row(transitions: &[(usize, usize, usize, f64)]) -> usize {
    let mut pairs: Vec<(usize, usize)> = transitions.iter().map(|t| (t.0, t.1)).collect();
    pairs.sort_unstable();
    pairs
        .chunk_by(|x, y| x == y)
        .map(<[(usize, usize)]>::len)
        .max()
        .unwrap_or(0)
}

/// Check and build a parsed document: every row's length before the `[S, A, d]` table is
/// allocated, the tables against `budget` before they are.
pub fn from_json_with_budget(raw: MdpJson, budget: MemoryBudget) -> Result<MdpFile, MdpJsonError> {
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
    let longest = longest_row(&raw.transitions);
    let (needed, largest) = solve_bytes(
        raw.n_states,
        raw.n_actions,
        d,
        raw.transitions.len(),
        longest,
    );
    if needed > u128::from(budget.max_bytes) {
        return Err(MdpJsonError::OverBudget {
            n_states: raw.n_states,
            n_actions: raw.n_actions,
            n_features: d,
            n_transitions: raw.transitions.len(),
            longest_row: longest,
            largest,
            needed: Bytes(needed),
            max: Bytes(u128::from(budget.max_bytes)),
        });
    }
    // Every row has been checked: the table holds exactly the parsed entries.
    let mut features = Array3::zeros((raw.n_states, raw.n_actions, d));
    for (s, row) in raw.features.iter().enumerate() {
        for (a, phi) in row.iter().enumerate() {
            for (k, &x) in phi.iter().enumerate() {
                features[[s, a, k]] = x;
            }
        }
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
