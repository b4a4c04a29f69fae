//! The whole robot experiment: recordings (simulated, or a user's MCAP files, rosbag2
//! directories or one long bag cut by a segments file, each checked before any work) -> GMM
//! discretisation -> robot MDP -> CIRL / SPIRL / batch over many seeds, through the gridworlds'
//! experiment code.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use serde::Serialize;

use crate::experiment::run::check_results_memory;
use crate::experiment::summary::{ExperimentSummary, summarise};
use crate::experiment::{EnvName, Experiment, ExperimentParams, ExperimentResult, run_on_task};
use ilirl_io::mcap_ros2::{self, EpisodeKind, JointRecording, ReadOptions};
use ilirl_robot::PANDA_JOINTS;
use ilirl_robot::control::plan::PlanError;
use ilirl_robot::discretise::{self, Discretisation, DiscretiseParams};
use ilirl_robot::discretise::{DiscretiseError, GoalChoice};
use ilirl_sim::SceneParams;
use ilirl_sim::demo::{DemoParams, SessionCounts, record_session};

use super::demos;
use super::task::{RobotTask, robot_task};

/// Samples used to fit the mixture: recordings are subsampled by a stride to about this many
/// (the assignment, threshold and sequences still use every sample).
pub const FIT_SAMPLES: usize = 8_000;

/// Most GMM components (MDP states) a run accepts. The paper uses 40. The robot MDP's features
/// are one-hot per state for every (state, action = next state) pair, a dense n x n x n table:
/// 400 components take 512 MB (1000 would take 8 GB, allocated only after minutes of EM).
pub const MAX_COMPONENTS: usize = 400;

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
    /// Demonstration recordings: files (one demonstration each unless they carry ilirl
    /// episode metadata), rosbag2 directories (a `metadata.yaml` beside `.mcap` files: one
    /// bag), or directories of those; read with `recordings`, instead of simulating.
    pub demo_files: Vec<PathBuf>,
    /// Exploration recordings, as `demo_files` but each one exploration.
    pub explore_files: Vec<PathBuf>,
    /// Episodes of the one long `recordings` file, replacing its metadata (see
    /// [`read_segments`]).
    pub segments: Option<PathBuf>,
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
    /// How a user's recording is read: its topic, its names of the arm's joints (in arm order,
    /// [`PANDA_JOINTS`] by default) and the merge tolerance.
    pub read: RecordingRead,
    /// Which state is the goal (default: the demonstrations' last samples).
    pub goal: GoalChoice,
    /// Stride of the GMM fit; `None` chooses one giving about [`FIT_SAMPLES`] samples.
    pub subsample: Option<usize>,
}

/// How the joint recordings are read and checked.
#[derive(Debug, Clone, Default)]
pub struct RecordingRead {
    /// Topic, merge tolerance.
    pub options: ReadOptions,
    /// The file's names of panda_joint1..7, in that order; `None` reads [`PANDA_JOINTS`].
    pub joints: Option<Vec<String>>,
    /// Clamp positions outside the URDF limits instead of refusing the file.
    pub clamp_to_limits: bool,
}

/// Samples beyond a URDF limit by at most this much (rad) are within it: the simulator's own
/// tolerance (its motors track the limits to about 1e-3 rad).
pub const LIMIT_TOLERANCE_RAD: f64 = 1e-3;

/// Fewest joint samples a recording must hold.
pub const MIN_SAMPLES: usize = 2;

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            recordings: None,
            demo_files: Vec::new(),
            explore_files: Vec::new(),
            segments: None,
            simulated_out: PathBuf::from("recordings/panda_demos.mcap"),
            seed: 0,
            seeds: 200,
            demo: DemoParams::default(),
            scene: SceneParams::default(),
            components: 40,
            restarts: 3,
            learner_start: ilirl_core::teach::LearnerStart::default(),
            shard: None,
            read: RecordingRead::default(),
            goal: GoalChoice::Last,
            subsample: None,
        }
    }
}

