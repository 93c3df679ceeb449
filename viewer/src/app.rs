//! The viewer's state and UI: one scene, the free camera, the last tour and shots, the
//! exclusions, and the panels that show and steer them. Every request goes through the
//! host layer (`gait_host`), as in the CLI, the C ABI and Python; the viewer only
//! translates clicks into `TourSpec`s and `ShotSpec`s (docs/architecture.md § Viewer).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use egui::{Color32, ColorImage, Pos2, Rect, Sense, Stroke, TextureHandle, TextureOptions, Vec2 as EVec2};
use gait_host::export::TourExportOptions;
use gait_host::prelude::*;
use gait_runtime::export::{exclusion_ring_m, floor_plan, MapOptions, MapProjection};
use gait_runtime::render::{Outputs, RenderSettings};

use crate::camera::{degrees, CameraMode, FlyKeys, FreeCamera};
use crate::overlay::{box_edges, draw_path, path_color, MapView, ViewProjection};
use crate::script::{Command, PlannerChoice, Step, TourSettings};
use crate::view::{Layer, Verdict, ViewImage, ViewRenderer, ViewRequest};
use crate::worker::Job;

/// The 3-D view's vertical field of view (the runtime's default camera, 60°).
pub const VIEW_FOV: f32 = std::f32::consts::FRAC_PI_3;
/// Side in pixels of keyframe and shot thumbnails.
const THUMB_SIZE: u32 = 96;
/// Frames a screenshot waits after the view is current, so the layout has settled.
const SETTLE_FRAMES: u32 = 2;

type Wake = Arc<dyn Fn() + Send + Sync>;

/// A scene ready to use.
struct Loaded {
    host: Arc<HostScene>,
    spec: String,
    views: ViewRenderer,
    map: (TextureHandle, MapProjection),
}

/// A planned tour with its thumbnails.
struct TourView {
    planned: HostTour,
    thumbs: Vec<TextureHandle>,
}

/// A scene the worker loaded: the host scene, its spec, its floor plan and the plan's
/// projection.
type LoadedScene = (Arc<HostScene>, String, ColorImage, MapProjection);

/// What a finished job hands back.
enum Answer {
    Loaded(Result<LoadedScene, String>),
    Tour(Result<Box<(HostTour, Vec<ColorImage>)>, String>),
    Shots(Result<(Vec<Shot>, Vec<ColorImage>), String>),
    Exported(Result<String, String>),
}

/// Tour playback.
struct Playback {
    t: f32,
    playing: bool,
    looping: bool,
    speed: f32,
}

/// A screenshot the script asked for.
struct PendingShot {
    path: PathBuf,
    settle: u32,
    requested: bool,
    image: Option<std::sync::mpsc::Receiver<Arc<ColorImage>>>,
}

/// One frame as the window measured it.
#[derive(Clone, Copy, Debug)]
pub struct FrameTime {
    /// Milliseconds of UI code (egui's pass and tessellation).
    pub ui_ms: f32,
    /// Milliseconds painting the window (egui-wgpu: upload, draw, present).
    pub paint_ms: f32,
    /// Milliseconds since the previous frame began.
    pub interval_ms: f32,
    /// A job (loading, planning, exporting) was running.
    pub job_running: bool,
}

/// Frame times the window measured.
#[derive(Default)]
pub struct FrameStats {
    /// Every frame so far.
    pub frames: Vec<FrameTime>,
}

/// The file dialog (open a scene, or pick an export folder).
struct FileDialog {
    dir: PathBuf,
    path: String,
    purpose: DialogPurpose,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum DialogPurpose {
    Open,
    ExportTour,
    ExportShots,
}

/// The viewer.
pub struct App {
    wake: Wake,
    scene: Option<Loaded>,
    job: Option<Job<Answer>>,
    errors: Vec<String>,
    status: String,
    camera: FreeCamera,
    settings: TourSettings,
    shot_k: usize,
    shot_seed: u64,
    tour: Option<TourView>,
    shots: Vec<(Shot, TextureHandle)>,
    playback: Playback,
    through_tour_camera: bool,
    show_map: bool,
    show_overlays: bool,
    show_judge: bool,
    layer: Layer,
    exclusion_radius: f32,
    view_texture: Option<TextureHandle>,
    shown: Option<ViewImage>,
    requested: Option<ViewRequest>,
    view_rect_px: Option<[u32; 4]>,
    map_rect_px: Option<[u32; 4]>,
    script: Vec<Step>,
    script_next: usize,
    sleep_until: Option<Instant>,
    screenshot: Option<PendingShot>,
    dialog: Option<FileDialog>,
    dragging_exclusion: Option<usize>,
    /// Frame times, filled by the window.
    pub stats: FrameStats,
    /// Set when the app wants to close, with the exit code.
    pub quit: Option<i32>,
    pixels_per_point: f32,
}

impl App {
    /// A viewer with no scene; `wake` repaints the window from another thread.
    pub fn new(wake: Wake, script: Vec<Step>) -> Self {
        Self {
            wake,
            scene: None,
            job: None,
            errors: Vec::new(),
            status: "open a scene: File ▸ Open, or drop a file on the window".into(),
            camera: FreeCamera::new(Pose5::new(glam::Vec3::new(0.0, 1.5, 3.0), 0.0, 0.0)),
            settings: TourSettings::default(),
            shot_k: ShotSpec::default().k,
            shot_seed: ShotSpec::default().seed,
            tour: None,
            shots: Vec::new(),
            playback: Playback { t: 0.0, playing: false, looping: true, speed: 1.0 },
            through_tour_camera: true,
            show_map: true,
            show_overlays: true,
            show_judge: true,
            layer: Layer::Color,
            exclusion_radius: gait_runtime::plan::ExclusionSession::DEFAULT_REMEMBER_RADIUS,
            view_texture: None,
            shown: None,
            requested: None,
            view_rect_px: None,
            map_rect_px: None,
            script,
            script_next: 0,
            sleep_until: None,
            screenshot: None,
            dialog: None,
            dragging_exclusion: None,
            stats: FrameStats::default(),
            quit: None,
            pixels_per_point: 1.0,
        }
    }

