//! Experiment specs: one TOML file describes an experiment or a sweep over the choices the
//! paper leaves open. Top-level keys set the run (seeds, seed, strategies) and any choice as a
//! single value; `[axes]` lists values per choice, and the sweep runs their Cartesian product
//! (the *cells*), in the fixed axis order of [`AXES`], the first axis varying slowest.
//!
//! ```toml
//! seeds = 50
//! seed = 0                           # and tol (soft VI tolerance), as the flags
//! strategies = ["random", "r-cirl", "p-cirl", "anti-r", "batch", "spirl-0.01"]
//! learner_start = "minibatch"        # a choice as a single value
//! [axes]
//! env = ["hanoi", "grid3"]
//! expert = ["hard", "soft"]
//! optimizer = ["sgd", "adam"]
//! ```
//!
//! Every choice (the axis names of [`AXES`]) takes the values its [`Axis::parse`] accepts:
//! `env` grid1 | grid2 | grid3 | hanoi | "path/to/mdp.json" (an MDP JSON file, relative to the
//! spec's directory); `learner_start` minibatch | global; `normalise` none |
//! discount; `error_scale` a number > 0; `expert` hard | soft; `features` rbf16 | onehot |
//! blocks16; `w_star_scale` a number > 0 (||w*||_1); `w0_range` a number a > 0 (w0 ~
//! U[-a, a]^d); `horizon` an integer or "inf"; `demos` "standard" | "lattice-K" | "random-K"
//! (K demonstrations); `optimizer` "sgd" (eta = 1/t) | "sgd-C" (eta = C/t) | "adagrad" |
//! "adagrad-ETA" | "adam" | "adam-ETA"; `suboptimal` and `slip` probabilities in [0, 1];
//! `mc_rollouts` a positive integer or "exact". Unknown keys, bad values and empty axes are
//! errors naming the file, the key and the line, before any work.
//!
//! `[[also]]` tables add more products of their own axes (over the same top-level values), for
//! choices that apply to some cells only, e.g. `features` on the gridworlds:
//!
//! ```toml
//! [[also]]
//! env = ["grid1"]
//! features = ["onehot"]
//! ```
//!
//! Every cell is then named by every axis swept anywhere (a block that does not sweep one
//! shows its top-level value or the default); a cell made twice is an error.

use std::path::Path;

use anyhow::{Context, bail};
use serde::Deserialize;

use ilirl_core::env::{Choices, DemoStarts, EnvName};
use ilirl_core::irl::{Horizon, Optimizer};
use ilirl_core::mdp::grid::Features;
use ilirl_core::teach::{Expert, LearnerStart, Normalise, Strategy};

/// The choices, in the order cells are enumerated (the first varies slowest).
pub const AXES: [&str; 14] = [
    "env",
    "learner_start",
    "normalise",
    "expert",
    "optimizer",
    "features",
    "w_star_scale",
    "w0_range",
    "horizon",
    "demos",
    "error_scale",
    "suboptimal",
    "slip",
    "mc_rollouts",
];

/// Default adaptive step sizes (the spec can give others: "adam-0.1").
pub const ADAM_ETA: f64 = 0.05;
pub const ADAGRAD_ETA: f64 = 0.5;

/// One cell's settings: every choice, defaults = the paper run's.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// grid1, grid2, grid3, hanoi or an MDP JSON file's path ([`read`] resolves a relative
    /// path against the spec's directory).
    pub env: String,
    pub learner_start: LearnerStart,
    pub normalise: Normalise,
    pub error_scale: f64,
    pub optimizer: Optimizer,
    pub choices: Choices,
    pub w0_range: f64,
    pub suboptimal: f64,
    pub slip: f64,
    pub mc_rollouts: Option<usize>,
    /// `(axis, value)` of every swept axis, in [`AXES`] order: the cell's name.
    pub labels: Vec<(String, String)>,
}

impl Default for Cell {
    fn default() -> Self {
        Cell {
            env: EnvName::Grid1.name().to_string(),
            learner_start: LearnerStart::default(),
            normalise: Normalise::default(),
            error_scale: 1.0,
            optimizer: Optimizer::InverseT,
            choices: Choices::default(),
            w0_range: 1.0,
            suboptimal: 0.0,
            slip: 0.0,
            mc_rollouts: None,
            labels: Vec::new(),
        }
    }
}

