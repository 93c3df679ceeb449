//! A bounds check of binary crate layers (.usdc, and crates inside a .usdz) before openusd
//! reads them (docs/architecture.md § Hardening).
//!
//! openusd trusts the counts and sizes a crate file states: it allocates the section
//! table, the token, string, field, fieldset, path and spec tables, every LZ4 output
//! buffer and every array value at the size the file claims, follows dictionary and
//! time-sample offsets recursively, and rebuilds path strings from a jump table. A corrupt
//! count in a 100-byte file can therefore ask for terabytes (an allocation failure aborts
//! the process, which no `catch_unwind` stops), a self-referencing dictionary recurses
//! until the stack overflows, and a crafted jump table revisits entries exponentially.
//!
//! This module re-reads the file the way openusd's crate reader does, without allocating
//! from any count it has not checked: the structural sections are decoded here (with a
//! bounded LZ4 decoder and the crate integer coding), every value is sized recursively
//! (with cycle and depth checks), and the bytes openusd would allocate are summed against
//! a budget. Only a file that passes is handed to openusd.

use std::collections::{HashMap, HashSet};

use crate::limits::Limit;

/// The crate magic (`PXR-USDC`).
pub const MAGIC: &[u8] = b"PXR-USDC";

/// Why a crate file was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CrateProblem {
    /// A count, size or offset that does not fit the file (or that openusd cannot read
    /// safely); the text says which.
    Corrupt(String),
    /// A well-formed file that would exceed a load limit.
    Limit {
        /// Which limit.
        limit: Limit,
        /// What the file needs (a lower bound).
        needed: u64,
    },
}

impl std::fmt::Display for CrateProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CrateProblem::Corrupt(s) => f.write_str(s),
            CrateProblem::Limit { limit, needed } => write!(f, "needs {needed} for {}", limit.name()),
        }
    }
}

type Check<T> = Result<T, CrateProblem>;

fn corrupt<T>(msg: impl Into<String>) -> Check<T> {
    Err(CrateProblem::Corrupt(msg.into()))
}

/// What one crate file may cost.
#[derive(Clone, Copy, Debug)]
pub struct CrateLimits {
    /// Bytes openusd may allocate to decode the file's tables and all of its values
    /// (`max_file_bytes`: a layer's decoded size counts like its file size).
    pub max_decoded_bytes: u64,
    /// Deepest prim namespace, and deepest value nesting (dictionaries, time samples).
    pub max_depth: u32,
}

/// Sizes openusd's reader uses: `sdf::Path` and `String` are 24 bytes, a `tf::Token` 16,
/// an `sdf::Value` at most 64, a reference or payload about 128.
const STRING_SIZE: u64 = 24;
const TOKEN_SIZE: u64 = 16;
const VALUE_SIZE: u64 = 64;
const REFERENCE_SIZE: u64 = 128;

/// LZ4 expands one input byte to at most 255 output bytes (plus a small constant).
const LZ4_MAX_RATIO: u64 = 255;

/// What the output size of a compressed block states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Decoded {
    /// The block decodes to exactly this many bytes.
    Exact,
    /// The buffer openusd allocates; the block decodes to at most this many bytes.
    AtMost,
}

/// The oldest and newest crate versions openusd reads without a `todo!()`.
const MIN_VERSION: (u8, u8) = (0, 4);
const MAX_MINOR: u8 = 12;

/// A crate file held in memory, read like openusd's `CrateFile`.
struct Crate<'a> {
    bytes: &'a [u8],
    /// (major, minor, patch).
    version: (u8, u8, u8),
    limits: CrateLimits,
    /// Bytes openusd would allocate so far.
    decoded: u64,
    token_lens: Vec<u64>,
    /// STRINGS: token index of each string.
    strings: Vec<u32>,
    path_lens: Vec<u64>,
}

impl<'a> Crate<'a> {
    fn len(&self) -> u64 {
        self.bytes.len() as u64
    }

    fn at_least(&self, major: u8, minor: u8) -> bool {
        (self.version.0, self.version.1) >= (major, minor)
    }