    /// When the window should draw the next frame without input: at once while playing
    /// or running a script, every 100 ms while a job runs (its progress bar; planning
    /// keeps the cores), else only on input (`None`).
    pub fn next_repaint(&self) -> Option<std::time::Duration> {
        if self.playback.playing || self.script_next < self.script.len() || self.screenshot.is_some() {
            Some(std::time::Duration::ZERO)
        } else if self.job.is_some() {
            Some(std::time::Duration::from_millis(100))
        } else {
            None
        }
    }

    /// Whether a job runs (the frame statistics keep these frames apart).
    pub fn busy(&self) -> bool {
        self.job.is_some()
    }

    /// The screenshot to capture in this frame's paint, if one is due: the window passes
    /// the returned sender's image back through [`App::deliver_screenshot`].
    pub fn take_capture_request(&mut self) -> Option<std::sync::mpsc::Sender<Arc<ColorImage>>> {
        let shot = self.screenshot.as_mut()?;
        if shot.settle > 0 || shot.requested {
            return None;
        }
        shot.requested = true;
        let (tx, rx) = std::sync::mpsc::channel();
        shot.image = Some(rx);
        Some(tx)
    }

    fn error(&mut self, message: String) {
        self.status = format!("error: {message}");
        eprintln!("gait-viewer: {message}");
        self.errors.push(message);
    }

    // ---- requests -------------------------------------------------------------

    /// Starts loading `spec` (a path or `builtin:NAME`) in the background.
    pub fn open(&mut self, spec: String) {
        if let Some(job) = &self.job {
            job.cancel();
        }
        self.status = format!("loading {spec}");
        let wake = self.wake.clone();
        self.job = Some(Job::spawn(format!("loading {spec}"), move || wake(), move |_| {
            Answer::Loaded(HostScene::load(&spec, &SceneOptions::default()).map_err(|e| gait_host::error_chain(&e)).map(|host| {
                let (plan, projection) = floor_plan(host.scene(), &host.stage().domain(), &MapOptions::default());
                let image = ColorImage::from_rgb([plan.width() as usize, plan.height() as usize], plan.as_raw());
                (Arc::new(host), spec, image, projection)
            }))
        }));
    }

    fn plan_tour(&mut self) {
        let Some(loaded) = &self.scene else { return self.error("no scene is open".into()) };
        let s = self.settings.clone();
        let policy = match (s.planner, &s.policy_file) {
            (PlannerChoice::Policy, Some(file)) => match gait_runtime::Policy::open(file) {
                Ok(p) => PolicyChoice::Policy(Arc::new(p)),
                Err(e) => return self.error(format!("policy {}: {}", file.display(), gait_host::error_chain(&e))),
            },
            (PlannerChoice::Default | PlannerChoice::Policy, _) => PolicyChoice::Auto,
            (PlannerChoice::Greedy | PlannerChoice::Sequence, _) => PolicyChoice::Planner,
        };
        let base = loaded.host.default_tour_spec();
        let spec = TourSpec {
            seed: s.seed,
            policy,
            planner: if s.planner == PlannerChoice::Sequence { PlannerMode::Sequence } else { PlannerMode::Greedy },
            popsize: s.popsize.unwrap_or(base.popsize),
            generations: s.generations.unwrap_or(base.generations),
            time_budget_s: s.budget_s,
            start: s.start_at_camera.then_some(self.camera.pose),
            ..base
        };
        let host = loaded.host.clone();
        let wake = self.wake.clone();
        let must_be_policy = s.planner == PlannerChoice::Policy && s.policy_file.is_none();
        self.status = format!("planning a tour (seed {}, {})", s.seed, s.planner.name());
        self.job = Some(Job::spawn("planning a tour", move || wake(), move |control| {
            Answer::Tour((|| {
                if must_be_policy && host.resolve_policy(&PolicyChoice::Auto).map_err(|e| gait_host::error_chain(&e))?.is_none() {
                    return Err(format!("no policy fits {} (detected as {:?}); pick a CMA-ES planner", host.source(), host.kind()));
                }
                let planned = host.tour_with_progress(&spec, &mut |p| control.report(p.done, p.total)).map_err(|e| gait_host::error_chain(&e))?;
                let thumbs = thumbnails(&host, &planned.tour.keyframe_poses())?;
                Ok(Box::new((planned, thumbs)))
            })())
        }));
    }

    fn plan_shots(&mut self) {
        let Some(loaded) = &self.scene else { return self.error("no scene is open".into()) };
        let spec = ShotSpec { k: self.shot_k, seed: self.shot_seed, ..ShotSpec::default() };
        let host = loaded.host.clone();
        let wake = self.wake.clone();
        self.status = format!("finding the {} best shots", spec.k);
        self.job = Some(Job::spawn("finding shots", move || wake(), move |_| {
            Answer::Shots((|| {
                let shots = host.shots(&spec).map_err(|e| gait_host::error_chain(&e))?;
                let poses: Vec<Pose5> = shots.iter().map(|s| s.pose).collect();
                Ok((shots, thumbnails(&host, &poses)?))
            })())
        }));
    }

    fn export(&mut self, dir: PathBuf, what: DialogPurpose) {
        let Some(loaded) = &self.scene else { return self.error("no scene is open".into()) };
        let host = loaded.host.clone();
        let wake = self.wake.clone();
        match what {
            DialogPurpose::ExportTour => {
                let Some(tour) = &self.tour else { return self.error("no tour to export: plan one first".into()) };
                let (tour, config) = (tour.planned.tour.clone(), tour.planned.config.clone());
                self.status = format!("exporting the tour to {}", dir.display());
                self.job = Some(Job::spawn("exporting the tour", move || wake(), move |control| {
                    let options = TourExportOptions::default();
                    Answer::Exported(
                        gait_host::export::write_tour(&dir, &host, &tour, &config, &options, &mut |done, total| {
                            let _ = control.report(done as u64, total as u64);
                        })
                        .map(|e| format!("wrote {} files to {}", e.written.len(), dir.display()))
                        .map_err(|e| gait_host::error_chain(&e)),
                    )
                }));
            }
            DialogPurpose::ExportShots => {
                if self.shots.is_empty() {
                    return self.error("no shots to export: find some first".into());
                }
                let shots: Vec<Shot> = self.shots.iter().map(|(s, _)| *s).collect();
                self.status = format!("exporting the shots to {}", dir.display());
                self.job = Some(Job::spawn("exporting the shots", move || wake(), move |_| {
                    let report = gait_host::export::shots_report(&host, ShotSpec::default().min_separation, &shots, &[]);
                    Answer::Exported(
                        gait_host::export::write_shots(&dir, &host, host.config().aesthetic_size, &report, &shots, false)
                            .map(|w| format!("wrote {} files to {}", w.len(), dir.display()))
                            .map_err(|e| gait_host::error_chain(&e)),
                    )
                }));
            }
            DialogPurpose::Open => {}
        }
    }

