//! `ilirl robot`: the robot experiment end to end.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde_json::json;

use super::{parse_learner_start, progress, with_threads};
use crate::experiment::recording;
use crate::robotics::pipeline::{self, RobotParams};
use crate::robotics::{recordings, rollouts};
use ilirl_core::teach::LearnerStart;
use ilirl_io::atomic;
use ilirl_record::Recorder;
use ilirl_record::log::blueprint_with;
use ilirl_record::robot as record_robot;
use ilirl_sim::rollout::RolloutParams;

/// The robot experiment (Appendix C): simulate the demonstrations and free recordings (or read
/// a ROS 2 MCAP recording with sensor_msgs/msg/JointState), fit a 40-component Gaussian
/// mixture to the joint states, build the MDP over its components, and train CIRL, SPIRL and
/// the baselines on the demonstrations over many learner initialisations.
///
/// Example: ilirl robot --seed 0 --out recordings/panda.rrd --summary robot.json
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// A ROS 2 MCAP recording to learn from; without it the demonstrations are simulated first.
    #[arg(long)]
    recordings: Option<PathBuf>,
    /// Where simulated recordings are written.
    #[arg(long, default_value = "recordings/panda_demos.mcap")]
    simulated_out: PathBuf,
    /// Run seed: decides the simulation, the GMM restarts, and every learner.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Learner initialisations per strategy.
    #[arg(long, default_value_t = 200)]
    seeds: usize,
    /// Demonstrations to simulate.
    #[arg(long, default_value_t = 33)]
    demos: usize,
    /// GMM components (MDP states).
    #[arg(long, default_value_t = 40)]
    components: usize,
    /// Where the learner's own feature expectation starts (see `ilirl experiment --help`).
    #[arg(long, default_value = "minibatch", value_parser = parse_learner_start)]
    learner_start: LearnerStart,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Write the summary JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write the Rerun recording here.
    #[arg(long, default_value = "recordings/panda.rrd")]
    out: PathBuf,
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
        // Checked here too (the experiment checks it again) so that a bad value fails before
        // the simulation runs.
        if self.seeds == 0 {
            anyhow::bail!("--seeds must be at least 1");
        }
        let params = RobotParams {
            recordings: self.recordings.clone(),
            simulated_out: self.simulated_out.clone(),
            seed: self.seed,
            seeds: self.seeds,
            demo: ilirl_sim::demo::DemoParams {
                demos: self.demos,
                ..Default::default()
            },
            components: self.components,
            learner_start: self.learner_start,
            ..RobotParams::default()
        };
        let started = Instant::now();
        let bar = progress::bar(self.seeds * pipeline::STRATEGIES.len(), "robot");
        let run = with_threads(self.threads, || pipeline::run(&params, &|| bar.inc(1)))??;
        bar.finish_and_clear();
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
        out!("{}", super::experiment::render(&run.summary))?;
        let t = Instant::now();
        let specs = rollouts::policies(&run)?;
        let scene = ilirl_sim::SceneParams::default();
        let rolled = with_threads(self.threads, || {
            rollouts::roll_out(&run, &specs, &scene, &RolloutParams::default())
        })??;
        let counts = rollouts::counts(&specs, &rolled);
        let rollout_secs = t.elapsed().as_secs_f64();
        let outcomes = render_rollouts(&counts);
        out!("{outcomes}")?;
        eprintln!(
            "robot pipeline in {:.1} s (simulate {:.1} s, GMM {:.1} s, training {:.1} s, rollouts {:.1} s)",
            started.elapsed().as_secs_f64(),
            run.timings.simulate_secs,
            run.timings.gmm_secs,
            run.timings.train_secs,
            rollout_secs
        );
        if let Some(path) = &self.summary {
            let doc = json!({
                "ilirl_version": env!("CARGO_PKG_VERSION"),
                "seed": self.seed,
                "seeds": self.seeds,
                "recordings": run.recording_path.display().to_string(),
                "simulated": run.simulated.map(|c| json!({
                    "demonstrations": c.demonstrations,
                    "ball_in_cup": c.in_cup,
                    "dropped_in_transit": c.dropped_in_transit,
                    "out_of_joint_limits": c.out_of_limits,
                    "max_transit_tilt_deg": c.max_transit_tilt_deg,
                })),
                "gmm": {
                    "components": d.n_states(),
                    "log_likelihood": d.log_likelihood,
                    "fit_samples": d.fit_samples,
                    "restarts": d.restarts_tried,
                    "restarts_failed": d.restarts_failed,
                    "reg_covariance": d.reg_covariance,
                },
                "adjacent_pairs": run.robot.adjacent_pairs,
                "threshold": d.threshold,
                "goal_state": d.goal,
                "horizon": run.robot.task.horizon,
                "final_errors": run.summary.strategies.iter().map(|s| json!({
                    "strategy": s.strategy,
                    "feature_error_mean": s.final_feature_error_mean,
                    "feature_error_std": s.final_feature_error_std,
                    "reward_error_mean": s.final_reward_error_mean,
                    "reward_error_std": s.final_reward_error_std,
                    "baseline": s.baseline,
                    "p_value": s.p_value,
                })).collect::<Vec<_>>(),
                // No wall-clock figures here: the same seed gives the same summary, bit for
                // bit (they are printed to stderr instead).
                "rollouts": counts,
                "experiment": run.summary,
            });
            atomic::write_bytes(path, &serde_json::to_vec_pretty(&doc)?)?;
            eprintln!("summary written to {}", path.display());
        }
        let t = Instant::now();
        write_recording(&self, &run, &rolled, &outcomes)?;
        eprintln!(
            "recording written to {} in {:.1} s (open it with: rerun {})",
            self.out.display(),
            t.elapsed().as_secs_f64(),
            self.out.display()
        );
        Ok(())
    }
}

