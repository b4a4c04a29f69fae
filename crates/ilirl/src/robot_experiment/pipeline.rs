//! The whole robot experiment: recordings (simulated, or a user's MCAP) -> GMM discretisation
//! -> robot MDP -> CIRL / SPIRL / batch over many seeds, through the gridworlds' experiment
//! code.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use serde::Serialize;

use crate::experiment::run::check_results_memory;
use crate::experiment::summary::{ExperimentSummary, summarise};
use crate::experiment::{EnvName, Experiment, ExperimentParams, ExperimentResult, run_on_task};
use ilirl_io::mcap_ros2::{self, EpisodeKind, JointRecording};
use ilirl_robot::PANDA_JOINTS;
use ilirl_robot::control::plan::PlanError;
use ilirl_robot::discretise::{self, Discretisation, DiscretiseParams};
use ilirl_sim::SceneParams;
use ilirl_sim::demo::{DemoParams, SessionCounts, record_session};

use super::demos;
use super::task::{RobotTask, robot_task};

/// Samples used to fit the mixture: recordings are subsampled by a stride to about this many
/// (the assignment, threshold and sequences still use every sample).
pub const FIT_SAMPLES: usize = 8_000;

/// Most GMM components (MDP states) a run accepts. The paper uses 40; each EM iteration costs
/// components x ~8000 fit samples ([`FIT_SAMPLES`]) density evaluations, so 1000 components
/// already take minutes per restart, and more could not be placed on the fit samples anyway.
pub const MAX_COMPONENTS: usize = 1000;

/// Strategies of the robot experiment (Figure 7 compares R-CIRL with random; the others as in
/// the gridworlds).
pub const STRATEGIES: [&str; 7] = [
    "random",
    "r-cirl",
    "p-cirl",
    "anti-r",
    "anti-p",
    "spirl-0.1",
    "batch",
];

/// Settings of a robot run.
#[derive(Debug, Clone)]
pub struct RobotParams {
    /// Read joint recordings from this MCAP file instead of simulating them.
    pub recordings: Option<PathBuf>,
    /// Where simulated recordings are written (when `recordings` is `None`).
    pub simulated_out: PathBuf,
    pub seed: u64,
    /// Learner initialisations, >= 1, bounded by the results-memory limit
    /// (`experiment::run::MEMORY_LIMIT_BYTES`).
    pub seeds: usize,
    /// The simulated demonstrator; `demo.demos` >= 1.
    pub demo: DemoParams,
    pub scene: SceneParams,
    /// GMM components = MDP states, 1 to [`MAX_COMPONENTS`].
    pub components: usize,
    /// GMM restarts per regularisation level, >= 1.
    pub restarts: usize,
    pub learner_start: ilirl_core::teach::LearnerStart,
    /// Train only this shard's seeds (`experiment::shard`); the rest of the run is the same.
    pub shard: Option<crate::experiment::shard::Shard>,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            recordings: None,
            simulated_out: PathBuf::from("recordings/panda_demos.mcap"),
            seed: 0,
            seeds: 200,
            demo: DemoParams::default(),
            scene: SceneParams::default(),
            components: 40,
            restarts: 3,
            learner_start: ilirl_core::teach::LearnerStart::default(),
            shard: None,
        }
    }
}

impl RobotParams {
    /// Check every setting before any work (simulation, reading, GMM) starts; errors name
    /// the command-line flag. Returns the training part's validated experiment.
    pub fn check(&self) -> anyhow::Result<Experiment> {
        if self.demo.demos == 0 {
            bail!("--demos must be at least 1: the robot experiment learns from demonstrations");
        }
        check_demo(&self.demo)?;
        if !(1..=MAX_COMPONENTS).contains(&self.components) {
            bail!(
                "--components must be between 1 and {MAX_COMPONENTS}, got {}",
                self.components
            );
        }
        self.discretise_params(1)
            .check()
            .context("discretisation settings")?;
        let experiment = self.experiment()?;
        // The simulated recording's demonstrations are known now (a user's recording is
        // checked once read, by `run_on_task`).
        if self.recordings.is_none() {
            check_results_memory(self.demo.demos, self.seeds, STRATEGIES.len())?;
        }
        Ok(experiment)
    }

    /// The training settings, validated.
    fn experiment(&self) -> anyhow::Result<Experiment> {
        self.experiment_params().check_for(EnvName::Robot)
    }

    /// The training settings, unchecked (a sharded run's fingerprint records them).
    pub fn experiment_params(&self) -> ExperimentParams {
        ExperimentParams {
            strategies: STRATEGIES.iter().map(|s| s.to_string()).collect(),
            seeds: self.seeds,
            seed: self.seed,
            learner_start: self.learner_start,
            keep_weights: true,
            ..ExperimentParams::new("robot")
        }
    }

