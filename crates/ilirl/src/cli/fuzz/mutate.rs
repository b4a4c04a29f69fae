//! The mutations of `ilirl fuzz`: a stack of 1 to 8 edits drawn from one seeded Xoshiro stream,
//! generic byte edits (AFL's "havoc" set) mixed with edits that know the format, then for the
//! binary formats a repair of the checksums so that most inputs get past them.
//!
//! Generic: flip a bit; set a byte to 0, 1, 0x7f, 0x80 or 0xff; a random byte; a 16/32/64-bit
//! word (either byte order) set to an interesting value (0, -1, 2^31, 2^32, 2^63, the input's
//! length...) or nudged by +-1..35; truncate; delete, duplicate, overwrite or insert a chunk;
//! splice with another seed. Text (MDP JSON, URDF): a number replaced by NaN, inf, 1e308, 1e309,
//! -1, 0, huge integers or junk. JSON, on the parsed document: a field deleted, a number set to
//! an extreme, a value of another type, arrays emptied, cut, repeated. URDF: an attribute or an
//! element deleted or duplicated, an attribute's value swapped for another's, a joint's type
//! changed. `.rrd`: one message's payload edited, a message header's kind or length changed,
//! a message dropped, duplicated or swapped, the checksum message stripped; then the stream
//! footer and ilirl's checksum are recomputed. MCAP: a record's body, opcode or length edited, a
//! record dropped, duplicated or swapped; then the chunk, data and summary CRCs are zeroed (MCAP's
//! "not computed").

use rand::Rng as _;
use serde_json::Value;

use ilirl_core::seed::Rng;

/// Inputs never grow past this (chunk duplication doubles them).
pub const MAX_INPUT_BYTES: usize = 4 << 20;

/// How an input is structured, for the format-aware edits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Json,
    Xml,
    Rrd,
    Mcap,
}

const INTERESTING_8: [u8; 6] = [0, 1, 0x7f, 0x80, 0xff, 0x20];

const INTERESTING_64: [u64; 16] = [
    0,
    1,
    2,
    0x7f,
    0x80,
    0xff,
    0x7fff,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    1 << 32,
    1 << 40,
    0x7fff_ffff_ffff_ffff,
    0x8000_0000_0000_0000,
    u64::MAX,
];

/// What a number in a text file is replaced with.
const NUMBER_TOKENS: [&str; 36] = [
    "NaN",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "Infinity",
    "-Infinity",
    "1e308",
    "-1e308",
    "1e309",
    "-1e309",
    "1.7976931348623157e308",
    "5e-324",
    "1e-320",
    "-1",
    "0",
    "-0",
    "-0.0",
    "1",
    "2",
    "0.5",
    "18446744073709551615",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "99999999999999999999999999999",
    "1000000000000000",
    "1000000000",
    "1e",
    "--1",
    "0x10",
    "1.2.3",
    "",
    " ",
    "1e1000000",
];

/// Apply a stack of edits to `data`; returns their names (for the crash report).
pub fn mutate(
    data: &mut Vec<u8>,
    format: Format,
    corpus: &[Vec<u8>],
    rng: &mut Rng,
) -> Vec<&'static str> {
    let n = 1usize << rng.gen_range(0..=3);
    let mut names = Vec::with_capacity(n + 1);
    for _ in 0..n {
        let name = if rng.gen_bool(0.45) {
            format_edit(data, format, rng)
        } else {
            generic_edit(data, corpus, rng)
        };
        names.push(name);
        data.truncate(MAX_INPUT_BYTES);
    }
    // Repair the checksums most of the time, so that the edits reach the decoders; without,
    // the checksum checks themselves are fuzzed.
    if rng.gen_bool(0.7) {
        match format {
            Format::Rrd => {
                rrd::repair(data);
                names.push("rrd-repair-checksums");
            }
            Format::Mcap => {
                mcap::zero_crcs(data);
                names.push("mcap-zero-crcs");
            }
            Format::Json | Format::Xml => {}
        }
    }
    names
}

fn format_edit(data: &mut Vec<u8>, format: Format, rng: &mut Rng) -> &'static str {
    match format {
        Format::Json => match rng.gen_range(0..3) {
            0 => {
                replace_number(data, rng);
                "text-replace-number"
            }
            _ => json_edit(data, rng),
        },
        Format::Xml => xml_edit(data, rng),
        Format::Rrd => rrd::edit(data, rng),
        Format::Mcap => mcap::edit(data, rng),
    }
}

// ------------------------------------------------------------------------------------------
// Generic byte edits
// ------------------------------------------------------------------------------------------

/// A chunk length, skewed to small ones: 1 to 2^k, k uniform in 0..=12, at most `max`.
fn chunk_len(rng: &mut Rng, max: usize) -> usize {
    let top = (1usize << rng.gen_range(0..=12)).min(max).max(1);
    rng.gen_range(1..=top)
}

fn interesting_word(rng: &mut Rng, len: usize) -> u64 {
    if rng.gen_bool(0.2) {
        let delta: i64 = rng.gen_range(-4..=4);
        (len as u64).wrapping_add_signed(delta)
    } else {
        INTERESTING_64[rng.gen_range(0..INTERESTING_64.len())]
    }
}