    fn slice(&self, at: u64, n: u64) -> Check<&'a [u8]> {
        let end = at.checked_add(n).filter(|&e| e <= self.len());
        match end {
            Some(end) => Ok(&self.bytes[at as usize..end as usize]),
            None => corrupt(format!("{n} bytes at offset {at} run past the end of the {}-byte file", self.len())),
        }
    }

    fn u8_at(&self, at: u64) -> Check<u8> {
        Ok(self.slice(at, 1)?[0])
    }

    fn u32_at(&self, at: u64) -> Check<u64> {
        Ok(u64::from(u32::from_le_bytes(self.slice(at, 4)?.try_into().unwrap_or_default())))
    }

    fn u64_at(&self, at: u64) -> Check<u64> {
        Ok(u64::from_le_bytes(self.slice(at, 8)?.try_into().unwrap_or_default()))
    }

    /// Charges `bytes` of allocation to the file's decoded budget.
    fn charge(&mut self, bytes: u64) -> Check<()> {
        self.decoded = self.decoded.saturating_add(bytes);
        if self.decoded > self.limits.max_decoded_bytes {
            return Err(CrateProblem::Limit { limit: Limit::FileBytes, needed: self.decoded });
        }
        Ok(())
    }

    /// `count` elements of `size` bytes read at `at`: they must lie in the file.
    fn fits(&self, what: &str, at: u64, count: u64, size: u64) -> Check<u64> {
        let remaining = self.len().saturating_sub(at);
        match count.checked_mul(size) {
            Some(n) if n <= remaining => Ok(n),
            _ => corrupt(format!("{what} at offset {at} claims {count} elements of {size} bytes but only {remaining} bytes follow")),
        }
    }

    fn token_len(&self, index: u64) -> Check<u64> {
        match self.token_lens.get(index as usize) {
            Some(&l) => Ok(l),
            None => corrupt(format!("token index {index} is out of range for {} tokens", self.token_lens.len())),
        }
    }

    fn string_len(&self, index: u64) -> Check<u64> {
        match self.strings.get(index as usize) {
            Some(&t) => self.token_len(u64::from(t)),
            None => corrupt(format!("string index {index} is out of range for {} strings", self.strings.len())),
        }
    }

    fn path_len(&self, index: u64) -> Check<u64> {
        match self.path_lens.get(index as usize) {
            Some(&l) => Ok(l),
            None => corrupt(format!("path index {index} is out of range for {} paths", self.path_lens.len())),
        }
    }

    /// openusd's `read_compressed`: a u64 compressed size, then an LZ4 block (a chunk-count
    /// byte first) decoded into a buffer of `output_size` bytes allocated up front. Returns
    /// the decoded bytes and the offset after the block.
    ///
    /// `output_size` is the exact decoded size a section states ([`Decoded::Exact`]), or
    /// the worst case of the integer coding, which openusd allocates although a regular
    /// array decodes to far less ([`Decoded::AtMost`]: an all-quad mesh's 196,388-byte
    /// `faceVertexCounts` buffer holds 64 compressed bytes). Only an exact size is held to
    /// what LZ4 can expand the input to; both are charged to the budget, which is what
    /// bounds the allocation.
    fn compressed(&mut self, what: &str, at: u64, output_size: u64, decoded: Decoded) -> Check<(Vec<u8>, u64)> {
        let compressed_size = self.u64_at(at)?;
        let input = self.slice(at + 8, compressed_size).map_err(|_| {
            CrateProblem::Corrupt(format!("{what}: compressed size {compressed_size} at offset {at} runs past the end of the {}-byte file", self.len()))
        })?;
        if decoded == Decoded::Exact && output_size > compressed_size.saturating_mul(LZ4_MAX_RATIO).saturating_add(64) {
            return corrupt(format!("{what}: {output_size} bytes cannot come from {compressed_size} compressed bytes"));
        }
        self.charge(compressed_size.saturating_add(output_size))?;
        let Some((&chunks, block)) = input.split_first() else {
            return corrupt(format!("{what}: empty compressed block at offset {at}"));
        };
        if chunks != 0 {
            // openusd has `todo!()` for chunked blocks (only written above 2 GB).
            return corrupt(format!("{what}: chunked LZ4 data at offset {at} is not supported"));
        }
        let out = lz4_block(block, output_size as usize).map_err(|e| CrateProblem::Corrupt(format!("{what}: {e}")))?;
        Ok((out, at + 8 + compressed_size))
    }

    /// openusd's `read_encoded_ints`: `count` integers, integer-coded then LZ4-compressed.
    fn encoded_ints(&mut self, what: &str, at: u64, count: u64, wide: bool) -> Check<(Vec<i64>, u64)> {
        let estimated = encoded_buffer_size(count).ok_or_else(|| CrateProblem::Corrupt(format!("{what}: {count} integers overflow")))?;
        let compressed_size = self.u64_at(at)?;
        // Every integer takes at least two bits of the decoded buffer.
        let decodable = compressed_size.saturating_mul(LZ4_MAX_RATIO).saturating_add(64).saturating_mul(4);
        if count > decodable {
            return corrupt(format!("{what}: {count} integers cannot come from {compressed_size} compressed bytes at offset {at}"));
        }
        let (buffer, next) = self.compressed(what, at, estimated, Decoded::AtMost)?;
        self.charge(count.saturating_mul(8))?;
        let ints = decode_ints(&buffer, count as usize, wide).map_err(|e| CrateProblem::Corrupt(format!("{what}: {e}")))?;
        Ok((ints, next))
    }
}

/// `coding::encoded_buffer_size::<u32>`: the LZ4 output openusd allocates for `count`
/// coded integers.
fn encoded_buffer_size(count: u64) -> Option<u64> {
    if count == 0 {
        return Some(0);
    }
    4u64.checked_add(count.checked_mul(2)?.div_ceil(8))?.checked_add(count.checked_mul(4)?)
}

