//! Roles of geometry (docs/architecture.md § Roles): every instance of a [`Scene`] is
//! either *structure* (floor, walls, ceiling, room shells, doors and windows set in walls,
//! window dressing) or a *subject* (furniture, props: anything a photographer frames).
//! The judge reads the per-pixel role from the id buffer, so that a view of floorboards
//! or of a blank wall is not mistaken for a composed shot.
//!
//! A role comes, in order of precedence, from
//! 1. a host override ([`Scene::set_role`], the CLI's `--roles FILE`, the C ABI, Python);
//! 2. the mesh's label or name ([`role_from_name`]): `wall`, `Floor_01`, `door_frame` …
//!    are structure, `sofa`, `cabinet_door`, `floor_lamp` are subjects;
//! 3. its geometry ([`RoleRules`]): a mesh spanning most of the scene, or a large thin
//!    slab at the floor or ceiling height or along a side of the scene, is structure;
//! 4. otherwise it is a subject.
//!
//! Roles are per instance id (the id buffer's unit): an instance is structure when any of
//! its meshes is.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::scene::{Aabb, Mesh, Scene};

/// What a piece of geometry is to a photographer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Floor, walls, ceiling, room shells, doors and windows in walls: context, never the
    /// subject of a shot.
    Structure,
    /// Furniture and props: what a shot is of.
    Subject,
}

impl Role {
    /// `"structure"` or `"subject"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Structure => "structure",
            Role::Subject => "subject",
        }
    }
}

impl std::str::FromStr for Role {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "structure" => Ok(Role::Structure),
            "subject" => Ok(Role::Subject),
            other => Err(format!("unknown role {other:?}: expected \"structure\" or \"subject\"")),
        }
    }
}

/// Why an instance got its role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RoleSource {
    /// Set by the host ([`Scene::set_role`]).
    Host,
    /// The mesh's label or name.
    Name,
    /// Its size, thickness and place in the scene ([`RoleRules`]).
    Geometry,
    /// Nothing said otherwise: a subject.
    Default,
}

/// Words of a label or name that mark room structure.
pub const STRUCTURE_WORDS: &[&str] = &[
    "wall", "walls", "floor", "floors", "ceiling", "baseboard", "base_board", "skirting", "room", "door", "doorway", "door_frame",
    "window", "windows", "stairs", "staircase", "roof", "facade", "ground", "molding", "moulding", "cornice", "curtain", "curtains",
    "curtain_rod", "blind", "blinds", "casing", "rug", "carpet",
];

/// Words that make a label a subject even when a structure word is in it too
/// (`cabinet_door`, `floor_lamp`, `wall_shelf`).
pub const SUBJECT_WORDS: &[&str] = &[
    "cabinet", "cupboard", "wardrobe", "drawer", "shelf", "bookshelf", "bookcase", "lamp", "table", "desk", "chair", "stool", "sofa",
    "couch", "bed", "plant", "vase", "tv", "television", "clock", "mirror", "painting", "picture", "fridge", "oven",
];

/// The role a label or mesh name asks for, if any: a [`SUBJECT_WORDS`] word anywhere wins
/// (a cabinet's door is part of the cabinet), else a [`STRUCTURE_WORDS`] word or a
/// two-word structure compound (`base_board`, `door_frame`) makes it structure. Words are
/// split at `_`, `.`, `-`, `/` and spaces, case-insensitively, with trailing digits
/// removed (`Floor_01`, `wall3`).
pub fn role_from_name(name: &str) -> Option<Role> {
    let lower = name.to_lowercase();
    let words: Vec<&str> = lower
        .split(|c: char| c == '_' || c == '.' || c == '-' || c == '/' || c.is_whitespace())
        .map(|w| w.trim_end_matches(|c: char| c.is_ascii_digit()))
        .filter(|w| !w.is_empty())
        .collect();
    if words.iter().any(|w| SUBJECT_WORDS.contains(w)) {
        return Some(Role::Subject);
    }
    let pairs = words.windows(2).map(|p| format!("{}_{}", p[0], p[1]));
    if words.iter().any(|w| STRUCTURE_WORDS.contains(w)) || pairs.into_iter().any(|p| STRUCTURE_WORDS.contains(&p.as_str())) {
        return Some(Role::Structure);
    }
    None
}

/// Geometric rules for meshes whose names say nothing. Fractions are of the scene's
/// bounds; all defaults documented per field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoleRules {
    /// An instance whose bounds' diagonal exceeds this fraction of the scene's diagonal
    /// is a shell (a room imported as one mesh). Default 0.6.
    pub shell_diagonal: f32,
    /// A slab is thin when its smallest extent is below this fraction of the scene's
    /// diagonal. Default 0.02 (12 cm in a 6 m room).
    pub slab_thickness: f32,
    /// A thin slab is structure when its second-largest extent exceeds this fraction of
    /// the scene's matching extent (floor/ceiling: the smaller horizontal side; wall: the
    /// height) and it lies at a floor, ceiling or side. Default 0.5.
    pub slab_extent: f32,
    /// "At the floor, ceiling or a side": within this fraction of the scene's extent on
    /// that axis. Default 0.05.
    pub boundary_distance: f32,
}

