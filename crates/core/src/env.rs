//! The paper's environments by name, and the variants of its additional experiments
//! (suboptimal demonstrations, stochastic transitions).

use crate::irl::{IrlError, SoftVi};
use crate::mdp::{MdpError, grid, hanoi};
use crate::seed;
use crate::teach::Task;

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
        }
    }

    pub fn grid_map(self) -> Option<grid::GridMap> {
        match self {
            EnvName::Grid1 => Some(grid::GridMap::OneGoal),
            EnvName::Grid2 => Some(grid::GridMap::SeveralGoals),
            EnvName::Grid3 => Some(grid::GridMap::Dangerous),
            EnvName::Hanoi | EnvName::Robot => None,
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

/// Build the task of `env` in `variant`. The demonstrations are drawn from the stream "demos"
/// of `seed` (they are deterministic unless the variant adds randomness).
pub fn build_task(
    env: EnvName,
    variant: Variant,
    soft_vi: SoftVi,
    seed: u64,
) -> Result<Task, EnvError> {
    if env == EnvName::Robot {
        return Err(EnvError::RobotByName);
    }
    let (mdp, w_star, starts, horizon) = match env.grid_map() {
        Some(map) => (
            grid::gridworld()?,
            map.true_weights(),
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
    let mdp = if variant.slip > 0.0 {
        mdp.with_slip(variant.slip)?
    } else {
        mdp
    };
    let mut rng = seed::stream(seed, "demos", 0);
    Task::new(
        mdp,
        w_star,
        &starts,
        horizon,
        variant.suboptimal,
        soft_vi,
        &mut rng,
    )
    .map_err(|source| EnvError::Task {
        env: env.name(),
        source,
    })
}
