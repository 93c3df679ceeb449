//! The viewer's script mode (`--script FILE` or `--run "CMD; CMD"`), for tests and demos:
//! the same actions a person takes in the UI, one command per line (or separated by
//! `;`), `#` starting a comment. Each command waits until the job before it (loading,
//! planning, exporting) has finished, except `sleep` and `stats`, which measure the UI
//! while a job runs. The commands are listed in [`HELP`].

use std::path::PathBuf;

use gait_runtime::Pose5;

use crate::view::Layer;

/// The commands, as `gait-viewer --help` lists them.
pub const HELP: &str = "\
script commands (one per line or separated by ';'; '#' starts a comment):
  open SCENE                     a .gltf/.glb/.usd[a|c|z] path or builtin:NAME[?seed=N]
  tour [seed=N] [planner=default|policy|greedy|sequence] [popsize=N] [generations=N]
       [start=camera|sampled] [budget=SECONDS] [policy=DIR|FILE.onnx]
                                 plan a tour (the default planner unless told)
  shots [k=N] [seed=N]           the k best distinct views
  wait                           until the running job ends
  seek SECONDS | play | pause | loop on|off | speed FACTOR
  view through|outside           look through the tour camera, or watch it from outside
  camera X,Y,Z,YAW,PITCH         the free camera (meters, degrees)
  map on|off | overlays on|off | judge on|off | layer color|depth|ids|roles
  exclude [here|X,Y,Z,YAW,PITCH] [radius=R]   an exclusion (normalized units, default 0.8)
  clear-exclusions
  screenshot PATH                the window as PNG, with PATH.json describing it
  export-tour DIR | export-shots DIR   the files `gait tour|shots --out DIR` writes
  stats PATH                     UI frame times so far, as JSON
  sleep SECONDS                  keep drawing for a while
  quit [CODE]";

/// Which planner a scripted or clicked tour uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlannerChoice {
    /// What `gait tour` does: the scene's policy if one fits, else greedy CMA-ES.
    #[default]
    Default,
    /// The policy only (an error when none fits).
    Policy,
    /// Greedy CMA-ES (one step at a time).
    Greedy,
    /// Sequence CMA-ES (GAIT's baseline: the whole sequence at once).
    Sequence,
}

impl PlannerChoice {
    /// Every choice, in menu order.
    pub const ALL: [PlannerChoice; 4] = [PlannerChoice::Default, PlannerChoice::Policy, PlannerChoice::Greedy, PlannerChoice::Sequence];

    /// Its name in menus and scripts.
    pub fn name(self) -> &'static str {
        match self {
            PlannerChoice::Default => "default",
            PlannerChoice::Policy => "policy",
            PlannerChoice::Greedy => "greedy",
            PlannerChoice::Sequence => "sequence",
        }
    }
}

/// A tour request as the viewer's panel holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct TourSettings {
    /// Seed of the start sampling and the planner.
    pub seed: u64,
    /// Who plans.
    pub planner: PlannerChoice,
    /// CMA-ES population; `None`: the scene's default (`TourSpec::for_kind`: 24 on
    /// interiors, 100 elsewhere).
    pub popsize: Option<usize>,
    /// CMA-ES generations per search; `None`: the scene's default (6 on interiors, 20
    /// elsewhere).
    pub generations: Option<u64>,
    /// Start from the free camera's pose instead of a sampled one.
    pub start_at_camera: bool,
    /// Planning time budget in seconds, if any.
    pub budget_s: Option<f64>,
    /// With [`PlannerChoice::Policy`]: this policy instead of the built-in one, as
    /// `gait tour --policy` takes it (a folder with policy.onnx and policy.json, or the
    /// .onnx file with its manifest beside it).
    pub policy_file: Option<PathBuf>,
}

impl Default for TourSettings {
    fn default() -> Self {
        let spec = gait_host::TourSpec::default();
        Self { seed: spec.seed, planner: PlannerChoice::Default, popsize: None, generations: None, start_at_camera: false, budget_s: spec.time_budget_s, policy_file: None }
    }
}

