//! glTF URIs: `data:` URIs (base64) and file references (the bounded reads of the files
//! they name are in [`crate::assets`]).
//!
//! The `gltf` crate's own resolver panics on malformed percent-encoding, so URIs are
//! parsed here. A file reference is only a name: [`Files::resolve`] decides through the
//! scene's [`AssetRoot`] whether it may be read (docs/architecture.md § Hardening).

use std::path::PathBuf;

use crate::{AssetError, AssetRoot};

/// Where a URI's bytes come from.
#[derive(Debug, PartialEq)]
pub(crate) enum UriSource {
    /// Embedded bytes of a `data:` URI, already decoded.
    Data(Vec<u8>),
    /// A file path, percent-decoded but not yet resolved (relative, or absolute).
    File(String),
}

/// Parses `uri`. The error is a human-readable cause.
pub(crate) fn parse(uri: &str) -> Result<UriSource, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((_, payload)) = rest.split_once(";base64,") else {
            return Err("data: URI is not base64-encoded".into());
        };
        return decode_base64(payload).map(UriSource::Data).map_err(|e| format!("bad base64 in data: URI: {e}"));
    }
    let named = if let Some(rest) = uri.strip_prefix("file://") {
        rest
    } else if let Some(rest) = uri.strip_prefix("file:") {
        rest
    } else if has_scheme(uri) {
        return Err(format!("unsupported URI scheme in {uri:?}"));
    } else {
        uri
    };
    percent_decode(named).map(UriSource::File).ok_or_else(|| format!("bad percent-encoding in URI {uri:?}"))
}

/// Why a file reference cannot be resolved.
#[derive(Debug)]
pub(crate) enum ResolveError {
    /// The glTF was loaded from memory without a folder: no file may be read.
    FromMemory,
    /// The file does not exist (the path as resolved against the glTF's folder).
    NotFound(PathBuf),
    /// The asset root refuses it (outside the folder, not a regular file, unreadable).
    Asset(AssetError),
}

/// Which external files a glTF may read: those its [`AssetRoot`] allows, or none.
#[derive(Clone, Copy)]
pub(crate) struct Files<'a> {
    /// The scene's asset root; `None` for a glTF loaded from memory without a folder.
    pub root: Option<&'a AssetRoot>,
}

impl Files<'_> {
    /// Resolves a file reference (from [`parse`]) to the canonical path of a regular file
    /// the scene may read. Relative names are taken against the glTF's folder.
    pub fn resolve(&self, named: &str) -> Result<PathBuf, ResolveError> {
        let root = self.root.ok_or(ResolveError::FromMemory)?;
        root.resolve(root.scene_folder(), named).map_err(|e| match e {
            AssetError::Io { asset, source, .. } if source.kind() == std::io::ErrorKind::NotFound => ResolveError::NotFound(asset),
            other => ResolveError::Asset(other),
        })
    }
}

/// True when `uri` starts with `scheme:` (RFC 3986: a letter, then letters, digits, `+-.`).
fn has_scheme(uri: &str) -> bool {
    let Some((scheme, _)) = uri.split_once(':') else { return false };
    let mut chars = scheme.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
        // A Windows drive letter ("C:/...") is a path, not a scheme.
        && scheme.len() > 1
}

/// Decodes `%XX` escapes; `None` when an escape is malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    if !s.contains('%') {
        return Some(s.to_string());
    }
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        if b == b'%' {
            let hi = hex_value(*bytes.get(i + 1)?)?;
            let lo = hex_value(*bytes.get(i + 2)?)?;
            out.push(hi << 4 | lo);
            i += 3;
        } else {
            out.push(b);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn hex_value(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

/// Decodes standard (RFC 4648) base64, padding optional.
fn decode_base64(s: &str) -> Result<Vec<u8>, String> {
    let s = s.trim_end_matches('=');
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let mut acc: u32 = 0;
    let mut bits = 0u32;
    for (pos, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return Err(format!("invalid character {:?} at offset {pos}", c as char)),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("truncated input".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_known_vectors() {
        assert_eq!(decode_base64("").unwrap(), b"");
        assert_eq!(decode_base64("Zg==").unwrap(), b"f");
        assert_eq!(decode_base64("Zm8=").unwrap(), b"fo");
        assert_eq!(decode_base64("Zm9v").unwrap(), b"foo");
        assert_eq!(decode_base64("Zm9vYmFy").unwrap(), b"foobar");
        assert!(decode_base64("Zm9v!").is_err());
        assert!(decode_base64("Z").is_err());
    }

    #[test]
    fn uris_parse_to_data_or_decoded_file_names() {
        assert_eq!(parse("a%20b.bin"), Ok(UriSource::File("a b.bin".into())));
        assert_eq!(parse("file:///etc/passwd"), Ok(UriSource::File("/etc/passwd".into())));
        assert_eq!(parse("file:../x.bin"), Ok(UriSource::File("../x.bin".into())));
        assert_eq!(parse("data:application/octet-stream;base64,AAE="), Ok(UriSource::Data(vec![0, 1])));
        assert!(parse("bad%zz.bin").is_err());
        assert!(parse("bad%ff.bin").is_err());
        assert!(parse("https://example.com/a.bin").is_err());
        assert!(matches!(Files { root: None }.resolve("a.bin"), Err(ResolveError::FromMemory)));
    }
}