impl RobotParams {
    /// Check every setting before any work (simulation, reading, GMM) starts; errors name
    /// the command-line flag. Returns the training part's validated experiment.
    pub fn check(&self) -> anyhow::Result<Experiment> {
        if self.simulated() && self.demo.demos == 0 {
            bail!("--demos must be at least 1: the robot experiment learns from demonstrations");
        }
        check_demo(&self.demo)?;
        if !(1..=MAX_COMPONENTS).contains(&self.components) {
            bail!(
                "--components must be between 1 and {MAX_COMPONENTS}, got {}",
                self.components
            );
        }
        if self.segments.is_some()
            && (self.recordings.is_none()
                || !self.demo_files.is_empty()
                || !self.explore_files.is_empty())
        {
            bail!(
                "--segments cuts the one long recording given with --recordings into episodes; \
                 give --recordings FILE (and no --demos or --explore files)"
            );
        }
        if self.subsample == Some(0) {
            bail!("--subsample must be at least 1 (1 = fit every sample)");
        }
        if let Some(names) = &self.read.joints
            && names.len() != PANDA_JOINTS.len()
        {
            bail!(
                "--joints must name the arm's {} joints in order (panda_joint1..7), got {}",
                PANDA_JOINTS.len(),
                names.len()
            );
        }
        self.discretise_params(1).check().map_err(|e| {
            let flag = match &e {
                DiscretiseError::InvalidParam { field: "goal", .. } => "--goal",
                _ => "discretisation settings",
            };
            anyhow::Error::new(e).context(flag)
        })?;
        let experiment = self.experiment()?;
        // The simulated recording's demonstrations are known now (a user's recording is
        // checked once read, by `run_on_task`).
        if self.simulated() {
            check_results_memory(self.demo.demos, self.seeds, STRATEGIES.len())?;
        }
        Ok(experiment)
    }

