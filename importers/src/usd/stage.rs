//! Opening a stage and reading its metadata: upAxis, metersPerUnit, defaultPrim.

use std::path::Path;
use std::sync::Arc;

use glam::DMat4;
use openusd::usd::Stage;

use super::guard::{Guard, GuardedResolver};
use super::value;
use super::UsdError;

/// Stage units and orientation, and what was odd about them.
#[derive(Clone, Debug, PartialEq)]
pub struct StageUnits {
    /// `metersPerUnit` (USD's fallback 0.01 when unauthored).
    pub meters_per_unit: f64,
    /// True for `upAxis = "Z"`; anything else is Y (USD's fallback).
    pub z_up: bool,
    /// Findings such as an invalid upAxis or defaultPrim.
    pub warnings: Vec<String>,
}

impl StageUnits {
    /// The matrix taking stage coordinates to +Y-up meters: scale by metersPerUnit, then
    /// for Z-up a rotation of -90° about X, (x, y, z) -> (x, z, -y).
    pub fn to_y_up_meters(&self) -> DMat4 {
        let up_axis = if self.z_up { gait_runtime::UpAxis::Z } else { gait_runtime::UpAxis::Y };
        gait_runtime::SourceFrame { up_axis, meters_per_unit: self.meters_per_unit }.to_world()
    }
}

/// Opens the stage with every payload loaded, every asset read through `guard`
/// ([`GuardedResolver`]). A refusal is recorded in the guard (openusd sees a missing
/// asset); the caller checks it first.
pub fn open(path: &Path, guard: &Arc<Guard>) -> Result<Stage, UsdError> {
    let Some(p) = path.to_str() else {
        return Err(UsdError::Open { path: path.to_path_buf(), cause: "path is not valid UTF-8".into() });
    };
    Stage::builder().resolver(GuardedResolver::new(guard.clone())).open(p).map_err(|e| UsdError::Open { path: path.to_path_buf(), cause: format!("{e:#}") })
}

/// Reads and checks the stage metadata.
pub fn units(stage: &Stage, path: &Path) -> Result<StageUnits, UsdError> {
    let mut warnings = Vec::new();
    for field in ["framesPerSecond", "timeCodesPerSecond"] {
        if let Ok(Some(v)) = stage.stage_metadata(field) {
            if let Some(x) = value::scalar(&v) {
                // USD's text parser rejects a non-positive framesPerSecond.
                if field == "framesPerSecond" && x <= 0.0 {
                    let field: &'static str = "framesPerSecond";
                    return Err(UsdError::InvalidMetadata { path: path.to_path_buf(), field, cause: format!("{x} is not a positive frame rate") });
                }
            }
        }
    }
    let up = stage.stage_metadata("upAxis").ok().flatten().as_ref().and_then(value::token);
    let z_up = match up.as_deref() {
        Some("Z") => true,
        None | Some("Y") => false,
        Some(other) => {
            warnings.push(format!("upAxis {other:?} is neither Y nor Z; treated as Y"));
            false
        }
    };
    let meters_per_unit = match stage.stage_metadata("metersPerUnit").ok().flatten().as_ref().and_then(value::scalar) {
        Some(m) if m.is_finite() && m > 0.0 => m,
        Some(m) => {
            warnings.push(format!("metersPerUnit {m} is not positive; 0.01 used"));
            0.01
        }
        None => 0.01,
    };
    if let Some(dp) = stage.default_prim() {
        let prim = stage.prim(format!("/{}", dp.as_str()).as_str());
        if !prim.is_valid().unwrap_or(false) {
            warnings.push(format!("defaultPrim {:?} names no root prim", dp.as_str()));
        }
    }
    Ok(StageUnits { meters_per_unit, z_up, warnings })
}