/// One script command.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Open(String),
    Tour(TourSettings),
    Shots { k: usize, seed: u64 },
    Wait,
    Seek(f32),
    Play(bool),
    Loop(bool),
    Speed(f32),
    ThroughTourCamera(bool),
    Camera(Pose5),
    Map(bool),
    Overlays(bool),
    Judge(bool),
    Layer(Layer),
    /// `None`: at the free camera.
    Exclude { pose: Option<Pose5>, radius: f32 },
    ClearExclusions,
    Screenshot(PathBuf),
    ExportTour(PathBuf),
    ExportShots(PathBuf),
    Stats(PathBuf),
    Sleep(f32),
    Quit(i32),
}

impl Command {
    /// Whether it waits for the running job to end first.
    pub fn waits_for_jobs(&self) -> bool {
        !matches!(self, Command::Sleep(_) | Command::Stats(_))
    }
}

/// A command and where it was written (`line 3` or `command 2`), for messages.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub at: String,
    pub command: Command,
}

/// Parses a script; the error names the line and the cause.
pub fn parse(text: &str, origin: &str) -> Result<Vec<Step>, String> {
    let mut steps = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        for (k, part) in line.split(';').enumerate() {
            let part = part.trim();
            if part.is_empty() {
                continue;
            }
            let at = if text.lines().count() > 1 { format!("{origin} line {}", n + 1) } else { format!("{origin} command {}", k + 1) };
            let command = parse_command(part).map_err(|e| format!("{at}: {part:?}: {e}"))?;
            steps.push(Step { at, command });
        }
    }
    Ok(steps)
}

fn parse_command(text: &str) -> Result<Command, String> {
    let mut words = text.split_whitespace();
    let verb = words.next().unwrap_or("");
    let rest: Vec<&str> = words.collect();
    let one = |what: &str| -> Result<&str, String> {
        match rest.as_slice() {
            [w] => Ok(*w),
            _ => Err(format!("expected {verb} {what}")),
        }
    };
    let on_off = || -> Result<bool, String> {
        match one("on|off")? {
            "on" => Ok(true),
            "off" => Ok(false),
            other => Err(format!("expected on or off, got {other:?}")),
        }
    };
    let number = |w: &str| -> Result<f32, String> { w.parse::<f32>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("{w:?} is not a finite number")) };
    Ok(match verb {
        "open" if rest.is_empty() => return Err("expected open SCENE".into()),
        "open" => Command::Open(rest.join(" ")),
        "tour" => {
            let mut s = TourSettings::default();
            for (key, value) in pairs(&rest)? {
                match key {
                    "seed" => s.seed = parse_int(key, value)?,
                    "popsize" => s.popsize = Some(parse_int(key, value)? as usize),
                    "generations" => s.generations = Some(parse_int(key, value)?),
                    "budget" => s.budget_s = Some(number(value)? as f64),
                    "policy" => {
                        s.planner = PlannerChoice::Policy;
                        s.policy_file = Some(PathBuf::from(value));
                    }
                    "planner" => s.planner = PlannerChoice::ALL.into_iter().find(|p| p.name() == value).ok_or_else(|| format!("planner {value:?}: expected default, policy, greedy or sequence"))?,
                    "start" => {
                        s.start_at_camera = match value {
                            "camera" => true,
                            "sampled" => false,
                            _ => return Err(format!("start {value:?}: expected camera or sampled")),
                        }
                    }
                    _ => return Err(format!("unknown option {key:?}")),
                }
            }
            Command::Tour(s)
        }
        "shots" => {
            let spec = gait_host::ShotSpec::default();
            let (mut k, mut seed) = (spec.k, spec.seed);
            for (key, value) in pairs(&rest)? {
                match key {
                    "k" => k = parse_int(key, value)? as usize,
                    "seed" => seed = parse_int(key, value)?,
                    _ => return Err(format!("unknown option {key:?}")),
                }
            }
            Command::Shots { k, seed }
        }
        "wait" => Command::Wait,
        "seek" => Command::Seek(number(one("SECONDS")?)?),
        "play" => Command::Play(true),
        "pause" => Command::Play(false),
        "loop" => Command::Loop(on_off()?),
        "speed" => Command::Speed(number(one("FACTOR")?)?),
        "view" => match one("through|outside")? {
            "through" => Command::ThroughTourCamera(true),
            "outside" => Command::ThroughTourCamera(false),
            other => return Err(format!("expected through or outside, got {other:?}")),
        },
        "camera" => Command::Camera(parse_pose(one("X,Y,Z,YAW,PITCH")?)?),
        "map" => Command::Map(on_off()?),
        "overlays" => Command::Overlays(on_off()?),
        "judge" => Command::Judge(on_off()?),
        "layer" => {
            let name = one("color|depth|ids|roles")?;
            Command::Layer(Layer::ALL.into_iter().find(|l| l.name() == name).ok_or_else(|| format!("layer {name:?}: expected color, depth, ids or roles"))?)
        }
        "exclude" => {
            let (mut pose, mut radius) = (None, gait_runtime::plan::ExclusionSession::DEFAULT_REMEMBER_RADIUS);
            for w in &rest {
                if let Some(r) = w.strip_prefix("radius=") {
                    radius = number(r)?;
                } else if *w != "here" {
                    pose = Some(parse_pose(w)?);
                }
            }
            Command::Exclude { pose, radius }
        }
        "clear-exclusions" => Command::ClearExclusions,
        "screenshot" => Command::Screenshot(PathBuf::from(one("PATH")?)),
        "export-tour" => Command::ExportTour(PathBuf::from(one("DIR")?)),
        "export-shots" => Command::ExportShots(PathBuf::from(one("DIR")?)),
        "stats" => Command::Stats(PathBuf::from(one("PATH")?)),
        "sleep" => Command::Sleep(number(one("SECONDS")?)?.max(0.0)),
        "quit" => Command::Quit(match rest.as_slice() {
            [] => 0,
            [c] => c.parse().map_err(|_| format!("exit code {c:?} is not an integer"))?,
            _ => return Err("expected quit [CODE]".into()),
        }),
        other => return Err(format!("unknown command {other:?} (gait-viewer --help lists them)")),
    })
}

