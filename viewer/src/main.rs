//! `gait-viewer`: see a scene, ask the runtime for tours and shots, steer them with
//! exclusions, play them and export them (docs/architecture.md § Viewer).
//!
//! ```text
//! gait-viewer builtin:room
//! gait-viewer scene.usda --size 1600x900
//! gait-viewer --run "open builtin:room; tour seed=3; seek 2.5; screenshot shot.png; quit"
//! ```
//!
//! The viewer calls the runtime through the host layer, as the CLI does; its 3-D view is
//! the runtime's renderer (the pixels `gait render` writes for that pose), shown through
//! egui on wgpu in a winit window.

mod app;
mod camera;
mod overlay;
mod script;
mod view;
mod window;
mod worker;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;

/// The GAIT viewer.
#[derive(Parser)]
#[command(name = "gait-viewer", version, about = "See a scene, plan camera tours and shots with the GAIT runtime, steer them with exclusions, play and export them", after_help = script::HELP)]
struct Args {
    /// Scene to open: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]`.
    scene: Option<String>,
    /// Run the commands in FILE (see below), as a person would in the UI.
    #[arg(long, conflicts_with = "run")]
    script: Option<PathBuf>,
    /// Run these commands, separated by ';'.
    #[arg(long)]
    run: Option<String>,
    /// Window size in physical pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    size: (u32, u32),
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(|| format!("{text:?}: expected WIDTHxHEIGHT, e.g. 1280x720"))?;
    let side = |s: &str| s.trim().parse::<u32>().ok().filter(|v| (64..=8192).contains(v)).ok_or_else(|| format!("{text:?}: each side must be a whole number of pixels in 64..=8192"));
    Ok((side(w)?, side(h)?))
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(args) {
        Ok(code) => ExitCode::from(code.clamp(0, 255) as u8),
        Err(e) => {
            eprintln!("gait-viewer: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> anyhow::Result<i32> {
    let script = match (&args.script, &args.run) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("cannot read the script {}", path.display()))?;
            script::parse(&text, &path.display().to_string()).map_err(anyhow::Error::msg)?
        }
        (None, Some(commands)) => script::parse(commands, "--run").map_err(anyhow::Error::msg)?,
        (None, None) => Vec::new(),
    };
    window::run(window::WindowOptions { size: args.size, scene: args.scene }, script)
}