    fn add_exclusion(&mut self, pose: Pose5, radius: f32) {
        let Some(loaded) = &self.scene else { return self.error("no scene is open".into()) };
        if let Err(e) = loaded.host.add_exclusion(pose.to_array(), radius) {
            self.error(e.to_string());
        }
    }

    fn exclusions(&self) -> Vec<gait_runtime::plan::ActiveExclusion> {
        self.scene.as_ref().map(|l| l.host.exclusions().list().to_vec()).unwrap_or_default()
    }

    // ---- per frame ------------------------------------------------------------

    fn poll_job(&mut self, ctx: &egui::Context) {
        let Some(answer) = self.job.as_ref().and_then(Job::poll) else { return };
        let label = self.job.take().map(|j| { let seconds = j.seconds(); (j.label, seconds) }).unwrap_or_default();
        match answer {
            Answer::Loaded(Ok((host, spec, map, projection))) => {
                let wake = self.wake.clone();
                let views = ViewRenderer::start(host.clone(), move || wake());
                let start = host.scene().start_poses.first().copied().unwrap_or_else(|| Pose5::new(host.stage().domain().bounds().center(), 0.0, 0.0));
                self.camera = FreeCamera::new(start);
                if host.kind() == SceneKind::Object {
                    self.camera.mode = CameraMode::Orbit;
                    self.camera.orbit_distance = (host.stage().domain().bounds().center() - start.position).length().max(0.1);
                }
                self.status = format!("opened {spec} ({:?}, {:.1} s)", host.kind(), label.1);
                self.scene = Some(Loaded { host, spec, views, map: (ctx.load_texture("map", map, TextureOptions::LINEAR), projection) });
                self.tour = None;
                self.shots.clear();
                self.shown = None;
                self.requested = None;
                self.through_tour_camera = false;
            }
            Answer::Tour(Ok(answer)) => {
                let (planned, thumbs) = *answer;
                self.status = format!("tour: return {:.2}, {} keyframes, planned in {:.1} s{}", planned.tour.total_return, planned.tour.keyframes.len(), label.1, planned.policy.as_ref().map(|p| format!(" by {p}")).unwrap_or_default());
                let thumbs = thumbs.into_iter().enumerate().map(|(i, img)| ctx.load_texture(format!("keyframe {i}"), img, TextureOptions::LINEAR)).collect();
                self.tour = Some(TourView { planned, thumbs });
                self.playback.t = 0.0;
                self.through_tour_camera = true;
            }
            Answer::Shots(Ok((shots, thumbs))) => {
                self.status = format!("{} shots in {:.1} s", shots.len(), label.1);
                self.shots = shots.into_iter().zip(thumbs).enumerate().map(|(i, (s, img))| (s, ctx.load_texture(format!("shot {i}"), img, TextureOptions::LINEAR))).collect();
            }
            Answer::Exported(Ok(message)) => self.status = message,
            // The host's message already names the scene and the cause.
            Answer::Loaded(Err(e)) => self.error(e),
            Answer::Tour(Err(e)) | Answer::Shots(Err(e)) | Answer::Exported(Err(e)) => self.error(format!("{}: {e}", label.0)),
        }
    }

    fn poll_views(&mut self, ctx: &egui::Context) {
        let Some(loaded) = &self.scene else { return };
        for finished in loaded.views.finished() {
            match finished {
                Ok(view) => {
                    let r = view.request;
                    let image = ColorImage::from_rgb([r.width as usize, r.height as usize], &view.rgb);
                    match &mut self.view_texture {
                        Some(t) => t.set(image, TextureOptions::NEAREST),
                        None => self.view_texture = Some(ctx.load_texture("3-D view", image, TextureOptions::NEAREST)),
                    }
                    self.shown = Some(view);
                }
                Err(e) => self.error(format!("render: {e}")),
            }
        }
    }

    /// The pose the 3-D view shows now.
    fn view_pose(&self) -> Pose5 {
        match &self.tour {
            Some(t) if self.through_tour_camera => t.planned.tour.sample(self.playback.t),
            _ => self.camera.pose,
        }
    }

    fn advance_playback(&mut self, dt: f32) {
        let Some(t) = &self.tour else { return };
        if !self.playback.playing {
            return;
        }
        let duration = t.planned.tour.duration_s;
        self.playback.t += dt * self.playback.speed;
        if self.playback.t > duration {
            if self.playback.looping {
                self.playback.t %= duration.max(1e-3);
            } else {
                self.playback.t = duration;
                self.playback.playing = false;
            }
        }
    }

    /// Runs script commands until one has to wait.
    fn run_script(&mut self) {
        while let Some(step) = self.script.get(self.script_next).cloned() {
            if self.screenshot.is_some() || self.sleep_until.is_some_and(|t| Instant::now() < t) {
                return;
            }
            self.sleep_until = None;
            if step.command.waits_for_jobs() && self.job.is_some() {
                return;
            }
            self.script_next += 1;
            if let Err(e) = self.execute(step.command) {
                self.error(format!("{}: {e}", step.at));
            }
        }
    }