    /// Whether the recordings are simulated (no recording files given).
    pub fn simulated(&self) -> bool {
        self.recordings.is_none() && self.demo_files.is_empty() && self.explore_files.is_empty()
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
            goal: self.goal,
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

/// Read a recording's arm joints (under the file's names, given back as [`PANDA_JOINTS`]) and
/// check it before any work: at least [`MIN_SAMPLES`] samples, stamps that never decrease,
/// every position within the URDF
/// limits (to [`LIMIT_TOLERANCE_RAD`]) or, with `clamp_to_limits`, clamped into them (saying
/// how many were). Errors name the file. The joint limits are checked only when
/// `check_limits` (the simulated recording of this run is not checked: the simulator counts its
/// own samples out of limits, and its runs stay as they were).
fn read_checked(
    path: &Path,
    read: &RecordingRead,
    check_limits: bool,
) -> anyhow::Result<JointRecording> {
    let names: Vec<&str> = match &read.joints {
        Some(names) => names.iter().map(String::as_str).collect(),
        None => PANDA_JOINTS.to_vec(),
    };
    let mut rec = mcap_ros2::read_file_with(path, &names, &read.options)?;
    rec.joint_names = PANDA_JOINTS.iter().map(|s| (*s).to_owned()).collect();
    if rec.samples.len() < MIN_SAMPLES {
        bail!(
            "{}: only {} complete joint sample(s) of the arm on {}; a recording needs at least \
             {MIN_SAMPLES}",
            path.display(),
            rec.samples.len(),
            rec.topic
        );
    }
    if let Some(w) = rec
        .samples
        .windows(2)
        .position(|w| w[1].stamp_ns < w[0].stamp_ns)
    {
        let (prev, next) = (&rec.samples[w], &rec.samples[w + 1]);
        bail!(
            "{}: the stamps on {} go backwards: message {} is stamped {} ns, before the previous \
             sample's {} ns; the samples are ordered by log time, and the header stamps must \
             not decrease along it (re-stamp the messages, or record with one clock)",
            path.display(),
            rec.topic,
            rec.message_index.get(w + 1).copied().unwrap_or(w + 1),
            next.stamp_ns,
            prev.stamp_ns
        );
    }
    if !check_limits {
        return Ok(rec);
    }
    let limits = ilirl_robot::panda_chain()
        .context("loading the Panda's URDF for its joint limits")?
        .limits();
    // (excess beyond the limit, sample, joint, value, limit)
    let mut worst: Option<(f64, usize, usize, f64, f64)> = None;
    let mut out_of_limits = 0usize;
    for (i, s) in rec.samples.iter_mut().enumerate() {
        let mut out = false;
        for (j, (q, l)) in s.position.iter_mut().zip(&limits).enumerate() {
            let (excess, limit) = if *q < l.lower_rad {
                (l.lower_rad - *q, l.lower_rad)
            } else {
                (*q - l.upper_rad, l.upper_rad)
            };
            if excess > LIMIT_TOLERANCE_RAD {
                out = true;
                if worst.is_none_or(|w| excess > w.0) {
                    worst = Some((excess, i, j, *q, limit));
                }
                if read.clamp_to_limits {
                    *q = q.clamp(l.lower_rad, l.upper_rad);
                }
            }
        }
        out_of_limits += usize::from(out);
    }
    if let Some((_, i, j, value, limit)) = worst {
        let n = rec.samples.len();
        let stamp = rec.samples.get(i).map_or(0, |s| s.stamp_ns);
        let message = rec.message_index.get(i).copied().unwrap_or(i);
        let joint = PANDA_JOINTS.get(j).copied().unwrap_or("?");
        let file_joint = names.get(j).copied().unwrap_or(joint);
        let l = limits.get(j);
        let (lo, hi) = l.map_or((0.0, 0.0), |l| (l.lower_rad, l.upper_rad));
        let detail = format!(
            "{out_of_limits} of {n} samples on {} have joint positions outside the URDF limits; \
             the worst is message {message} (stamp {stamp} ns): {file_joint} = {value:.4} rad, \
             beyond its limit {limit:.4} rad (range [{lo:.4}, {hi:.4}] rad)",
            rec.topic
        );
        if read.clamp_to_limits {
            eprintln!(
                "{}: clamped {out_of_limits} samples into the URDF limits ({detail})",
                path.display()
            );
        } else {
            bail!(
                "{}: {detail}; check the joint names (--joints) and units (rad), or pass \
                 --clamp-to-limits to clamp them",
                path.display()
            );
        }
    }
    Ok(rec)
}

/// One recording: a file, or a rosbag2 directory's `.mcap` files read as one; `kind` is the
/// kind of its one episode when it carries no ilirl episode metadata (`None`: a
/// demonstration, as `--recordings` reads a user's file).
#[derive(Debug, Clone)]
pub struct Source {
    pub label: PathBuf,
    pub files: Vec<PathBuf>,
    pub kind: Option<EpisodeKind>,
}

impl Source {
    fn file(path: PathBuf, kind: Option<EpisodeKind>) -> Self {
        Self {
            label: path.clone(),
            files: vec![path],
            kind,
        }
    }
}

/// The `.mcap` files directly in `dir`, sorted by name.
fn mcap_files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let p = entry
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        if p.is_file() && p.extension().is_some_and(|e| e == "mcap") {
            files.push(p);
        }
    }
    files.sort();
    Ok(files)
}

