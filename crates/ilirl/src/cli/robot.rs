//! `ilirl robot`: the robot experiment end to end.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::{Pool, parse_learner_start, progress};
use crate::experiment::shard::{Fingerprint, Part, RobotPart, Shard};
use crate::robot_experiment::pipeline::{self, RecordingRead, RobotParams, RobotRun};
use crate::robot_experiment::rerun_log::{self, RunRecording};
use crate::robot_experiment::rollouts::{self, RolloutCounts, Rollouts};
use crate::robot_experiment::summary::RobotSummary;
use ilirl_core::teach::LearnerStart;
use ilirl_io::atomic;
use ilirl_io::mcap_ros2::ReadOptions;
use ilirl_robot::discretise::GoalChoice;
use ilirl_sim::rollout::RolloutParams;

/// The robot experiment (Appendix C): simulate the demonstrations and free recordings (or read
/// a ROS 2 MCAP recording with sensor_msgs/msg/JointState), fit a 40-component Gaussian
/// mixture to the joint states, build the MDP over its components, and train CIRL, SPIRL and
/// the baselines on the demonstrations over many learner initialisations.
///
/// Example: ilirl robot --seed 0 --out recordings/panda.rrd --summary robot.json
///
/// Your own recordings, one bag per demonstration: ilirl robot --demos bags/demo_*.mcap
/// --explore bags/explore/ (files, rosbag2 directories, or directories of those); one long
/// bag: ilirl robot --recordings session.mcap --segments segments.csv
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// A ROS 2 MCAP recording to learn from (its ilirl episode metadata, or else one
    /// demonstration); without it (and without recording files for --demos or --explore) the
    /// demonstrations are simulated first.
    #[arg(long)]
    recordings: Option<PathBuf>,
    /// Where simulated recordings are written.
    #[arg(long, default_value = "recordings/panda_demos.mcap")]
    simulated_out: PathBuf,
    /// Run seed: decides the simulation, the GMM restarts, and every learner.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Learner initialisations per strategy, >= 1 (bounded by the 8 GiB results limit).
    #[arg(long, default_value_t = 200)]
    seeds: usize,
    /// Demonstrations to simulate, 1 to 10000; or recordings of demonstrations: MCAP files
    /// (one demonstration each, unless they carry ilirl episode metadata), rosbag2 directories
    /// (metadata.yaml beside .mcap files: one demonstration), or directories of those.
    #[arg(long, num_args = 1.., default_value = "33", value_name = "N|FILE|DIR")]
    demos: Vec<String>,
    /// Recordings of explorations (free movement), as for --demos: each file or rosbag2
    /// directory one exploration.
    #[arg(long, num_args = 1.., value_name = "FILE|DIR")]
    explore: Vec<PathBuf>,
    /// GMM components (MDP states), 1 to 400 (the MDP's features are a dense n^3 table).
    #[arg(long, default_value_t = 40)]
    components: usize,
    /// Where the learner's own feature expectation starts (see `ilirl experiment --help`).
    #[arg(long, default_value = "minibatch", value_parser = parse_learner_start)]
    learner_start: LearnerStart,
    /// Worker threads, 1 to 1024 (default: all cores); results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Write the summary JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write the Rerun recording here (not for a shard: the unsharded run writes it).
    #[arg(long, default_value = "recordings/panda.rrd")]
    out: PathBuf,
    /// Cut the one long --recordings bag into episodes: CSV `kind,start_ns,end_ns` (or
    /// `kind,start_s,end_s`), one row per episode, kind `demo` or `explore`; or JSON, an array
    /// of objects with those keys. Stamps are the header stamps (Unix time).
    #[arg(long, value_name = "FILE.csv|json")]
    segments: Option<PathBuf>,
    /// The JointState topic of the recordings (default: /joint_states, else the only JointState
    /// topic naming every arm joint).
    #[arg(long)]
    topic: Option<String>,
    /// The recording's names of the arm's 7 joints, in arm order (panda_joint1..7), comma
    /// separated, e.g. --joints fr3_joint1,fr3_joint2,...,fr3_joint7.
    #[arg(long, value_delimiter = ',', conflicts_with = "joints_prefix")]
    joints: Option<Vec<String>>,
    /// The recording names the arm's joints P1..P7, e.g. --joints-prefix fr3_joint.
    #[arg(long)]
    joints_prefix: Option<String>,
    /// Merge JointState messages naming subsets of the joints when all 7 arm joints were seen
    /// within this many milliseconds.
    #[arg(long, default_value_t = 5.0)]
    merge_tolerance_ms: f64,
    /// Clamp joint positions outside the URDF limits into them (and say how many) instead of
    /// refusing the recording.
    #[arg(long)]
    clamp_to_limits: bool,
    /// The goal state: `last` (the demonstrations' most common last state), `state:N` (GMM
    /// component N) or `q:a,b,c,d,e,f,g` (the state of this joint configuration, rad).
    #[arg(long, default_value = "last", value_parser = parse_goal)]
    goal: GoalChoice,
    /// Fit the GMM to every N-th sample (default: a stride giving about 8000 samples).
    #[arg(long)]
    subsample: Option<usize>,
    /// Train only shard K of N of the seeds (see `ilirl paper --help`); the recordings, the
    /// GMM and the MDP are the same in every shard, the shard holding seed index 0 also rolls
    /// out seed 0's learners. --summary then writes a part for `ilirl merge`; no recording.
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
}

