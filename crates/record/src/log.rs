//! Writing recordings: one [`Recorder`] per `.rrd` file, one [`ExperimentRecord`] per
//! environment variant under its own entity prefix, and a blueprint with a tab for each.
//!
//! The file is written through [`CheckedSink`], rerun's encoder over our own file handle, not
//! rerun's `FileSink`: that one writes on a thread of its own that only logs its errors and
//! exits, after which a flush says "File-writer thread shut down prematurely" without the cause
//! (or hangs). Here every write happens in the sink's `send`, the first error is kept, and
//! [`Recorder::finish`] returns it with the file's name and the operating system's cause.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};

use anyhow::{Context, anyhow, bail};
use rerun::blueprint::{
    Blueprint, Grid, Horizontal, Spatial2DView, Tabs, TextDocumentView, TimeSeriesView, Vertical,
};
use rerun::external::arrow::array::{ArrayRef, StringArray, UInt64Array};
use rerun::external::re_log_encoding::{CrateVersion, EncodeError, Encoder, EncodingOptions};
use rerun::log::{Chunk, LogMsg, RowId};
use rerun::sink::{LogSink, SinkFlushError};
use rerun::{RecordingStream, RecordingStreamBuilder, StoreId, TimeColumn, TimePoint};

use super::colour;
use crate::read::{INTEGRITY_ENTITY, integrity_text};
use ilirl_core::mdp::Mdp;
use ilirl_core::teach::{History, Task};
use ilirl_io::atomic::PendingFile;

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
    // Field order matters: the stream and the sink close the file before the guard removes it.
    rec: RecordingStream,
    sink: Arc<Mutex<SinkState>>,
    digest: Arc<Mutex<Digest>>,
    pending: PendingFile,
}

/// How many bytes went to the file so far, and their CRC-32.
#[derive(Default)]
struct Digest {
    bytes: u64,
    crc: crc32fast::Hasher,
}

/// The file, counting and hashing what is written to it.
struct HashingWriter {
    out: BufWriter<File>,
    digest: Arc<Mutex<Digest>>,
}

fn locked<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic while holding the lock leaves the state as valid as any error would.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Write for HashingWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.out.write(buf)?;
        let mut d = locked(&self.digest);
        d.crc.update(buf.get(..n).unwrap_or(buf));
        d.bytes += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// What the sink shares with the recorder.
struct SinkState {
    /// `None` once finished.
    encoder: Option<Encoder<HashingWriter>>,
    /// The first failure; later messages are dropped.
    error: Option<anyhow::Error>,
    /// The first blueprint store announced, else the first store: where the checksum goes.
    checksum_store: Option<StoreId>,
}

/// The recording's sink: each message is encoded into the file as it arrives (on rerun's
/// batcher thread), and a failed write is kept for [`Recorder::finish`] instead of a log line.
struct CheckedSink(Arc<Mutex<SinkState>>);

/// The operating system's error itself when there is one, so the chain reads "No space left on
/// device" once.
fn encode_error(e: EncodeError) -> anyhow::Error {
    match e {
        EncodeError::Write(io) => anyhow::Error::new(io),
        other => anyhow::Error::new(other),
    }
}

impl LogSink for CheckedSink {
    fn send(&self, msg: LogMsg) {
        let mut s = locked(&self.0);
        if s.error.is_some() {
            return;
        }
        if let LogMsg::SetStoreInfo(info) = &msg {
            let id = &info.info.store_id;
            let is_blueprint = |s: &Option<StoreId>| {
                s.as_ref()
                    .is_some_and(|s| s.kind() == rerun::StoreKind::Blueprint)
            };
            if !is_blueprint(&s.checksum_store)
                && (id.kind() == rerun::StoreKind::Blueprint || s.checksum_store.is_none())
            {
                s.checksum_store = Some(id.clone());
            }
        }
        let Some(encoder) = s.encoder.as_mut() else {
            s.error = Some(anyhow!(
                "a message arrived after the recording was finished"
            ));
            return;
        };
        if let Err(e) = encoder.append(&msg) {
            s.error = Some(encode_error(e));
        }
    }