    fn execute(&mut self, command: Command) -> Result<(), String> {
        let need_tour = |app: &Self| if app.tour.is_some() { Ok(()) } else { Err("no tour yet".to_string()) };
        match command {
            Command::Open(spec) => self.open(spec),
            Command::Tour(s) => {
                self.settings = s;
                self.plan_tour();
            }
            Command::Shots { k, seed } => {
                (self.shot_k, self.shot_seed) = (k, seed);
                self.plan_shots();
            }
            Command::Wait => {}
            Command::Seek(t) => {
                need_tour(self)?;
                self.playback.t = t.clamp(0.0, self.tour.as_ref().map_or(0.0, |t| t.planned.tour.duration_s));
                self.playback.playing = false;
            }
            Command::Play(on) => self.playback.playing = on,
            Command::Loop(on) => self.playback.looping = on,
            Command::Speed(s) => self.playback.speed = s.clamp(0.05, 8.0),
            Command::ThroughTourCamera(on) => self.through_tour_camera = on,
            Command::Camera(pose) => {
                self.camera.pose = pose;
                self.through_tour_camera = false;
            }
            Command::Map(on) => self.show_map = on,
            Command::Overlays(on) => self.show_overlays = on,
            Command::Judge(on) => self.show_judge = on,
            Command::Layer(l) => self.layer = l,
            Command::Exclude { pose, radius } => self.add_exclusion(pose.unwrap_or(self.view_pose()), radius),
            Command::ClearExclusions => {
                if let Some(l) = &self.scene {
                    l.host.exclusions().clear();
                }
            }
            Command::Screenshot(path) => self.screenshot = Some(PendingShot { path, settle: SETTLE_FRAMES, requested: false, image: None }),
            Command::ExportTour(dir) => self.export(dir, DialogPurpose::ExportTour),
            Command::ExportShots(dir) => self.export(dir, DialogPurpose::ExportShots),
            Command::Stats(path) => write_json(&path, &self.frame_report())?,
            Command::Sleep(s) => self.sleep_until = Some(Instant::now() + std::time::Duration::from_secs_f32(s)),
            Command::Quit(code) => self.quit = Some(code),
        }
        Ok(())
    }

    /// Frame-time statistics, all frames and those while a job ran.
    fn frame_report(&self) -> serde_json::Value {
        let summary = |frames: Vec<&FrameTime>| {
            let mut ui: Vec<f32> = frames.iter().map(|f| f.ui_ms).collect();
            let mut paint: Vec<f32> = frames.iter().map(|f| f.paint_ms).collect();
            let mut interval: Vec<f32> = frames.iter().skip(1).map(|f| f.interval_ms).collect();
            serde_json::json!({ "frames": frames.len(), "ui_ms": percentiles(&mut ui), "paint_ms": percentiles(&mut paint), "interval_ms": percentiles(&mut interval) })
        };
        serde_json::json!({
            "all": summary(self.stats.frames.iter().collect()),
            "while_a_job_ran": summary(self.stats.frames.iter().filter(|f| f.job_running).collect()),
            "pixels_per_point": self.pixels_per_point,
            "view_rect_px": self.view_rect_px,
        })
    }

    /// Saves a screenshot whose pixels arrived, with its description beside it.
    fn finish_screenshot(&mut self) {
        let Some(shot) = &self.screenshot else { return };
        let Some(image) = shot.image.as_ref().and_then(|rx| rx.try_recv().ok()) else { return };
        let path = shot.path.clone();
        self.screenshot = None;
        let [w, h] = image.resolution();
        let rgb: Vec<u8> = image.pixels().iter().flat_map(|c| [c.r(), c.g(), c.b()]).collect();
        let saved = image::RgbImage::from_raw(w as u32, h as u32, rgb).ok_or_else(|| "short screenshot".to_string()).and_then(|img| gait_runtime::export::write_png(&path, &img).map_err(|e| e.to_string()));
        if let Err(e) = saved {
            return self.error(format!("screenshot {}: {e}", path.display()));
        }
        let pose = self.shown.as_ref().map(|v| degrees(v.request.pose));
        let description = serde_json::json!({
            "window_px": [w, h],
            "view_rect_px": self.view_rect_px,
            "view_pose_m_deg": pose,
            "view_pose_m_rad": self.shown.as_ref().map(|v| v.request.pose.to_array()),
            "map_rect_px": if self.show_map { self.map_rect_px } else { None },
            "vertical_fov_deg": VIEW_FOV.to_degrees(),
            "layer": self.layer.name(),
            "t_s": self.playback.t,
            "through_tour_camera": self.through_tour_camera && self.tour.is_some(),
            "scene": self.scene.as_ref().map(|l| l.spec.clone()),
            "tour_keyframes": self.tour.as_ref().map(|t| t.planned.tour.keyframes.len()),
            "map_visible": self.show_map && self.scene.is_some(),
            "errors": self.errors,
            "status": self.status,
        });
        let mut sidecar = path.clone().into_os_string();
        sidecar.push(".json");
        if let Err(e) = write_json(Path::new(&sidecar), &description) {
            self.error(e);
        }
    }

