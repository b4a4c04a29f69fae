//! Chunk checks before `mcap` reads a file: every top-level chunk record's declared sizes
//! against limits, and its data decompressed into a buffer bounded by the declared size,
//! compared with that size and the chunk's CRC.
//!
//! Why: mcap 0.25's streaming reader (`sans_io::linear_reader::decompress_inner`) loops
//! while the output it was asked for is not there yet. When a damaged chunk's compressed
//! bytes run out (`compressed_remaining == 0`) before its declared `uncompressed_size` is
//! reached, it hands the decompressor an empty input on every turn, gets nothing back and
//! never leaves the loop: 100% CPU, no error. A chunk that passes these checks decompresses
//! to exactly its declared size, and the streaming reader then stops with an error value at
//! any inconsistency inside it.
//!
//! Uses the `zstd` and `lz4` crates `mcap` itself decompresses with.

use std::io::Read;

use mcap::records::op;

use super::McapError;

/// A chunk may declare at most this many uncompressed bytes, or the file's length when that
/// is larger (the same bound the reader puts on one record).
const CHUNK_LIMIT_BYTES: u64 = 256 << 20;
/// All chunks together may decompress to at most this many bytes, or
/// [`TOTAL_PER_FILE_BYTE`] times the file's length when that is larger.
const TOTAL_LIMIT_BYTES: u64 = 1 << 30;
/// See [`TOTAL_LIMIT_BYTES`]: a generous compression ratio for joint states.
const TOTAL_PER_FILE_BYTE: u64 = 64;

/// What is wrong with one chunk.
#[derive(Debug, thiserror::Error)]
pub enum ChunkProblem {
    /// The chunk header or its data run past the end of the record.
    #[error("its header or data run past the end of the record")]
    Truncated,
    /// The declared uncompressed size is above the limit.
    #[error(
        "it declares {uncompressed_size} bytes uncompressed, above the limit of {limit} \
         ({} MiB or the file's length, whichever is larger)",
        CHUNK_LIMIT_BYTES >> 20
    )]
    TooLarge {
        /// The chunk's `uncompressed_size`.
        uncompressed_size: u64,
        /// The limit.
        limit: u64,
    },
    /// The chunks so far declare more uncompressed bytes than the file can plausibly hold.
    #[error(
        "the chunks up to it declare {total} bytes uncompressed, above the limit of {limit} \
         ({} GiB or {} times the file's length, whichever is larger)",
        TOTAL_LIMIT_BYTES >> 30,
        TOTAL_PER_FILE_BYTE
    )]
    TotalTooLarge {
        /// Sum of `uncompressed_size` up to and including this chunk.
        total: u64,
        /// The limit.
        limit: u64,
    },
    /// The compressed data is not valid, or holds more than the declared size.
    #[error("its {compression} data does not decompress to its declared {declared} bytes: {cause}")]
    Decompress {
        /// The chunk's compression.
        compression: String,
        /// The chunk's `uncompressed_size`.
        declared: u64,
        /// The decompressor's message.
        cause: String,
    },
    /// The compressed data holds fewer bytes than declared.
    #[error("its {compression} data decompresses to {got} bytes, the chunk declares {declared}")]
    ShortData {
        /// The chunk's compression.
        compression: String,
        /// The chunk's `uncompressed_size`.
        declared: u64,
        /// What the data holds.
        got: u64,
    },
    /// A record inside the chunk runs past the chunk's end (mcap 0.25 then subtracts with
    /// overflow: found by `ilirl fuzz`).
    #[error(
        "its record at byte {at} of the chunk declares {len} bytes, only {remaining} remain \
         in the chunk"
    )]
    RecordOverrun {
        /// Offset of the record in the chunk's (uncompressed) records.
        at: usize,
        /// The record's declared length.
        len: u64,
        /// Bytes left in the chunk after the record's header.
        remaining: usize,
    },
    /// A stored chunk whose records are not as long as it declares.
    #[error("it stores {got} bytes of records, the chunk declares {declared}")]
    StoredSize {
        /// The chunk's `uncompressed_size`.
        declared: u64,
        /// The stored records' length.
        got: u64,
    },
    /// The decompressed data does not match the chunk's CRC.
    #[error("its decompressed data has CRC {calculated:#010x}, the chunk says {saved:#010x}")]
    Crc {
        /// The chunk's `uncompressed_crc`.
        saved: u32,
        /// The CRC of the decompressed data.
        calculated: u32,
    },
}

/// Little-endian fields of a byte slice, failing on a short read.
struct Fields<'a>(&'a [u8]);

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let (head, rest) = self.0.split_at_checked(n)?;
        self.0 = rest;
        Some(head)
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        le_u64(self.take(8)?, 0)
    }
}

/// The little-endian `u64` at byte `at` of `bytes`, `None` when fewer than 8 bytes are there.
pub(super) fn le_u64(bytes: &[u8], at: usize) -> Option<u64> {
    let b: [u8; 8] = bytes.get(at..at.checked_add(8)?)?.try_into().ok()?;
    Some(u64::from_le_bytes(b))
}

struct Chunk<'a> {
    uncompressed_size: u64,
    uncompressed_crc: u32,
    compression: &'a str,
    records: &'a [u8],
}

fn parse_chunk(body: &[u8]) -> Option<Chunk<'_>> {
    let mut f = Fields(body);
    let _start_time = f.u64()?;
    let _end_time = f.u64()?;
    let uncompressed_size = f.u64()?;
    let uncompressed_crc = f.u32()?;
    let compression_len = usize::try_from(f.u32()?).ok()?;
    let compression = std::str::from_utf8(f.take(compression_len)?).ok()?;
    let compressed_size = usize::try_from(f.u64()?).ok()?;
    let records = f.take(compressed_size)?;
    Some(Chunk {
        uncompressed_size,
        uncompressed_crc,
        compression,
        records,
    })
}

