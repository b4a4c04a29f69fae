//! `ilirl fuzz`: mutation fuzzing of every reader (MDP JSON, `.rrd` for `ilirl check`, ROS 2
//! MCAP, URDF) on stable Rust, from valid seeds generated in-process (`corpus`), with
//! deterministic edits (`mutate`), each input run through the reader's public functions
//! (`target`).
//!
//! Each reader runs in a worker process (this binary, hidden `--worker-*` flags) that runs its
//! inputs under `catch_unwind` and reports every one on its standard output. The supervisor
//! waits for each report with a timeout: an input that takes longer than
//! `--max-secs-per-input` is a hang (the worker is killed); a worker that dies (an abort, a
//! stack overflow, a failed allocation) is an abort at the input it had started; a caught panic
//! is a panic. After a hang or an abort a new worker continues from the next input. Input `i`
//! of a reader depends only on the seed, the reader and `i` (its own random stream), so each
//! crash is reproduced by `--iteration i`, and its bytes are written to `--crashes DIR` (or
//! printed in base64). A panic while building an input is the fuzzer's own bug: it is reported
//! as a harness error, that input is not run, and the run goes on. Exit 0 when no input crashed,
//! 1 when one did, 2 on a usage error or a harness error (after the report).

mod corpus;
mod mutate;
mod target;

use std::collections::{BTreeMap, HashSet};
use std::hash::{Hash, Hasher};
use std::io::{BufRead, BufReader, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Child, ExitCode, Stdio};
use std::sync::Mutex;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use clap::{Args, ValueEnum};
use rand::Rng as _;

use super::progress;
use corpus::Seed;

/// Most executions per reader `--runs` accepts.
pub const MAX_RUNS: u64 = 10_000_000;
/// How long a worker may take to build its seeds before its first input.
const STARTUP_SECS: u64 = 600;
/// A reader stops after this many hangs or aborts (each needs a new worker).
const MAX_DEAD_WORKERS: usize = 20;
/// Crash sites described in full per reader; the rest are counted.
const SHOWN_CRASHES: usize = 10;
/// Inputs up to this size are printed in base64 when there is no `--crashes` directory.
const MAX_PRINTED_BYTES: usize = 64 << 10;
/// Marks the worker's report lines on its standard output.
const TAG: char = '\u{1f}';

/// Fuzz the file readers (MDP JSON, .rrd, MCAP, URDF) with mutated valid inputs; exit 1 on a
/// panic, hang or abort.
///
/// The seeds are written in-process by our own writers. The edits: bit flips, interesting
/// bytes and words, truncation, chunk deletion and duplication, splicing, and format-aware
/// ones (numbers replaced by NaN or 1e308 and fields deleted in JSON and URDF; message and
/// record edits, Arrow data past LZ4, with the checksums repaired in `.rrd` and MCAP). Input I
/// depends only on --seed, the reader and I. A crash is printed with the reader, the iteration,
/// the command that reproduces it and the input (base64, or a file under --crashes). At the
/// end a table gives, per reader, the executions, the distinct error messages and the time.
///
/// Example: ilirl fuzz --reader all --runs 20000 --crashes fuzz-crashes
#[derive(Debug, Args)]
pub struct FuzzArgs {
    /// Which reader to fuzz.
    #[arg(long, value_enum, default_value = "all")]
    reader: ReaderChoice,
    /// Executions per reader, 1 to 10^7.
    #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..=MAX_RUNS))]
    runs: u64,
    /// The run seed every input derives from.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// An input that takes longer is a hang (seconds, > 0, at most 3600).
    #[arg(long, default_value_t = 5.0)]
    max_secs_per_input: f64,
    /// Write each crashing input here, as READER-seedS-iterI.bin (created if missing).
    #[arg(long)]
    crashes: Option<PathBuf>,
    /// Run only input I of each reader (reproduce a crash).
    #[arg(long, conflicts_with = "replay")]
    iteration: Option<u64>,
    /// Run this file through the reader(s) instead of generated inputs.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// Show the N most frequent error messages (digits collapsed) of each reader.
    #[arg(long, default_value_t = 0)]
    show_errors: usize,
    #[arg(long, hide = true)]
    worker_start: Option<u64>,
    #[arg(long, hide = true)]
    worker_end: Option<u64>,
    #[arg(long, hide = true)]
    worker_dump: Option<u64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ReaderChoice {
    MdpJson,
    Rrd,
    Mcap,
    Urdf,
    All,
}

/// A reader under test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reader {
    MdpJson,
    Rrd,
    Mcap,
    Urdf,
}

