"""Reference aerodynamics of the two flapping wings from an unsteady vortex lattice method (UVLM).

This script is standalone (numpy and Ptera Software only; it needs neither fwuav_mj, numba
as a direct dependency, nor MuJoCo). It runs Ptera Software's unsteady ring vortex lattice
solver (``pterasoftware``, 5.1) on the flat-plate wings of ``models/cleo11`` and
``models/testwing`` with the fuselage held fixed, and writes the cycle-mean and last-cycle
lift and thrust at a few operating points to ``models/<vehicle>/uvlm_reference.json``. Our
lifting-line model is validated against those files (tests and ``fwuav validate``), so CI
does not need Ptera.

Run it from the repository root::

    pip install ".[uvlm]"
    python scripts/uvlm_reference.py --vehicle cleo11
    python scripts/uvlm_reference.py --vehicle testwing
    python scripts/uvlm_reference.py --vehicle cleo11 --convergence   # add the mesh / time-step study (hours at 48 panels)

The stored references were made with Ptera Software 5.1.0 (vortex cores off, 48 uniform spanwise
panels, DEFAULT_MESH)::

    python scripts/uvlm_reference.py --vehicle NAME
    python scripts/uvlm_reference.py --vehicle NAME --spanwise-study 12 24 48 --induced-drag-study 12 24 48

Ptera 5.1.0 pins ``mujoco<4`` while this project needs ``mujoco>=4.0.1``; so the ``[uvlm]`` extra installs
5.0.0 (no mujoco pin), which this script also runs. With vortex cores on, 5.0.0 ages its newest wake row 0
instead of one time step, which gave about 1 % more lift than 5.1.0 (3 Hz test-wing point: lift +1.1 %,
thrust +0.2 %); the age sets only the core's growth, so with cores off the two should agree (not re-checked).
To reproduce the stored files exactly, use 5.1.0 in a venv of its own (the script needs nothing from the
project)::

    python -m venv /tmp/uvlm && /tmp/uvlm/bin/pip install "pterasoftware==5.1.0"
    /tmp/uvlm/bin/python scripts/uvlm_reference.py --vehicle cleo11

Options: ``--out PATH`` (default ``models/<vehicle>/uvlm_reference.json``), ``--convergence``
(run the mesh and time-step study at the highest reduced frequency first and store its table),
``--chordwise``, ``--spanwise``, ``--steps-per-cycle``, ``--cycles`` (override the production
setting), ``--points`` (run only some of the operating points, by index),
``--induced-drag-study N ...`` (only: the static check's induced drag at these spanwise panel
counts, stored as ``induced_drag_study`` in the existing file; about 30 s, 1.5 and 5.5 min at 12, 24
and 48 panels), ``--spanwise-study N ...`` (only: the lowest and highest reduced frequency at these
spanwise panel counts, ``spanwise_study``), ``--vortex-core`` (keep Ptera's vortex cores).
The heavy numerical kernels run on one thread (``OMP_NUM_THREADS`` etc. default to
1 unless already set).

Geometry
--------
Two half wings, each a flat plate (zero camber, zero twist) lying in the body x-y plane at
flap angle 0 and hinged on the body x axis at y = 0 (no hinge offset: the roots meet on the
centre line). The quarter-chord line is straight and unswept along the span through the body
origin, i.e. a section of chord c has its leading edge at x = +c/4 and trailing edge at
x = -3c/4 (body x forward). Each half wing is a Ptera ``Wing`` made of ``spanwise + 1``
``WingCrossSection``\\ s with one spanwise panel between neighbours, so the planform is the
piecewise-linear interpolation of the chord law at those stations.

* cleo11: half span 0.4544 m; the thesis' station law (eqs 3.3-3.4) with a continuous
  station number s in [1, 51]: y(s) = 0.4544 sin(0.03142 (s - 1)) and
  c(s) = A s^5 + B s^4 + C s^3 + D s^2 + E s + F. The Ptera stations are uniform in y
  (``--spanwise-spacing uniform``, the default and the stored setting: y_j = y_tip j / N, the
  chord from the law at s(y_j)) or the thesis' own s_j = 1 + 50 j / N, j = 0..N (``sine``:
  sine spacing in y, finer at the tip).
* testwing: a rectangle, half span 0.45 m, chord 0.15 m, with the same spacings in y.

Both wings rotate rigidly about the hinge (the body x axis) by the flap angle phi_w(t), wing up
positive for both (mirror images), with the thesis' Fourier law (eq 3.1)
phi_w(t) = a0 + sum_k [a_k cos(k w t) + b_k sin(k w t)], w = 2 pi f. The law is passed to
Ptera exactly, as a custom ``spacing`` callable of the wing's x-rotation angle:
phi_w(t) = phi_w(0) + amp * g(w t), with g(x) = (phi_w(x / w) - phi_w(0)) / amp and amp half
the peak-to-peak flap angle (Ptera requires g(0) = 0 and a unit amplitude; a non-zero mean
is allowed). The wing at step 0 is the wing at t = 0 (near the top of the stroke).

Axes
----
Our body axes: x forward (nose), y left, z up. Ptera's geometry axes: x aft, y right, z up,
so a point (x, y, z) of ours is (-x, -y, z) in Ptera geometry axes (a rotation by 180 deg
about z). The right wing is a plain Ptera Wing (wing axes rotated about geometry +x by
+phi_w, which lifts its tip at +y_G); the left wing is the same Wing with ``mirror_only=True``
about the plane y_G = 0, so the same angle lifts its tip too. The airplane is fixed; the
freestream comes from Ptera's OperatingPoint with alpha (nose up, air from below), which in
Ptera geometry axes is V (cos alpha, 0, sin alpha), i.e. V (-cos alpha, 0, sin alpha) in ours,
as specified. The script sums the panel forces in Ptera geometry axes and projects them on
  lift direction   (sin a, 0, cos a) ours = (-sin a, 0,  cos a) Ptera geometry,
  thrust direction (cos a, 0, -sin a) ours = (-cos a, 0, -sin a) Ptera geometry,
which equals Ptera's wind-axes result (lift = -F_z,W, thrust = +F_x,W = -drag); the script
checks that.

Solver settings
---------------
The UVLM is run inviscid: Ptera's vortex-core model (a core of 3 % of the mean chord that grows
with the filament's age, a model of viscous cores) is turned off unless ``--vortex-core`` is given,
so every filament is a plain Biot-Savart line as in Katz & Plotkin's UVLM and in Ptera's own steady
ring VLM (``without_vortex_cores`` says why: the core biased the static lift by +2.6 % and put
the induced drag below Munk's minimum). Without cores the sine-spaced mesh cannot be refined
without bound: at 48 spanwise panels the tip panels are 0.24 mm wide and the flapping wing's
thrust shows spikes of -0.4 N (test wing, k = 0.04). Uniform spanwise panels converge at first
order and are the stored setting, 48 of them (``spanwise_study`` in the file: 12, 24 and 48,
about 2 % above the limit in thrust). The wake is prescribed (shed ring
vortices convect with the freestream; no wake roll-up); Ptera's free wake is O(wake^2) per step
and far slower.
Chordwise panels are uniform (Ptera's advice for unsteady runs). The run starts impulsively at
t = 0 and covers several flap cycles; the last cycle is stored and compared with the one
before it (``periodicity_error``).
"""