    /// One frame: input, jobs, script, and every panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, dt: f32) {
        let ctx = ui.ctx().clone();
        self.pixels_per_point = ctx.pixels_per_point();
        self.poll_job(&ctx);
        self.poll_views(&ctx);
        self.finish_screenshot();
        self.run_script();
        self.advance_playback(dt);
        for file in ctx.input(|i| i.raw.dropped_files.clone()) {
            self.open(file.path().display().to_string());
        }

        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        if self.tour.is_some() || !self.shots.is_empty() {
            egui::Panel::bottom("timeline").resizable(false).show(ui, |ui| self.timeline(ui));
        }
        egui::Panel::left("controls").default_size(290.0).resizable(false).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
        });
        if self.show_map && self.scene.is_some() {
            egui::Panel::right("map").default_size(340.0).resizable(false).show(ui, |ui| self.map(ui));
        }
        egui::CentralPanel::default().frame(egui::Frame::NONE.fill(Color32::from_gray(24))).show(ui, |ui| self.view(ui, dt));
        self.file_dialog(&ctx);
        if let Some(shot) = &mut self.screenshot {
            // Count settle frames only once the view shows what was last asked for.
            let current = self.requested.is_some_and(|r| self.shown.as_ref().is_some_and(|s| s.request == r));
            if (current || self.scene.is_none()) && shot.settle > 0 {
                shot.settle -= 1;
            }
        }
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open…").clicked() {
                    self.dialog = Some(FileDialog::new(DialogPurpose::Open));
                }
                ui.add_enabled_ui(self.tour.is_some(), |ui| {
                    if ui.button("Export tour…").clicked() {
                        self.dialog = Some(FileDialog::new(DialogPurpose::ExportTour));
                    }
                });
                ui.add_enabled_ui(!self.shots.is_empty(), |ui| {
                    if ui.button("Export shots…").clicked() {
                        self.dialog = Some(FileDialog::new(DialogPurpose::ExportShots));
                    }
                });
                if ui.button("Quit").clicked() {
                    self.quit = Some(0);
                }
            });
            ui.menu_button("View", |ui| {
                ui.checkbox(&mut self.show_map, "Map");
                ui.checkbox(&mut self.show_overlays, "Overlays (domain, path, exclusions)");
                ui.checkbox(&mut self.show_judge, "Judge");
                ui.separator();
                for l in Layer::ALL {
                    ui.radio_value(&mut self.layer, l, l.name());
                }
            });
            ui.menu_button("Camera", |ui| {
                ui.radio_value(&mut self.camera.mode, CameraMode::Fly, "Fly (WASD, Q/E, drag to look)");
                ui.radio_value(&mut self.camera.mode, CameraMode::Orbit, "Orbit (drag to turn, wheel to zoom)");
                ui.separator();
                ui.add_enabled_ui(self.tour.is_some(), |ui| {
                    ui.radio_value(&mut self.through_tour_camera, true, "Look through the tour camera");
                    ui.radio_value(&mut self.through_tour_camera, false, "Watch it from outside");
                });
            });
        });
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            if let Some(job) = &self.job {
                ui.spinner();
                let bar = egui::ProgressBar::new(job.fraction().unwrap_or(0.0)).desired_width(220.0).text(format!("{} {:.1} s", job.label, job.seconds()));
                ui.add(bar);
                if ui.button("Cancel").clicked() {
                    job.cancel();
                }
            }
            let color = if self.status.starts_with("error") { Color32::from_rgb(255, 110, 100) } else { ui.visuals().text_color() };
            ui.colored_label(color, &self.status);
        });
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        if !self.errors.is_empty() {
            egui::Frame::new().fill(Color32::from_rgb(90, 20, 20)).inner_margin(6.0).show(ui, |ui| {
                ui.colored_label(Color32::from_rgb(255, 200, 190), self.errors.last().map(String::as_str).unwrap_or(""));
                if ui.small_button("dismiss").clicked() {
                    self.errors.clear();
                }
            });
        }
        let Some(loaded) = &self.scene else {
            ui.label("No scene. File ▸ Open, or drop a .gltf/.glb/.usd file here.");
            return;
        };
        let host = loaded.host.clone();
        ui.heading("Scene");
        ui.label(format!("{} ({:?})", loaded.spec, host.kind()));
        let domain = host.stage().domain();
        let b = domain.bounds();
        ui.label(format!("camera domain {}: x {:.1}…{:.1}, y {:.1}…{:.1}, z {:.1}…{:.1} m", if matches!(domain, gait_runtime::CameraDomain::Orbit(_)) { "orbit" } else { "box" }, b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z));

        ui.separator();
        ui.heading("Camera");
        let [x, y, z, yaw, pitch] = degrees(self.view_pose());
        ui.monospace(format!("x {x:.2} y {y:.2} z {z:.2} m\nyaw {yaw:.1}° pitch {pitch:.1}°"));
        match self.shown.as_ref().map(|v| v.validity) {
            Some(Ok(())) => ui.colored_label(Color32::from_rgb(120, 200, 120), "valid camera pose"),
            Some(Err(why)) => ui.colored_label(Color32::from_rgb(255, 110, 100), format!("invalid pose: {why:?}")),
            None => ui.label(""),
        };
        ui.horizontal(|ui| {
            ui.radio_value(&mut self.camera.mode, CameraMode::Fly, "fly");
            ui.radio_value(&mut self.camera.mode, CameraMode::Orbit, "orbit");
            ui.label(format!("{:.2} m/s", self.camera.speed));
        });

        ui.separator();
        ui.heading("Tour");
        egui::Grid::new("tour").num_columns(2).show(ui, |ui| {
            ui.label("planner");
            egui::ComboBox::from_id_salt("planner").selected_text(self.settings.planner.name()).show_ui(ui, |ui| {
                for p in PlannerChoice::ALL {
                    ui.selectable_value(&mut self.settings.planner, p, p.name());
                }
            });
            ui.end_row();
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut self.settings.seed));
            ui.end_row();
            // Shown at the open scene's default until the user changes them.
            let base = self.scene.as_ref().map_or_else(TourSpec::default, |l| l.host.default_tour_spec());
            ui.label("popsize");
            let mut popsize = self.settings.popsize.unwrap_or(base.popsize);
            if ui.add(egui::DragValue::new(&mut popsize).range(2..=TourSpec::MAX_POPSIZE)).changed() {
                self.settings.popsize = Some(popsize);
            }
            ui.end_row();
            ui.label("generations");
            let mut generations = self.settings.generations.unwrap_or(base.generations);
            if ui.add(egui::DragValue::new(&mut generations).range(1..=TourSpec::MAX_GENERATIONS)).changed() {
                self.settings.generations = Some(generations);
            }
            ui.end_row();
        });
        if self.settings.planner == PlannerChoice::Policy {
            ui.horizontal(|ui| {
                ui.label("policy file");
                let mut text = self.settings.policy_file.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
                if ui.add(egui::TextEdit::singleline(&mut text).hint_text("built-in, or a folder / .onnx").desired_width(160.0)).changed() {
                    self.settings.policy_file = (!text.trim().is_empty()).then(|| PathBuf::from(text.trim()));
                }
            });
        }
        ui.checkbox(&mut self.settings.start_at_camera, "start at the current camera");
        ui.add_enabled_ui(self.job.is_none(), |ui| {
            if ui.button("Plan tour").clicked() {
                self.plan_tour();
            }
        });

        ui.separator();
        ui.heading("Shots");
        ui.horizontal(|ui| {
            ui.label("k");
            ui.add(egui::DragValue::new(&mut self.shot_k).range(1..=gait_host::MAX_SHOTS));
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut self.shot_seed));
            ui.add_enabled_ui(self.job.is_none(), |ui| {
                if ui.button("Find shots").clicked() {
                    self.plan_shots();
                }
            });
        });

        ui.separator();
        ui.heading("Exclusions");
        ui.label("Tours and shots keep away from these (click the map to add one).");
        ui.horizontal(|ui| {
            ui.label("radius");
            ui.add(egui::Slider::new(&mut self.exclusion_radius, 0.05..=HostScene::MAX_EXCLUSION_RADIUS));
        });
        ui.horizontal(|ui| {
            if ui.button("Add at camera").clicked() {
                self.add_exclusion(self.view_pose(), self.exclusion_radius);
            }
            if ui.button("Clear").clicked() {
                host.exclusions().clear();
            }
        });
        for e in self.exclusions() {
            ui.horizontal(|ui| {
                let [x, _, z, ..] = e.pose.to_array();
                let mut radius = e.radius;
                ui.label(format!("#{} at ({x:.1}, {z:.1})", e.id.0));
                if ui.add(egui::DragValue::new(&mut radius).speed(0.01).range(0.05..=HostScene::MAX_EXCLUSION_RADIUS)).changed() {
                    let mut session = host.exclusions();
                    let _ = session.remove(e.id);
                    let _ = session.add(e.pose, radius);
                }
                if ui.small_button("remove").clicked() {
                    let _ = host.exclusions().remove(e.id);
                }
            });
        }

        if self.show_judge {
            ui.separator();
            ui.heading("Judge");
            match self.shown.as_ref().and_then(|v| v.verdict.as_ref()) {
                Some(Ok(Verdict { score, terms })) => {
                    ui.label(format!("A = {score:.3}"));
                    egui::Grid::new("terms").num_columns(2).striped(true).show(ui, |ui| {
                        for (name, value) in flatten_terms(terms) {
                            ui.monospace(name);
                            ui.monospace(value);
                            ui.end_row();
                        }
                    });
                }
                Some(Err(e)) => {
                    ui.colored_label(Color32::from_rgb(255, 110, 100), e);
                }
                None => {
                    ui.label("…");
                }
            }
        }
    }

    fn timeline(&mut self, ui: &mut egui::Ui) {
        if let Some(tour) = &self.tour {
            let t = &tour.planned.tour;
            ui.horizontal(|ui| {
                if ui.button(if self.playback.playing { "Pause" } else { "Play" }).clicked() {
                    self.playback.playing = !self.playback.playing;
                    self.through_tour_camera = true;
                }
                ui.checkbox(&mut self.playback.looping, "loop");
                ui.label("speed");
                ui.add(egui::DragValue::new(&mut self.playback.speed).speed(0.05).range(0.05..=8.0));
                let slider = ui.add(egui::Slider::new(&mut self.playback.t, 0.0..=t.duration_s).suffix(" s"));
                if slider.changed() {
                    self.through_tour_camera = true;
                }
                ui.label(format!("return {:.2}", t.total_return));
            });
            let key_time = (t.frames_between + 1) as f32 / t.fps.max(1e-3);
            egui::ScrollArea::horizontal().id_salt("keyframes").show(ui, |ui| {
                ui.horizontal(|ui| {
                    for (k, (kf, thumb)) in t.keyframes.iter().zip(&tour.thumbs).enumerate() {
                        ui.vertical(|ui| {
                            let r = ui.add(egui::Image::new((thumb.id(), EVec2::splat(72.0))).sense(Sense::click()));
                            if r.clicked() {
                                self.playback.t = (k as f32 * key_time).min(t.duration_s);
                                self.through_tour_camera = true;
                            }
                            let parts = kf.parts.map(|p| format!("S {:.2} D {:.2}", p.smoothness, p.diversity)).unwrap_or_else(|| "start".into());
                            ui.small(format!("{k} A {:.2}\n{parts}\nr {}", kf.aesthetic, kf.reward.map(|r| format!("{r:+.2}")).unwrap_or_default()));
                        });
                    }
                });
            });
        }
        if !self.shots.is_empty() {
            let mut jump = None;
            ui.horizontal(|ui| {
                ui.label("shots:");
                for (i, (shot, thumb)) in self.shots.iter().enumerate() {
                    let r = ui.add(egui::Image::new((thumb.id(), EVec2::splat(56.0))).sense(Sense::click())).on_hover_text(format!("shot {} A {:.3}", i + 1, shot.score));
                    if r.clicked() {
                        jump = Some(shot.pose);
                    }
                }
            });
            if let Some(pose) = jump {
                self.camera.pose = pose;
                self.through_tour_camera = false;
            }
        }
    }

    fn map(&mut self, ui: &mut egui::Ui) {
        let Some(loaded) = &self.scene else { return };
        let (texture, projection) = (&loaded.map.0, loaded.map.1);
        let host = loaded.host.clone();
        let width = ui.available_width();
        let height = width * projection.size.1 as f32 / projection.size.0.max(1) as f32;
        let (rect, response) = ui.allocate_exact_size(EVec2::new(width, height), Sense::click_and_drag());
        let ppp = self.pixels_per_point;
        self.map_rect_px = Some([rect.min.x, rect.min.y, rect.width(), rect.height()].map(|v| (v * ppp).round() as u32));
        let painter = ui.painter_at(rect);
        painter.image(texture.id(), rect, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)), Color32::WHITE);
        let map = MapView { projection, rect };
        let domain = host.stage().domain();
        let b = domain.bounds();
        painter.rect_stroke(Rect::from_two_pos(map.to_screen(b.min), map.to_screen(b.max)), 0.0, Stroke::new(1.0, Color32::from_rgb(0, 150, 150)), egui::StrokeKind::Middle);
        let exclusions = self.exclusions();
        for e in &exclusions {
            let c = map.to_screen(e.pose.position);
            painter.circle_stroke(c, map.meters(exclusion_ring_m(&domain, e.radius)), Stroke::new(2.0, Color32::from_rgb(245, 140, 20)));
            painter.circle_filled(c, 3.0, Color32::from_rgb(245, 140, 20));
        }
        if let Some(tour) = &self.tour {
            let t = &tour.planned.tour;
            draw_path(&painter, &t.frames, 2.0, |a, b| Some([map.to_screen(a), map.to_screen(b)]));
            for (k, kf) in t.keyframes.iter().enumerate() {
                let p = map.to_screen(kf.pose.position);
                painter.circle_filled(p, if k == 0 { 5.0 } else { 3.0 }, if k == 0 { Color32::from_rgb(20, 170, 60) } else { Color32::from_gray(20) });
            }
            let now = t.sample(self.playback.t);
            marker(&painter, map.to_screen(now.position), now.forward(), path_color(self.playback.t / t.duration_s.max(1e-3)));
        }
        marker(&painter, map.to_screen(self.camera.pose.position), self.camera.pose.forward(), Color32::from_rgb(240, 240, 40));

        // Click: a new exclusion there (at the camera's height and heading); drag from an
        // exclusion's center: its radius.
        if response.drag_started() {
            let at = response.interact_pointer_pos();
            self.dragging_exclusion = at.and_then(|p| exclusions.iter().position(|e| (map.to_screen(e.pose.position) - p).length() < 8.0));
        }
        if let (Some(i), Some(p)) = (self.dragging_exclusion, response.interact_pointer_pos()) {
            if response.dragged() {
                let e = &exclusions[i];
                let meters = (map.to_world(p) - glam::Vec2::new(e.pose.position.x, e.pose.position.z)).length();
                let per_unit = exclusion_ring_m(&domain, 1.0).max(1e-6);
                let radius = (meters / per_unit).clamp(0.05, HostScene::MAX_EXCLUSION_RADIUS);
                let mut session = host.exclusions();
                let _ = session.remove(e.id);
                let _ = session.add(e.pose, radius);
            }
        }
        if response.drag_stopped() {
            self.dragging_exclusion = None;
        }
        if response.clicked() {
            if let Some(p) = response.interact_pointer_pos() {
                let xz = map.to_world(p);
                let pose = Pose5::new(glam::Vec3::new(xz.x, self.camera.pose.position.y, xz.y), self.camera.pose.yaw, self.camera.pose.pitch);
                self.add_exclusion(pose, self.exclusion_radius);
            }
        }
        ui.small("click: add an exclusion · drag a center: its radius · yellow: your camera");
    }

    fn view(&mut self, ui: &mut egui::Ui, dt: f32) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        if self.scene.is_none() {
            ui.painter().text(rect.center(), egui::Align2::CENTER_CENTER, "drop a scene here", egui::FontId::proportional(20.0), Color32::GRAY);
            return;
        }
        self.steer(ui, &response, dt);
        let Some(loaded) = &self.scene else { return };
        let ppp = self.pixels_per_point;
        // Whole pixels, at whole-pixel positions: the view is the renderer's image 1:1.
        let min = (rect.min.to_vec2() * ppp).round();
        let size = (rect.size() * ppp).floor().max(EVec2::splat(1.0));
        let image_rect = Rect::from_min_size((min / ppp).to_pos2(), size / ppp);
        self.view_rect_px = Some([min.x as u32, min.y as u32, size.x as u32, size.y as u32]);
        let pose = self.view_pose();
        let request = ViewRequest { pose, width: size.x as u32, height: size.y as u32, vertical_fov: VIEW_FOV, layer: self.layer, judge: self.show_judge };
        if self.requested != Some(request) {
            loaded.views.request(request);
            self.requested = Some(request);
        }
        if let Some(texture) = &self.view_texture {
            ui.painter().image(texture.id(), image_rect, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)), Color32::WHITE);
        }
        let painter = ui.painter_at(image_rect);
        if self.show_overlays {
            let projection = ViewProjection::new(pose, VIEW_FOV, image_rect);
            let domain_color = Stroke::new(1.0, Color32::from_rgba_unmultiplied(0, 200, 200, 160));
            for (a, b) in box_edges(&loaded.host.stage().domain().bounds()) {
                if let Some(seg) = projection.segment(a, b) {
                    painter.line_segment(seg, domain_color);
                }
            }
            if let Some(tour) = &self.tour {
                let t = &tour.planned.tour;
                draw_path(&painter, &t.frames, 2.0, |a, b| projection.segment(a, b));
                for (k, kf) in t.keyframes.iter().enumerate() {
                    if let Some(p) = projection.point(kf.pose.position) {
                        painter.circle_filled(p, 4.0, Color32::from_gray(230));
                        painter.text(p + EVec2::new(6.0, -6.0), egui::Align2::LEFT_BOTTOM, k.to_string(), egui::FontId::monospace(12.0), Color32::WHITE);
                    }
                }
                if !self.through_tour_camera {
                    let now = t.sample(self.playback.t);
                    if let Some(p) = projection.point(now.position) {
                        painter.circle_stroke(p, 7.0, Stroke::new(2.0, Color32::YELLOW));
                        if let Some(seg) = projection.segment(now.position, now.position + now.forward() * 0.5) {
                            painter.line_segment(seg, Stroke::new(2.0, Color32::YELLOW));
                        }
                    }
                }
            }
            for e in self.exclusions() {
                if let Some(p) = projection.point(e.pose.position) {
                    painter.circle_stroke(p, 6.0, Stroke::new(2.0, Color32::from_rgb(245, 140, 20)));
                }
            }
        }
        if let Some(Err(why)) = self.shown.as_ref().map(|v| v.validity) {
            painter.text(image_rect.left_top() + EVec2::new(8.0, 8.0), egui::Align2::LEFT_TOP, format!("invalid camera pose: {why:?}"), egui::FontId::proportional(16.0), Color32::from_rgb(255, 90, 80));
        }
    }

    /// Mouse and keys on the 3-D view move the free camera (leaving the tour camera).
    fn steer(&mut self, ui: &egui::Ui, response: &egui::Response, dt: f32) {
        let mut moved = false;
        if response.dragged() {
            let d = response.drag_delta();
            self.take_over_camera();
            self.camera.drag(d.x, d.y);
            moved = true;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.wheel(scroll / 50.0);
                moved = true;
            }
        }
        if !ui.ctx().egui_wants_keyboard_input() {
            let keys = ui.input(|i| {
                let axis = |pos: egui::Key, neg: egui::Key| i.key_down(pos) as i32 as f32 - i.key_down(neg) as i32 as f32;
                FlyKeys { forward: axis(egui::Key::W, egui::Key::S), right: axis(egui::Key::D, egui::Key::A), up: axis(egui::Key::E, egui::Key::Q) }
            });
            if keys != FlyKeys::default() {
                self.take_over_camera();
                self.camera.fly(keys, dt);
                moved = true;
            }
        }
        if moved {
            ui.ctx().request_repaint();
        }
    }

    fn take_over_camera(&mut self) {
        if self.through_tour_camera && self.tour.is_some() {
            self.camera.pose = self.view_pose();
            self.through_tour_camera = false;
            self.playback.playing = false;
        }
    }

    fn file_dialog(&mut self, ctx: &egui::Context) {
        let Some(dialog) = &mut self.dialog else { return };
        let mut open = true;
        let mut chosen = None;
        let title = match dialog.purpose {
            DialogPurpose::Open => "Open a scene",
            DialogPurpose::ExportTour => "Export the tour to a folder",
            DialogPurpose::ExportShots => "Export the shots to a folder",
        };
        egui::Window::new(title).open(&mut open).default_size([460.0, 380.0]).show(ctx, |ui| {
            ui.horizontal(|ui| {
                if ui.button("Up").on_hover_text("parent folder").clicked() {
                    if let Some(parent) = dialog.dir.parent() {
                        dialog.dir = parent.to_path_buf();
                    }
                }
                ui.monospace(dialog.dir.display().to_string());
            });
            egui::ScrollArea::vertical().max_height(240.0).show(ui, |ui| {
                for (path, is_dir) in list_dir(&dialog.dir, dialog.purpose == DialogPurpose::Open) {
                    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                    let label = if is_dir { format!("{name}/") } else { name };
                    let r = ui.selectable_label(dialog.path == path.display().to_string(), label);
                    if r.clicked() {
                        dialog.path = path.display().to_string();
                    }
                    if r.double_clicked() {
                        if is_dir && dialog.purpose == DialogPurpose::Open {
                            dialog.dir = path;
                        } else {
                            chosen = Some(dialog.path.clone());
                        }
                    }
                }
            });
            ui.horizontal(|ui| {
                ui.add(egui::TextEdit::singleline(&mut dialog.path).desired_width(320.0).hint_text(if dialog.purpose == DialogPurpose::Open { "path or builtin:office?seed=3" } else { "folder" }));
                if ui.button(if dialog.purpose == DialogPurpose::Open { "Open" } else { "Export" }).clicked() {
                    chosen = Some(dialog.path.clone());
                }
            });
        });
        let purpose = dialog.purpose;
        if let Some(path) = chosen.filter(|p| !p.trim().is_empty()) {
            self.dialog = None;
            match purpose {
                DialogPurpose::Open => self.open(path.trim().to_string()),
                _ => self.export(PathBuf::from(path.trim()), purpose),
            }
        } else if !open {
            self.dialog = None;
        }
    }
}

