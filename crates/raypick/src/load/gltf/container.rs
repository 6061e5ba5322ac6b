//! The bytes behind a glTF: the GLB container's chunks, the buffers
//! (GLB binary chunk, `data:` URIs, external files) and URI decoding.

use std::borrow::Cow;
use std::path::Path;

use super::Loader;
use crate::load::LoadError;

/// Splits a GLB into its JSON chunk and optional BIN chunk (glTF 2.0 §4.4).
/// Unknown chunks after the first are ignored, as the specification asks.
pub(super) fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let u32_at = |at: usize| -> Option<u32> {
        let b = bytes.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (u32_at(4), u32_at(8)) else {
        return Err(format!(
            "{} bytes, shorter than the 12-byte header",
            bytes.len()
        ));
    };
    if version != 2 {
        return Err(format!("version {version}, expected 2"));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(format!(
            "header says {length} bytes, file has {} (truncated)",
            bytes.len()
        ));
    }
    let bytes = &bytes[..length];
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    while at < bytes.len() {
        let (Some(len), Some(kind)) = (u32_at(at), u32_at(at + 4)) else {
            return Err(format!("truncated chunk header at byte {at}"));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&end| end <= bytes.len())
            .ok_or_else(|| {
                format!(
                    "chunk at byte {at} claims {len} bytes, {} remain",
                    bytes.len() - start.min(bytes.len())
                )
            })?;
        let data = &bytes[start..end];
        match (&kind.to_le_bytes(), json.is_none()) {
            (b"JSON", true) => json = Some(data),
            (_, true) => return Err("first chunk is not JSON".into()),
            (b"BIN\0", false) if bin.is_none() => bin = Some(data),
            _ => {}
        }
        at = end;
    }
    let json = json.ok_or("no JSON chunk")?;
    Ok((json, bin))
}

impl<'a> Loader<'a> {
    /// The bytes of buffer `index`, resolved on first use (so a file whose
    /// animation lives in a missing `.bin` still loads its geometry).
    pub(super) fn buffer(&self, index: usize) -> Result<&[u8], LoadError> {
        let cell = self
            .buffers
            .get(index)
            .ok_or_else(|| self.buffer_error(index, "does not exist".into()))?;
        if let Some(data) = cell.get() {
            return Ok(data);
        }
        let buffer = self
            .document
            .buffers()
            .nth(index)
            .ok_or_else(|| self.buffer_error(index, "does not exist".into()))?;
        let data: Cow<'a, [u8]> = match buffer.source() {
            ::gltf::buffer::Source::Bin => Cow::Borrowed(self.blob.ok_or_else(|| {
                self.buffer_error(
                    index,
                    "refers to the GLB BIN chunk, but the file has none".into(),
                )
            })?),
            ::gltf::buffer::Source::Uri(uri) => {
                Cow::Owned(self.read_uri(index, uri, buffer.length() as u64)?)
            }
        };
        if data.len() < buffer.length() {
            return Err(self.buffer_error(
                index,
                format!(
                    "has {} bytes, byteLength says {}",
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        Ok(cell.get_or_init(|| data))
    }

    /// The bytes of buffer `index`'s `uri` (a data URI, or a file read up
    /// to `byte_length` bytes with the reference checks).
    pub(super) fn read_uri(
        &self,
        index: usize,
        uri: &str,
        byte_length: u64,
    ) -> Result<Vec<u8>, LoadError> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((_, payload)) = rest.split_once(";base64,") else {
                return Err(self.buffer_error(index, "data URI is not base64".into()));
            };
            return decode_base64(payload)
                .ok_or_else(|| self.buffer_error(index, "data URI has invalid base64".into()));
        }
        let file = uri
            .strip_prefix("file://")
            .or_else(|| uri.strip_prefix("file:"));
        if file.is_none() && uri.contains(':') {
            return Err(LoadError::Unsupported {
                path: self.path.to_owned(),
                what: format!("buffer {index} URI scheme in '{uri}'"),
            });
        }
        let Some(base) = self.base else {
            return Err(LoadError::Unsupported {
                path: self.path.to_owned(),
                what: format!("buffer {index} is an external file '{uri}' (in-memory load)"),
            });
        };
        let relative = percent_decode(file.unwrap_or(uri)).ok_or_else(|| {
            self.buffer_error(
                index,
                format!("URI '{uri}' is not valid UTF-8 once decoded"),
            )
        })?;
        crate::load::reference::read(
            self.path,
            base,
            uri,
            Path::new(&relative),
            byte_length,
            self.options,
        )
    }
}

/// Standard (and URL-safe) base64 with optional `=` padding.
pub(super) fn decode_base64(s: &str) -> Option<Vec<u8>> {
    let s = s.trim_end_matches('=');
    if s.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 2);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        };
        acc = (acc << 6 | v as u32) & 0xFFFF;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Some(out)
}

/// `%XX` escapes → bytes → UTF-8; `None` when the result is not UTF-8.
pub(super) fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b
            .get(i + 1..i + 3)
            .and_then(|h| u8::from_str_radix(std::str::from_utf8(h).ok()?, 16).ok());
        match (b[i], hex) {
            (b'%', Some(byte)) => {
                out.push(byte);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}
