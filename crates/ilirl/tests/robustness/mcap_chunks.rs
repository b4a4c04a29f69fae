//! Damaged MCAP recordings: every chunk of a recording written by our own writer gets bits
//! flipped at a deterministic sweep of positions (header fields, compressed data, CRC), and
//! each case must return, Ok or an error, within a bounded time, never hang or panic.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ilirl_io::mcap_ros2::{self, Episode, EpisodeKind, EpisodeMeta, JointSample, RecordingInfo};

const NAMES: [&str; 7] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];

/// Far above one decode of this small file (a few milliseconds), far below a hang.
const TIMEOUT: Duration = Duration::from_secs(10);

/// A recording of `n` samples on smooth joint paths, written by our writer.
fn recording(n: u64) -> Vec<u8> {
    let info = RecordingInfo {
        joint_names: &NAMES,
        frame_id: "panda_link0",
        seed: 7,
        generator: "ilirl robustness test",
    };
    let sample = |i: u64| {
        let t = i as f64 * 0.01;
        JointSample {
            stamp_ns: 1_000_000_000 + i * 10_000_000,
            position: (0..7).map(|j| (t + j as f64).sin()).collect(),
            velocity: (0..7).map(|j| (t + j as f64).cos()).collect(),
            effort: vec![],
        }
    };
    let episode = Episode {
        meta: EpisodeMeta {
            id: 0,
            kind: EpisodeKind::Demonstration,
            ball_in_cup: true,
            start_ns: 1_000_000_000,
            end_ns: 1_000_000_000 + (n - 1) * 10_000_000,
        },
        joints: (0..n).map(sample).collect(),
        ball: vec![],
    };
    mcap_ros2::encode(&info, &[episode]).unwrap()
}

/// The byte ranges of the top-level chunk records (opcode 0x06), after the 8-byte magic.
fn chunk_ranges(bytes: &[u8]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() - 8 {
        let opcode = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if opcode == 0x06 {
            out.push(at..at + 9 + len);
        }
        at += 9 + len;
    }
    out
}

/// Decode `bytes` on a worker thread; the outcome (`Ok(true)` decoded, `Ok(false)` an error
/// value) and the time taken, or `Err` naming a hang or a panic.
fn decode_bounded(bytes: Vec<u8>) -> Result<(bool, Duration), String> {
    let (tx, rx) = mpsc::channel();
    let started = Instant::now();
    let worker = std::thread::spawn(move || {
        let ok = mcap_ros2::decode(&bytes, &NAMES).is_ok();
        let _ = tx.send(ok);
    });
    match rx.recv_timeout(TIMEOUT) {
        Ok(ok) => {
            let _ = worker.join();
            Ok((ok, started.elapsed()))
        }
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("no answer within {TIMEOUT:?}")),
        Err(mpsc::RecvTimeoutError::Disconnected) => Err("the decoder panicked".to_owned()),
    }
}

/// The same messages as `ours`, rewritten as a user's tool might: `compression`, small
/// chunks, and no chunk or data-section CRCs, so damage inside a chunk reaches the
/// decompressor and the record parser instead of failing a CRC.
fn without_crcs(ours: &[u8], compression: mcap::Compression) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(Some(compression))
        .chunk_size(Some(8 << 10))
        .calculate_chunk_crcs(false)
        .calculate_data_section_crc(false)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let mut channels = BTreeMap::new();
    for m in mcap::MessageStream::new(ours).unwrap() {
        let m = m.unwrap();
        let id = *channels.entry(m.channel.id).or_insert_with(|| {
            let schema = m.channel.schema.as_ref().unwrap();
            let s = w
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .unwrap();
            w.add_channel(
                s,
                &m.channel.topic,
                &m.channel.message_encoding,
                &BTreeMap::new(),
            )
            .unwrap()
        });
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header, &m.data).unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

/// Flip one bit at a deterministic sweep of positions in every chunk of `bytes`: every byte
/// of the chunk header and the first records, then every `stride`-th byte, the bit walking
/// through the byte. Returns (cases, chunks, error values, slowest decode).
fn sweep(bytes: &[u8], stride: usize) -> (usize, usize, usize, Duration) {
    assert!(mcap_ros2::decode(bytes, &NAMES).is_ok());
    let chunks = chunk_ranges(bytes);
    assert!(!chunks.is_empty());
    let (mut cases, mut errors, mut slowest) = (0, 0, Duration::ZERO);
    let mut failures = Vec::new();
    for chunk in &chunks {
        let header_end = (chunk.start + 128).min(chunk.end);
        let positions = (chunk.start..header_end).chain((header_end..chunk.end).step_by(stride));
        for (k, at) in positions.enumerate() {
            let mut damaged = bytes.to_vec();
            damaged[at] ^= 1 << (k % 8);
            cases += 1;
            match decode_bounded(damaged) {
                Ok((ok, took)) => {
                    errors += usize::from(!ok);
                    slowest = slowest.max(took);
                }
                Err(why) => failures.push(format!("byte {at} bit {}: {why}", k % 8)),
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    (cases, chunks.len(), errors, slowest)
}

#[test]
fn bit_flips_in_every_chunk_return_in_bounded_time() {
    let (cases, chunks, errors, slowest) = sweep(&recording(3000), 97);
    eprintln!("ours: {cases} flips in {chunks} chunks, {errors} errors, slowest {slowest:?}");
    assert!(cases > 1000);
    // Our writer stores the data section's CRC (and each chunk's), and the reader validates
    // them: every flipped bit inside a chunk, which lies in the data section, is an error
    // (1453 of 1453 flips when measured), whether or not the chunk's own fields notice it.
    assert_eq!(errors, cases, "a damaged chunk decoded despite the CRCs");
}

#[test]
fn bit_flips_in_chunks_without_crcs_return_in_bounded_time() {
    let ours = recording(400);
    for compression in [mcap::Compression::Zstd, mcap::Compression::Lz4] {
        let bytes = without_crcs(&ours, compression);
        let (cases, chunks, errors, slowest) = sweep(&bytes, 13);
        eprintln!(
            "{compression:?} without CRCs: {cases} flips in {chunks} chunks, {errors} errors, \
             slowest {slowest:?}"
        );
        assert!(chunks > 3);
        // Without CRCs the damage reaches the decompressor and the record parser: they
        // refuse some flips (header fields, compressed streams) and others still decode (a
        // flipped bit in a sample value cannot be detected without a CRC; measured: Zstd 2707, Lz4 6281 errors of about 6000 flips each).
        assert!(
            errors > 0 && errors < cases,
            "{compression:?}: {errors} errors of {cases} flips"
        );
    }
}
