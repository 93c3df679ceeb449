//! Scenes, policies, tours, shots and exclusions for Python.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, MutexGuard};

use gait_host::{HostScene, PolicyChoice, RigSpec, SceneOptions, ShotSpec, TourSpec};
use gait_importers::{AssetAccess, LoadLimits, LoadOptions};
use gait_importers::usd::camera_layer::{stage_camera_matrix, CameraLayerOptions, APERTURE};
use gait_runtime::env::{EnvConfig, EnvScene};
use gait_runtime::plan::{ExclusionId, ExclusionSession, Interpolation, ObjectMove, PlannerMode, ShotPreset, Tour};
use gait_runtime::policy::Policy as RuntimePolicy;
use gait_runtime::render::{Outputs, RenderSettings, DEFAULT_VERTICAL_FOV};
use gait_runtime::roles::RoleOverride;
use gait_runtime::scene::{Material, Mesh, Scene as RuntimeScene, SceneMetadata};
use gait_runtime::{Pose5, SourceFrame};
use glam::Vec3;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

use crate::{f32_array, gait_err, gait_msg, pose_tuple, poses_arg, to_py};

type Corners = ((f32, f32, f32), (f32, f32, f32));

/// A scene uploaded to the renderer, with its collision world and exclusion session: the
/// host layer's [`HostScene`].
#[pyclass(frozen, module = "gait._gait")]
pub struct Scene {
    pub(crate) host: HostScene,
}

impl Scene {
    pub(crate) fn env(&self) -> &Arc<EnvScene> {
        self.host.stage()
    }

    fn config(&self) -> &EnvConfig {
        self.host.config()
    }

    fn session(&self) -> MutexGuard<'_, ExclusionSession> {
        self.host.exclusions()
    }
}

/// Scene options from the Python arguments: `aesthetic_size` (None: the default), the
/// camera box `((x0, y0, z0), (x1, y1, z1))` in meters, world frame (+Y up), and `roles`
/// ({selector: "structure" | "subject"}, selector a mesh name, label or `id:N`), applied
/// in sorted selector order, and `scene_kind` ("interior", "object", "open"; None:
/// detected).
fn scene_options(aesthetic_size: Option<u32>, domain: Option<Corners>, roles: Option<BTreeMap<String, String>>, scene_kind: Option<&str>) -> PyResult<SceneOptions> {
    let mut options = SceneOptions::default();
    if let Some(kind) = scene_kind {
        options.scene_kind = Some(gait_runtime::SceneKind::from_name(kind).ok_or_else(|| gait_msg(format!("scene_kind: unknown kind {kind:?} (interior, object or open)")))?);
    }
    if let Some(size) = aesthetic_size {
        options.aesthetic_size = size;
    }
    if let Some(((x0, y0, z0), (x1, y1, z1))) = domain {
        options.camera_domain = Some(gait_runtime::Aabb { min: Vec3::new(x0, y0, z0), max: Vec3::new(x1, y1, z1) });
    }
    for (selector, role) in roles.into_iter().flatten() {
        let role: gait_runtime::Role = role.parse().map_err(|e| gait_msg(format!("roles[{selector:?}]: {e}")))?;
        options.roles.push(RoleOverride { selector, role });
    }
    Ok(options)
}

/// The load-limit arguments of `Scene.load`, as Python passed them (None: the default).
struct LimitArgs<'a, 'py> {
    max_file_bytes: Option<&'a Bound<'py, PyAny>>,
    max_triangles: Option<&'a Bound<'py, PyAny>>,
    max_instances: Option<&'a Bound<'py, PyAny>>,
    max_texture_bytes: Option<&'a Bound<'py, PyAny>>,
    max_texture_side: Option<&'a Bound<'py, PyAny>>,
    max_nesting_depth: Option<&'a Bound<'py, PyAny>>,
}

/// One limit: `default` for None, else a Python int from 0 to `max` (not a bool, not a
/// float), else a `GaitError` naming the argument.
fn limit_arg(name: &str, value: Option<&Bound<'_, PyAny>>, default: u64, max: u64) -> PyResult<u64> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(default);
    };
    let int = value.is_instance_of::<pyo3::types::PyInt>() && !value.is_instance_of::<pyo3::types::PyBool>();
    match int.then(|| value.extract::<u64>().ok()).flatten() {
        Some(v) if v <= max => Ok(v),
        _ => {
            let shown = value.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
            Err(gait_msg(format!("{name}: expected None or a whole number from 0 to {max}, got {shown}")))
        }
    }
}

/// The importers' [`LoadOptions`] from `Scene.load`'s arguments: each limit left at None
/// keeps [`LoadLimits::default`]'s value; assets only under the asset root
/// (`asset_root`, else [`gait_importers::root_folder`]'s default) unless
/// `allow_outside_assets`.
fn load_options(args: &LimitArgs<'_, '_>, allow_outside_assets: bool, asset_root: Option<PathBuf>) -> PyResult<LoadOptions> {
    let d = LoadLimits::default();
    let depth = limit_arg("max_nesting_depth", args.max_nesting_depth, d.max_nesting_depth.into(), u32::MAX.into())?;
    Ok(LoadOptions {
        limits: LoadLimits {
            max_file_bytes: limit_arg("max_file_bytes", args.max_file_bytes, d.max_file_bytes, u64::MAX)?,
            max_triangles: limit_arg("max_triangles", args.max_triangles, d.max_triangles, u64::MAX)?,
            max_instances: limit_arg("max_instances", args.max_instances, d.max_instances, u64::MAX)?,
            max_texture_bytes: limit_arg("max_texture_bytes", args.max_texture_bytes, d.max_texture_bytes, u64::MAX)?,
            max_texture_side: u32::try_from(limit_arg("max_texture_side", args.max_texture_side, d.max_texture_side.into(), u32::MAX.into())?).unwrap_or(u32::MAX),
            max_nesting_depth: u32::try_from(depth).unwrap_or(u32::MAX),
        },
        assets: if allow_outside_assets { AssetAccess::Anywhere } else { AssetAccess::InsideRoot },
        asset_root,
    })
}