impl Cell {
    /// The environment as the spec wrote it (an MDP file's path before it is resolved).
    pub fn env_label(&self) -> &str {
        self.labels
            .iter()
            .find(|(a, _)| a == "env")
            .map_or(self.env.as_str(), |(_, v)| v.as_str())
    }

    /// `env=hanoi expert=soft` (the swept axes only).
    pub fn name(&self) -> String {
        self.labels
            .iter()
            .map(|(a, v)| format!("{a}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// One value of one axis, parsed.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    /// A built-in environment's name or an MDP JSON file's path.
    Env(String),
    LearnerStart(LearnerStart),
    Normalise(Normalise),
    ErrorScale(f64),
    Expert(Expert),
    Features(Features),
    WStarScale(f64),
    W0Range(f64),
    Horizon(Horizon),
    Demos(DemoStarts),
    Optimizer(Optimizer),
    Suboptimal(f64),
    Slip(f64),
    McRollouts(Option<usize>),
}

fn positive(v: &toml::Value, what: &str) -> Result<f64, String> {
    let x = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        other => return Err(format!("expected a number ({what}), got {other}")),
    };
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("expected a finite number > 0 ({what}), got {x}"))
    }
}

fn probability(v: &toml::Value) -> Result<f64, String> {
    let x = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        other => return Err(format!("expected a probability in [0, 1], got {other}")),
    };
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!("expected a probability in [0, 1], got {x}"))
    }
}

fn text<'v>(v: &'v toml::Value, expected: &str) -> Result<&'v str, String> {
    v.as_str()
        .ok_or_else(|| format!("expected a string ({expected}), got {v}"))
}

/// `name-X` with X a positive number, or `name` alone (then `None`).
fn suffixed(s: &str, name: &str) -> Option<Result<Option<f64>, String>> {
    if s == name {
        return Some(Ok(None));
    }
    let rest = s.strip_prefix(name)?.strip_prefix('-')?;
    Some(match rest.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(Some(x)),
        _ => Err(format!("{s:?}: the number after {name}- must be > 0")),
    })
}

