//! Accessors: every element's bytes located and size-checked against the
//! buffer view that backs it before anything is allocated, then decoded in
//! any component type (normalized integers as the specification maps them),
//! sparse or not.

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::Accessor;

use super::Loader;
use crate::load::LoadError;

/// Where elements lie in a buffer view: `count` elements of `size` bytes
/// from byte `offset`, `stride` apart (`None`: tightly packed).
pub(super) struct Layout {
    offset: usize,
    count: usize,
    size: usize,
    stride: Option<usize>,
}

/// An accessor's elements located in their buffer: element `i` is
/// `bytes[i * stride..][..size]`, all in range (checked on construction).
pub(super) struct Elements<'b> {
    bytes: &'b [u8],
    stride: usize,
    size: usize,
    count: usize,
}

impl Elements<'_> {
    pub(super) fn get(&self, i: usize) -> &[u8] {
        &self.bytes[i * self.stride..i * self.stride + self.size]
    }
}

impl<'a> Loader<'a> {
    pub(super) fn accessor_error(
        &self,
        accessor: &Accessor,
        used_by: &str,
        what: String,
    ) -> LoadError {
        LoadError::Accessor {
            path: self.path.to_owned(),
            accessor: accessor.index(),
            used_by: used_by.to_owned(),
            what,
        }
    }

    /// Locates the elements `layout` describes in `view`, checking every
    /// bound (with overflow checks) before any element is read.
    pub(super) fn elements(
        &self,
        accessor: &Accessor,
        used_by: &str,
        view: ::gltf::buffer::View,
        layout: Layout,
    ) -> Result<Elements<'_>, LoadError> {
        let Layout {
            offset,
            count,
            size,
            stride,
        } = layout;
        let err = |what: String| self.accessor_error(accessor, used_by, what);
        let buffer = self.buffer(view.buffer().index())?;
        let view_bytes = view
            .offset()
            .checked_add(view.length())
            .and_then(|end| buffer.get(view.offset()..end))
            .ok_or_else(|| {
                err(format!(
                    "buffer view {} (bytes {}+{}) lies past the end of buffer {} ({} bytes)",
                    view.index(),
                    view.offset(),
                    view.length(),
                    view.buffer().index(),
                    buffer.len()
                ))
            })?;
        let stride = stride.unwrap_or(size);
        if stride < size {
            return Err(err(format!(
                "byte stride {stride} is smaller than an element ({size} bytes)"
            )));
        }
        let span = match count {
            0 => Some(0),
            _ => stride
                .checked_mul(count - 1)
                .and_then(|s| s.checked_add(size)),
        };
        let bytes = span
            .and_then(|span| Some(offset..offset.checked_add(span)?))
            .and_then(|range| view_bytes.get(range))
            .ok_or_else(|| {
                err(format!(
                    "{count} elements of {size} bytes (stride {stride}) from byte {offset} run past the end of buffer view {} ({} bytes)",
                    view.index(),
                    view_bytes.len()
                ))
            })?;
        Ok(Elements {
            bytes,
            stride,
            size,
            count,
        })
    }

    /// Decodes every element with `decode`, honouring sparse storage; an
    /// accessor without a buffer view is zeros (glTF 2.0 §3.6.2.3).
    pub(super) fn decode<T: Copy>(
        &self,
        accessor: &Accessor,
        used_by: &str,
        zero: T,
        decode: impl Fn(&[u8]) -> T,
    ) -> Result<Vec<T>, LoadError> {
        let size = accessor.size();
        let count = accessor.count();
        let mut out = match accessor.view() {
            Some(view) => {
                let stride = view.stride();
                let layout = Layout {
                    offset: accessor.offset(),
                    count,
                    size,
                    stride,
                };
                let e = self.elements(accessor, used_by, view, layout)?;
                (0..e.count).map(|i| decode(e.get(i))).collect()
            }
            None => vec![zero; count],
        };
        if let Some(sparse) = accessor.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(self.accessor_error(
                    accessor,
                    used_by,
                    format!("sparse count {n} exceeds count {count}"),
                ));
            }
            let indices = sparse.indices();
            let index_size = indices.index_type().size();
            // Sparse indices and values are tightly packed (no stride).
            let layout = Layout {
                offset: indices.offset(),
                count: n,
                size: index_size,
                stride: None,
            };
            let at = self.elements(accessor, used_by, indices.view(), layout)?;
            let values = sparse.values();
            let layout = Layout {
                offset: values.offset(),
                count: n,
                size,
                stride: None,
            };
            let values = self.elements(accessor, used_by, values.view(), layout)?;
            for j in 0..n {
                let target = unsigned(at.get(j)) as usize;
                let slot = out.get_mut(target).ok_or_else(|| {
                    self.accessor_error(
                        accessor,
                        used_by,
                        format!("sparse index {target} is past count {count}"),
                    )
                })?;
                *slot = decode(values.get(j));
            }
        }
        Ok(out)
    }

    /// Reads a float vector attribute of `N` components, mapping normalized
    /// integers to `[0, 1]` / `[−1, 1]` and other integers to their value.
    pub(super) fn read_floats<const N: usize>(
        &self,
        accessor: &Accessor,
        used_by: &str,
    ) -> Result<Vec<[f32; N]>, LoadError> {
        let dims = accessor.dimensions();
        if dims.multiplicity() != N
            || matches!(dims, Dimensions::Mat2 | Dimensions::Mat3 | Dimensions::Mat4)
        {
            return Err(self.accessor_error(
                accessor,
                used_by,
                format!("type {dims:?}, expected {N} components"),
            ));
        }
        let ty = accessor.data_type();
        let width = ty.size();
        let normalized = accessor.normalized();
        self.decode(accessor, used_by, [0.0; N], |bytes| {
            std::array::from_fn(|c| component(&bytes[c * width..(c + 1) * width], ty, normalized))
        })
    }

    /// Reads a SCALAR unsigned-integer index accessor.
    pub(super) fn read_indices(
        &self,
        accessor: &Accessor,
        used_by: &str,
    ) -> Result<Vec<u32>, LoadError> {
        let ty = accessor.data_type();
        if accessor.dimensions() != Dimensions::Scalar
            || !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(self.accessor_error(
                accessor,
                used_by,
                format!(
                    "indices must be unsigned SCALAR, found {:?} {ty:?}",
                    accessor.dimensions()
                ),
            ));
        }
        self.decode(accessor, used_by, 0, unsigned)
    }
}