/// Mesh `i` of `Scene.from_meshes` from its dict (see there), positions taken to the
/// world by `to_world`; its texture, if any, joins `scene`. Errors name `meshes[i]` and
/// the key.
fn mesh_from_dict(py: Python<'_>, item: &Bound<'_, PyAny>, i: usize, to_world: &glam::Mat4, scene: &mut RuntimeScene) -> PyResult<Mesh> {
    let at = |key: &str| format!("meshes[{i}][{key:?}]");
    let get = |key: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        match item.get_item(key) {
            Ok(v) if v.is_none() => Ok(None),
            Ok(v) => Ok(Some(v)),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyError>(py) => Ok(None),
            Err(e) => Err(gait_msg(format!("meshes[{i}]: not a dict: {e}"))),
        }
    };
    let required = |key: &str| get(key)?.ok_or_else(|| gait_msg(format!("{}: missing", at(key))));
    let pos = f32_array(py, &required("positions")?, &at("positions"))?;
    if pos.ndim() != 2 || pos.shape()[1] != 3 {
        return Err(gait_msg(format!("{}: expected shape (N, 3), got {:?}", at("positions"), pos.shape())));
    }
    let pos: Vec<f32> = pos.readonly().as_slice().map_err(|e| gait_msg(format!("{}: {e}", at("positions"))))?.to_vec();
    if let Some(k) = pos.iter().position(|v| !v.is_finite()) {
        return Err(gait_msg(format!("{}: value {k} is not finite", at("positions"))));
    }
    let n = pos.len() / 3;
    let numpy = py.import("numpy")?;
    let idx = numpy.call_method1("ascontiguousarray", (required("indices")?, "int64")).map_err(|e| gait_msg(format!("{}: not integers: {e}", at("indices"))))?;
    let idx = idx.cast_into::<numpy::PyArrayDyn<i64>>().map_err(|e| gait_msg(format!("{}: {e}", at("indices"))))?;
    let idx: Vec<i64> = idx.readonly().as_slice().map_err(|e| gait_msg(format!("{}: {e}", at("indices"))))?.to_vec();
    if idx.is_empty() || !idx.len().is_multiple_of(3) {
        return Err(gait_msg(format!("{}: need a positive multiple of 3, got {}", at("indices"), idx.len())));
    }
    if let Some(bad) = idx.iter().find(|&&v| v < 0 || v as usize >= n) {
        return Err(gait_msg(format!("{}: {bad} is outside 0..{n}", at("indices"))));
    }
    let name: String = match get("name")? {
        Some(v) => v.extract().map_err(|e| gait_msg(format!("{}: {e}", at("name"))))?,
        None => format!("mesh_{i}"),
    };
    let label: String = match get("label")? {
        Some(v) => v.extract().map_err(|e| gait_msg(format!("{}: {e}", at("label"))))?,
        None => String::new(),
    };
    let base_color: [f32; 4] = match get("base_color")? {
        Some(v) => {
            let (r, g, b, a): (f32, f32, f32, f32) = v.extract().map_err(|e| gait_msg(format!("{}: expected (r, g, b, a): {e}", at("base_color"))))?;
            [r, g, b, a]
        }
        None => Material::default().base_color,
    };
    if base_color.iter().any(|c| !c.is_finite()) {
        return Err(gait_msg(format!("{}: not finite", at("base_color"))));
    }
    let double_sided = match get("double_sided")? {
        Some(v) => v.extract::<bool>().map_err(|e| gait_msg(format!("{}: {e}", at("double_sided"))))?,
        None => false,
    };
    let uvs: Vec<glam::Vec2> = match get("uvs")? {
        Some(v) => {
            let uv = f32_array(py, &v, &at("uvs"))?;
            if uv.ndim() != 2 || uv.shape()[0] != n || uv.shape()[1] != 2 {
                return Err(gait_msg(format!("{}: expected shape ({n}, 2), got {:?}", at("uvs"), uv.shape())));
            }
            let flat = uv.readonly().as_slice().map_err(|e| gait_msg(format!("{}: {e}", at("uvs"))))?.to_vec();
            flat.chunks_exact(2).map(|c| glam::Vec2::new(c[0], c[1])).collect()
        }
        None => Vec::new(),
    };
    let texture = match get("texture")? {
        Some(v) => {
            if uvs.is_empty() {
                return Err(gait_msg(format!("{}: given without \"uvs\"", at("texture"))));
            }
            let img = numpy.call_method1("ascontiguousarray", (v, "uint8")).map_err(|e| gait_msg(format!("{}: not bytes: {e}", at("texture"))))?;
            let img = img.cast_into::<numpy::PyArrayDyn<u8>>().map_err(|e| gait_msg(format!("{}: {e}", at("texture"))))?;
            let shape = img.shape().to_vec();
            if shape.len() != 3 || shape[2] != 4 || shape[0] == 0 || shape[1] == 0 {
                return Err(gait_msg(format!("{}: expected shape (H, W, 4), got {shape:?}", at("texture"))));
            }
            let rgba8 = img.readonly().as_slice().map_err(|e| gait_msg(format!("{}: {e}", at("texture"))))?.to_vec();
            let (height, width) = (u32::try_from(shape[0]).unwrap_or(u32::MAX), u32::try_from(shape[1]).unwrap_or(u32::MAX));
            Some(scene.add_texture(gait_runtime::scene::Texture { name: format!("{name} base color"), width, height, rgba8, srgb: true }))
        }
        None => None,
    };
    let instance_id: u32 = match get("instance_id")? {
        Some(v) => v.extract().ok().filter(|&id: &u32| id > 0).ok_or_else(|| gait_msg(format!("{}: expected a whole number from 1 to {}", at("instance_id"), u32::MAX)))?,
        None => u32::try_from(i + 1).map_err(|_| gait_msg("meshes: too many"))?,
    };
    let mut mesh = Mesh {
        name,
        label,
        instance_id,
        positions: pos.chunks_exact(3).map(|p| to_world.transform_point3(Vec3::new(p[0], p[1], p[2]))).collect(),
        normals: Vec::new(),
        uvs,
        indices: idx.iter().map(|&v| v as u32).collect(),
        material: Material { base_color, base_color_texture: texture, double_sided, ..Material::default() },
    };
    mesh.compute_normals();
    Ok(mesh)
}

