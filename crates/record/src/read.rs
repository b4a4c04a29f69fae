//! Reading a `.rrd` file back: its framing checked against rerun 0.36's layout before anything
//! is decoded, every message decoded, ilirl's checksum verified, then the logged scalars through
//! rerun's dataframe API.
//!
//! The layout (re_log_encoding 0.36 `rrd/frames.rs`, `encoder.rs`): a 12-byte stream header
//! (`RRF2`, the rerun version, the encoding options), then messages, each a 16-byte header
//! (kind and payload length, u64 little-endian) and its payload; a complete file ends with an
//! `End` message whose payload is the RRD footer (the manifest of every chunk), then a 32-byte
//! stream footer (`RRF2` `FOOT`) giving that payload's span and its xxh32. Rerun keeps no
//! checksum over the data messages, so the recorder (`log`) logs one more chunk last, at
//! [`INTEGRITY_ENTITY`]: the number of bytes before it and their CRC-32, verified here before
//! any message is decoded.
//!
//! What is found: a file that ends early (no end-of-stream marker, or inside a header or a
//! payload); a length that points past the end of the file (checked before anything is read
//! or allocated, so one flipped bit cannot ask for terabytes); unknown message kinds; a message
//! that does not decode (protobuf, LZ4, Arrow), or whose uncompressed size is more than LZ4 can
//! produce; a footer whose span or xxh32 does not match; bytes after the footer; and, in files
//! that carry ilirl's checksum, any changed byte before it. A flipped bit inside a data payload
//! of a file without the checksum (written by rerun itself or an older ilirl) can decode to a
//! different value and go unnoticed; [`Checksum::Absent`] says so.
//! Must not import `ilirl-sim` or the binary.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use rerun::dataframe::{EntityPath, QueryEngine, QueryExpression, TimelineName};
use rerun::external::arrow::array::{Array, AsArray};
use rerun::external::arrow::datatypes::{Float64Type, Int64Type};
use rerun::external::re_log_encoding::{DecoderApp, StreamFooter};
use rerun::log::{Chunk, LogMsg};
use rerun::{ChunkStore, ChunkStoreConfig, ChunkStoreHandle};

/// The timeline every ilirl curve is logged on.
pub const STEP: &str = "step";

/// Where the recorder logs its checksum, the last data message of every recording (in the
/// blueprint store, so that the recording store holds only what was logged): a static text
/// document `ilirl-integrity v1 bytes=N crc32=XXXXXXXX`, the number of bytes before this
/// message and their CRC-32 (IEEE). Read from the message's raw bytes, before anything is
/// decoded; it holds no scalars, so [`RrdScalars::paths`] does not list it.
pub const INTEGRITY_ENTITY: &str = "__ilirl/integrity";

const STREAM_HEADER_BYTES: usize = 12;
const MESSAGE_HEADER_BYTES: usize = 16;
const STREAM_FOOTER_BYTES: usize = 32;
const FOURCC: &[u8; 4] = b"RRF2";
const FOOTER_ID: &[u8; 4] = b"FOOT";
const KIND_END: u64 = 0;
const KIND_ARROW: u64 = 2;
const KIND_LAST: u64 = 3;

