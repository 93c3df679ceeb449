//! [`GltfError`]: why a glTF or GLB file could not be loaded.

use std::path::{Path, PathBuf};

use gait_runtime::subject::SubjectError;
use gait_runtime::SceneError;

use crate::{AssetError, LimitError};

/// Why a glTF / GLB file could not be loaded. Every variant names the file (`path`, the
/// `.gltf` / `.glb` as given, or the name passed to [`super::load_from_slice`]) and the
/// cause; variants about a referenced file also name that file.
#[derive(Debug, thiserror::Error)]
pub enum GltfError {
    /// The glTF / GLB file itself does not exist.
    #[error("{}: file not found", path.display())]
    MissingFile {
        /// The file as given.
        path: PathBuf,
    },
    /// The glTF / GLB path is not a regular file (a folder, a device, a FIFO...).
    #[error("{}: not a regular file", path.display())]
    NotRegularFile {
        /// The file as given.
        path: PathBuf,
    },
    /// The file exists but could not be read.
    #[error("{}: cannot read the file: {source}", path.display())]
    Io {
        /// The file as given.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The JSON (of a `.gltf`, or the JSON chunk of a `.glb`) does not parse as glTF.
    #[error("{}: bad glTF JSON: {cause}", path.display())]
    BadJson {
        /// The file as given.
        path: PathBuf,
        /// The parser's message.
        cause: String,
    },
    /// The binary container of a `.glb` is malformed (header, chunk lengths or types).
    #[error("{}: bad GLB container: {cause}", path.display())]
    BadGlb {
        /// The file as given.
        path: PathBuf,
        /// What is wrong with the container.
        cause: String,
    },
    /// The JSON parses but breaks the glTF schema (dangling indices, bad enum values).
    #[error("{}: invalid glTF: {cause}", path.display())]
    Invalid {
        /// The file as given.
        path: PathBuf,
        /// The validation findings.
        cause: String,
    },
    /// `extensionsRequired` names an extension this importer does not implement.
    #[error("{}: required extension {extension} is not supported", path.display())]
    UnsupportedExtension {
        /// The file as given.
        path: PathBuf,
        /// The extension name, e.g. `KHR_draco_mesh_compression`.
        extension: String,
    },
    /// [`super::load_camera_paths`] found no animated camera node.
    #[error("{}: no animation moves a camera node", path.display())]
    NoCameraAnimation {
        /// The file as given.
        path: PathBuf,
    },
    /// The file has no scene to show.
    #[error("{}: the file holds no scene", path.display())]
    NoScene {
        /// The file as given.
        path: PathBuf,
    },
    /// An accessor cannot be used where it is referenced (wrong type, count mismatch, ...).
    #[error("{}: accessor {accessor}: {cause}", path.display())]
    BadAccessor {
        /// The file as given.
        path: PathBuf,
        /// Accessor index in the document.
        accessor: usize,
        /// What is wrong.
        cause: String,
    },
    /// An accessor or its buffer view reaches past the end of the data that holds it.
    #[error("{}: accessor {accessor} points past its data: {cause}", path.display())]
    AccessorOutOfBounds {
        /// The file as given.
        path: PathBuf,
        /// Accessor index in the document.
        accessor: usize,
        /// Which range exceeds which length.
        cause: String,
    },
    /// A vertex index is not below the primitive's vertex count.
    #[error("{}: mesh {mesh} primitive {primitive}: index {index} is out of range for {vertices} vertices", path.display())]
    IndexOutOfRange {
        /// The file as given.
        path: PathBuf,
        /// Mesh index in the document.
        mesh: usize,
        /// Primitive index in that mesh.
        primitive: usize,
        /// The offending index.
        index: u32,
        /// The primitive's vertex count.
        vertices: usize,
    },
    /// An external buffer file does not exist.
    #[error("{}: buffer {buffer}: file {} not found", path.display(), file.display())]
    MissingBuffer {
        /// The file as given.
        path: PathBuf,
        /// Buffer index in the document.
        buffer: usize,
        /// The buffer file, resolved against the glTF's folder.
        file: PathBuf,
    },
    /// A buffer could not be read or is shorter than its `byteLength`.
    #[error("{}: buffer {buffer}: {cause}", path.display())]
    BadBuffer {
        /// The file as given.
        path: PathBuf,
        /// Buffer index in the document.
        buffer: usize,
        /// What is wrong.
        cause: String,
    },
    /// An external image file (used as a base-color texture) does not exist.
    #[error("{}: image {image}: file {} not found", path.display(), file.display())]
    MissingImage {
        /// The file as given.
        path: PathBuf,
        /// Image index in the document.
        image: usize,
        /// The image file, resolved against the glTF's folder.
        file: PathBuf,
    },
    /// An image's bytes could not be obtained (bad data URI, buffer view out of range,
    /// unreadable file, no source).
    #[error("{}: image {image}: {cause}", path.display())]
    ImageSource {
        /// The file as given.
        path: PathBuf,
        /// Image index in the document.
        image: usize,
        /// What is wrong.
        cause: String,
    },
    /// An image's bytes are not a decodable PNG or JPEG.
    #[error("{}: image {image} ({name}) is not a decodable image: {cause}", path.display())]
    BadImage {
        /// The file as given.
        path: PathBuf,
        /// Image index in the document.
        image: usize,
        /// The image's file name or name.
        name: String,
        /// The decoder's message.
        cause: String,
    },
    /// An animation that moves a subject's node cannot be read: a missing or mistyped
    /// accessor, key times that are not finite or do not increase, values that do not
    /// match the times, a zero rotation, or more samples than
    /// [`gait_runtime::subject::MAX_TRACK_SAMPLES`].
    #[error("{}: animated node {node:?}: {cause}", path.display())]
    BadAnimation {
        /// The file as given.
        path: PathBuf,
        /// The node's name (or `node_N`).
        node: String,
        /// What is wrong.
        cause: String,
    },
    /// The sampled track of an animated node was refused (a non-finite sample).
    #[error("{}: animated node {node:?}: {source}", path.display())]
    Subject {
        /// The file as given.
        path: PathBuf,
        /// The node's name (or `node_N`).
        node: String,
        /// Why the track was refused.
        #[source]
        source: SubjectError,
    },
    /// The load would exceed one of its [`LoadLimits`](crate::LoadLimits): the file is
    /// too large, or the scene it describes has too many meshes, triangles, texture bytes
    /// or levels of node nesting. `file` is the glTF / GLB.
    #[error(transparent)]
    Limit(#[from] LimitError),
    /// A buffer or image names a file the scene may not read: outside the asset root
    /// (unless [`AssetAccess::Anywhere`](crate::AssetAccess::Anywhere)), not a regular
    /// file, or larger than expected.
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// The assembled scene failed [`gait_runtime::Scene::validate`].
    #[error("{}: {source}", path.display())]
    Scene {
        /// The file as given.
        path: PathBuf,
        /// The structural problem.
        #[source]
        source: SceneError,
    },
}

impl GltfError {
    /// The glTF / GLB file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::MissingFile { path }
            | Self::Io { path, .. }
            | Self::BadJson { path, .. }
            | Self::BadGlb { path, .. }
            | Self::Invalid { path, .. }
            | Self::UnsupportedExtension { path, .. }
            | Self::NoScene { path }
            | Self::NoCameraAnimation { path }
            | Self::BadAccessor { path, .. }
            | Self::AccessorOutOfBounds { path, .. }
            | Self::IndexOutOfRange { path, .. }
            | Self::MissingBuffer { path, .. }
            | Self::BadBuffer { path, .. }
            | Self::MissingImage { path, .. }
            | Self::ImageSource { path, .. }
            | Self::BadImage { path, .. }
            | Self::Scene { path, .. }
            | Self::BadAnimation { path, .. }
            | Self::Subject { path, .. }
            | Self::NotRegularFile { path } => path,
            Self::Limit(e) => &e.file,
            Self::Asset(
                AssetError::OutsideRoot { scene, .. }
                | AssetError::SceneOutsideRoot { scene, .. }
                | AssetError::NotRegularFile { scene, .. }
                | AssetError::TooLarge { scene, .. }
                | AssetError::Io { scene, .. },
            ) => scene,
        }
    }
}