impl Default for RoleRules {
    fn default() -> Self {
        Self { shell_diagonal: 0.6, slab_thickness: 0.02, slab_extent: 0.5, boundary_distance: 0.05 }
    }
}

impl RoleRules {
    /// True when `b` (an instance's bounds) is room structure by geometry in a scene
    /// bounded by `scene`.
    pub fn is_structure(&self, b: &Aabb, scene: &Aabb) -> bool {
        let (s, e) = (scene.size(), b.size());
        let diag = scene.diagonal();
        if b.is_empty() || diag <= 0.0 {
            return false;
        }
        if b.diagonal() > self.shell_diagonal * diag {
            return true;
        }
        let thin = self.slab_thickness * diag;
        let near = |lo: f32, hi: f32, extent: f32| (lo - hi).abs() <= self.boundary_distance * extent;
        // Horizontal slab at the floor or ceiling.
        if e.y < thin && e.x.min(e.z) > self.slab_extent * s.x.min(s.z) && (near(b.min.y, scene.min.y, s.y) || near(b.max.y, scene.max.y, s.y)) {
            return true;
        }
        // Vertical slab along a side, most of the height tall.
        let tall = e.y > self.slab_extent * s.y;
        let along_x = e.z < thin && e.x > self.slab_extent * s.x.min(s.z) && (near(b.min.z, scene.min.z, s.z) || near(b.max.z, scene.max.z, s.z));
        let along_z = e.x < thin && e.z > self.slab_extent * s.x.min(s.z) && (near(b.min.x, scene.min.x, s.x) || near(b.max.x, scene.max.x, s.x));
        tall && (along_x || along_z)
    }
}

/// The role of every instance of a scene, and why.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneRoles {
    /// Instance id → (role, source); ids absent from the map are subjects.
    pub by_instance: BTreeMap<u32, (Role, RoleSource)>,
}

impl SceneRoles {
    /// The role of instance `id` (subject when unknown; id 0 is "nothing" and has none).
    pub fn role(&self, id: u32) -> Role {
        self.by_instance.get(&id).map_or(Role::Subject, |r| r.0)
    }

    /// Instance ids that are structure.
    pub fn structural_ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.by_instance.iter().filter(|(_, r)| r.0 == Role::Structure).map(|(&id, _)| id)
    }

    /// Number of instances with `role`.
    pub fn count(&self, role: Role) -> usize {
        self.by_instance.values().filter(|r| r.0 == role).count()
    }
}

/// Least share of a view's pixels its main subject must cover
/// ([`SubjectTable::main_subject`]): smaller objects are background detail, and a view
/// whose largest subject is smaller is "on" no subject.
pub const MAIN_SUBJECT_MIN_SHARE: f32 = 0.02;

/// Which instance ids are structure, as a table for per-pixel lookups: answers what a
/// rendered view is *of* (its main subject), for the planners' subject-run rule
/// (`TourConstraints::max_subject_run`, docs/architecture.md § Planners).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SubjectTable {
    /// `structural[id]`: instance `id` is structure (ids past the end are subjects).
    structural: Vec<bool>,
}

impl SubjectTable {
    /// The table of `roles`.
    pub fn new(roles: &SceneRoles) -> Self {
        let len = roles.structural_ids().max().map_or(0, |m| m as usize + 1);
        let mut structural = vec![false; len];
        for id in roles.structural_ids() {
            structural[id as usize] = true;
        }
        Self { structural }
    }

    /// True when instance `id` is a subject (id 0, "nothing", is not).
    pub fn is_subject(&self, id: u32) -> bool {
        id != 0 && !self.structural.get(id as usize).copied().unwrap_or(false)
    }

    /// The subject instance covering the most pixels of a view's id buffer, if it covers
    /// at least [`MAIN_SUBJECT_MIN_SHARE`] of them (the lowest id on ties).
    pub fn main_subject(&self, ids: &[u32]) -> Option<u32> {
        // (id, pixels) of the subjects seen; a view holds few, so a list beats a map.
        let mut counts: Vec<(u32, u32)> = Vec::new();
        // Runs of one id along a row are the common case: one lookup per run.
        let (mut last, mut slot) = (0u32, None::<usize>);
        for &id in ids {
            if id != last {
                last = id;
                slot = self.is_subject(id).then(|| match counts.iter().position(|c| c.0 == id) {
                    Some(k) => k,
                    None => {
                        counts.push((id, 0));
                        counts.len() - 1
                    }
                });
            }
            if let Some(k) = slot {
                counts[k].1 += 1;
            }
        }
        let (id, n) = counts.into_iter().fold((0, 0), |best, (id, n)| if n > best.1 || (n == best.1 && id < best.0) { (id, n) } else { best });
        (n > 0 && n as f32 >= MAIN_SUBJECT_MIN_SHARE * ids.len() as f32).then_some(id)
    }
}