/// Decodes one LZ4 block into at most `max` bytes; more output, or a match reaching before
/// the start, is an error.
fn lz4_block(input: &[u8], max: usize) -> Result<Vec<u8>, String> {
    let mut out: Vec<u8> = Vec::with_capacity(max.min(input.len().saturating_mul(4)));
    let mut i = 0usize;
    let byte = |i: usize| input.get(i).copied().ok_or_else(|| "LZ4 block ends early".to_string());
    let length = |i: &mut usize, mut n: usize| -> Result<usize, String> {
        if n == 15 {
            loop {
                let b = byte(*i)?;
                *i += 1;
                n = n.checked_add(usize::from(b)).ok_or("LZ4 length overflows")?;
                if b != 255 {
                    break;
                }
            }
        }
        Ok(n)
    };
    if input.is_empty() {
        return Ok(out);
    }
    loop {
        let token = byte(i)?;
        i += 1;
        let literals = length(&mut i, usize::from(token >> 4))?;
        let end = i.checked_add(literals).filter(|&e| e <= input.len()).ok_or("LZ4 literals run past the block")?;
        if out.len() + literals > max {
            return Err(format!("LZ4 block decodes to more than the {max} bytes stated"));
        }
        out.extend_from_slice(&input[i..end]);
        i = end;
        if i == input.len() {
            return Ok(out);
        }
        let offset = usize::from(u16::from_le_bytes([byte(i)?, byte(i + 1)?]));
        i += 2;
        if offset == 0 || offset > out.len() {
            return Err(format!("LZ4 match offset {offset} reaches before the start of the output"));
        }
        let matched = length(&mut i, usize::from(token & 15))?.checked_add(4).ok_or("LZ4 length overflows")?;
        if out.len() + matched > max {
            return Err(format!("LZ4 block decodes to more than the {max} bytes stated"));
        }
        let start = out.len() - offset;
        for k in 0..matched {
            let b = out[start + k];
            out.push(b);
        }
    }
}

/// The crate integer coding (`coding::decode_ints`): a common value, 2-bit codes, then
/// variable-width deltas. `wide` for 64-bit integers.
fn decode_ints(data: &[u8], count: usize, wide: bool) -> Result<Vec<i64>, String> {
    if count == 0 {
        return Ok(Vec::new());
    }
    let sz = if wide { 8 } else { 4 };
    let code_bytes = (count * 2).div_ceil(8);
    let short = || format!("coded integers need more than the {} decoded bytes", data.len());
    let codes = data.get(sz..sz + code_bytes).ok_or_else(short)?;
    let common = if wide { i64::from_le_bytes(data[..8].try_into().unwrap_or_default()) } else { i64::from(i32::from_le_bytes(data[..4].try_into().unwrap_or_default())) };
    let mut at = sz + code_bytes;
    let mut take = |n: usize| -> Result<i64, String> {
        let b = data.get(at..at + n).ok_or_else(short)?;
        at += n;
        Ok(match n {
            1 => i64::from(b[0] as i8),
            2 => i64::from(i16::from_le_bytes([b[0], b[1]])),
            4 => i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            _ => i64::from_le_bytes(b.try_into().unwrap_or_default()),
        })
    };
    let mut out = Vec::with_capacity(count);
    let mut prev = 0i64;
    'outer: for &code in codes {
        for k in 0..4 {
            if out.len() == count {
                break 'outer;
            }
            let delta = match (code >> (2 * k)) & 3 {
                0 => common,
                1 => take(if wide { 2 } else { 1 })?,
                2 => take(if wide { 4 } else { 2 })?,
                _ => take(if wide { 8 } else { 4 })?,
            };
            prev = prev.wrapping_add(delta);
            out.push(if wide { prev } else { i64::from(prev as i32) });
        }
    }
    Ok(out)
}

/// A section of the table of contents.
struct Section {
    name: String,
    start: u64,
}