fn corners(b: gait_runtime::Aabb) -> Corners {
    ((b.min.x, b.min.y, b.min.z), (b.max.x, b.max.y, b.max.z))
}

#[pymethods]
impl Scene {
    /// Loads a .gltf/.glb/.usd/.usda/.usdc/.usdz path or `builtin:NAME[?seed=N]` under
    /// load limits (None: the host default, [`LoadLimits::default`]) and, unless
    /// `allow_outside_assets`, reading assets only under `asset_root` (a path; None: the
    /// working directory when the scene lies under it, else the scene file's folder).
    /// Moving subjects (`figure`, `subject_paths`, [`crate::follow::subject_specs`]) join
    /// the scene before it is prepared.
    #[staticmethod]
    #[pyo3(signature = (spec, *, aesthetic_size = None, camera_domain = None, roles = None, scene_kind = None, max_file_bytes = None, max_triangles = None, max_instances = None, max_texture_bytes = None, max_texture_side = None, max_nesting_depth = None, asset_root = None, allow_outside_assets = false, figure = None, subject_paths = None))]
    #[allow(clippy::too_many_arguments)]
    fn load(
        py: Python<'_>,
        spec: &str,
        aesthetic_size: Option<u32>,
        camera_domain: Option<Corners>,
        roles: Option<BTreeMap<String, String>>,
        scene_kind: Option<&str>,
        max_file_bytes: Option<&Bound<'_, PyAny>>,
        max_triangles: Option<&Bound<'_, PyAny>>,
        max_instances: Option<&Bound<'_, PyAny>>,
        max_texture_bytes: Option<&Bound<'_, PyAny>>,
        max_texture_side: Option<&Bound<'_, PyAny>>,
        max_nesting_depth: Option<&Bound<'_, PyAny>>,
        asset_root: Option<PathBuf>,
        allow_outside_assets: bool,
        figure: Option<&Bound<'_, PyAny>>,
        subject_paths: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut options = scene_options(aesthetic_size, camera_domain, roles, scene_kind)?;
        options.load = load_options(&LimitArgs { max_file_bytes, max_triangles, max_instances, max_texture_bytes, max_texture_side, max_nesting_depth }, allow_outside_assets, asset_root)?;
        options.subjects = crate::follow::subject_specs(py, figure, subject_paths)?;
        crate::prepare_renderer(py)?;
        let host = py.detach(|| HostScene::load(spec, &options)).map_err(crate::follow::python_err)?;
        Ok(Self { host })
    }

