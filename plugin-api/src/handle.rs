//! Handles: what C holds is an opaque pointer whose value is a registry key, never a
//! Rust address. Looking a key up in the registry is what makes a freed, foreign or
//! wrong-kind handle an error instead of undefined behaviour; keys are never reused.
//!
//! Calls in flight (docs/architecture.md § Hardening): every call looks its handles up
//! through a [`Call`], which counts itself as in flight on each of them and on the
//! runtime that owns them until it returns. Freeing a handle marks it as being freed (new
//! lookups fail with `INVALID_HANDLE`), waits until no call is in flight on it, and only
//! then removes it; a call that was in flight creates nothing once a handle it used is
//! being freed ([`Call::insert`] returns `GAIT_STATUS_DESTROYED`). So a free never leaves
//! a handle behind that a concurrent call made after it began.

use std::collections::HashMap;
use std::sync::{Arc, Condvar, LazyLock, Mutex, MutexGuard};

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
    Follow(Arc<crate::follow::FollowState>),
    /// Owned by no runtime (its own owner).
    StyleModel(Arc<gait_runtime::imitate::StyleModel>),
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
            Object::Follow(_) => "follow shot",
            Object::StyleModel(_) => "style model",
        }
    }
}

struct Entry {
    /// The runtime that owns the object (its own key for a runtime).
    owner: u64,
    object: Object,
    /// Calls in flight on this handle; for a runtime, on it or anything it owns.
    busy: usize,
    /// A free has begun: new lookups fail, in-flight calls create nothing.
    closing: bool,
}

struct Registry {
    next: u64,
    entries: HashMap<u64, Entry>,
}

impl Registry {
    /// Whether `key` is gone or being freed, or its runtime is.
    fn closing(&self, key: u64) -> bool {
        match self.entries.get(&key) {
            None => true,
            Some(e) => e.closing || self.entries.get(&e.owner).is_none_or(|o| o.closing),
        }
    }
}

/// Keys start far from 0 and from small integers a caller might pass by mistake.
const FIRST_KEY: u64 = 0x6A17_0001;

static REGISTRY: LazyLock<Mutex<Registry>> = LazyLock::new(|| Mutex::new(Registry { next: FIRST_KEY, entries: HashMap::new() }));

/// Signalled whenever a call ends or a handle is removed (what frees wait on).
static CHANGED: Condvar = Condvar::new();

fn registry() -> MutexGuard<'static, Registry> {
    // A panic while holding the lock cannot leave the map half-updated (every update is
    // one insert, remove or counter change), so a poisoned lock is safe to keep using.
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

fn null(kind: &str) -> FfiError {
    FfiError::new(GaitStatus::NullPointer, format!("the {kind} handle is NULL"))
}

fn invalid(kind: &str, key: u64) -> FfiError {
    FfiError::new(GaitStatus::InvalidHandle, format!("{kind} handle {key:#x} is not valid (freed, never created, or a handle of another kind)"))
}

fn wrong_kind(kind: &str, key: u64, entry: &Entry) -> FfiError {
    FfiError::new(GaitStatus::InvalidHandle, format!("handle {key:#x} is a {}, not a {kind}", entry.object.kind()))
}

fn being_freed(kind: &str, key: u64) -> FfiError {
    FfiError::new(GaitStatus::InvalidHandle, format!("{kind} handle {key:#x} is being freed (it, or the runtime that owns it)"))
}

/// One C call's use of handles: what it looked up stays "in flight" until it is dropped.
pub struct Call {
    /// Keys whose `busy` this call raised (a handle and its runtime per lookup).
    used: Vec<u64>,
}

impl Call {
    /// A call that has looked nothing up yet.
    pub fn new() -> Self {
        Self { used: Vec::new() }
    }

    /// The object behind `key` and its owner, if `key` is live, not being freed, and
    /// passes `pick`; the call is in flight on it (and its runtime) from now on.
    pub fn get<T>(&mut self, key: u64, kind: &str, pick: impl FnOnce(&Object) -> Option<T>) -> FfiResult<(T, u64)> {
        if key == 0 {
            return Err(null(kind));
        }
        let mut r = registry();
        let entry = r.entries.get(&key).ok_or_else(|| invalid(kind, key))?;
        let value = pick(&entry.object).ok_or_else(|| wrong_kind(kind, key, entry))?;
        let owner = entry.owner;
        if r.closing(key) {
            return Err(being_freed(kind, key));
        }
        for k in if owner == key { vec![key] } else { vec![key, owner] } {
            if let Some(e) = r.entries.get_mut(&k) {
                e.busy += 1;
                self.used.push(k);
            }
        }
        Ok((value, owner))
    }

