"""Importing pyrender safely: platform choice and the two known bugs of pyrender 0.1.45 under numpy 2/OSMesa.

Import pyrender only through `load_pyrender()`, before anything else imports OpenGL.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import os

import numpy as np


@functools.lru_cache(maxsize=1)
def load_pyrender():
    """The pyrender module, with PYOPENGL_PLATFORM defaulting to osmesa and both workarounds applied.

    - numpy 2 removed `np.infty`, which pyrender's Mesh.bounds still uses.
    - Under OSMesa, PyOpenGL's contextdata.getContext() returns a new ctypes object on every call, so
      pyrender's shader cache (keyed on it) misses every frame and leaks shaders; the context is
      normalised to its integer address.
    """
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    logging.getLogger("OpenGL").setLevel(logging.WARNING)  # its INFO lines are import-time chatter
    if not hasattr(np, "infty"):
        np.infty = np.inf
    from OpenGL import contextdata

    original = contextdata.getContext

    def get_context(context=None):
        found = original(context)
        return found if isinstance(found, int) else ctypes.cast(found, ctypes.c_void_p).value

    contextdata.getContext = get_context
    import pyrender

    return pyrender