impl FileDialog {
    fn new(purpose: DialogPurpose) -> Self {
        let dir = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        Self { path: String::new(), dir, purpose }
    }
}

/// Folders and (when `scenes_only`) scene files in `dir`, folders first, by name.
fn list_dir(dir: &Path, scenes_only: bool) -> Vec<(PathBuf, bool)> {
    let mut entries: Vec<(PathBuf, bool)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| (e.path(), e.file_type().is_ok_and(|t| t.is_dir())))
        .filter(|(p, is_dir)| *is_dir || !scenes_only || p.extension().and_then(|e| e.to_str()).is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "gltf" | "glb" | "usd" | "usda" | "usdc" | "usdz")))
        .collect();
    entries.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    entries
}

/// Thumbnails of `poses`, rendered by the runtime at [`THUMB_SIZE`].
fn thumbnails(host: &HostScene, poses: &[Pose5]) -> Result<Vec<ColorImage>, String> {
    if poses.is_empty() {
        return Ok(Vec::new());
    }
    let views = host.stage().renderer().render(poses, &RenderSettings::square(THUMB_SIZE, Outputs::COLOR)).map_err(|e| gait_host::error_chain(&e))?;
    Ok((0..views.count).map(|i| ColorImage::from_rgb([views.width as usize, views.height as usize], views.rgb_of(i).unwrap_or(&[]))).collect())
}