impl Axis {
    /// Parse one value of axis `axis`.
    pub fn parse(axis: &str, v: &toml::Value) -> Result<Axis, String> {
        Ok(match axis {
            "env" => {
                let s = text(v, "grid1, grid2, grid3, hanoi or an MDP file.json")?;
                if !crate::experiment::run::is_mdp_file(s) {
                    EnvName::parse(s).map_err(|_| {
                        format!(
                            "{s:?}: expected grid1, grid2, grid3, hanoi or the path of an MDP \
                             JSON file (ending in .json)"
                        )
                    })?;
                }
                Axis::Env(s.to_string())
            }
            "learner_start" => {
                let s = text(v, "minibatch or global")?;
                Axis::LearnerStart(
                    LearnerStart::parse(s)
                        .ok_or_else(|| format!("{s:?}: expected minibatch or global"))?,
                )
            }
            "normalise" => {
                let s = text(v, "none or discount")?;
                Axis::Normalise(
                    Normalise::parse(s)
                        .ok_or_else(|| format!("{s:?}: expected none or discount"))?,
                )
            }
            "error_scale" => Axis::ErrorScale(positive(v, "a factor on the reported errors")?),
            "expert" => {
                let s = text(v, "hard or soft")?;
                Axis::Expert(
                    Expert::parse(s).ok_or_else(|| format!("{s:?}: expected hard or soft"))?,
                )
            }
            "features" => {
                let s = text(v, "rbf16, onehot or blocks16")?;
                Axis::Features(
                    Features::parse(s)
                        .ok_or_else(|| format!("{s:?}: expected rbf16, onehot or blocks16"))?,
                )
            }
            "w_star_scale" => Axis::WStarScale(positive(v, "||w*||_1")?),
            "w0_range" => Axis::W0Range(positive(v, "w0 ~ U[-a, a]^d")?),
            "horizon" => Axis::Horizon(match v {
                toml::Value::Integer(h) if *h >= 1 => Horizon::Finite(*h as usize),
                toml::Value::String(s) if s == "inf" => Horizon::Infinite,
                other => return Err(format!("expected an integer >= 1 or \"inf\", got {other}")),
            }),
            "demos" => {
                let s = text(v, "standard, lattice-K or random-K")?;
                let count = |rest: &str| {
                    rest.parse::<usize>()
                        .ok()
                        .filter(|&k| k >= 1)
                        .ok_or_else(|| format!("{s:?}: K must be an integer >= 1"))
                };
                Axis::Demos(if s == "standard" {
                    DemoStarts::Standard
                } else if let Some(k) = s.strip_prefix("lattice-") {
                    DemoStarts::Lattice { count: count(k)? }
                } else if let Some(k) = s.strip_prefix("random-") {
                    DemoStarts::Random { count: count(k)? }
                } else {
                    return Err(format!("{s:?}: expected standard, lattice-K or random-K"));
                })
            }
            "optimizer" => {
                let s = text(v, "sgd, sgd-C, adagrad, adagrad-ETA, adam or adam-ETA")?;
                Axis::Optimizer(if let Some(c) = suffixed(s, "sgd") {
                    match c? {
                        None => Optimizer::InverseT,
                        Some(c) => Optimizer::Sgd { c },
                    }
                } else if let Some(eta) = suffixed(s, "adagrad") {
                    Optimizer::adagrad(eta?.unwrap_or(ADAGRAD_ETA))
                } else if let Some(eta) = suffixed(s, "adam") {
                    Optimizer::adam(eta?.unwrap_or(ADAM_ETA))
                } else {
                    return Err(format!(
                        "{s:?}: expected sgd, sgd-C, adagrad, adagrad-ETA, adam or adam-ETA"
                    ));
                })
            }
            "suboptimal" => Axis::Suboptimal(probability(v)?),
            "slip" => Axis::Slip(probability(v)?),
            "mc_rollouts" => Axis::McRollouts(match v {
                toml::Value::Integer(n) if *n >= 1 => Some(*n as usize),
                toml::Value::String(s) if s == "exact" => None,
                other => {
                    return Err(format!(
                        "expected an integer >= 1 or \"exact\", got {other}"
                    ));
                }
            }),
            other => return Err(format!("unknown axis {other:?}; the axes are {AXES:?}")),
        })
    }

    fn apply(&self, cell: &mut Cell) {
        match *self {
            Axis::Env(ref e) => cell.env = e.clone(),
            Axis::LearnerStart(s) => cell.learner_start = s,
            Axis::Normalise(n) => cell.normalise = n,
            Axis::ErrorScale(x) => cell.error_scale = x,
            Axis::Expert(e) => cell.choices.expert = e,
            Axis::Features(f) => cell.choices.features = f,
            Axis::WStarScale(x) => cell.choices.w_star_scale = Some(x),
            Axis::W0Range(a) => cell.w0_range = a,
            Axis::Horizon(h) => cell.choices.horizon = Some(h),
            Axis::Demos(d) => cell.choices.demos = d,
            Axis::Optimizer(o) => cell.optimizer = o,
            Axis::Suboptimal(p) => cell.suboptimal = p,
            Axis::Slip(p) => cell.slip = p,
            Axis::McRollouts(n) => cell.mc_rollouts = n,
        }
    }
}

/// A parsed spec: the run and its cells.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    pub seeds: usize,
    pub seed: u64,
    /// Soft value iteration tolerance (`tol`, default the experiments' 1e-7).
    pub tol: f64,
    pub strategies: Vec<String>,
    /// The swept axes with their values' labels, in [`AXES`] order.
    pub axes: Vec<(String, Vec<String>)>,
    /// The choices set as single values at the top, in [`AXES`] order.
    pub set: Vec<(String, toml::Value)>,
    pub cells: Vec<Cell>,
}

/// Single choices as spec text (`normalise = "discount"`, one per line): how parts and
/// experiment settings carry them ([`parse`] and [`SweepSpec::single_cell`] read it back).
pub fn choices_text(set: &[(String, toml::Value)]) -> String {
    set.iter().map(|(a, v)| format!("{a} = {v}\n")).collect()
}