/// What is wrong with a recording, at which byte.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Damage {
    #[error(
        "the file ends inside the {what} at byte {offset}: it needs {needed} bytes, {available} remain (truncated, or a length field is corrupt)"
    )]
    Cut {
        what: &'static str,
        offset: u64,
        needed: u64,
        available: u64,
    },
    #[error(
        "no end-of-stream marker after the last message (byte {offset}): the writer did not finish (it crashed, was killed or is still running) or this is a partial copy"
    )]
    NoEnd { offset: u64 },
    #[error("unreadable stream header: {reason}")]
    Header { reason: String },
    #[error("unknown message kind {kind} at byte {offset} (corrupt)")]
    UnknownKind { offset: u64, kind: u64 },
    #[error("message {index} at byte {offset} does not decode: {reason}")]
    Undecodable {
        index: usize,
        offset: u64,
        reason: String,
    },
    #[error(
        "message {index} at byte {offset} claims {claimed} bytes uncompressed from {compressed} compressed, more than LZ4 can produce (corrupt)"
    )]
    Implausible {
        index: usize,
        offset: u64,
        claimed: u64,
        compressed: u64,
    },
    #[error("corrupt footer at byte {offset}: {what}")]
    Footer { offset: u64, what: String },
    #[error("{extra} unexpected bytes after the end of the recording at byte {offset}")]
    Trailing { offset: u64, extra: u64 },
    #[error(
        "checksum mismatch over the first {covered} bytes (recorded {expected:08x}, computed {actual:08x}): the file was changed after it was written"
    )]
    Checksum {
        covered: u64,
        expected: u32,
        actual: u32,
    },
    #[error("the checksum message at byte {offset} is malformed: {what}")]
    ChecksumMessage { offset: u64, what: String },
}

/// Whether the file's bytes were verified against ilirl's checksum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Checksum {
    /// Every byte before the checksum message matches its CRC-32.
    Verified { covered_bytes: u64 },
    /// A complete file without ilirl's checksum (written by rerun or an older ilirl): a flipped
    /// bit inside a data payload that still decodes would go unnoticed.
    Absent,
    /// The part that was read ends before the checksum message (a damaged file read with
    /// [`Completeness::AllowDamaged`]): the messages read were decoded but not verified.
    NotReached,
}

/// Whether to refuse a file that is not whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Completeness {
    /// Any damage is an error.
    Require,
    /// Read the intact messages before the first damage (a crashed run's partial file, a
    /// truncated copy); [`RrdScalars::integrity`] says how much that was.
    AllowDamaged,
}

/// How much of a file was read, and how sure that is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Integrity {
    /// The file's length.
    pub file_bytes: u64,
    /// Bytes read from the start: the stream header and the whole, decoded messages; the whole
    /// file when it is complete.
    pub read_bytes: u64,
    /// Messages read (data, store info, blueprint activation; not the end marker).
    pub messages: usize,
    /// What is wrong after `read_bytes`; `None` for a complete file.
    pub damage: Option<Damage>,
    pub checksum: Checksum,
}

impl Integrity {
    pub fn is_complete(&self) -> bool {
        self.damage.is_none()
    }
}

/// A `.rrd` file that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RrdError {
    #[error("{}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: not a .rrd file (it starts with {found:?}, not \"RRF2\")", path.display())]
    NotRrd { path: PathBuf, found: String },
    #[error(
        "{}: incomplete or corrupt: {damage}{}",
        path.display(),
        intact_note(*messages, *read_bytes, *file_bytes)
    )]
    Damaged {
        path: PathBuf,
        damage: Damage,
        read_bytes: u64,
        file_bytes: u64,
        messages: usize,
    },
    #[error("{}: holds no recording{}", path.display(), if *damaged { " in the part that could be read" } else { "" })]
    NoRecording { path: PathBuf, damaged: bool },
    #[error("{}: {source:#}", path.display())]
    Load {
        path: PathBuf,
        source: anyhow::Error,
    },
}

fn intact_note(messages: usize, read_bytes: u64, file_bytes: u64) -> String {
    if messages == 0 {
        String::new()
    } else {
        format!(" (the first {messages} messages, {read_bytes} of {file_bytes} bytes, are intact)")
    }
}

/// One message's place in the file: its header's offset, kind and payload length.
#[derive(Debug, Clone, Copy)]
struct Frame {
    offset: u64,
    kind: u64,
    len: u64,
}

impl Frame {
    fn end(&self) -> u64 {
        self.offset + MESSAGE_HEADER_BYTES as u64 + self.len
    }
}

fn le_u64(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    if let Some(s) = b.get(at..at + 8) {
        a.copy_from_slice(s);
    }
    u64::from_le_bytes(a)
}

