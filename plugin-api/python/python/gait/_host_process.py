"""Keeps the renderer from breaking libraries that bring their own LLVM, in a process
`gait` shares with them (docs/architecture.md § Hardening).

The cause: when the renderer opens its device, wgpu probes every backend it was built
with. Its OpenGL probe initializes EGL, and Mesa's EGL loads its GL driver
(`swrast_dri.so`) with `dlopen(RTLD_GLOBAL)`, which puts the driver and its dependency,
the system's `libLLVM-N.so`, into the process's global symbol scope. (The Vulkan
driver the renderer actually uses, lavapipe, is loaded by the Vulkan loader with
`RTLD_LOCAL`; its LLVM stays private.) Every library loaded after that resolves its
symbols against the global scope first. Triton's `libtriton.so` contains a different
LLVM and exports its symbols without a version, so loaded afterwards (PyTorch imports
it from `torch.optim`, e.g. for Stable-Baselines3's SAC) its own static constructors
call the system LLVM's `llvm::cl::Option::addArgument` with its own objects: a crash
in `llvm::StringMapImpl::LookupBucketFor`.

The fix here is the load order: relocations are resolved when a library is loaded
(`RTLD_NOW`), so a `libtriton.so` loaded before the system LLVM turns global stays
bound to its own LLVM for good, and the system LLVM, loaded later, binds to itself
(triton is `RTLD_LOCAL`, so not in the global scope). Before the first scene reaches
the renderer, `prepare_renderer` loads the `libtriton` that `import triton` would load
(the same file, so Python's later import reuses it), found without importing triton or
torch. Nothing is done when triton is not installed or already loaded, or off Linux
(triton ships for Linux; macOS and Windows bind symbols per library).
"""

import importlib.machinery
import importlib.util
import os
import sys
import warnings
from pathlib import Path
from typing import List, Optional

_prepared = False
# The handles of what was loaded: a library stays loaded while referenced.
_loaded: List[object] = []


def _triton_library() -> Optional[Path]:
    """The file `import triton._C.libtriton` would load, or None without triton."""
    try:
        spec = importlib.util.find_spec("triton")  # a top-level name: imports nothing
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    for root in spec.submodule_search_locations:
        # The suffixes in the order Python's path finder tries them.
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            candidate = Path(root) / "_C" / f"libtriton{suffix}"
            if candidate.is_file():
                return candidate
    return None


def prepare_renderer() -> None:
    """Called by the native module before a scene is handed to the renderer; only the
    first call does anything. Never raises: a library that cannot be pre-loaded is
    reported as a RuntimeWarning, and the scene loads as before."""
    global _prepared
    if _prepared:
        return
    _prepared = True
    if not sys.platform.startswith("linux") or "triton._C.libtriton" in sys.modules:
        return
    path = _triton_library()
    if path is None:
        return
    import ctypes  # only here: `import gait` stays light without triton

    try:
        _loaded.append(ctypes.CDLL(str(path), mode=os.RTLD_NOW | os.RTLD_LOCAL))
    except OSError as e:
        warnings.warn(f"gait: cannot pre-load {path} before the renderer opens ({e}); importing triton after loading a scene may crash (docs/architecture.md § Hardening)", RuntimeWarning, stacklevel=3)
