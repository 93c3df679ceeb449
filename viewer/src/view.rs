//! The 3-D view's renderer thread: the runtime's own renderer draws every view the
//! viewer shows (the same pixels as `gait render` at that pose and size), off the UI
//! thread, so the UI keeps its frame rate while a view renders on a software GPU. The
//! UI posts the view it wants; the thread renders only the latest request (older ones
//! are dropped) and sends the image back with the judge's verdict on that pose.

use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex};

use gait_host::HostScene;
use gait_runtime::collide::Invalid;
use gait_runtime::render::{depth_to_gray, ids_to_false_color, Outputs, RenderSettings};
use gait_runtime::{Pose5, Role, SceneRoles};

/// What the 3-D view shows in its pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Layer {
    /// The rendered color image.
    #[default]
    Color,
    /// Linear depth as gray (white near).
    Depth,
    /// Instance ids in false color.
    Ids,
    /// Geometry roles: structure blue-gray, subjects orange, nothing black.
    Roles,
}

impl Layer {
    /// Every layer, in menu order.
    pub const ALL: [Layer; 4] = [Layer::Color, Layer::Depth, Layer::Ids, Layer::Roles];

    /// Its name in menus and scripts.
    pub fn name(self) -> &'static str {
        match self {
            Layer::Color => "color",
            Layer::Depth => "depth",
            Layer::Ids => "ids",
            Layer::Roles => "roles",
        }
    }
}

/// A view the UI wants drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewRequest {
    /// Camera pose (meters, radians).
    pub pose: Pose5,
    /// Size in pixels.
    pub width: u32,
    /// Size in pixels.
    pub height: u32,
    /// Vertical field of view in radians.
    pub vertical_fov: f32,
    /// What the pixels show.
    pub layer: Layer,
    /// Also ask the judge about this pose.
    pub judge: bool,
}

/// The judge's verdict on a pose, at the scene's aesthetic size.
#[derive(Clone, Debug)]
pub struct Verdict {
    /// The composition score A in [0, 1].
    pub score: f32,
    /// Every term of the judge, by name.
    pub terms: serde_json::Value,
}

/// A rendered view.
pub struct ViewImage {
    /// What was asked.
    pub request: ViewRequest,
    /// RGB8, `width × height × 3` bytes.
    pub rgb: Vec<u8>,
    /// Whether the pose is a valid camera pose (inside the camera domain, outside
    /// geometry, at least the clearance away from it).
    pub validity: Result<(), Invalid>,
    /// The judge's verdict, when asked.
    pub verdict: Option<Result<Verdict, String>>,
}

struct Shared {
    latest: Mutex<(Option<ViewRequest>, bool)>,
    wake: Condvar,
}

/// The renderer thread of one scene; it stops when this is dropped.
pub struct ViewRenderer {
    shared: Arc<Shared>,
    done: Receiver<Result<ViewImage, String>>,
}

impl ViewRenderer {
    /// Starts the thread for `scene`; `on_done` is called (from the thread) after each
    /// view, to wake the UI.
    pub fn start(scene: Arc<HostScene>, on_done: impl Fn() + Send + 'static) -> Self {
        let shared = Arc::new(Shared { latest: Mutex::new((None, false)), wake: Condvar::new() });
        let (tx, done) = mpsc::channel();
        let thread_shared = shared.clone();
        std::thread::Builder::new()
            .name("gait-viewer-view".into())
            .spawn(move || {
                crate::worker::lower_this_threads_priority();
                serve(&scene, &thread_shared, &tx, &on_done)
            })
            .expect("the OS starts a thread");
        Self { shared, done }
    }

    /// Asks for `request`, replacing any request not yet started.
    pub fn request(&self, request: ViewRequest) {
        let mut latest = self.shared.latest.lock().unwrap_or_else(|e| e.into_inner());
        latest.0 = Some(request);
        self.shared.wake.notify_one();
    }

    /// The views finished since the last call, newest last.
    pub fn finished(&self) -> Vec<Result<ViewImage, String>> {
        self.done.try_iter().collect()
    }
}

impl Drop for ViewRenderer {
    fn drop(&mut self) {
        let mut latest = self.shared.latest.lock().unwrap_or_else(|e| e.into_inner());
        latest.1 = true;
        self.shared.wake.notify_one();
    }
}

fn serve(scene: &HostScene, shared: &Shared, tx: &Sender<Result<ViewImage, String>>, on_done: &dyn Fn()) {
    let roles = scene.scene().roles();
    loop {
        let request = {
            let mut latest = shared.latest.lock().unwrap_or_else(|e| e.into_inner());
            loop {
                if latest.1 {
                    return;
                }
                if let Some(r) = latest.0.take() {
                    break r;
                }
                latest = shared.wake.wait(latest).unwrap_or_else(|e| e.into_inner());
            }
        };
        if tx.send(render_view(scene, &roles, request)).is_err() {
            return;
        }
        on_done();
    }
}

/// Renders `request` with the runtime's renderer, as `gait render` would.
pub fn render_view(scene: &HostScene, roles: &SceneRoles, request: ViewRequest) -> Result<ViewImage, String> {
    let ViewRequest { pose, width, height, vertical_fov, layer, judge } = request;
    let outputs = match layer {
        Layer::Color => Outputs::COLOR,
        Layer::Depth => Outputs { color: false, depth: true, ids: false },
        Layer::Ids | Layer::Roles => Outputs { color: false, depth: false, ids: true },
    };
    let settings = RenderSettings { outputs, ..HostScene::view_settings(width, height, vertical_fov).map_err(|e| e.to_string())? };
    let views = scene.stage().renderer().render(&[pose], &settings).map_err(|e| gait_host::error_chain(&e))?;
    let rgb = match layer {
        Layer::Color => views.rgb,
        Layer::Depth => depth_to_gray(&views.depth, 0.0),
        Layer::Ids => ids_to_false_color(&views.ids),
        Layer::Roles => views.ids.iter().flat_map(|&id| role_color(id, roles)).collect(),
    };
    let validity = scene.stage().collision().check_point(pose.position);
    let verdict = judge.then(|| {
        scene
            .stage()
            .explain_poses(&[pose], scene.config().aesthetic_size)
            .map_err(|e| gait_host::error_chain(&e))
            .and_then(|mut v| v.pop().ok_or_else(|| "the judge returned nothing".to_string()))
            .map(|(score, terms)| Verdict { score, terms })
    });
    Ok(ViewImage { request, rgb, validity, verdict })
}

fn role_color(id: u32, roles: &SceneRoles) -> [u8; 3] {
    match (id, roles.role(id)) {
        (0, _) => [0, 0, 0],
        (_, Role::Structure) => [110, 125, 150],
        (_, Role::Subject) => [240, 150, 40],
    }
}