/// Write the low `width` bytes of `value` at `at`, little- or big-endian, if they fit.
fn put_word(data: &mut [u8], at: usize, width: usize, value: u64, big_endian: bool) {
    let le = value.to_le_bytes();
    let be = value.to_be_bytes();
    let bytes = if big_endian {
        be.get(8 - width..).unwrap_or_default()
    } else {
        le.get(..width).unwrap_or_default()
    };
    if let Some(dst) = data.get_mut(at..at + width) {
        dst.copy_from_slice(bytes);
    }
}

fn get_word(data: &[u8], at: usize, width: usize) -> Option<u64> {
    let src = data.get(at..at + width)?;
    let mut a = [0u8; 8];
    a.get_mut(..width)?.copy_from_slice(src);
    Some(u64::from_le_bytes(a))
}

/// One in-place edit of `data[range]` that keeps its length.
fn in_place_edit(data: &mut [u8], range: std::ops::Range<usize>, rng: &mut Rng) {
    if range.is_empty() || range.end > data.len() {
        return;
    }
    let at = rng.gen_range(range.clone());
    let len = data.len();
    match rng.gen_range(0..5) {
        0 => {
            if let Some(b) = data.get_mut(at) {
                *b ^= 1 << rng.gen_range(0..8);
            }
        }
        1 => {
            if let Some(b) = data.get_mut(at) {
                *b = INTERESTING_8[rng.gen_range(0..INTERESTING_8.len())];
            }
        }
        2 => {
            if let Some(b) = data.get_mut(at) {
                *b = rng.r#gen();
            }
        }
        3 => {
            let width = [2, 4, 8][rng.gen_range(0..3)];
            if at + width <= range.end {
                let value = interesting_word(rng, len);
                put_word(data, at, width, value, rng.gen_bool(0.2));
            }
        }
        _ => {
            let width = [1, 4, 8][rng.gen_range(0..3)];
            if at + width <= range.end
                && let Some(v) = get_word(data, at, width)
            {
                let delta = rng.gen_range(1..=35u64);
                let v = if rng.gen_bool(0.5) {
                    v.wrapping_add(delta)
                } else {
                    v.wrapping_sub(delta)
                };
                put_word(data, at, width, v, false);
            }
        }
    }
}