    /// One mesh from numpy arrays (positions (N, 3), indices (M, 3) or (3M,)).
    #[staticmethod]
    #[pyo3(signature = (positions, indices, *, base_color = (0.8, 0.8, 0.8, 1.0), label = String::new(), up_axis = "Y", meters_per_unit = 1.0, aesthetic_size = None, camera_domain = None, scene_kind = None, figure = None))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        positions: &Bound<'_, PyAny>,
        indices: &Bound<'_, PyAny>,
        base_color: (f32, f32, f32, f32),
        label: String,
        up_axis: &str,
        meters_per_unit: f32,
        aesthetic_size: Option<u32>,
        camera_domain: Option<Corners>,
        scene_kind: Option<&str>,
        figure: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let pos = f32_array(py, positions, "positions")?;
        if pos.ndim() != 2 || pos.shape()[1] != 3 {
            return Err(gait_msg(format!("positions: expected shape (N, 3), got {:?}", pos.shape())));
        }
        let pos: Vec<f32> = pos.readonly().as_slice().map_err(|e| gait_msg(format!("positions: {e}")))?.to_vec();
        let numpy = py.import("numpy")?;
        let idx = numpy.call_method1("ascontiguousarray", (indices, "int64")).map_err(|e| gait_msg(format!("indices: not integers: {e}")))?;
        let idx = idx.cast_into::<numpy::PyArrayDyn<i64>>().map_err(|e| gait_msg(format!("indices: {e}")))?;
        let idx: Vec<i64> = idx.readonly().as_slice().map_err(|e| gait_msg(format!("indices: {e}")))?.to_vec();
        if idx.is_empty() || !idx.len().is_multiple_of(3) {
            return Err(gait_msg(format!("indices: need a positive multiple of 3, got {}", idx.len())));
        }
        let n = pos.len() / 3;
        if let Some(bad) = idx.iter().find(|&&i| i < 0 || i as usize >= n) {
            return Err(gait_msg(format!("indices: {bad} is outside 0..{n}")));
        }
        if let Some(i) = pos.iter().position(|v| !v.is_finite()) {
            return Err(gait_msg(format!("positions: value {i} is not finite")));
        }
        let up_axis = up_axis.parse().map_err(|e| gait_msg(format!("up_axis: {e}")))?;
        let to_world = SourceFrame::new(up_axis, meters_per_unit as f64).map_err(|e| gait_msg(format!("meters_per_unit: {e}")))?.to_world_f32();
        let mut mesh = Mesh {
            name: if label.is_empty() { "mesh".into() } else { label.clone() },
            label,
            instance_id: 1,
            positions: pos.chunks_exact(3).map(|p| to_world.transform_point3(Vec3::new(p[0], p[1], p[2]))).collect(),
            normals: Vec::new(),
            uvs: Vec::new(),
            indices: idx.iter().map(|&i| i as u32).collect(),
            material: Material { base_color: [base_color.0, base_color.1, base_color.2, base_color.3], ..Material::from_color([base_color.0, base_color.1, base_color.2]) },
        };
        mesh.compute_normals();
        let mut scene = RuntimeScene::new(SceneMetadata { name: "python".into(), source: "python".into(), unit_scale: meters_per_unit, warnings: Vec::new() });
        scene.meshes.push(mesh);
        let mut options = scene_options(aesthetic_size, camera_domain, None, scene_kind)?;
        options.subjects = crate::follow::subject_specs(py, figure, None)?;
        crate::prepare_renderer(py)?;
        let host = py.detach(|| HostScene::new(scene, &options)).map_err(crate::follow::python_err)?;
        Ok(Self { host })
    }

    /// Several meshes from numpy arrays, each its own instance unless told (ids 1, 2, … in
    /// list order), for hosts that hold their own meshes (the Blender add-on): `meshes` is a
    /// sequence of dicts with "positions" (N, 3) and "indices" (M, 3) or (3M,) in the
    /// source frame (`up_axis`, `meters_per_unit`), and optionally "name" (a role
    /// selector; default `mesh_<i>`), "instance_id" (> 0, for meshes that are one object;
    /// default i + 1: give all or none), "label", "base_color" (linear RGBA), "uvs" (N, 2,
    /// texcoord 0 with v = 0 at the texture's top row), "texture" ((H, W, 4) uint8 sRGB
    /// RGBA, top row first; needs "uvs") and "double_sided". `roles` and the other
    /// options as in `Scene.load`.
    #[staticmethod]
    #[pyo3(signature = (meshes, *, name = "python".to_string(), up_axis = "Y", meters_per_unit = 1.0, roles = None, aesthetic_size = None, camera_domain = None, scene_kind = None))]
    #[allow(clippy::too_many_arguments)]
    fn from_meshes(
        py: Python<'_>,
        meshes: &Bound<'_, PyAny>,
        name: String,
        up_axis: &str,
        meters_per_unit: f32,
        roles: Option<BTreeMap<String, String>>,
        aesthetic_size: Option<u32>,
        camera_domain: Option<Corners>,
        scene_kind: Option<&str>,
    ) -> PyResult<Self> {
        let up_axis = up_axis.parse().map_err(|e| gait_msg(format!("up_axis: {e}")))?;
        let to_world = SourceFrame::new(up_axis, meters_per_unit as f64).map_err(|e| gait_msg(format!("meters_per_unit: {e}")))?.to_world_f32();
        let mut scene = RuntimeScene::new(SceneMetadata { name: name.clone(), source: name, unit_scale: meters_per_unit, warnings: Vec::new() });
        for (i, item) in meshes.try_iter().map_err(|e| gait_msg(format!("meshes: not a sequence of dicts: {e}")))?.enumerate() {
            let item = item?;
            let mesh = mesh_from_dict(py, &item, i, &to_world, &mut scene)?;
            scene.meshes.push(mesh);
        }
        if scene.meshes.is_empty() {
            return Err(gait_msg("meshes: empty (a scene needs at least one mesh)"));
        }
        let options = scene_options(aesthetic_size, camera_domain, roles, scene_kind)?;
        crate::prepare_renderer(py)?;
        let host = py.detach(|| HostScene::new(scene, &options)).map_err(crate::follow::python_err)?;
        Ok(Self { host })
    }

    /// Display name.
    #[getter]
    fn name(&self) -> String {
        self.host.scene().metadata.name.clone()
    }

    /// 64 hex digits of the geometry, materials and textures.
    #[getter]
    fn fingerprint(&self) -> String {
        self.host.fingerprint().to_string()
    }

    /// The scene's kind, "interior", "object" or "open": `scene_kind` if given, else
    /// detected from its geometry (docs/architecture.md § Scene kinds).
    #[getter]
    fn kind(&self) -> &'static str {
        self.host.kind().name()
    }

    #[getter]
    fn mesh_count(&self) -> usize {
        self.host.scene().meshes.len()
    }

    #[getter]
    fn triangle_count(&self) -> usize {
        self.host.scene().triangle_count()
    }

    /// (min, max) corners in meters.
    #[getter]
    fn bounds(&self) -> Corners {
        corners(self.host.scene().bounds())
    }

    /// The box cameras may stand in (for an object, the box around its orbit shell),
    /// meters.
    #[getter]
    fn camera_domain(&self) -> Corners {
        corners(self.env().domain().bounds())
    }

    /// Every instance's role: a list of (instance id, "structure" | "subject", source),
    /// source one of "host", "name", "geometry", "default".
    #[getter]
    fn roles(&self) -> Vec<(u32, String, String)> {
        let source = |s: gait_runtime::RoleSource| format!("{s:?}").to_lowercase();
        self.host.scene().roles().by_instance.iter().map(|(id, (role, s))| (*id, role.as_str().to_string(), source(*s))).collect()
    }

    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.host.scene().metadata.warnings.clone()
    }

    /// Renders poses (B, 5) in one batch into numpy arrays. `lod_error_px` bounds the
    /// screen-space error of simplified levels of detail (0: full detail, as default;
    /// observations use 0.5).
    #[pyo3(signature = (poses, size = 84, *, depth = false, ids = false, lod_error_px = 0.0))]
    fn render<'py>(&self, py: Python<'py>, poses: &Bound<'py, PyAny>, size: u32, depth: bool, ids: bool, lod_error_px: f32) -> PyResult<Bound<'py, PyDict>> {
        let poses = poses_arg(py, poses, "poses")?;
        let settings = RenderSettings { lod_error_px, ..RenderSettings::square(size, Outputs { color: true, depth, ids }) };
        let views = py.detach(|| self.env().renderer().render(&poses, &settings)).map_err(gait_err)?;
        let (b, s) = (views.count, size as usize);
        let out = PyDict::new(py);
        out.set_item("rgb", PyArray1::from_vec(py, views.rgb).reshape([b, s, s, 3])?)?;
        if depth {
            out.set_item("depth", PyArray1::from_vec(py, views.depth).reshape([b, s, s])?)?;
        }
        if ids {
            out.set_item("ids", PyArray1::from_vec(py, views.ids).reshape([b, s, s])?)?;
        }
        Ok(out)
    }

    /// Every mesh merged, as numpy arrays in meters, +Y up: "positions" (V, 3) float32,
    /// "normals" (V, 3) float32, "indices" (T, 3) uint32, "base_color" (V, 4) float32
    /// linear RGBA (the material's factor; textures not applied) and "instance_id" (V,)
    /// uint32. For tools that draw or measure the scene themselves.
    fn geometry<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let scene = self.host.scene();
        let (mut positions, mut normals, mut colors, mut ids, mut indices) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for mesh in &scene.meshes {
            let base = (positions.len() / 3) as u32;
            positions.extend(mesh.positions.iter().flat_map(|p| p.to_array()));
            normals.extend((0..mesh.positions.len()).flat_map(|i| mesh.normals.get(i).copied().unwrap_or(Vec3::Y).to_array()));
            colors.extend(std::iter::repeat_n(mesh.material.base_color, mesh.positions.len()).flatten());
            ids.extend(std::iter::repeat_n(mesh.instance_id, mesh.positions.len()));
            indices.extend(mesh.indices.iter().map(|i| base + i));
        }
        let (v, t) = (ids.len(), indices.len() / 3);
        let out = PyDict::new(py);
        out.set_item("positions", PyArray1::from_vec(py, positions).reshape([v, 3])?)?;
        out.set_item("normals", PyArray1::from_vec(py, normals).reshape([v, 3])?)?;
        out.set_item("indices", PyArray1::from_vec(py, indices).reshape([t, 3])?)?;
        out.set_item("base_color", PyArray1::from_vec(py, colors).reshape([v, 4])?)?;
        out.set_item("instance_id", PyArray1::from_vec(py, ids))?;
        Ok(out)
    }

    /// Aesthetic scores in [0, 1] of poses (B, 5).
    #[pyo3(signature = (poses, size = None))]
    fn score<'py>(&self, py: Python<'py>, poses: &Bound<'py, PyAny>, size: Option<u32>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let poses = poses_arg(py, poses, "poses")?;
        let size = size.unwrap_or(self.config().aesthetic_size);
        if size == 0 {
            return Err(gait_msg("size must be positive"));
        }
        let scores = py.detach(|| self.env().score_poses(&poses, size)).map_err(gait_err)?;
        Ok(PyArray1::from_vec(py, scores))
    }

    /// None for a valid camera position, else why not.
    fn check_pose(&self, pose: (f32, f32, f32, f32, f32)) -> PyResult<Option<String>> {
        let p = pose_tuple(pose, "pose")?;
        Ok(self.env().collision().check_point(p.position).err().map(|why| format!("{why:?}")))
    }

    /// A valid random start pose, deterministic in `seed`.
    fn sample_pose(&self, seed: u64) -> PyResult<(f32, f32, f32, f32, f32)> {
        let p = self.env().collision().sample_start_pose(seed).ok_or_else(|| gait_msg("no valid camera pose found in the scene's free space"))?;
        let [x, y, z, yaw, pitch] = p.to_array();
        Ok((x, y, z, yaw, pitch))
    }

    /// `pose` (meters, radians) in normalized units, as observations and exclusions use
    /// them: the camera domain to [-1, 1]^3, yaw/π wrapped to [-1, 1), pitch/(π/2) (for an
    /// object: truck, elevation, distance, yaw/π, tilt on its orbit shell).
    fn normalize(&self, pose: (f32, f32, f32, f32, f32)) -> PyResult<(f32, f32, f32, f32, f32)> {
        let [x, y, z, yaw, pitch] = self.env().domain().normalize(pose_tuple(pose, "pose")?);
        Ok((x, y, z, yaw, pitch))
    }

    /// Adds an exclusion; returns its id.
    fn add_exclusion(&self, pose: (f32, f32, f32, f32, f32), radius: f32) -> PyResult<u64> {
        Ok(self.host.add_exclusion([pose.0, pose.1, pose.2, pose.3, pose.4], radius).map_err(gait_err)?.0)
    }

    fn remove_exclusion(&self, id: u64) -> PyResult<()> {
        self.session().remove(ExclusionId(id)).map_err(gait_err)?;
        Ok(())
    }

    fn clear_exclusions(&self) {
        self.session().clear();
    }

    /// [{"id", "pose", "normalized", "radius", "remembered"}].
    fn exclusions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let list = self.session().list().to_vec();
        to_py(py, &list)
    }

    /// The moving subjects: [{"name", "instance_id", "duration_s", "keypoint_names"}].
    #[getter]
    fn subjects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::follow::subjects(py, &self.host)
    }

    /// A shot of a moving subject (see the stubs for the arguments): the host layer's
    /// `follow.json` document as a dict; with `out`, the exports written there too.
    #[pyo3(signature = (mode = "follow".to_string(), subject = None, *, distance = None, height = None, side = "left".to_string(), start = 0.0, duration = None, fps = None, fov = None, aspect = None, orbit_rate = None, thirds = false, out = None, frame_width = None, force = false))]
    #[allow(clippy::too_many_arguments)]
    fn suggest_follow<'py>(
        &self,
        py: Python<'py>,
        mode: String,
        subject: Option<String>,
        distance: Option<f32>,
        height: Option<f32>,
        side: String,
        start: f32,
        duration: Option<f32>,
        fps: Option<f32>,
        fov: Option<f32>,
        aspect: Option<f32>,
        orbit_rate: Option<f32>,
        thirds: bool,
        out: Option<PathBuf>,
        frame_width: Option<u32>,
        force: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let args = crate::follow::FollowArgs { mode, subject, distance, height, side, start, duration, fps, fov, aspect, orbit_rate, thirds, out, frame_width, force };
        crate::follow::suggest_follow(py, &self.host, &args)
    }

    /// A shot of a moving subject in a learned camera style (see the stubs for the
    /// arguments): the `follow.json` document with "style" and "imitation", as `gait
    /// imitate --json` prints it; with `out`, the exports written there too.
    #[pyo3(signature = (style, *, model = None, subject = None, start = 0.0, duration = None, fps = None, fov = None, aspect = None, motion = "flow".to_string(), framing_assist = None, path_assist = None, out = None, frame_width = None, force = false))]
    #[allow(clippy::too_many_arguments)]
    fn imitate<'py>(
        &self,
        py: Python<'py>,
        style: String,
        model: Option<&Bound<'py, PyAny>>,
        subject: Option<String>,
        start: f32,
        duration: Option<f32>,
        fps: Option<f32>,
        fov: Option<f32>,
        aspect: Option<f32>,
        motion: String,
        framing_assist: Option<f32>,
        path_assist: Option<f32>,
        out: Option<PathBuf>,
        frame_width: Option<u32>,
        force: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let args = crate::imitate::ImitateArgs { style, subject, start, duration, fps, fov, aspect, motion, framing_assist, path_assist, out, frame_width, force };
        crate::imitate::imitate(py, &self.host, &args, model)
    }

    fn __repr__(&self) -> String {
        format!("<gait.Scene {} ({} meshes, {} triangles)>", self.host.source(), self.host.scene().meshes.len(), self.host.scene().triangle_count())
    }
}