/// A host's role assignment: meshes whose name, label or `id:N` (instance id) equals
/// `selector` (case-insensitive) get `role`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RoleOverride {
    /// Mesh name, label, or `id:N`.
    pub selector: String,
    /// The role to give.
    pub role: Role,
}

impl RoleOverride {
    /// True when this override selects `mesh`.
    pub fn selects(&self, mesh: &Mesh) -> bool {
        let s = self.selector.trim();
        if let Some(id) = s.strip_prefix("id:") {
            return id.trim().parse::<u32>().is_ok_and(|id| id == mesh.instance_id);
        }
        s.eq_ignore_ascii_case(&mesh.name) || s.eq_ignore_ascii_case(&mesh.label)
    }
}

/// Sidecar JSON of role overrides, as `gait --roles FILE` reads it:
/// `{"structure": ["curtain1", "id:7"], "subject": ["living_room_rug"]}`. Unknown keys are
/// refused.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoleFile {
    /// Selectors whose meshes are structure.
    #[serde(default)]
    pub structure: Vec<String>,
    /// Selectors whose meshes are subjects.
    #[serde(default)]
    pub subject: Vec<String>,
}

/// Why a role file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RoleFileError {
    /// The file could not be read.
    #[error("role file {path}: {source}")]
    Io { path: std::path::PathBuf, source: std::io::Error },
    /// The file is not a role file.
    #[error("role file {path}: {message} (expected {{\"structure\": [names], \"subject\": [names]}})")]
    Parse { path: std::path::PathBuf, message: String },
}

/// Largest role file read, bytes: a list of names, not a data set.
pub const MAX_ROLE_FILE_BYTES: u64 = 1 << 20;

impl RoleFile {
    /// Reads and parses a role file (at most [`MAX_ROLE_FILE_BYTES`]).
    pub fn load(path: &std::path::Path) -> Result<Self, RoleFileError> {
        use std::io::Read;
        let io = |source| RoleFileError::Io { path: path.to_path_buf(), source };
        let mut text = String::new();
        std::fs::File::open(path).map_err(io)?.take(MAX_ROLE_FILE_BYTES + 1).read_to_string(&mut text).map_err(io)?;
        if text.len() as u64 > MAX_ROLE_FILE_BYTES {
            return Err(RoleFileError::Parse { path: path.to_path_buf(), message: format!("larger than {MAX_ROLE_FILE_BYTES} bytes") });
        }
        serde_json::from_str(&text).map_err(|e| RoleFileError::Parse { path: path.to_path_buf(), message: e.to_string() })
    }

    /// The file's assignments as overrides, structure first then subject (a selector
    /// listed under both ends up a subject).
    pub fn overrides(&self) -> Vec<RoleOverride> {
        let s = self.structure.iter().map(|x| RoleOverride { selector: x.clone(), role: Role::Structure });
        s.chain(self.subject.iter().map(|x| RoleOverride { selector: x.clone(), role: Role::Subject })).collect()
    }
}

