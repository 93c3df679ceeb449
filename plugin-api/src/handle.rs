//! Handles: what C holds is an opaque pointer whose value is a registry key, never a
//! Rust address. Looking a key up in the registry is what makes a freed, foreign or
//! wrong-kind handle an error instead of undefined behaviour; keys are never reused.

use std::collections::HashMap;
use std::sync::{Arc, LazyLock, Mutex, MutexGuard};

use crate::error::{FfiError, FfiResult, GaitStatus};

/// What a handle refers to. Shared values are `Arc`s so a call can work on one without
/// holding the registry lock (8 threads planning tours on one runtime run in parallel).
#[derive(Clone)]
pub enum Object {
    Runtime(Arc<crate::runtime::RuntimeState>),
    Scene(Arc<gait_host::HostScene>),
    SceneBuilder(Arc<Mutex<crate::scene::SceneBuilder>>),
    Policy(Arc<gait_runtime::policy::Policy>),
    Tour(Arc<gait_runtime::plan::Tour>),
    Shots(Arc<Vec<gait_runtime::plan::Shot>>),
}

impl Object {
    fn kind(&self) -> &'static str {
        match self {
            Object::Runtime(_) => "runtime",
            Object::Scene(_) => "scene",
            Object::SceneBuilder(_) => "scene builder",
            Object::Policy(_) => "policy",
            Object::Tour(_) => "tour",
            Object::Shots(_) => "shot list",
        }
    }
}

struct Entry {
    /// The runtime that owns the object (its own key for a runtime).
    owner: u64,
    object: Object,
}

struct Registry {
    next: u64,
    entries: HashMap<u64, Entry>,
}

/// Keys start far from 0 and from small integers a caller might pass by mistake.
const FIRST_KEY: u64 = 0x6A17_0001;

static REGISTRY: LazyLock<Mutex<Registry>> = LazyLock::new(|| Mutex::new(Registry { next: FIRST_KEY, entries: HashMap::new() }));

fn registry() -> MutexGuard<'static, Registry> {
    // A panic while holding the lock cannot leave the map half-updated (every update is
    // one insert or remove), so a poisoned lock is safe to keep using.
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// Registers `object` owned by runtime `owner` (0: the object is a runtime and owns itself)
/// and returns its key.
pub fn insert(owner: u64, object: Object) -> u64 {
    let mut r = registry();
    let key = r.next;
    r.next += 1;
    let owner = if owner == 0 { key } else { owner };
    r.entries.insert(key, Entry { owner, object });
    key
}

fn invalid(kind: &str, key: u64) -> FfiError {
    FfiError::new(GaitStatus::InvalidHandle, format!("{kind} handle {key:#x} is not valid (freed, never created, or a handle of another kind)"))
}

/// The object behind `key` and its owner, if `key` is live and passes `pick`.
pub fn get<T>(key: u64, kind: &str, pick: impl FnOnce(&Object) -> Option<T>) -> FfiResult<(T, u64)> {
    let r = registry();
    let entry = r.entries.get(&key).ok_or_else(|| invalid(kind, key))?;
    match pick(&entry.object) {
        Some(v) => Ok((v, entry.owner)),
        None => Err(FfiError::new(GaitStatus::InvalidHandle, format!("handle {key:#x} is a {}, not a {kind}", entry.object.kind()))),
    }
}

/// Removes `key` if it is live and of the kind `pick` accepts.
pub fn remove(key: u64, kind: &str, pick: impl FnOnce(&Object) -> bool) -> FfiResult<Object> {
    let mut r = registry();
    let entry = r.entries.get(&key).ok_or_else(|| invalid(kind, key))?;
    if !pick(&entry.object) {
        return Err(FfiError::new(GaitStatus::InvalidHandle, format!("handle {key:#x} is a {}, not a {kind}", entry.object.kind())));
    }
    r.entries.remove(&key).map(|e| e.object).ok_or_else(|| invalid(kind, key))
}

/// Removes every object owned by runtime `owner`, the runtime included.
pub fn remove_owned_by(owner: u64) -> Vec<Object> {
    let mut r = registry();
    let keys: Vec<u64> = r.entries.iter().filter(|(_, e)| e.owner == owner).map(|(k, _)| *k).collect();
    keys.into_iter().filter_map(|k| r.entries.remove(&k)).map(|e| e.object).collect()
}

/// Number of live objects (for leak tests).
pub fn live_count() -> usize {
    registry().entries.len()
}

/// Converts a handle pointer to its key.
pub fn key<T>(ptr: *const T) -> u64 {
    ptr as usize as u64
}

/// Converts a key to the handle pointer C receives.
pub fn ptr<T>(key: u64) -> *mut T {
    key as usize as *mut T
}
