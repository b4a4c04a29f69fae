//! Writing recordings: one [`Recorder`] per `.rrd` file, one [`ExperimentRecord`] per
//! environment variant under its own entity prefix, and a blueprint with a tab for each.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use rerun::blueprint::{
    Blueprint, Grid, Horizontal, Spatial2DView, Tabs, TextDocumentView, TimeSeriesView, Vertical,
};
use rerun::external::arrow::array::{ArrayRef, StringArray, UInt64Array};
use rerun::{RecordingStream, RecordingStreamBuilder, TimeColumn};

use super::colour;
use ilirl_core::mdp::Mdp;
use ilirl_core::teach::{History, Task};
use ilirl_io::atomic::temporary_path;

/// One strategy's runs, with the curves' mean and std over seeds (steps 0..T).
#[derive(Debug, Clone)]
pub struct StrategyRecord<'a> {
    pub name: String,
    pub histories: &'a [History],
    pub feature_mean: &'a [f64],
    pub feature_std: &'a [f64],
    pub reward_mean: &'a [f64],
    pub reward_std: &'a [f64],
    /// Whether this strategy is self-paced (its lambda and picks are logged).
    pub self_paced: bool,
    /// The paired baseline's mean final feature error (SPIRL: batch after as many steps).
    pub baseline_feature_mean: Option<f64>,
}

/// One experiment (an environment variant) to log under `prefix`.
#[derive(Debug, Clone)]
pub struct ExperimentRecord<'a> {
    /// Entity path prefix, e.g. `grid1`; empty for a recording of a single experiment.
    pub prefix: String,
    /// Tab title.
    pub label: String,
    pub task: &'a Task,
    pub strategies: Vec<StrategyRecord<'a>>,
    /// The fixed orders of the deterministic teachers, by strategy name.
    pub curricula: Vec<(String, Vec<usize>)>,
    /// Human-readable state names; when given, the true reward is also logged as a table.
    pub state_labels: Option<Vec<String>>,
}

/// A recording being written to a temporary file; [`Recorder::finish`] renames it into place.
pub struct Recorder {
    // Field order matters: the stream closes its file before the guard removes it.
    rec: RecordingStream,
    tmp: PartialFile,
    path: PathBuf,
}

/// A temporary output file that is removed when dropped, unless it was renamed into place.
struct PartialFile(Option<PathBuf>);

