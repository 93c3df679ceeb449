//! The USD importer on damaged files: seeded truncations and byte flips of a text (.usda)
//! and a binary crate (.usdc) stage must give `Ok` or an error naming the file, never a
//! panic, within 2 s each, and an `Ok` scene must pass `Scene::validate`.

use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use gait_importers::usd::{self, UsdError};

/// Variants per source file.
const VARIANTS: usize = 50;

/// A damaged few-kilobyte file that takes longer than this to reject is a problem (a corrupt
/// array count once made openusd allocate 11 GB for 44 s); intact it loads in under 1 ms.
const SLOW: Duration = Duration::from_secs(2);

/// A stage using most of what the importer reads: xform ops (one time-sampled), n-gons,
/// normals and UVs, a material with a texture input, displayColor, a PointInstancer,
/// implicit shapes and a camera.
const STAGE: &str = r#"#usda 1.0
(
    upAxis = "Z"
    metersPerUnit = 0.01
    defaultPrim = "World"
    startTimeCode = 1
    endTimeCode = 10
)
def Xform "World"
{
    double3 xformOp:translate = (10, 20, 30)
    float3 xformOp:rotateXYZ = (10, 20, 30)
    float3 xformOp:scale = (2, 2, 2)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateXYZ", "xformOp:scale"]

    def Mesh "Ngon" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        point3f[] points = [(0,0,0), (1,0,0), (1,1,0), (0,1,0), (2,0,0), (3,0,0), (3,1,0), (2.5,2,0), (2,1,0)]
        int[] faceVertexCounts = [4, 5]
        int[] faceVertexIndices = [0, 1, 2, 3, 4, 5, 6, 7, 8]
        normal3f[] normals = [(0,0,1), (0,0,1), (0,0,1), (0,0,1), (0,0,1), (0,0,1), (0,0,1), (0,0,1), (0,0,1)] (interpolation = "faceVarying")
        texCoord2f[] primvars:st = [(0,0), (1,0), (1,1), (0,1), (0,0), (1,0), (1,1), (0.5,1), (0,1)] (interpolation = "vertex")
        int[] holeIndices = []
        rel material:binding = </World/Looks/Mat>
    }
    def Mesh "Painted"
    {
        point3f[] points = [(0,0,2), (1,0,2), (1,1,2)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        color3f[] primvars:displayColor = [(0.1, 0.2, 0.3)]
        uniform token orientation = "leftHanded"
    }
    def PointInstancer "Scatter"
    {
        rel prototypes = [</World/Scatter/Protos/Box>]
        int[] protoIndices = [0, 0, 0]
        point3f[] positions = [(0,0,0), (5,0,0), (0,5,0)]
        quath[] orientations = [(1,0,0,0), (0.7071,0,0.7071,0), (1,0,0,0)]
        float3[] scales = [(1,1,1), (2,2,2), (0.5,0.5,0.5)]
        def Scope "Protos"
        {
            def Cube "Box" { double size = 1.5 }
        }
    }
    def Xform "Mover"
    {
        double3 xformOp:translate.timeSamples = { 1: (0, 0, 0), 10: (5, 5, 5) }
        uniform token[] xformOpOrder = ["xformOp:translate"]
        def Mesh "Cart"
        {
            point3f[] points = [(0,0,0), (1,0,0), (1,1,0)]
            int[] faceVertexCounts = [3]
            int[] faceVertexIndices = [0, 1, 2]
        }
    }
    def Sphere "Ball" { double radius = 3 }
    def Cylinder "Post" { double radius = 0.5  double height = 4  uniform token axis = "X" }
    def Scope "Looks"
    {
        def Material "Mat"
        {
            token outputs:surface.connect = </World/Looks/Mat/Surface.outputs:surface>
            def Shader "Surface"
            {
                uniform token info:id = "UsdPreviewSurface"
                color3f inputs:diffuseColor.connect = </World/Looks/Mat/Image.outputs:rgb>
                float inputs:opacity = 0.5
                token outputs:surface
            }
            def Shader "Image"
            {
                uniform token info:id = "UsdUVTexture"
                asset inputs:file = @missing_texture.png@
                float3 outputs:rgb
            }
        }
    }
    def Camera "Cam"
    {
        double3 xformOp:translate = (0, -500, 150)
        float3 xformOp:rotateXYZ = (80, 0, 0)
        uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateXYZ"]
    }
}
"#;

