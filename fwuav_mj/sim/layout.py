"""The aero kernel's buffer layout, defined once.

The passive-force kernel (fwuav_mj.sim.kernel) takes few arguments because
numba's per-call cost grows with their number (about 0.1 us each), so its
inputs and outputs are packed into three flat buffers:

- ``ints`` (int64): a header of sizes and block offsets (``H_*``), the body
  ids (``I_*``), then the dof chain of each wrench row (N_WRENCH, nv);
- ``static`` (float64): the blocks of :data:`STATIC_BLOCKS` in order;
- ``out`` (float64): the blocks of :data:`OUT_BLOCKS` in order.

:class:`KernelLayout` computes every shape and offset from the sizes and
gives named views; the kernel reads the offsets from the ``ints`` header, so
the layout is written nowhere else. The row and column names below (``P_*``
parameters, ``T_*`` static station rows, ``S_*`` station outputs, ``C_*``
scalar outputs, ``W_*`` wrench rows) are the buffers' vocabulary.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from aero.lag import N_LAG
from aero.polar import N_POLAR
from aero.unsteady import N_SCRATCH_ROWS, N_STATES, N_UNSTEADY
from aero.wake import N_FILTERS, WAKE_RANK
from fwuav_mj.vehicle.limits import MAX_FLAP_HARMONICS

# -- the float parameter vector ``prm`` (static block "prm") -------------------
P_RHO, P_CD0, P_OMEGA, P_TOP, P_BOT, P_BLEND = 0, 1, 2, 3, 4, 5
P_TAIL_AC_X, P_TAIL_AREA, P_TAIL_CL0, P_TAIL_CLA, P_TAIL_AV = 6, 7, 8, 9, 10
P_FUS_CDA, P_WIND_X, P_WIND_Y, P_WIND_Z = 11, 12, 13, 14
P_APPLY = 15              # 0: evaluate only, add nothing to qfrc_passive
# Rigid-body (thesis) mode: wings posed from phi_w(t) on the fuselage, their
# loads applied to it, with eq 3.18 and the eq 5.7 CG shift.
P_RIGID, P_WING_MASS, P_WING_CG_R, P_CG_SHIFT_M_PER_RAD, P_PITCH_DAMPING = 16, 17, 18, 19, 20
P_HINGE = 21              # hinge positions in the fuselage frame (left 3, right 3)
P_AXIS = 27               # hinge axes in the fuselage frame (left 3, right 3)
P_AERO = 33               # 0: no aerodynamic loads (strips, added mass, tail, fuselage)
P_EQ517_IYY = 34          # eq 5.17 on: the I_yy added to the rigid body (else 0)
P_MODEL = 35              # the aerodynamic model: MODEL_THESIS or MODEL_UNSTEADY
P_STALL_ALPHA0, P_STALL_RANGE = 36, 37   # the section's zero-lift angle and static stall angle from it, rad
# the fin on the tail body (area 0: none) and the fuselage's side force from sideslip (0: none)
P_FIN_AREA, P_FIN_CLA, P_FIN_AC_X, P_FIN_AC_Z, P_FUS_SIDE = 38, 39, 40, 41, 42
# the frozen wind field along world x (static block "wind_field", (n, 3) m/s): its first x and step, m
P_FIELD_X0, P_FIELD_STEP = 43, 44
# the flap clock (aero.kinematics.FlapClock): the law's phase is P_FLAP_PHASE0 + P_OMEGA (t - P_FLAP_T0)
P_FLAP_T0, P_FLAP_PHASE0 = 45, 46
P_FOURIER = 47            # a0, a1..an, b1..bn follow
MODEL_THESIS, MODEL_UNSTEADY = 0.0, 1.0
MAX_HARMONICS = MAX_FLAP_HARMONICS
N_PRM = P_FOURIER + 1 + 2 * MAX_HARMONICS

# -- static station rows ``stat`` (N_STAT, 2N) -------------------------------
T_RY, T_WING, T_SPAN_Y, T_CHORD, T_WIDTH, T_RX = range(6)   # T_RX: the strip point's x in its wing frame
T_W_PER_GAMMA = 6        # the lifting line's downwash per circulation 2 / (a0 c), 1/m
N_STAT = 7

# -- per-station outputs ``st`` (N_ST, 2N) -----------------------------------
S_UX, S_UZ, S_TWIST, S_FX, S_FZ, S_AMZ, S_GAMMA, S_AI, S_AE, S_V, S_HDDOT = range(11)
# the unsteady model's rows: quasi-steady angle, section c_l, section pitch
# rate (nose up, rad/s), the turning added mass's force along the span (N, wing
# frame y), and scratch for its lifting line
S_AQS, S_CL, S_PITCH_RATE, S_AMY, S_SCRATCH = 11, 12, 13, 14, 15   # S_SCRATCH: N_SCRATCH_ROWS rows
N_ST = S_SCRATCH + N_SCRATCH_ROWS

# -- scalar outputs ``sc`` (N_SC,) --------------------------------------------
C_PHI, C_PHI_DOT, C_PHI_DDOT, C_W_DOWN, C_TAIL_ANGLE, C_TAIL_LIFT, C_TAIL_SPEED = range(7)
C_HINGE_L, C_HINGE_R = 7, 8   # aero + added-mass moment about each flap axis, wing up +, N m
C_LL_ITER = 9                 # the unsteady lifting line's iterations in this evaluation
# physical sanity: this evaluation's largest |c_l| and |alpha_e| (rad) over the
# strips and the fraction of strips past the section's static stall; then the
# same over the run so far (max, max, sum of fractions, evaluations)
C_MAX_CL, C_MAX_AE, C_STALLED = 10, 11, 12
C_RUN_MAX_CL, C_RUN_MAX_AE, C_RUN_STALLED_SUM, C_RUN_EVALS = 13, 14, 15, 16
RUN_SCALARS = slice(C_RUN_MAX_CL, C_RUN_EVALS + 1)
C_FIN_ANGLE, C_FIN_LIFT = 17, 18   # the fin's local sideslip angle (rad, air from the left +) and side force (N, left +)
C_WIND = 19                   # 3: the wind at the fuselage origin, world, m/s (what the air data are relative to)
N_SC = 22

# -- one /wings/strips log sample (N_STRIP_LOG, 2N): lift per span (N/m),
# alpha_e (rad), Gamma (m^2/s), twist (rad), section c_l, the wake lag's
# angle x1 + x2 (rad; 0 for the thesis model), attached fraction f (1 for it)
SL_LIFT, SL_AE, SL_GAMMA, SL_TWIST, SL_CL, SL_LAG, SL_ATTACHED = range(7)
N_STRIP_LOG = 7

# -- wrench rows (N_WRENCH, 9): force 0:3, torque 3:6, point 6:9, world axes --
W_WING_L, W_WING_R, W_TAIL, W_FUS, W_FIN = 0, 1, 2, 3, 4
N_WRENCH, WRENCH_WIDTH = 5, 9
WRENCH_SIZE = N_WRENCH * WRENCH_WIDTH

# -- the kernel's scratch (out block "scratch", N_SCRATCH): each wing's pose
# (2, POSE_WIDTH: R 9, origin 3, omega 3, origin velocity 3), the tail, fin and
# fuselage's point, velocity, air velocity and force (N_PART_SCRATCH), the
# rigid model's hinge rotation (9), each wing frame's rotation rate about its
# own x and z (4: the unsteady model's turning added mass). Kept here so that
# the kernel allocates nothing.
K_POSE, POSE_WIDTH = 0, 18
K_PARTS, N_PART_SCRATCH = 2 * POSE_WIDTH, 11
K_ROTATION = K_PARTS + N_PART_SCRATCH
K_SPIN = K_ROTATION + 9
N_SCRATCH = K_SPIN + 4

# -- the ``ints`` header, then body ids, then dof chains ---------------------
(H_N_STATIONS, H_N_PHI_MAX, H_N_PHI_DOWN, H_N_PHI_UP, H_N_HARM, H_NV,
 H_STAT, H_G, H_GRID, H_TABLE, H_UNST, H_STATIC_END, H_ST, H_SC, H_RATES, H_WARM, H_OUT_END,
 H_ACT, H_WIND, H_WIND_END, H_SCRATCH, H_WAKE, H_TILT, H_TILT_N) = range(24)
N_HEADER = 24              # H_ACT: first activation of the unsteady states in d.act (-1: none)
# H_WARM: where the unsteady lifting line keeps its warm start (angle corrections, 2N) in
# d.userdata, so that it is MuJoCo state too (mj_getState with mjSTATE_INTEGRATION, mj_resetData)
I_ROOT, I_WING_L, I_WING_R, I_TAIL, I_FUS, I_FIN = range(6)   # I_TAIL, I_FIN < 0: no tail, no fin
N_IDS = 6

# H_TILT, H_TILT_N: the "tilt" block (Weissinger's tilt B as mirror blocks, (2, n, n)) and its n (0: none)
STATIC_BLOCKS = ("prm", "stat", "g_halves", "wake", "tilt", "twist_grid", "twist_table", "unsteady", "wind_field")
OUT_BLOCKS = ("wrench", "stations", "scalars", "rates", "scratch")
# the "unsteady" block: aero.polar's vector, the lag's, the solver's
U_POLAR, U_LAG, U_SOLVER = 0, N_POLAR, N_POLAR + N_LAG
N_UNSTEADY_BLOCK = N_POLAR + N_LAG + N_UNSTEADY


def _offsets(shapes: dict) -> dict:
    """Start and end of each block, in the order given."""
    out, o = {}, 0
    for name, shape in shapes.items():
        size = int(np.prod(shape))
        out[name] = (o, o + size)
        o += size
    return out


@dataclass(frozen=True)
class KernelLayout:
    """Shapes and offsets of the kernel's buffers for one wing pair and model.

    n_stations: the lifting line's 2N stations; n_phi: the longer twist
    grid (per stroke); n_phi_down, n_phi_up: each stroke's grid; n_harmonics:
    of the flap law; nv: the model's dofs; wake: the unsteady model's
    vortex wake, whose factors V and (U Sigma)^T (aero.wake.vortex_wake) the
    "wake" block holds, one after the other; tilt: Weissinger's lifting line,
    whose tilt B (aero.lifting_line.WeissingerLine) the "tilt" block holds.
    """
    n_stations: int
    n_phi_down: int
    n_phi_up: int
    n_harmonics: int
    nv: int
    n_wind: int = 0          # samples of the frozen wind field (0: a steady wind only)
    wake: bool = False
    tilt: bool = False

    def __post_init__(self) -> None:
        if self.n_harmonics > MAX_HARMONICS:
            raise ValueError(f"kinematics: at most {MAX_HARMONICS} harmonics, got {self.n_harmonics}")

    @property
    def n_phi(self) -> int:
        return max(self.n_phi_down, self.n_phi_up)

    def static_shapes(self) -> dict:
        n, half = self.n_stations, self.n_stations // 2
        wake = (2, N_FILTERS, 2, half * WAKE_RANK) if self.wake else (0,)
        tilt = (2, half, half) if self.tilt else (0,)
        return dict(prm=(N_PRM,), stat=(N_STAT, n), g_halves=(2, half, half), wake=wake, tilt=tilt,
                    twist_grid=(2, self.n_phi), twist_table=(2, self.n_phi, n), unsteady=(N_UNSTEADY_BLOCK,),
                    wind_field=(self.n_wind, 3))

    def out_shapes(self) -> dict:
        return dict(wrench=(N_WRENCH, WRENCH_WIDTH), stations=(N_ST, self.n_stations), scalars=(N_SC,),
                    rates=(N_STATES, self.n_stations), scratch=(N_SCRATCH,))

    def _views(self, buf: np.ndarray, shapes: dict) -> dict:
        return {name: buf[a:b].reshape(shapes[name]) for name, (a, b) in _offsets(shapes).items()}

    def new_static(self) -> tuple[np.ndarray, dict]:
        """A zeroed ``static`` buffer and its named views."""
        shapes = self.static_shapes()
        buf = np.zeros(sum(b - a for a, b in _offsets(shapes).values()))
        return buf, self._views(buf, shapes)

    def new_out(self) -> tuple[np.ndarray, dict]:
        """A zeroed ``out`` buffer and its named views."""
        shapes = self.out_shapes()
        buf = np.zeros(sum(b - a for a, b in _offsets(shapes).values()))
        return buf, self._views(buf, shapes)

    def new_ints(self, body_ids: Sequence[int], chains: np.ndarray, act_adr: int = -1) -> np.ndarray:
        """The ``ints`` buffer: header, body ids (N_IDS,), dof chains (N_WRENCH, nv);
        act_adr: the first of the unsteady states in d.act (-1: none)."""
        st, ot = _offsets(self.static_shapes()), _offsets(self.out_shapes())
        header = np.zeros(N_HEADER, dtype=np.int64)
        header[H_N_STATIONS], header[H_N_PHI_MAX] = self.n_stations, self.n_phi
        header[H_N_PHI_DOWN], header[H_N_PHI_UP] = self.n_phi_down, self.n_phi_up
        header[H_N_HARM], header[H_NV] = self.n_harmonics, self.nv
        header[H_STAT], header[H_G], header[H_WAKE] = st["stat"][0], st["g_halves"][0], st["wake"][0]
        header[H_TILT], header[H_TILT_N] = st["tilt"][0], self.n_stations // 2 if self.tilt else 0
        header[H_GRID], header[H_TABLE], header[H_UNST] = (st["twist_grid"][0], st["twist_table"][0],
                                                            st["unsteady"][0])
        header[H_STATIC_END] = st["unsteady"][1]
        header[H_WIND], header[H_WIND_END] = st["wind_field"]
        header[H_ST], header[H_SC], header[H_RATES] = ot["stations"][0], ot["scalars"][0], ot["rates"][0]
        header[H_OUT_END] = ot["rates"][1]     # the end of the rates (the scratch follows: H_SCRATCH)
        header[H_SCRATCH] = ot["scratch"][0]
        header[H_WARM] = 0 if act_adr >= 0 else -1   # the lifting line's warm start: d.userdata[0:2N]
        header[H_ACT] = act_adr
        chains = np.asarray(chains, dtype=np.int64)
        if chains.shape != (N_WRENCH, self.nv):
            raise ValueError(f"dof chains must be ({N_WRENCH}, {self.nv}), got {chains.shape}")
        return np.concatenate([header, np.asarray(body_ids, dtype=np.int64), chains.ravel()])