/// A little-endian unsigned integer of 1, 2 or 4 bytes.
pub(super) fn unsigned(bytes: &[u8]) -> u32 {
    match *bytes {
        [a] => a as u32,
        [a, b] => u16::from_le_bytes([a, b]) as u32,
        [a, b, c, d, ..] => u32::from_le_bytes([a, b, c, d]),
        _ => 0,
    }
}

/// One component as f32. Normalized integers follow glTF 2.0 §3.11:
/// `max(c / (2^(b−1) − 1), −1)` signed, `c / (2^b − 1)` unsigned.
pub(super) fn component(bytes: &[u8], ty: DataType, normalized: bool) -> f32 {
    let (value, scale) = match ty {
        DataType::F32 => {
            let b: [u8; 4] = bytes.try_into().unwrap_or_default();
            return f32::from_le_bytes(b);
        }
        DataType::I8 => (bytes[0] as i8 as f32, 127.0),
        DataType::U8 => (bytes[0] as f32, 255.0),
        DataType::I16 => (i16::from_le_bytes([bytes[0], bytes[1]]) as f32, 32767.0),
        DataType::U16 => (unsigned(bytes) as f32, 65535.0),
        DataType::U32 => (unsigned(bytes) as f32, u32::MAX as f32),
    };
    if normalized {
        (value / scale).max(-1.0)
    } else {
        value
    }
}
