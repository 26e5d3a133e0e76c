"""Drawing and viewing runs: rendered animations with the robots' meshes, a browser viewer.

=================== ==================================================================
module              what it holds
=================== ==================================================================
``robot_geometry``  the robots' URDF parts (Pinocchio geometry) or code-built links
``meshes``          mesh files as coloured triangles (trimesh), cached on disk
``scene``           ``RunScene``: what is drawn at each sample of a run
``render``          MuJoCo's offscreen renderer (EGL or OSMesa)
``fallback``        the labelled matplotlib drawing where no OpenGL works
``overlay``         title, time and legend on a frame (Pillow)
``video``           MP4 (imageio-ffmpeg) and GIF (Pillow) encoding
``animation``       ``write_animation``: a scene to a video file
``viewer``          ``serve_run``: the interactive browser viewer (viser)
=================== ==================================================================
"""

from coopadapt.viz.animation import AnimationInfo, write_animation
from coopadapt.viz.scene import RunScene

__all__ = ["RunScene", "write_animation", "AnimationInfo"]
