//! `gait`: the command line of the GAIT runtime.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod follow;
mod imitate;
mod info;
mod progress;
mod render;
mod rig;
mod rollout;
mod scene;
mod score;
mod shots;
mod tour;

/// Automatic cinematography for 3D scenes: aesthetic camera tours and shots.
#[derive(Parser)]
#[command(name = "gait", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Load a scene and print its statistics (meshes, triangles, bounds, fingerprint).
    Info(info::InfoArgs),
    /// Render one view of a scene to PNG (yaw/pitch in degrees; see --help).
    Render(render::RenderArgs),
    /// Run GAIT episodes with a random or scripted policy, printing each step's reward parts.
    Rollout(rollout::RolloutArgs),
    /// Plan a camera tour: 16 keyframes and a 5 s dense path (a built-in policy where one fits, else CMA-ES; see --help).
    Tour(tour::TourArgs),
    /// Print the judge's score and every term for given camera poses.
    Score(score::ScoreArgs),
    /// Suggest the k best distinct single views of a scene.
    Shots(shots::ShotsArgs),
    /// Film a moving subject: follow, side, lead, orbit, dronie, rise, reveal or lock-off.
    Follow(follow::FollowArgs),
    /// Film a moving subject in a learned camera style (follow, side, lead, orbit, zoom-out, rise).
    Imitate(imitate::ImitateArgs),
    /// Generate reference shots of every style for training a style network.
    References(imitate::ReferencesArgs),
    /// Measure performance (`gait bench render|collide|env`).
    Bench(bench::BenchArgs),
}

fn main() -> ExitCode {
    // A bug must still end in one line, not a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = gait_runtime::panic::panic_message(info.payload());
        // `gait ... | head`: a closed pipe ends the output, it is not a bug.
        if msg.starts_with("failed printing to stdout") {
            std::process::exit(0);
        }
        eprintln!("error: internal error: {msg} (please report this)");
    }));
    // Mesa's Vulkan drivers load a Wayland client that prints "error: XDG_RUNTIME_DIR is
    // invalid or not set" on headless machines; an empty runtime dir keeps our output to
    // our own lines. Set before any thread starts, so changing the environment is sound.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => info::run(args),
        Command::Render(args) => render::run(args),
        Command::Rollout(args) => rollout::run(args),
        Command::Tour(args) => tour::run(args),
        Command::Score(args) => score::run(args),
        Command::Shots(args) => shots::run(args),
        Command::Follow(args) => follow::run(args),
        Command::Imitate(args) => imitate::run(args),
        Command::References(args) => imitate::run_references(args),
        Command::Bench(args) => bench::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, each cause once: library errors often quote
/// their source already (`path: No such file…`), and repeating it only adds noise.
fn one_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain().map(ToString::to_string) {
        if line.contains(&cause) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&cause);
    }
    line
}
