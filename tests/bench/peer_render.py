"""Peer benchmark: views per second of gait's renderer against raw OpenGL (moderngl) on
the same Mesa, same scene, same poses, in one run, interleaved.

    pip install -r tests/bench/requirements.txt     # moderngl, into the venv with gait
    python tests/bench/peer_render.py               # the living room, 84 and 240 px
    python tests/bench/peer_render.py --scene builtin:apartment --rounds 5

Both draw the scene's triangles (`gait.Scene.geometry()`) with a depth test and
back-face culling, Lambert-shaded per-vertex base colors, RGB out, `--batch` views per
readback (moderngl: one viewport per view in one tall framebuffer, then one read;
gait: one `Scene.render` call). gait is timed at full detail and with the observations'
levels of detail (0.5 px). On a machine without a GPU both run on llvmpipe: moderngl
through Mesa's OpenGL, gait through Mesa's Vulkan (lavapipe), the same LLVM rasterizer.
Prints a markdown table (docs/benchmarks.md § Performance) and the median ratios.
"""

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import gait

ROOT = Path(__file__).resolve().parents[2]
LIVING_ROOM = ROOT.parent / "shared/scenes/living-room/furnished_living_room.gltf"

VERTEX = """
#version 330
uniform mat4 view_proj;
in vec3 position;
in vec3 normal;
in vec4 color;
out vec3 v_normal;
out vec4 v_color;
void main() {
    gl_Position = view_proj * vec4(position, 1.0);
    v_normal = normal;
    v_color = color;
}
"""

FRAGMENT = """
#version 330
in vec3 v_normal;
in vec4 v_color;
out vec4 f_color;
void main() {
    vec3 light = normalize(vec3(0.4, 1.0, 0.3));
    float lambert = max(dot(normalize(v_normal), light), 0.0);
    f_color = vec4(v_color.rgb * (0.35 + 0.65 * lambert), 1.0);
}
"""


def perspective(vertical_fov, aspect, near, far):
    f = 1.0 / np.tan(vertical_fov / 2)
    return np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0], [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]], dtype=np.float64)


class ModernGl:
    """The scene in a standalone EGL context: one VBO, one IBO, one tall framebuffer."""

    def __init__(self, scene, size, batch):
        import moderngl

        self.ctx = moderngl.create_standalone_context(backend="egl")
        self.renderer = self.ctx.info["GL_RENDERER"]
        g = scene.geometry()
        vertices = np.hstack([g["positions"], g["normals"], g["base_color"]]).astype("f4")
        self.program = self.ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
        vbo = self.ctx.buffer(vertices.tobytes())
        ibo = self.ctx.buffer(g["indices"].astype("u4").tobytes())
        self.vao = self.ctx.vertex_array(self.program, [(vbo, "3f 3f 4f", "position", "normal", "color")], index_buffer=ibo, index_element_size=4)
        self.size, self.batch = size, batch
        self.fbo = self.ctx.simple_framebuffer((size, size * batch), components=4)
        lo, hi = (np.array(c) for c in scene.bounds)
        self.far = float(np.linalg.norm(hi - lo)) * 1.01 + 1.0
        self.projection = perspective(gait.VERTICAL_FOV, 1.0, 0.05, self.far)

    def render(self, poses):
        import moderngl

        self.fbo.use()
        self.ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.fbo.clear(0.0, 0.0, 0.0, 1.0)
        for i, m in enumerate(gait.camera_matrices(poses)):
            # Camera-to-world with the translation in the last row: transpose for columns.
            view = np.linalg.inv(np.asarray(m, dtype=np.float64).T)
            self.program["view_proj"].write((self.projection @ view).T.astype("f4").tobytes())
            self.ctx.viewport = (0, i * self.size, self.size, self.size)
            self.vao.render(moderngl.TRIANGLES)
        data = self.fbo.read(components=3)
        return np.frombuffer(data, np.uint8).reshape(self.batch, self.size, self.size, 3)[: len(poses)]


def views_per_second(render, poses, batch):
    t0 = time.perf_counter()
    for start in range(0, len(poses), batch):
        render(poses[start : start + batch])
    return len(poses) / (time.perf_counter() - t0)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default=str(LIVING_ROOM), help="a scene file or builtin: name (default: the shared living room)")
    parser.add_argument("--sizes", default="84,240", help="image sides in pixels, comma-separated")
    parser.add_argument("--batch", type=int, default=64, help="views per readback")
    parser.add_argument("--views", type=int, default=512, help="views timed per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds")
    args = parser.parse_args()

    scene = gait.Scene.load(args.scene)
    poses = np.array([scene.sample_pose(seed) for seed in range(args.views)], dtype=np.float32)
    print(f"scene {scene.name}: {scene.triangle_count} triangles; {args.views} random valid poses, 60° field of view, batch {args.batch}")
    rows, ratios = [], {}
    for size in (int(s) for s in args.sizes.split(",")):
        peer = ModernGl(scene, size, args.batch)
        ours = {
            "gait (0.5 px levels of detail)": lambda p, s=size: scene.render(p, s, lod_error_px=0.5),
            "gait (full detail)": lambda p, s=size: scene.render(p, s),
        }
        # Warm up both (shader compilation, buffers).
        peer.render(poses[: args.batch])
        for render in ours.values():
            render(poses[: args.batch])
        for r in range(args.rounds):
            peer_rate = views_per_second(peer.render, poses, args.batch)
            for name, render in ours.items():
                rate = views_per_second(render, poses, args.batch)
                ratios.setdefault((size, name), []).append(rate / peer_rate)
                rows.append((size, r + 1, name, rate, peer_rate))
    print(f"peer: moderngl {__import__('moderngl').__version__} on {peer.renderer}; gait on {gait.adapter_name()}")
    print()
    print("| size | round | renderer | views/s | moderngl views/s | ratio |")
    print("| ---: | ---: | --- | ---: | ---: | ---: |")
    for size, r, name, rate, peer_rate in rows:
        print(f"| {size}×{size} | {r} | {name} | {rate:,.0f} | {peer_rate:,.0f} | {rate / peer_rate:.2f}× |")
    print()
    for (size, name), values in ratios.items():
        print(f"{size}×{size}, {name}: median {statistics.median(values):.2f}× moderngl")


if __name__ == "__main__":
    main()