fn generic_edit(data: &mut Vec<u8>, corpus: &[Vec<u8>], rng: &mut Rng) -> &'static str {
    if data.is_empty() {
        data.push(rng.r#gen());
        return "insert-byte";
    }
    let len = data.len();
    match rng.gen_range(0..12) {
        0 | 1 => {
            in_place_edit(data, 0..len, rng);
            "byte-edit"
        }
        2 => {
            let at = rng.gen_range(0..len);
            if let Some(b) = data.get_mut(at) {
                *b ^= 1 << rng.gen_range(0..8);
            }
            "flip-bit"
        }
        3 => {
            let at = rng.gen_range(0..len);
            if let Some(b) = data.get_mut(at) {
                *b = INTERESTING_8[rng.gen_range(0..INTERESTING_8.len())];
            }
            "set-interesting-byte"
        }
        4 => {
            data.truncate(rng.gen_range(0..len));
            "truncate"
        }
        5 => {
            let n = chunk_len(rng, len);
            let at = rng.gen_range(0..=len - n);
            data.drain(at..at + n);
            "delete-chunk"
        }
        6 => {
            let n = chunk_len(rng, len);
            let from = rng.gen_range(0..=len - n);
            let to = rng.gen_range(0..=len);
            let chunk: Vec<u8> = data.get(from..from + n).unwrap_or_default().to_vec();
            data.splice(to..to, chunk);
            "duplicate-chunk"
        }
        7 => {
            let n = chunk_len(rng, len);
            let (from, to) = (rng.gen_range(0..=len - n), rng.gen_range(0..=len - n));
            data.copy_within(from..from + n, to);
            "overwrite-chunk"
        }
        8 => {
            let n = chunk_len(rng, 256);
            let at = rng.gen_range(0..=len);
            let bytes: Vec<u8> = if rng.gen_bool(0.5) {
                (0..n).map(|_| rng.r#gen()).collect()
            } else {
                vec![INTERESTING_8[rng.gen_range(0..INTERESTING_8.len())]; n]
            };
            data.splice(at..at, bytes);
            "insert-bytes"
        }
        9 => {
            let at = rng.gen_range(0..len);
            let width = [2, 4, 8][rng.gen_range(0..3)];
            let value = interesting_word(rng, len);
            put_word(data, at, width, value, rng.gen_bool(0.3));
            "set-interesting-word"
        }
        10 => {
            let Some(other) = corpus.get(rng.gen_range(0..corpus.len().max(1))) else {
                return "splice-none";
            };
            let at = rng.gen_range(0..=len);
            let from = rng.gen_range(0..=other.len());
            data.truncate(at);
            data.extend_from_slice(other.get(from..).unwrap_or_default());
            "splice"
        }
        _ => {
            let Some(other) = corpus.get(rng.gen_range(0..corpus.len().max(1))) else {
                return "splice-none";
            };
            if other.is_empty() {
                return "splice-none";
            }
            let n = chunk_len(rng, other.len());
            let from = rng.gen_range(0..=other.len() - n);
            let at = rng.gen_range(0..=len);
            data.splice(
                at..at,
                other.get(from..from + n).unwrap_or_default().to_vec(),
            );
            "splice-chunk"
        }
    }
}

// ------------------------------------------------------------------------------------------
// Text: numbers (JSON and URDF)
// ------------------------------------------------------------------------------------------

fn is_number_byte(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-')
}

/// The span of the first number at or after a random position (wrapping around).
fn number_span(data: &[u8], rng: &mut Rng) -> Option<std::ops::Range<usize>> {
    if data.is_empty() {
        return None;
    }
    let start = rng.gen_range(0..data.len());
    let digit = data
        .iter()
        .skip(start)
        .position(u8::is_ascii_digit)
        .map(|i| i + start)
        .or_else(|| data.iter().position(u8::is_ascii_digit))?;
    let mut lo = digit;
    while lo > 0 && data.get(lo - 1).is_some_and(|&b| is_number_byte(b)) {
        lo -= 1;
    }
    let mut hi = digit;
    while data.get(hi).is_some_and(|&b| is_number_byte(b)) {
        hi += 1;
    }
    Some(lo..hi)
}

fn replace_number(data: &mut Vec<u8>, rng: &mut Rng) {
    if let Some(span) = number_span(data, rng) {
        let token = NUMBER_TOKENS[rng.gen_range(0..NUMBER_TOKENS.len())];
        data.splice(span, token.bytes());
    }
}

// ------------------------------------------------------------------------------------------
// JSON documents
// ------------------------------------------------------------------------------------------

/// A number a JSON value is set to.
fn extreme_number(rng: &mut Rng) -> Value {
    match rng.gen_range(0..14) {
        0 => Value::from(0u64),
        1 => Value::from(-1i64),
        2 => Value::from(1u64),
        3 => Value::from(u64::MAX),
        4 => Value::from(i64::MIN),
        5 => Value::from(1e308),
        6 => Value::from(-1e308),
        7 => Value::from(5e-324),
        8 => Value::from(1u64 << 32),
        9 => Value::from(1_000_000_000_000_000u64),
        10 => Value::from(1_000_000u64),
        11 => Value::from(0.5),
        12 => Value::from(1.000_000_1),
        _ => Value::from((1u64 << 53) + 1),
    }
}

/// A random path into `v`: walk down from the root, stopping with probability 1/3 at each
/// level; child indices in document order.
fn random_path(v: &Value, rng: &mut Rng) -> Vec<usize> {
    let mut path = Vec::new();
    let mut node = v;
    loop {
        let n = match node {
            Value::Array(a) => a.len(),
            Value::Object(o) => o.len(),
            _ => 0,
        };
        if n == 0 || !rng.gen_bool(2.0 / 3.0) {
            return path;
        }
        let i = rng.gen_range(0..n);
        let child = match node {
            Value::Array(a) => a.get(i),
            Value::Object(o) => o.values().nth(i),
            _ => None,
        };
        let Some(child) = child else {
            return path;
        };
        path.push(i);
        node = child;
    }
}

fn node_at<'v>(v: &'v mut Value, path: &[usize]) -> Option<&'v mut Value> {
    let Some((&i, rest)) = path.split_first() else {
        return Some(v);
    };
    let child = match v {
        Value::Array(a) => a.get_mut(i)?,
        Value::Object(o) => o.values_mut().nth(i)?,
        _ => return None,
    };
    node_at(child, rest)
}

/// One structural edit of the parsed document; the text is rewritten. Text that does not
/// parse gets a number replaced instead.
fn json_edit(data: &mut Vec<u8>, rng: &mut Rng) -> &'static str {
    let Ok(mut doc) = serde_json::from_slice::<Value>(data) else {
        replace_number(data, rng);
        return "text-replace-number";
    };
    let name = json_value_edit(&mut doc, rng);
    if let Ok(text) = serde_json::to_vec(&doc) {
        *data = text;
    }
    name
}

fn json_value_edit(doc: &mut Value, rng: &mut Rng) -> &'static str {
    // A third of the edits hit a top-level field (the sizes, gamma, horizon) directly.
    if rng.gen_bool(1.0 / 3.0)
        && let Value::Object(o) = doc
        && !o.is_empty()
    {
        let i = rng.gen_range(0..o.len());
        let Some(key) = o.keys().nth(i).cloned() else {
            return "json-none";
        };
        return match rng.gen_range(0..4) {
            0 => {
                o.remove(&key);
                "json-delete-top-field"
            }
            1 | 2 => {
                o.insert(key, extreme_number(rng));
                "json-top-field-extreme-number"
            }
            _ => {
                o.insert(key, Value::Null);
                "json-top-field-null"
            }
        };
    }
    let path = random_path(doc, rng);
    let Some(node) = node_at(doc, &path) else {
        return "json-none";
    };
    match rng.gen_range(0..9) {
        0 => match node {
            Value::Object(o) if !o.is_empty() => {
                let i = rng.gen_range(0..o.len());
                if let Some(key) = o.keys().nth(i).cloned() {
                    o.remove(&key);
                }
                "json-delete-field"
            }
            _ => {
                *node = extreme_number(rng);
                "json-extreme-number"
            }
        },
        1 | 2 => {
            *node = extreme_number(rng);
            "json-extreme-number"
        }
        3 => {
            *node = match rng.gen_range(0..5) {
                0 => Value::Null,
                1 => Value::Bool(true),
                2 => Value::String("x".into()),
                3 => Value::Array(Vec::new()),
                _ => Value::Object(serde_json::Map::new()),
            };
            "json-other-type"
        }
        4 => match node {
            Value::Array(a) => {
                let keep = rng.gen_range(0..=a.len());
                a.truncate(keep);
                "json-cut-array"
            }
            _ => "json-none",
        },
        5 => match node {
            Value::Array(a) if !a.is_empty() => {
                let i = rng.gen_range(0..a.len());
                if let Some(e) = a.get(i).cloned() {
                    let copies = [1, 2, 10, 1000][rng.gen_range(0..4)];
                    for _ in 0..copies {
                        a.push(e.clone());
                    }
                }
                "json-repeat-element"
            }
            _ => "json-none",
        },
        6 => match node {
            Value::Array(a) if a.len() >= 2 => {
                let (i, j) = (rng.gen_range(0..a.len()), rng.gen_range(0..a.len()));
                a.swap(i, j);
                "json-swap-elements"
            }
            _ => "json-none",
        },
        7 => {
            let inner = std::mem::take(node);
            *node = Value::Array(vec![inner]);
            "json-wrap-in-array"
        }
        _ => match node {
            Value::Object(o) => {
                o.insert("unknown_field".into(), Value::from(1));
                "json-add-field"
            }
            Value::Array(a) => {
                a.clear();
                "json-empty-array"
            }
            other => {
                *other = extreme_number(rng);
                "json-extreme-number"
            }
        },
    }
}

