//! USDZ packages read from their zip central directory (docs/architecture.md §
//! Hardening).
//!
//! The USDZ specification requires every entry to be stored uncompressed, so a package
//! is a byte range per file. Checking that here, before openusd opens the package, refuses
//! zip bombs (a 3 MB package deflated to gigabytes) and caps each entry at
//! `max_file_bytes`; the entries are then served as slices of the package's bytes.

use std::collections::HashMap;
use std::ops::Range;

/// Why a package was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PackageProblem {
    /// The zip structure is damaged or uses what USDZ forbids (compression, encryption,
    /// ZIP64); the text says which entry and why.
    Invalid(String),
    /// An entry larger than `max_file_bytes`.
    EntryTooLarge {
        /// The entry's name.
        name: String,
        /// Its size in bytes.
        size: u64,
    },
}

/// A validated USDZ package held in memory.
#[derive(Debug)]
pub struct Package {
    /// The whole package file.
    pub bytes: Vec<u8>,
    /// Each entry's data in `bytes`, by name.
    entries: HashMap<String, Range<usize>>,
}

const EOCD: u32 = 0x0605_4b50;
const CENTRAL: u32 = 0x0201_4b50;
const LOCAL: u32 = 0x0403_4b50;

fn u16_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from(u16::from_le_bytes(b.get(at..at.checked_add(2)?)?.try_into().ok()?)))
}

fn u32_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from(u32::from_le_bytes(b.get(at..at.checked_add(4)?)?.try_into().ok()?)))
}

impl Package {
    /// Parses and checks `bytes` as a USDZ package whose entries may hold at most
    /// `max_entry_bytes` each.
    pub fn parse(bytes: Vec<u8>, max_entry_bytes: u64) -> Result<Self, PackageProblem> {
        let invalid = |m: String| PackageProblem::Invalid(m);
        let short = || invalid("the zip directory runs past the end of the file".into());
        // The end-of-central-directory record: 22 bytes plus a comment of up to 64 KiB.
        let min_start = bytes.len().saturating_sub(22 + 0xFFFF);
        let eocd = (min_start..=bytes.len().saturating_sub(22))
            .rev()
            .find(|&i| u32_at(&bytes, i) == Some(u64::from(EOCD)))
            .ok_or_else(|| invalid("no zip end-of-central-directory record".into()))?;
        let count = u16_at(&bytes, eocd + 10).ok_or_else(short)?;
        let cd_size = u32_at(&bytes, eocd + 12).ok_or_else(short)?;
        let cd_offset = u32_at(&bytes, eocd + 16).ok_or_else(short)?;
        if count == 0xFFFF || cd_size == 0xFFFF_FFFF || cd_offset == 0xFFFF_FFFF {
            return Err(invalid("ZIP64 packages are not supported".into()));
        }
        if cd_offset + cd_size > eocd as u64 || count * 46 > cd_size {
            return Err(invalid(format!("the zip directory ({count} entries, {cd_size} bytes at offset {cd_offset}) does not fit the file")));
        }
        let mut entries = HashMap::new();
        let mut at = cd_offset as usize;
        for _ in 0..count {
            if u32_at(&bytes, at) != Some(u64::from(CENTRAL)) {
                return Err(invalid(format!("no zip directory entry at offset {at}")));
            }
            let flags = u16_at(&bytes, at + 8).ok_or_else(short)?;
            let method = u16_at(&bytes, at + 10).ok_or_else(short)?;
            let packed = u32_at(&bytes, at + 20).ok_or_else(short)?;
            let size = u32_at(&bytes, at + 24).ok_or_else(short)?;
            let name_len = u16_at(&bytes, at + 28).ok_or_else(short)? as usize;
            let extra_len = u16_at(&bytes, at + 30).ok_or_else(short)? as usize;
            let comment_len = u16_at(&bytes, at + 32).ok_or_else(short)? as usize;
            let local = u32_at(&bytes, at + 42).ok_or_else(short)? as usize;
            let name_bytes = bytes.get(at + 46..at + 46 + name_len).ok_or_else(short)?;
            let name = String::from_utf8_lossy(name_bytes).into_owned();
            at += 46 + name_len + extra_len + comment_len;
            if method != 0 {
                return Err(invalid(format!("entry {name:?} is compressed (zip method {method}); USDZ requires stored, uncompressed entries")));
            }
            if flags & 1 != 0 {
                return Err(invalid(format!("entry {name:?} is encrypted")));
            }
            if packed != size || size == 0xFFFF_FFFF {
                return Err(invalid(format!("entry {name:?} states {packed} stored bytes for {size} bytes of data")));
            }
            if size > max_entry_bytes {
                return Err(PackageProblem::EntryTooLarge { name, size });
            }
            if u32_at(&bytes, local) != Some(u64::from(LOCAL)) {
                return Err(invalid(format!("entry {name:?}: no local header at offset {local}")));
            }
            let local_method = u16_at(&bytes, local + 8).ok_or_else(short)?;
            if local_method != 0 {
                return Err(invalid(format!("entry {name:?} is compressed (zip method {local_method}); USDZ requires stored, uncompressed entries")));
            }
            let start = local + 30 + u16_at(&bytes, local + 26).ok_or_else(short)? as usize + u16_at(&bytes, local + 28).ok_or_else(short)? as usize;
            let end = start + size as usize;
            if end > bytes.len() {
                return Err(invalid(format!("entry {name:?} ({size} bytes at offset {start}) runs past the end of the file")));
            }
            entries.insert(name, start..end);
        }
        Ok(Self { bytes, entries })
    }