impl RobotArgs {
    /// The robot part of the main job: every default (simulate 33 demonstrations, 200 seeds,
    /// recordings/panda_demos.mcap and recordings/panda.rrd).
    pub fn main_job() -> Self {
        #[derive(clap::Parser)]
        struct Defaults {
            #[command(flatten)]
            args: RobotArgs,
        }
        <Defaults as clap::Parser>::parse_from(["ilirl-robot"]).args
    }

    pub fn run(self) -> anyhow::Result<()> {
        self.check_flags()?;
        let params = self.params();
        let experiment = crate::experiment::shard::restrict(params.check()?, self.shard);
        let pool = Pool::new(self.threads)?;
        super::check_outputs(&[Some(self.out.as_path()), self.summary.as_deref()])?;
        let started = Instant::now();
        let bar = progress::bar(experiment.n_runs(), "robot");
        if let Some(s) = self.shard {
            eprintln!("{}", s.describe(params.seeds));
        }
        let run = pool.install(|| pipeline::run(&params, &|| bar.inc(1)))?;
        bar.finish_and_clear();
        if let Some(s) = self.shard {
            return self.finish_shard(s, &params, &run, &pool);
        }
        print_run(&run)?;
        let rolled =
            pool.install(|| rollouts::run(&run, &params.scene, &RolloutParams::default()))?;
        let outcomes = render_rollouts(&rolled.counts);
        out!("{outcomes}")?;
        print_timings(started, &run, &rolled);
        if let Some(path) = &self.summary {
            let summary = RobotSummary::new(&params, &run, &rolled.counts);
            atomic::write_bytes(path, &serde_json::to_vec_pretty(&summary)?)?;
            eprintln!("summary written to {}", path.display());
        }
        let t = Instant::now();
        let recording = RunRecording {
            run: &run,
            rollouts: &rolled.rollouts,
            seed: params.seed,
            seeds: params.seeds,
            properties: &format!("{self:?}"),
            tables_markdown: &super::experiment::render(&run.summary),
            outcomes_markdown: &outcomes,
        };
        rerun_log::write(&self.out, &recording)?;
        eprintln!(
            "recording written to {} in {:.1} s (open it with: rerun {})",
            self.out.display(),
            t.elapsed().as_secs_f64(),
            self.out.display()
        );
        Ok(())
    }

    /// A shard's part: its seeds' histories and, from the shard holding seed index 0, the
    /// rollouts of seed 0's learners, with the rest of the robot summary.
    fn finish_shard(
        &self,
        shard: Shard,
        params: &RobotParams,
        run: &RobotRun,
        pool: &Pool,
    ) -> anyhow::Result<()> {
        let holds_seed0 = shard.seed_range(params.seeds).contains(&0);
        let counts = if holds_seed0 {
            pool.install(|| rollouts::run(run, &params.scene, &RolloutParams::default()))?
                .counts
        } else {
            Vec::new()
        };
        let Some(path) = &self.summary else {
            anyhow::bail!("--shard needs --summary (checked before the run)");
        };
        let whole = RobotParams {
            shard: None,
            ..params.clone()
        };
        let mut f = Fingerprint::new(
            "robot",
            params.seed,
            params.seeds,
            shard.count,
            true,
            std::slice::from_ref(&whole.experiment_params()),
        );
        f.properties = format!("{whole:?}");
        let mut part = Part::new(f, shard, std::slice::from_ref(&run.result));
        part.robot = Some(RobotPart {
            n_demos: run.result.task.n_demos(),
            horizon: run.result.task.horizon,
            summary: serde_json::to_value(RobotSummary::new(params, run, &counts))?,
        });
        super::paper::write_part(path, &part)
    }

    /// The pipeline's settings from the arguments (unchecked: [`RobotParams::check`]).
    fn params(&self) -> RobotParams {
        RobotParams {
            recordings: self.recordings.clone(),
            simulated_out: self.simulated_out.clone(),
            seed: self.seed,
            seeds: self.seeds,
            demo: ilirl_sim::demo::DemoParams {
                demos: self.simulated_demos().unwrap_or(33),
                ..Default::default()
            },
            demo_files: match self.simulated_demos() {
                Some(_) => Vec::new(),
                None => self.demos.iter().map(PathBuf::from).collect(),
            },
            explore_files: self.explore.clone(),
            segments: self.segments.clone(),
            components: self.components,
            learner_start: self.learner_start,
            shard: self.shard,
            read: RecordingRead {
                options: ReadOptions {
                    topic: self.topic.clone(),
                    merge_tolerance_ns: (self.merge_tolerance_ms * 1e6).round() as u64,
                },
                joints: match (&self.joints, &self.joints_prefix) {
                    (Some(names), _) => Some(names.clone()),
                    (None, Some(p)) => Some((1..=7).map(|i| format!("{p}{i}")).collect()),
                    (None, None) => None,
                },
                clamp_to_limits: self.clamp_to_limits,
            },
            goal: self.goal,
            subsample: self.subsample,
            ..RobotParams::default()
        }
    }