/// Decompress one lz4 frame after another, never holding more than `declared + 1` bytes.
fn lz4_bounded(mut src: &[u8], declared: usize) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    while !src.is_empty() && out.len() <= declared {
        let mut decoder = lz4::Decoder::new(src).map_err(|e| e.to_string())?;
        let room = (declared - out.len()) as u64 + 1;
        (&mut decoder)
            .take(room)
            .read_to_end(&mut out)
            .map_err(|e| e.to_string())?;
        if out.len() > declared {
            break;
        }
        let (rest, finished) = decoder.finish();
        finished.map_err(|e| e.to_string())?;
        if rest.len() == src.len() {
            break;
        }
        src = rest;
    }
    if out.len() > declared {
        return Err("the data holds more than that".to_owned());
    }
    Ok(out)
}

/// Decompress a chunk's records into a buffer of at most `declared` bytes (`None` for a
/// compression `mcap` itself will refuse).
fn decompress(chunk: &Chunk, declared: usize) -> Option<Result<Vec<u8>, String>> {
    match chunk.compression {
        "zstd" => Some(zstd::bulk::decompress(chunk.records, declared).map_err(|e| e.to_string())),
        "lz4" => Some(lz4_bounded(chunk.records, declared)),
        _ => None,
    }
}

fn check_chunk(chunk: &Chunk, limit: u64) -> Result<(), ChunkProblem> {
    if chunk.uncompressed_size > limit {
        return Err(ChunkProblem::TooLarge {
            uncompressed_size: chunk.uncompressed_size,
            limit,
        });
    }
    if chunk.compression.is_empty() {
        // Stored records: as long as declared, and every record inside them.
        if chunk.records.len() as u64 != chunk.uncompressed_size {
            return Err(ChunkProblem::StoredSize {
                declared: chunk.uncompressed_size,
                got: chunk.records.len() as u64,
            });
        }
        return check_records(chunk.records);
    }
    let declared =
        usize::try_from(chunk.uncompressed_size).map_err(|_| ChunkProblem::TooLarge {
            uncompressed_size: chunk.uncompressed_size,
            limit,
        })?;
    let Some(result) = decompress(chunk, declared) else {
        return Ok(());
    };
    let data = result.map_err(|cause| ChunkProblem::Decompress {
        compression: chunk.compression.to_owned(),
        declared: chunk.uncompressed_size,
        cause,
    })?;
    if data.len() != declared {
        return Err(ChunkProblem::ShortData {
            compression: chunk.compression.to_owned(),
            declared: chunk.uncompressed_size,
            got: data.len() as u64,
        });
    }
    if chunk.uncompressed_crc != 0 {
        let calculated = crc32fast::hash(&data);
        if calculated != chunk.uncompressed_crc {
            return Err(ChunkProblem::Crc {
                saved: chunk.uncompressed_crc,
                calculated,
            });
        }
    }
    check_records(&data)
}

/// Every record in a chunk's records (opcode, u64 length, body) lies inside them.
fn check_records(records: &[u8]) -> Result<(), ChunkProblem> {
    let mut at = 0usize;
    while at < records.len() {
        // The opcode byte, then the length.
        let Some(len) = le_u64(records, at + 1) else {
            return Err(ChunkProblem::RecordOverrun {
                at,
                len: 9,
                remaining: records.len() - at,
            });
        };
        let remaining = records.len() - at - 9;
        match usize::try_from(len) {
            Ok(n) if n <= remaining => at += 9 + n,
            _ => return Err(ChunkProblem::RecordOverrun { at, len, remaining }),
        }
    }
    Ok(())
}

/// Check every top-level chunk of an MCAP file (module docs). Anything else malformed is left
/// for the reader to report; so is a file that does not start with the MCAP magic.
pub fn check_chunks(bytes: &[u8]) -> Result<(), McapError> {
    let Some(mut rest) = bytes.strip_prefix(mcap::MAGIC) else {
        return Ok(());
    };
    let file_len = bytes.len() as u64;
    let chunk_limit = CHUNK_LIMIT_BYTES.max(file_len);
    let total_limit = TOTAL_LIMIT_BYTES.max(file_len.saturating_mul(TOTAL_PER_FILE_BYTE));
    let (mut index, mut total) = (0usize, 0u64);
    loop {
        let offset = file_len - rest.len() as u64;
        let mut f = Fields(rest);
        let (Some(opcode), Some(len)) = (f.take(1), f.u64()) else {
            return Ok(());
        };
        let Some(body) = usize::try_from(len).ok().and_then(|n| f.take(n)) else {
            return Ok(());
        };
        rest = f.0;
        match opcode.first().copied() {
            Some(op::CHUNK) => {
                let bad = |problem| McapError::BadChunk {
                    index,
                    offset,
                    problem,
                };
                let chunk = parse_chunk(body).ok_or_else(|| bad(ChunkProblem::Truncated))?;
                total = total.saturating_add(chunk.uncompressed_size);
                if total > total_limit {
                    return Err(bad(ChunkProblem::TotalTooLarge {
                        total,
                        limit: total_limit,
                    }));
                }
                check_chunk(&chunk, chunk_limit).map_err(bad)?;
                index += 1;
            }
            Some(op::FOOTER) | None => return Ok(()),
            Some(_) => {}
        }
    }
}
