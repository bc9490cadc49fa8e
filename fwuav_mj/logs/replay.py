"""Plots and video of logged runs (``fwuav replay``, ``fwuav compare``).

Plots follow the panels of thesis Figs 5.4, 5.11 and 5.12 (forces, moments,
angular velocity, Euler angles, inertial velocity, position, AoA, airspeed),
plus flap angle and flapping power. Body axes are MuJoCo's (x nose, y left,
z up); Euler angles, AoA and airspeed are aerospace quantities.

The video re-poses the compiled MJCF stored in the log at each frame from the
logged qpos and renders it with mujoco.Renderer (MUJOCO_GL=egl works on the
CPU with Mesa).
"""
from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fwuav_mj.errors import InputError

if TYPE_CHECKING:
    import mujoco

    from fwuav_mj.logs.reader import Run, Topic

Panel = tuple[str, str, list[tuple[str, str, tuple[str, ...]]], str]

# Panels of one cycle's shape: drawn over the last CYCLE_PLOT_CYCLES flap cycles only.
CYCLE_PANELS = ("flap_angle.png", "flap_power.png", "tail.png")
CYCLE_PLOT_CYCLES = 4
PANELS = [
    # (file, title, [(topic, field, labels)], y label)
    ("fig5_forces.png", "Total force on the vehicle, body axes (Figs 5.4, 5.11)",
     [("/state", "force_b_N", ("Fx", "Fy", "Fz"))], "N"),
    ("fig5_moments.png", "Aerodynamic moment about the CG, body axes (Figs 5.4, 5.11)",
     [("/state", "moment_b_Nm", ("Mx", "My", "Mz"))], "N m"),
    ("fig5_angular_velocity.png", "Angular velocity, body axes (Figs 5.4, 5.12)",
     [("/state", "omega_b_radps", ("p", "q (y left)", "r"))], "rad/s"),
    ("fig5_euler.png", "Euler angles, roll and yaw unwrapped (Figs 5.4, 5.12)",
     [("/state", "euler_deg", ("roll", "pitch", "yaw"))], "deg"),
    ("fig5_inertial_velocity.png", "Velocity, world axes (x fwd, z up) (Figs 5.4, 5.12)",
     [("/state", "vel_w_mps", ("Vx", "Vy", "Vz"))], "m/s"),
    ("fig5_position.png", "Position of the CG, world axes (Figs 5.4, 5.12)",
     [("/state", "position_w_m", ("x", "y"))], "m"),
    ("fig5_altitude.png", "Altitude of the CG (Figs 5.4, 5.12)", [("/state", "altitude_m", ("h",))], "m"),
    ("fig5_aoa.png", "Angle of attack (Fig 5.12)", [("/state", "aoa_deg", ("alpha",))], "deg"),
    ("fig5_airspeed.png", "Airspeed V (Fig 5.12)", [("/state", "airspeed_mps", ("V",))], "m/s"),
    ("flap_angle.png", "Flap angle, last cycles", [("/wings", "flap_angle_rad", ("left", "right")),
                                      ("/wings", "phi_rad", ("commanded",))], "rad"),
    ("flap_power.png", "Flapping power (both wings), last cycles", [("/wings", "power_W", ("power",))], "W"),
    ("tail.png", "Tail angle (aero, eq 5.15) and setting, last cycles", [("/tail", "angle_deg", ("theta_t",)),
                                                           ("/tail", "joint_angle_deg", ("setting",))], "deg"),
]


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_runs(runs: list[Run], labels: list[str], out_dir: str | Path,
              panels: list[Panel] = PANELS) -> list[Path]:
    """One PNG per panel; several runs are overlaid (compare)."""
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fname, title, series, ylabel in panels:
        fig, ax = plt.subplots(figsize=(8, 3.8))
        drawn = False
        for r_i, (run, label) in enumerate(zip(runs, labels)):
            for topic, field, names in series:
                if topic not in run.topics or field not in run[topic].fields:
                    continue
                t = run[topic].t_s
                y = run[topic][field]
                y = y[:, None] if y.ndim == 1 else y
                if field == "euler_deg":   # roll and yaw jump by 360 (and 180 past +-90 deg pitch)
                    y = np.column_stack([np.degrees(np.unwrap(np.radians(y[:, 0]))), y[:, 1],
                                         np.degrees(np.unwrap(np.radians(y[:, 2])))])
                if fname in CYCLE_PANELS:
                    keep = t >= t[-1] - CYCLE_PLOT_CYCLES / max(run.config.get("freq_hz", 1.0), 1e-9)
                    t, y = t[keep], y[keep]
                for k in range(min(y.shape[1], len(names))):
                    style = "-" if r_i == 0 else "--"
                    name = names[k] if len(runs) == 1 else f"{names[k]} ({label})"
                    ax.plot(t, y[:, k], style, lw=0.8, label=name)
                    drawn = True
        if not drawn:
            plt.close(fig)
            continue
        ax.set(title=title, xlabel="time (s)", ylabel=ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        fig.tight_layout()
        p = out / fname
        fig.savefig(p, dpi=100)
        plt.close(fig)
        paths.append(p)
    return paths


def model_from_run(run: Run) -> mujoco.MjModel:
    """The flown model stored in the log: the exact binary model (.mjb) when
    present, else the compiled MJCF (numbers rounded to 6 digits)."""
    import tempfile

    import mujoco
    mjb = run.attachments.get("cleo11_compiled.mjb")
    if mjb is not None:
        with tempfile.NamedTemporaryFile(suffix=".mjb") as fh:
            fh.write(mjb)
            fh.flush()
            return mujoco.MjModel.from_binary_path(fh.name)
    xml = run.attachments.get("cleo11_compiled.xml")
    if xml is None:
        raise InputError(f"log {run.path.name}: has no compiled model attachment")
    return mujoco.MjModel.from_xml_string(xml.decode())


def repose(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray) -> None:
    """Put the model at a logged qpos (kinematics only)."""
    import mujoco
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


GL_PACKAGES = "apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri"


def _gl_error(exc: BaseException) -> InputError:
    gl = os.environ.get("MUJOCO_GL", "egl")
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return InputError(f"video: no working OpenGL for headless rendering with MUJOCO_GL={gl} ({first[:160]}); "
                      f"install Mesa EGL ({GL_PACKAGES}) and use MUJOCO_GL=egl")


def _renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """mujoco.Renderer, or an InputError saying which packages to install."""
    try:
        import mujoco
        with warnings.catch_warnings():   # GLFW warns on stderr before it fails (no display)
            warnings.simplefilter("ignore")
            return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:   # FatalError, OpenGL's NullFunctionError, a bad MUJOCO_GL: no GL here
        raise _gl_error(exc) from None


MARK_SPACING_M = 2.0    # the video's world-fixed marks: spacing, reach and drop below the start
MARK_REACH = 6
MARK_DROP_M = 1.5


def add_ground_marks(scene: mujoco.MjvScene, centre_w_m: np.ndarray, z_m: float) -> None:
    """Small spheres on a world-fixed grid around the vehicle (at height
    z_m), so that its motion shows in a video whose camera follows it."""
    import mujoco
    base = np.round(np.asarray(centre_w_m[:2]) / MARK_SPACING_M) * MARK_SPACING_M
    size, rgba, eye = np.array([0.03, 0.0, 0.0]), np.array([0.2, 0.25, 0.3, 1.0]), np.eye(3).ravel()
    for i in range(-MARK_REACH, MARK_REACH + 1):
        for j in range(-MARK_REACH, MARK_REACH + 1):
            if scene.ngeom >= scene.maxgeom:
                return
            pos = np.array([base[0] + i * MARK_SPACING_M, base[1] + j * MARK_SPACING_M, z_m])
            mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, size, pos, eye, rgba)
            scene.ngeom += 1