impl SweepSpec {
    /// The one cell of a spec with no axes (single choices, e.g. [`choices_text`]'s), or
    /// `None` when it sweeps.
    pub fn single_cell(&self) -> Option<&Cell> {
        match self.cells.as_slice() {
            [cell] if self.axes.is_empty() => Some(cell),
            _ => None,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    seeds: Option<toml::Spanned<i64>>,
    seed: Option<toml::Spanned<i64>>,
    tol: Option<toml::Spanned<f64>>,
    strategies: Option<toml::Spanned<Vec<toml::Spanned<String>>>>,
    env: Option<toml::Spanned<toml::Value>>,
    learner_start: Option<toml::Spanned<toml::Value>>,
    normalise: Option<toml::Spanned<toml::Value>>,
    error_scale: Option<toml::Spanned<toml::Value>>,
    expert: Option<toml::Spanned<toml::Value>>,
    features: Option<toml::Spanned<toml::Value>>,
    w_star_scale: Option<toml::Spanned<toml::Value>>,
    w0_range: Option<toml::Spanned<toml::Value>>,
    horizon: Option<toml::Spanned<toml::Value>>,
    demos: Option<toml::Spanned<toml::Value>>,
    optimizer: Option<toml::Spanned<toml::Value>>,
    suboptimal: Option<toml::Spanned<toml::Value>>,
    slip: Option<toml::Spanned<toml::Value>>,
    mc_rollouts: Option<toml::Spanned<toml::Value>>,
    axes: Option<toml::Table>,
    also: Option<Vec<toml::Table>>,
}

impl RawSpec {
    fn single(&self, axis: &str) -> Option<&toml::Spanned<toml::Value>> {
        match axis {
            "env" => self.env.as_ref(),
            "learner_start" => self.learner_start.as_ref(),
            "normalise" => self.normalise.as_ref(),
            "error_scale" => self.error_scale.as_ref(),
            "expert" => self.expert.as_ref(),
            "features" => self.features.as_ref(),
            "w_star_scale" => self.w_star_scale.as_ref(),
            "w0_range" => self.w0_range.as_ref(),
            "horizon" => self.horizon.as_ref(),
            "demos" => self.demos.as_ref(),
            "optimizer" => self.optimizer.as_ref(),
            "suboptimal" => self.suboptimal.as_ref(),
            "slip" => self.slip.as_ref(),
            "mc_rollouts" => self.mc_rollouts.as_ref(),
            _ => None,
        }
    }
}

/// The 1-based line of byte `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()
        .iter()
        .take(offset)
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The label a value is shown with in tables: a string as it is, a number as written.
fn label(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Read and check the spec at `path`.
pub fn read(path: &Path) -> anyhow::Result<SweepSpec> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read spec {}", path.display()))?;
    let mut spec = parse(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    // An MDP file's relative path is relative to the spec, so specs travel with their files.
    let dir = path.parent().unwrap_or(Path::new(""));
    for cell in &mut spec.cells {
        if crate::experiment::run::is_mdp_file(&cell.env) && Path::new(&cell.env).is_relative() {
            cell.env = dir.join(&cell.env).display().to_string();
        }
    }
    Ok(spec)
}

/// Parse and check a spec's text; errors name the key and the line.
pub fn parse(text: &str) -> Result<SweepSpec, String> {
    let raw: RawSpec = toml::from_str(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| format!("line {}: ", line_of(text, s.start)))
            .unwrap_or_default();
        format!("{at}{}", e.message())
    })?;
    let at = |span: std::ops::Range<usize>| line_of(text, span.start);
    let seeds = match &raw.seeds {
        None => 50,
        Some(s) if *s.get_ref() >= 1 => *s.get_ref() as usize,
        Some(s) => {
            return Err(format!(
                "line {}: seeds = {}: expected an integer >= 1",
                at(s.span()),
                s.get_ref()
            ));
        }
    };
    let tol = match &raw.tol {
        None => crate::experiment::run::DEFAULT_TOL,
        Some(t) if t.get_ref().is_finite() && *t.get_ref() > 0.0 => *t.get_ref(),
        Some(t) => {
            return Err(format!(
                "line {}: tol = {}: expected a finite number > 0",
                at(t.span()),
                t.get_ref()
            ));
        }
    };
    let seed = match &raw.seed {
        None => 0,
        Some(s) if *s.get_ref() >= 0 => *s.get_ref() as u64,
        Some(s) => {
            return Err(format!(
                "line {}: seed = {}: expected an integer >= 0",
                at(s.span()),
                s.get_ref()
            ));
        }
    };
    let strategies: Vec<String> = match &raw.strategies {
        None => crate::experiment::paper::CIRL_STRATEGIES
            .iter()
            .chain(&crate::experiment::paper::SPIRL_STRATEGIES)
            .map(|s| s.to_string())
            .collect(),
        Some(list) => {
            if list.get_ref().is_empty() {
                return Err(format!(
                    "line {}: strategies: the list is empty",
                    at(list.span())
                ));
            }
            for s in list.get_ref() {
                Strategy::parse(s.get_ref())
                    .map_err(|e| format!("line {}: strategies: {e}", at(s.span())))?;
            }
            list.get_ref().iter().map(|s| s.get_ref().clone()).collect()
        }
    };
    let mut base = Cell::default();
    for axis in AXES {
        if let Some(v) = raw.single(axis) {
            let parsed = Axis::parse(axis, v.get_ref())
                .map_err(|e| format!("line {}: {axis}: {e}", at(v.span())))?;
            parsed.apply(&mut base);
        }
    }
    let mut blocks: Vec<(toml::Table, &str, usize)> = Vec::new();
    if let Some(t) = &raw.axes {
        let offset = text.find("[axes]").unwrap_or(0);
        blocks.push((t.clone(), "[axes]", offset));
    }
    // Each [[also]] block's keys are looked up from its own header on.
    let mut from = 0;
    for t in raw.also.iter().flatten() {
        let offset = text[from..].find("[[also]]").map_or(from, |k| from + k);
        from = offset + 1;
        blocks.push((t.clone(), "[[also]]", offset));
    }
    if blocks.is_empty() {
        blocks.push((toml::Table::new(), "[axes]", 0));
    }
    let mut block_cells: Vec<(Swept, Vec<Cell>)> = Vec::new();
    for (table, section, offset) in &blocks {
        block_cells.push(product(text, &raw, &base, table, section, *offset)?);
    }
    // The axes swept anywhere, in AXES order, each with its values in order of appearance.
    let mut axes: Vec<(String, Vec<String>)> = Vec::new();
    for axis in AXES {
        let mut values: Vec<String> = Vec::new();
        for (swept, _) in &block_cells {
            for (_, vs) in swept.iter().filter(|(a, _)| a == axis) {
                for (_, l) in vs {
                    if !values.contains(l) {
                        values.push(l.clone());
                    }
                }
            }
        }
        if !values.is_empty() {
            axes.push((axis.to_string(), values));
        }
    }
    let mut cells: Vec<Cell> = Vec::new();
    for (_, block) in block_cells {
        for mut c in block {
            // Name every cell by every swept axis; a block that does not sweep one shows the
            // value it has (the top-level one, or the default).
            c.labels = axes
                .iter()
                .map(|(a, _)| {
                    let v = c
                        .labels
                        .iter()
                        .find(|(x, _)| x == a)
                        .map_or_else(|| base_label(&raw, a), |(_, v)| v.clone());
                    (a.clone(), v)
                })
                .collect();
            if let Some(twin) = cells.iter().find(|x| x.labels == c.labels) {
                return Err(format!(
                    "the cell {} is made twice (by [axes] and an [[also]] block, or two blocks); \
                     sweep it once",
                    twin.name()
                ));
            }
            cells.push(c);
        }
    }
    const MAX_CELLS: usize = 10_000;
    if cells.len() > MAX_CELLS {
        return Err(format!(
            "the axes make {} cells, more than {MAX_CELLS}; sweep fewer values",
            cells.len()
        ));
    }
    let set = AXES
        .iter()
        .filter_map(|a| raw.single(a).map(|v| (a.to_string(), v.get_ref().clone())))
        .collect();
    Ok(SweepSpec {
        seeds,
        seed,
        tol,
        strategies,
        axes,
        set,
        cells,
    })
}

/// The label of a choice a block does not sweep: the top-level value as written, else the
/// default's name.
fn base_label(raw: &RawSpec, axis: &str) -> String {
    match raw.single(axis) {
        Some(v) => label(v.get_ref()),
        None => default_label(axis).to_string(),
    }
}

/// How a default choice is shown in cell names.
pub fn default_label(axis: &str) -> &'static str {
    match axis {
        "env" => "grid1",
        "learner_start" => "minibatch",
        "normalise" => "none",
        "expert" => "hard",
        "optimizer" => "sgd",
        "features" => "rbf16",
        "w_star_scale" | "horizon" => "default",
        "w0_range" | "error_scale" => "1",
        "demos" => "standard",
        "suboptimal" | "slip" => "0",
        "mc_rollouts" => "exact",
        _ => "?",
    }
}