    fn flush_blocking(&self, _timeout: std::time::Duration) -> Result<(), SinkFlushError> {
        let mut s = locked(&self.0);
        if s.error.is_none()
            && let Some(encoder) = s.encoder.as_mut()
            && let Err(e) = encoder.flush_blocking()
        {
            s.error = Some(encode_error(e));
        }
        match &s.error {
            Some(e) => Err(SinkFlushError::failed(format!("{e:#}"))),
            None => Ok(()),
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
        let context = || format!("writing recording {}", path.display());
        let (pending, file) = PendingFile::create(path).with_context(context)?;
        let digest = Arc::new(Mutex::new(Digest::default()));
        let writer = HashingWriter {
            out: BufWriter::new(file),
            digest: digest.clone(),
        };
        let encoder = Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_COMPRESSED,
            writer,
        )
        .map_err(encode_error)
        .with_context(context)?;
        let sink = Arc::new(Mutex::new(SinkState {
            encoder: Some(encoder),
            error: None,
            checksum_store: None,
        }));
        // The builder's `enabled` is ignored: `RERUN=off` silences rerun's own sinks, but this
        // file was asked for.
        let (_, store_info, properties, batcher_config, batcher_hooks, blueprint) =
            RecordingStreamBuilder::new("ilirl")
                .recording_id(recording_id.to_string())
                .with_blueprint(blueprint)
                .into_args();
        let rec = RecordingStream::new(
            store_info,
            properties,
            batcher_config,
            batcher_hooks,
            Box::new(CheckedSink(sink.clone())),
        )
        .with_context(context)?;
        if let Some(blueprint) = blueprint {
            blueprint.send(&rec).with_context(context)?;
        }
        rec.set_log_time_enabled(false);
        rec.set_log_tick_enabled(false);
        rec.send_recording_name(name)?;
        Ok(Recorder {
            rec,
            sink,
            digest,
            pending,
        })
    }

    /// The first write error so far, with the file's name (a full disk shows before the
    /// remaining work is done).
    fn check_sink(&self) -> anyhow::Result<()> {
        match &locked(&self.sink).error {
            Some(e) => bail!("writing recording {}: {e:#}", self.pending.path().display()),
            None => Ok(()),
        }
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
        self.check_sink()?;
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

    /// Flush everything logged, append the checksum ([`INTEGRITY_ENTITY`]: a text with the
    /// number of bytes so far and their CRC-32) as the last data message, write rerun's footer,
    /// flush to disk and rename the recording into place. Any write error, here or earlier,
    /// names the file and the operating system's cause; on error the destination is untouched.
    ///
    /// The checksum chunk goes to the blueprint store: the recording store then holds only
    /// what was logged, and `rerun rrd compare` (which compares recording stores) still finds
    /// two runs with the same seed equal; the CRC itself differs, as rerun's row ids do.
    pub fn finish(self) -> anyhow::Result<()> {
        let Recorder {
            rec,
            sink,
            digest,
            pending,
        } = self;
        let shown = match pending.temporary() {
            Some(tmp) => format!(
                "{} (temporary file {})",
                pending.path().display(),
                tmp.display()
            ),
            None => pending.path().display().to_string(),
        };
        (|| -> anyhow::Result<()> {
            let flushed = rec.flush_blocking();
            // The batcher thread ends here (when this is the last handle): nothing more comes.
            drop(rec);
            let mut s = locked(&sink);
            if let Some(e) = s.error.take() {
                return Err(e);
            }
            flushed?;
            let mut encoder = s
                .encoder
                .take()
                .context("the recording was already finished")?;
            let store = s.checksum_store.clone().context("no store was announced")?;
            drop(s);
            let (bytes, crc) = {
                let d = locked(&digest);
                (d.bytes, d.crc.clone().finalize())
            };
            let text = rerun::TextDocument::from_markdown(integrity_text(bytes, crc));
            let chunk = Chunk::builder(INTEGRITY_ENTITY)
                .with_archetype(RowId::new(), TimePoint::default(), &text)
                .build()?;
            let checksum = LogMsg::ArrowMsg(store, chunk.to_arrow_msg()?);
            encoder.append(&checksum).map_err(encode_error)?;
            encoder.finish().map_err(encode_error)?;
            let writer = encoder.into_inner().map_err(encode_error)?;
            let file = writer.out.into_inner().map_err(|e| e.into_error())?;
            pending.commit(file)
        })()
        .with_context(|| format!("writing recording {shown}"))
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
