//! The paper's environments by name, and the variants of its additional experiments
//! (suboptimal demonstrations, stochastic transitions).
//!
//! The choices the paper leaves open about a task are [`Choices`] (the features, the expert,
//! ||w*||_1, the horizon and the demonstrations' starts), given to [`build_task_with`]; their
//! defaults are this crate's readings, which [`build_task`] builds.

use rand::seq::index;

use crate::irl::occupancy::resolved_steps;
use crate::irl::{Horizon, IrlError, SoftVi};
use crate::mdp::grid::Features;
use crate::mdp::{Mdp, MdpError, Trajectory, grid, hanoi};
use crate::seed;
use crate::teach::{DemoPlan, Expert, Task};

/// Why an environment could not be named or built.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error("unknown environment {name:?}; expected grid1, grid2, grid3 or hanoi")]
    Unknown { name: String },
    #[error("the robot task is built from joint recordings (ilirl robot), not by name")]
    RobotByName,
    #[error(transparent)]
    Mdp(#[from] MdpError),
    #[error("building the {env} task")]
    Task {
        env: &'static str,
        #[source]
        source: IrlError,
    },
    #[error(
        "features = {features} is a gridworld choice; {env} has only its own (rbf16, the default)"
    )]
    Features {
        env: &'static str,
        features: &'static str,
    },
    #[error("w_star_scale = {value} is invalid: expected a finite number > 0 (||w*||_1)")]
    WStarScale { value: f64 },
    #[error(
        "w_star_scale = {scale} cannot rescale w*: ||w*||_1 = {l1}, expected a finite number > 0 \
         (are the true weights all zero, or not finite?)"
    )]
    WStarRescale { scale: f64, l1: f64 },
    #[error("{name} = {value} is invalid: expected a probability in [0, 1]")]
    Variant { name: &'static str, value: f64 },
    #[error(
        "horizon = {value} is invalid: expected 1 to {MAX_HORIZON} steps (or infinite: the \
         discounted sum to f64's resolution)"
    )]
    Horizon { value: usize },
    #[error("{0}")]
    Custom(String),
    #[error("demos = {layout} {count} is invalid on {env}: expected {expected}")]
    Demos {
        env: &'static str,
        layout: &'static str,
        count: usize,
        expected: String,
    },
}

/// One of the paper's environments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum EnvName {
    Grid1,
    Grid2,
    Grid3,
    Hanoi,
    /// The Panda experiment: its task comes from recordings (`robot_experiment`), not from a name.
    Robot,
    /// An MDP the caller gives ([`CustomMdp`], e.g. read from an MDP JSON file), built by
    /// [`build_custom_task`].
    Custom,
}

impl EnvName {
    pub const ALL: [EnvName; 4] = [
        EnvName::Grid1,
        EnvName::Grid2,
        EnvName::Grid3,
        EnvName::Hanoi,
    ];

    pub fn parse(name: &str) -> Result<EnvName, EnvError> {
        Ok(match name {
            "grid1" => EnvName::Grid1,
            "grid2" => EnvName::Grid2,
            "grid3" => EnvName::Grid3,
            "hanoi" => EnvName::Hanoi,
            _ => {
                return Err(EnvError::Unknown {
                    name: name.to_owned(),
                });
            }
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            EnvName::Grid1 => "grid1",
            EnvName::Grid2 => "grid2",
            EnvName::Grid3 => "grid3",
            EnvName::Hanoi => "hanoi",
            EnvName::Robot => "robot",
            EnvName::Custom => "custom",
        }
    }

    /// Human-readable label for tables.
    pub fn label(self) -> &'static str {
        match self {
            EnvName::Grid1 => "Grid 1",
            EnvName::Grid2 => "Grid 2",
            EnvName::Grid3 => "Grid 3",
            EnvName::Hanoi => "Hanoi",
            EnvName::Robot => "Robot (Panda, 40 GMM states)",
            EnvName::Custom => "Custom MDP",
        }
    }

