//! USD importer behaviour that needs no pxr: materials (constant and textured
//! UsdPreviewSurface), displayColor, doubleSided, cameras as start poses, and clear errors.

use std::path::PathBuf;

use gait_importers::usd;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gait-usd-import-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const STAGE: &str = r#"#usda 1.0
(
    upAxis = "Y"
    metersPerUnit = 1
    defaultPrim = "World"
)
def Xform "World"
{
    def Mesh "Red" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        point3f[] points = [(0,0,0), (1,0,0), (1,1,0), (0,1,0)]
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
        texCoord2f[] primvars:st = [(0,0), (1,0), (1,1), (0,1)] (interpolation = "vertex")
        rel material:binding = </World/Looks/Red>
    }
    def Mesh "Textured" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        point3f[] points = [(0,0,1), (1,0,1), (1,1,1)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        texCoord2f[] primvars:st = [(0,0), (1,0), (1,1)] (interpolation = "faceVarying")
        rel material:binding = </World/Looks/Tex>
    }
    def Mesh "Painted"
    {
        point3f[] points = [(0,0,2), (1,0,2), (1,1,2)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        color3f[] primvars:displayColor = [(0.1, 0.2, 0.3)]
        uniform bool doubleSided = 1
    }
    def Scope "Looks"
    {
        def Material "Red"
        {
            token outputs:surface.connect = </World/Looks/Red/Surface.outputs:surface>
            def Shader "Surface"
            {
                uniform token info:id = "UsdPreviewSurface"
                color3f inputs:diffuseColor = (0.9, 0.1, 0.05)
                token outputs:surface
            }
        }
        def Material "Tex"
        {
            token outputs:surface.connect = </World/Looks/Tex/Surface.outputs:surface>
            def Shader "Surface"
            {
                uniform token info:id = "UsdPreviewSurface"
                color3f inputs:diffuseColor.connect = </World/Looks/Tex/Image.outputs:rgb>
                token outputs:surface
            }
            def Shader "Image"
            {
                uniform token info:id = "UsdUVTexture"
                asset inputs:file = @textures/checker.png@
                float3 outputs:rgb
            }
        }
    }
    def Camera "Cam"
    {
        double3 xformOp:translate = (0, 1.5, 4)
        float xformOp:rotateY = 90
        uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateY"]
    }
}
"#;