fn le_u32(b: &[u8], at: usize) -> u32 {
    let mut a = [0u8; 4];
    if let Some(s) = b.get(at..at + 4) {
        a.copy_from_slice(s);
    }
    u32::from_le_bytes(a)
}

/// Walk the message headers of `bytes` (which starts with a stream header) up to the end
/// marker, checking every length against what remains and the footer against its payload.
/// Returns the data messages before the first problem, and that problem. Pure: no allocation
/// beyond the list of frames, whatever the lengths say.
fn scan(bytes: &[u8]) -> (Vec<Frame>, Option<Damage>) {
    let file = bytes.len() as u64;
    let mut frames = Vec::new();
    let mut offset = STREAM_HEADER_BYTES as u64;
    loop {
        let available = file - offset;
        if available == 0 {
            return (frames, Some(Damage::NoEnd { offset }));
        }
        if available < MESSAGE_HEADER_BYTES as u64 {
            let damage = Damage::Cut {
                what: "message header",
                offset,
                needed: MESSAGE_HEADER_BYTES as u64,
                available,
            };
            return (frames, Some(damage));
        }
        let at = offset as usize;
        let kind = le_u64(bytes, at);
        let len = le_u64(bytes, at + 8);
        if kind > KIND_LAST {
            return (frames, Some(Damage::UnknownKind { offset, kind }));
        }
        let payload_available = available - MESSAGE_HEADER_BYTES as u64;
        if len > payload_available {
            let what = if kind == KIND_END {
                "footer payload"
            } else {
                "message payload"
            };
            let damage = Damage::Cut {
                what,
                offset: offset + MESSAGE_HEADER_BYTES as u64,
                needed: len,
                available: payload_available,
            };
            return (frames, Some(damage));
        }
        let frame = Frame { offset, kind, len };
        if kind == KIND_END {
            return (frames, check_footer(bytes, frame).err());
        }
        frames.push(frame);
        offset = frame.end();
    }
}

/// The stream footer after the end marker `end`: present, pointing at `end`'s payload with its
/// xxh32, and the last thing in the file.
fn check_footer(bytes: &[u8], end: Frame) -> Result<(), Damage> {
    let file = bytes.len() as u64;
    let offset = end.end();
    let available = file - offset;
    if available < STREAM_FOOTER_BYTES as u64 {
        return Err(Damage::Cut {
            what: "stream footer",
            offset,
            needed: STREAM_FOOTER_BYTES as u64,
            available,
        });
    }
    let at = offset as usize;
    let footer = bytes.get(at..at + STREAM_FOOTER_BYTES).unwrap_or_default();
    let bad = |what: String| Err(Damage::Footer { offset, what });
    if footer.get(20..24) != Some(FOURCC.as_slice()) || footer.get(24..28) != Some(FOOTER_ID) {
        return bad("no RRF2 FOOT stream footer after the end marker".into());
    }
    let entries = le_u32(footer, 28);
    if entries != 1 {
        return bad(format!("{entries} footer entries, expected 1"));
    }
    let (start, len, crc) = (le_u64(footer, 0), le_u64(footer, 8), le_u32(footer, 16));
    let payload_start = end.offset + MESSAGE_HEADER_BYTES as u64;
    if start != payload_start || len != end.len {
        return bad(format!(
            "it points at {len} bytes at byte {start}, the end marker holds {} at byte {payload_start}",
            end.len
        ));
    }
    let payload = bytes
        .get(payload_start as usize..end.end() as usize)
        .unwrap_or_default();
    let actual = StreamFooter::compute_crc(payload);
    if actual != crc {
        return bad(format!(
            "the footer payload's xxh32 is {actual:08x}, the stream footer says {crc:08x}"
        ));
    }
    let after = offset + STREAM_FOOTER_BYTES as u64;
    if after < file {
        return Err(Damage::Trailing {
            offset: after,
            extra: file - after,
        });
    }
    Ok(())
}

