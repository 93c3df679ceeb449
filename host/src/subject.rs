//! Moving subjects a host adds to a scene: the built-in figure on a path (its own or a
//! seeded walk), or instances of the scene moved along a path the host gives
//! (docs/architecture.md § Moving subjects). Subjects a file animates (glTF node
//! animations) come with the scene.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use gait_runtime::collide::CollisionWorld;
use gait_runtime::roles::{Role, RoleOverride};
use gait_runtime::subject::walk::{FloorGrid, WalkOptions};
use gait_runtime::subject::{figure, FigureMotion, Gait, RigidTrack, SubjectMotion};
use gait_runtime::{Scene, Subject};

use crate::error::error_chain;
use crate::HostError;

/// Most subjects one scene may get from a host.
pub const MAX_SUBJECTS: usize = 64;
/// Most points in one host path.
pub const MAX_PATH_POINTS: usize = 100_000;
/// Largest path file `gait follow --subject-path` reads, bytes.
pub const MAX_PATH_FILE_BYTES: u64 = 16 << 20;

/// The built-in figure placed in the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// Its name (`--subject NAME`). Default `figure`.
    #[serde(default = "default_figure_name")]
    pub name: String,
    /// Walk, jog, turn or stretch. Default walk.
    #[serde(default = "default_gait")]
    pub gait: Gait,
    /// Floor points to walk through (meters; `y` is the floor's height). Default none: a
    /// seeded walk across the scene's floor ([`gait_runtime::subject::walk`]).
    #[serde(default)]
    pub path: Option<Vec<[f32; 3]>>,
    /// Seed of the walk when no path is given. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Speed along the path, m/s. Default: the gait's (walk 1.3, jog 2.6).
    #[serde(default)]
    pub speed_mps: Option<f32>,
    /// Height, meters. Default 1.75.
    #[serde(default = "default_height")]
    pub height_m: f32,
}

fn default_figure_name() -> String {
    "figure".into()
}
fn default_gait() -> Gait {
    Gait::Walk
}
fn default_height() -> f32 {
    figure::DEFAULT_HEIGHT_M
}

impl Default for FigureSpec {
    fn default() -> Self {
        Self { name: default_figure_name(), gait: Gait::Walk, path: None, seed: 0, speed_mps: None, height_m: figure::DEFAULT_HEIGHT_M }
    }
}

/// Instances of the scene moved along a host's path: the meshes a selector picks (name,
/// label or `id:N`, as role selectors) become one subject whose frame starts at the
/// bottom center of their box, faces −Z, and follows the path facing its direction of
/// travel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSubjectSpec {
    /// Which meshes move.
    pub select: String,
    /// The subject's name. Default: the selector.
    #[serde(default)]
    pub name: Option<String>,
    /// Points the subject's frame passes (meters).
    pub points: Vec<[f32; 3]>,
    /// Time of each point, seconds, increasing. Default: at `speed_mps`.
    #[serde(default)]
    pub times_s: Option<Vec<f32>>,
    /// Speed when no times are given, m/s. Default 1.
    #[serde(default)]
    pub speed_mps: Option<f32>,
}

/// A subject a host adds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SubjectSpec {
    /// The built-in figure.
    Figure(FigureSpec),
    /// Scene instances on a path.
    Path(PathSubjectSpec),
}

/// The JSON file `gait follow --subject-path FILE` reads: one [`PathSubjectSpec`] or a
/// list of them.
pub fn read_path_file(path: &std::path::Path) -> Result<Vec<PathSubjectSpec>, HostError> {
    let bad = |reason: String| HostError::Argument { name: "subject_path", reason: format!("{}: {reason}", path.display()) };
    use std::io::Read;
    let mut bytes = Vec::new();
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    file.take(MAX_PATH_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(|e| bad(e.to_string()))?;
    if bytes.len() as u64 > MAX_PATH_FILE_BYTES {
        return Err(bad(format!("larger than {MAX_PATH_FILE_BYTES} bytes, the most a path file may have")));
    }
    parse_path_specs(&bytes).map_err(bad)
}

/// The path subjects of a `--subject-path` JSON text: one [`PathSubjectSpec`] or a list.
pub fn parse_path_specs(bytes: &[u8]) -> Result<Vec<PathSubjectSpec>, String> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(PathSubjectSpec),
        Many(Vec<PathSubjectSpec>),
    }
    match serde_json::from_slice::<OneOrMany>(bytes).map_err(|e| format!("not a path subject or a list of them: {e}"))? {
        OneOrMany::One(s) => Ok(vec![s]),
        OneOrMany::Many(v) => Ok(v),
    }
}

