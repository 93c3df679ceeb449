//! WGSL for one combination of outputs: the common shader plus a generated fragment
//! entry point that writes only the requested targets.

use super::Outputs;

const COMMON: &str = include_str!("shader.wgsl");

/// One vertex output: WGSL type, interpolation attribute and the expression `vs_main`
/// assigns (over `v: VsIn`, `cam: View` and `m: MeshInfo`).
struct Varying {
    name: &'static str,
    ty: &'static str,
    flat: bool,
    value: &'static str,
}

/// The full shader module source for `outputs` (at least one output set), for meshes
/// with a base-color texture when `textured`; with `depth_as_bits` the depth output is
/// the `u32` bit pattern of the f32 depth (for adapters that cannot render to
/// `R32Float`: the values read back are the same).
///
/// The vertex stage passes on only what the fragment stage of these outputs reads: on a
/// CPU rasterizer every varying costs triangle setup work, which is most of the cost of
/// small views.
pub(crate) fn source(outputs: Outputs, textured: bool, depth_as_bits: bool) -> String {
    let mut varyings = Vec::new();
    let mut fields = String::new();
    let mut writes = String::new();
    let mut location = 0;
    if outputs.color {
        varyings.push(Varying { name: "normal", ty: "vec3<f32>", flat: false, value: "v.normal.xyz" });
        varyings.push(Varying { name: "base_color", ty: "vec4<f32>", flat: true, value: "m.base_color" });
        varyings.push(Varying { name: "emissive", ty: "vec3<f32>", flat: true, value: "m.emissive" });
        // Untextured meshes skip the texture fetch; their albedo is the same either way
        // (factor × 1.0).
        let albedo = if textured {
            varyings.push(Varying { name: "uv", ty: "vec2<f32>", flat: false, value: "v.uv" });
            varyings.push(Varying { name: "layer", ty: "i32", flat: true, value: "m.layer" });
            "in.base_color * textureSample(base_tex, base_samp, in.uv, max(in.layer, 0))"
        } else {
            "in.base_color"
        };
        fields.push_str(&format!("    @location({location}) color: vec4<f32>,\n"));
        writes.push_str(&format!("    out.color = shade(in.normal, {albedo}, in.emissive, front);\n"));
        location += 1;
    }
    if outputs.depth {
        varyings.push(Varying { name: "view_depth", ty: "f32", flat: false, value: "-dot(cam.view_z, p)" });
        if depth_as_bits {
            fields.push_str(&format!("    @location({location}) depth: u32,\n"));
            writes.push_str("    out.depth = bitcast<u32>(in.view_depth);\n");
        } else {
            fields.push_str(&format!("    @location({location}) depth: f32,\n"));
            writes.push_str("    out.depth = in.view_depth;\n");
        }
        location += 1;
    }
    if outputs.ids {
        varyings.push(Varying { name: "instance_id", ty: "u32", flat: true, value: "m.instance_id" });
        fields.push_str(&format!("    @location({location}) id: u32,\n"));
        writes.push_str("    out.id = in.instance_id;\n");
    }
    let mut vs_fields = String::new();
    let mut vs_writes = String::new();
    for (i, v) in varyings.iter().enumerate() {
        let flat = if v.flat { " @interpolate(flat)" } else { "" };
        vs_fields.push_str(&format!("    @location({i}){flat} {}: {},\n", v.name, v.ty));
        vs_writes.push_str(&format!("    out.{} = {};\n", v.name, v.value));
    }
    format!(
        "{COMMON}
struct VsOut {{
    @builtin(position) clip: vec4<f32>,
{vs_fields}}};

@vertex
fn vs_main(v: VsIn, @builtin(instance_index) view: u32) -> VsOut {{
    let cam = views[view];
    let p = vec4<f32>(v.position, 1.0);
    let m = meshes[v.mesh];
    var out: VsOut;
    out.clip = cam.view_proj * p;
{vs_writes}    return out;
}}

struct FsOut {{
{fields}}};

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> FsOut {{
    var out: FsOut;
{writes}    return out;
}}
"
    )
}