/// SplitMix64: a small seeded generator, so every run damages the files identically.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// `count` damaged copies of `bytes`: even ones truncated at a random length, odd ones with
/// 1 to 8 bytes XORed with a random non-zero value.
fn variants(bytes: &[u8], seed: u64, count: usize) -> Vec<Vec<u8>> {
    let mut rng = SplitMix(seed);
    (0..count)
        .map(|i| {
            if i % 2 == 0 {
                bytes[..rng.below(bytes.len())].to_vec()
            } else {
                let mut v = bytes.to_vec();
                for _ in 0..1 + rng.below(8) {
                    let at = rng.below(v.len());
                    v[at] ^= 1 + rng.below(255) as u8;
                }
                v
            }
        })
        .collect()
}

/// Outcomes over one source file's variants.
#[derive(Debug, Default)]
struct Outcomes {
    loaded: usize,
    errors: usize,
    /// Errors that were openusd panics caught inside `usd::load`.
    reader_panics: usize,
    /// Errors from the importer's crate bounds check.
    corrupt_crate: usize,
}

/// Loads every variant of `source` from `dir`; `Err` lists the variants that panicked,
/// gave an error not naming the file, or loaded into an invalid scene.
fn load_variants(dir: &Path, source: &Path, seed: u64) -> Result<Outcomes, Vec<String>> {
    let bytes = std::fs::read(source).unwrap();
    let ext = source.extension().unwrap().to_str().unwrap();
    let mut outcomes = Outcomes::default();
    let mut problems = Vec::new();
    for (i, v) in variants(&bytes, seed, VARIANTS).into_iter().enumerate() {
        let file_name = format!("damaged_{i:02}.{ext}");
        let path = dir.join(&file_name);
        std::fs::write(&path, &v).unwrap();
        let started = Instant::now();
        let result = panic::catch_unwind(AssertUnwindSafe(|| usd::load(&path)));
        let elapsed = started.elapsed();
        if elapsed > SLOW {
            problems.push(format!("{file_name}: took {elapsed:?}"));
        }
        match result {
            Err(_) => problems.push(format!("{file_name}: usd::load panicked")),
            Ok(Ok(scene)) => match scene.validate() {
                Ok(()) => outcomes.loaded += 1,
                Err(e) => problems.push(format!("{file_name}: loaded an invalid scene: {e}")),
            },
            Ok(Err(e)) => {
                let msg = e.to_string();
                if !msg.contains(&file_name) {
                    problems.push(format!("{file_name}: error does not name the file: {msg}"));
                }
                match e {
                    UsdError::ReaderPanic { .. } => outcomes.reader_panics += 1,
                    UsdError::CorruptCrate { .. } => outcomes.corrupt_crate += 1,
                    _ => {}
                }
                outcomes.errors += 1;
            }
        }
    }
    if problems.is_empty() {
        Ok(outcomes)
    } else {
        Err(problems)
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gait-usd-robustness-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn damaged_usda_and_usdc_never_panic() {
    let dir = temp_dir("damaged");
    let usda = dir.join("source.usda");
    std::fs::write(&usda, STAGE).unwrap();
    // The crate copy is written by openusd's own writer (LZ4-compressed sections and
    // integer-coded arrays, as pxr writes them).
    let usdc = dir.join("source.usdc");
    openusd::usd::Stage::open(usda.to_str().unwrap()).unwrap().root_layer().export(usdc.to_str().unwrap()).unwrap();
    let intact_a = usd::load(&usda).unwrap();
    let intact_c = usd::load(&usdc).unwrap();
    // Both intact sources load to the same scene, so the damage is what the variants test.
    assert_eq!(intact_a.fingerprint(), intact_c.fingerprint());
    assert!(intact_a.meshes.len() >= 7 && intact_a.start_poses.len() == 1, "{} meshes", intact_a.meshes.len());
    assert_eq!(intact_a.subjects.len(), 1, "the time-sampled Mover is a moving subject");

    let mut report = Vec::new();
    let mut problems = Vec::new();
    for (source, seed) in [(&usda, 0x5EED_0001u64), (&usdc, 0x5EED_0002u64)] {
        match load_variants(&dir, source, seed) {
            Ok(o) => {
                // Damage must actually be detected somewhere (not everything loads).
                assert!(o.errors > 0, "{}: no variant was rejected: {o:?}", source.display());
                report.push(format!("{}: {o:?}", source.file_name().unwrap().to_string_lossy()));
            }
            Err(p) => problems.extend(p),
        }
    }
    eprintln!("damaged USD files: {}", report.join("; "));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(problems.is_empty(), "{} problems:\n{}", problems.len(), problems.join("\n"));
}

#[test]
fn damage_is_deterministic() {
    let a = variants(STAGE.as_bytes(), 7, 10);
    let b = variants(STAGE.as_bytes(), 7, 10);
    assert_eq!(a, b);
    assert!(a.iter().all(|v| v != STAGE.as_bytes()), "every variant differs from the source");
}