/// Read a protobuf varint from the front of `b`.
fn varint(b: &mut &[u8]) -> Option<u64> {
    let mut v = 0u64;
    for i in 0..10 {
        let (&byte, rest) = b.split_first()?;
        *b = rest;
        v |= u64::from(byte & 0x7f) << (7 * i);
        if byte & 0x80 == 0 {
            return Some(v);
        }
    }
    None
}

/// The fields of an `ArrowMsg` protobuf that rerun's decoder trusts: compression (field 2,
/// 2 = LZ4), uncompressed size (field 3) and the Arrow IPC payload (field 5).
#[derive(Debug, PartialEq, Eq)]
struct ArrowParts<'a> {
    compression: u64,
    uncompressed_size: u64,
    payload: &'a [u8],
}

/// Read [`ArrowParts`] without allocating. `None` if it is not well-formed protobuf (the
/// decoder then says why).
fn arrow_msg_parts(mut b: &[u8]) -> Option<ArrowParts<'_>> {
    let mut parts = ArrowParts {
        compression: 0,
        uncompressed_size: 0,
        payload: &[],
    };
    while !b.is_empty() {
        let key = varint(&mut b)?;
        let field = key >> 3;
        match key & 7 {
            0 => {
                let v = varint(&mut b)?;
                match field {
                    2 => parts.compression = v,
                    3 => parts.uncompressed_size = v,
                    _ => {}
                }
            }
            1 => b = b.get(8..)?,
            5 => b = b.get(4..)?,
            2 => {
                let len = usize::try_from(varint(&mut b)?).ok()?;
                let (value, rest) = (b.get(..len)?, b.get(len..)?);
                if field == 5 {
                    parts.payload = value;
                }
                b = rest;
            }
            _ => return None,
        }
    }
    Some(parts)
}

/// The most LZ4 can expand `compressed` bytes (a run of one byte costs 1 byte per 255).
fn lz4_bound(compressed: usize) -> u64 {
    (compressed as u64).saturating_mul(256).saturating_add(256)
}

/// Walk the Arrow IPC stream of a data message up to its first record batch, as arrow's
/// `StreamReader` will, checking what it would allocate or slice: each metadata length and
/// body length against the bytes left, each buffer of the batch against its body. Rerun never
/// uses IPC body compression, so a batch that claims it is corrupt.
fn check_ipc(ipc: &[u8]) -> Result<(), String> {
    use rerun::external::arrow::ipc::root_as_message;
    let mut rest = ipc;
    let mut take = |n: usize, what: &str| -> Result<&[u8], String> {
        let (head, tail) = (rest.get(..n), rest.get(n..));
        match (head, tail) {
            (Some(h), Some(t)) => {
                rest = t;
                Ok(h)
            }
            _ => Err(format!(
                "Arrow IPC {what} needs {n} bytes, {} remain",
                rest.len()
            )),
        }
    };
    let word = |b: &[u8]| le_u32(b, 0) as i32;
    // Rerun writes one schema and one batch; a few dictionaries would be allowed.
    for _ in 0..64 {
        let mut len = word(take(4, "message length")?);
        if len == -1 {
            len = word(take(4, "message length")?);
        }
        if len == 0 {
            return Ok(());
        }
        let len = usize::try_from(len).map_err(|_| format!("Arrow IPC message length {len}"))?;
        let meta = take(len, "message")?;
        let msg = root_as_message(meta).map_err(|e| format!("Arrow IPC message: {e}"))?;
        let body = usize::try_from(msg.bodyLength())
            .map_err(|_| format!("Arrow IPC body length {}", msg.bodyLength()))?;
        take(body, "message body")?;
        let record_batch = msg.header_as_record_batch();
        let batch = record_batch.or_else(|| msg.header_as_dictionary_batch()?.data());
        if let Some(batch) = batch {
            if batch.compression().is_some() {
                return Err("Arrow IPC body compression, which rerun never writes".into());
            }
            for buffer in batch.buffers().iter().flatten() {
                let (offset, length) = (buffer.offset(), buffer.length());
                let end = offset.checked_add(length).unwrap_or(-1);
                if offset < 0 || length < 0 || end < 0 || end as u64 > body as u64 {
                    return Err(format!(
                        "Arrow buffer of {length} bytes at {offset} in a body of {body}"
                    ));
                }
            }
        }
        if record_batch.is_some() {
            return Ok(());
        }
    }
    Err("more than 64 Arrow IPC messages in one data message".into())
}

