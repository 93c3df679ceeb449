import os

# The renderer finds lavapipe without a display; a stale runtime dir only adds warnings.
os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
