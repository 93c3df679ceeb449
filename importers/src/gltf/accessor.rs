//! Bounds-checked accessor reads: every byte range is checked against its buffer view and
//! buffer before it is touched, so malformed files give errors instead of panics.

use std::path::Path;
use std::sync::Arc;

use gltf::accessor::{sparse::IndexType, Accessor, DataType, Dimensions};

use super::GltfError;

/// Largest element count accepted for an accessor without a buffer view (sparse-only,
/// zero-initialised), whose size no buffer bounds.
const MAX_VIEWLESS_COUNT: usize = 1 << 22;

/// One buffer's bytes: the first `len` bytes of `bytes`, which several buffers naming the
/// same file share (the file is read once, docs/architecture.md § Hardening).
pub(crate) struct Buffer {
    /// The file's (or chunk's, or data URI's) bytes, at least `len` long.
    pub bytes: Arc<Vec<u8>>,
    /// The buffer's declared `byteLength`.
    pub len: usize,
}

/// Buffer contents, indexed like the document's buffers.
pub(crate) struct Buffers {
    /// Each buffer, exactly its declared `byteLength` long.
    pub data: Vec<Buffer>,
}

impl Buffers {
    /// The bytes of buffer `index`, `byteLength` long.
    pub fn get(&self, index: usize) -> Option<&[u8]> {
        self.data.get(index).and_then(|b| b.bytes.get(..b.len))
    }
}

/// Reads context: the glTF file (for errors) and its buffers.
pub(crate) struct Reader<'a> {
    pub path: &'a Path,
    pub buffers: &'a Buffers,
}

