// GAIT batch renderer. One view per instance index. `shader.rs` appends the vertex
// outputs, the entry points and the FsOut struct for the requested outputs (color,
// linear depth, instance id).

struct View {
    view_proj: mat4x4<f32>,
    // Third row of the view matrix: dot(view_z, p) is the camera-space z of world point p.
    view_z: vec4<f32>,
};

struct MeshInfo {
    base_color: vec4<f32>,
    emissive: vec3<f32>,
    layer: i32,
    instance_id: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
};

@group(0) @binding(0) var<storage, read> views: array<View>;
@group(0) @binding(1) var<storage, read> meshes: array<MeshInfo>;
@group(0) @binding(2) var base_tex: texture_2d_array<f32>;
@group(0) @binding(3) var base_samp: sampler;

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec4<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) mesh: u32,
};

// Key light (world space, pointing towards the light) and hemispheric ambient.
const KEY_DIR: vec3<f32> = vec3<f32>(0.3162, 0.8433, 0.4216);
const KEY_RADIANCE: f32 = 0.7;
const SKY: vec3<f32> = vec3<f32>(0.42, 0.42, 0.46);
const GROUND: vec3<f32> = vec3<f32>(0.20, 0.18, 0.16);

fn shade(normal: vec3<f32>, albedo: vec4<f32>, emissive: vec3<f32>, front: bool) -> vec4<f32> {
    var n = normalize(normal);
    // Back faces only reach here for double-sided materials: light them as seen.
    n = select(-n, n, front);
    let lambert = max(dot(n, KEY_DIR), 0.0) * KEY_RADIANCE;
    let ambient = mix(GROUND, SKY, 0.5 + 0.5 * n.y);
    return vec4<f32>(albedo.rgb * (ambient + vec3<f32>(lambert)) + emissive, 1.0);
}