impl Reader {
    const ALL: [Reader; 4] = [Reader::MdpJson, Reader::Rrd, Reader::Mcap, Reader::Urdf];

    fn name(self) -> &'static str {
        match self {
            Reader::MdpJson => "mdp-json",
            Reader::Rrd => "rrd",
            Reader::Mcap => "mcap",
            Reader::Urdf => "urdf",
        }
    }
}

impl ReaderChoice {
    fn readers(self) -> Vec<Reader> {
        match self {
            ReaderChoice::MdpJson => vec![Reader::MdpJson],
            ReaderChoice::Rrd => vec![Reader::Rrd],
            ReaderChoice::Mcap => vec![Reader::Mcap],
            ReaderChoice::Urdf => vec![Reader::Urdf],
            ReaderChoice::All => Reader::ALL.to_vec(),
        }
    }
}

/// The checked settings.
#[derive(Debug, Clone)]
struct FuzzConfig {
    readers: Vec<Reader>,
    runs: u64,
    seed: u64,
    max_per_input: Duration,
    crashes: Option<PathBuf>,
    iteration: Option<u64>,
    replay: Option<PathBuf>,
    show_errors: usize,
}

impl FuzzArgs {
    pub fn run(self) -> anyhow::Result<ExitCode> {
        if let Some(start) = self.worker_start {
            let [reader] = self.reader.readers()[..] else {
                bail!("a worker runs one reader");
            };
            let end = self.worker_end.unwrap_or(start.saturating_add(1));
            return worker(reader, self.seed, start..end, self.replay.as_deref())
                .map(|()| ExitCode::SUCCESS);
        }
        if let Some(i) = self.worker_dump {
            let [reader] = self.reader.readers()[..] else {
                bail!("a worker runs one reader");
            };
            return dump(reader, self.seed, i).map(|()| ExitCode::SUCCESS);
        }
        let s = self.max_secs_per_input;
        if !(s.is_finite() && s > 0.0 && s <= 3600.0) {
            bail!("--max-secs-per-input must be a number of seconds in (0, 3600], got {s}");
        }
        if let Some(i) = self.iteration
            && i >= MAX_RUNS
        {
            bail!("--iteration must be below {MAX_RUNS}, got {i}");
        }
        if let Some(path) = &self.replay {
            std::fs::metadata(path).with_context(|| format!("--replay {}", path.display()))?;
        }
        if let Some(dir) = &self.crashes {
            std::fs::create_dir_all(dir).with_context(|| format!("--crashes {}", dir.display()))?;
        }
        let config = FuzzConfig {
            readers: self.reader.readers(),
            runs: self.runs,
            seed: self.seed,
            max_per_input: Duration::from_secs_f64(s),
            crashes: self.crashes,
            iteration: self.iteration,
            replay: self.replay,
            show_errors: self.show_errors,
        };
        supervise(&config)
    }
}

// ------------------------------------------------------------------------------------------
// Inputs
// ------------------------------------------------------------------------------------------

/// A reader's seeds, checked: every one must be accepted.
struct Inputs {
    seeds: Vec<Seed>,
    corpus: Vec<Vec<u8>>,
    total_weight: u32,
}

impl Inputs {
    fn new(reader: Reader, dir: &Path) -> anyhow::Result<Inputs> {
        let seeds = corpus::seeds(reader, dir)?;
        let corpus = seeds.iter().map(|s| s.bytes.clone()).collect();
        let total_weight = seeds.iter().map(|s| s.weight).sum();
        Ok(Inputs {
            seeds,
            corpus,
            total_weight,
        })
    }