    /// The discretiser's settings for a fit subsampled by `subsample`.
    fn discretise_params(&self, subsample: usize) -> DiscretiseParams {
        DiscretiseParams {
            components: self.components,
            restarts: self.restarts,
            subsample,
            ..DiscretiseParams::default()
        }
    }
}

/// [`DemoParams::check`] with the error naming the command-line flag (`--demos`,
/// `--explorations`) of the field out of range.
pub fn check_demo(demo: &DemoParams) -> anyhow::Result<()> {
    demo.check().map_err(|e| {
        let flag = match &e {
            PlanError::Parameter { name, .. } => format!("--{name}"),
            _ => "simulation settings".to_string(),
        };
        anyhow::Error::new(e).context(flag)
    })
}

/// Wall-clock seconds of each stage.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Timings {
    pub simulate_secs: f64,
    pub read_secs: f64,
    pub gmm_secs: f64,
    pub train_secs: f64,
}

/// Everything a robot run produced.
pub struct RobotRun {
    pub recording_path: PathBuf,
    pub recording: JointRecording,
    /// Outcome counts of the simulated demonstrator (`None` for a user's recording).
    pub simulated: Option<SessionCounts>,
    pub discretisation: Discretisation,
    pub episodes: Vec<discretise::Episode>,
    pub robot: RobotTask,
    pub result: ExperimentResult,
    pub summary: ExperimentSummary,
    pub timings: Timings,
}

/// Split a recording into the discretiser's episodes (by the episodes' time ranges).
///
/// A recording without `ilirl` episode metadata is one demonstration; and when no
/// demonstration is marked as reaching the cup (a user's recording has no such mark), every
/// demonstration is taken to end at the goal, which is what a person demonstrating the task
/// does.
pub fn episodes_of(path: &Path, rec: &JointRecording) -> anyhow::Result<Vec<discretise::Episode>> {
    let any_success = rec
        .episodes
        .iter()
        .any(|e| e.kind == EpisodeKind::Demonstration && e.ball_in_cup);
    let mut out = Vec::with_capacity(rec.episodes.len());
    for meta in &rec.episodes {
        // Samples are in stamp order; episodes need not be (they come sorted by id).
        let from = rec.samples.partition_point(|s| s.stamp_ns < meta.start_ns);
        let to = rec.samples.partition_point(|s| s.stamp_ns <= meta.end_ns);
        let states = rec.samples[from..to.max(from)]
            .iter()
            .map(|s| {
                let mut q = [0.0; 7];
                q.copy_from_slice(&s.position[..7]);
                q
            })
            .collect();
        let demonstration = meta.kind == EpisodeKind::Demonstration;
        out.push(discretise::Episode {
            id: meta.id,
            demonstration,
            reached_goal: demonstration && (meta.ball_in_cup || !any_success),
            states,
        });
    }
    if !out.iter().any(|e| e.demonstration && !e.states.is_empty()) {
        bail!("{}: no demonstration with joint samples", path.display());
    }
    Ok(out)
}

/// Run the pipeline up to the trained strategies (rollouts are separate).
pub fn run(params: &RobotParams, tick: &(dyn Fn() + Sync)) -> anyhow::Result<RobotRun> {
    let experiment = crate::experiment::shard::restrict(params.check()?, params.shard);
    let mut timings = Timings::default();
    let (path, simulated) = match &params.recordings {
        Some(p) => (p.clone(), None),
        None => {
            let t = Instant::now();
            let session = record_session(&params.scene, &params.demo, params.seed)?;
            demos::write_mcap(&params.simulated_out, &session, params.seed)?;
            timings.simulate_secs = t.elapsed().as_secs_f64();
            (params.simulated_out.clone(), Some(session.counts()))
        }
    };
    let t = Instant::now();
    let recording = mcap_ros2::read_file(&path, &PANDA_JOINTS)?;
    let episodes = episodes_of(&path, &recording)?;
    timings.read_secs = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let total: usize = episodes.iter().map(|e| e.states.len()).sum();
    let dparams = params.discretise_params(total.div_ceil(FIT_SAMPLES).max(1));
    let discretisation = discretise::discretise(&episodes, &dparams, params.seed)
        .with_context(|| format!("discretising the joint states of {}", path.display()))?;
    timings.gmm_secs = t.elapsed().as_secs_f64();

    let demos: Vec<(u32, Vec<usize>)> = episodes
        .iter()
        .zip(&discretisation.sequences)
        .filter(|(e, _)| e.demonstration && !e.states.is_empty())
        .map(|(e, s)| (e.id, s.clone()))
        .collect();
    let robot = robot_task(&discretisation, &demos, experiment.soft_vi())?;
    let t = Instant::now();
    let result = run_on_task(&experiment, robot.task.clone(), tick)?;
    timings.train_secs = t.elapsed().as_secs_f64();
    let summary = summarise(&result);
    Ok(RobotRun {
        recording_path: path,
        recording,
        simulated,
        discretisation,
        episodes,
        robot,
        result,
        summary,
        timings,
    })
}