type Swept = Vec<(String, Vec<(Axis, String)>)>;

/// One block's axes (`[axes]` or an `[[also]]` table starting at byte `offset` of `text`)
/// parsed, and the Cartesian product of their values applied to `base`, in [`AXES`] order.
fn product(
    text: &str,
    raw: &RawSpec,
    base: &Cell,
    table: &toml::Table,
    section: &str,
    offset: usize,
) -> Result<(Swept, Vec<Cell>), String> {
    // Axis values with their lines: the table's values carry no spans, so find each key's
    // line in the text from the block's header on.
    let key_line = |key: &str| {
        text[offset..]
            .lines()
            .position(|l| {
                l.trim_start()
                    .strip_prefix(key)
                    .is_some_and(|r| r.trim_start().starts_with('='))
            })
            .map_or(line_of(text, offset), |k| line_of(text, offset) + k)
    };
    for key in table.keys() {
        if !AXES.contains(&key.as_str()) {
            return Err(format!(
                "line {}: {section} {key}: unknown axis; the axes are {}",
                key_line(key),
                AXES.join(", ")
            ));
        }
        if raw.single(key).is_some() {
            return Err(format!(
                "line {}: {section} {key}: also set as a single value at the top; keep one",
                key_line(key)
            ));
        }
    }
    let mut swept: Swept = Vec::new();
    for axis in AXES {
        let Some(v) = table.get(axis) else { continue };
        let line = key_line(axis);
        let values = v
            .as_array()
            .ok_or_else(|| format!("line {line}: {section} {axis}: expected a list of values"))?;
        if values.is_empty() {
            return Err(format!("line {line}: {section} {axis}: the list is empty"));
        }
        let mut parsed = Vec::new();
        for value in values {
            let a = Axis::parse(axis, value)
                .map_err(|e| format!("line {line}: {section} {axis}: {e}"))?;
            let l = label(value);
            if parsed.iter().any(|(_, other)| *other == l) {
                return Err(format!(
                    "line {line}: {section} {axis}: {l} is listed twice"
                ));
            }
            parsed.push((a, l));
        }
        swept.push((axis.to_string(), parsed));
    }
    let mut cells = vec![base.clone()];
    for (axis, values) in &swept {
        cells = cells
            .into_iter()
            .flat_map(|cell| {
                values.iter().map(move |(a, l)| {
                    let mut c = cell.clone();
                    a.apply(&mut c);
                    c.labels.push((axis.clone(), l.clone()));
                    c
                })
            })
            .collect();
    }
    Ok((swept, cells))
}