/// Infers the roles of `scene`'s instances with `rules`, then applies `overrides` in
/// order (the last that selects a mesh wins for its instance).
pub fn infer_roles(scene: &Scene, rules: &RoleRules, overrides: &[RoleOverride]) -> SceneRoles {
    let bounds = scene.bounds();
    // Union bounds and name verdicts per instance.
    let mut per: BTreeMap<u32, (Aabb, Option<Role>)> = BTreeMap::new();
    for m in &scene.meshes {
        let e = per.entry(m.instance_id).or_insert((Aabb::EMPTY, None));
        e.0 = e.0.union(m.bounds());
        let named = role_from_name(&m.label).or_else(|| role_from_name(&m.name));
        e.1 = match (e.1, named) {
            (Some(Role::Structure), _) | (_, Some(Role::Structure)) => Some(Role::Structure),
            (a, b) => a.or(b),
        };
    }
    let mut roles = SceneRoles::default();
    for (&id, (b, named)) in &per {
        let r = match named {
            Some(r) => (*r, RoleSource::Name),
            None if rules.is_structure(b, &bounds) => (Role::Structure, RoleSource::Geometry),
            None => (Role::Subject, RoleSource::Default),
        };
        roles.by_instance.insert(id, r);
    }
    for o in overrides {
        for m in scene.meshes.iter().filter(|m| o.selects(m)) {
            roles.by_instance.insert(m.instance_id, (o.role, RoleSource::Host));
        }
    }
    roles
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Material, SceneMetadata};
    use glam::Vec3;

    fn cuboid(name: &str, id: u32, a: Vec3, b: Vec3) -> Mesh {
        let positions = vec![a, Vec3::new(b.x, a.y, a.z), Vec3::new(a.x, b.y, b.z), b];
        Mesh { name: name.into(), label: String::new(), instance_id: id, normals: vec![Vec3::Y; 4], positions, uvs: vec![], indices: vec![0, 1, 2, 1, 3, 2], material: Material::default() }
    }

    #[test]
    fn the_main_subject_is_the_largest_subject_in_view_and_structure_never_is() {
        let mut roles = SceneRoles::default();
        roles.by_instance.insert(7, (Role::Structure, RoleSource::Name));
        let table = SubjectTable::new(&roles);
        // 100 pixels: 60 of the wall (7), 25 of a sofa (3), 10 of a lamp (9), 5 of nothing.
        let mut ids = vec![7u32; 60];
        ids.extend([3; 12]);
        ids.extend([9; 10]);
        ids.extend([3; 13]);
        ids.extend([0; 5]);
        assert_eq!(table.main_subject(&ids), Some(3));
        assert!(!table.is_subject(7) && !table.is_subject(0) && table.is_subject(1_000_000));
        // A subject under MAIN_SUBJECT_MIN_SHARE of the frame is no main subject.
        let mut wall = vec![7u32; 99];
        wall.push(3);
        assert_eq!(table.main_subject(&wall), None);
        // Ties go to the lower id, whatever the order.
        assert_eq!(table.main_subject(&[9, 9, 3, 3]), Some(3));
        assert_eq!(table.main_subject(&[]), None);
    }

    #[test]
    fn names_decide_before_geometry() {
        assert_eq!(role_from_name("Floor_01"), Some(Role::Structure));
        assert_eq!(role_from_name("walls"), Some(Role::Structure));
        assert_eq!(role_from_name("base board"), Some(Role::Structure));
        assert_eq!(role_from_name("door_frame"), Some(Role::Structure));
        assert_eq!(role_from_name("painted_wooden_cabinet_door_02"), Some(Role::Subject));
        assert_eq!(role_from_name("floor_lamp"), Some(Role::Subject));
        assert_eq!(role_from_name("sofa_03"), Some(Role::Subject));
        assert_eq!(role_from_name("Box.004"), None);
    }

    #[test]
    fn geometry_finds_slabs_and_shells_and_hosts_override() {
        let mut s = Scene::new(SceneMetadata::default());
        // A 6 × 3 × 6 m room of unnamed boxes: floor slab, a wall slab, a table, a box.
        s.meshes.push(cuboid("a", 1, Vec3::new(0.0, -0.05, 0.0), Vec3::new(6.0, 0.0, 6.0)));
        s.meshes.push(cuboid("b", 2, Vec3::new(0.0, 0.0, 0.0), Vec3::new(6.0, 3.0, 0.05)));
        s.meshes.push(cuboid("c", 3, Vec3::new(2.0, 0.7, 2.0), Vec3::new(3.5, 0.74, 3.0)));
        s.meshes.push(cuboid("d", 4, Vec3::new(4.0, 0.0, 4.0), Vec3::new(4.5, 0.5, 4.5)));
        s.meshes.push(cuboid("ceiling", 5, Vec3::new(0.0, 3.0, 0.0), Vec3::new(6.0, 3.05, 6.0)));
        let r = infer_roles(&s, &RoleRules::default(), &[]);
        assert_eq!(r.by_instance[&1], (Role::Structure, RoleSource::Geometry));
        assert_eq!(r.by_instance[&2], (Role::Structure, RoleSource::Geometry));
        assert_eq!(r.by_instance[&3], (Role::Subject, RoleSource::Default), "a table top is not at the floor");
        assert_eq!(r.by_instance[&4], (Role::Subject, RoleSource::Default));
        assert_eq!(r.by_instance[&5], (Role::Structure, RoleSource::Name));
        let file: RoleFile = serde_json::from_str(r#"{"structure": ["D"], "subject": ["id:2"]}"#).unwrap();
        let r = infer_roles(&s, &RoleRules::default(), &file.overrides());
        assert_eq!(r.by_instance[&4], (Role::Structure, RoleSource::Host));
        assert_eq!(r.by_instance[&2], (Role::Subject, RoleSource::Host));
        assert!(serde_json::from_str::<RoleFile>(r#"{"structur": []}"#).is_err());
    }
}