    /// Input `i`: a seed drawn by weight, mutated; with the seed's name and the edits.
    fn input(
        &self,
        reader: Reader,
        seed: u64,
        i: u64,
    ) -> (Vec<u8>, &'static str, Vec<&'static str>) {
        let mut rng = ilirl_core::seed::stream(seed, &format!("fuzz-{}", reader.name()), i);
        let mut pick = rng.gen_range(0..self.total_weight.max(1));
        let chosen = self
            .seeds
            .iter()
            .find(|s| {
                if pick < s.weight {
                    true
                } else {
                    pick -= s.weight;
                    false
                }
            })
            .or(self.seeds.first());
        let Some(chosen) = chosen else {
            return (Vec::new(), "none", Vec::new());
        };
        let mut bytes = chosen.bytes.clone();
        let edits = mutate::mutate(&mut bytes, corpus::format(reader), &self.corpus, &mut rng);
        (bytes, chosen.name, edits)
    }
}

/// A scratch directory for this worker, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    /// The scratch directory of process `pid` fuzzing `reader`.
    fn path(reader: Reader, pid: u32) -> PathBuf {
        std::env::temp_dir().join(format!("ilirl-fuzz-{}-{pid}", reader.name()))
    }

    fn new(reader: Reader) -> anyhow::Result<Scratch> {
        let dir = Scratch::path(reader, std::process::id());
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Scratch(dir))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

// ------------------------------------------------------------------------------------------
// The worker
// ------------------------------------------------------------------------------------------

/// The last panic's report (message, location, backtrace), from any thread.
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Keep panics quiet (the supervisor reports them) and remember the last one. Readers that
/// contain panics themselves install their hooks over this one and keep theirs quiet too.
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let location = info.location().map(|l| l.to_string()).unwrap_or_default();
        let backtrace = std::backtrace::Backtrace::force_capture().to_string();
        let report = format!(
            "panicked at {location}: {message}\nbacktrace (reader frames):\n{}",
            reader_frames(&backtrace)
        );
        if let Ok(mut last) = LAST_PANIC.lock() {
            *last = Some(report);
        }
    }));
}

/// The frames of a backtrace between the panic machinery and the fuzzer's own call, without
/// the standard library's source lines.
fn reader_frames(backtrace: &str) -> String {
    let mut frames: Vec<Vec<&str>> = Vec::new();
    for line in backtrace.lines() {
        let is_header = line
            .trim_start()
            .split_once(": ")
            .is_some_and(|(n, _)| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        match frames.last_mut() {
            Some(frame) if !is_header => frame.push(line),
            _ => frames.push(vec![line]),
        }
    }
    let machinery = |f: &Vec<&str>| {
        f.iter().any(|l| {
            [
                "panicking",
                "PanicHookInfo",
                "rust_begin_unwind",
                "backtrace",
                "cli/fuzz.rs",
            ]
            .iter()
            .any(|m| l.contains(m))
        })
    };
    let start = frames.iter().position(|f| !machinery(f)).unwrap_or(0);
    let kept: Vec<String> = frames
        .iter()
        .skip(start)
        .take_while(|f| !f.iter().any(|l| l.contains("cli/fuzz.rs")))
        .take(30)
        .map(|f| {
            f.iter()
                .filter(|l| !l.contains("/rustc/"))
                .copied()
                .collect::<Vec<_>>()
                .join("\n")
        })
        .collect();
    kept.join("\n")
}

/// One line of the worker's report.
fn report(line: std::fmt::Arguments) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{TAG}{line}")?;
    out.flush()?;
    Ok(())
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('\n', "\\n")
        .replace('\r', "\\r")
}

fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('n') => out.push('\n'),
            Some('r') => out.push('\r'),
            Some(other) => out.push(other),
            None => {}
        }
    }
    out
}

fn hash_of(s: &str) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    s.hash(&mut h);
    h.finish()
}

/// The message with every run of digits as `#`: messages that differ only in offsets,
/// lengths or values have one shape.
fn shape(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut in_digits = false;
    for c in message.chars() {
        if c.is_ascii_digit() {
            if !in_digits {
                out.push('#');
            }
            in_digits = true;
        } else {
            out.push(c);
            in_digits = false;
        }
    }
    out
}

/// Whether a rejection is a panic the reader contained itself (arrow or rerun panicked and
/// `ilirl_record::read` turned it into an error).
fn contained_panic(message: &str) -> bool {
    message.contains("the decoder stopped on it")
}