impl Drop for PartialFile {
    fn drop(&mut self) {
        if let Some(p) = self.0.take() {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn join(prefix: &str, rest: &str) -> String {
    if prefix.is_empty() {
        rest.to_string()
    } else {
        format!("{prefix}/{rest}")
    }
}

/// Cells of the square map on which states are drawn: side = ceil(sqrt(S)), state s at
/// (row s / side, column s % side) (the 20x20 grid, Hanoi's 81 states as 9x9).
fn map_side(n_states: usize) -> usize {
    (n_states as f64).sqrt().ceil() as usize
}

/// Mean reward over the available actions of each state.
fn state_rewards(mdp: &Mdp, w: &[f64]) -> Vec<f64> {
    let r = mdp.reward(w);
    let n_a = mdp.n_actions();
    (0..mdp.n_states())
        .map(|s| {
            let avail: Vec<usize> = mdp.available_actions(s).collect();
            avail.iter().map(|&a| r[s * n_a + a]).sum::<f64>() / avail.len() as f64
        })
        .collect()
}

fn reward_image(mdp: &Mdp, w: &[f64]) -> rerun::Image {
    let r = state_rewards(mdp, w);
    let max_abs = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let side = map_side(mdp.n_states());
    let mut bytes = vec![40u8; side * side * 3];
    for (s, &v) in r.iter().enumerate() {
        bytes[s * 3..s * 3 + 3].copy_from_slice(&colour::diverging(v, max_abs));
    }
    rerun::Image::from_rgb24(bytes, [side as u32, side as u32])
}

fn rank_image(task: &Task, order: &[usize]) -> rerun::Image {
    let side = map_side(task.mdp.n_states());
    let mut bytes = vec![25u8; side * side * 3];
    let n = order.len().max(2) - 1;
    for (rank, &i) in order.iter().enumerate() {
        if let Some(s) = task.demos[i].start_state() {
            // Bright for demonstrations given early, as in the paper's Appendix B.
            let c = colour::sequential(1.0 - rank as f64 / n as f64);
            bytes[s * 3..s * 3 + 3].copy_from_slice(&c);
        }
    }
    rerun::Image::from_rgb24(bytes, [side as u32, side as u32])
}

fn string_array(s: &str) -> ArrayRef {
    Arc::new(StringArray::from(vec![s.to_string()]))
}

impl Recorder {
    /// Start a recording that will end up at `path`. `recording_id` must be derived from the
    /// command and its seed so that reruns are comparable.
    pub fn create(
        path: &Path,
        recording_id: &str,
        name: &str,
        blueprint: Blueprint,
    ) -> anyhow::Result<Recorder> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating directory {}", dir.display()))?;
        }
        let tmp = temporary_path(path);
        let rec = RecordingStreamBuilder::new("ilirl")
            .recording_id(recording_id.to_string())
            .with_blueprint(blueprint)
            .save(&tmp)
            .with_context(|| format!("creating recording {}", tmp.display()))?;
        rec.set_log_time_enabled(false);
        rec.set_log_tick_enabled(false);
        rec.send_recording_name(name)?;
        Ok(Recorder {
            rec,
            tmp: PartialFile(Some(tmp)),
            path: path.to_path_buf(),
        })
    }

    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Recording properties: the command, seed, version and full configuration (JSON).
    pub fn log_properties(
        &self,
        command: &str,
        seed: u64,
        config_json: &str,
    ) -> anyhow::Result<()> {
        let values = rerun::AnyValues::default()
            .with_component_from_data("command", string_array(command))
            .with_component_from_data("seed", Arc::new(UInt64Array::from(vec![seed])))
            .with_component_from_data("version", string_array(env!("CARGO_PKG_VERSION")))
            .with_component_from_data("config", string_array(config_json));
        self.rec.send_property("ilirl", &values)?;
        Ok(())
    }

    /// The result tables as a Markdown document at `tables`.
    pub fn log_tables(&self, markdown: &str) -> anyhow::Result<()> {
        self.rec
            .log_static("tables", &rerun::TextDocument::from_markdown(markdown))?;
        Ok(())
    }

    pub fn log_experiment(&self, e: &ExperimentRecord) -> anyhow::Result<()> {
        let rec = &self.rec;
        let p = |s: &str| join(&e.prefix, s);
        let task = e.task;
        let side = map_side(task.mdp.n_states());
        rec.log_static(
            p("env/reward"),
            &reward_image(&task.mdp, &task.true_weights),
        )?;
        let starts: Vec<[f32; 2]> = task
            .demos
            .iter()
            .filter_map(|d| d.start_state())
            .map(|s| [(s % side) as f32 + 0.5, (s / side) as f32 + 0.5])
            .collect();
        rec.log_static(
            p("env/starts"),
            &rerun::Points2D::new(starts)
                .with_radii([0.18])
                .with_colors([rerun::Color::from_rgb(20, 20, 20)]),
        )?;
        if let Some(labels) = &e.state_labels {
            let r = state_rewards(&task.mdp, &task.true_weights);
            let mut table = String::from(
                "# True reward per state\n\n| state | configuration | reward |\n|---|---|---|\n",
            );
            for (s, (label, v)) in labels.iter().zip(&r).enumerate() {
                table.push_str(&format!("| {s} | {label} | {v:.4} |\n"));
            }
            rec.log_static(
                p("env/reward_table"),
                &rerun::TextDocument::from_markdown(table),
            )?;
        }
        for (name, order) in &e.curricula {
            rec.log_static(
                p(&format!("curriculum/{name}/map")),
                &rank_image(task, order),
            )?;
            let mut list = format!(
                "# {name}: the order of the demonstrations\n\n| rank | demonstration | start state |\n|---|---|---|\n"
            );
            for (rank, &i) in order.iter().enumerate() {
                let s0 = task.demos[i].start_state().unwrap_or(0);
                list.push_str(&format!(
                    "| {} | {i} | {s0} (row {}, col {}) |\n",
                    rank + 1,
                    s0 / side,
                    s0 % side
                ));
            }
            rec.log_static(
                p(&format!("curriculum/{name}/order")),
                &rerun::TextDocument::from_markdown(list),
            )?;
        }
        for s in &e.strategies {
            self.log_strategy(e, s)?;
        }
        Ok(())
    }

    /// `values` on the `step` timeline at steps 0, 1, ...
    pub(crate) fn series(&self, path: &str, values: &[f64]) -> anyhow::Result<()> {
        let steps = TimeColumn::new_sequence("step", (0..values.len() as i64).collect::<Vec<_>>());
        self.rec.send_columns(
            path.to_string(),
            [steps],
            rerun::Scalars::new(values.to_vec()).columns_of_unit_batches()?,
        )?;
        Ok(())
    }

    /// Static line style of the series at `path`.
    pub(crate) fn style(
        &self,
        path: &str,
        name: &str,
        rgb: [u8; 3],
        width: f32,
    ) -> anyhow::Result<()> {
        let [r, g, b] = rgb;
        self.rec.log_static(
            path.to_string(),
            &rerun::SeriesLines::new()
                .with_colors([rerun::Color::from_rgb(r, g, b)])
                .with_names([name])
                .with_widths([width]),
        )?;
        Ok(())
    }

    fn log_strategy(&self, e: &ExperimentRecord, s: &StrategyRecord) -> anyhow::Result<()> {
        let p = |x: &str| join(&e.prefix, x);
        let rgb = colour::strategy(&s.name);
        for (metric, mean, std) in [
            ("feature_error", s.feature_mean, s.feature_std),
            ("reward_error", s.reward_mean, s.reward_std),
        ] {
            let base = p(&format!("metrics/{}/{metric}", s.name));
            self.style(&base, &s.name, rgb, 2.5)?;
            self.series(&base, mean)?;
            let upper: Vec<f64> = mean.iter().zip(std).map(|(m, d)| m + d).collect();
            let lower: Vec<f64> = mean.iter().zip(std).map(|(m, d)| m - d).collect();
            let faded = rgb.map(|c| ((c as u16 + 2 * 235) / 3) as u8);
            for (side, band) in [("upper", &upper), ("lower", &lower)] {
                let path = p(&format!("bands/{}/{metric}/{side}", s.name));
                self.style(&path, &format!("{} {side}", s.name), faded, 1.0)?;
                self.series(&path, band)?;
            }
            for (i, h) in s.histories.iter().enumerate() {
                let curve = if metric == "feature_error" {
                    &h.feature_error
                } else {
                    &h.reward_error
                };
                self.series(&p(&format!("seeds/{}/{i:03}/{metric}", s.name)), curve)?;
            }
        }
        // The final errors as single points, and the paired baseline's, for `ilirl check`.
        if let (Some(&fe), Some(&re)) = (s.feature_mean.last(), s.reward_mean.last()) {
            let last = (s.feature_mean.len() - 1) as i64;
            let mut finals = vec![("feature_error_mean", fe), ("reward_error_mean", re)];
            if let Some(b) = s.baseline_feature_mean {
                finals.push(("baseline_feature_error_mean", b));
            }
            for (what, v) in finals {
                let steps = TimeColumn::new_sequence("step", [last]);
                let path = p(&format!("final/{}/{what}", s.name));
                self.rec.send_columns(
                    path,
                    [steps],
                    rerun::Scalars::new([v]).columns_of_unit_batches()?,
                )?;
            }
        }
        if let Some(h) = s.histories.first() {
            let path = p(&format!("learned/{}/reward", s.name));
            for (t, w) in h.weights.iter().enumerate() {
                self.rec.set_time_sequence("step", t as i64);
                self.rec.log(path.clone(), &reward_image(&e.task.mdp, w))?;
            }
            if s.self_paced {
                self.series(&p(&format!("spirl/{}/lambda", s.name)), &h.lambda)?;
                let counts: Vec<f64> = h.taken.iter().map(|b| b.len() as f64).collect();
                self.series(&p(&format!("spirl/{}/taken", s.name)), &counts)?;
                for (t, batch) in h.taken.iter().enumerate() {
                    self.rec.set_time_sequence("step", t as i64);
                    let text = format!(
                        "step {t}: lambda {:.3}, took demonstrations {batch:?}",
                        h.lambda.get(t).copied().unwrap_or(f64::NAN)
                    );
                    self.rec.log(
                        p(&format!("spirl/{}/picks", s.name)),
                        &rerun::TextLog::new(text),
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Flush, close and rename the recording into place.
    pub fn finish(self) -> anyhow::Result<()> {
        let Recorder { rec, mut tmp, path } = self;
        let partial = tmp.0.clone().unwrap_or_default();
        rec.flush_blocking()
            .map_err(|e| anyhow::anyhow!("flushing {}: {e}", partial.display()))?;
        drop(rec);
        std::fs::rename(&partial, &path)
            .with_context(|| format!("renaming {} to {}", partial.display(), path.display()))?;
        tmp.0 = None;
        Ok(())
    }
}

/// The layout: a tab per experiment (maps beside curves) and a tab with the result tables.
/// `experiments` holds `(prefix, label, strategy names, curriculum names)`.
pub fn blueprint(experiments: &[(String, String, Vec<String>, Vec<String>)]) -> Blueprint {
    blueprint_with(Vec::new(), experiments)
}

/// [`blueprint`] with `first` tabs before the experiments' (the robot scene).
pub fn blueprint_with(
    first: Vec<rerun::blueprint::ContainerLike>,
    experiments: &[(String, String, Vec<String>, Vec<String>)],
) -> Blueprint {
    let mut tabs: Vec<rerun::blueprint::ContainerLike> = first;
    for (prefix, label, strategies, curricula) in experiments {
        let root = if prefix.is_empty() {
            String::new()
        } else {
            format!("/{prefix}")
        };
        let p = |x: &str| format!("{root}/{x}");
        let teachers: Vec<&String> = strategies
            .iter()
            .filter(|s| !(s.starts_with("spirl") || *s == "batch"))
            .collect();
        let learners: Vec<&String> = strategies
            .iter()
            .filter(|s| s.starts_with("spirl") || *s == "batch")
            .collect();
        let curve_view = |title: &str, names: &[&String], metric: &str, bands: bool| {
            let mut contents = Vec::new();
            for n in names {
                contents.push(p(&format!("metrics/{n}/{metric}")));
                if bands {
                    contents.push(p(&format!("bands/{n}/{metric}/**")));
                }
            }
            TimeSeriesView::new(title)
                .with_origin(root.clone() + "/")
                .with_contents(contents)
        };
        let mut curricula_maps: Vec<rerun::blueprint::ContainerLike> = Vec::new();
        for c in curricula {
            curricula_maps.push(
                Spatial2DView::new(format!("order of {c}"))
                    .with_origin(p(&format!("curriculum/{c}/map")))
                    .into(),
            );
        }
        let maps = Vertical::new([
            rerun::blueprint::ContainerLike::from(
                Spatial2DView::new("true reward, demonstration starts").with_origin(p("env")),
            ),
            Grid::new(curricula_maps)
                .with_name("curricula (bright = given early)")
                .into(),
        ]);
        let mut curves: Vec<rerun::blueprint::ContainerLike> = Vec::new();
        if !teachers.is_empty() {
            curves.push(
                curve_view(
                    "teachers: feature-expectation error (mean)",
                    &teachers,
                    "feature_error",
                    false,
                )
                .into(),
            );
        }
        if !learners.is_empty() {
            curves.push(
                curve_view(
                    "SPIRL and batch: feature-expectation error (mean)",
                    &learners,
                    "feature_error",
                    false,
                )
                .into(),
            );
        }
        let all: Vec<&String> = strategies.iter().collect();
        curves.push(curve_view("expected-reward error (mean)", &all, "reward_error", false).into());
        let mut side: Vec<rerun::blueprint::ContainerLike> = Vec::new();
        if !teachers.is_empty() {
            side.push(curve_view("teachers: mean ± std", &teachers, "feature_error", true).into());
        }
        side.push(
            Spatial2DView::new("learned reward, seed 0")
                .with_origin(p("learned"))
                .into(),
        );
        if !learners.is_empty() {
            side.push(
                TimeSeriesView::new("SPIRL: lambda and demonstrations taken, seed 0")
                    .with_origin(p("spirl"))
                    .into(),
            );
        }
        tabs.push(
            Horizontal::new([
                maps.into(),
                Vertical::new(curves).into(),
                Vertical::new(side).into(),
            ])
            .with_column_shares([1.0, 1.6, 1.1])
            .with_name(label.clone())
            .into(),
        );
    }
    tabs.push(
        TextDocumentView::new("tables")
            .with_origin("/tables")
            .into(),
    );
    Blueprint::new(Tabs::new(tabs))
}