from __future__ import annotations

import os

# One thread for the numerical kernels (numba, BLAS), set before numpy / numba are imported.
for _name in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import datetime  # noqa: E402
import inspect  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass, replace  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
RHO_KGPM3 = 1.225

# Thesis eq 3.1 (rad).
FOURIER_A_RAD = (-0.009228, 0.4244, 0.0668, -0.01609)
FOURIER_B_RAD = (0.04015, -0.0109, 0.004194)

# Thesis eqs 3.3-3.4 (cleo11 planform).
SPAN_A_M, SPAN_B_RAD = 0.4544, 0.03142
CHORD_POLY_M = (-2.768e-9, 6.048e-7, -4.051e-5, 0.0009567, -0.007621, 0.2105)
NUM_THESIS_STATIONS = 51


@dataclass(frozen=True)
class Planform:
    """A half wing: stations from root to tip for a given number of spanwise panels."""

    name: str
    semi_span_m: float
    stations: Callable[[int, str], tuple[np.ndarray, np.ndarray]]  # n, spacing -> (y_m, chord_m), n + 1 values
    points: tuple[tuple[float, float, float], ...]  # (f Hz, V m/s, alpha deg)


SPANWISE_SPACINGS = ("uniform", "sine")


def _station_y(semi_span_m: float, n: int, spacing: str) -> np.ndarray:
    """n + 1 edge positions from root to tip: uniform in y, or sine (finer at the tip)."""
    j = np.arange(n + 1) / n
    return semi_span_m * (j if spacing == "uniform" else np.sin(0.5 * math.pi * j))


def cleo11_stations(n: int, spacing: str = "uniform") -> tuple[np.ndarray, np.ndarray]:
    """Thesis eqs 3.3-3.4: y = 0.4544 sin(0.03142 (s - 1)) and c(s) with a continuous station number s;
    sine spacing is s_j = 1 + 50 j / n (the thesis' own stations), uniform spacing s(y) at y_j = y_tip j / n."""
    y = _station_y(SPAN_A_M * math.sin(SPAN_B_RAD * (NUM_THESIS_STATIONS - 1)), n, spacing)
    s = 1.0 + np.arcsin(np.clip(y / SPAN_A_M, -1.0, 1.0)) / SPAN_B_RAD
    return y, np.polyval(CHORD_POLY_M, s)


def testwing_stations(n: int, spacing: str = "uniform") -> tuple[np.ndarray, np.ndarray]:
    """Rectangle 0.45 m x 0.15 m."""
    return _station_y(0.45, n, spacing), np.full(n + 1, 0.15)


PLANFORMS = {
    "cleo11": Planform(
        "cleo11",
        float(SPAN_A_M * math.sin(SPAN_B_RAD * (NUM_THESIS_STATIONS - 1))),
        cleo11_stations,
        ((0.6, 7.0, 5.0), (1.5, 7.0, 5.0), (3.0, 7.36, 5.42), (4.7, 7.0, 5.0)),
    ),
    "testwing": Planform(
        "testwing",
        0.45,
        testwing_stations,
        ((0.6, 7.0, 5.0), (1.5, 7.0, 5.0), (3.0, 7.0, 5.0), (5.5, 6.5, 5.0)),
    ),
}


@dataclass(frozen=True)
class Mesh:
    """Discretisation: chordwise panels, spanwise panels per half wing, time steps per cycle, cycles,
    the spanwise spacing (SPANWISE_SPACINGS)."""

    chordwise: int
    spanwise: int
    steps_per_cycle: int
    cycles: int
    spanwise_spacing: str = "uniform"


def _mesh_of(row: dict[str, Any]) -> Mesh:
    """The Mesh a stored run was made on (files before the spacing was stored: sine)."""
    return Mesh(row["chordwise_panels"], row["spanwise_panels_per_wing"], row["steps_per_cycle"], row["cycles"],
                row.get("spanwise_spacing", "sine"))


# Production setting: 48 uniform spanwise panels from the spanwise study (cores off), the rest from the
# earlier chordwise and time-step study (the JSON's "convergence_with_vortex_cores").
DEFAULT_MESH = Mesh(chordwise=5, spanwise=48, steps_per_cycle=80, cycles=4)


def flap_angle_rad(t_s: np.ndarray | float, freq_hz: float) -> np.ndarray:
    """Thesis eq 3.1: phi_w(t) = a0 + sum_k [a_k cos(k w t) + b_k sin(k w t)]."""
    wt = 2.0 * math.pi * freq_hz * np.asarray(t_s, dtype=float)
    phi = np.full_like(wt, FOURIER_A_RAD[0])
    for k in (1, 2, 3):
        phi = phi + FOURIER_A_RAD[k] * np.cos(k * wt) + FOURIER_B_RAD[k - 1] * np.sin(k * wt)
    return phi


def _flap_of_phase(x: float) -> float:
    """phi_w as a function of the phase x = w t (rad)."""
    return float(flap_angle_rad(x, 1.0 / (2.0 * math.pi)))