/// The first path in the stage's layers that is not made of USD identifiers, or `None`:
/// a prim or property spec's own path (prim names, `{set=selection}` variant
/// selections, a namespaced property name after the `.`), or a path a spec points at
/// (references, payloads, inherits, specializes, relationship targets, attribute
/// connections; relative `../` forms allowed). openusd's text reader accepts some such
/// paths (a quoted prim name holding a newline and a `}`, a reference target running
/// over NULs and parentheses to the next `>`) and its path operations then never end:
/// recursion until the stack overflows, or a parent walk that never reaches the root
/// (fuzz findings; docs/architecture.md § Hardening).
pub fn malformed_path(stage: &Stage) -> Option<String> {
    use openusd::sdf::{SpecType, Value};
    /// Fields whose values are paths that composition or our walk follows.
    const TARGET_FIELDS: [&str; 6] = ["references", "payload", "inheritPaths", "specializes", "targetPaths", "connectionPaths"];
    for id in stage.layer_identifiers() {
        let Some(layer) = stage.layer(&id) else { continue };
        let data = layer.data();
        for path in data.spec_paths() {
            let text = path.as_str();
            let well_formed = match data.spec_type(&path) {
                Some(SpecType::Prim) => is_prim_path(text),
                Some(SpecType::Attribute | SpecType::Relationship) => is_property_path(text),
                _ => true,
            };
            if !well_formed {
                return Some(format!("the spec path {text:?} in layer {id}"));
            }
            for field in TARGET_FIELDS {
                let Ok(Some(value)) = data.try_field(&path, field) else { continue };
                let mut targets: Vec<&str> = Vec::new();
                match value.as_ref() {
                    Value::PathListOp(list) => targets.extend(list_items(list).map(|p| p.as_str())),
                    Value::PathVec(paths) => targets.extend(paths.iter().map(|p| p.as_str())),
                    Value::ReferenceListOp(list) => targets.extend(list_items(list).map(|r| r.prim_path.as_str())),
                    Value::PayloadListOp(list) => targets.extend(list_items(list).map(|p| p.prim_path.as_str())),
                    _ => {}
                }
                if let Some(bad) = targets.into_iter().find(|t| !is_target_path(t)) {
                    return Some(format!("the {field} target {bad:?} of {text} in layer {id}"));
                }
            }
        }
    }
    None
}

/// Every item of a list op, deleted and reordered ones included: openusd composes
/// each bucket.
fn list_items<T: Default + Clone + PartialEq>(list: &openusd::sdf::ListOp<T>) -> impl Iterator<Item = &T> {
    list.explicit_items.iter().chain(&list.added_items).chain(&list.prepended_items).chain(&list.appended_items).chain(&list.deleted_items).chain(&list.ordered_items)
}

/// True for `/A/B{v=sel}C`: absolute, identifiers between `/`, variant selections of
/// identifier-like names.
fn is_prim_path(text: &str) -> bool {
    let identifier = |s: &str| {
        let mut chars = s.chars();
        matches!(chars.next(), Some(c) if c.is_alphabetic() || c == '_') && chars.all(|c| c.is_alphanumeric() || c == '_')
    };
    let selection = |s: &str| s.split_once('=').is_some_and(|(set, sel)| identifier(set) && sel.chars().all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '|' | '.')));
    let Some(mut rest) = text.strip_prefix('/') else { return false };
    while !rest.is_empty() {
        let end = rest.find(['/', '{']).unwrap_or(rest.len());
        if !identifier(&rest[..end]) {
            return false;
        }
        rest = &rest[end..];
        while let Some(inner) = rest.strip_prefix('{') {
            let Some(close) = inner.find('}') else { return false };
            if !selection(&inner[..close]) {
                return false;
            }
            rest = &inner[close + 1..];
        }
        if let Some(next) = rest.strip_prefix('/') {
            if next.is_empty() {
                return false;
            }
            rest = next;
        } else if !rest.is_empty() && !rest.starts_with('{') {
            // After a selection a child name attaches directly (`{v=s}C`).
            continue;
        }
    }
    true
}

/// True for `/A/B.name:space`: a prim path, a `.`, a namespaced property name.
fn is_property_path(text: &str) -> bool {
    text.rsplit_once('.').is_some_and(|(prim, name)| is_prim_path(prim) && super::value::is_property_name(name))
}