/// A trained policy (policy.onnx + policy.json).
#[pyclass(frozen, module = "gait._gait")]
pub struct Policy {
    pub(crate) policy: Arc<RuntimePolicy>,
}

#[pymethods]
impl Policy {
    /// A folder with policy.onnx + policy.json, or the .onnx file.
    #[staticmethod]
    #[pyo3(signature = (path, *, any_scene = false))]
    fn load(py: Python<'_>, path: std::path::PathBuf, any_scene: bool) -> PyResult<Self> {
        let mut policy = py.detach(|| RuntimePolicy::open(&path)).map_err(gait_err)?;
        policy.set_allow_any_scene(any_scene);
        Ok(Self { policy: Arc::new(policy) })
    }

    /// The manifest as a dict.
    #[getter]
    fn manifest<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.policy.manifest())
    }

    /// Actions (B, 5) for a batch of observations.
    fn act<'py>(&self, py: Python<'py>, image: &Bound<'py, PyAny>, pose: &Bound<'py, PyAny>, t: &Bound<'py, PyAny>, exclusions: &Bound<'py, PyAny>, recent_actions: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let observations = crate::env::observations_from_arrays(py, image, pose, t, exclusions, recent_actions)?;
        let actions = py.detach(|| self.policy.act(&observations)).map_err(gait_err)?;
        let flat: Vec<f32> = actions.iter().flatten().copied().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([actions.len(), 5])?.into_any())
    }
}

