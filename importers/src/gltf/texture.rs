//! Base-color textures: only images a material uses as base color are read and decoded,
//! each distinct source once, in parallel.
//!
//! Before any pixel is decoded, every image's header dimensions are read and the size it
//! is kept at ([`crate::texture::kept_size`]: at most `max_texture_side` a side) is
//! charged to the load's [`LoadBudget`]; the decoder then runs under `image::Limits` of
//! exactly the header's dimensions, so a small file claiming 100k × 100k pixels is
//! refused without allocating, and its result is filtered down to the kept size
//! (docs/architecture.md § Hardening).

use std::collections::HashMap;
use std::io::{BufReader, Cursor};
use std::path::{Path, PathBuf};

use gait_runtime::{Texture, TextureId};

use super::accessor::Buffers;
use super::uri::{self, Files, ResolveError, UriSource};
use super::GltfError;
use crate::{AssetError, LoadBudget};

/// Identity of an image's bytes, so that two glTF images with the same file share one
/// texture.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum SourceKey {
    File(PathBuf),
    View(usize),
    Inline(usize),
}

/// One texture to decode.
struct Job {
    image: usize,
    name: String,
    source: JobSource,
}

enum JobSource {
    /// A canonical path the asset root allowed.
    File(PathBuf),
    Bytes(Vec<u8>),
    View { buffer: usize, start: usize, end: usize },
}

/// Collects the base-color images in first-use order and assigns their texture ids.
pub(crate) struct TextureSet<'a> {
    path: &'a Path,
    files: Files<'a>,
    json: &'a gltf::json::Root,
    by_image: HashMap<usize, TextureId>,
    by_source: HashMap<SourceKey, TextureId>,
    jobs: Vec<Job>,
}

impl<'a> TextureSet<'a> {
    pub fn new(path: &'a Path, files: Files<'a>, json: &'a gltf::json::Root) -> Self {
        Self { path, files, json, by_image: HashMap::new(), by_source: HashMap::new(), jobs: Vec::new() }
    }

    fn source_error(&self, image: usize, cause: String) -> GltfError {
        GltfError::ImageSource { path: self.path.to_path_buf(), image, cause }
    }

    /// The texture id for glTF image `image`, registering it on first use. A file image
    /// is resolved (and refused, if the asset root does not allow it) here.
    pub fn request(&mut self, image: usize) -> Result<TextureId, GltfError> {
        if let Some(&id) = self.by_image.get(&image) {
            return Ok(id);
        }
        let json = self.json.images.get(image).ok_or_else(|| self.source_error(image, "does not exist".into()))?;
        let (key, source, file_name) = match (&json.uri, &json.buffer_view) {
            (Some(u), _) => match uri::parse(u).map_err(|e| self.source_error(image, e))? {
                UriSource::File(named) => {
                    let file = self.files.resolve(&named).map_err(|e| match e {
                        ResolveError::FromMemory => self.source_error(image, format!("external reference {u:?} in a glTF loaded from memory")),
                        ResolveError::NotFound(file) => GltfError::MissingImage { path: self.path.to_path_buf(), image, file },
                        ResolveError::Asset(e) => GltfError::Asset(e),
                    })?;
                    // The name as written, not the symlink target's.
                    let file_name = Path::new(&named).file_name().map(|f| f.to_string_lossy().into_owned());
                    (SourceKey::File(file.clone()), JobSource::File(file), file_name)
                }
                UriSource::Data(bytes) => (SourceKey::Inline(image), JobSource::Bytes(bytes), None),
            },
            (None, Some(view)) => {
                let view_index = view.value();
                let v = self.json.buffer_views.get(view_index).ok_or_else(|| self.source_error(image, format!("buffer view {view_index} does not exist")))?;
                let start = v.byte_offset.map_or(0, |o| o.0 as usize);
                let end = start.checked_add(v.byte_length.0 as usize).ok_or_else(|| self.source_error(image, "buffer view range overflows".into()))?;
                (SourceKey::View(view_index), JobSource::View { buffer: v.buffer.value(), start, end }, None)
            }
            (None, None) => return Err(self.source_error(image, "has neither a uri nor a bufferView".into())),
        };
        if let Some(&id) = self.by_source.get(&key) {
            self.by_image.insert(image, id);
            return Ok(id);
        }
        let id = TextureId(self.jobs.len() as u32);
        let name = json.name.clone().or(file_name).unwrap_or_else(|| format!("image {image}"));
        self.jobs.push(Job { image, name, source });
        self.by_image.insert(image, id);
        self.by_source.insert(key, id);
        Ok(id)
    }