#[test]
fn materials_textures_display_color_and_cameras() {
    let dir = temp_dir("materials");
    std::fs::create_dir_all(dir.join("textures")).unwrap();
    let img = image::RgbaImage::from_fn(4, 2, |x, y| image::Rgba([(x * 60) as u8, (y * 100) as u8, 7, 255]));
    img.save(dir.join("textures/checker.png")).unwrap();
    let path = dir.join("scene.usda");
    std::fs::write(&path, STAGE).unwrap();
    let scene = usd::load(&path).unwrap();
    scene.validate().unwrap();
    let by_name = |n: &str| scene.meshes.iter().find(|m| m.name == n).unwrap_or_else(|| panic!("no mesh {n}"));
    let red = by_name("/World/Red");
    assert_eq!(red.triangle_count(), 2);
    assert_eq!(red.material.base_color, [0.9, 0.1, 0.05, 1.0]);
    assert_eq!(red.uvs.len(), red.positions.len());
    let textured = by_name("/World/Textured");
    let tex = textured.material.base_color_texture.expect("texture bound");
    let t = &scene.textures[tex.0 as usize];
    assert_eq!((t.width, t.height), (4, 2));
    assert_eq!(&t.rgba8[4..8], &[60, 0, 7, 255]);
    let painted = by_name("/World/Painted");
    assert!((painted.material.base_color[2] - 0.3).abs() < 1e-6);
    assert!(painted.material.double_sided && !red.material.double_sided);
    assert_eq!(scene.start_poses.len(), 1);
    let pose = scene.start_poses[0];
    assert!((pose.position - glam::Vec3::new(0.0, 1.5, 4.0)).length() < 1e-6);
    // rotateY 90 turns the camera's -Z view to -X: a left turn of 90 degrees.
    assert!((pose.yaw - std::f32::consts::FRAC_PI_2).abs() < 1e-5, "{pose:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unreadable_files_give_errors_naming_the_file() {
    let dir = temp_dir("errors");
    let missing = dir.join("nope.usda");
    let e = usd::load(&missing).unwrap_err().to_string();
    assert!(e.contains("nope.usda"), "{e}");
    let garbage = dir.join("garbage.usda");
    std::fs::write(&garbage, "#usda 1.0\ndef Xform \"A\" { double3 xformOp:translate = (1, \n").unwrap();
    let e = usd::load(&garbage).unwrap_err().to_string();
    assert!(e.contains("garbage.usda"), "{e}");
    let binary = dir.join("bad.usdc");
    std::fs::write(&binary, b"PXR-USDC\x00\x07\x00\x00garbage garbage").unwrap();
    let e = usd::load(&binary).unwrap_err().to_string();
    assert!(e.contains("bad.usdc"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Default-time reads as USD does them: a default next to time samples wins, samples alone
/// give no value (the op is identity, the mesh without points is skipped, both reported).
#[test]
fn time_sampled_xforms_become_moving_subjects() {
    let dir = temp_dir("time");
    let path = dir.join("time.usda");
    std::fs::write(
        &path,
        r#"#usda 1.0
(
    metersPerUnit = 1
    startTimeCode = 1
    endTimeCode = 10
)
def Xform "Both"
{
    double3 xformOp:translate = (1, 2, 3)
    double3 xformOp:translate.timeSamples = { 1: (10, 0, 0), 10: (20, 0, 0) }
    uniform token[] xformOpOrder = ["xformOp:translate"]
    def Mesh "Tri"
    {
        point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
    }
}
def Xform "SamplesOnly"
{
    double3 xformOp:translate.timeSamples = { 1: (10, 0, 0), 10: (20, 0, 0) }
    uniform token[] xformOpOrder = ["xformOp:translate"]
    def Mesh "Tri"
    {
        point3f[] points = [(0,0,5), (1,0,5), (0,1,5)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
    }
}
def Mesh "SampledPoints"
{
    point3f[] points.timeSamples = { 1: [(0,0,0), (1,0,0), (0,1,0)] }
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
}
"#,
    )
    .unwrap();
    let scene = usd::load(&path).unwrap();
    // Prims with time-sampled xform ops move: each is a subject, its meshes its parts,
    // sampled at time code / timeCodesPerSecond (24 by default) seconds.
    let subject = |n: &str| scene.subjects.iter().find(|s| s.name == n).unwrap_or_else(|| panic!("no subject {n}: {:?}", scene.subjects.iter().map(|s| &s.name).collect::<Vec<_>>()));
    let first_point = |n: &str, t: f32| subject(n).posed_meshes(t)[0].positions[0];
    assert!((first_point("Both", 1.0 / 24.0) - glam::Vec3::new(10.0, 0.0, 0.0)).length() < 1e-4);
    assert!((first_point("Both", 10.0 / 24.0) - glam::Vec3::new(20.0, 0.0, 0.0)).length() < 1e-4);
    assert!((first_point("Both", 5.5 / 24.0) - glam::Vec3::new(15.0, 0.0, 0.0)).length() < 1e-3, "halfway between the samples");
    assert!((first_point("SamplesOnly", 1.0 / 24.0) - glam::Vec3::new(10.0, 0.0, 5.0)).length() < 1e-4);
    assert!(scene.meshes.iter().all(|m| !m.name.starts_with("/Both") && !m.name.starts_with("/SamplesOnly")), "moving meshes leave the static scene");
    assert!(scene.meshes.iter().all(|m| m.name != "/SampledPoints"));
    let warnings = scene.metadata.warnings.join("\n");
    assert!(warnings.contains("/SampledPoints: mesh skipped: points has only time samples"), "{warnings}");
    let _ = std::fs::remove_dir_all(&dir);
}