    /// Removes `key`, which this call looked up, from the registry now (a builder that
    /// `gait_scene_end` consumes): later lookups fail; calls already in flight on it keep
    /// their `Arc`. The call stays in flight on the owning runtime.
    pub fn take(&mut self, key: u64, kind: &str) -> FfiResult {
        let mut r = registry();
        if r.closing(key) {
            return Err(being_freed(kind, key));
        }
        r.entries.remove(&key);
        if let Some(i) = self.used.iter().position(|&k| k == key) {
            self.used.swap_remove(i);
        }
        drop(r);
        CHANGED.notify_all();
        Ok(())
    }

    /// Registers `object`, owned by runtime `owner` (0: the object owns itself: a runtime,
    /// or a style model, which belongs to no runtime), and returns its key; `GAIT_STATUS_DESTROYED` (and nothing registered)
    /// when a handle this call used, or `owner`, is being freed or gone.
    pub fn insert(&self, owner: u64, object: Object) -> FfiResult<u64> {
        let mut r = registry();
        if let Some(&k) = self.used.iter().chain((owner != 0).then_some(&owner)).find(|&&k| r.closing(k)) {
            let kind = r.entries.get(&k).map_or("handle", |e| e.object.kind());
            return Err(FfiError::new(GaitStatus::Destroyed, format!("the {kind} {k:#x} was freed while this call ran; its result was discarded")));
        }
        let key = r.next;
        r.next += 1;
        let owner = if owner == 0 { key } else { owner };
        r.entries.insert(key, Entry { owner, object, busy: 0, closing: false });
        Ok(key)
    }
}

impl Drop for Call {
    fn drop(&mut self) {
        if self.used.is_empty() {
            return;
        }
        let mut r = registry();
        for k in self.used.drain(..) {
            if let Some(e) = r.entries.get_mut(&k) {
                e.busy -= 1;
            }
        }
        drop(r);
        CHANGED.notify_all();
    }
}

/// Frees `key` if it is live, not already being freed, and of the kind `pick` accepts:
/// marks it as being freed, waits until no call is in flight on it (for a runtime: on it
/// or anything it owns), then removes it (a runtime with everything it owns) and returns
/// what was removed, to be dropped outside the lock.
pub fn free(key: u64, kind: &str, pick: impl FnOnce(&Object) -> bool) -> FfiResult<Vec<Object>> {
    if key == 0 {
        return Err(null(kind));
    }
    let mut r = registry();
    let entry = r.entries.get(&key).ok_or_else(|| invalid(kind, key))?;
    if !pick(&entry.object) {
        return Err(wrong_kind(kind, key, entry));
    }
    if r.closing(key) {
        return Err(being_freed(kind, key));
    }
    // A runtime (removed with everything it owns) or a style model (which owns nothing).
    let owns_itself = entry.owner == key;
    if let Some(e) = r.entries.get_mut(&key) {
        e.closing = true;
    }
    // Without a call in flight on it no new one can start (lookups see `closing`).
    let mut r = CHANGED.wait_while(r, |r| r.entries.get(&key).is_some_and(|e| e.busy > 0)).unwrap_or_else(|e| e.into_inner());
    let removed = if owns_itself {
        let keys: Vec<u64> = r.entries.iter().filter(|(_, e)| e.owner == key).map(|(k, _)| *k).collect();
        keys.into_iter().filter_map(|k| r.entries.remove(&k)).map(|e| e.object).collect()
    } else {
        // Gone already when its runtime was destroyed meanwhile: freed all the same.
        r.entries.remove(&key).map(|e| e.object).into_iter().collect()
    };
    drop(r);
    CHANGED.notify_all();
    Ok(removed)
}

/// Number of live objects (for leak tests).
pub fn live_count() -> usize {
    registry().entries.len()
}

/// Number of live objects owned by runtime `runtime`, the runtime included (for tests).
pub fn live_count_of(runtime: u64) -> usize {
    registry().entries.values().filter(|e| e.owner == runtime).count()
}

/// Calls in flight on `key` (for tests; 0 when it is not live).
pub fn busy(key: u64) -> usize {
    registry().entries.get(&key).map_or(0, |e| e.busy)
}

/// Converts a handle pointer to its key.
pub fn key<T>(ptr: *const T) -> u64 {
    ptr as usize as u64
}

/// Converts a key to the handle pointer C receives.
pub fn ptr<T>(key: u64) -> *mut T {
    key as usize as *mut T
}