    pub fn grid_map(self) -> Option<grid::GridMap> {
        match self {
            EnvName::Grid1 => Some(grid::GridMap::OneGoal),
            EnvName::Grid2 => Some(grid::GridMap::SeveralGoals),
            EnvName::Grid3 => Some(grid::GridMap::Dangerous),
            EnvName::Hanoi | EnvName::Robot | EnvName::Custom => None,
        }
    }
}

/// A variant of an environment's task.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Variant {
    /// Fraction of random actions in the demonstrations, in [0, 1].
    pub suboptimal: f64,
    /// Probability that a move is that of a random action, for teacher and learner, in [0, 1].
    pub slip: f64,
}

impl Variant {
    /// The variant, or an error naming the first of `suboptimal` and `slip` outside [0, 1]
    /// (or NaN).
    pub fn check(self) -> Result<Variant, EnvError> {
        for (name, value) in [("suboptimal", self.suboptimal), ("slip", self.slip)] {
            if !(0.0..=1.0).contains(&value) {
                return Err(EnvError::Variant { name, value });
            }
        }
        Ok(self)
    }

    pub fn label(&self) -> String {
        let mut parts = Vec::new();
        if self.suboptimal > 0.0 {
            parts.push(format!("{}% random actions", self.suboptimal * 100.0));
        }
        if self.slip > 0.0 {
            parts.push(format!("{}% random transitions", self.slip * 100.0));
        }
        if parts.is_empty() {
            "optimal demonstrations".into()
        } else {
            parts.join(", ")
        }
    }
}

/// Longest finite task horizon, in steps (every demonstration stores that many pairs; past
/// [`resolved_steps`], ~360 at gamma = 0.9, only the undiscounted log-probabilities still
/// change, so a longer horizon is [`Horizon::Infinite`]).
pub const MAX_HORIZON: usize = 10_000;

/// Where the demonstrations start, one demonstration per start. The default is
/// [`DemoStarts::Standard`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, PartialOrd, Ord, Hash)]
pub enum DemoStarts {
    /// This crate's pool: on the gridworlds the 100 cells (2i + 1, 2j + 1) of a 10x10 lattice
    /// ([`grid::demo_starts`]), on Hanoi all 81 states.
    #[default]
    Standard,
    /// A k x k lattice on the gridworlds, `count` = k^2 with 1 <= k <= 20: cell
    /// (floor((2i + 1) 20 / 2k), floor((2j + 1) 20 / 2k)), the centre of each (20/k)-cell
    /// block (k = 10 is [`DemoStarts::Standard`]'s lattice). On Hanoi the only lattice is
    /// all 81 states (`count` = 81).
    Lattice { count: usize },
    /// `count` distinct states drawn uniformly (1 to all the MDP's states: 400 cells, 81 Hanoi
    /// states), from the stream "demo-starts" of the task's seed, in state order.
    Random { count: usize },
}

impl DemoStarts {
    fn layout(self) -> &'static str {
        match self {
            DemoStarts::Standard => "standard",
            DemoStarts::Lattice { .. } => "lattice",
            DemoStarts::Random { .. } => "random",
        }
    }
}

/// The choices about a task the paper leaves open. [`Choices::default`] is [`build_task`]'s
/// task, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Choices {
    /// The gridworlds' features ([`Features`]), default rbf16; Hanoi takes only the default
    /// (its own one-hot states).
    pub features: Features,
    /// Who demonstrates, and whose mu the errors are measured against ([`Expert`]), default
    /// the hard-optimal policy.
    pub expert: Expert,
    /// ||w*||_1: w* is rescaled to it, a finite number > 0. Default `None`: the environment's
    /// own w* (||w*||_1 = 1 on every map in rbf16 and blocks16 and on Hanoi; onehot's w* is
    /// rbf16's reward per cell, ||w*||_1 = sum_s |r(s)|).
    pub w_star_scale: Option<f64>,
    /// Length of every demonstration and the horizon of the learner's and the expert's
    /// feature expectations: 1 to [`MAX_HORIZON`] steps, or [`Horizon::Infinite`], taken as
    /// [`resolved_steps`] (gamma) steps, past which a discounted sum of features at most 1
    /// changes by at most eps/2. Default `None`: the environment's (gridworlds 40, Hanoi 20).
    pub horizon: Option<Horizon>,
    /// The demonstrations' starts, default [`DemoStarts::Standard`]. The MDP's start
    /// distribution, from which the errors are measured, is uniform over them.
    pub demos: DemoStarts,
}

