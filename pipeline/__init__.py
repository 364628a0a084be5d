"""grasplat's library: every stage's work as functions of plain arguments.

MuJoCo picks its off-screen GL backend when first imported: OSMesa (software) unless MUJOCO_GL, or the
PYOPENGL_PLATFORM the renderer uses (e.g. egl on a GPU machine), names another.
"""

import os

os.environ.setdefault("MUJOCO_GL", os.environ.get("PYOPENGL_PLATFORM", "osmesa"))