    /// Reads every requested image's header and charges its decoded size to `budget` (in
    /// id order, so the image that trips a limit does not depend on scheduling), then
    /// decodes them on up to `available_parallelism` threads; textures come back in id
    /// order.
    pub fn decode(self, buffers: &Buffers, budget: &mut LoadBudget) -> Result<Vec<Texture>, GltfError> {
        let jobs = self.jobs;
        let path = self.path;
        let max_file_bytes = budget.limits().max_file_bytes;
        let max_side = budget.limits().max_texture_side;
        let mut sized = Vec::with_capacity(jobs.len());
        for job in &jobs {
            let (width, height) = header_dimensions(path, buffers, job, max_file_bytes)?;
            crate::texture::charge(budget, path, width, height)?;
            sized.push((job, width, height));
        }
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(jobs.len()).max(1);
        let next = std::sync::atomic::AtomicUsize::new(0);
        let mut results: Vec<(usize, Result<Texture, GltfError>)> = std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|_| {
                    scope.spawn(|| {
                        let mut done = Vec::new();
                        loop {
                            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                            let Some(&(job, width, height)) = sized.get(i) else { break };
                            done.push((i, decode_job(path, buffers, job, (width, height), max_side, max_file_bytes)));
                        }
                        done
                    })
                })
                .collect();
            workers.into_iter().flat_map(|w| w.join().unwrap_or_default()).collect()
        });
        results.sort_by_key(|(i, _)| *i);
        if results.len() != jobs.len() {
            return Err(GltfError::ImageSource { path: path.to_path_buf(), image: 0, cause: "an image decoder thread failed".into() });
        }
        results.into_iter().map(|(_, r)| r).collect()
    }
}

fn bad_image(path: &Path, job: &Job, cause: String) -> GltfError {
    GltfError::BadImage { path: path.to_path_buf(), image: job.image, name: job.name.clone(), cause }
}

/// Where one job's bytes are: in memory already, or in a file still to read.
enum Bytes<'b> {
    Embedded(&'b [u8]),
    File(&'b Path),
}

/// The job's bytes in memory (`data:` URI or buffer view, range checked), or its file.
fn job_bytes<'b>(path: &Path, buffers: &'b Buffers, job: &'b Job) -> Result<Bytes<'b>, GltfError> {
    match &job.source {
        JobSource::File(file) => Ok(Bytes::File(file)),
        JobSource::Bytes(b) => Ok(Bytes::Embedded(b)),
        JobSource::View { buffer, start, end } => buffers.get(*buffer).and_then(|d| d.get(*start..*end)).map(Bytes::Embedded).ok_or_else(|| GltfError::ImageSource {
            path: path.to_path_buf(),
            image: job.image,
            cause: format!("buffer view bytes {start}..{end} lie outside buffer {buffer}"),
        }),
    }
}

/// Opens an image file the asset root allowed, refusing more than `max_file_bytes`.
fn open_image(path: &Path, file: &Path, max_file_bytes: u64) -> Result<(std::fs::File, u64), GltfError> {
    let (handle, size) = crate::assets::open_regular(path, file)?;
    if size > max_file_bytes {
        return Err(AssetError::TooLarge { scene: path.to_path_buf(), asset: file.to_path_buf(), max: max_file_bytes }.into());
    }
    Ok((handle, size))
}

/// The image's width and height from its header, without decoding pixels.
fn header_dimensions(path: &Path, buffers: &Buffers, job: &Job, max_file_bytes: u64) -> Result<(u32, u32), GltfError> {
    let bad = |cause: String| bad_image(path, job, cause);
    let dims = match job_bytes(path, buffers, job)? {
        Bytes::Embedded(bytes) => {
            let reader = image::ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| bad(e.to_string()))?;
            if reader.format().is_none() {
                return Err(bad("neither PNG nor JPEG".into()));
            }
            reader.into_dimensions()
        }
        Bytes::File(file) => {
            let (handle, _) = open_image(path, file, max_file_bytes)?;
            let reader = image::ImageReader::new(BufReader::new(handle)).with_guessed_format().map_err(|e| bad(e.to_string()))?;
            if reader.format().is_none() {
                return Err(bad("neither PNG nor JPEG".into()));
            }
            reader.into_dimensions()
        }
    };
    dims.map_err(|e| bad(e.to_string()))
}

/// Decodes one image, whose header said `width` × `height`, and keeps it at most
/// `max_side` a side (that size already charged).
fn decode_job(path: &Path, buffers: &Buffers, job: &Job, (width, height): (u32, u32), max_side: u32, max_file_bytes: u64) -> Result<Texture, GltfError> {
    let file_bytes;
    let bytes: &[u8] = match job_bytes(path, buffers, job)? {
        Bytes::Embedded(bytes) => bytes,
        Bytes::File(file) => {
            let (handle, size) = open_image(path, file, max_file_bytes)?;
            let read = crate::assets::read_at_most(handle, size, max_file_bytes).map_err(|e| GltfError::ImageSource {
                path: path.to_path_buf(),
                image: job.image,
                cause: format!("cannot read {}: {e}", file.display()),
            })?;
            file_bytes = read.ok_or_else(|| GltfError::from(AssetError::TooLarge { scene: path.to_path_buf(), asset: file.to_path_buf(), max: max_file_bytes }))?;
            &file_bytes
        }
    };
    let bad = |cause: String| bad_image(path, job, cause);
    let reader = image::ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| bad(e.to_string()))?;
    if reader.format().is_none() {
        return Err(bad("neither PNG nor JPEG".into()));
    }
    let rgba = crate::texture::decode_kept(reader, width, height, max_side).map_err(bad)?;
    let (width, height) = rgba.dimensions();
    Ok(Texture { name: job.name.clone(), width, height, rgba8: rgba.into_raw(), srgb: true })
}