impl Choices {
    /// The choices, or an error naming the first impossible one for `env`.
    pub fn check(self, env: EnvName) -> Result<Choices, EnvError> {
        self.check_scalars(env)?;
        let grid = env.grid_map().is_some();
        let n_states = if grid {
            grid::SIZE * grid::SIZE
        } else {
            hanoi::N_STATES
        };
        let bad = |count: usize, expected: String| EnvError::Demos {
            env: env.name(),
            layout: self.demos.layout(),
            count,
            expected,
        };
        match self.demos {
            DemoStarts::Standard => {}
            DemoStarts::Lattice { count } if grid => {
                if lattice_side(count).is_none() {
                    return Err(bad(
                        count,
                        format!("k^2 starts, 1 <= k <= {} (1, 4, 9, ..., 400)", grid::SIZE),
                    ));
                }
            }
            DemoStarts::Lattice { count } => {
                if count != hanoi::N_STATES {
                    return Err(bad(count, format!("{} (all states)", hanoi::N_STATES)));
                }
            }
            DemoStarts::Random { count } => {
                if !(1..=n_states).contains(&count) {
                    return Err(bad(count, format!("1 to {n_states} distinct states")));
                }
            }
        }
        Ok(self)
    }

    /// The checks that do not depend on the environment's states: features other than the
    /// default only on a gridworld, `w_star_scale` finite and > 0, a finite horizon of 1 to
    /// [`MAX_HORIZON`] steps.
    fn check_scalars(&self, env: EnvName) -> Result<(), EnvError> {
        if env.grid_map().is_none() && self.features != Features::Rbf16 {
            return Err(EnvError::Features {
                env: env.name(),
                features: self.features.name(),
            });
        }
        if let Some(value) = self.w_star_scale
            && !(value.is_finite() && value > 0.0)
        {
            return Err(EnvError::WStarScale { value });
        }
        if let Some(Horizon::Finite(value)) = self.horizon {
            check_horizon(value)?;
        }
        Ok(())
    }
}

/// A finite horizon of 1 to [`MAX_HORIZON`] steps.
fn check_horizon(value: usize) -> Result<usize, EnvError> {
    if (1..=MAX_HORIZON).contains(&value) {
        Ok(value)
    } else {
        Err(EnvError::Horizon { value })
    }
}

/// w* rescaled to ||w*||_1 = `scale` (w* as it is for `None`): each weight x / ||w*||_1 *
/// `scale`. An ||w*||_1 of 0, or a rescaled weight that is not finite, is an error.
fn rescale_w_star(w_star: Vec<f64>, scale: Option<f64>) -> Result<Vec<f64>, EnvError> {
    let Some(scale) = scale else {
        return Ok(w_star);
    };
    let l1: f64 = w_star.iter().map(|x| x.abs()).sum();
    let rescaled: Vec<f64> = w_star.iter().map(|x| x / l1 * scale).collect();
    if l1 == 0.0 || rescaled.iter().any(|x| !x.is_finite()) {
        return Err(EnvError::WStarRescale { scale, l1 });
    }
    Ok(rescaled)
}

/// k with k^2 = `count` and 1 <= k <= 20.
fn lattice_side(count: usize) -> Option<usize> {
    (1..=grid::SIZE).find(|k| k * k == count)
}

/// The k x k lattice of [`DemoStarts::Lattice`] on the gridworld, row-major.
pub fn grid_lattice(k: usize) -> Vec<usize> {
    let at = |i: usize| ((2 * i + 1) * grid::SIZE) / (2 * k);
    let mut out = Vec::with_capacity(k * k);
    for i in 0..k {
        for j in 0..k {
            out.push(grid::state_of(at(i), at(j)));
        }
    }
    out
}

/// Build the task of `env` in `variant`. The demonstrations are drawn from the stream "demos"
/// of `seed` (they are deterministic unless the variant adds randomness). This is
/// [`build_task_with`] at [`Choices::default`].
pub fn build_task(
    env: EnvName,
    variant: Variant,
    soft_vi: SoftVi,
    seed: u64,
) -> Result<Task, EnvError> {
    build_task_with(env, variant, &Choices::default(), soft_vi, seed)
}

