//! Damaged recordings: truncated copies, flipped bits in the headers, in the payloads, with and
//! without ilirl's checksum. `ilirl check` must refuse each (exit 2, naming the file), never
//! pass it and never panic or abort; `--allow-truncated` reads the intact part and says how
//! much that was.

use std::path::{Path, PathBuf};
use std::process::Output;

use ilirl_record::read::{Checksum, Completeness, Damage, RrdScalars};
use rand::Rng;

use crate::common::{ilirl, tempdir};

const EXPECT: [&str; 4] = [
    "--expect",
    "max(metrics/random/feature_error) >= 0",
    "--expect",
    "last(final/random/reward_error_mean) >= 0",
];

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr)
}

/// A small recording written by the binary, and its bytes.
fn recording(dir: &Path) -> (PathBuf, Vec<u8>) {
    let rrd = dir.join("x.rrd");
    let out = ilirl(&[
        "experiment",
        "--env",
        "hanoi",
        "--seeds",
        "2",
        "--out",
        rrd.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let bytes = std::fs::read(&rrd).unwrap();
    (rrd, bytes)
}

fn check(path: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["check", path.to_str().unwrap()];
    args.extend(EXPECT);
    args.extend(extra);
    ilirl(&args)
}

/// Exit 2 with the file named; no table, no pass, no panic, no failed allocation.
fn assert_refused(o: &Output, name: &str, what: &str) {
    let t = text(o);
    assert_eq!(o.status.code(), Some(2), "{what}: {t}");
    assert!(t.contains(name), "{what}: the message names {name}: {t}");
    for bad in ["passed", "panicked", "memory allocation", "RUST_BACKTRACE"] {
        assert!(!t.contains(bad), "{what}: {bad:?} in {t}");
    }
}

/// The message frames `(offset, kind, payload length)` up to the end marker.
fn frames(bytes: &[u8]) -> Vec<(usize, u64, usize)> {
    let word = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
    let mut out = Vec::new();
    let mut at = 12;
    loop {
        let (kind, len) = (word(at), word(at + 8) as usize);
        out.push((at, kind, len));
        if kind == 0 {
            return out;
        }
        at += 16 + len;
    }
}

/// The byte range of the checksum message (the last data message).
fn checksum_message(bytes: &[u8]) -> std::ops::Range<usize> {
    let &(at, _, len) = frames(bytes).iter().rev().find(|f| f.1 == 2).unwrap();
    at..at + 16 + len
}

/// A recording written by rerun's own file sink (as by an older ilirl): the same entities,
/// no ilirl checksum.
fn rerun_written(path: &Path) -> Vec<u8> {
    let rec = rerun::RecordingStreamBuilder::new("other")
        .recording_id("rrd-integrity-test")
        .save(path)
        .unwrap();
    rec.set_log_time_enabled(false);
    let mut rng = ilirl_core::seed::stream(17, "rrd-values", 0);
    let entities = [
        "metrics/random/feature_error",
        "final/random/reward_error_mean",
    ]
    .into_iter()
    .map(String::from)
    .chain((0..30).map(|i| format!("seeds/random/{i:03}/feature_error")));
    for entity in entities {
        let values: Vec<f64> = (0..80).map(|_| rng.gen_range(0.0..3.0)).collect();
        let steps = rerun::TimeColumn::new_sequence("step", 0..values.len() as i64);
        let columns = rerun::Scalars::new(values)
            .columns_of_unit_batches()
            .unwrap();
        rec.send_columns(entity, [steps], columns).unwrap();
    }
    rec.flush_blocking().unwrap();
    drop(rec);
    std::fs::read(path).unwrap()
}

fn flipped(bytes: &[u8], at: usize, bit: u32) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at] ^= 1 << bit;
    b
}