    /// `--demos N`: the number of demonstrations to simulate (`None`: --demos names files).
    fn simulated_demos(&self) -> Option<usize> {
        match self.demos.as_slice() {
            [one] => one.parse().ok(),
            _ => None,
        }
    }

    /// Checks of the reading flags that the pipeline's settings cannot express.
    fn check_flags(&self) -> anyhow::Result<()> {
        if !(self.merge_tolerance_ms >= 0.0 && self.merge_tolerance_ms <= 1e6) {
            anyhow::bail!(
                "--merge-tolerance-ms must be between 0 and 1e6, got {}",
                self.merge_tolerance_ms
            );
        }
        if self.shard.is_some() && self.summary.is_none() {
            anyhow::bail!("--shard writes its part to --summary FILE.json; give one");
        }
        Ok(())
    }
}

/// `last`, `state:N` or `q:a,b,c,d,e,f,g` (7 finite joint positions, rad).
fn parse_goal(text: &str) -> Result<GoalChoice, String> {
    if text == "last" {
        return Ok(GoalChoice::Last);
    }
    if let Some(n) = text.strip_prefix("state:") {
        return n
            .parse()
            .map(GoalChoice::State)
            .map_err(|_| format!("`state:{n}`: N must be a state index (0, 1, ...)"));
    }
    if let Some(q) = text.strip_prefix("q:") {
        let values: Vec<f64> = q
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("`q:{q}`: {e}"))?;
        let q: [f64; 7] = values.as_slice().try_into().map_err(|_| {
            format!(
                "`q:{q}`: give the 7 arm joint positions (rad), got {}",
                values.len()
            )
        })?;
        if q.iter().any(|v| !v.is_finite()) {
            return Err(format!("`q:{q:?}`: joint positions must be finite"));
        }
        return Ok(GoalChoice::Joints(q));
    }
    Err(format!(
        "`{text}`: expected `last`, `state:N` or `q:a,b,c,d,e,f,g` (7 joint positions, rad)"
    ))
}

/// The simulated demonstrator's outcomes (when it ran), the GMM, the MDP and the experiment's
/// tables.
fn print_run(run: &RobotRun) -> anyhow::Result<()> {
    let d = &run.discretisation;
    if let Some(c) = &run.simulated {
        outln!(
            "simulated {} demonstrations: ball in cup {}, dropped in transit {}, out of limits {}, largest transit tilt {:.2} deg ({:.1} s)",
            c.demonstrations,
            c.in_cup,
            c.dropped_in_transit,
            c.out_of_limits,
            c.max_transit_tilt_deg,
            run.timings.simulate_secs
        )?;
    }
    outln!(
        "GMM: {} components on {} samples ({} fitted), mean log-likelihood {:.4}, {} restarts ({} failed), reg {:.0e}, {:.1} s",
        d.n_states(),
        run.episodes.iter().map(|e| e.states.len()).sum::<usize>(),
        d.fit_samples,
        d.log_likelihood,
        d.restarts_tried,
        d.restarts_failed,
        d.reg_covariance,
        run.timings.gmm_secs
    )?;
    outln!(
        "MDP: {} adjacent pairs (threshold {:.2}), goal state {}, horizon {}, {} demonstrations",
        run.robot.adjacent_pairs,
        d.threshold,
        d.goal,
        run.robot.task.horizon,
        run.robot.task.n_demos()
    )?;
    out!("{}", super::experiment::render(&run.summary))
}

/// Each stage's wall-clock time, to stderr (the summary holds none, so that it is
/// reproducible).
fn print_timings(started: Instant, run: &RobotRun, rolled: &Rollouts) {
    eprintln!(
        "robot pipeline in {:.1} s (simulate {:.1} s, read {:.1} s, GMM {:.1} s, training {:.1} s, rollouts {:.1} s)",
        started.elapsed().as_secs_f64(),
        run.timings.simulate_secs,
        run.timings.read_secs,
        run.timings.gmm_secs,
        run.timings.train_secs,
        rolled.secs
    );
}

/// The rollout outcomes as a Markdown table.
fn render_rollouts(counts: &[RolloutCounts]) -> String {
    let mut out = String::from(
        "\n## Rollouts in the simulator (seed 0's learned reward, optimal moves, from 4 demonstration starts)\n\n\
         | policy | rollouts | ball in cup | ball dropped | reached goal | mean moves |\n\
         |---|---|---|---|---|---|\n",
    );
    for c in counts {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.1} |\n",
            c.policy, c.rollouts, c.ball_in_cup, c.ball_dropped, c.reached_goal, c.mean_moves
        ));
    }
    out
}