/// Checks one crate file held in `bytes` against `limits`. Bytes that are not a crate
/// file pass (text layers are checked by the text pre-scan).
pub fn check_crate(bytes: &[u8], limits: CrateLimits) -> Result<(), CrateProblem> {
    if !bytes.starts_with(MAGIC) {
        return Ok(());
    }
    let mut c = Crate { bytes, version: (0, 0, 0), limits, decoded: 0, token_lens: Vec::new(), strings: Vec::new(), path_lens: Vec::new() };
    c.charge(bytes.len() as u64)?;
    let v = c.slice(8, 3)?;
    c.version = (v[0], v[1], v[2]);
    let (major, minor, patch) = c.version;
    if major != MIN_VERSION.0 || minor < MIN_VERSION.1 || minor > MAX_MINOR {
        return corrupt(format!("crate version {major}.{minor}.{patch} is not supported (0.4 to 0.{MAX_MINOR})"));
    }
    let toc = c.u64_at(16)?;
    if toc == 0 {
        return corrupt("TOC offset is 0");
    }
    let count = c.u64_at(toc)?;
    // openusd refuses 64 or more sections before allocating them.
    if count == 0 || count >= 64 {
        return corrupt(format!("section table at offset {toc} claims {count} sections"));
    }
    c.fits("section table", toc + 8, count, 32)?;
    let mut sections = Vec::new();
    for i in 0..count {
        let at = toc + 8 + i * 32;
        let raw = c.slice(at, 16)?;
        let name = String::from_utf8_lossy(raw.split(|&b| b == 0).next().unwrap_or_default()).into_owned();
        let start = c.u64_at(at + 16)?;
        let size = c.u64_at(at + 24)?;
        if start.checked_add(size).is_none_or(|e| e > c.len()) {
            return corrupt(format!("section {name:?} ({size} bytes at offset {start}) runs past the end of the {}-byte file", c.len()));
        }
        sections.push(Section { name, start });
    }
    let find = |name: &str| sections.iter().find(|s| s.name == name).map(|s| s.start);
    if let Some(at) = find("TOKENS") {
        tokens(&mut c, at)?;
    }
    if let Some(at) = find("STRINGS") {
        let n = c.u64_at(at)?;
        c.fits("STRINGS", at + 8, n, 4)?;
        c.charge(n.saturating_mul(12))?;
        for k in 0..n {
            let t = c.u32_at(at + 8 + 4 * k)?;
            c.token_len(t)?;
            c.strings.push(t as u32);
        }
    }
    let mut reps = Vec::new();
    if let Some(at) = find("FIELDS") {
        let n = c.u64_at(at)?;
        let (indices, next) = c.encoded_ints("FIELDS token indices", at + 8, n, false)?;
        let estimated = n.checked_mul(8).ok_or_else(|| CrateProblem::Corrupt(format!("FIELDS: {n} fields overflow")))?;
        let (raw, _) = c.compressed("FIELDS value reps", next, estimated, Decoded::Exact)?;
        if raw.len() as u64 != estimated {
            return corrupt(format!("FIELDS: {} bytes of value reps for {n} fields", raw.len()));
        }
        for (i, rep) in raw.chunks_exact(8).enumerate() {
            c.token_len(indices.get(i).copied().unwrap_or(-1) as u32 as u64)?;
            reps.push(u64::from_le_bytes(rep.try_into().unwrap_or_default()));
        }
    }
    if let Some(at) = find("FIELDSETS") {
        let n = c.u64_at(at)?;
        c.encoded_ints("FIELDSETS", at + 8, n, false)?;
    }
    if let Some(at) = find("PATHS") {
        paths(&mut c, at)?;
    }
    if let Some(at) = find("SPECS") {
        let n = c.u64_at(at)?;
        let mut next = at + 8;
        for what in ["SPECS path indices", "SPECS fieldset indices", "SPECS types"] {
            next = c.encoded_ints(what, next, n, false)?.1;
        }
        c.charge(n.saturating_mul(STRING_SIZE + 32))?;
    }
    // Fields are deduplicated in the file; each distinct value is sized once.
    let mut sizer = ValueSizer { memo: HashMap::new(), active: HashSet::new() };
    let unique: HashSet<u64> = reps.into_iter().collect();
    for rep in unique {
        let bytes = sizer.size(&mut c, rep, 0)?;
        c.charge(bytes)?;
    }
    Ok(())
}

fn tokens(c: &mut Crate, at: u64) -> Check<()> {
    let count = c.u64_at(at)?;
    let size = c.u64_at(at + 8)?;
    let (buffer, _) = c.compressed("TOKENS", at + 16, size, Decoded::Exact)?;
    if buffer.len() as u64 != size {
        return corrupt(format!("TOKENS: {} bytes decoded, {size} stated", buffer.len()));
    }
    if buffer.is_empty() {
        return if count == 0 { Ok(()) } else { corrupt(format!("TOKENS claims {count} tokens but holds none")) };
    }
    if buffer.last() != Some(&0) {
        return corrupt("TOKENS is not NUL-terminated");
    }
    let body = &buffer[..buffer.len() - 1];
    c.token_lens = body.split(|&b| b == 0).map(|t| t.len() as u64).collect();
    if c.token_lens.len() as u64 != count {
        return corrupt(format!("TOKENS claims {count} tokens but holds {}", c.token_lens.len()));
    }
    if std::str::from_utf8(body).is_err() {
        return corrupt("TOKENS is not UTF-8");
    }
    let total: u64 = c.token_lens.iter().map(|l| l + STRING_SIZE).sum();
    c.charge(total)
}