impl Reader<'_> {
    fn out_of_bounds(&self, accessor: usize, cause: String) -> GltfError {
        GltfError::AccessorOutOfBounds { path: self.path.to_path_buf(), accessor, cause }
    }

    fn bad(&self, accessor: usize, cause: impl Into<String>) -> GltfError {
        GltfError::BadAccessor { path: self.path.to_path_buf(), accessor, cause: cause.into() }
    }

    /// The bytes `view_offset..view_offset+view_length` of buffer view `view`, checked.
    fn view_bytes(&self, accessor: usize, view: &gltf::buffer::View) -> Result<&[u8], GltfError> {
        let buffer = view.buffer().index();
        let data = self.buffers.get(buffer).ok_or_else(|| self.bad(accessor, format!("buffer {buffer} does not exist")))?;
        let start = view.offset();
        let end = start.checked_add(view.length());
        match end.and_then(|end| data.get(start..end)) {
            Some(bytes) => Ok(bytes),
            None => Err(self.out_of_bounds(
                accessor,
                format!(
                    "buffer view {} covers bytes {start}..{} of buffer {buffer}, which holds {} bytes",
                    view.index(),
                    start as u128 + view.length() as u128,
                    data.len()
                ),
            )),
        }
    }

    /// The accessor's elements, tightly packed (`count * element_size` bytes), with sparse
    /// substitutions applied.
    fn packed_elements(&self, acc: &Accessor, dims: usize) -> Result<Vec<u8>, GltfError> {
        let index = acc.index();
        let count = acc.count();
        let elem_size = acc.data_type().size() * dims;
        let mut out = match acc.view() {
            Some(view) => {
                let bytes = self.view_bytes(index, &view)?;
                let stride = view.stride().unwrap_or(elem_size);
                if stride < elem_size {
                    return Err(self.bad(index, format!("byteStride {stride} is smaller than the element size {elem_size}")));
                }
                let needed = if count == 0 {
                    Some(0)
                } else {
                    (count - 1).checked_mul(stride).and_then(|n| n.checked_add(elem_size))
                };
                let start = acc.offset();
                let range = needed.and_then(|n| start.checked_add(n)).and_then(|end| bytes.get(start..end));
                let Some(region) = range else {
                    return Err(self.out_of_bounds(
                        index,
                        format!(
                            "{count} elements of {elem_size} bytes (stride {stride}) from byte {start} need more than the {} bytes of buffer view {}",
                            bytes.len(),
                            view.index()
                        ),
                    ));
                };
                // `region` holds all `count` elements, so this product is at most its length.
                let mut out = Vec::with_capacity(region.len().min(count.saturating_mul(elem_size)));
                for i in 0..count {
                    let elem = region.get(i * stride..i * stride + elem_size).ok_or_else(|| self.out_of_bounds(index, format!("element {i} lies outside buffer view {}", view.index())))?;
                    out.extend_from_slice(elem);
                }
                out
            }
            None => {
                if acc.sparse().is_none() {
                    return Err(self.bad(index, "has neither a bufferView nor sparse data"));
                }
                if count > MAX_VIEWLESS_COUNT {
                    return Err(self.bad(index, format!("{count} elements without a bufferView is more than the {MAX_VIEWLESS_COUNT} accepted")));
                }
                vec![0; count.saturating_mul(elem_size)]
            }
        };
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            let indices = sparse.indices();
            let index_size = match indices.index_type() {
                IndexType::U8 => 1,
                IndexType::U16 => 2,
                IndexType::U32 => 4,
            };
            let index_bytes = self.view_bytes(index, &indices.view())?;
            let values = sparse.values();
            let value_bytes = self.view_bytes(index, &values.view())?;
            let idx_region = n.checked_mul(index_size).and_then(|len| indices.offset().checked_add(len)).and_then(|end| index_bytes.get(indices.offset()..end));
            let val_region = n.checked_mul(elem_size).and_then(|len| values.offset().checked_add(len)).and_then(|end| value_bytes.get(values.offset()..end));
            let (Some(idx_region), Some(val_region)) = (idx_region, val_region) else {
                return Err(self.out_of_bounds(index, format!("sparse data for {n} elements exceeds its buffer views")));
            };
            for (k, (ib, vb)) in idx_region.chunks_exact(index_size).zip(val_region.chunks_exact(elem_size)).enumerate() {
                let target = match ib.len() {
                    1 => usize::from(ib[0]),
                    2 => usize::from(u16::from_le_bytes([ib[0], ib[1]])),
                    _ => u32::from_le_bytes([ib[0], ib[1], ib[2], ib[3]]) as usize,
                };
                let dest = target.checked_mul(elem_size).and_then(|s| Some(s..s.checked_add(elem_size)?)).and_then(|r| out.get_mut(r));
                let Some(dest) = dest else {
                    return Err(self.bad(index, format!("sparse index {k} is {target}, out of range for {count} elements")));
                };
                dest.copy_from_slice(vb);
            }
        }
        Ok(out)
    }

    /// Reads a float attribute of `N` components (`VEC2` or `VEC3`), converting normalized
    /// integers to [0, 1] / [−1, 1] and plain integers to their value.
    pub fn read_vectors<const N: usize>(&self, acc: &Accessor, semantic: &str) -> Result<Vec<[f32; N]>, GltfError> {
        let expected = match N {
            2 => Dimensions::Vec2,
            3 => Dimensions::Vec3,
            4 => Dimensions::Vec4,
            _ => Dimensions::Scalar,
        };
        if acc.dimensions() != expected {
            return Err(self.bad(acc.index(), format!("{semantic} must be {expected:?}, found {:?}", acc.dimensions())));
        }
        let ty = acc.data_type();
        let size = ty.size();
        let normalized = acc.normalized();
        let bytes = self.packed_elements(acc, N)?;
        let mut out = Vec::with_capacity(acc.count());
        for elem in bytes.chunks_exact(size * N) {
            let mut v = [0.0f32; N];
            for (slot, c) in v.iter_mut().zip(elem.chunks_exact(size)) {
                *slot = component(c, ty, normalized);
            }
            out.push(v);
        }
        Ok(out)
    }

    /// Reads an index accessor (`SCALAR` of unsigned 8/16/32-bit integers).
    pub fn read_indices(&self, acc: &Accessor) -> Result<Vec<u32>, GltfError> {
        if acc.dimensions() != Dimensions::Scalar {
            return Err(self.bad(acc.index(), format!("indices must be SCALAR, found {:?}", acc.dimensions())));
        }
        let ty = acc.data_type();
        if !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32) {
            return Err(self.bad(acc.index(), format!("indices must be unsigned integers, found {ty:?}")));
        }
        let bytes = self.packed_elements(acc, 1)?;
        Ok(bytes
            .chunks_exact(ty.size())
            .map(|c| match c.len() {
                1 => u32::from(c[0]),
                2 => u32::from(u16::from_le_bytes([c[0], c[1]])),
                _ => u32::from_le_bytes([c[0], c[1], c[2], c[3]]),
            })
            .collect())
    }
}

/// One little-endian component `c` (exactly `ty.size()` bytes) as f32.
fn component(c: &[u8], ty: DataType, normalized: bool) -> f32 {
    let b = |i: usize| c.get(i).copied().unwrap_or(0);
    match ty {
        DataType::F32 => f32::from_le_bytes([b(0), b(1), b(2), b(3)]),
        DataType::U8 => {
            let v = f32::from(b(0));
            if normalized { v / 255.0 } else { v }
        }
        DataType::I8 => {
            let v = f32::from(b(0) as i8);
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
        DataType::U16 => {
            let v = f32::from(u16::from_le_bytes([b(0), b(1)]));
            if normalized { v / 65535.0 } else { v }
        }
        DataType::I16 => {
            let v = f32::from(i16::from_le_bytes([b(0), b(1)]));
            if normalized { (v / 32767.0).max(-1.0) } else { v }
        }
        DataType::U32 => {
            let v = u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f32;
            if normalized { v / u32::MAX as f32 } else { v }
        }
    }
}