/// A dot with a tick along the view direction, on the map.
fn marker(painter: &egui::Painter, at: Pos2, forward: glam::Vec3, color: Color32) {
    let dir = glam::Vec2::new(forward.x, forward.z).try_normalize().unwrap_or(glam::Vec2::NEG_Y);
    painter.circle_filled(at, 5.0, color);
    painter.line_segment([at, at + EVec2::new(dir.x, dir.y) * 14.0], Stroke::new(2.0, color));
}

/// The judge's terms as `name → value` rows (nested objects joined with '.').
fn flatten_terms(terms: &serde_json::Value) -> Vec<(String, String)> {
    let mut rows = Vec::new();
    fn walk(prefix: &str, v: &serde_json::Value, rows: &mut Vec<(String, String)>) {
        match v {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    walk(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, v, rows);
                }
            }
            serde_json::Value::Number(n) => rows.push((prefix.to_string(), n.as_f64().map(|f| format!("{f:.3}")).unwrap_or_else(|| n.to_string()))),
            other => rows.push((prefix.to_string(), other.to_string())),
        }
    }
    walk("", terms, &mut rows);
    rows
}

fn percentiles(values: &mut [f32]) -> serde_json::Value {
    if values.is_empty() {
        return serde_json::Value::Null;
    }
    values.sort_by(f32::total_cmp);
    let at = |q: f32| values[((values.len() - 1) as f32 * q).round() as usize];
    let mean = values.iter().sum::<f32>() / values.len() as f32;
    serde_json::json!({ "mean": mean, "p50": at(0.5), "p95": at(0.95), "p99": at(0.99), "max": at(1.0) })
}

fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), String> {
    let text = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    gait_runtime::export::write_atomic(path, text.as_bytes()).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_flatten_with_dotted_names() {
        let rows = flatten_terms(&serde_json::json!({ "gates": { "coverage": 0.5 }, "kind": "interior" }));
        assert_eq!(rows, vec![("gates.coverage".to_string(), "0.500".to_string()), ("kind".to_string(), "\"interior\"".to_string())]);
    }

    #[test]
    fn percentiles_of_frame_times() {
        let mut v = vec![4.0, 1.0, 3.0, 2.0, 100.0];
        let p = percentiles(&mut v);
        assert_eq!(p["p50"], 3.0);
        assert_eq!(p["max"], 100.0);
        assert!(percentiles(&mut []).is_null());
    }
}
