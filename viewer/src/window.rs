//! The window: winit's event loop, egui's input (egui-winit) and egui painted with wgpu
//! (egui-wgpu's `Painter`, which owns the surface and captures screenshots). The viewer's
//! 3-D pixels come from the runtime's renderer as a texture (`view.rs`); this module only
//! hosts the UI.

use std::num::NonZeroU32;
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::ViewportId;
use egui_wgpu::winit::Painter;
use egui_wgpu::{RendererOptions, WgpuConfiguration};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

use crate::app::{App, FrameTime};

/// What wakes the event loop from another thread: a repaint egui asked for after `delay`.
#[derive(Debug)]
struct RepaintAfter(Duration);

/// Window settings.
pub struct WindowOptions {
    /// Inner size in physical pixels.
    pub size: (u32, u32),
    /// Scene to open first.
    pub scene: Option<String>,
}

struct Shell {
    options: WindowOptions,
    ctx: egui::Context,
    app: App,
    window: Option<Arc<Window>>,
    painter: Option<Painter>,
    input: Option<egui_winit::State>,
    last_frame: Instant,
    repaint_at: Option<Instant>,
    exit_code: i32,
    failure: Option<String>,
}

/// Runs the viewer until it quits; returns the exit code.
pub fn run(options: WindowOptions, script: Vec<crate::script::Step>) -> anyhow::Result<i32> {
    let event_loop = EventLoop::<RepaintAfter>::with_user_event().build().map_err(|e| anyhow::anyhow!("cannot open a window: {e} (is DISPLAY set? the viewer needs an X11 display, e.g. xvfb-run)"))?;
    let proxy: EventLoopProxy<RepaintAfter> = event_loop.create_proxy();
    let ctx = egui::Context::default();
    {
        let proxy = proxy.clone();
        ctx.set_request_repaint_callback(move |info| {
            let _ = proxy.send_event(RepaintAfter(info.delay));
        });
    }
    let wake_ctx = ctx.clone();
    let mut app = App::new(Arc::new(move || wake_ctx.request_repaint()), script);
    if let Some(scene) = &options.scene {
        app.open(scene.clone());
    }
    let mut shell = Shell { options, ctx, app, window: None, painter: None, input: None, last_frame: Instant::now(), repaint_at: None, exit_code: 0, failure: None };
    event_loop.run_app(&mut shell)?;
    match shell.failure {
        Some(f) => Err(anyhow::anyhow!(f)),
        None => Ok(shell.exit_code),
    }
}

impl Shell {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        let (w, h) = self.options.size;
        let attributes = Window::default_attributes().with_title("GAIT viewer").with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(event_loop.create_window(attributes)?);
        let config = WgpuConfiguration::default();
        // No dithering: the 3-D view shows the renderer's pixels unchanged.
        let renderer = RendererOptions { dithering: false, ..RendererOptions::default() };
        let mut painter = pollster::block_on(Painter::new(self.ctx.clone(), config, false, renderer));
        pollster::block_on(painter.set_window(ViewportId::ROOT, Some(window.clone())))?;
        let input = egui_winit::State::new(self.ctx.clone(), ViewportId::ROOT, &window, Some(window.scale_factor() as f32), None, painter.max_texture_side());
        self.window = Some(window);
        self.painter = Some(painter);
        self.input = Some(input);
        Ok(())
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let (Some(window), Some(painter), Some(input)) = (&self.window, &mut self.painter, &mut self.input) else { return };
        let started = Instant::now();
        let dt = started.duration_since(self.last_frame).as_secs_f32().min(0.1);
        let interval_ms = started.duration_since(self.last_frame).as_secs_f32() * 1e3;
        self.last_frame = started;
        let busy = self.app.busy();
        let raw = input.take_egui_input(window);
        let app = &mut self.app;
        let mut output = self.ctx.run_ui(raw, |ui| app.ui(ui, dt));
        input.handle_platform_output(window, std::mem::take(&mut output.platform_output));
        let primitives = self.ctx.tessellate(std::mem::take(&mut output.shapes), output.pixels_per_point);
        let ui_done = started.elapsed();
        let captures = match self.app.take_capture_request() {
            Some(tx) => vec![egui::ScreenshotCallback::new(move |image| {
                let _ = tx.send(image);
            })],
            None => Vec::new(),
        };
        painter.paint_and_update_textures(ViewportId::ROOT, output.pixels_per_point, [0.1, 0.1, 0.1, 1.0], &primitives, &mut output.textures_delta, captures, window);
        let ms = |d: Duration| d.as_secs_f32() * 1e3;
        self.app.stats.frames.push(FrameTime { ui_ms: ms(ui_done), paint_ms: ms(started.elapsed() - ui_done), interval_ms, job_running: busy });

        if let Some(code) = self.app.quit {
            self.exit_code = code;
            event_loop.exit();
            return;
        }
        let asked = output.viewport_output.get(&ViewportId::ROOT).map_or(Duration::MAX, |v| v.repaint_delay);
        let delay = self.app.next_repaint().map_or(asked, |d| d.min(asked));
        if delay.is_zero() {
            window.request_redraw();
        } else if delay < Duration::from_secs(3600) {
            self.repaint_at = Some(Instant::now() + delay);
        }
    }
}

impl ApplicationHandler<RepaintAfter> for Shell {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(e) = self.start(event_loop) {
                self.failure = Some(format!("cannot start the viewer's window: {e:#}"));
                event_loop.exit();
            }
        }
    }

    fn user_event(&mut self, _event_loop: &ActiveEventLoop, event: RepaintAfter) {
        if let Some(window) = &self.window {
            if event.0.is_zero() {
                window.request_redraw();
            } else if event.0 < Duration::from_secs(3600) {
                self.repaint_at = Some(Instant::now() + event.0);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let (Some(window), Some(input)) = (&self.window, &mut self.input) else { return };
        let response = input.on_window_event(window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let (Some(painter), Some(w), Some(h)) = (&mut self.painter, NonZeroU32::new(size.width), NonZeroU32::new(size.height)) {
                    painter.on_window_resized(ViewportId::ROOT, w, h);
                }
                window.request_redraw();
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            _ => {
                if response.repaint {
                    window.request_redraw();
                }
            }
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        match self.repaint_at {
            Some(at) if at <= Instant::now() => {
                self.repaint_at = None;
                if let Some(w) = &self.window {
                    w.request_redraw();
                }
                event_loop.set_control_flow(ControlFlow::Wait);
            }
            Some(at) => event_loop.set_control_flow(ControlFlow::WaitUntil(at)),
            None => event_loop.set_control_flow(ControlFlow::Wait),
        }
    }
}