#[test]
fn an_intact_recording_passes_with_its_checksum_verified() {
    let dir = tempdir().unwrap();
    let (rrd, bytes) = recording(dir.path());
    let scalars = RrdScalars::open(&rrd).unwrap();
    let integrity = scalars.integrity();
    assert!(integrity.is_complete());
    assert_eq!(integrity.read_bytes, bytes.len() as u64);
    assert_eq!(
        integrity.checksum,
        Checksum::Verified {
            covered_bytes: checksum_message(&bytes).start as u64
        }
    );
    assert!(scalars.paths().iter().all(|p| !p.starts_with("__")));
    let out = check(&rrd, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("2 passed, 0 failed"));
    assert!(!text(&out).contains("incomplete"), "{}", text(&out));
}

#[test]
fn every_truncated_copy_is_refused_and_allow_truncated_reads_the_intact_part() {
    let dir = tempdir().unwrap();
    let (rrd, bytes) = recording(dir.path());
    let n = bytes.len();
    let cut = dir.path().join("cut.rrd");
    let mut lengths: Vec<usize> = (0..20).map(|i| n * i / 20).collect();
    lengths.extend([1, 4, 11, 12, 13, 27, 28, 29, n - 33, n - 32, n - 31, n - 1]);
    for &len in &lengths {
        std::fs::write(&cut, &bytes[..len]).unwrap();
        assert_refused(&check(&cut, &[]), "cut.rrd", &format!("{len} of {n} bytes"));
    }
    eprintln!(
        "{} truncated copies of {n} bytes: all refused",
        lengths.len()
    );

    // Cut inside the stream footer: every message is whole and the checksum verifies.
    std::fs::write(&cut, &bytes[..n - 20]).unwrap();
    let out = check(&cut, &["--allow-truncated"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let t = text(&out);
    let intact = check(&rrd, &[]);
    let table = String::from_utf8_lossy(&intact.stdout).into_owned();
    assert!(t.contains(&table[..table.find("2 passed").unwrap()]), "{t}");
    assert!(
        t.contains(&format!("of {} bytes", n - 20)) && t.contains("checksum verified"),
        "says how much was read: {t}"
    );

    // Cut at 45%, before the checksum message (the footer is the last 40% of the file): the
    // messages before the cut, their series as in the whole file.
    let whole = RrdScalars::open(&rrd).unwrap();
    std::fs::write(&cut, &bytes[..n * 45 / 100]).unwrap();
    let part = RrdScalars::open_with(&cut, Completeness::AllowDamaged).unwrap();
    let i = part.integrity();
    assert!(
        i.messages > 0 && i.read_bytes <= (n * 45 / 100) as u64,
        "{i:?}"
    );
    assert!(matches!(i.damage, Some(Damage::Cut { .. })), "{i:?}");
    assert_eq!(i.checksum, Checksum::NotReached);
    assert!(!part.paths().is_empty());
    for p in part.paths() {
        assert_eq!(part.series(p).unwrap(), whole.series(p).unwrap(), "{p}");
    }
    let listed = ilirl(&[
        "check",
        cut.to_str().unwrap(),
        "--list",
        "--allow-truncated",
    ]);
    assert_eq!(listed.status.code(), Some(0), "{}", text(&listed));
    let warning = String::from_utf8_lossy(&listed.stderr);
    assert!(
        warning.contains(&format!(
            "read {} messages, {} of {} bytes",
            i.messages,
            i.read_bytes,
            n * 45 / 100
        )),
        "{warning}"
    );
}

#[test]
fn flipped_bits_in_the_headers_and_the_footer_are_refused() {
    let dir = tempdir().unwrap();
    let (_, bytes) = recording(dir.path());
    let n = bytes.len();
    let bad = dir.path().join("flip.rrd");
    let mut rng = ilirl_core::seed::stream(7, "rrd-flips", 0);
    // Every bit of the stream header; a bit of every byte of the first three message
    // headers, of the end marker's header and of the stream footer.
    let mut flips: Vec<(usize, u32)> = (0..12 * 8).map(|b| (b / 8, (b % 8) as u32)).collect();
    let fr = frames(&bytes);
    let end = fr.last().unwrap().0;
    for start in fr.iter().take(3).map(|f| f.0).chain([end]) {
        flips.extend((start..start + 16).map(|at| (at, rng.gen_range(0..8))));
    }
    flips.extend((n - 32..n).map(|at| (at, rng.gen_range(0..8))));
    for &(at, bit) in &flips {
        std::fs::write(&bad, flipped(&bytes, at, bit)).unwrap();
        assert_refused(
            &check(&bad, &[]),
            "flip.rrd",
            &format!("bit {bit} of byte {at}"),
        );
        // Not even --allow-truncated makes them pass silently: refused, or read in part with
        // the damage said.
        let out = check(&bad, &["--allow-truncated"]);
        let t = text(&out);
        assert!(
            out.status.code() == Some(2) || t.contains("incomplete or corrupt"),
            "bit {bit} of byte {at}: {t}"
        );
        assert!(
            !t.contains("panicked") && !t.contains("memory allocation"),
            "{t}"
        );
    }
    eprintln!("{} header and footer flips: all refused", flips.len());
}

#[test]
fn flipped_bits_in_the_payloads_are_caught_by_the_checksum() {
    let dir = tempdir().unwrap();
    let (rrd, bytes) = recording(dir.path());
    let intact = check(&rrd, &[]).stdout;
    let own = checksum_message(&bytes);
    let bad = dir.path().join("flip.rrd");
    let mut rng = ilirl_core::seed::stream(11, "rrd-flips", 0);
    let (mut refused, mut harmless) = (0, 0);
    for _ in 0..150 {
        let (at, bit) = (rng.gen_range(12..bytes.len()), rng.gen_range(0..8));
        std::fs::write(&bad, flipped(&bytes, at, bit)).unwrap();
        let out = check(&bad, &[]);
        if own.contains(&at) && out.status.code() == Some(0) {
            // The checksum message itself is not covered: a flip there that still reads
            // changes no logged value.
            assert_eq!(out.stdout, intact, "bit {bit} of byte {at}");
            harmless += 1;
        } else {
            assert_refused(&out, "flip.rrd", &format!("bit {bit} of byte {at}"));
            refused += 1;
        }
    }
    eprintln!("150 payload flips: {refused} refused, {harmless} in the checksum message itself");
    assert!(refused >= 140, "{refused}");
}

#[test]
fn without_the_checksum_payload_flips_never_crash_the_reader() {
    let dir = tempdir().unwrap();
    let path = dir.path().join("old.rrd");
    let old = rerun_written(&path);
    let out = check(&path, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(
        text(&out).contains("carries no ilirl checksum"),
        "{}",
        text(&out)
    );
    let intact = out.stdout;
    let scalars = RrdScalars::open(&path).unwrap();
    assert_eq!(scalars.integrity().checksum, Checksum::Absent);

    // Rerun keeps no checksum over its data messages: a flip that still decodes can change a
    // value unseen. What is asked here is that every flip is refused or read, never a crash.
    let bad = dir.path().join("flip.rrd");
    let mut rng = ilirl_core::seed::stream(13, "rrd-flips", 0);
    let (mut refused, mut same, mut changed) = (0, 0, 0);
    for _ in 0..150 {
        let (at, bit) = (rng.gen_range(12..old.len()), rng.gen_range(0..8));
        std::fs::write(&bad, flipped(&old, at, bit)).unwrap();
        let out = check(&bad, &[]);
        let t = text(&out);
        assert!(
            !t.contains("panicked") && !t.contains("memory allocation"),
            "{t}"
        );
        match out.status.code() {
            Some(2) => {
                assert!(t.contains("flip.rrd"), "{t}");
                refused += 1;
            }
            Some(0 | 1) if out.stdout == intact => same += 1,
            Some(0 | 1) => changed += 1,
            other => panic!("bit {bit} of byte {at}: exit {other:?}: {t}"),
        }
    }
    eprintln!(
        "150 flips without a checksum: {refused} refused, {same} read with the same results, {changed} read with changed results (undetectable)"
    );
}