/// A path given to `--demos` / `--explore` as recordings: a file is one; a rosbag2 directory
/// (with `metadata.yaml`) is one, all its `.mcap` files in name order; any other directory
/// holds recordings: each `.mcap` file and each rosbag2 directory in it, in name order.
pub fn expand(path: &Path, kind: EpisodeKind) -> anyhow::Result<Vec<Source>> {
    if !path.is_dir() {
        return Ok(vec![Source::file(path.to_owned(), Some(kind))]);
    }
    let bag = |dir: &Path| -> anyhow::Result<Source> {
        let files = mcap_files(dir)?;
        if files.is_empty() {
            bail!(
                "{}: a rosbag2 directory (it holds metadata.yaml) without .mcap files; record \
                 with `ros2 bag record -s mcap`",
                dir.display()
            );
        }
        Ok(Source {
            label: dir.to_owned(),
            files,
            kind: Some(kind),
        })
    };
    if path.join("metadata.yaml").is_file() {
        return Ok(vec![bag(path)?]);
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
        .with_context(|| format!("reading {}", path.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    let mut out = Vec::new();
    for p in entries {
        if p.is_dir() && p.join("metadata.yaml").is_file() {
            out.push(bag(&p)?);
        } else if p.is_file() && p.extension().is_some_and(|e| e == "mcap") {
            out.push(Source::file(p, Some(kind)));
        }
    }
    if out.is_empty() {
        bail!(
            "{}: no .mcap files or rosbag2 directories (with metadata.yaml) in it",
            path.display()
        );
    }
    Ok(out)
}

/// Read every source ([`read_checked`] per file, so each file is checked and named) and join
/// them into one recording: a later file's stamps are shifted, when they would overlap, to
/// start 1 s after the previous one's end; episode ids are renumbered from 0 in order. Returns
/// the path naming the recordings (the one file, or the paths joined by ", ") and the joint
/// recording.
fn read_sources_checked(
    sources: &[Source],
    read: &RecordingRead,
    check_limits: bool,
) -> anyhow::Result<(PathBuf, JointRecording)> {
    const GAP_NS: u64 = 1_000_000_000;
    let mut joined: Option<JointRecording> = None;
    for source in sources {
        for (k, file) in source.files.iter().enumerate() {
            let mut rec = read_checked(file, read, check_limits)?;
            if !rec.episodes_from_metadata {
                for e in &mut rec.episodes {
                    e.kind = source.kind.unwrap_or(EpisodeKind::Demonstration);
                }
            }
            let Some(all) = joined.as_mut() else {
                joined = Some(rec);
                continue;
            };
            let end = all.samples.last().map_or(0, |s| s.stamp_ns);
            let first = rec.samples.first().map_or(0, |s| s.stamp_ns);
            // Stamps near 2^64 ns (an MCAP log time stands in for an unset header stamp) cannot
            // be shifted after the previous file's: an error naming the file, not a wrap.
            let overflow = || {
                anyhow::anyhow!(
                    "{}: its stamps (from {first} ns) cannot follow the previous recordings' \
                     (ending at {end} ns) without passing 2^64 ns; give the files in time order \
                     or re-stamp them",
                    file.display()
                )
            };
            let shift = if first > end {
                0
            } else {
                end.checked_add(GAP_NS).ok_or_else(overflow)? - first
            };
            let shifted = |t: u64| t.checked_add(shift).ok_or_else(overflow);
            // A bag's later files continue its one episode.
            let continues = k > 0 && !rec.episodes_from_metadata;
            let next_id = all.episodes.len() as u32;
            for s in &mut rec.samples {
                s.stamp_ns = shifted(s.stamp_ns)?;
            }
            for b in &mut rec.ball {
                b.stamp_ns = shifted(b.stamp_ns)?;
            }
            let last_end = rec.samples.last().map_or(0, |s| s.stamp_ns);
            if continues && let Some(e) = all.episodes.last_mut() {
                e.end_ns = last_end;
            } else {
                for (i, e) in rec.episodes.iter_mut().enumerate() {
                    e.id = next_id + i as u32;
                    e.start_ns = shifted(e.start_ns)?;
                    e.end_ns = shifted(e.end_ns)?;
                }
                all.episodes.append(&mut rec.episodes);
            }
            let offset = all.message_index.len();
            all.message_index
                .extend(rec.message_index.iter().map(|i| i + offset));
            all.samples.append(&mut rec.samples);
            all.ball.append(&mut rec.ball);
            all.episodes_from_metadata |= rec.episodes_from_metadata;
        }
    }
    let recording = joined.context("no recordings given")?;
    let label = match sources {
        [one] => one.label.clone(),
        _ => PathBuf::from(
            sources
                .iter()
                .map(|s| s.label.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        ),
    };
    Ok((label, recording))
}

/// One episode of a long recording, from a segments file.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub kind: EpisodeKind,
    /// First and last stamp (ns, inclusive), against the messages' header stamps.
    pub start_ns: u64,
    pub end_ns: u64,
}

/// A segments file: CSV with the header `kind,start_ns,end_ns` (or `kind,start_s,end_s`,
/// seconds as decimals) and one row per episode, or JSON: an array of objects with the same
/// keys. `kind` is `demo` or `explore` (or `demonstration` / `exploration`); stamps are the
/// recording's header stamps, e.g. Unix time as `ros2 bag info` shows it.
pub fn read_segments(path: &Path) -> anyhow::Result<Vec<Segment>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the segments file {}", path.display()))?;
    let at = |what: String| format!("{}: {what}", path.display());
    let kind = |k: &str, row: usize| -> anyhow::Result<EpisodeKind> {
        match k.trim() {
            "demo" | "demonstration" => Ok(EpisodeKind::Demonstration),
            "explore" | "exploration" => Ok(EpisodeKind::Exploration),
            other => bail!(at(format!(
                "segment {row}: kind `{other}`, expected `demo` or `explore`"
            ))),
        }
    };
    let stamp = |v: &str, seconds: bool, row: usize| -> anyhow::Result<u64> {
        let v = v.trim();
        let ns = if seconds {
            v.parse::<f64>()
                .ok()
                .filter(|s| s.is_finite() && *s >= 0.0 && *s < 1.8e10)
                .map(|s| (s * 1e9).round() as u64)
        } else {
            v.parse::<u64>().ok()
        };
        ns.with_context(|| {
            at(format!(
                "segment {row}: `{v}` is not a stamp ({})",
                if seconds {
                    "seconds >= 0"
                } else {
                    "an unsigned integer of nanoseconds"
                }
            ))
        })
    };
    let mut out = Vec::new();
    let is_json = path.extension().is_some_and(|e| e == "json");
    if is_json {
        let v: serde_json::Value =
            serde_json::from_str(&text).with_context(|| at("not valid JSON".to_owned()))?;
        let rows = v
            .as_array()
            .with_context(|| at("expected an array of segments".to_owned()))?;
        for (row, r) in rows.iter().enumerate() {
            let field = |k: &str| -> Option<String> {
                r.get(k).map(|v| match v {
                    serde_json::Value::String(s) => s.clone(),
                    other => other.to_string(),
                })
            };
            let k = field("kind").with_context(|| at(format!("segment {row}: no `kind`")))?;
            let seconds = r.get("start_ns").is_none();
            let (sk, ek) = if seconds {
                ("start_s", "end_s")
            } else {
                ("start_ns", "end_ns")
            };
            let start = field(sk)
                .with_context(|| at(format!("segment {row}: no `start_ns` or `start_s`")))?;
            let end = field(ek).with_context(|| at(format!("segment {row}: no `{ek}`")))?;
            out.push(Segment {
                kind: kind(&k, row)?,
                start_ns: stamp(&start, seconds, row)?,
                end_ns: stamp(&end, seconds, row)?,
            });
        }
    } else {
        let mut lines = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'));
        let header: Vec<&str> = lines
            .next()
            .with_context(|| at("empty segments file".to_owned()))?
            .split(',')
            .map(str::trim)
            .collect();
        let seconds = match header.as_slice() {
            ["kind", "start_ns", "end_ns"] => false,
            ["kind", "start_s", "end_s"] => true,
            _ => bail!(at(format!(
                "the header is `{}`; expected `kind,start_ns,end_ns` or `kind,start_s,end_s`",
                header.join(",")
            ))),
        };
        for (row, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            let [k, start, end] = cells.as_slice() else {
                bail!(at(format!(
                    "segment {row}: `{line}` has {} columns, expected 3",
                    cells.len()
                )));
            };
            out.push(Segment {
                kind: kind(k, row)?,
                start_ns: stamp(start, seconds, row)?,
                end_ns: stamp(end, seconds, row)?,
            });
        }
    }
    if out.is_empty() {
        bail!(at("no segments".to_owned()));
    }
    if let Some((row, s)) = out.iter().enumerate().find(|(_, s)| s.start_ns > s.end_ns) {
        bail!(at(format!(
            "segment {row} ends ({} ns) before it starts ({} ns)",
            s.end_ns, s.start_ns
        )));
    }
    Ok(out)
}

/// Replace a recording's episodes by the segments (ids from 0, in the file's order); each
/// segment must hold at least [`MIN_SAMPLES`] samples. Errors name the segments `file` and
/// the `recording`.
pub fn apply_segments(
    rec: &mut JointRecording,
    segments: &[Segment],
    file: &Path,
    recording: &Path,
) -> anyhow::Result<()> {
    let (first, last) = (
        rec.samples.first().map_or(0, |s| s.stamp_ns),
        rec.samples.last().map_or(0, |s| s.stamp_ns),
    );
    let mut episodes = Vec::with_capacity(segments.len());
    for (row, s) in segments.iter().enumerate() {
        let from = rec.samples.partition_point(|x| x.stamp_ns < s.start_ns);
        let to = rec.samples.partition_point(|x| x.stamp_ns <= s.end_ns);
        let n = to.saturating_sub(from);
        if n < MIN_SAMPLES {
            bail!(
                "{}: segment {row} ({} ns to {} ns) holds {n} samples of {}, fewer than \
                 {MIN_SAMPLES}; the recording's samples are stamped {first} ns to {last} ns",
                file.display(),
                recording.display(),
                s.start_ns,
                s.end_ns
            );
        }
        episodes.push(mcap_ros2::EpisodeMeta {
            id: row as u32,
            kind: s.kind,
            ball_in_cup: false,
            start_ns: s.start_ns,
            end_ns: s.end_ns,
        });
    }
    rec.episodes = episodes;
    rec.episodes_from_metadata = true;
    Ok(())
}

/// Refuse a task that cannot compare the strategies: fewer than two demonstrations with
/// samples make every strategy see the same data (all tie, p = 1, zero-width intervals).
pub fn check_task(path: &Path, episodes: &[discretise::Episode]) -> anyhow::Result<()> {
    let demos = episodes
        .iter()
        .filter(|e| e.demonstration && !e.states.is_empty())
        .count();
    if demos < 2 {
        bail!(
            "{}: {demos} demonstration(s) with joint samples: the teachers choose among \
             demonstrations, so with fewer than 2 every strategy ties; a recording without \
             ilirl episode metadata is one demonstration, so give one file per demonstration \
             (--demos FILE FILE ..., or a directory of them) or cut one long recording into episodes \
             with --segments FILE.csv|json",
            path.display()
        );
    }
    Ok(())
}

/// Refuse a goal that every demonstration starts in: every rollout would reach it in 0 moves.
pub fn check_goal(
    path: &Path,
    episodes: &[discretise::Episode],
    d: &Discretisation,
) -> anyhow::Result<()> {
    let mut starts = episodes
        .iter()
        .zip(&d.sequences)
        .filter(|(e, _)| e.demonstration)
        .filter_map(|(_, s)| s.first());
    if starts.all(|&s| s == d.goal) {
        bail!(
            "{}: the goal state {} is the start state of every demonstration (the \
             demonstrations return to where they started?), so every rollout would reach the \
             goal in 0 moves; choose the goal with --goal state:N or --goal q:a,b,c,d,e,f,g, \
             or end the demonstrations at the goal",
            path.display(),
            d.goal
        );
    }
    Ok(())
}

/// Refuse demonstrations that are all the same state sequence: every teacher's choice is
/// then the same, and every strategy ties.
pub fn check_distinct(
    path: &Path,
    episodes: &[discretise::Episode],
    d: &Discretisation,
) -> anyhow::Result<()> {
    let demos: Vec<&Vec<usize>> = episodes
        .iter()
        .zip(&d.sequences)
        .filter(|(e, s)| e.demonstration && !s.is_empty())
        .map(|(_, s)| s)
        .collect();
    if let [first, rest @ ..] = demos.as_slice()
        && !rest.is_empty()
        && rest.iter().all(|s| s == first)
    {
        bail!(
            "{}: all {} demonstrations pass through the same states {:?} of the {} GMM \
             components, so every teacher's choice is the same and every strategy ties; record \
             demonstrations from other starts, or use more --components",
            path.display(),
            demos.len(),
            first,
            d.n_states()
        );
    }
    Ok(())
}

/// Run the pipeline up to the trained strategies (rollouts are separate).
pub fn run(params: &RobotParams, tick: &(dyn Fn() + Sync)) -> anyhow::Result<RobotRun> {
    let experiment = crate::experiment::shard::restrict(params.check()?, params.shard);
    let mut timings = Timings::default();
    let mut sources = Vec::new();
    let mut simulated = None;
    if params.simulated() {
        let t = Instant::now();
        let session = record_session(&params.scene, &params.demo, params.seed)?;
        demos::write_mcap(&params.simulated_out, &session, params.seed)?;
        timings.simulate_secs = t.elapsed().as_secs_f64();
        simulated = Some(session.counts());
        sources.push(Source::file(params.simulated_out.clone(), None));
    } else {
        if let Some(p) = &params.recordings {
            sources.push(Source::file(p.clone(), None));
        }
        for p in &params.demo_files {
            sources.extend(expand(p, EpisodeKind::Demonstration)?);
        }
        for p in &params.explore_files {
            sources.extend(expand(p, EpisodeKind::Exploration)?);
        }
    }
    let t = Instant::now();
    let segments = match &params.segments {
        Some(p) => Some(read_segments(p)?),
        None => None,
    };
    let (path, mut recording) = read_sources_checked(&sources, &params.read, simulated.is_none())?;
    if let (Some(segments), Some(file)) = (&segments, &params.segments) {
        apply_segments(&mut recording, segments, file, &path)?;
    }
    let episodes = episodes_of(&path, &recording)?;
    check_task(&path, &episodes)?;
    // The results' memory, now that the demonstrations are counted (before the GMM fit).
    let n_demos = episodes
        .iter()
        .filter(|e| e.demonstration && !e.states.is_empty())
        .count();
    crate::experiment::run::check_results_memory(
        n_demos,
        experiment.seed_range.len(),
        experiment.strategies.len(),
    )?;
    timings.read_secs = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let total: usize = episodes.iter().map(|e| e.states.len()).sum();
    let subsample = params
        .subsample
        .unwrap_or_else(|| total.div_ceil(FIT_SAMPLES).max(1));
    let dparams = params.discretise_params(subsample);
    let discretisation = discretise::discretise(&episodes, &dparams, params.seed)
        .map_err(|e| match e {
            DiscretiseError::TooFewDistinctStates { .. } => anyhow::Error::new(e).context(format!(
                "use fewer --components (now {}) or a smaller --subsample stride (now {subsample}), \
                 or record more varied states",
                params.components
            )),
            _ => anyhow::Error::new(e),
        })
        .with_context(|| format!("discretising the joint states of {}", path.display()))?;
    check_goal(&path, &episodes, &discretisation)?;
    check_distinct(&path, &episodes, &discretisation)?;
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
