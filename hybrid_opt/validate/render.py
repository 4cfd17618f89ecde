"""Pictures of a validation scene: a rendered frame and a short GIF of the contact.

MuJoCo renders offscreen through OpenGL; with ``MUJOCO_GL=egl`` (the default set by
:func:`hybrid_opt.validate.engine.require_mujoco`) it works headless on Mesa's software
rasteriser, about 1-3 s for a 640 x 480 frame on a laptop-class core. Where no GL context
can be made, :func:`gl_available` says why and the callers (the report, the notebook) show
the plots without the pictures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hybrid_opt.validate.engine import require_mujoco

__all__ = ["gl_available", "render_frames", "save_frame", "save_gif"]


def gl_available() -> tuple[bool, str]:
    """Whether MuJoCo can render here (``(True, backend)``), else ``(False, why)``."""
    mj = require_mujoco()
    import os

    try:
        model = mj.MjModel.from_xml_string("<mujoco><worldbody><geom size='.1'/>"
                                           "</worldbody></mujoco>")
        with mj.Renderer(model, 8, 8) as r:
            r.update_scene(mj.MjData(model))
            r.render()
    except Exception as exc:  # noqa: BLE001 - any GL failure means: no pictures
        return False, f"no OpenGL for MuJoCo (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): " \
                      f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
    return True, os.environ.get("MUJOCO_GL", "")


def _camera(mj, scene):
    cam = mj.MjvCamera()
    if scene.kind == "arm":
        top = scene.info["table_top"]
        cam.lookat[:] = [0.2, 0.0, top + 0.2]
        cam.distance, cam.azimuth, cam.elevation = 1.3, 140.0, -20.0
    else:
        cam.lookat[:] = [0.05, 0.0, 0.05]
        cam.distance, cam.azimuth, cam.elevation = 0.6, 90.0, -10.0
    return cam


def render_frames(scene, qpos_list, width: int = 640, height: int = 480) -> list[np.ndarray]:
    """RGB frames of ``scene`` at each full ``qpos`` of ``qpos_list``.

    Parameters
    ----------
    scene : Scene
        The scene to draw.
    qpos_list : iterable of array_like
        Full ``qpos`` vectors (``model.nq`` entries each), one per frame.
    width, height : int
        Frame size (pixels).
    """
    mj = require_mujoco()
    data = mj.MjData(scene.model)
    cam = _camera(mj, scene)
    frames = []
    with mj.Renderer(scene.model, height, width) as r:
        for qpos in qpos_list:
            data.qpos[:] = qpos
            mj.mj_forward(scene.model, data)
            r.update_scene(data, camera=cam)
            frames.append(r.render().copy())
    return frames


def save_frame(frame: np.ndarray, path) -> None:
    """Write one RGB frame as PNG.

    Parameters
    ----------
    frame : numpy.ndarray
        An RGB image, ``(height, width, 3)`` of ``uint8``.
    path : str or pathlib.Path
        The PNG file written.
    """
    from PIL import Image

    Image.fromarray(frame).save(Path(path), format="PNG")


def save_gif(frames, path, seconds_per_frame: float = 0.1) -> None:
    """Write RGB frames as a looping GIF.

    Parameters
    ----------
    frames : sequence of numpy.ndarray
        RGB images, ``(height, width, 3)`` of ``uint8``, at least one.
    path : str or pathlib.Path
        The GIF file written.
    seconds_per_frame : float
        Display time of each frame (s).
    """
    from PIL import Image

    imgs = [Image.fromarray(f) for f in frames]
    imgs[0].save(Path(path), format="GIF", save_all=True, append_images=imgs[1:],
                 duration=int(1000 * seconds_per_frame), loop=0)