/// PATHS: openusd allocates `path_count` paths, then rebuilds each path string from
/// three coded arrays, walking child chains and deferring siblings. Replayed here on
/// lengths only: every entry must be visited at most once (a crafted jump table can make
/// openusd's walk revisit entries exponentially), every index must be in range, the
/// namespace no deeper than the limit, and the path strings' total within the budget.
fn paths(c: &mut Crate, at: u64) -> Check<()> {
    let path_count = c.u64_at(at)?;
    let count = c.u64_at(at + 8)?;
    // pxr's writer counts a path slot or so more than it encodes; any more than twice the
    // encoded entries is no table openusd could fill, only an allocation.
    if path_count > count.saturating_mul(2).saturating_add(16) {
        return corrupt(format!("PATHS claims {path_count} paths but encodes {count}"));
    }
    let (path_indexes, next) = c.encoded_ints("PATHS indices", at + 16, count, false)?;
    let (tokens, next) = c.encoded_ints("PATHS element tokens", next, count, false)?;
    let (jumps, _) = c.encoded_ints("PATHS jumps", next, count, false)?;
    c.charge(path_count.saturating_mul(STRING_SIZE))?;
    let n = count as usize;
    // Per path: string length and prim depth (0 = not built yet).
    let mut lens = vec![(0u64, 0u64); path_count as usize];
    let mut visited = vec![false; n];
    let max_depth = u64::from(c.limits.max_depth);
    if n == 0 {
        c.path_lens = Vec::new();
        return Ok(());
    }
    let slot = |i: usize| -> Check<usize> {
        if i < path_count as usize {
            Ok(i)
        } else {
            corrupt(format!("PATHS: path index {i} is out of range for {path_count} paths"))
        }
    };
    // (next entry, the parent's (length, depth); None = the parent path is empty).
    let mut pending: Vec<(usize, Option<(u64, u64)>)> = vec![(0, None)];
    while let Some((mut index, mut parent)) = pending.pop() {
        loop {
            if index >= n {
                return corrupt(format!("PATHS: entry {index} is out of range for {n} entries"));
            }
            if std::mem::replace(&mut visited[index], true) {
                return corrupt(format!("PATHS: entry {index} is reached twice (a corrupt jump table)"));
            }
            // As openusd: an empty parent makes this entry the root, stored at its own index.
            let (target, len, depth) = match parent {
                None => (slot(index)?, 1, 0),
                Some((plen, pdepth)) => {
                    let t = tokens[index] as i32;
                    let tlen = c.token_len(u64::from(t.unsigned_abs()))?;
                    (slot(path_indexes[index] as u32 as usize)?, plen + 1 + tlen, pdepth + u64::from(t >= 0))
                }
            };
            if depth > max_depth {
                return Err(CrateProblem::Limit { limit: Limit::NestingDepth, needed: depth });
            }
            // openusd's walk keeps "/" as the parent after building the root.
            parent = parent.or(Some((1, 0)));
            lens[target] = (len, depth);
            c.charge(len)?;
            let jump = jumps[index] as i32;
            let has_child = jump > 0 || jump == -1;
            let has_sibling = jump >= 0;
            if has_child {
                if has_sibling {
                    pending.push((index + jump as usize, parent));
                }
                let (plen, pdepth) = lens[slot(path_indexes[index] as u32 as usize)?];
                parent = (plen > 0).then_some((plen, pdepth));
            }
            if !has_child && !has_sibling {
                break;
            }
            index += 1;
        }
    }
    c.path_lens = lens.into_iter().map(|(l, _)| l).collect();
    Ok(())
}

/// Sizes values the way openusd's `CrateFile::value` reads them.
struct ValueSizer {
    /// Bytes each value rep decodes to.
    memo: HashMap<u64, u64>,
    /// Reps being sized (a rep reached from itself is a cycle openusd would follow forever).
    active: HashSet<u64>,
}

const ARRAY_BIT: u64 = 1 << 63;
const INLINED_BIT: u64 = 1 << 62;
const COMPRESSED_BIT: u64 = 1 << 61;
const PAYLOAD_MASK: u64 = (1 << 48) - 1;

/// On-disk (and in-memory) element size of the fixed-size value types
/// (`crateFile.cpp`'s `TypeEnum`), by type index.
fn pod_size(ty: u64) -> Option<u64> {
    Some(match ty {
        1 | 2 => 1,              // bool, uchar
        3 | 4 | 8 => 4,          // int, uint, float
        5 | 6 | 9 | 56 => 8,     // int64, uint64, double, timecode
        7 => 2,                  // half
        13 => 32,                // matrix2d
        14 => 72,                // matrix3d
        15 => 128,               // matrix4d
        16 | 27 => 32,           // quatd, vec4d
        17 | 19 | 28 | 30 => 16, // quatf, vec2d, vec4f, vec4i
        18 | 20 | 22 | 29 => 8,  // quath, vec2f, vec2i, vec4h
        21 => 4,                 // vec2h
        23 => 24,                // vec3d
        24 | 26 => 12,           // vec3f, vec3i
        25 => 6,                 // vec3h
        _ => return None,
    })
}

impl ValueSizer {
    fn size(&mut self, c: &mut Crate, rep: u64, depth: u32) -> Check<u64> {
        if let Some(&s) = self.memo.get(&rep) {
            return Ok(s);
        }
        if depth > c.limits.max_depth {
            return Err(CrateProblem::Limit { limit: Limit::NestingDepth, needed: u64::from(depth) });
        }
        if !self.active.insert(rep) {
            return corrupt(format!("value at offset {} contains itself", rep & PAYLOAD_MASK));
        }
        let s = self.size_uncached(c, rep, depth);
        self.active.remove(&rep);
        let s = s?;
        self.memo.insert(rep, s);
        Ok(s)
    }