// ------------------------------------------------------------------------------------------
// URDF (XML text)
// ------------------------------------------------------------------------------------------

fn find_from(data: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    data.get(from..)?
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|i| i + from)
}

/// The span of an attribute value (between its quotes) at or after a random position.
fn attribute_value(data: &[u8], rng: &mut Rng) -> Option<std::ops::Range<usize>> {
    let from = rng.gen_range(0..data.len().max(1));
    let eq = find_from(data, from, b"=\"").or_else(|| find_from(data, 0, b"=\""))?;
    let start = eq + 2;
    let end = data.get(start..)?.iter().position(|&b| b == b'"')? + start;
    Some(start..end)
}

/// The span of an element (`<tag .../>` or `<tag ...>...</tag>`) at or after a random position.
fn element(data: &[u8], rng: &mut Rng) -> Option<std::ops::Range<usize>> {
    let from = rng.gen_range(0..data.len().max(1));
    let is_open = |i: usize| {
        data.get(i) == Some(&b'<') && data.get(i + 1).is_some_and(u8::is_ascii_alphabetic)
    };
    let start = (from..data.len())
        .find(|&i| is_open(i))
        .or_else(|| (0..from).find(|&i| is_open(i)))?;
    let name_end = data
        .get(start + 1..)?
        .iter()
        .position(|&b| !(b.is_ascii_alphanumeric() || b == b'_' || b == b':'))?
        + start
        + 1;
    let name = data.get(start + 1..name_end)?;
    let gt = find_from(data, name_end, b">")?;
    if data.get(gt - 1) == Some(&b'/') {
        return Some(start..gt + 1);
    }
    let mut close = b"</".to_vec();
    close.extend_from_slice(name);
    close.push(b'>');
    let end = find_from(data, gt, &close)? + close.len();
    Some(start..end)
}

const JOINT_TYPES: [&str; 8] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "",
    "bogus",
];

const ATTRIBUTE_VALUES: [&str; 9] = [
    "",
    "NaN NaN NaN",
    "1e309 0 0",
    "-1",
    "0",
    "1 2",
    "0 0 0 0",
    "inf",
    "panda_link0",
];

fn xml_edit(data: &mut Vec<u8>, rng: &mut Rng) -> &'static str {
    if data.is_empty() {
        return "xml-none";
    }
    match rng.gen_range(0..8) {
        0 | 1 => {
            replace_number(data, rng);
            "text-replace-number"
        }
        2 => {
            // Delete ` key="value"`.
            let Some(value) = attribute_value(data, rng) else {
                return "xml-none";
            };
            let eq = value.start - 2;
            let start = data
                .get(..eq)
                .and_then(|b| b.iter().rposition(u8::is_ascii_whitespace))
                .unwrap_or(eq);
            data.drain(start..(value.end + 1).min(data.len()));
            "xml-delete-attribute"
        }
        3 => {
            let Some(span) = element(data, rng) else {
                return "xml-none";
            };
            data.drain(span);
            "xml-delete-element"
        }
        4 => {
            let Some(span) = element(data, rng) else {
                return "xml-none";
            };
            let copy = data.get(span.clone()).unwrap_or_default().to_vec();
            data.splice(span.end..span.end, copy);
            "xml-duplicate-element"
        }
        5 => {
            // Another attribute's value: a link named twice, a joint whose parent is its child,
            // a name where a number belongs.
            let (Some(a), Some(b)) = (attribute_value(data, rng), attribute_value(data, rng))
            else {
                return "xml-none";
            };
            let value = data.get(b).unwrap_or_default().to_vec();
            data.splice(a, value);
            "xml-swap-attribute-value"
        }
        6 => {
            let from = rng.gen_range(0..data.len());
            let Some(at) =
                find_from(data, from, b"type=\"").or_else(|| find_from(data, 0, b"type=\""))
            else {
                return "xml-none";
            };
            let start = at + 6;
            let Some(len) = data
                .get(start..)
                .and_then(|b| b.iter().position(|&c| c == b'"'))
            else {
                return "xml-none";
            };
            let new = JOINT_TYPES[rng.gen_range(0..JOINT_TYPES.len())];
            data.splice(start..start + len, new.bytes());
            "xml-change-type"
        }
        _ => {
            let Some(value) = attribute_value(data, rng) else {
                return "xml-none";
            };
            let new = ATTRIBUTE_VALUES[rng.gen_range(0..ATTRIBUTE_VALUES.len())];
            data.splice(value, new.bytes());
            "xml-set-attribute-value"
        }
    }
}