_PHASES = np.linspace(0.0, 2.0 * math.pi, 100001)
_PHI_SAMPLES = flap_angle_rad(_PHASES, 1.0 / (2.0 * math.pi))
PHI0_RAD = _flap_of_phase(0.0)
PHI_AMP_RAD = 0.5 * float(_PHI_SAMPLES.max() - _PHI_SAMPLES.min())


def flap_shape(x: float | np.ndarray) -> float | np.ndarray:
    """Ptera custom spacing: g(x) = (phi_w(x / w) - phi_w(0)) / amp; g(0) = 0, (max - min) / 2 = 1.

    Vectorised: pterasoftware 5.1 calls it with one float per time step, 5.0 with an array of all time steps.
    """
    g = (flap_angle_rad(x, 1.0 / (2.0 * math.pi)) - PHI0_RAD) / PHI_AMP_RAD
    return float(g) if np.ndim(g) == 0 else g


def exact_half_wing_area_m2(planform: Planform) -> float:
    """Area of one half wing from the continuous chord law (fine trapezoid rule)."""
    y, c = planform.stations(20000, "uniform")
    return float(np.trapezoid(c, y))


def build_airplane(planform: Planform, mesh: Mesh, flap_deg: float) -> Any:
    """Ptera Airplane: the right half wing and its mirror image (the left), both at flap angle `flap_deg`."""
    import pterasoftware as ps

    y, c = planform.stations(mesh.spanwise, mesh.spanwise_spacing)
    wings = []
    for mirror in (False, True):
        sections = []
        for i in range(mesh.spanwise + 1):
            # Leading point of section i relative to section i - 1 (Ptera geometry axes: x aft):
            # the leading edge is at x_ours = +c/4, i.e. x_G = -c/4.
            lp = (0.0, 0.0, 0.0) if i == 0 else (-(c[i] - c[i - 1]) / 4.0, float(y[i] - y[i - 1]), 0.0)
            tip = i == mesh.spanwise
            sections.append(
                ps.geometry.wing_cross_section.WingCrossSection(
                    airfoil=ps.geometry.airfoil.Airfoil(name="naca0012"),  # symmetric: flat camber line
                    num_spanwise_panels=None if tip else 1,
                    chord=float(c[i]),
                    Lp_Wcsp_Lpp=lp,
                    spanwise_spacing=None if tip else "uniform",
                )
            )
        wings.append(
            ps.geometry.wing.Wing(
                wing_cross_sections=sections,
                name="left wing" if mirror else "right wing",
                Ler_Gs_Cgs=(-float(c[0]) / 4.0, 0.0, 0.0),  # root leading edge: on the hinge line (x axis)
                angles_Gs_to_Wn_ixyz=(flap_deg, 0.0, 0.0),
                symmetric=False,
                mirror_only=mirror,
                symmetryNormal_G=(0.0, 1.0, 0.0) if mirror else None,
                symmetryPoint_G_Cg=(0.0, 0.0, 0.0) if mirror else None,
                num_chordwise_panels=mesh.chordwise,
                chordwise_spacing="uniform",
            )
        )
    return ps.geometry.airplane.Airplane(wings=wings, name=planform.name)


def build_problem(
    planform: Planform,
    mesh: Mesh,
    freq_hz: float,
    speed_mps: float,
    aoa_deg: float,
    flapping: bool = True,
    delta_time_s: float | None = None,
    num_steps: int | None = None,
) -> Any:
    """Ptera UnsteadyProblem: two mirrored half wings flapping about the body x axis, body fixed.

    Without flapping the wings stay flat (phi_w = 0) and `delta_time_s`, `num_steps` must be given.
    """
    import pterasoftware as ps

    airplane = build_airplane(planform, mesh, math.degrees(PHI0_RAD) if flapping else 0.0)
    period_s = 1.0 / freq_hz
    wing_movements = []
    for wing in airplane.wings:
        section_movements = [
            ps.movements.wing_cross_section_movement.WingCrossSectionMovement(base_wing_cross_section=s)
            for s in wing.wing_cross_sections
        ]
        if flapping:
            # Rotation about the wing's root leading edge, which lies on the body x axis (the hinge).
            wing_movements.append(
                ps.movements.wing_movement.WingMovement(
                    base_wing=wing,
                    wing_cross_section_movements=section_movements,
                    ampAngles_Gs_to_Wn_ixyz=(math.degrees(PHI_AMP_RAD), 0.0, 0.0),
                    periodAngles_Gs_to_Wn_ixyz=(period_s, 0.0, 0.0),
                    spacingAngles_Gs_to_Wn_ixyz=(flap_shape, "sine", "sine"),
                    phaseAngles_Gs_to_Wn_ixyz=(0.0, 0.0, 0.0),
                )
            )
        else:
            wing_movements.append(
                ps.movements.wing_movement.WingMovement(base_wing=wing, wing_cross_section_movements=section_movements)
            )
    airplane_movement = ps.movements.airplane_movement.AirplaneMovement(base_airplane=airplane, wing_movements=wing_movements)
    operating_point = ps.operating_point.OperatingPoint(rho=RHO_KGPM3, vCg__E=speed_mps, alpha=aoa_deg, beta=0.0)
    operating_point_movement = ps.movements.operating_point_movement.OperatingPointMovement(base_operating_point=operating_point)
    movement = ps.movements.movement.Movement(
        airplane_movements=[airplane_movement],
        operating_point_movement=operating_point_movement,
        delta_time=period_s / mesh.steps_per_cycle if delta_time_s is None else delta_time_s,
        num_steps=mesh.cycles * mesh.steps_per_cycle + 1 if num_steps is None else num_steps,
    )
    return ps.problems.UnsteadyProblem(movement=movement)