/// `ilirl fuzz --worker-start A --worker-end B`: build and check the seeds, then run inputs
/// A..B (or the `--replay` file once), one report line each.
fn worker(
    reader: Reader,
    seed: u64,
    range: std::ops::Range<u64>,
    replay: Option<&Path>,
) -> anyhow::Result<()> {
    install_panic_hook();
    let scratch = Scratch::new(reader)?;
    let target = target::Target::new(reader, scratch.0.join("input"));
    let inputs = match replay {
        Some(_) => None,
        None => {
            let inputs = Inputs::new(reader, &scratch.0)?;
            for s in &inputs.seeds {
                if let Err(e) = target.run(&s.bytes) {
                    bail!(
                        "the {} seed {:?} is not accepted: {e}",
                        reader.name(),
                        s.name
                    );
                }
            }
            Some(inputs)
        }
    };
    let replayed = match replay {
        Some(path) => {
            Some(std::fs::read(path).with_context(|| format!("reading {}", path.display()))?)
        }
        None => None,
    };
    report(format_args!("ready"))?;
    let mut shapes_seen = HashSet::new();
    let range = if replayed.is_some() { 0..1 } else { range };
    for i in range {
        // Building the input is the fuzzer's own code: a panic there is ours, reported as such,
        // and the worker goes on with the next input.
        let bytes = match caught(|| match (&replayed, &inputs) {
            (Some(b), _) => b.clone(),
            (None, Some(inputs)) => inputs.input(reader, seed, i).0,
            (None, None) => Vec::new(),
        }) {
            Ok(bytes) => bytes,
            Err(text) => {
                report(format_args!("g {i} {}", escape(&text)))?;
                continue;
            }
        };
        report(format_args!("s {i}"))?;
        let started = Instant::now();
        let outcome = caught(|| target.run(&bytes));
        let nanos = started.elapsed().as_nanos();
        match outcome {
            Ok(Ok(())) => report(format_args!("o {i} {nanos}"))?,
            Ok(Err(message)) => {
                let shaped = shape(&message);
                let shape_hash = hash_of(&shaped);
                if shapes_seen.insert(shape_hash) {
                    report(format_args!("x {shape_hash} {}", escape(&message)))?;
                }
                report(format_args!(
                    "e {i} {nanos} {} {shape_hash} {}",
                    hash_of(&message),
                    u8::from(contained_panic(&message))
                ))?;
            }
            Err(text) => report(format_args!("p {i} {nanos} {}", escape(&text)))?,
        }
    }
    report(format_args!("done {}", peak_rss_kib().unwrap_or(0)))?;
    Ok(())
}

/// Run `f`, catching a panic: its report (from the panic hook, else its message).
fn caught<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    if let Ok(mut last) = LAST_PANIC.lock() {
        *last = None;
    }
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|payload| {
        LAST_PANIC
            .lock()
            .ok()
            .and_then(|mut p| p.take())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_string()))
            .unwrap_or_else(|| "a panic without a message".to_string())
    })
}

/// This process's peak resident memory (Linux), KiB.
fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// `ilirl fuzz --worker-dump I`: input I's seed, edits and bytes (base64), without running it.
fn dump(reader: Reader, seed: u64, i: u64) -> anyhow::Result<()> {
    let scratch = Scratch::new(reader)?;
    let inputs = Inputs::new(reader, &scratch.0)?;
    let (bytes, from, edits) = inputs.input(reader, seed, i);
    report(format_args!(
        "d {} {} {}",
        edits.join(","),
        base64(&bytes),
        escape(from)
    ))
}

// ------------------------------------------------------------------------------------------
// The supervisor
// ------------------------------------------------------------------------------------------

#[derive(Debug)]
enum CrashKind {
    Panic(String),
    Hang,
    Abort(String),
}

#[derive(Debug)]
struct Crash {
    reader: Reader,
    /// `None` for a `--replay` file.
    iteration: Option<u64>,
    kind: CrashKind,
}

impl Crash {
    /// Where it crashed: the panic's first line with digits collapsed, or the kind.
    fn site(&self) -> String {
        match &self.kind {
            CrashKind::Panic(text) => {
                let first = text.lines().next().unwrap_or_default();
                // The location's line and column stay; the message's numbers go.
                match first.split_once(": ") {
                    Some((location, message)) => format!("{location}: {}", shape(message)),
                    None => shape(first),
                }
            }
            CrashKind::Hang => "hang".into(),
            CrashKind::Abort(status) => format!("abort {status}"),
        }
    }
}