// ------------------------------------------------------------------------------------------
// .rrd
// ------------------------------------------------------------------------------------------

/// `.rrd` framing (see `ilirl_record::read`): a 12-byte stream header, messages of a 16-byte
/// header (kind, payload length; u64 LE) and their payload, an end message (kind 0), a 32-byte
/// stream footer giving the end payload's span and xxh32; ilirl's checksum text in the last
/// data message.
pub mod rrd {
    use super::*;

    const STREAM_HEADER: usize = 12;
    const MESSAGE_HEADER: usize = 16;
    const STREAM_FOOTER: usize = 32;
    const KIND_END: u64 = 0;
    const KIND_ARROW: u64 = 2;

    /// One message: header offset, kind, payload length.
    #[derive(Debug, Clone, Copy)]
    pub struct Frame {
        pub offset: usize,
        pub kind: u64,
        pub len: usize,
    }

    impl Frame {
        pub fn end(&self) -> usize {
            self.offset + MESSAGE_HEADER + self.len
        }
    }

    /// The messages whose headers and payloads lie inside `data`, up to and with the end
    /// message.
    pub fn frames(data: &[u8]) -> Vec<Frame> {
        let mut out = Vec::new();
        let mut at = STREAM_HEADER;
        while let (Some(kind), Some(len)) = (get_word(data, at, 8), get_word(data, at + 8, 8)) {
            let Some(len) = usize::try_from(len)
                .ok()
                .filter(|&l| l <= data.len() - at - MESSAGE_HEADER)
            else {
                break;
            };
            let frame = Frame {
                offset: at,
                kind,
                len,
            };
            out.push(frame);
            if kind == KIND_END || kind > 3 {
                break;
            }
            at = frame.end();
        }
        out
    }

    /// Point the stream footer at the end message's payload again (after messages before it
    /// moved). Its xxh32 is left alone: the end payload itself is not edited here.
    pub fn fix_footer(data: &mut [u8]) {
        let Some(end) = frames(data).into_iter().find(|f| f.kind == KIND_END) else {
            return;
        };
        let footer = end.end();
        if footer + STREAM_FOOTER > data.len() {
            return;
        }
        put_word(data, footer, 8, (end.offset + MESSAGE_HEADER) as u64, false);
        put_word(data, footer + 8, 8, end.len as u64, false);
    }

    /// Rewrite ilirl's checksum text (`bytes=N crc32=XXXXXXXX`, stored as an LZ4 literal in
    /// the last data message) for the bytes before that message, when N keeps its width.
    pub fn refresh_checksum(data: &mut [u8]) -> bool {
        let Some(last) = frames(data)
            .into_iter()
            .rev()
            .find(|f| f.kind == KIND_ARROW)
        else {
            return false;
        };
        let Some(text_at) = find_from(data, last.offset, b"bytes=").filter(|&i| i < last.end())
        else {
            return false;
        };
        let digits_at = text_at + 6;
        let Some(digits) = data
            .get(digits_at..)
            .and_then(|b| b.iter().position(|c| !c.is_ascii_digit()))
        else {
            return false;
        };
        let crc_at = digits_at + digits + 7;
        if data.get(digits_at + digits..crc_at) != Some(b" crc32=") {
            return false;
        }
        let crc = format!(
            "{:08x}",
            crc32fast::hash(data.get(..last.offset).unwrap_or_default())
        );
        // The same number of bytes: the count zero-padded to the width written (the reader
        // parses "0101234" as 101234), or one digit wider in place of one of the two line
        // breaks after the CRC (the reader reads the first two words only).
        let count = last.offset.to_string();
        let text = if count.len() <= digits {
            format!("bytes={:0>digits$} crc32={crc}", last.offset)
        } else if count.len() == digits + 1 && data.get(crc_at + 8..crc_at + 10) == Some(b"\n\n") {
            format!("bytes={count} crc32={crc}\n")
        } else {
            return false;
        };
        match data.get_mut(text_at..text_at + text.len()) {
            Some(dst) => {
                dst.copy_from_slice(text.as_bytes());
                true
            }
            None => false,
        }
    }