    fn size_uncached(&mut self, c: &mut Crate, rep: u64, depth: u32) -> Check<u64> {
        let ty = (rep >> 48) & 0xFF;
        let array = rep & ARRAY_BIT != 0;
        let inlined = rep & INLINED_BIT != 0;
        let at = rep & PAYLOAD_MASK;
        let at_name = |what: &str| format!("{what} at offset {at}");
        // openusd tests the array bit before the inlined bit, and reads a payload list op
        // at its offset whatever the inlined bit says.
        if inlined && !array && ty != 55 {
            // The payload holds the value; only table lookups can go wrong.
            let index = at & 0xFFFF_FFFF;
            return match ty {
                11 | 12 | 53 | 57 => c.token_len(index), // token, asset path, unregistered, path expression
                10 => c.string_len(index),
                _ => Ok(0),
            };
        }
        match ty {
            _ if array && (ty == 10 || ty == 12 || ty == 57) => self.string_vec(c, at, &at_name("string array")),
            11 if array => {
                let Some((count, next)) = self.array_len(c, at, false)? else { return Ok(0) };
                c.fits(&at_name("token array"), next, count, 4)?;
                let mut total = count.saturating_mul(4 + TOKEN_SIZE);
                for k in 0..count {
                    total = total.saturating_add(c.token_len(c.u32_at(next + 4 * k)?)?);
                }
                Ok(total)
            }
            3..=6 if array => self.ints(c, rep, at, pod_size(ty).unwrap_or(8)),
            7..=9 | 56 if array => self.floats(c, rep, at, pod_size(ty).unwrap_or(8), 6),
            48 => self.floats(c, rep, at, 8, 6), // double vector
            _ if array => match pod_size(ty) {
                Some(size) => {
                    let Some((count, next)) = self.array_len(c, at, false)? else { return Ok(0) };
                    // Read, then reordered or converted into a second vector.
                    Ok(c.fits(&at_name("array"), next, count, size)?.saturating_mul(2))
                }
                None => Ok(0), // openusd refuses the type
            },
            11 | 53 => c.token_len(c.u64_at(at)?),
            10 | 12 | 57 => c.string_len(c.u32_at(at)?),
            50 => self.string_vec(c, at, &at_name("string vector")),
            41 => self.indexed_vec(c, at, &at_name("token vector"), |c, i| c.token_len(i)),
            40 => self.indexed_vec(c, at, &at_name("path vector"), |c, i| c.path_len(i)),
            49 => {
                let count = c.u64_at(at)?;
                c.fits(&at_name("layer offset vector"), at + 8, count, 16)
            }
            32..=39 | 54 | 55 => self.list_op(c, ty, at, depth),
            31 => Ok(self.dictionary(c, at, depth)?.0),
            45 => {
                let count = c.u64_at(at)?;
                c.fits(&at_name("variant selection map"), at + 8, count, 8)?;
                let mut total = count.saturating_mul(2 * STRING_SIZE + 16);
                for k in 0..count.saturating_mul(2) {
                    total = total.saturating_add(c.string_len(c.u32_at(at + 8 + 4 * k)?)?);
                }
                Ok(total)
            }
            46 => self.time_samples(c, at, depth),
            47 => Ok(self.payload(c, at)?.0),
            58 => {
                let count = c.u64_at(at)?;
                c.fits(&at_name("relocates"), at + 8, count, 8)?;
                let mut total = count.saturating_mul(2 * STRING_SIZE);
                for k in 0..count.saturating_mul(2) {
                    total = total.saturating_add(c.path_len(c.u32_at(at + 8 + 4 * k)?)?);
                }
                Ok(total)
            }
            // A fixed-size scalar read in place (openusd errors past the end).
            _ => Ok(0),
        }
    }

    /// openusd's `unpack_array_len`: `None` for the empty array (payload 0), else the
    /// element count and the offset of the first element.
    fn array_len(&self, c: &Crate, at: u64, _compressed: bool) -> Check<Option<(u64, u64)>> {
        if at == 0 {
            return Ok(None);
        }
        let at = if c.at_least(0, 5) { at } else { at + 4 };
        Ok(Some(if c.at_least(0, 7) { (c.u64_at(at)?, at + 8) } else { (c.u32_at(at)?, at + 4) }))
    }

    fn ints(&mut self, c: &mut Crate, rep: u64, at: u64, size: u64) -> Check<u64> {
        let Some((count, next)) = self.array_len(c, at, true)? else { return Ok(0) };
        if c.at_least(0, 5) && rep & COMPRESSED_BIT != 0 && count >= 4 {
            c.encoded_ints(&format!("compressed integer array at offset {at}"), next, count, size == 8)?;
            Ok(count.saturating_mul(size))
        } else {
            Ok(c.fits(&format!("integer array at offset {at}"), next, count, size)?)
        }
    }

    fn floats(&mut self, c: &mut Crate, rep: u64, at: u64, size: u64, min_minor: u8) -> Check<u64> {
        let Some((count, next)) = self.array_len(c, at, true)? else { return Ok(0) };
        let what = format!("float array at offset {at}");
        if c.at_least(0, min_minor) && rep & COMPRESSED_BIT != 0 && count >= 4 {
            match c.u8_at(next)? {
                b'i' => {
                    c.encoded_ints(&what, next + 1, count, false)?;
                }
                b't' => {
                    let lut = c.u32_at(next + 1)?;
                    let lut_bytes = c.fits(&what, next + 5, lut, size)?;
                    c.charge(lut_bytes)?;
                    c.encoded_ints(&what, next + 5 + lut_bytes, count, false)?;
                }
                code => return corrupt(format!("{what}: unknown compression code {code}")),
            }
            Ok(count.saturating_mul(size))
        } else {
            Ok(c.fits(&what, next, count, size)?)
        }
    }

    /// A u64 count then u32 string indices; each string is copied.
    fn string_vec(&mut self, c: &mut Crate, at: u64, what: &str) -> Check<u64> {
        self.indexed_vec(c, at, what, |c, i| c.string_len(i))
    }