/// What one reader's run found.
#[derive(Debug, Default)]
struct ReaderStats {
    executions: u64,
    accepted: u64,
    messages: HashSet<u64>,
    /// Shape hash -> (count, an example message).
    shapes: BTreeMap<u64, (u64, String)>,
    contained_panics: u64,
    /// Shapes of the rejections that were panics the reader contained.
    contained_shapes: std::collections::BTreeSet<u64>,
    crashes: Vec<Crash>,
    exec_secs: f64,
    wall_secs: f64,
    slowest: (u64, f64),
    peak_rss_kib: u64,
    /// Inputs the fuzzer could not build (its own code panicked): iteration (`None` for a
    /// `--replay` file) and the panic.
    harness_errors: Vec<(Option<u64>, String)>,
}

enum Event {
    Line(String),
    Closed,
}

fn spawn_worker(
    config: &FuzzConfig,
    reader: Reader,
    start: u64,
    end: u64,
) -> anyhow::Result<(Child, mpsc::Receiver<Event>)> {
    let exe = std::env::current_exe().context("finding this executable to start a worker")?;
    let mut cmd = std::process::Command::new(exe);
    cmd.args(["fuzz", "--reader", reader.name(), "--seed"])
        .arg(config.seed.to_string())
        .arg("--worker-start")
        .arg(start.to_string())
        .arg("--worker-end")
        .arg(end.to_string());
    if let Some(path) = &config.replay {
        cmd.arg("--replay").arg(path);
    }
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .context("starting a fuzz worker")?;
    let stdout = child
        .stdout
        .take()
        .context("the worker's standard output")?;
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            match line {
                Ok(l) => {
                    if tx.send(Event::Line(l)).is_err() {
                        return;
                    }
                }
                Err(_) => break,
            }
        }
        let _ = tx.send(Event::Closed);
    });
    Ok((child, rx))
}

/// Parse a report line `TAG kind fields...`; other output of the worker is passed through.
fn fields(line: &str) -> Option<(&str, Vec<&str>)> {
    let rest = line.strip_prefix(TAG)?;
    let mut parts = rest.splitn(2, ' ');
    let kind = parts.next()?;
    let tail = parts.next().unwrap_or("");
    Some((kind, tail.splitn(5, ' ').collect()))
}

fn num(fields: &[&str], i: usize) -> u64 {
    fields.get(i).and_then(|f| f.parse().ok()).unwrap_or(0)
}