    /// A protobuf field: number, wire type, and its value (the varint, or the bytes).
    struct Field<'a> {
        number: u64,
        wire: u64,
        varint: u64,
        bytes: &'a [u8],
    }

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

    fn put_varint(out: &mut Vec<u8>, mut v: u64) {
        while v >= 0x80 {
            out.push((v as u8) | 0x80);
            v >>= 7;
        }
        out.push(v as u8);
    }

    fn fields(mut b: &[u8]) -> Option<Vec<Field<'_>>> {
        let mut out = Vec::new();
        while !b.is_empty() {
            let key = varint(&mut b)?;
            let (number, wire) = (key >> 3, key & 7);
            let (varint_value, bytes) = match wire {
                0 => (varint(&mut b)?, &[][..]),
                1 | 5 => {
                    let n = if wire == 1 { 8 } else { 4 };
                    let (v, rest) = b.split_at_checked(n)?;
                    b = rest;
                    (0, v)
                }
                2 => {
                    let n = usize::try_from(varint(&mut b)?).ok()?;
                    let (v, rest) = b.split_at_checked(n)?;
                    b = rest;
                    (0, v)
                }
                _ => return None,
            };
            out.push(Field {
                number,
                wire,
                varint: varint_value,
                bytes,
            });
        }
        Some(out)
    }

    /// An LZ4 block (the format `lz4_flex::block` reads), at most `max` bytes out (and never
    /// more than [`MAX_INPUT_BYTES`]: `max` comes from the input, which earlier edits may have
    /// set to anything).
    fn lz4_decompress(src: &[u8], max: usize) -> Option<Vec<u8>> {
        let max = max.min(MAX_INPUT_BYTES);
        let mut out = Vec::with_capacity(max);
        let mut i = 0;
        let length = |i: &mut usize, mut n: usize| -> Option<usize> {
            if n == 15 {
                loop {
                    let b = *src.get(*i)?;
                    *i += 1;
                    n += usize::from(b);
                    if b != 255 {
                        break;
                    }
                }
            }
            Some(n)
        };
        loop {
            let token = *src.get(i)?;
            i += 1;
            let literals = length(&mut i, usize::from(token >> 4))?;
            out.extend_from_slice(src.get(i..i + literals)?);
            i += literals;
            if i >= src.len() {
                return (out.len() <= max).then_some(out);
            }
            let offset = usize::from(u16::from_le_bytes([*src.get(i)?, *src.get(i + 1)?]));
            i += 2;
            let n = length(&mut i, usize::from(token & 15))? + 4;
            if offset == 0 || offset > out.len() || out.len() + n > max {
                return None;
            }
            let start = out.len() - offset;
            for k in 0..n {
                let b = *out.get(start + k)?;
                out.push(b);
            }
        }
    }

    /// `bytes` as one LZ4 block of literals only.
    fn lz4_literals(bytes: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(bytes.len() + bytes.len() / 255 + 2);
        let n = bytes.len();
        if n < 15 {
            out.push((n as u8) << 4);
        } else {
            out.push(0xf0);
            let mut rest = n - 15;
            while rest >= 255 {
                out.push(255);
                rest -= 255;
            }
            out.push(rest as u8);
        }
        out.extend_from_slice(bytes);
        out
    }

    /// Edit the Arrow IPC inside data message `frame`: decompress its LZ4 payload, edit the
    /// IPC bytes (flatbuffer metadata and buffers), store them again as LZ4 literals, and
    /// rewrite the protobuf and the message length. `false` if the message does not parse.
    fn edit_arrow(data: &mut Vec<u8>, frame: Frame, rng: &mut Rng) -> bool {
        rewrite_arrow(data, frame, |ipc| {
            let len = ipc.len();
            for _ in 0..rng.gen_range(1..=4) {
                if rng.gen_bool(0.8) {
                    in_place_edit(ipc, 0..len, rng);
                } else {
                    generic_edit(ipc, &[], rng);
                }
            }
        })
    }

    /// [`edit_arrow`] with the edit given.
    pub fn rewrite_arrow(
        data: &mut Vec<u8>,
        frame: Frame,
        edit: impl FnOnce(&mut Vec<u8>),
    ) -> bool {
        let payload = frame.offset + MESSAGE_HEADER..frame.end();
        let Some(fields) = data.get(payload.clone()).and_then(fields) else {
            return false;
        };
        let compression = fields
            .iter()
            .find(|f| f.number == 2)
            .map_or(0, |f| f.varint);
        let size = fields
            .iter()
            .find(|f| f.number == 3)
            .map_or(0, |f| f.varint);
        let Some(stored) = fields.iter().find(|f| f.number == 5 && f.wire == 2) else {
            return false;
        };
        let mut ipc = if compression == 2 {
            match usize::try_from(size)
                .ok()
                .and_then(|n| lz4_decompress(stored.bytes, n))
            {
                Some(ipc) => ipc,
                None => return false,
            }
        } else {
            stored.bytes.to_vec()
        };
        edit(&mut ipc);
        let new_payload = if compression == 2 {
            lz4_literals(&ipc)
        } else {
            ipc.clone()
        };
        let mut proto = Vec::with_capacity(new_payload.len() + 64);
        for f in &fields {
            put_varint(&mut proto, (f.number << 3) | f.wire);
            match (f.number, f.wire) {
                (3, 0) if compression == 2 => put_varint(&mut proto, ipc.len() as u64),
                (_, 0) => put_varint(&mut proto, f.varint),
                (5, 2) => {
                    put_varint(&mut proto, new_payload.len() as u64);
                    proto.extend_from_slice(&new_payload);
                }
                (_, 2) => {
                    put_varint(&mut proto, f.bytes.len() as u64);
                    proto.extend_from_slice(f.bytes);
                }
                _ => proto.extend_from_slice(f.bytes),
            }
        }
        put_word(data, frame.offset + 8, 8, proto.len() as u64, false);
        data.splice(payload, proto);
        true
    }

    /// Footer and checksum made consistent with the edited messages.
    pub fn repair(data: &mut [u8]) {
        fix_footer(data);
        refresh_checksum(data);
    }

    /// Remove the checksum message (a file as rerun itself writes it): the data messages are
    /// then decoded without a checksum vouching for them.
    pub fn strip_checksum(data: &mut Vec<u8>) {
        if let Some(last) = frames(data)
            .into_iter()
            .rev()
            .find(|f| f.kind == KIND_ARROW)
        {
            data.drain(last.offset..last.end());
            fix_footer(data);
        }
    }

    pub fn edit(data: &mut Vec<u8>, rng: &mut Rng) -> &'static str {
        let frames = frames(data);
        let data_frames: Vec<Frame> = frames
            .iter()
            .copied()
            .filter(|f| f.kind != KIND_END)
            .collect();
        let Some(&frame) = frames.get(rng.gen_range(0..frames.len().max(1))) else {
            return "rrd-none";
        };
        match rng.gen_range(0..10) {
            8 | 9 => {
                // The Arrow data inside a message, past LZ4.
                let arrows: Vec<&Frame> = data_frames
                    .iter()
                    .filter(|f| f.kind == KIND_ARROW)
                    .collect();
                let Some(&&f) = arrows.get(rng.gen_range(0..arrows.len().max(1))) else {
                    return "rrd-none";
                };
                if edit_arrow(data, f, rng) {
                    "rrd-edit-arrow"
                } else {
                    "rrd-none"
                }
            }
            0..=2 => {
                // The payload of one message, length kept: reaches protobuf, LZ4 and Arrow.
                let payload = frame.offset + MESSAGE_HEADER..frame.end();
                for _ in 0..rng.gen_range(1..=4) {
                    in_place_edit(data, payload.clone(), rng);
                }
                "rrd-edit-payload"
            }
            3 => {
                let value = if rng.gen_bool(0.5) {
                    (frame.len as u64).wrapping_add_signed(rng.gen_range(-8..=8))
                } else {
                    interesting_word(rng, data.len())
                };
                put_word(data, frame.offset + 8, 8, value, false);
                "rrd-message-length"
            }
            4 => {
                put_word(
                    data,
                    frame.offset,
                    8,
                    [0, 1, 2, 3, 4, 0xff][rng.gen_range(0..6)],
                    false,
                );
                "rrd-message-kind"
            }
            5 => {
                let Some(&f) = data_frames.get(rng.gen_range(0..data_frames.len().max(1))) else {
                    return "rrd-none";
                };
                data.drain(f.offset..f.end());
                "rrd-drop-message"
            }
            6 => {
                let Some(&f) = data_frames.get(rng.gen_range(0..data_frames.len().max(1))) else {
                    return "rrd-none";
                };
                let copy = data.get(f.offset..f.end()).unwrap_or_default().to_vec();
                data.splice(f.end()..f.end(), copy);
                "rrd-duplicate-message"
            }
            _ => {
                let n = data_frames.len();
                if n < 2 {
                    return "rrd-none";
                }
                let i = rng.gen_range(0..n - 1);
                let (Some(a), Some(b)) = (data_frames.get(i), data_frames.get(i + 1)) else {
                    return "rrd-none";
                };
                let first = data.get(a.offset..a.end()).unwrap_or_default().to_vec();
                let second = data.get(b.offset..b.end()).unwrap_or_default().to_vec();
                let mut both = second;
                both.extend_from_slice(&first);
                data.splice(a.offset..b.end(), both);
                "rrd-swap-messages"
            }
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn lz4_literals_decompress_back_and_matches_copy() {
            for n in [0, 1, 14, 15, 16, 269, 270, 600] {
                let bytes: Vec<u8> = (0..n).map(|i| (i * 7 % 251) as u8).collect();
                assert_eq!(lz4_decompress(&lz4_literals(&bytes), n).unwrap(), bytes);
            }
            // "ab" then a match of 6 at offset 2: "abababab".
            assert_eq!(
                lz4_decompress(&[0x22, b'a', b'b', 2, 0, 0x00], 8).unwrap(),
                b"abababab"
            );
            assert_eq!(lz4_decompress(&[0x22, b'a', b'b', 3, 0], 8), None);
        }

        /// The size bound comes from the input: a huge one neither allocates it nor lets the
        /// output grow past [`MAX_INPUT_BYTES`].
        #[test]
        fn lz4_decompress_caps_the_size_the_input_claims() {
            assert_eq!(
                lz4_decompress(&lz4_literals(b"abc"), usize::MAX).unwrap(),
                b"abc"
            );
            // "a", then a match at offset 1 of 4 + 15 + 255 k bytes, then no more literals.
            let block = |k: usize| {
                let mut b = vec![0x1f, b'a', 1, 0];
                b.extend(std::iter::repeat_n(255, k));
                b.extend([0, 0x00]);
                b
            };
            let below = (MAX_INPUT_BYTES - 20) / 255;
            let out = lz4_decompress(&block(below), usize::MAX).unwrap();
            assert_eq!(out.len(), 1 + 4 + 15 + 255 * below);
            assert!(out.iter().all(|&b| b == b'a'));
            assert_eq!(lz4_decompress(&block(below + 1), usize::MAX), None);
        }

        #[test]
        fn protobuf_fields_round_trip() {
            let mut proto = Vec::new();
            put_varint(&mut proto, 3 << 3);
            put_varint(&mut proto, 300);
            put_varint(&mut proto, (5 << 3) | 2);
            put_varint(&mut proto, 3);
            proto.extend_from_slice(b"xyz");
            let f = fields(&proto).unwrap();
            assert_eq!((f[0].number, f[0].varint), (3, 300));
            assert_eq!((f[1].number, f[1].bytes), (5, &b"xyz"[..]));
            assert!(fields(&proto[..proto.len() - 1]).is_none());
        }
    }
}