def _overlay_lines(state: Topic, i: int) -> list[str]:
    return [f"t {state.t_s[i]:6.2f} s", f"V {state['airspeed_mps'][i]:5.2f} m/s",
            f"h {state['altitude_m'][i]:6.1f} m", f"pitch {state['euler_deg'][i, 1]:+5.1f} deg"]


def overlay(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """The frame (h, w, 3) uint8 with a few lines of text in its top-left corner."""
    from PIL import Image, ImageDraw
    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    draw.rectangle((4, 4, 150, 8 + 14 * len(lines)), fill=(255, 255, 255))
    for k, text in enumerate(lines):
        draw.text((8, 6 + 14 * k), text, fill=(0, 0, 0))
    return np.asarray(img)


def render_video(run: Run, path: str | Path, fps: int = 30, width: int = 640, height: int = 480, camera: str = "track",
                 progress: Callable[[int, int], None] | None = None) -> int:
    """Render the logged flight to an mp4; returns the number of frames."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import imageio_ffmpeg
    try:
        import mujoco
    except RuntimeError as exc:   # an invalid MUJOCO_GL value fails the import
        raise _gl_error(exc) from None

    model = model_from_run(run)
    data = mujoco.MjData(model)
    state = run["/state"]
    t, qpos = state.t_s, state["qpos"]
    frames_t = np.arange(t[0], t[-1] + 1e-9, 1.0 / fps)
    idx = np.clip(np.searchsorted(t, frames_t), 0, t.size - 1)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    marks_z_m = float(state["altitude_m"][0]) - MARK_DROP_M   # a world-fixed grid below the start
    with _renderer(model, width, height) as renderer:
        writer = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps, macro_block_size=8,
                                             quality=7)
        writer.send(None)
        try:
            for n, i in enumerate(idx):
                repose(model, data, qpos[i])
                renderer.update_scene(data, camera=camera)
                add_ground_marks(renderer.scene, state["position_w_m"][i], marks_z_m)
                frame = overlay(renderer.render(), _overlay_lines(state, i))
                writer.send(np.ascontiguousarray(frame))
                if progress is not None:
                    progress(n + 1, idx.size)
        finally:
            writer.close()
    return int(idx.size)