/// The rig arguments of `suggest_tour` and `suggest_shots`, the Python spelling of the
/// CLI's `--rig`, `--attach`, `--rig-base`, `--camera-link` and `--package`
/// (docs/architecture.md § Rigs), as the host layer's [`RigSpec`]: `rig` the URDF file,
/// `attach` the URDFs mounted on it in order (each on the deepest link so far; one path
/// or a sequence), `rig_base` (x, y, z, yaw) in meters (+Y up) and RADIANS (None: the
/// origin), the `camera_link` (None: the default one) and `packages` {NAME: folder} for
/// `package://NAME/…`. None without `rig`; any companion given without `rig` is an
/// error naming it. Loading and checking the files is the host's, per request.
struct RigArgs {
    rig: Option<PathBuf>,
    attach: Paths,
    rig_base: Option<(f32, f32, f32, f32)>,
    camera_link: Option<String>,
    packages: Option<BTreeMap<String, PathBuf>>,
}

/// Files: one path (str or os.PathLike), as the CLI's repeatable `--attach FILE` takes
/// one, or a sequence of them.
#[derive(FromPyObject)]
pub(crate) enum Paths {
    One(PathBuf),
    Many(Vec<PathBuf>),
}

impl Paths {
    fn is_empty(&self) -> bool {
        matches!(self, Self::Many(v) if v.is_empty())
    }