// ------------------------------------------------------------------------------------------
// MCAP
// ------------------------------------------------------------------------------------------

/// MCAP framing: the 8-byte magic, then records of an opcode (u8), a length (u64 LE) and a
/// body, the footer record (opcode 2) and the magic again.
pub mod mcap {
    use super::*;

    const MAGIC: usize = 8;
    const OP_FOOTER: u8 = 0x02;
    const OP_CHUNK: u8 = 0x06;
    const OP_DATA_END: u8 = 0x0f;

    /// One top-level record: offset of its opcode, opcode, body length.
    #[derive(Debug, Clone, Copy)]
    pub struct Record {
        pub offset: usize,
        pub op: u8,
        pub len: usize,
    }

    impl Record {
        fn body(&self) -> usize {
            self.offset + 9
        }
        fn end(&self) -> usize {
            self.body() + self.len
        }
    }

    /// The top-level records that lie inside `data`, up to and with the footer.
    pub fn records(data: &[u8]) -> Vec<Record> {
        let mut out = Vec::new();
        let mut at = MAGIC;
        while let (Some(&op), Some(len)) = (data.get(at), get_word(data, at + 1, 8)) {
            let Some(len) = usize::try_from(len)
                .ok()
                .filter(|&l| l <= data.len() - at - 9)
            else {
                break;
            };
            let r = Record {
                offset: at,
                op,
                len,
            };
            out.push(r);
            if op == OP_FOOTER {
                break;
            }
            at = r.end();
        }
        out
    }