/// The rollout outcomes as a Markdown table.
fn render_rollouts(counts: &[rollouts::RolloutCounts]) -> String {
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

fn write_recording(
    args: &RobotArgs,
    run: &pipeline::RobotRun,
    rolled: &[rollouts::PolicyRollout],
    outcomes: &str,
) -> anyhow::Result<()> {
    let experiment = &run.result.experiment;
    let label = "Robot (Panda, GMM states)".to_string();
    let layout = [recording::layout_entry(
        experiment,
        "robot".to_string(),
        label.clone(),
    )];
    let recorder = Recorder::create(
        &args.out,
        &format!("ilirl-robot-seed{}-{}", args.seed, args.seeds),
        "ilirl robot",
        blueprint_with(
            vec![
                record_robot::rollouts_tab("r-cirl", "anti-r"),
                record_robot::states_tab(),
            ],
            &layout,
        ),
    )?;
    recorder.log_properties("robot", args.seed, &format!("{args:?}"))?;
    let curricula = recording::teacher_orders(&run.result);
    record_robot::log_scene(&recorder, &ilirl_sim::SceneParams::default())?;
    record_robot::log_states(&recorder, &recordings::state_view(run, curricula)?)?;
    let mut segments = Vec::new();
    for when in ["1", "final"] {
        let left: Vec<_> = rolled
            .iter()
            .filter(|r| r.policy == format!("r-cirl@{when}"))
            .collect();
        let right: Vec<_> = rolled
            .iter()
            .filter(|r| r.policy == format!("anti-r@{when}"))
            .collect();
        for (a, b) in left.iter().zip(&right) {
            segments.push((
                format!(
                    "{} from demonstration {}'s start",
                    if when == "1" {
                        "after one step"
                    } else {
                        "final policy"
                    },
                    a.start_episode
                ),
                a.rollout.samples.as_slice(),
                b.rollout.samples.as_slice(),
            ));
        }
    }
    record_robot::log_rollout_pairs(
        &recorder,
        ilirl_robot::PANDA_SPOON_URDF,
        &record_robot::RolloutPairs { segments },
        outcomes,
    )?;
    recording::record_experiment(&recorder, "robot", &label, &run.result, &run.summary)?;
    // The paper's Figure 7 also plots the expected reward of the learner's trajectories:
    // <w*, mu_pi_w> = <w*, mu*> - the expected-reward error, mean over seeds.
    let task = &run.robot.task;
    let expert_reward: f64 = task
        .true_weights
        .iter()
        .zip(&task.expert_features)
        .map(|(w, m)| w * m)
        .sum();
    let curves: Vec<(String, Vec<f64>)> = run
        .summary
        .strategies
        .iter()
        .map(|s| {
            (
                s.strategy.clone(),
                s.reward_error_curve_mean
                    .iter()
                    .map(|e| expert_reward - e)
                    .collect(),
            )
        })
        .collect();
    record_robot::log_expected_reward(&recorder, expert_reward, &curves)?;
    recorder.log_tables(&super::experiment::render(&run.summary))?;
    recorder.finish()
}
