"""tactile_arm: a simulated whole-body tactile robot arm with a safety loop on touch."""

import os

# The package never renders with MuJoCo's OpenGL (the TacLink cameras are its own renderer).
# Without MUJOCO_GL, `import mujoco` probes for GLFW by running a Python child process at every
# node start: about 50 ms, and a Ctrl-C at that moment reaches the child in the node's process
# group, which prints a KeyboardInterrupt traceback. A user's own MUJOCO_GL is kept.
os.environ.setdefault('MUJOCO_GL', 'disable')
