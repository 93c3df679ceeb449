//! Scenes, policies, tours, shots and exclusions for Python.

use std::sync::{Arc, Mutex, MutexGuard};

use gait_importers::usd::camera_layer::{stage_camera_matrix, CameraLayerOptions, APERTURE};
use gait_runtime::env::{EnvConfig, EnvScene};
use gait_runtime::plan::{self, Actor, ExclusionId, ExclusionSession, Interpolation, PlannerMode, PlannerOptions, ShotOptions, TourRequest};
use gait_runtime::policy::Policy as RuntimePolicy;
use gait_runtime::render::{Outputs, RenderSettings, DEFAULT_VERTICAL_FOV};
use gait_runtime::scene::{Material, Mesh, Scene as RuntimeScene, SceneMetadata};
use gait_runtime::Pose5;
use glam::{Mat4, Vec3};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

use crate::{f32_array, gait_err, gait_msg, pose_tuple, poses_arg, to_py};

type Corners = ((f32, f32, f32), (f32, f32, f32));

/// A scene uploaded to the renderer, with its collision world and exclusion session.
#[pyclass(frozen, module = "gait._gait")]
pub struct Scene {
    pub(crate) scene: RuntimeScene,
    pub(crate) env: Arc<EnvScene>,
    pub(crate) config: EnvConfig,
    fingerprint: String,
    session: Mutex<ExclusionSession>,
}

impl Scene {
    fn prepare(py: Python<'_>, scene: RuntimeScene, aesthetic_size: u32) -> PyResult<Self> {
        if aesthetic_size == 0 {
            return Err(gait_msg("aesthetic_size must be positive"));
        }
        let config = EnvConfig { aesthetic_size, ..EnvConfig::default() };
        let (scene, env) = py.detach(|| -> PyResult<_> {
            scene.validate().map_err(gait_err)?;
            let env = EnvScene::new(&scene, &config, None).map_err(gait_err)?;
            Ok((scene, env))
        })?;
        let env = Arc::new(env);
        let fingerprint = scene.fingerprint();
        let session = Mutex::new(ExclusionSession::new(env.clone(), config.clone()));
        Ok(Self { scene, env, config, fingerprint, session })
    }

    /// A planning error prefixed with the scene's source, so a batch log names the file.
    fn error(&self, e: impl std::error::Error) -> PyErr {
        gait_msg(format!("{}: {}", self.scene.metadata.source, crate::error_chain(&e)))
    }

    fn session(&self) -> MutexGuard<'_, ExclusionSession> {
        self.session.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Sets the camera domain of `scene` from `((x0, y0, z0), (x1, y1, z1))` in meters, world
/// space (+Y up), if given.
fn set_domain(scene: &mut RuntimeScene, domain: Option<Corners>) -> PyResult<()> {
    let Some(((x0, y0, z0), (x1, y1, z1))) = domain else { return Ok(()) };
    let (a, b) = (glam::Vec3::new(x0, y0, z0), glam::Vec3::new(x1, y1, z1));
    if !(a.is_finite() && b.is_finite()) || a.cmpge(b).any() {
        return Err(gait_msg(format!("camera_domain: expected ((x0, y0, z0), (x1, y1, z1)) with finite values and x0 < x1, y0 < y1, z0 < z1 in meters, got ({a}, {b})")));
    }
    scene.set_camera_domain(Some(gait_runtime::Aabb::from_corners(a, b))).map_err(|e| gait_msg(format!("camera_domain: {e}")))
}

/// Applies `roles` ({selector: "structure" | "subject"}, selector a mesh name, label or
/// `id:N`) to `scene`, in sorted selector order.
fn set_roles(scene: &mut RuntimeScene, roles: Option<std::collections::BTreeMap<String, String>>) -> PyResult<()> {
    for (selector, role) in roles.into_iter().flatten() {
        let role: gait_runtime::Role = role.parse().map_err(|e| gait_msg(format!("roles[{selector:?}]: {e}")))?;
        scene.set_role(&selector, role);
    }
    Ok(())
}

fn corners(b: gait_runtime::Aabb) -> Corners {
    ((b.min.x, b.min.y, b.min.z), (b.max.x, b.max.y, b.max.z))
}

#[pymethods]
impl Scene {
    /// Loads a .gltf/.glb/.usd/.usda/.usdc/.usdz path or `builtin:NAME[?seed=N]`.
    #[staticmethod]
    #[pyo3(signature = (spec, *, aesthetic_size = 240, camera_domain = None, roles = None))]
    fn load(py: Python<'_>, spec: &str, aesthetic_size: u32, camera_domain: Option<Corners>, roles: Option<std::collections::BTreeMap<String, String>>) -> PyResult<Self> {
        let owned = spec.to_string();
        let mut scene = py.detach(move || gait_importers::load_scene(&owned)).map_err(gait_err)?;
        set_domain(&mut scene, camera_domain)?;
        set_roles(&mut scene, roles)?;
        Self::prepare(py, scene, aesthetic_size)
    }