    fn into_vec(self) -> Vec<PathBuf> {
        match self {
            Self::One(p) => vec![p],
            Self::Many(v) => v,
        }
    }
}

impl RigArgs {
    fn spec(self) -> PyResult<Option<RigSpec>> {
        let Some(urdf) = self.rig else {
            let given = [("attach", !self.attach.is_empty()), ("rig_base", self.rig_base.is_some()), ("camera_link", self.camera_link.is_some()), ("packages", self.packages.is_some())];
            return match given.iter().find(|(_, given)| *given) {
                Some((name, _)) => Err(gait_msg(format!("{name}: given without rig (the URDF file of the rig that carries the camera)"))),
                None => Ok(None),
            };
        };
        let mut spec = RigSpec::new(urdf);
        spec.attach = self.attach.into_vec();
        spec.camera_link = self.camera_link;
        if let Some((x, y, z, yaw)) = self.rig_base {
            spec.base_position = [x, y, z];
            spec.base_yaw = yaw;
        }
        for (name, folder) in self.packages.into_iter().flatten() {
            if name.is_empty() || folder.as_os_str().is_empty() {
                return Err(gait_msg(format!("packages: {name:?}: {folder:?}: expected a package name and its folder")));
            }
            spec.packages.insert(name, folder);
        }
        Ok(Some(spec))
    }
}

/// Completes the tour dict `out` (`tour`'s JSON) for Python: "rig" is None for a tour
/// without a rig, else the track with "retimed" added and the velocity limits as floats
/// (a joint without a limit is `inf`, which JSON carried as null); each keyframe's
/// "joints" is None without a rig.
fn finish_tour_dict(py: Python<'_>, out: &Bound<'_, PyAny>, tour: &Tour) -> PyResult<()> {
    match &tour.rig {
        Some(track) => {
            let rig = out.get_item("rig")?;
            rig.set_item("retimed", track.retimed())?;
            let limits = rig.get_item("velocity_limits")?;
            for (i, limit) in track.velocity_limits.iter().enumerate() {
                if !limit.is_finite() {
                    limits.set_item(i, f64::INFINITY)?;
                }
            }
        }
        None => {
            out.set_item("rig", py.None())?;
            for keyframe in out.get_item("keyframes")?.try_iter()? {
                keyframe?.set_item("joints", py.None())?;
            }
        }
    }
    Ok(())
}