fn finite3(p: &[f32; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// Adds `specs` to `scene` (named `source` in messages): figures on their paths or seeded
/// walks over its floor, selected meshes moved onto their paths. [`HostScene`] does this
/// with [`SceneOptions::subjects`](crate::SceneOptions::subjects).
///
/// [`HostScene`]: crate::HostScene
pub fn add_subjects(scene: &mut Scene, source: &str, specs: &[SubjectSpec]) -> Result<(), HostError> {
    if specs.len() > MAX_SUBJECTS {
        return Err(HostError::out_of_range("subjects", specs.len(), format!("at most {MAX_SUBJECTS}")));
    }
    let fail = |cause: String| HostError::Scene { scene: source.to_string(), cause };
    let mut floor: Option<FloorGrid> = None;
    for spec in specs {
        let id = scene.next_instance_id();
        let subject = match spec {
            SubjectSpec::Figure(f) => {
                let path: Vec<Vec3> = match &f.path {
                    Some(points) => {
                        if points.len() > MAX_PATH_POINTS || !points.iter().all(finite3) {
                            return Err(HostError::argument("figure.path", format!("expected at most {MAX_PATH_POINTS} finite points (meters), got {}", points.len())));
                        }
                        points.iter().map(|p| Vec3::from(*p)).collect()
                    }
                    None => {
                        if floor.is_none() {
                            let world = CollisionWorld::new(scene).map_err(|e| fail(error_chain(&e)))?;
                            floor = Some(FloorGrid::new(&world, scene.bounds(), &WalkOptions::default()).map_err(|e| fail(error_chain(&e)))?);
                        }
                        let grid = floor.as_ref().expect("floor grid was just built");
                        grid.seeded_path(f.seed, &WalkOptions::default()).map_err(|e| fail(format!("figure {:?}: {}", f.name, error_chain(&e))))?
                    }
                };
                let motion = FigureMotion::new(f.gait, path, f.speed_mps, f.height_m).map_err(|e| HostError::argument("figure", format!("{:?}: {}", f.name, error_chain(&e))))?;
                Subject::figure(&f.name, id, motion)
            }
            SubjectSpec::Path(p) => path_subject(scene, p, id)?,
        };
        if scene.subjects.iter().any(|s| s.name == subject.name) {
            return Err(HostError::argument("subjects", format!("two subjects are called {:?}; give each its own name", subject.name)));
        }
        scene.subjects.push(subject);
    }
    Ok(())
}

fn path_subject(scene: &mut Scene, spec: &PathSubjectSpec, id: u32) -> Result<Subject, HostError> {
    let name = spec.name.clone().unwrap_or_else(|| spec.select.clone());
    let bad = |reason: String| HostError::argument("subject_path", format!("{name:?}: {reason}"));
    if spec.points.len() > MAX_PATH_POINTS || !spec.points.iter().all(finite3) {
        return Err(bad(format!("expected at most {MAX_PATH_POINTS} finite points (meters), got {}", spec.points.len())));
    }
    let points: Vec<Vec3> = spec.points.iter().map(|p| Vec3::from(*p)).collect();
    let track = match &spec.times_s {
        Some(times) => {
            if times.len() != points.len() {
                return Err(bad(format!("{} times for {} points", times.len(), points.len())));
            }
            RigidTrack::from_timed_points(&name, &times.iter().copied().zip(points.iter().copied()).collect::<Vec<_>>())
        }
        None => RigidTrack::along_path(&name, &points, spec.speed_mps.unwrap_or(1.0)),
    }
    .map_err(|e| bad(error_chain(&e)))?;
    let selector = RoleOverride { selector: spec.select.clone(), role: Role::Subject };
    let (moved, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut scene.meshes).into_iter().partition(|m| selector.selects(m));
    scene.meshes = kept;
    if moved.is_empty() {
        return Err(bad(format!("no mesh is named, labelled or numbered {:?}", spec.select)));
    }
    if scene.meshes.is_empty() {
        return Err(bad("it selects every mesh of the scene; a subject needs a scene to move in".into()));
    }
    let b = moved.iter().fold(gait_runtime::Aabb::EMPTY, |b, m| b.union(m.bounds()));
    let anchor = Vec3::new(b.center().x, b.min.y, b.center().z);
    let parts = moved
        .into_iter()
        .map(|mut m| {
            m.positions.iter_mut().for_each(|p| *p -= anchor);
            m.instance_id = id;
            m
        })
        .collect();
    Ok(Subject { name, instance_id: id, parts, motion: SubjectMotion::Rigid(track) })
}