    /// One mesh from numpy arrays (positions (N, 3), indices (M, 3) or (3M,)).
    #[staticmethod]
    #[pyo3(signature = (positions, indices, *, base_color = (0.8, 0.8, 0.8, 1.0), label = String::new(), up_axis = "Y", meters_per_unit = 1.0, aesthetic_size = 240, camera_domain = None))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(py: Python<'_>, positions: &Bound<'_, PyAny>, indices: &Bound<'_, PyAny>, base_color: (f32, f32, f32, f32), label: String, up_axis: &str, meters_per_unit: f32, aesthetic_size: u32, camera_domain: Option<Corners>) -> PyResult<Self> {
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
        if !(meters_per_unit.is_finite() && meters_per_unit > 0.0) {
            return Err(gait_msg(format!("meters_per_unit: must be positive, got {meters_per_unit}")));
        }
        let up = match up_axis {
            "Y" | "y" => Mat4::IDENTITY,
            "Z" | "z" => Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
            other => return Err(gait_msg(format!("up_axis: {other:?} is not \"Y\" or \"Z\""))),
        };
        let to_world = up * Mat4::from_scale(Vec3::splat(meters_per_unit));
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
        set_domain(&mut scene, camera_domain)?;
        Self::prepare(py, scene, aesthetic_size)
    }

    /// Display name.
    #[getter]
    fn name(&self) -> String {
        self.scene.metadata.name.clone()
    }

    /// 64 hex digits of the geometry, materials and textures.
    #[getter]
    fn fingerprint(&self) -> String {
        self.fingerprint.clone()
    }

    #[getter]
    fn mesh_count(&self) -> usize {
        self.scene.meshes.len()
    }

    #[getter]
    fn triangle_count(&self) -> usize {
        self.scene.triangle_count()
    }

    /// (min, max) corners in meters.
    #[getter]
    fn bounds(&self) -> Corners {
        corners(self.scene.bounds())
    }

    /// The box cameras may stand in, meters.
    #[getter]
    fn camera_domain(&self) -> Corners {
        corners(self.env.domain())
    }