/// True for what a spec may point at: empty (a reference to another layer's default
/// prim), an absolute prim or property path, or one relative to the spec (`../B`, `C`,
/// `.prop`).
fn is_target_path(text: &str) -> bool {
    if text.is_empty() || is_prim_path(text) || is_property_path(text) {
        return true;
    }
    // Relative: `../` steps, then names below (`../B/C`), a property (`.p`, `../B.p`).
    let mut rest = text;
    while let Some(next) = rest.strip_prefix("../") {
        rest = next;
    }
    match rest {
        ".." => true,
        _ if rest.starts_with('.') => super::value::is_property_name(&rest[1..]),
        _ => {
            let absolute = format!("/{rest}");
            is_prim_path(&absolute) || is_property_path(&absolute)
        }
    }
}

/// The first cycle of inherit and specialize arcs authored in the stage's layers, as the
/// prim paths along it (`/W/b -> /W/c -> /W/c`), or `None`. A prim's composition needs
/// its arcs' targets and its parent's, so a cycle may run through namespace: an arc to
/// the prim's own descendant (`/A` specializes `/A/x`, whose parent is `/A`) or to an
/// ancestor is one too. openusd recurses through these while it composes and some never
/// end: a stack overflow no thread size stops. So a stage with one is refused before
/// anything is composed (fuzz findings; docs/architecture.md § Hardening). Layers loaded
/// later (references, payloads) are not seen here.
pub fn inherit_cycle(stage: &Stage) -> Option<String> {
    use std::collections::BTreeMap;
    use openusd::sdf::{Path as SdfPath, SpecType, Value};
    let mut arcs: BTreeMap<SdfPath, Vec<SdfPath>> = BTreeMap::new();
    for id in stage.layer_identifiers() {
        let Some(layer) = stage.layer(&id) else { continue };
        let data = layer.data();
        for path in data.spec_paths() {
            if data.spec_type(&path) != Some(SpecType::Prim) {
                continue;
            }
            for field in ["inheritPaths", "specializes"] {
                if let Ok(Some(value)) = data.try_field(&path, field) {
                    if let Value::PathListOp(list) = value.as_ref() {
                        let targets = arcs.entry(path.clone()).or_default();
                        targets.extend(list.flatten().iter().map(|t| path.make_absolute(t)));
                    }
                }
            }
        }
    }
    for (source, targets) in &arcs {
        if let Some(ancestor) = targets.iter().find(|t| source.has_prefix(t)) {
            return Some(format!("{} -> {} (itself or an ancestor)", source.as_str(), ancestor.as_str()));
        }
    }
    // What composing `node` needs: its arcs' targets and its parent.
    let needs = |node: &SdfPath| -> Vec<SdfPath> {
        let mut out = arcs.get(node).cloned().unwrap_or_default();
        out.extend(node.parent().filter(|p| !p.is_abs_root() && !p.as_str().is_empty()));
        out
    };
    // Iterative depth-first search: 1 = on the current path, 2 = done.
    let mut state: BTreeMap<SdfPath, u8> = BTreeMap::new();
    for start in arcs.keys() {
        if state.contains_key(start) {
            continue;
        }
        let mut stack: Vec<(SdfPath, Vec<SdfPath>, usize)> = vec![(start.clone(), needs(start), 0)];
        state.insert(start.clone(), 1);
        while let Some((node, successors, next)) = stack.last_mut() {
            let Some(target) = successors.get(*next).cloned() else {
                state.insert(node.clone(), 2);
                stack.pop();
                continue;
            };
            *next += 1;
            match state.get(&target) {
                Some(1) => {
                    let from = stack.iter().position(|(n, ..)| *n == target).unwrap_or(0);
                    let mut cycle: Vec<&str> = stack[from..].iter().map(|(n, ..)| n.as_str()).collect();
                    cycle.push(target.as_str());
                    return Some(cycle.join(" -> "));
                }
                Some(_) => {}
                None => {
                    state.insert(target.clone(), 1);
                    let successors = needs(&target);
                    stack.push((target, successors, 0));
                }
            }
        }
    }
    None
}