fn run_reader(config: &FuzzConfig, reader: Reader) -> anyhow::Result<ReaderStats> {
    let (first, end) = match (config.iteration, &config.replay) {
        (_, Some(_)) => (0, 1),
        (Some(i), None) => (i, i + 1),
        (None, None) => (0, config.runs),
    };
    let started = Instant::now();
    let mut stats = ReaderStats::default();
    let bar = progress::bar((end - first) as usize, reader.name());
    let mut next = first;
    let mut dead = 0;
    while next < end {
        let (mut child, rx) = spawn_worker(config, reader, next, end)?;
        let mut ready = false;
        let mut current: Option<u64> = None;
        let mut done = false;
        loop {
            // Inputs get --max-secs-per-input; building the seeds and the next input are
            // ours, and get the startup allowance.
            let wait = match current {
                Some(_) => config.max_per_input,
                None => Duration::from_secs(STARTUP_SECS),
            };
            let event = match rx.recv_timeout(wait) {
                Ok(e) => e,
                Err(mpsc::RecvTimeoutError::Disconnected) => Event::Closed,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    let _ = std::fs::remove_dir_all(Scratch::path(reader, child.id()));
                    let Some(i) = current else {
                        let what = if ready { "an input" } else { "its seeds" };
                        bail!(
                            "the {} fuzz worker did not build {what} in {STARTUP_SECS} s",
                            reader.name()
                        );
                    };
                    stats.crashes.push(Crash {
                        reader,
                        iteration: config.replay.is_none().then_some(i),
                        kind: CrashKind::Hang,
                    });
                    stats.executions += 1;
                    bar.inc(1);
                    next = i + 1;
                    dead += 1;
                    break;
                }
            };
            let line = match event {
                Event::Line(l) => l,
                Event::Closed => {
                    let status = child.wait().context("waiting for a fuzz worker")?;
                    let _ = std::fs::remove_dir_all(Scratch::path(reader, child.id()));
                    if done && status.success() {
                        next = end;
                        break;
                    }
                    let Some(i) = current else {
                        bail!(
                            "the {} fuzz worker stopped before running an input ({status})",
                            reader.name()
                        );
                    };
                    stats.crashes.push(Crash {
                        reader,
                        iteration: config.replay.is_none().then_some(i),
                        kind: CrashKind::Abort(status.to_string()),
                    });
                    stats.executions += 1;
                    bar.inc(1);
                    next = i + 1;
                    dead += 1;
                    break;
                }
            };
            let Some((kind, f)) = fields(&line) else {
                // Not a report: something in the reader printed it.
                eprintln!("{}: {line}", reader.name());
                continue;
            };
            match kind {
                "ready" => ready = true,
                "s" => current = Some(num(&f, 0)),
                "o" | "e" | "p" => {
                    let i = num(&f, 0);
                    let secs = num(&f, 1) as f64 * 1e-9;
                    stats.executions += 1;
                    stats.exec_secs += secs;
                    if secs > stats.slowest.1 {
                        stats.slowest = (i, secs);
                    }
                    match kind {
                        "o" => stats.accepted += 1,
                        "e" => {
                            stats.messages.insert(num(&f, 2));
                            stats.shapes.entry(num(&f, 3)).or_default().0 += 1;
                            if f.get(4) == Some(&"1") {
                                stats.contained_panics += 1;
                                stats.contained_shapes.insert(num(&f, 3));
                            }
                        }
                        _ => {
                            let text = unescape(&f.get(2..).unwrap_or_default().join(" "));
                            stats.crashes.push(Crash {
                                reader,
                                iteration: config.replay.is_none().then_some(i),
                                kind: CrashKind::Panic(text),
                            });
                        }
                    }
                    current = None;
                    bar.inc(1);
                }
                "g" => {
                    let i = num(&f, 0);
                    let text = unescape(&f.get(1..).unwrap_or_default().join(" "));
                    stats
                        .harness_errors
                        .push((config.replay.is_none().then_some(i), text));
                    bar.inc(1);
                }
                "x" => {
                    let example = unescape(&f.get(1..).unwrap_or_default().join(" "));
                    let entry = stats.shapes.entry(num(&f, 0)).or_default();
                    if entry.1.is_empty() {
                        entry.1 = example;
                    }
                }
                "done" => {
                    stats.peak_rss_kib = stats.peak_rss_kib.max(num(&f, 0));
                    done = true;
                }
                _ => {}
            }
        }
        if dead >= MAX_DEAD_WORKERS && next < end {
            eprintln!(
                "{}: stopping after {dead} hangs or aborts, at input {next} of {end}",
                reader.name()
            );
            break;
        }
    }
    bar.finish_and_clear();
    stats.wall_secs = started.elapsed().as_secs_f64();
    Ok(stats)
}