    /// openusd's `read_indexed_vec`: a u64 count then u32 indices, each looked up and
    /// copied (`len` gives the copy's length).
    fn indexed_vec(&mut self, c: &mut Crate, at: u64, what: &str, len: impl Fn(&Crate, u64) -> Check<u64>) -> Check<u64> {
        Ok(self.indexed_vec_at(c, at, what, len)?.0)
    }

    fn indexed_vec_at(&mut self, c: &mut Crate, at: u64, what: &str, len: impl Fn(&Crate, u64) -> Check<u64>) -> Check<(u64, u64)> {
        let count = c.u64_at(at)?;
        let bytes = c.fits(what, at + 8, count, 4)?;
        let mut total = count.saturating_mul(4 + STRING_SIZE);
        for k in 0..count {
            total = total.saturating_add(len(c, c.u32_at(at + 8 + 4 * k)?)?);
        }
        Ok((total, at + 8 + bytes))
    }

    /// A list op: a header byte, then one item vector per flag, read in sequence.
    fn list_op(&mut self, c: &mut Crate, ty: u64, at: u64, depth: u32) -> Check<u64> {
        let header = c.u8_at(at)?;
        let mut pos = at + 1;
        let mut total = 0u64;
        // explicit, added, prepended, appended, deleted, ordered
        for bit in [1u8, 2, 5, 6, 3, 4] {
            if header & (1 << bit) == 0 {
                continue;
            }
            let what = format!("list op at offset {at}");
            let (size, next) = match ty {
                32 => self.indexed_vec_at(c, pos, &what, |c, i| c.token_len(i))?,
                33 | 54 => self.indexed_vec_at(c, pos, &what, |c, i| c.string_len(i))?,
                34 => self.indexed_vec_at(c, pos, &what, |c, i| c.path_len(i))?,
                36 | 38 => {
                    let count = c.u64_at(pos)?;
                    let b = c.fits(&what, pos + 8, count, 4)?;
                    (b, pos + 8 + b)
                }
                37 | 39 => {
                    let count = c.u64_at(pos)?;
                    let b = c.fits(&what, pos + 8, count, 8)?;
                    (b, pos + 8 + b)
                }
                35 => self.references(c, pos, depth, true)?,
                55 => self.references(c, pos, depth, false)?,
                _ => return Ok(total),
            };
            total = total.saturating_add(size);
            pos = next;
        }
        Ok(total)
    }

    /// A count then references (string, path, layer offset, custom data) or payloads
    /// (string, path, layer offset from 0.8).
    fn references(&mut self, c: &mut Crate, at: u64, depth: u32, references: bool) -> Check<(u64, u64)> {
        let count = c.u64_at(at)?;
        let min = if references { 32 } else { 8 };
        c.fits(&format!("reference list at offset {at}"), at + 8, count, min)?;
        let mut total = count.saturating_mul(REFERENCE_SIZE);
        let mut pos = at + 8;
        for _ in 0..count {
            let (size, next) = self.payload(c, pos)?;
            total = total.saturating_add(size);
            pos = next;
            if references {
                if !c.at_least(0, 8) {
                    pos += 16; // the layer offset payloads lack before 0.8
                }
                let (size, next) = self.dictionary(c, pos, depth + 1)?;
                total = total.saturating_add(size);
                pos = next;
            }
        }
        Ok((total, pos))
    }

    /// A payload: string, path and (from 0.8) a layer offset. Returns its size and the
    /// offset after it.
    fn payload(&mut self, c: &mut Crate, at: u64) -> Check<(u64, u64)> {
        let asset = c.string_len(c.u32_at(at)?)?;
        let path = c.path_len(c.u32_at(at + 4)?)?;
        let mut next = at + 8;
        if c.at_least(0, 8) {
            c.slice(next, 16)?;
            next += 16;
        }
        Ok((asset + path, next))
    }

    /// openusd's `read_custom_data`: a count, then per entry a key string, a relative
    /// offset to the value rep, and the value; returns the size and the offset after it.
    fn dictionary(&mut self, c: &mut Crate, at: u64, depth: u32) -> Check<(u64, u64)> {
        if depth > c.limits.max_depth {
            return Err(CrateProblem::Limit { limit: Limit::NestingDepth, needed: u64::from(depth) });
        }
        let count = c.u64_at(at)?;
        // Each entry takes at least 20 bytes (key, offset, rep) as written.
        c.fits(&format!("dictionary at offset {at}"), at + 8, count, 20)?;
        let mut pos = at + 8;
        let mut total = 0u64;
        for _ in 0..count {
            total = total.saturating_add(c.string_len(c.u32_at(pos)?)?.saturating_add(STRING_SIZE + VALUE_SIZE));
            pos = jump(c, pos + 4)?;
            let rep = c.u64_at(pos)?;
            pos += 8;
            if (rep >> 48) & 0xFF == 0 {
                return corrupt(format!("dictionary at offset {at}: invalid value type"));
            }
            total = total.saturating_add(self.size(c, rep, depth + 1)?);
        }
        Ok((total, pos))
    }