    /// Every instance's role: a list of (instance id, "structure" | "subject", source),
    /// source one of "host", "name", "geometry", "default".
    #[getter]
    fn roles(&self) -> Vec<(u32, String, String)> {
        let source = |s: gait_runtime::RoleSource| format!("{s:?}").to_lowercase();
        self.scene.roles().by_instance.iter().map(|(id, (role, s))| (*id, role.as_str().to_string(), source(*s))).collect()
    }

    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.scene.metadata.warnings.clone()
    }

    /// Renders poses (B, 5) in one batch into numpy arrays.
    #[pyo3(signature = (poses, size = 84, *, depth = false, ids = false))]
    fn render<'py>(&self, py: Python<'py>, poses: &Bound<'py, PyAny>, size: u32, depth: bool, ids: bool) -> PyResult<Bound<'py, PyDict>> {
        let poses = poses_arg(py, poses, "poses")?;
        let settings = RenderSettings::square(size, Outputs { color: true, depth, ids });
        let views = py.detach(|| self.env.renderer().render(&poses, &settings)).map_err(gait_err)?;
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

    /// Aesthetic scores in [0, 1] of poses (B, 5).
    #[pyo3(signature = (poses, size = None))]
    fn score<'py>(&self, py: Python<'py>, poses: &Bound<'py, PyAny>, size: Option<u32>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let poses = poses_arg(py, poses, "poses")?;
        let size = size.unwrap_or(self.config.aesthetic_size);
        if size == 0 {
            return Err(gait_msg("size must be positive"));
        }
        let scores = py.detach(|| self.env.score_poses(&poses, size)).map_err(gait_err)?;
        Ok(PyArray1::from_vec(py, scores))
    }

    /// None for a valid camera position, else why not.
    fn check_pose(&self, pose: (f32, f32, f32, f32, f32)) -> PyResult<Option<String>> {
        let p = pose_tuple(pose, "pose")?;
        Ok(self.env.collision().check_point(p.position).err().map(|why| format!("{why:?}")))
    }

    /// A valid random start pose, deterministic in `seed`.
    fn sample_pose(&self, seed: u64) -> PyResult<(f32, f32, f32, f32, f32)> {
        let p = self.env.collision().sample_start_pose(seed).ok_or_else(|| gait_msg("no valid camera pose found in the scene's free space"))?;
        let [x, y, z, yaw, pitch] = p.to_array();
        Ok((x, y, z, yaw, pitch))
    }

    /// `pose` (meters, radians) in normalized units, as observations and exclusions use
    /// them: the camera domain to [-1, 1]^3, yaw/π wrapped to [-1, 1), pitch/(π/2).
    fn normalize(&self, pose: (f32, f32, f32, f32, f32)) -> PyResult<(f32, f32, f32, f32, f32)> {
        let [x, y, z, yaw, pitch] = pose_tuple(pose, "pose")?.normalized(&self.env.domain());
        Ok((x, y, z, yaw, pitch))
    }

    /// Adds an exclusion; returns its id.
    fn add_exclusion(&self, pose: (f32, f32, f32, f32, f32), radius: f32) -> PyResult<u64> {
        let p = pose_tuple(pose, "pose")?;
        Ok(self.session().add(p, radius).map_err(gait_err)?.0)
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

    fn __repr__(&self) -> String {
        format!("<gait.Scene {} ({} meshes, {} triangles)>", self.scene.metadata.source, self.scene.meshes.len(), self.scene.triangle_count())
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

/// A tour against the scene's exclusions (see the stubs for the arguments).
#[pyfunction]
#[pyo3(signature = (scene, *, policy = None, start = None, seed = 0, start_candidates = 32, greedy = true, popsize = 100, sigma = 1.0, generations = 20, plan_size = 120, smooth = false, remember = false))]
#[allow(clippy::too_many_arguments)]
pub fn suggest_tour<'py>(py: Python<'py>, scene: &Scene, policy: Option<&Policy>, start: Option<(f32, f32, f32, f32, f32)>, seed: u64, start_candidates: usize, greedy: bool, popsize: usize, sigma: f64, generations: u64, plan_size: u32, smooth: bool, remember: bool) -> PyResult<Bound<'py, PyAny>> {
    let start = start.map(|s| pose_tuple(s, "start")).transpose()?;
    let config = match policy {
        Some(p) => p.policy.tour_config(&scene.config, &scene.fingerprint).map_err(gait_err)?,
        None => scene.config.clone(),
    };
    let request = TourRequest {
        start,
        start_candidates,
        seed,
        exclusions: scene.session().exclusions(),
        planner: PlannerOptions {
            mode: if greedy { PlannerMode::Greedy } else { PlannerMode::Sequence },
            popsize,
            sigma,
            max_generations: generations,
            seed,
            aesthetic_size: (plan_size > 0).then_some(plan_size),
            ..PlannerOptions::default()
        },
        interpolation: if smooth { Interpolation::Smooth } else { Interpolation::Linear },
        ..TourRequest::default()
    };
    let actor = policy.map(|p| p.policy.as_ref() as &dyn Actor);
    let tour = py.detach(|| plan::suggest_tour(&scene.env, &config, &request, actor)).map_err(|e| scene.error(e))?;
    if remember {
        scene.session().remember(tour.end_pose()).map_err(gait_err)?;
    }
    to_py(py, &tour)
}

/// The k best distinct views, best first.
#[pyfunction]
#[pyo3(signature = (scene, k = 5, *, seed = 0, samples = 256, generations = 6, min_separation = 0.5, remember = false))]
#[allow(clippy::too_many_arguments)]
pub fn suggest_shots<'py>(py: Python<'py>, scene: &Scene, k: usize, seed: u64, samples: usize, generations: u64, min_separation: f32, remember: bool) -> PyResult<Bound<'py, PyAny>> {
    let options = ShotOptions { samples, generations, aesthetic_size: scene.config.aesthetic_size, seed, ..ShotOptions::default() };
    let exclusions = scene.session().exclusions();
    let shots = py.detach(|| plan::suggest_shots(&scene.env, k, &exclusions, min_separation, &options)).map_err(|e| scene.error(e))?;
    if remember {
        let mut session = scene.session();
        for s in shots.iter().take(gait_runtime::env::EXCLUSION_SLOTS).rev() {
            session.remember(s.pose).map_err(gait_err)?;
        }
    }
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

/// The focal length giving `vertical_fov` radians over `aperture` (USD lens units).
#[pyfunction]
#[pyo3(signature = (aperture = APERTURE, vertical_fov = DEFAULT_VERTICAL_FOV as f64))]
pub fn focal_length(aperture: f64, vertical_fov: f64) -> PyResult<f64> {
    if !(vertical_fov > 0.0 && vertical_fov < std::f64::consts::PI) || !(aperture > 0.0) {
        return Err(gait_msg(format!("need aperture > 0 and 0 < vertical_fov < pi, got {aperture}, {vertical_fov}")));
    }
    Ok(aperture / (2.0 * (vertical_fov / 2.0).tan()))
}