fn supervise(config: &FuzzConfig) -> anyhow::Result<ExitCode> {
    let mut all = Vec::new();
    for &reader in &config.readers {
        let what = match (&config.replay, config.iteration) {
            (Some(p), _) => format!("{}", p.display()),
            (None, Some(i)) => format!("input {i}"),
            (None, None) => format!("{} inputs", config.runs),
        };
        eprintln!("fuzz {}: {what}, seed {}", reader.name(), config.seed);
        let stats = run_reader(config, reader)?;
        // One full description per crash site (panic location and message, digits collapsed;
        // or hang; or abort), the other inputs that crashed there listed by iteration.
        let mut sites: Vec<(String, Vec<&Crash>)> = Vec::new();
        for crash in &stats.crashes {
            let site = crash.site();
            match sites.iter_mut().find(|(s, _)| *s == site) {
                Some((_, crashes)) => crashes.push(crash),
                None => sites.push((site, vec![crash])),
            }
        }
        for (n, (_, crashes)) in sites.iter().enumerate() {
            let Some(first) = crashes.first() else {
                continue;
            };
            if n < SHOWN_CRASHES {
                describe(config, first)?;
            }
            if crashes.len() > 1 {
                let others: Vec<String> = crashes
                    .iter()
                    .skip(1)
                    .map(|c| c.iteration.map_or("replay".into(), |i| i.to_string()))
                    .collect();
                outln!("  the same crash at iterations {}", others.join(", "))?;
            }
        }
        if sites.len() > SHOWN_CRASHES {
            outln!(
                "... and {} more crash sites of {}",
                sites.len() - SHOWN_CRASHES,
                reader.name()
            )?;
        }
        describe_harness_errors(config, reader, &stats.harness_errors)?;
        all.push((reader, stats));
    }
    outln!(
        "| reader | executions | accepted | distinct errors | error shapes | contained panics | crashes | time (s) | in reader (s) | slowest input (ms) | peak memory (MiB) |"
    )?;
    outln!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    let mut crashed = false;
    for (reader, s) in &all {
        crashed |= !s.crashes.is_empty();
        outln!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1} (input {}) | {:.0} |",
            reader.name(),
            s.executions,
            s.accepted,
            s.messages.len(),
            s.shapes.len(),
            s.contained_panics,
            s.crashes.len(),
            s.wall_secs,
            s.exec_secs,
            s.slowest.1 * 1e3,
            s.slowest.0,
            s.peak_rss_kib as f64 / 1024.0
        )?;
    }
    if config.show_errors > 0 {
        for (reader, s) in &all {
            let mut shapes: Vec<&(u64, String)> = s.shapes.values().collect();
            shapes.sort_by_key(|s| std::cmp::Reverse(s.0));
            outln!(
                "\n{}: the {} most frequent errors",
                reader.name(),
                config.show_errors.min(shapes.len())
            )?;
            for (count, example) in shapes.into_iter().take(config.show_errors) {
                let one_line = example.replace('\n', " ");
                let short: String = one_line.chars().take(200).collect();
                outln!("{count:>7}  {short}")?;
            }
            if !s.contained_shapes.is_empty() {
                outln!(
                    "{}: panics the reader contained (rejected with an error)",
                    reader.name()
                )?;
                for hash in &s.contained_shapes {
                    if let Some((count, example)) = s.shapes.get(hash) {
                        let short: String = example.replace('\n', " ").chars().take(300).collect();
                        outln!("{count:>7}  {short}")?;
                    }
                }
            }
        }
    }
    let harness_errors: usize = all.iter().map(|(_, s)| s.harness_errors.len()).sum();
    if harness_errors > 0 {
        let inputs = if harness_errors == 1 {
            "input"
        } else {
            "inputs"
        };
        bail!(
            "{harness_errors} {inputs} could not be built and were not run (a bug in \
             `ilirl fuzz`; see HARNESS ERROR above)"
        );
    }
    Ok(if crashed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Print the inputs of `reader` the fuzzer could not build: the first ones in full, then the
/// others' iterations.
fn describe_harness_errors(
    config: &FuzzConfig,
    reader: Reader,
    errors: &[(Option<u64>, String)],
) -> anyhow::Result<()> {
    let name = reader.name();
    for (iteration, text) in errors.iter().take(SHOWN_CRASHES) {
        let which = match iteration {
            Some(i) => format!("seed {}, iteration {i}", config.seed),
            None => "the --replay file".to_string(),
        };
        outln!(
            "HARNESS ERROR: reader {name}, {which}: building the input panicked (a bug in \
             `ilirl fuzz`; the reader did not run it)"
        )?;
        for line in text.lines() {
            outln!("    {line}")?;
        }
        if let Some(i) = iteration {
            outln!(
                "  reproduce: ilirl fuzz --reader {name} --seed {} --iteration {i}",
                config.seed
            )?;
        }
    }
    if errors.len() > SHOWN_CRASHES {
        let others: Vec<String> = errors
            .iter()
            .skip(SHOWN_CRASHES)
            .map(|(i, _)| i.map_or("replay".into(), |i| i.to_string()))
            .collect();
        outln!(
            "  {name}: inputs not built also at iterations {}",
            others.join(", ")
        )?;
    }
    Ok(())
}

/// Print a crash: reader, iteration, what happened, how to reproduce it, the input.
fn describe(config: &FuzzConfig, crash: &Crash) -> anyhow::Result<()> {
    let reader = crash.reader.name();
    let what = match &crash.kind {
        CrashKind::Panic(_) => "panic".to_string(),
        CrashKind::Hang => format!(
            "hang (no answer in {} s)",
            config.max_per_input.as_secs_f64()
        ),
        CrashKind::Abort(status) => format!("abort (the worker died: {status})"),
    };
    outln!(
        "CRASH {what}: reader {reader}, {}",
        match crash.iteration {
            Some(i) => format!("seed {}, iteration {i}", config.seed),
            None => "the --replay file".to_string(),
        }
    )?;
    if let CrashKind::Panic(text) = &crash.kind {
        for line in text.lines() {
            outln!("    {line}")?;
        }
    }
    let Some(i) = crash.iteration else {
        return Ok(());
    };
    outln!(
        "  reproduce: ilirl fuzz --reader {reader} --seed {} --iteration {i}",
        config.seed
    )?;
    let (from, edits, bytes) = dumped_input(crash.reader, config.seed, i)?;
    outln!(
        "  input: {} bytes, seed {from:?}, edits {edits}",
        bytes.len()
    )?;
    let dir = match &config.crashes {
        Some(dir) => Some(dir.clone()),
        None if bytes.len() > MAX_PRINTED_BYTES => {
            Some(std::env::temp_dir().join("ilirl-fuzz-crashes"))
        }
        None => None,
    };
    match dir {
        Some(dir) => {
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            let path = dir.join(format!("{reader}-seed{}-iter{i}.bin", config.seed));
            ilirl_io::atomic::write_bytes(&path, &bytes)?;
            outln!(
                "  written to {} (replay: ilirl fuzz --reader {reader} --replay {})",
                path.display(),
                path.display()
            )?;
        }
        None => outln!("  base64: {}", base64(&bytes))?,
    }
    Ok(())
}

/// Input `i` of `reader`, from a fresh worker: (seed name, edits, bytes).
fn dumped_input(reader: Reader, seed: u64, i: u64) -> anyhow::Result<(String, String, Vec<u8>)> {
    let exe = std::env::current_exe().context("finding this executable")?;
    let out = std::process::Command::new(exe)
        .args(["fuzz", "--reader", reader.name(), "--seed"])
        .arg(seed.to_string())
        .arg("--worker-dump")
        .arg(i.to_string())
        .stderr(Stdio::inherit())
        .output()
        .context("regenerating a crashing input")?;
    let text = String::from_utf8_lossy(&out.stdout);
    for line in text.lines() {
        if let Some(tail) = line.strip_prefix(TAG).and_then(|l| l.strip_prefix("d ")) {
            let f: Vec<&str> = tail.splitn(3, ' ').collect();
            let edits = f.first().copied().unwrap_or("").to_string();
            let bytes = unbase64(f.get(1).copied().unwrap_or(""))
                .context("the worker's dump is not base64")?;
            let from = unescape(f.get(2).copied().unwrap_or(""));
            return Ok((from, edits, bytes));
        }
    }
    bail!(
        "the worker did not dump input {i} of {} ({})",
        reader.name(),
        out.status
    )
}

const BASE64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk.first().copied().unwrap_or(0),
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(char::from(BASE64[((n >> (18 - 6 * k)) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn unbase64(text: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0);
    for c in text.bytes().filter(|&c| c != b'=') {
        let v = BASE64.iter().position(|&b| b == c)? as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips() {
        for n in 0..20 {
            let bytes: Vec<u8> = (0..n).map(|i| (i * 37 + 11) as u8).collect();
            assert_eq!(unbase64(&base64(&bytes)).unwrap(), bytes);
        }
        assert_eq!(base64(b"foob"), "Zm9vYg==");
    }

    #[test]
    fn shapes_collapse_digits_and_escapes_round_trip() {
        assert_eq!(shape("byte 123 of 45"), "byte # of #");
        let s = "a\\b\nc\rd";
        assert_eq!(unescape(&escape(s)), s);
    }

    #[test]
    fn caught_returns_the_value_or_the_panic_message() {
        assert_eq!(caught(|| 5), Ok(5));
        let text = caught(|| -> u8 { panic!("boom") }).unwrap_err();
        assert!(text.contains("boom"), "{text}");
        let n = 7;
        let text = caught(|| -> u8 { panic!("boom {n}") }).unwrap_err();
        assert!(text.contains("boom 7"), "{text}");
    }
}