/// A tour against the scene's exclusions (see the stubs for the arguments). Arguments
/// left at None take the host layer's defaults ([`TourSpec::default`]).
#[pyfunction]
#[pyo3(signature = (scene, *, policy = None, no_policy = false, start = None, seed = 0, start_candidates = None, greedy = None, popsize = None, sigma = None, generations = None, plan_size = None, smooth = false, remember = false, camera_move = None, rig = None, attach = Paths::Many(Vec::new()), rig_base = None, camera_link = None, packages = None, time_budget_s = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn suggest_tour<'py>(
    py: Python<'py>,
    scene: &Scene,
    policy: Option<&Policy>,
    no_policy: bool,
    start: Option<(f32, f32, f32, f32, f32)>,
    seed: u64,
    start_candidates: Option<usize>,
    greedy: Option<bool>,
    popsize: Option<usize>,
    sigma: Option<f64>,
    generations: Option<u64>,
    plan_size: Option<u32>,
    smooth: bool,
    remember: bool,
    camera_move: Option<&str>,
    rig: Option<PathBuf>,
    attach: Paths,
    rig_base: Option<(f32, f32, f32, f32)>,
    camera_link: Option<String>,
    packages: Option<BTreeMap<String, PathBuf>>,
    time_budget_s: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let d = scene.host.default_tour_spec();
    let rig = RigArgs { rig, attach, rig_base, camera_link, packages }.spec()?;
    let camera_move = camera_move.map(|m| ObjectMove::from_name(m).ok_or_else(|| gait_msg(format!("camera_move: unknown move {m:?} (orbit or turntable)")))).transpose()?;
    let policy = match (policy, no_policy) {
        (Some(_), true) => return Err(gait_msg("policy is given and no_policy asks for none")),
        (Some(p), false) => PolicyChoice::Policy(p.policy.clone()),
        (None, true) => PolicyChoice::Planner,
        (None, false) => PolicyChoice::Auto,
    };
    let spec = TourSpec {
        start: start.map(|s| pose_tuple(s, "start")).transpose()?,
        start_candidates: start_candidates.unwrap_or(d.start_candidates),
        seed,
        policy,
        planner: match greedy {
            Some(true) => PlannerMode::Greedy,
            Some(false) => PlannerMode::Sequence,
            None => d.planner,
        },
        popsize: popsize.unwrap_or(d.popsize),
        sigma: sigma.unwrap_or(d.sigma),
        generations: generations.unwrap_or(d.generations),
        plan_size: plan_size.unwrap_or(d.plan_size),
        interpolation: if smooth { Interpolation::Smooth } else { Interpolation::Linear },
        remember,
        camera_move,
        rig,
        time_budget_s: time_budget_s.or(d.time_budget_s),
        ..d
    };
    // `progress(unit, done, total)` runs with the GIL taken back for the call; returning
    // False cancels (GaitError "planning was cancelled"), raising cancels with that error.
    let mut raised: Option<PyErr> = None;
    let planned = py.detach(|| {
        scene.host.tour_with_progress(&spec, &mut |p| {
            let Some(callback) = &progress else {
                return std::ops::ControlFlow::Continue(());
            };
            Python::attach(|py| match callback.call1(py, (p.unit, p.done, p.total)) {
                Ok(answer) if answer.bind(py).cast::<pyo3::types::PyBool>().is_ok_and(|b| !b.is_true()) => std::ops::ControlFlow::Break(()),
                Ok(_) => std::ops::ControlFlow::Continue(()),
                Err(e) => {
                    raised = Some(e);
                    std::ops::ControlFlow::Break(())
                }
            })
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    let tour = planned.map_err(gait_err)?;
    let out = to_py(py, &tour.tour)?;
    finish_tour_dict(py, &out, &tour.tour)?;
    // Which policy rolled the tour out (None: the planner).
    out.set_item("policy", tour.policy)?;
    Ok(out)
}

/// The k best distinct views, best first. Arguments left at None take the host layer's
/// defaults ([`ShotSpec::default`]); with `rig`, only views the rig reaches with its
/// links clear ([`RigArgs`]).
#[pyfunction]
#[pyo3(signature = (scene, k = None, *, seed = 0, samples = None, generations = None, min_separation = None, remember = false, presets = None, rig = None, attach = Paths::Many(Vec::new()), rig_base = None, camera_link = None, packages = None))]
#[allow(clippy::too_many_arguments)]
pub fn suggest_shots<'py>(
    py: Python<'py>,
    scene: &Scene,
    k: Option<usize>,
    seed: u64,
    samples: Option<usize>,
    generations: Option<u64>,
    min_separation: Option<f32>,
    remember: bool,
    presets: Option<Vec<String>>,
    rig: Option<PathBuf>,
    attach: Paths,
    rig_base: Option<(f32, f32, f32, f32)>,
    camera_link: Option<String>,
    packages: Option<BTreeMap<String, PathBuf>>,
) -> PyResult<Bound<'py, PyAny>> {
    let rig = RigArgs { rig, attach, rig_base, camera_link, packages }.spec()?;
    if let Some(names) = presets {
        if rig.is_some() {
            return Err(gait_msg("presets: preset shots take no rig (give rig or presets, not both)"));
        }
        let presets: Vec<ShotPreset> = names.iter().map(|n| ShotPreset::from_name(n).ok_or_else(|| gait_msg(format!("presets: unknown preset {n:?} (hero, front, side, top)")))).collect::<PyResult<_>>()?;
        let shots = py.detach(|| scene.host.preset_shots(&presets)).map_err(gait_err)?;
        let list: Vec<serde_json::Value> = shots.iter().map(|(p, s)| serde_json::json!({ "preset": p, "pose": s.pose, "normalized": s.normalized, "score": s.score })).collect();
        return to_py(py, &list);
    }
    let d = ShotSpec::default();
    let spec = ShotSpec { rig, k: k.unwrap_or(d.k), min_separation: min_separation.unwrap_or(d.min_separation), samples: samples.unwrap_or(d.samples), generations: generations.unwrap_or(d.generations), seed, remember };
    let shots = py.detach(|| scene.host.shots(&spec)).map_err(gait_err)?;
    to_py(py, &shots)
}

/// Camera-to-stage matrices (N, 4, 4) in USD's row-vector layout.
#[pyfunction]
#[pyo3(signature = (poses, *, z_up = false, meters_per_unit = 1.0))]
pub fn camera_matrices<'py>(py: Python<'py>, poses: &Bound<'py, PyAny>, z_up: bool, meters_per_unit: f64) -> PyResult<Bound<'py, PyAny>> {
    if !(meters_per_unit.is_finite() && meters_per_unit > 0.0) {
        return Err(gait_msg(format!("meters_per_unit: must be positive, got {meters_per_unit}")));
    }
    let poses: Vec<Pose5> = poses_arg(py, poses, "poses")?;
    let options = CameraLayerOptions { z_up, meters_per_unit, ..CameraLayerOptions::default() };
    let mut flat = Vec::with_capacity(poses.len() * 16);
    for p in &poses {
        // glam's columns are USD's rows.
        flat.extend_from_slice(&stage_camera_matrix(p, &options).to_cols_array());
    }
    Ok(PyArray1::from_vec(py, flat).reshape([poses.len(), 4, 4])?.into_any())
}

/// Name and backend of the graphics adapter this process renders with, e.g.
/// `"llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)"`; opens the device if needed.
#[pyfunction]
pub fn adapter_name(py: Python<'_>) -> PyResult<String> {
    crate::prepare_renderer(py)?;
    py.detach(gait_runtime::render::adapter_name).map_err(gait_err)
}

/// The focal length giving `vertical_fov` radians over `aperture` (USD lens units).
#[pyfunction]
#[pyo3(signature = (aperture = APERTURE, vertical_fov = DEFAULT_VERTICAL_FOV as f64))]
pub fn focal_length(aperture: f64, vertical_fov: f64) -> PyResult<f64> {
    if !(vertical_fov > 0.0 && vertical_fov < std::f64::consts::PI) || !(aperture > 0.0) {
        return Err(gait_msg(format!("need aperture > 0 and 0 < vertical_fov < pi, got {aperture}, {vertical_fov}")));
    }
    Ok(aperture / (2.0 * (vertical_fov / 2.0).tan()))
}