    /// Set every CRC to 0 ("not computed"): the data section's (data end record), each
    /// chunk's uncompressed CRC and the summary's (footer).
    pub fn zero_crcs(data: &mut [u8]) {
        for r in records(data) {
            match r.op {
                OP_DATA_END if r.len >= 4 => put_word(data, r.body(), 4, 0, false),
                OP_CHUNK if r.len >= 28 => put_word(data, r.body() + 24, 4, 0, false),
                OP_FOOTER if r.len >= 20 => put_word(data, r.body() + 16, 4, 0, false),
                _ => {}
            }
        }
    }

    pub fn edit(data: &mut Vec<u8>, rng: &mut Rng) -> &'static str {
        let records = records(data);
        let Some(&r) = records.get(rng.gen_range(0..records.len().max(1))) else {
            return "mcap-none";
        };
        match rng.gen_range(0..7) {
            0..=2 => {
                for _ in 0..rng.gen_range(1..=4) {
                    in_place_edit(data, r.body()..r.end(), rng);
                }
                "mcap-edit-record-body"
            }
            3 => {
                let value = if rng.gen_bool(0.5) {
                    (r.len as u64).wrapping_add_signed(rng.gen_range(-8..=8))
                } else {
                    interesting_word(rng, data.len())
                };
                put_word(data, r.offset + 1, 8, value, false);
                "mcap-record-length"
            }
            4 => {
                if let Some(op) = data.get_mut(r.offset) {
                    *op = [
                        0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 0x0a, 0x0b, 0x0c, 0x0d, 0x0e, 0x0f, 0x80,
                        0xff,
                    ][rng.gen_range(0..18)];
                }
                "mcap-opcode"
            }
            5 => {
                if rng.gen_bool(0.5) {
                    data.drain(r.offset..r.end());
                    "mcap-drop-record"
                } else {
                    let copy = data.get(r.offset..r.end()).unwrap_or_default().to_vec();
                    data.splice(r.end()..r.end(), copy);
                    "mcap-duplicate-record"
                }
            }
            _ => {
                let i = rng.gen_range(0..records.len().max(1));
                let (Some(a), Some(b)) = (records.get(i), records.get(i + 1)) else {
                    return "mcap-none";
                };
                let first = data.get(a.offset..a.end()).unwrap_or_default().to_vec();
                let mut both = data.get(b.offset..b.end()).unwrap_or_default().to_vec();
                both.extend_from_slice(&first);
                data.splice(a.offset..b.end(), both);
                "mcap-swap-records"
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_stream_gives_the_same_edits() {
        let seed = b"{\"a\": [1, 2.5, -3], \"b\": {\"c\": 1e3}}".to_vec();
        for format in [Format::Json, Format::Xml, Format::Rrd, Format::Mcap] {
            let run = |i| {
                let mut rng = ilirl_core::seed::stream(1, "t", i);
                let mut data = seed.clone();
                let names = mutate(&mut data, format, std::slice::from_ref(&seed), &mut rng);
                (data, names)
            };
            for i in 0..200 {
                let (a, b) = (run(i), run(i));
                assert_eq!(a, b);
                assert!(a.0.len() <= MAX_INPUT_BYTES);
            }
        }
    }
}