fn pairs<'a>(words: &[&'a str]) -> Result<Vec<(&'a str, &'a str)>, String> {
    words.iter().map(|w| w.split_once('=').ok_or_else(|| format!("expected key=value, got {w:?}"))).collect()
}

fn parse_int(key: &str, value: &str) -> Result<u64, String> {
    value.parse().map_err(|_| format!("{key}={value:?}: not a non-negative integer"))
}

/// `x,y,z,yaw,pitch` in meters and degrees, checked as every front end checks a pose.
pub fn parse_pose(text: &str) -> Result<Pose5, String> {
    let v: Vec<f32> = text.split(',').map(|p| p.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|_| format!("{text:?}: expected x,y,z,yaw,pitch (meters, degrees)"))?;
    let [x, y, z, yaw, pitch] = v[..] else {
        return Err(format!("{text:?}: expected 5 numbers x,y,z,yaw,pitch (meters, degrees)"));
    };
    gait_host::HostScene::pose_arg("camera", [x, y, z, yaw.to_radians(), pitch.to_radians()]).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_parse_and_errors_name_the_line() {
        let steps = parse("open builtin:room?seed=2\ntour seed=3 planner=greedy popsize=8 # small\nseek 2.5; screenshot a.png\nquit", "test.txt").unwrap();
        assert_eq!(steps.len(), 5);
        assert_eq!(steps[0].command, Command::Open("builtin:room?seed=2".into()));
        let Command::Tour(t) = &steps[1].command else { panic!("{:?}", steps[1]) };
        assert_eq!((t.seed, t.planner, t.popsize), (3, PlannerChoice::Greedy, Some(8)));
        assert_eq!(steps[2].command, Command::Seek(2.5));
        assert_eq!(steps[3].at, "test.txt line 3");
        let e = parse("open x\nfly away", "s.txt").unwrap_err();
        assert!(e.starts_with("s.txt line 2: \"fly away\": unknown command"), "{e}");
        assert!(parse("tour seed=-1", "--run").unwrap_err().contains("seed"));
        assert!(parse("camera 1,2,3,0,95", "--run").unwrap_err().contains("pitch"));
        assert!(parse("seek nan", "--run").is_err());
        assert_eq!(parse("quit 3", "--run").unwrap()[0].command, Command::Quit(3));
    }
}
