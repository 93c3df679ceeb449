"""`gait` inside other people's processes (docs/architecture.md § Hardening): libraries
that bring their own LLVM (triton, which PyTorch imports from `torch.optim`) keep
working after a scene reached the renderer, and a Stable-Baselines3 agent trains on
`gait.TourEnv` as an RL user would train it.

Each case runs in a fresh interpreter: the hazard is the order in which native
libraries enter the process, and a crash must fail one test, not the session.
"""

import importlib.util
import os
import platform
import signal
import subprocess
import sys
import textwrap

import pytest

gait = pytest.importorskip("gait")


def _require_triton():
    """Triton ships for Linux on x86-64 and aarch64 (torch depends on it there); only
    elsewhere is its absence a reason to skip."""
    if importlib.util.find_spec("triton") is not None:
        return
    if sys.platform.startswith("linux") and platform.machine() in ("x86_64", "aarch64"):
        pytest.fail("triton is not installed; install tests/requirements.txt (torch brings it)")
    pytest.skip(f"triton has no wheels for {sys.platform}/{platform.machine()}")


def _run(code: str, timeout: float):
    """Runs `code` in a fresh interpreter; returns the completed process."""
    env = dict(os.environ, PYTHONFAULTHANDLER="1")
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout, env=env)


def _describe(proc) -> str:
    how = f"signal {signal.Signals(-proc.returncode).name}" if proc.returncode < 0 else f"exit {proc.returncode}"
    return f"{how}\n--- stdout\n{proc.stdout[-3000:]}\n--- stderr\n{proc.stderr[-6000:]}"


def test_import_gait_stays_light():
    # The protection finds triton without importing it (or torch), and only when a
    # scene is loaded; `import gait` itself loads neither.
    proc = _run(
        """
        import sys
        import gait
        assert "torch" not in sys.modules and "triton" not in sys.modules, sorted(m for m in sys.modules if m.split(".")[0] in ("torch", "triton"))
        gait.Scene.load("builtin:room", aesthetic_size=32)
        assert "torch" not in sys.modules and "triton" not in sys.modules, sorted(m for m in sys.modules if m.split(".")[0] in ("torch", "triton"))
        print("light")
        """,
        timeout=180,
    )
    assert proc.returncode == 0 and "light" in proc.stdout, _describe(proc)


def test_triton_imports_after_a_scene_was_rendered():
    _require_triton()
    proc = _run(
        """
        import gait
        scene = gait.Scene.load("builtin:room", aesthetic_size=32)
        views = scene.render([scene.sample_pose(1)], 32)
        assert views["rgb"].std() > 0
        import triton
        import triton._C.libtriton as lib
        print("triton", triton.__version__, lib.__name__)
        """,
        timeout=300,
    )
    assert proc.returncode == 0 and "triton " in proc.stdout, _describe(proc)


def test_triton_imports_after_a_scene_from_arrays():
    # The other way a scene reaches the renderer.
    _require_triton()
    proc = _run(
        """
        import numpy as np
        import gait
        positions = np.array([[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2], [0, 2, 0]], np.float32)
        scene = gait.Scene.from_arrays(positions, [[0, 1, 2], [0, 2, 3], [0, 1, 4]])
        import triton
        print("triton", triton.__version__)
        """,
        timeout=300,
    )
    assert proc.returncode == 0 and "triton " in proc.stdout, _describe(proc)


def test_renderer_keeps_the_system_llvm_out_of_the_global_scope():
    # The cause itself: after a scene is rendered, no LLVM is visible through the
    # process's global symbol scope (dlopen(NULL) searches exactly that), so no library
    # loaded later, triton or another, can bind to it.
    if not sys.platform.startswith("linux"):
        pytest.skip("a process-wide symbol scope is an ELF (Linux) matter")
    proc = _run(
        """
        import ctypes
        import gait
        scene = gait.Scene.load("builtin:room", aesthetic_size=32)
        scene.render([scene.sample_pose(1)], 32)
        visible = hasattr(ctypes.CDLL(None), "LLVMContextCreate")
        mapped = sorted({line.split()[-1] for line in open("/proc/self/maps") if "LLVM" in line or "_dri.so" in line})
        print("global LLVM:", visible, mapped)
        raise SystemExit(1 if visible else 0)
        """,
        timeout=180,
    )
    assert proc.returncode == 0, _describe(proc)


def test_stable_baselines3_sac_learns_on_tour_env():
    # An RL user's first run: SAC builds Adam optimizers, which import torch._dynamo and
    # with it triton, after TourEnv loaded and rendered the scene.
    _require_triton()
    pytest.importorskip("stable_baselines3")
    proc = _run(
        """
        import sys
        import gait
        from stable_baselines3 import SAC
        from stable_baselines3.common.env_checker import check_env

        # 36 px is the smallest image SB3's NatureCNN takes; the judge's views at 32 px.
        env = gait.TourEnv("builtin:room", observation_size=36, aesthetic_size=32)
        check_env(env, warn=True)
        model = SAC("MultiInputPolicy", env, buffer_size=1_000, learning_starts=100, batch_size=16, train_freq=4, gradient_steps=1, seed=0, device="cpu", verbose=0)
        model.learn(total_timesteps=200)
        assert model.num_timesteps == 200, model.num_timesteps
        assert "triton" in sys.modules, "SAC's optimizers did not import triton: the case is not exercised"
        action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
        assert action.shape == (5,)
        print("learned", model.num_timesteps)
        """,
        timeout=900,
    )
    assert proc.returncode == 0 and "learned 200" in proc.stdout, _describe(proc)
