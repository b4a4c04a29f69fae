//! Output files when writing fails or the run is stopped: a full device or file system, a
//! directory that cannot be made, SIGINT / SIGTERM / SIGKILL during `paper --out`. Errors name
//! the file and the operating system's cause, nothing hangs, and no partial file is left (or,
//! after SIGKILL, the next run removes it).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::tempdir;

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Wait for `child` at most `secs`; a run that does not end is killed and fails the test.
fn wait_bounded(child: &mut Child, secs: u64, what: &str) -> ExitStatus {
    let until = Instant::now() + Duration::from_secs(secs);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if Instant::now() > until {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {secs} s (hung)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Run the binary with `args`, failing the test if it takes more than a minute.
fn ilirl_bounded(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ilirl"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_bounded(&mut child, 60, &args.join(" "));
    child.wait_with_output().unwrap()
}

/// Exit 2, the file and the cause named.
fn assert_names(o: &Output, file: &str, cause: &str) {
    let t = text(o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains(file) && t.contains(cause),
        "names {file} and {cause:?}: {t}"
    );
    assert!(
        !t.contains("panicked") && !t.contains("shut down prematurely"),
        "{t}"
    );
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_device_names_the_file_and_the_cause_and_stays_a_device() {
    use std::os::unix::fs::FileTypeExt;
    let full = Path::new("/dev/full");
    let hanoi = ["experiment", "--env", "hanoi", "--seeds", "1"];
    let summary = ilirl_bounded(&[&hanoi[..], &["--summary", "/dev/full"]].concat());
    assert_names(&summary, "/dev/full", "No space left on device");
    let recording = ilirl_bounded(&[&hanoi[..], &["--out", "/dev/full"]].concat());
    assert_names(&recording, "/dev/full", "No space left on device");
    let export = ilirl_bounded(&["mdp", "export", "grid1", "--out", "/dev/full"]);
    assert_names(&export, "/dev/full", "No space left on device");
    assert!(
        std::fs::metadata(full)
            .unwrap()
            .file_type()
            .is_char_device()
    );
    let dev = entries(Path::new("/dev"));
    assert!(
        !dev.iter().any(|n| n.starts_with(".full.partial-")),
        "{dev:?}"
    );
}

#[test]
fn a_directory_that_cannot_be_made_names_the_file_and_the_cause() {
    let dir = tempdir().unwrap();
    let file = dir.path().join("file");
    std::fs::write(&file, b"a file, not a directory").unwrap();
    let rrd = file.join("x.rrd");
    let json = file.join("s.json");
    let out = ilirl_bounded(&[
        "experiment",
        "--env",
        "hanoi",
        "--seeds",
        "1",
        "--out",
        s(&rrd),
    ]);
    // The cause as the system words it: creating `file/` where a file is.
    assert_names(&out, "x.rrd", "creating directory");
    assert!(text(&out).contains("(os error"), "{}", text(&out));
    let out = ilirl_bounded(&[
        "experiment",
        "--env",
        "hanoi",
        "--seeds",
        "1",
        "--summary",
        s(&json),
    ]);
    assert_names(&out, "s.json", "creating directory");
    let out = ilirl_bounded(&["mdp", "export", "grid1", "--out", s(&json)]);
    assert_names(&out, "s.json", "(os error");
    // A directory is not a file to replace.
    let out = ilirl_bounded(&["mdp", "export", "grid1", "--out", s(dir.path())]);
    assert_names(&out, s(dir.path()), "is a directory");
    assert_eq!(entries(dir.path()), ["file"]);
}

/// A 64 KiB tmpfs mounted for the test, unmounted when dropped.
struct SmallFs(PathBuf);

/// Set to 1 (CI does, as root) to make a tmpfs that cannot be mounted a failure, not a skip.
const REQUIRE_MOUNT: &str = "ILIRL_REQUIRE_MOUNT";

impl SmallFs {
    /// `None` (and a message saying why the test is skipped) where mounting is not permitted;
    /// a panic instead under `ILIRL_REQUIRE_MOUNT=1`.
    fn mount(dir: &Path) -> Option<SmallFs> {
        let at = dir.join("small");
        std::fs::create_dir_all(&at).unwrap();
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs", s(&at)])
            .output();
        let why = match out {
            Ok(o) if o.status.success() => return Some(SmallFs(at)),
            Ok(o) => format!(
                "cannot mount a small tmpfs ({}): run as root for the full-disk test",
                String::from_utf8_lossy(&o.stderr).trim()
            ),
            Err(e) => format!("cannot run mount ({e}): the full-disk test needs it"),
        };
        assert!(
            std::env::var_os(REQUIRE_MOUNT).is_none_or(|v| v != "1"),
            "{REQUIRE_MOUNT}=1 and {why}"
        );
        eprintln!("SKIPPED: {why}");
        None
    }

    fn remount(&self, options: &str) -> bool {
        Command::new("mount")
            .args(["-o", options, s(&self.0)])
            .status()
            .is_ok_and(|st| st.success())
    }
}

impl Drop for SmallFs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_file_system_fails_at_once_names_the_file_and_leaves_nothing() {
    let dir = tempdir().unwrap();
    let Some(fs) = SmallFs::mount(dir.path()) else {
        return;
    };
    let small = fs.0.clone();
    // A recording of about 150 KiB does not fit in 64 KiB. Thirteen tries: rerun's own file
    // sink deadlocked on some.
    for i in 0..13 {
        let rrd = small.join("x.rrd");
        let out = ilirl_bounded(&[
            "experiment",
            "--env",
            "hanoi",
            "--seeds",
            "2",
            "--out",
            s(&rrd),
        ]);
        assert_names(&out, "x.rrd", "No space left on device");
        assert!(entries(&small).is_empty(), "try {i}: {:?}", entries(&small));
    }
    // The summary and the MDP export on a file system with no room left.
    let filler = small.join("filler");
    let chunk = vec![7u8; 4096];
    let mut f = std::fs::File::create(&filler).unwrap();
    while std::io::Write::write_all(&mut f, &chunk).is_ok() {}
    drop(f);
    let json = small.join("s.json");
    let out = ilirl_bounded(&[
        "experiment",
        "--env",
        "hanoi",
        "--seeds",
        "1",
        "--summary",
        s(&json),
    ]);
    assert_names(&out, "s.json", "No space left on device");
    let out = ilirl_bounded(&["mdp", "export", "grid1", "--out", s(&json)]);
    assert_names(&out, "s.json", "No space left on device");
    assert_eq!(entries(&small), ["filler"]);
    // Read-only: the temporary file cannot be made beside the target.
    std::fs::remove_file(&filler).unwrap();
    if fs.remount("remount,ro") {
        let out = ilirl_bounded(&["mdp", "export", "grid1", "--out", s(&json)]);
        assert_names(&out, "s.json", "Read-only file system");
        let out = ilirl_bounded(&[
            "experiment",
            "--env",
            "hanoi",
            "--seeds",
            "1",
            "--out",
            s(&small.join("x.rrd")),
        ]);
        assert_names(&out, "x.rrd", "Read-only file system");
    }
}

/// `ilirl paper --seeds 50 --out DIR/p.rrd`, started; waits until its partial file exists.
fn paper_writing(dir: &Path) -> (Child, PathBuf) {
    let child = Command::new(env!("CARGO_BIN_EXE_ilirl"))
        .args(["paper", "--seeds", "50", "--out", s(&dir.join("p.rrd"))])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let partial = dir.join(format!(".p.rrd.partial-{}", child.id()));
    let until = Instant::now() + Duration::from_secs(60);
    while !partial.exists() {
        assert!(Instant::now() < until, "no partial file after 60 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    (child, partial)
}

fn kill(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

#[test]
fn sigint_and_sigterm_remove_the_partial_recording_and_exit_130_and_143() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tempdir().unwrap();
        let (mut child, partial) = paper_writing(dir.path());
        kill(&child, signal);
        let status = wait_bounded(&mut child, 30, signal);
        assert_eq!(status.code(), Some(code), "SIG{signal}");
        assert!(!partial.exists(), "SIG{signal} left {}", partial.display());
        assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
    }
}

#[test]
fn after_sigkill_the_next_run_removes_stale_partial_files_of_its_output() {
    let dir = tempdir().unwrap();
    let (mut child, killed) = paper_writing(dir.path());
    kill(&child, "KILL");
    let status = wait_bounded(&mut child, 30, "SIGKILL");
    assert_eq!(status.code(), None, "killed by the signal");
    assert!(
        killed.exists(),
        "SIGKILL cannot be caught: the partial file stays"
    );
    // A dead PID (above any pid_max), a live one (this test), another output's.
    let dead = dir.path().join(".p.rrd.partial-999999999");
    let live = dir
        .path()
        .join(format!(".p.rrd.partial-{}", std::process::id()));
    let other = dir.path().join(".q.rrd.partial-999999999");
    for p in [&dead, &live, &other] {
        std::fs::write(p, b"stale").unwrap();
    }
    let out = ilirl_bounded(&[
        "experiment",
        "--env",
        "hanoi",
        "--seeds",
        "1",
        "--out",
        s(&dir.path().join("p.rrd")),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        !killed.exists() && !dead.exists(),
        "{:?}",
        entries(dir.path())
    );
    assert!(live.exists() && other.exists(), "{:?}", entries(dir.path()));
    let live_name = live.file_name().unwrap().to_string_lossy().into_owned();
    assert_eq!(
        entries(dir.path()),
        [
            live_name,
            ".q.rrd.partial-999999999".to_string(),
            "p.rrd".to_string()
        ]
    );
}