/// The Arrow IPC bytes of data message `index`, decompressed once its claimed size is found
/// plausible, then checked by [`check_ipc`]. `Ok(None)` when the protobuf is malformed: rerun's
/// decoder then says why.
fn checked_ipc(bytes: &[u8], index: usize, f: &Frame) -> Result<Option<Vec<u8>>, Damage> {
    let whole = bytes
        .get(f.offset as usize..f.end() as usize)
        .unwrap_or_default();
    let Some(parts) = arrow_msg_parts(whole.get(MESSAGE_HEADER_BYTES..).unwrap_or_default()) else {
        return Ok(None);
    };
    let undecodable = |reason: String| Damage::Undecodable {
        index,
        offset: f.offset,
        reason,
    };
    let ipc = match parts.compression {
        // The protobuf enum: 0 unspecified, 1 none, 2 LZ4; rerun reads any other as none.
        2 => {
            let claimed = parts.uncompressed_size;
            if claimed > lz4_bound(parts.payload.len()) {
                return Err(Damage::Implausible {
                    index,
                    offset: f.offset,
                    claimed,
                    compressed: parts.payload.len() as u64,
                });
            }
            let mut out = vec![0u8; claimed as usize];
            let n = rerun::external::re_log_encoding::external::lz4_flex::block::decompress_into(
                parts.payload,
                &mut out,
            )
            .map_err(|e| undecodable(format!("LZ4: {e}")))?;
            out.truncate(n);
            out
        }
        _ => parts.payload.to_vec(),
    };
    check_ipc(&ipc).map_err(undecodable)?;
    Ok(Some(ipc))
}

/// The text the recorder logs at [`INTEGRITY_ENTITY`], before its explanation.
const INTEGRITY_MARKER: &str = "ilirl-integrity v1";

/// The checksum text for the first `bytes` bytes of a file, whose CRC-32 is `crc`.
pub(crate) fn integrity_text(bytes: u64, crc: u32) -> String {
    format!(
        "{INTEGRITY_MARKER} bytes={bytes} crc32={crc:08x}\n\nThe CRC-32 of this file's first {bytes} bytes (everything before this message), written by ilirl; `ilirl check` verifies it."
    )
}

/// `(bytes, crc)` from the checksum text inside the decompressed IPC of a message, if there.
fn find_integrity(ipc: &[u8]) -> Option<(u64, u32)> {
    let marker = INTEGRITY_MARKER.as_bytes();
    let at = ipc.windows(marker.len()).position(|w| w == marker)?;
    let tail = ipc.get(at + marker.len()..)?;
    let tail = tail.get(..tail.len().min(64))?;
    let valid = match std::str::from_utf8(tail) {
        Ok(_) => tail.len(),
        Err(e) => e.valid_up_to(),
    };
    let tail = std::str::from_utf8(tail.get(..valid)?).ok()?;
    let mut words = tail.split_whitespace();
    let bytes = words.next()?.strip_prefix("bytes=")?.parse().ok()?;
    let crc = u32::from_str_radix(words.next()?.strip_prefix("crc32=")?, 16).ok()?;
    Some((bytes, crc))
}

thread_local! {
    /// Whether this thread is inside [`contained`], whose panics are not printed.
    static CONTAINED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run `f` over data from the file, returning a panic inside it as its message: arrow and
/// rerun panic on some corrupt buffers (an unknown type id, a buffer shorter than its array)
/// that [`checked_ipc`] does not foresee. The panic hook stays quiet for this thread only.
fn contained<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !CONTAINED.with(std::cell::Cell::get) {
                previous(info);
            }
        }));
    });
    CONTAINED.with(|c| c.set(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    CONTAINED.with(|c| c.set(false));
    result.map_err(|payload| {
        let text = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned());
        format!("the decoder stopped on it: {}", text.unwrap_or_default())
    })
}