def lift_thrust_directions_geometry(aoa_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Our lift (sin a, 0, cos a) and thrust (cos a, 0, -sin a) directions, in Ptera geometry axes (-x, -y, z)."""
    a = math.radians(aoa_deg)
    return np.array([-math.sin(a), 0.0, math.cos(a)]), np.array([-math.cos(a), 0.0, -math.sin(a)])


# Whether the UVLM keeps Ptera's vortex cores (--vortex-core); off by default (without_vortex_cores).
VORTEX_CORES = {"on": False}
_CORE_ARRAYS = ("_currentStackBoundRc0s", "_currentStackWakeRc0s", "_current_wake_vortex_ages")


def without_vortex_cores(solver_class: type) -> type:
    """The unsteady solver with every vortex filament a plain Biot-Savart line: the inviscid
    UVLM (Katz & Plotkin, ch. 13), as Ptera's steady ring VLM already is.

    Ptera 5.x's unsteady solver gives every bound and wake filament a core,
    r_c^2 = r_c0^2 + 4 lambda (nu + a |Gamma|) age, with r_c0 = 3 % of the mean chord, and scales
    the induced velocity by h^2 / (h^2 + r_c^2) at a distance h. That core is wider than the
    sine-spaced tip panels (on the test wing at 12 spanwise panels the tip panel is 3.9 mm wide,
    the core 4.5 mm), so it weakens the tip panels' own trailing legs by up to 84 %; being fixed
    to the chord, it does not shrink with the mesh. The static wing then has 2.6 % more lift than
    Ptera's steady ring VLM on the same mesh, and less induced drag than Munk's minimum for its
    lift (span efficiency 1.04 at 12, 24 and 48 panels). With the cores at zero the two solvers
    agree (C_L 0.3761 against 0.3762 at 12 panels, 0.3718 and 0.3718 at 24).

    The core radii and the wake ages (used only for the cores' growth) are zeroed after each
    step's geometry is collapsed; a solver without those arrays (another Ptera version) is
    refused rather than run with its cores."""
    original = solver_class._collapse_geometry

    def collapse_geometry_without_cores(self: Any) -> None:
        original(self)
        for name in _CORE_ARRAYS:
            getattr(self, name)[:] = 0.0

    return type(solver_class.__name__ + "WithoutVortexCores", (solver_class,),
                {"_collapse_geometry": collapse_geometry_without_cores})


def solve_problem(problem: Any, aoa_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Run the prescribed-wake UVLM; lift and thrust (N, both wings) at every step (NaN where Ptera computed no loads)."""
    import pterasoftware as ps

    solver_class = ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver
    if not VORTEX_CORES["on"]:
        solver_class = without_vortex_cores(solver_class)
    solver = solver_class(unsteady_problem=problem)
    missing = [name for name in _CORE_ARRAYS if not hasattr(solver, name)]
    if not VORTEX_CORES["on"] and missing:
        raise RuntimeError(f"this Ptera Software version has no {', '.join(missing)}: cannot turn its vortex cores "
                           "off (pterasoftware 5.1 can); run with --vortex-core to keep them")
    solver.run(prescribed_wake=True, calculate_streamlines=False, show_progress=False)
    if not VORTEX_CORES["on"] and any(np.any(getattr(solver, name)) for name in _CORE_ARRAYS):
        raise RuntimeError("the UVLM ran with non-zero vortex cores")
    e_lift, e_thrust = lift_thrust_directions_geometry(aoa_deg)
    n = len(problem.steady_problems)
    lift, thrust = np.full(n, np.nan), np.full(n, np.nan)
    for k, steady in enumerate(problem.steady_problems):
        airplane = steady.airplanes[0]
        if airplane.forces_W is None:
            continue
        force_g = np.zeros(3)
        for wing in airplane.wings:
            for panel in wing.panels.ravel():
                force_g += panel.forces_GP1
        lift[k], thrust[k] = force_g @ e_lift, force_g @ e_thrust
        # Ptera's wind axes: x along the flight velocity, z down; lift = -F_z, thrust = F_x.
        if not (
            math.isclose(lift[k], -airplane.forces_W[2], abs_tol=1e-9)
            and math.isclose(thrust[k], airplane.forces_W[0], abs_tol=1e-9)
        ):
            raise RuntimeError(f"axes check failed at step {k}: ours {lift[k]}, {thrust[k]}; Ptera wind axes {airplane.forces_W}")
    return lift, thrust


def reduced_frequency(planform: Planform, freq_hz: float, speed_mps: float) -> float:
    """k = pi f c_mean / V with c_mean = half-wing area / half span."""
    return math.pi * freq_hz * exact_half_wing_area_m2(planform) / planform.semi_span_m / speed_mps


def run_point(planform: Planform, mesh: Mesh, point: tuple[float, float, float], keep_history: bool = True) -> dict[str, Any]:
    """One operating point: cycle means and the last cycle's history, with the change from the previous cycle."""
    freq_hz, speed_mps, aoa_deg = point
    t0 = time.perf_counter()
    problem = build_problem(planform, mesh, freq_hz, speed_mps, aoa_deg)
    lift, thrust = solve_problem(problem, aoa_deg)
    wall_s = time.perf_counter() - t0
    n = mesh.steps_per_cycle
    dt = 1.0 / freq_hz / n
    last = slice((mesh.cycles - 1) * n, mesh.cycles * n)  # half-open: t in [(cycles - 1) T, cycles T)
    prev = slice((mesh.cycles - 2) * n, (mesh.cycles - 1) * n)
    mean_lift, mean_thrust = float(np.mean(lift[last])), float(np.mean(thrust[last]))
    peak_lift = float(np.max(np.abs(lift[last])))
    periodicity = (
        max(float(np.max(np.abs(lift[last] - lift[prev]))), float(np.max(np.abs(thrust[last] - thrust[prev])))) / peak_lift
    )
    cycle_means = [
        {
            "cycle": c + 1,
            "mean_lift_N": float(np.mean(lift[c * n : (c + 1) * n])),
            "mean_thrust_N": float(np.mean(thrust[c * n : (c + 1) * n])),
        }
        for c in range(1, mesh.cycles)  # from the second cycle on (the first holds the impulsive start)
    ]
    result: dict[str, Any] = {
        "freq_hz": freq_hz,
        "speed_mps": speed_mps,
        "aoa_deg": aoa_deg,
        "reduced_frequency": reduced_frequency(planform, freq_hz, speed_mps),
        "mean_lift_N": mean_lift,
        "mean_thrust_N": mean_thrust,
        "periodicity_error": periodicity,
        "previous_cycle_mean_lift_N": float(np.mean(lift[prev])),
        "previous_cycle_mean_thrust_N": float(np.mean(thrust[prev])),
        "cycle_means": cycle_means,
        "chordwise_panels": mesh.chordwise,
        "spanwise_panels_per_wing": mesh.spanwise,
        "spanwise_spacing": mesh.spanwise_spacing,
        "steps_per_cycle": n,
        "cycles": mesh.cycles,
        "delta_time_s": dt,
        "wall_s": wall_s,
    }
    if keep_history:
        t = np.arange(last.start, last.stop) * dt
        result["time_s"] = t.tolist()
        result["flap_angle_rad"] = flap_angle_rad(t, freq_hz).tolist()
        result["lift_N"] = lift[last].tolist()
        result["thrust_N"] = thrust[last].tolist()
    print(
        f"  f={freq_hz:g} Hz V={speed_mps:g} m/s a={aoa_deg:g} deg  nc={mesh.chordwise} ns={mesh.spanwise} "
        f"steps/cycle={n} cycles={mesh.cycles}: mean lift {mean_lift:.4f} N, mean thrust {mean_thrust:.4f} N, "
        f"periodicity {periodicity:.2e}, {wall_s:.1f} s",
        flush=True,
    )
    return result


def steady_check(planform: Planform, mesh: Mesh, speed_mps: float = 7.0, aoa_deg: float = 5.0) -> dict[str, Any]:
    """Flat wings (phi_w = 0, no flapping) at alpha: Ptera's C_L against the Prandtl lifting-line estimate."""
    import pterasoftware as ps

    t0 = time.perf_counter()
    area_m2 = 2.0 * exact_half_wing_area_m2(planform)
    aspect_ratio = (2.0 * planform.semi_span_m) ** 2 / area_m2
    q_pa = 0.5 * RHO_KGPM3 * speed_mps**2
    # UVLM with static geometry: an impulsive start; run until the wake is ~60 mean chords long.
    c_mean = area_m2 / (2.0 * planform.semi_span_m)
    dt = c_mean / mesh.chordwise / speed_mps
    problem = build_problem(
        planform, mesh, 1.0, speed_mps, aoa_deg, flapping=False, delta_time_s=dt, num_steps=60 * mesh.chordwise
    )
    lift, thrust = solve_problem(problem, aoa_deg)
    cl_uvlm = float(lift[-1]) / q_pa / area_m2
    # Steady ring VLM on the same mesh.
    steady = ps.problems.SteadyProblem(
        airplanes=[build_airplane(planform, mesh, 0.0)],
        operating_point=ps.operating_point.OperatingPoint(rho=RHO_KGPM3, vCg__E=speed_mps, alpha=aoa_deg),
    )
    steady_solver = ps.steady_ring_vortex_lattice_method.SteadyRingVortexLatticeMethodSolver(steady)
    # pterasoftware 5.0's steady run() has no calculate_streamlines argument (it always computes them; 5.1 added it).
    if "calculate_streamlines" in inspect.signature(steady_solver.run).parameters:
        steady_solver.run(calculate_streamlines=False)
    else:
        steady_solver.run()
    cl_vlm = float(-steady.airplanes[0].forces_W[2]) / q_pa / area_m2
    cdi_vlm = float(-steady.airplanes[0].forces_W[0]) / q_pa / area_m2
    a0 = 2.0 * math.pi
    alpha = math.radians(aoa_deg)
    cl_prandtl = a0 * alpha / (1.0 + a0 / (math.pi * aspect_ratio))
    cl_helmbold = a0 * alpha / (math.sqrt(1.0 + (a0 / (math.pi * aspect_ratio)) ** 2) + a0 / (math.pi * aspect_ratio))
    result = {
        "speed_mps": speed_mps,
        "aoa_deg": aoa_deg,
        "area_both_wings_m2": area_m2,
        "aspect_ratio": aspect_ratio,
        "lift_N": float(lift[-1]),
        "induced_drag_N": float(-thrust[-1]),
        "CL_uvlm_static": cl_uvlm,
        "CL_steady_ring_vlm": cl_vlm,
        "CL_prandtl_lifting_line": cl_prandtl,
        "CL_helmbold": cl_helmbold,
        "CDi_uvlm_static": float(-thrust[-1]) / q_pa / area_m2,
        "CDi_steady_ring_vlm": cdi_vlm,
        "CDi_elliptic": cl_uvlm**2 / (math.pi * aspect_ratio),
        "chordwise_panels": mesh.chordwise,
        "spanwise_panels_per_wing": mesh.spanwise,
        "spanwise_spacing": mesh.spanwise_spacing,
        "wall_s": time.perf_counter() - t0,
    }
    print(
        f"  steady check: C_L UVLM {cl_uvlm:.4f}, steady ring VLM {cl_vlm:.4f}, Prandtl {cl_prandtl:.4f}, "
        f"Helmbold {cl_helmbold:.4f} (AR {aspect_ratio:.2f}), lift {lift[-1]:.3f} N",
        flush=True,
    )
    return result


def induced_drag_study(planform: Planform, base: Mesh, spanwise: tuple[int, ...],
                       stored: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The static check's induced drag at several spanwise meshes, as span efficiency
    e = C_L^2 / (pi AR C_Di): Munk's theorem bounds it by 1 for a planar wing, so e > 1 is the
    solver's error, not the wing's."""
    rows = []
    for n in spanwise:
        print(f"induced-drag study: {n} spanwise panels", flush=True)
        mesh = replace(base, spanwise=n)
        same = stored is not None and (stored["chordwise_panels"], stored["spanwise_panels_per_wing"],
                                       stored.get("spanwise_spacing", "sine")) == (mesh.chordwise, n, mesh.spanwise_spacing)
        r = stored if same else steady_check(planform, mesh)
        ar = r["aspect_ratio"]
        rows.append({"spanwise_panels_per_wing": n, "chordwise_panels": base.chordwise,
                     "CL_uvlm_static": r["CL_uvlm_static"], "CDi_uvlm_static": r["CDi_uvlm_static"],
                     "e_uvlm_static": r["CL_uvlm_static"] ** 2 / (math.pi * ar * r["CDi_uvlm_static"]),
                     "CL_steady_ring_vlm": r["CL_steady_ring_vlm"], "CDi_steady_ring_vlm": r["CDi_steady_ring_vlm"],
                     "e_steady_ring_vlm": r["CL_steady_ring_vlm"] ** 2 / (math.pi * ar * r["CDi_steady_ring_vlm"]),
                     "wall_s": r["wall_s"]})
    return rows


def spanwise_study(planform: Planform, base: Mesh, spanwise: tuple[int, ...],
                   stored: list[dict[str, Any]] = ()) -> list[dict[str, Any]]:
    """The lowest and highest reduced frequency's cycle means at several spanwise panel counts
    (the rest of `base` kept): at the lowest k the mean thrust is a small difference of the
    induced drag and the flapping thrust, so it is where the spanwise mesh matters most. A point
    already in `stored` (the file's points) on the same mesh is taken from there."""
    hard, easy, _ = _study_plan(planform, base)
    rows = []
    for point in (easy, hard):
        for n in spanwise:
            mesh = replace(base, spanwise=n)
            done = [r for r in stored if (r["freq_hz"], r["speed_mps"], r["aoa_deg"]) == point
                    and _mesh_of(r) == mesh]
            print(f"spanwise study: k {reduced_frequency(planform, point[0], point[1]):.3f}, {n} panels"
                  + (" (stored)" if done else ""), flush=True)
            r = done[0] if done else run_point(planform, mesh, point, keep_history=False)
            rows.append({"freq_hz": point[0], "speed_mps": point[1], "aoa_deg": point[2],
                         "reduced_frequency": r["reduced_frequency"], "spanwise_panels_per_wing": n,
                         "spanwise_spacing": base.spanwise_spacing, "chordwise_panels": base.chordwise,
                         "steps_per_cycle": base.steps_per_cycle, "cycles": base.cycles,
                         "mean_lift_N": r["mean_lift_N"], "mean_thrust_N": r["mean_thrust_N"], "wall_s": r["wall_s"]})
    return rows


def _study_plan(planform: Planform, base: Mesh) -> tuple[tuple, tuple, dict[str, list[int]]]:
    """The convergence study's points (highest and lowest reduced frequency) and each parameter's levels."""
    hard = max(planform.points, key=lambda p: reduced_frequency(planform, p[0], p[1]))
    easy = min(planform.points, key=lambda p: reduced_frequency(planform, p[0], p[1]))
    levels = {
        "chordwise": sorted({3, 5, 8, base.chordwise}),
        "spanwise": sorted({8, 12, 16, base.spanwise}),
        "steps_per_cycle": sorted({40, 80, 120, base.steps_per_cycle}),
    }
    return hard, easy, levels


def convergence_study(planform: Planform, base: Mesh, tolerance: float = 0.02) -> tuple[list[dict[str, Any]], Mesh, str]:
    """Mesh / time-step study at the highest reduced frequency, one parameter at a time about `base`.

    Levels: chordwise 3/5/8, spanwise 8/12/16 per half wing, 40/80/120 steps per cycle (plus the base values), two more
    cycles, and everything at its finest level. A parameter whose change to its next finer level moves the cycle-mean
    lift or thrust by more than `tolerance` is raised to that level in the returned setting. A time-step check at the
    lowest reduced frequency (steps per cycle doubled) follows, because there the wake panels are longest.
    """
    hard, easy, levels = _study_plan(planform, base)
    runs: list[tuple[tuple[float, float, float], Mesh, str]] = []
    for field, values in levels.items():
        runs += [(hard, replace(base, **{field: v}), f"{field} study") for v in values]
    runs.append((hard, replace(base, cycles=base.cycles + 2), "cycles study"))
    runs.append(
        (hard, replace(base, chordwise=levels["chordwise"][-1], spanwise=levels["spanwise"][-1],
                       steps_per_cycle=levels["steps_per_cycle"][-1]), "all finest")
    )
    runs.append((easy, base, "time-step check at the lowest k"))
    runs.append((easy, replace(base, steps_per_cycle=2 * base.steps_per_cycle), "time-step check at the lowest k"))

    table: list[dict[str, Any]] = []
    seen: dict[tuple[tuple[float, float, float], Mesh], dict[str, Any]] = {}
    for point, mesh, purpose in runs:
        if (point, mesh) in seen:
            continue
        print(f"convergence ({purpose}):", flush=True)
        r = run_point(planform, mesh, point, keep_history=False)
        seen[(point, mesh)] = r
        point_info = {
            "freq_hz": point[0],
            "speed_mps": point[1],
            "aoa_deg": point[2],
            "reduced_frequency": r["reduced_frequency"],
        }
        table.append(
            {
                "point": point_info,
                "purpose": purpose,
                "chordwise_panels": mesh.chordwise,
                "spanwise_panels_per_wing": mesh.spanwise,
                "spanwise_spacing": mesh.spanwise_spacing,
                "steps_per_cycle": mesh.steps_per_cycle,
                "cycles": mesh.cycles,
                "mean_lift_N": r["mean_lift_N"],
                "mean_thrust_N": r["mean_thrust_N"],
                "periodicity_error": r["periodicity_error"],
                "wall_s": r["wall_s"],
            }
        )

    chosen, summary = summarize_convergence(planform, base, table, tolerance)
    print("  " + summary, flush=True)
    return table, chosen, summary


def _richardson(steps: list[int], values: list[float]) -> tuple[float, float] | None:
    """Observed order p and extrapolated value from three results at increasing steps per cycle (error ~ steps^-p)."""
    d1, d2 = values[1] - values[0], values[2] - values[1]
    if d1 == 0.0 or d2 == 0.0 or d1 * d2 < 0.0:
        return None
    h = [1.0 / n for n in steps]

    def ratio(p: float) -> float:
        return (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p)

    lo, hi = 0.05, 8.0
    if not ratio(lo) <= d1 / d2 <= ratio(hi):
        return None
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ratio(mid) < d1 / d2 else (lo, mid)
    p = 0.5 * (lo + hi)
    return p, values[2] + d2 * h[2] ** p / (h[1] ** p - h[2] ** p)


def summarize_convergence(
    planform: Planform, base: Mesh, table: list[dict[str, Any]], tolerance: float = 0.02
) -> tuple[Mesh, str]:
    """The chosen setting and a one-paragraph summary of the convergence table (see convergence_study)."""
    hard, easy, levels = _study_plan(planform, base)
    seen = {
        (
            (r["point"]["freq_hz"], r["point"]["speed_mps"], r["point"]["aoa_deg"]),
            _mesh_of(r),
        ): r
        for r in table
    }

    def change(point: tuple[float, float, float], a: Mesh, b: Mesh) -> tuple[float, float]:
        ra, rb = seen[(point, a)], seen[(point, b)]
        return rb["mean_lift_N"] / ra["mean_lift_N"] - 1.0, rb["mean_thrust_N"] / ra["mean_thrust_N"] - 1.0

    chosen = base
    parts = []
    for field, values in levels.items():
        value = getattr(base, field)
        i = values.index(value)
        if i + 1 == len(values):
            parts.append(f"{field} {value} is the finest level studied")
            continue
        dl, dt = change(hard, base, replace(base, **{field: values[i + 1]}))
        parts.append(f"{field} {value}->{values[i + 1]}: lift {100 * dl:+.2f} %, thrust {100 * dt:+.2f} %")
        if max(abs(dl), abs(dt)) > tolerance:
            chosen = replace(chosen, **{field: values[i + 1]})
            parts[-1] += f" (above {100 * tolerance:g} %: {field} raised to {values[i + 1]})"
    dl, dt = change(hard, base, replace(base, cycles=base.cycles + 2))
    parts.append(f"cycles {base.cycles}->{base.cycles + 2}: lift {100 * dl:+.2f} %, thrust {100 * dt:+.2f} %")
    if max(abs(dl), abs(dt)) > tolerance:
        chosen = replace(chosen, cycles=base.cycles + 2)
        parts[-1] += f" (above {100 * tolerance:g} %: cycles raised to {base.cycles + 2})"
    finest = replace(base, chordwise=levels["chordwise"][-1], spanwise=levels["spanwise"][-1],
                     steps_per_cycle=levels["steps_per_cycle"][-1])
    dl, dt = change(hard, base, finest)
    parts.append(
        f"all finest ({finest.chordwise}, {finest.spanwise}, {finest.steps_per_cycle}): "
        f"lift {100 * dl:+.2f} %, thrust {100 * dt:+.2f} %"
    )
    steps = levels["steps_per_cycle"][-3:]
    if chosen.steps_per_cycle in steps:
        runs = [seen[(hard, replace(base, steps_per_cycle=n))] for n in steps]
        ref_run = seen[(hard, replace(base, steps_per_cycle=chosen.steps_per_cycle))]
        for key, label in (("mean_lift_N", "lift"), ("mean_thrust_N", "thrust")):
            fit = _richardson(steps, [r[key] for r in runs])
            if fit is not None:
                parts.append(
                    f"Richardson extrapolation over steps/cycle {steps} (observed order {fit[0]:.2f}): {label} at "
                    f"{chosen.steps_per_cycle} steps/cycle is {100 * (ref_run[key] / fit[1] - 1):+.2f} % from the "
                    f"zero-step-size limit"
                )
    dl, dt = change(easy, base, replace(base, steps_per_cycle=2 * base.steps_per_cycle))
    low_k = seen[(easy, base)]
    parts.append(
        f"at the lowest k ({low_k['point']['reduced_frequency']:.3f}) steps/cycle {base.steps_per_cycle}->"
        f"{2 * base.steps_per_cycle}: lift {100 * dl:+.2f} %, thrust {100 * dt:+.2f} % (thrust there is "
        f"{low_k['mean_thrust_N']:.4f} N)"
    )
    ref = seen[(hard, base)]
    summary = (
        f"study at f={hard[0]:g} Hz, V={hard[1]:g} m/s, alpha={hard[2]:g} deg (k={ref['point']['reduced_frequency']:.3f}) "
        f"about nc={base.chordwise}, ns={base.spanwise}, steps/cycle={base.steps_per_cycle}, cycles={base.cycles} "
        f"(mean lift {ref['mean_lift_N']:.4f} N, mean thrust {ref['mean_thrust_N']:.4f} N); change of the cycle means to "
        f"the next finer level: " + "; ".join(parts) + f". Chosen: nc={chosen.chordwise}, ns={chosen.spanwise}, "
        f"steps/cycle={chosen.steps_per_cycle}, cycles={chosen.cycles}."
    )
    return chosen, summary


def main(argv: list[str] | None = None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--vehicle", choices=sorted(PLANFORMS), required=True, help="wing to analyse")
    parser.add_argument("--out", type=Path, default=None, help="output JSON (default models/<vehicle>/uvlm_reference.json)")
    parser.add_argument(
        "--convergence", action="store_true", help="run the mesh / time-step study at the highest reduced frequency"
    )
    parser.add_argument("--chordwise", type=int, default=DEFAULT_MESH.chordwise, help="chordwise panels")
    parser.add_argument("--spanwise", type=int, default=DEFAULT_MESH.spanwise, help="spanwise panels per half wing")
    parser.add_argument("--spanwise-spacing", choices=SPANWISE_SPACINGS, default=DEFAULT_MESH.spanwise_spacing,
                        help="spanwise panel spacing (default %(default)s; sine: finer at the tip)")
    parser.add_argument("--steps-per-cycle", type=int, default=DEFAULT_MESH.steps_per_cycle, help="time steps per flap cycle")
    parser.add_argument("--cycles", type=int, default=DEFAULT_MESH.cycles, help="flap cycles simulated (the last is stored)")
    parser.add_argument(
        "--points", type=int, nargs="*", default=None, help="indices of the operating points to run (default all)"
    )
    parser.add_argument(
        "--vortex-core", action="store_true",
        help="keep Ptera's vortex-core model (a viscous core of 3 %% of the mean chord, growing with age); "
        "default: cores off, the inviscid UVLM (see without_vortex_cores)",
    )
    parser.add_argument(
        "--induced-drag-study", type=int, nargs="+", metavar="N", default=None,
        help="only: run the static check at these spanwise panel counts and store its induced drag (span efficiency) "
        "as 'induced_drag_study' in the existing output file, leaving the rest of the file as it is",
    )
    parser.add_argument(
        "--spanwise-study", type=int, nargs="+", metavar="N", default=None,
        help="only: run the lowest and highest reduced frequency at these spanwise panel counts and store their cycle "
        "means as 'spanwise_study' in the existing output file (with --induced-drag-study, both)",
    )
    args = parser.parse_args(argv)
    VORTEX_CORES["on"] = args.vortex_core
    if args.cycles < 2:
        parser.error("--cycles must be at least 2 (the last cycle is compared with the previous one)")

    from importlib.metadata import version

    import pterasoftware as ps  # noqa: F401  (fail early with a clear message if it is missing)

    planform = PLANFORMS[args.vehicle]
    mesh = Mesh(args.chordwise, args.spanwise, args.steps_per_cycle, args.cycles, args.spanwise_spacing)
    out = args.out or REPO / "models" / planform.name / "uvlm_reference.json"
    started = time.perf_counter()
    print(f"{planform.name}: pterasoftware {version('pterasoftware')}, numpy {np.__version__}", flush=True)

    studies = {"induced_drag_study": (induced_drag_study, args.induced_drag_study),
               "spanwise_study": (spanwise_study, args.spanwise_study)}
    if any(counts for _, counts in studies.values()):
        document = json.loads(out.read_text())
        if document["settings"].get("vortex_cores", "on") != ("on" if args.vortex_core else "off"):
            parser.error(f"{out} was made with vortex cores {document['settings'].get('vortex_cores', 'on')}: "
                         "a study must use the same setting")
        for key, (study, counts) in studies.items():
            if counts:
                if key == "spanwise_study":   # rows of other spacings are kept
                    others = [r for r in document.get(key, []) if _mesh_of(r).spanwise_spacing != mesh.spanwise_spacing]
                    document[key] = others + study(planform, mesh, tuple(counts), document["points"])
                else:
                    document[key] = study(planform, mesh, tuple(counts), document.get("steady_check"))
                print(f"wrote {key} into {out}", flush=True)
        out.write_text(json.dumps(document, indent=1) + "\n")
        print(f"done ({time.perf_counter() - started:.0f} s)", flush=True)
        return 0

    convergence: list[dict[str, Any]] = []
    convergence_summary = "not run (use --convergence)"
    if args.convergence:
        convergence, mesh, convergence_summary = convergence_study(planform, mesh)

    print("steady check", flush=True)
    steady = steady_check(planform, mesh)

    indices = range(len(planform.points)) if args.points is None else args.points
    print("operating points", flush=True)
    points = [run_point(planform, mesh, planform.points[i]) for i in indices]

    y, c = planform.stations(mesh.spanwise, mesh.spanwise_spacing)
    area = exact_half_wing_area_m2(planform)
    document = {
        "solver": {
            "name": "pterasoftware",
            "version": version("pterasoftware"),
            "method": "unsteady ring vortex lattice",
            "wake": "prescribed (shed ring vortices convect with the freestream, no roll-up, not truncated)",
            "vortex_cores": ("Ptera's (r_c0 = 3 % of the mean chord, growing with age)" if args.vortex_core else
                             "off: every filament a plain Biot-Savart line (without_vortex_cores in the script)"),
            "notes": (
                "Inviscid, flat plates (NACA 0012 camber line = flat), uniform chordwise panels, one spanwise panel between "
                "neighbouring wing cross sections (spacing in y: spanwise_spacing). Fuselage fixed, impulsive start at t = 0 "
                "with the wing at "
                "phi_w(0); the Fourier flap law (all three harmonics) is passed exactly as a Ptera custom spacing function. "
                "Loads: sum of Ptera's panel forces (geometry axes) projected on our lift (sin a, 0, cos a) and thrust "
                "(cos a, 0, -sin a) body directions; identical to Ptera's wind-axes -F_z and F_x. mean_* are plain means over "
                "the last cycle's steps_per_cycle samples (half-open, t in [(cycles-1) T, cycles T)). periodicity_error = "
                "max over the cycle of |F_last(t) - F_previous(t)| for lift and thrust, divided by the last cycle's peak |lift|. "
                "Convergence: " + convergence_summary
            ),
        },
        "wing": {
            "name": planform.name,
            "semi_span_m": planform.semi_span_m,
            "mean_chord_m": area / planform.semi_span_m,
            "area_one_wing_m2": area,
            "mesh_area_one_wing_m2": float(np.trapezoid(c, y)),
            "stations_y_m": y.tolist(),
            "chords_m": c.tolist(),
            "hinge_offset_m": 0.0,
            "quarter_chord_line": "on the hinge axis, unswept",
            "description": "flat plate, no camber, no twist; leading edge at x = +c/4, trailing edge at x = -3c/4 "
            "(body x forward)",
        },
        "flap_law": {
            "fourier_a_rad": list(FOURIER_A_RAD),
            "fourier_b_rad": list(FOURIER_B_RAD),
            "definition": "phi_w(t) = a0 + sum_k [a_k cos(k w t) + b_k sin(k w t)], w = 2 pi f; wing up positive, both wings",
        },
        "air_density_kgpm3": RHO_KGPM3,
        "settings": {
            "chordwise_panels": mesh.chordwise,
            "spanwise_panels_per_wing": mesh.spanwise,
            "steps_per_cycle": mesh.steps_per_cycle,
            "cycles": mesh.cycles,
            "wake": "prescribed",
            "vortex_cores": "on" if args.vortex_core else "off",
            "chordwise_spacing": "uniform",
            "spanwise_spacing": mesh.spanwise_spacing,
        },
        "steady_check": steady,
        "convergence": convergence,
        "points": points,
        "generated_by": "python scripts/uvlm_reference.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "generated_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "wall_s_total": time.perf_counter() - started,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(document, indent=1) + "\n")
    print(f"wrote {out} ({time.perf_counter() - started:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