/// Build the task of `env` in `variant` with `choices` (both checked first, [`Variant::check`]
/// and [`Choices::check`]).
/// The hard expert's demonstrations are drawn from the stream "demos" of `seed`, the soft
/// expert's from "soft-demos", random starts from "demo-starts".
pub fn build_task_with(
    env: EnvName,
    variant: Variant,
    choices: &Choices,
    soft_vi: SoftVi,
    seed: u64,
) -> Result<Task, EnvError> {
    match env {
        EnvName::Robot => return Err(EnvError::RobotByName),
        EnvName::Custom => {
            return Err(EnvError::Custom(
                "a custom MDP's task is built from its MDP (build_custom_task), not by name".into(),
            ));
        }
        _ => {}
    }
    let variant = variant.check()?;
    let choices = choices.check(env)?;
    let (mdp, w_star, standard, horizon) = match env.grid_map() {
        Some(map) => (
            grid::gridworld_with(choices.features)?,
            map.true_weights_in(choices.features),
            grid::demo_starts(),
            grid::HORIZON,
        ),
        None => (
            hanoi::hanoi()?,
            hanoi::true_weights(),
            (0..hanoi::N_STATES).collect(),
            hanoi::HORIZON,
        ),
    };
    let starts = match choices.demos {
        DemoStarts::Standard => standard.clone(),
        // (Hanoi's only lattice is all its states, the standard pool.)
        DemoStarts::Lattice { count } => match (env.grid_map(), lattice_side(count)) {
            (Some(_), Some(k)) => grid_lattice(k),
            _ => standard.clone(),
        },
        DemoStarts::Random { count } => random_starts(seed, mdp.n_states(), count),
    };
    // The environment's MDP starts uniformly over the standard pool already.
    let mdp = if starts == standard {
        mdp
    } else {
        starting_uniformly(&mdp, &starts)?
    };
    let w_star = rescale_w_star(w_star, choices.w_star_scale)?;
    let horizon = match choices.horizon {
        None => horizon,
        Some(Horizon::Finite(h)) => h,
        Some(Horizon::Infinite) => resolved_steps(mdp.gamma()),
    };
    let mdp = if variant.slip > 0.0 {
        mdp.with_slip(variant.slip)?
    } else {
        mdp
    };
    let plan = DemoPlan {
        starts: &starts,
        horizon,
        random_action_prob: variant.suboptimal,
        expert: choices.expert,
    };
    sample_task(mdp, w_star, plan, soft_vi, seed).map_err(|source| EnvError::Task {
        env: env.name(),
        source,
    })
}

/// `count` distinct states of `n_states`, drawn from the stream "demo-starts" of `seed`, in
/// state order.
fn random_starts(seed: u64, n_states: usize, count: usize) -> Vec<usize> {
    let mut rng = seed::stream(seed, "demo-starts", 0);
    let mut cells = index::sample(&mut rng, n_states, count).into_vec();
    cells.sort_unstable();
    cells
}

/// `mdp` with its start distribution uniform over `starts` (a state listed twice counts twice).
fn starting_uniformly(mdp: &Mdp, starts: &[usize]) -> Result<Mdp, MdpError> {
    let mut start = vec![0.0; mdp.n_states()];
    for &s in starts {
        start[s] += 1.0 / starts.len() as f64;
    }
    mdp.with_start(start)
}

/// The task whose demonstrations `plan` describes, drawn from the stream "demos" (hard
/// expert) or "soft-demos" (soft expert) of `seed`.
fn sample_task(
    mdp: Mdp,
    w_star: Vec<f64>,
    plan: DemoPlan<'_>,
    soft_vi: SoftVi,
    seed: u64,
) -> Result<Task, IrlError> {
    let stream = match plan.expert {
        Expert::Hard => "demos",
        Expert::Soft => "soft-demos",
    };
    let mut rng = seed::stream(seed, stream, 0);
    Task::sample(mdp, w_star, plan, soft_vi, &mut rng)
}

