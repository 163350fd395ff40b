"""Choose MuJoCo's OpenGL platform before MuJoCo is first imported.

MuJoCo picks its OpenGL platform when it is first imported; offscreen rendering on a machine
without a display needs EGL (the default, GLFW, needs a display). Only when nothing is set.
The package imports this module before any module that imports MuJoCo.
"""

from __future__ import annotations

import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"