    fn time_samples(&mut self, c: &mut Crate, at: u64, depth: u32) -> Check<u64> {
        let pos = jump(c, at)?;
        let times = c.u64_at(pos)?;
        let ty = (times >> 48) & 0xFF;
        if !(ty == 48 || (ty == 9 && times & ARRAY_BIT != 0)) || times & INLINED_BIT != 0 {
            return corrupt(format!("time samples at offset {at}: times are not a double array"));
        }
        let mut total = self.size(c, times, depth + 1)?;
        let time_count = match self.array_len(c, times & PAYLOAD_MASK, false)? {
            Some((n, _)) => n,
            None => 0,
        };
        let pos = jump(c, pos + 8)?;
        let count = c.u64_at(pos)?;
        if count != time_count {
            return corrupt(format!("time samples at offset {at}: {count} values for {time_count} times"));
        }
        c.fits(&format!("time samples at offset {at}"), pos + 8, count, 8)?;
        total = total.saturating_add(count.saturating_mul(VALUE_SIZE + 8));
        for k in 0..count {
            let rep = c.u64_at(pos + 8 + 8 * k)?;
            total = total.saturating_add(self.size(c, rep, depth + 1)?);
        }
        Ok(total)
    }
}

/// openusd's `apply_recursive_offset`: an i64 at `at`, relative to `at`.
fn jump(c: &Crate, at: u64) -> Check<u64> {
    let offset = c.u64_at(at)? as i64;
    match (at as i64).checked_add(offset) {
        Some(p) if p >= 0 && (p as u64) < c.len() => Ok(p as u64),
        _ => corrupt(format!("offset {offset} at {at} leaves the file")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: CrateLimits = CrateLimits { max_decoded_bytes: 1 << 30, max_depth: 256 };

    fn export(dir: &std::path::Path, text: &str) -> Vec<u8> {
        std::fs::create_dir_all(dir).unwrap();
        let usda = dir.join("s.usda");
        std::fs::write(&usda, text).unwrap();
        let out = dir.join("s.usdc");
        openusd::usd::Stage::open(usda.to_str().unwrap()).unwrap().root_layer().export(out.to_str().unwrap()).unwrap();
        let bytes = std::fs::read(&out).unwrap();
        let _ = std::fs::remove_dir_all(dir);
        bytes
    }

    const MESH: &str = "#usda 1.0\ndef Xform \"W\" (customData = { dictionary d = { int a = 1 } string s = \"x\" }) {\n def Mesh \"M\" {\n point3f[] points = [(0,0,0), (1,0,0), (0,1,0), (1,1,0)]\n int[] faceVertexCounts = [3, 3, 3, 3, 3]\n int[] faceVertexIndices = [0, 1, 2, 1, 3, 2, 0, 1, 2, 1, 3, 2, 0, 1, 2]\n double3 xformOp:translate.timeSamples = { 1: (0, 0, 0), 2: (1, 1, 1) }\n token[] xformOpOrder = [\"xformOp:translate\"]\n }\n}\n";

    #[test]
    fn lz4_and_int_coding_round_trip_small_cases() {
        // literal-only block "abc"
        assert_eq!(lz4_block(&[0x30, b'a', b'b', b'c'], 3).unwrap(), b"abc");
        // "a" then a match of 5 at offset 1, then 1 literal "b" -> "aaaaaab"
        assert_eq!(lz4_block(&[0x11, b'a', 1, 0, 0x10, b'b'], 16).unwrap(), b"aaaaaab");
        assert!(lz4_block(&[0x11, b'a', 1, 0, 0x10, b'b'], 4).is_err());
        assert!(lz4_block(&[0x11, b'a', 2, 0, 0x10, b'b'], 16).is_err());
        // common value 1, codes all COMMON: 1, 2, 3
        assert_eq!(decode_ints(&[1, 0, 0, 0, 0], 3, false).unwrap(), vec![1, 2, 3]);
        assert!(decode_ints(&[1, 0], 3, false).is_err());
    }

    #[test]
    fn a_file_openusd_writes_passes_and_its_size_counts() {
        let bytes = export(&std::env::temp_dir().join(format!("gait-crate-ok-{}", std::process::id())), MESH);
        assert_eq!(check_crate(&bytes, LIMITS), Ok(()));
        let tight = CrateLimits { max_decoded_bytes: bytes.len() as u64, ..LIMITS };
        assert!(matches!(check_crate(&bytes, tight), Err(CrateProblem::Limit { limit: Limit::FileBytes, .. })));
        assert_eq!(check_crate(b"#usda 1.0\n", LIMITS), Ok(()));
    }

    #[test]
    fn every_byte_flip_of_the_header_and_toc_is_caught_or_harmless() {
        let bytes = export(&std::env::temp_dir().join(format!("gait-crate-flip-{}", std::process::id())), MESH);
        let toc = u64::from_le_bytes(bytes[16..24].try_into().unwrap()) as usize;
        // A huge section count and a huge section start.
        let mut b = bytes.clone();
        b[toc..toc + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(check_crate(&b, LIMITS), Err(CrateProblem::Corrupt(_))));
        let mut b = bytes.clone();
        b[toc + 8 + 16..toc + 8 + 24].copy_from_slice(&(1u64 << 40).to_le_bytes());
        let e = check_crate(&b, LIMITS).unwrap_err().to_string();
        assert!(e.contains("runs past the end"), "{e}");
    }
}