/// An MDP the caller gives: the MDP, its horizon, w* and optionally recorded demonstrations.
#[derive(Debug, Clone)]
pub struct CustomMdp {
    pub mdp: Mdp,
    /// The demonstrations' length when they are sampled ([`Horizon::Infinite`]: [`resolved_steps`]).
    pub horizon: Horizon,
    /// w*, one weight per feature.
    pub true_weights: Vec<f64>,
    /// Recorded demonstrations; when empty they are sampled from the expert, one from each
    /// state of positive start probability (or `choices.demos`' random starts).
    pub demonstrations: Vec<Trajectory>,
}

/// Build the task of a custom MDP with `choices` and `variant`.
///
/// With recorded demonstrations, the errors are measured against their mean feature
/// expectation (as for the robot's recordings, [`Task::from_demonstrations`]); choices that
/// would resample them (a horizon, a soft expert, demonstration starts, random actions) are
/// errors. Without, demonstrations are sampled as for the built-in environments, from the
/// stream "demos" of `seed` (hard expert) or "soft-demos" (soft expert). Features other than
/// the default are an error (they are the gridworlds' choice). `variant` is checked first
/// ([`Variant::check`]).
pub fn build_custom_task(
    custom: CustomMdp,
    variant: Variant,
    choices: &Choices,
    soft_vi: SoftVi,
    seed: u64,
) -> Result<Task, EnvError> {
    let CustomMdp {
        mdp,
        horizon,
        true_weights,
        demonstrations,
    } = custom;
    let bad = |m: String| Err(EnvError::Custom(m));
    let variant = variant.check()?;
    choices.check_scalars(EnvName::Custom)?;
    if true_weights.len() != mdp.n_features() {
        return bad(format!(
            "true_weights has {} entries, the MDP {} features",
            true_weights.len(),
            mdp.n_features()
        ));
    }
    let w_star = rescale_w_star(true_weights, choices.w_star_scale)?;
    let mdp = if variant.slip > 0.0 {
        mdp.with_slip(variant.slip)?
    } else {
        mdp
    };
    let task_error = |source| EnvError::Task {
        env: EnvName::Custom.name(),
        source,
    };
    if !demonstrations.is_empty() {
        for (set, what) in [
            (choices.horizon.is_some(), "horizon"),
            (choices.expert != Expert::Hard, "expert = soft"),
            (choices.demos != DemoStarts::Standard, "demos"),
            (variant.suboptimal > 0.0, "suboptimal"),
        ] {
            if set {
                return bad(format!(
                    "{what} chooses how demonstrations are sampled, but the MDP has its own \
                     demonstrations (remove them from the file to sample)"
                ));
            }
        }
        return Task::from_demonstrations(mdp, w_star, demonstrations, soft_vi).map_err(task_error);
    }
    let standard: Vec<usize> = (0..mdp.n_states())
        .filter(|&s| mdp.start()[s] > 0.0)
        .collect();
    let starts = match choices.demos {
        DemoStarts::Standard => standard,
        DemoStarts::Lattice { count } => {
            return bad(format!(
                "demos = lattice-{count} is a gridworld layout; use standard or random-K"
            ));
        }
        DemoStarts::Random { count } => {
            if !(1..=mdp.n_states()).contains(&count) {
                return bad(format!(
                    "demos = random-{count}: expected 1 to {} distinct states",
                    mdp.n_states()
                ));
            }
            random_starts(seed, mdp.n_states(), count)
        }
    };
    let mdp = if choices.demos == DemoStarts::Standard {
        mdp
    } else {
        starting_uniformly(&mdp, &starts)?
    };
    // (The MDP's own horizon; a chosen one is checked already.)
    let horizon = match choices.horizon.unwrap_or(horizon) {
        Horizon::Finite(h) => check_horizon(h)?,
        Horizon::Infinite => resolved_steps(mdp.gamma()),
    };
    let plan = DemoPlan {
        starts: &starts,
        horizon,
        random_action_prob: variant.suboptimal,
        expert: choices.expert,
    };
    sample_task(mdp, w_star, plan, soft_vi, seed).map_err(task_error)
}