    /// The data of entry `name`, if the package holds it.
    pub fn entry(&self, name: &str) -> Option<&[u8]> {
        self.entries.get(name).map(|r| &self.bytes[r.clone()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-entry zip: `method` 0 stores `data`; other methods only claim to.
    fn zip(name: &str, data: &[u8], method: u16, size: u32) -> Vec<u8> {
        let mut z = Vec::new();
        z.extend(LOCAL.to_le_bytes());
        z.extend([20, 0, 0, 0]);
        z.extend(method.to_le_bytes());
        z.extend([0; 8]); // time, date, crc
        z.extend((data.len() as u32).to_le_bytes());
        z.extend(size.to_le_bytes());
        z.extend((name.len() as u16).to_le_bytes());
        z.extend([0, 0]);
        z.extend(name.as_bytes());
        z.extend(data);
        let cd = z.len();
        z.extend(CENTRAL.to_le_bytes());
        z.extend([20, 0, 20, 0, 0, 0]);
        z.extend(method.to_le_bytes());
        z.extend([0; 8]);
        z.extend((data.len() as u32).to_le_bytes());
        z.extend(size.to_le_bytes());
        z.extend((name.len() as u16).to_le_bytes());
        z.extend([0; 12]);
        z.extend(0u32.to_le_bytes());
        z.extend(name.as_bytes());
        let cd_size = z.len() - cd;
        z.extend(EOCD.to_le_bytes());
        z.extend([0, 0, 0, 0, 1, 0, 1, 0]);
        z.extend((cd_size as u32).to_le_bytes());
        z.extend((cd as u32).to_le_bytes());
        z.extend([0, 0]);
        z
    }

    #[test]
    fn stored_entries_are_served_and_compressed_ones_refused() {
        let p = Package::parse(zip("a.usda", b"#usda 1.0\n", 0, 10), 100).unwrap();
        assert_eq!(p.entry("a.usda"), Some(&b"#usda 1.0\n"[..]));
        let e = Package::parse(zip("a.usda", b"xx", 8, 1 << 31), 100).unwrap_err();
        assert!(matches!(&e, PackageProblem::Invalid(m) if m.contains("compressed")), "{e:?}");
        let e = Package::parse(zip("a.usda", b"#usda 1.0\n", 0, 10), 5).unwrap_err();
        assert_eq!(e, PackageProblem::EntryTooLarge { name: "a.usda".into(), size: 10 });
        assert!(Package::parse(b"PK\x03\x04 not a zip".to_vec(), 100).is_err());
    }
}