/// Read a spec for `ilirl sweep`, with `bail!` on an empty sweep.
pub fn read_sweep(path: &Path) -> anyhow::Result<SweepSpec> {
    let spec = read(path)?;
    if spec.cells.is_empty() {
        bail!("{}: the spec makes no cell", path.display());
    }
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spec_makes_the_product_of_its_axes_in_axis_order() {
        let spec = parse(
            "seeds = 3\nstrategies = [\"random\", \"r-cirl\"]\nlearner_start = \"global\"\n\
             [axes]\nexpert = [\"hard\", \"soft\"]\nenv = [\"hanoi\", \"grid1\"]\n\
             optimizer = [\"sgd\", \"adam-0.1\"]\n",
        )
        .unwrap();
        assert_eq!(spec.seeds, 3);
        assert_eq!(spec.cells.len(), 8);
        // env varies slowest, then expert, then optimizer.
        assert_eq!(spec.cells[0].name(), "env=hanoi expert=hard optimizer=sgd");
        assert_eq!(
            spec.cells[7].name(),
            "env=grid1 expert=soft optimizer=adam-0.1"
        );
        assert!(
            spec.cells
                .iter()
                .all(|c| c.learner_start == LearnerStart::Global)
        );
        assert_eq!(spec.cells[1].optimizer, Optimizer::adam(0.1));
    }

    #[test]
    fn also_blocks_add_cells_named_by_every_swept_axis() {
        let spec = parse(
            "seeds = 2\n[axes]\nenv = [\"grid1\", \"hanoi\"]\noptimizer = [\"sgd\", \"adam\"]\n\
             [[also]]\nenv = [\"grid1\"]\nfeatures = [\"onehot\"]\noptimizer = [\"sgd\", \"adam\"]\n",
        )
        .unwrap();
        assert_eq!(spec.cells.len(), 6);
        assert_eq!(
            spec.cells[0].name(),
            "env=grid1 optimizer=sgd features=rbf16"
        );
        assert_eq!(
            spec.cells[5].name(),
            "env=grid1 optimizer=adam features=onehot"
        );
        assert_eq!(spec.cells[5].choices.features, Features::OneHot);
        assert_eq!(spec.cells[5].optimizer, Optimizer::adam(ADAM_ETA));
        // The axes list every value swept anywhere (AXES order: env, optimizer, features).
        let names: Vec<&str> = spec.axes.iter().map(|(a, _)| a.as_str()).collect();
        assert_eq!(names, ["env", "optimizer", "features"]);
        assert_eq!(spec.axes[2].1, ["onehot"]);
        // A cell made twice is an error; an [[also]] key's line is its own.
        let e = parse("[axes]\nenv = [\"grid1\"]\n[[also]]\nenv = [\"grid1\"]\n").unwrap_err();
        assert!(e.contains("env=grid1") && e.contains("twice"), "{e}");
        let e = parse("[axes]\nenv = [\"grid1\"]\n[[also]]\nexpert = [\"mild\"]\n").unwrap_err();
        assert!(e.contains("line 4") && e.contains("[[also]] expert"), "{e}");
    }

    #[test]
    fn an_env_is_a_name_or_an_mdp_file() {
        let spec = parse("[axes]\nenv = [\"grid2\", \"my/mdp.json\"]\n").unwrap();
        assert_eq!(spec.cells[1].env, "my/mdp.json");
        assert_eq!(spec.cells[1].env_label(), "my/mdp.json");
        let e = parse("env = \"mdp.yaml\"\n").unwrap_err();
        assert!(e.contains("line 1") && e.contains(".json"), "{e}");
    }

    #[test]
    fn errors_name_the_key_and_the_line() {
        for (text, needles) in [
            ("seeds = 3\nbogus = 1\n", vec!["line 2", "bogus"]),
            ("seeds = 0\n", vec!["line 1", "seeds"]),
            ("[axes]\nenv = []\n", vec!["line 2", "env", "empty"]),
            (
                "[axes]\nenv = [\"grid9\"]\n",
                vec!["line 2", "env", "grid9"],
            ),
            (
                "seed = 1\n[axes]\noptimizer = [\"adamw\"]\n",
                vec!["line 3", "optimizer", "adamw"],
            ),
            (
                "[axes]\ncolour = [1]\n",
                vec!["line 2", "colour", "unknown axis"],
            ),
            (
                "strategies = [\"random\", \"greedy\"]\n",
                vec!["line 1", "strategies", "greedy"],
            ),
            ("horizon = 0\n", vec!["line 1", "horizon"]),
            ("seeds = 2\ntol = -1.0\n", vec!["line 2", "tol"]),
            ("[axes]\nslip = [0.1, 1.5]\n", vec!["line 2", "slip", "1.5"]),
            (
                "env = \"hanoi\"\n[axes]\nenv = [\"grid1\"]\n",
                vec!["line 3", "env", "keep one"],
            ),
        ] {
            let e = parse(text).unwrap_err();
            for n in needles {
                assert!(e.contains(n), "{text:?}: expected {n:?} in {e:?}");
            }
        }
    }
}