/// Decode the messages `frames` of `bytes` one by one with rerun's decoder; stop at the first
/// that does not decode. Each data message is checked by [`checked_ipc`] first: rerun's
/// decoder and arrow allocate the sizes a message claims, and arrow panics on some corrupt
/// buffers.
fn decode(bytes: &[u8], frames: &[Frame]) -> (Vec<LogMsg>, Option<Damage>) {
    let mut decoder = DecoderApp::new();
    decoder.push_byte_chunk(
        bytes
            .get(..STREAM_HEADER_BYTES)
            .unwrap_or_default()
            .to_vec(),
    );
    if let Err(e) = decoder.try_read() {
        let reason = e.to_string();
        return (Vec::new(), Some(Damage::Header { reason }));
    }
    let mut msgs = Vec::with_capacity(frames.len());
    for (index, f) in frames.iter().enumerate() {
        if f.kind == KIND_ARROW
            && let Err(damage) = checked_ipc(bytes, index, f)
        {
            return (msgs, Some(damage));
        }
        let whole = bytes
            .get(f.offset as usize..f.end() as usize)
            .unwrap_or_default();
        decoder.push_byte_chunk(whole.to_vec());
        let reason = match contained(|| decoder.try_read()) {
            Ok(Ok(Some(msg))) => {
                msgs.push(msg);
                continue;
            }
            Ok(Ok(None)) => "the decoder dropped it".to_string(),
            Ok(Err(e)) => e.to_string(),
            Err(panic) => panic,
        };
        let damage = Damage::Undecodable {
            index,
            offset: f.offset,
            reason,
        };
        return (msgs, Some(damage));
    }
    (msgs, None)
}

fn scalar_column(component: &str) -> bool {
    component == "Scalars:scalars"
}

/// The recording of a `.rrd` file, ready for queries.
pub struct RrdScalars {
    engine: QueryEngine<rerun::dataframe::StorageEngine>,
    paths: Vec<String>,
    integrity: Integrity,
}

impl RrdScalars {
    /// Open `path`, which must be a complete, intact recording, and find its recording (not
    /// the blueprint).
    pub fn open(path: &Path) -> Result<RrdScalars, RrdError> {
        Self::open_with(path, Completeness::Require)
    }

    /// Open `path`; with [`Completeness::AllowDamaged`], a truncated or corrupt file gives the
    /// messages before the first damage, and [`RrdScalars::integrity`] says how much that was.
    /// A checksum mismatch is an error either way: it does not say where the change is.
    pub fn open_with(path: &Path, completeness: Completeness) -> Result<RrdScalars, RrdError> {
        let bytes = std::fs::read(path).map_err(|source| RrdError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let file_bytes = bytes.len() as u64;
        let damaged = |damage: Damage, read_bytes: u64, messages: usize| RrdError::Damaged {
            path: path.to_path_buf(),
            damage,
            read_bytes,
            file_bytes,
            messages,
        };
        let start = bytes.get(..bytes.len().min(4)).unwrap_or_default();
        if bytes.len() < STREAM_HEADER_BYTES && FOURCC.starts_with(start) {
            let damage = Damage::Cut {
                what: "stream header",
                offset: 0,
                needed: STREAM_HEADER_BYTES as u64,
                available: file_bytes,
            };
            return Err(damaged(damage, 0, 0));
        }
        if bytes.get(..4) != Some(FOURCC.as_slice()) {
            let found = String::from_utf8_lossy(start).into_owned();
            return Err(RrdError::NotRrd {
                path: path.to_path_buf(),
                found,
            });
        }
        let (frames, scan_damage) = scan(&bytes);
        // ilirl's checksum first, before anything is decoded: once it holds, every byte before
        // it is as the recorder wrote it. It is in the last data message the recorder wrote.
        let last_data = frames
            .iter()
            .enumerate()
            .rev()
            .find(|(_, f)| f.kind == KIND_ARROW);
        let marker = last_data.and_then(|(i, f)| {
            let ipc = checked_ipc(&bytes, i, f).ok()??;
            Some((i, f.offset, find_integrity(&ipc)?))
        });
        let checksum = match marker {
            Some((index, offset, (covered, expected))) => {
                let actual = crc32fast::hash(bytes.get(..offset as usize).unwrap_or_default());
                let bad =
                    |what: String| Err(damaged(Damage::ChecksumMessage { offset, what }, 0, 0));
                if covered != offset {
                    return bad(format!(
                        "it covers {covered} bytes but starts at byte {offset}"
                    ));
                }
                if index + 1 != frames.len() {
                    return bad("messages follow it, which it does not cover".into());
                }
                if actual != expected {
                    let damage = Damage::Checksum {
                        covered,
                        expected,
                        actual,
                    };
                    return Err(damaged(damage, 0, 0));
                }
                Some(Checksum::Verified {
                    covered_bytes: covered,
                })
            }
            None => None,
        };
        let (msgs, decode_damage) = decode(&bytes, &frames);
        if msgs.is_empty()
            && let Some(damage) = decode_damage.clone().or(scan_damage.clone())
        {
            // Not even one message: there is nothing to allow.
            let read = if matches!(damage, Damage::Header { .. }) {
                0
            } else {
                STREAM_HEADER_BYTES as u64
            };
            return Err(damaged(damage, read, 0));
        }
        let damage = decode_damage.or(scan_damage);
        let messages = msgs.len();
        let read_bytes = match (&damage, frames.get(messages)) {
            (None, _) => file_bytes,
            (Some(_), Some(next)) => next.offset,
            (Some(_), None) => frames.last().map_or(STREAM_HEADER_BYTES as u64, Frame::end),
        };
        if let Some(d) = &damage
            && completeness == Completeness::Require
        {
            return Err(damaged(d.clone(), read_bytes, messages));
        }
        let checksum = match checksum {
            Some(c) => c,
            None => {
                // A checksum message whose text is unreadable is damage, not an old file.
                let last = msgs.iter().enumerate().rev().find_map(|(i, m)| match m {
                    LogMsg::ArrowMsg(_, a) => Some((i, a)),
                    _ => None,
                });
                let integrity = EntityPath::parse_forgiving(INTEGRITY_ENTITY);
                let is_integrity = |a| {
                    contained(|| Chunk::from_arrow_msg(a))
                        .is_ok_and(|c| c.is_ok_and(|c| c.entity_path() == &integrity))
                };
                if let Some((i, a)) = last
                    && is_integrity(a)
                {
                    let offset = frames.get(i).map_or(0, |f| f.offset);
                    let what = "its text is unreadable".to_string();
                    return Err(damaged(Damage::ChecksumMessage { offset, what }, 0, 0));
                }
                if damage.is_some() {
                    Checksum::NotReached
                } else {
                    Checksum::Absent
                }
            }
        };
        let stores = contained(|| ChunkStore::from_log_msgs(&ChunkStoreConfig::DEFAULT, msgs))
            .map_err(anyhow::Error::msg)
            .and_then(|r| r)
            .map_err(|source| RrdError::Load {
                path: path.to_path_buf(),
                source,
            })?;
        let Some((_, store)) = stores.into_iter().find(|(id, _)| id.is_recording()) else {
            return Err(RrdError::NoRecording {
                path: path.to_path_buf(),
                damaged: damage.is_some(),
            });
        };
        let engine = QueryEngine::from_store(ChunkStoreHandle::new(store));
        let mut paths: Vec<String> = engine
            .schema()
            .components
            .iter()
            .filter(|c| scalar_column(c.component.as_str()))
            .map(|c| {
                c.entity_path
                    .to_string()
                    .trim_start_matches('/')
                    .to_string()
            })
            .collect();
        paths.sort();
        paths.dedup();
        Ok(RrdScalars {
            engine,
            paths,
            integrity: Integrity {
                file_bytes,
                read_bytes,
                messages,
                damage,
                checksum,
            },
        })
    }

    /// How much of the file was read, and whether it is complete and verified.
    pub fn integrity(&self) -> &Integrity {
        &self.integrity
    }

    /// Entity paths that hold scalars, without the leading `/`, sorted.
    pub fn paths(&self) -> &[String] {
        &self.paths
    }

    /// `(step, value)` pairs of one scalar entity, in step order.
    pub fn series(&self, path: &str) -> anyhow::Result<Vec<(i64, f64)>> {
        let entity = EntityPath::parse_forgiving(path);
        let query = QueryExpression {
            filtered_index: Some(TimelineName::from_static_str(STEP)),
            view_contents: Some([(entity.clone(), None)].into_iter().collect()),
            ..Default::default()
        };
        let column = format!("{entity}:Scalars:scalars");
        let mut out = Vec::new();
        for batch in self.engine.query(query).into_batch_iter() {
            let (Some(steps), Some(values)) =
                (batch.column_by_name(STEP), batch.column_by_name(&column))
            else {
                continue;
            };
            let steps = steps
                .as_primitive_opt::<Int64Type>()
                .context("step column is not Int64")?;
            let lists = values
                .as_list_opt::<i32>()
                .context("scalar column is not a list")?;
            for row in 0..batch.num_rows() {
                if lists.is_null(row) || steps.is_null(row) {
                    continue;
                }
                let v = lists.value(row);
                let v = v
                    .as_primitive_opt::<Float64Type>()
                    .context("scalars are not f64")?;
                if !v.is_empty() {
                    out.push((steps.value(row), v.value(0)));
                }
            }
        }
        out.sort_by_key(|&(t, _)| t);
        Ok(out)
    }

    /// Every scalar series at once (for tests and small files).
    pub fn all_series(&self) -> anyhow::Result<BTreeMap<String, Vec<(i64, f64)>>> {
        self.paths
            .iter()
            .map(|p| Ok((p.clone(), self.series(p)?)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protobuf_fields_and_the_checksum_text_read_without_panicking() {
        // field 2 = 2 (LZ4), field 3 = 300, field 5 = 3 bytes.
        let msg = [0x10, 0x02, 0x18, 0xac, 0x02, 0x2a, 0x03, 1, 2, 3];
        let parts = ArrowParts {
            compression: 2,
            uncompressed_size: 300,
            payload: &[1, 2, 3],
        };
        assert_eq!(arrow_msg_parts(&msg), Some(parts));
        for n in 0..msg.len() {
            let _ = arrow_msg_parts(&msg[..n]);
        }
        assert_eq!(arrow_msg_parts(&[0x2a, 0xff]), None);
        assert_eq!(
            find_integrity(format!("xx{}yy", integrity_text(12, 0xabc)).as_bytes()),
            Some((12, 0xabc))
        );
    }

    #[test]
    fn scanning_reports_the_first_problem_of_hand_made_streams() {
        let header = *b"RRF2\x00\x24\x03\x00\x01\x02\x00\x00";
        let mut b = header.to_vec();
        assert_eq!(scan(&b).1, Some(Damage::NoEnd { offset: 12 }));
        b.extend_from_slice(&2u64.to_le_bytes());
        b.extend_from_slice(&(1u64 << 42).to_le_bytes());
        assert!(matches!(
            scan(&b).1,
            Some(Damage::Cut { needed, .. }) if needed == 1 << 42
        ));
        let mut c = header.to_vec();
        c.extend_from_slice(&9u64.to_le_bytes());
        c.extend_from_slice(&0u64.to_le_bytes());
        assert_eq!(
            scan(&c).1,
            Some(Damage::UnknownKind {
                offset: 12,
                kind: 9
            })
        );
    }
}
