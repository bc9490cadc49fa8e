"""The passive-force callback: MuJoCo kinematics in, per-strip aero out.

``mujoco.set_mjcb_passive`` is process-global (docs/mujoco_conventions.md): one
callback serves every model in the process. :class:`AeroCallback` registers
its data with the native cfuncs (fwuav_mj.sim.native) after the model is
compiled and unregisters it when the run ends (also on error); several may
be installed at once, each serving only its own data; a foreign (Python)
callback is refused. Forces are added to ``d.qfrc_passive`` (never written
over), one wrench per wing, one for the tail, one for the fuselage and one
for the fin, as J^T [f; tau] inside the kernel (see fwuav_mj.sim.kernel for
why not mj_applyFT).
"""
from __future__ import annotations

import weakref
from collections.abc import Sequence

import mujoco
import numpy as np

from aero.kinematics import FlapClock
from aero.turbulence import WindField
from aero.unsteady import N_STATES, rest_states
from aero.unsteady_wing import UnsteadyWingPair
from aero.wake import N_FILTERS
from aero.wing import WingPair
from fwuav_mj.sim import kernel as K
from fwuav_mj.sim import layout as L
from fwuav_mj.sim import native
from fwuav_mj.sim.index import VehicleIndex, dof_chain
from fwuav_mj.vehicle import Vehicle


class CallbackBusyError(RuntimeError):
    """A callback that is not ours owns MuJoCo's process-global passive, act_dyn or control callback."""


class AeroCallback:
    """Aerodynamic loads of one vehicle model, ready to install.

    wing: the wing pair; model/data: the compiled vehicle; index: its ids;
    vehicle: the vehicle file; wind: the air it flies through (steady and a
    frozen field, aero.turbulence.WindField); apply: the aero loads act on the model (False
    evaluates them for logging only); rigid: the thesis' rigid model;
    lateral: the fin and the fuselage's side force (False: the thesis'
    vehicle, no lateral aerodynamics besides the wings). Per-step
    outputs are kept in ``wrench`` (N_WRENCH, 9), ``stations`` (N_ST, 2N) and
    ``scalars`` (N_SC,) (rows in fwuav_mj.sim.layout).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, index: VehicleIndex, wing: WingPair,
                 vehicle: Vehicle, wind: WindField = WindField(), apply: bool = True,
                 rigid: bool = False, pitch_rate_damping_nms: float = 0.0, eq517_extra_iyy_kgm2: float = 0.0,
                 lateral: bool = True) -> None:
        self.model, self.data, self.wing = model, data, wing
        ix = index
        body_ids = (ix.root, ix.wing_left, ix.wing_right, ix.tail, ix.fuselage, ix.fin)
        # Rigid model: the wings' loads act on the one rigid body (fuselage dofs).
        wing_targets = (ix.fuselage, ix.fuselage) if rigid else (ix.wing_left, ix.wing_right)
        chains = np.stack([dof_chain(model, b) for b in (*wing_targets, ix.tail, ix.fuselage, ix.fin)])
        kin = wing.kinematics
        samples = wind.samples_w_mps
        self.layout = L.KernelLayout(wing.n_stations, wing.phi_down.size, wing.phi_up.size,
                                     len(kin.fourier_b_rad), model.nv, 0 if samples is None else samples.shape[0],
                                     wake=isinstance(wing, UnsteadyWingPair) and wing.has_vortex_wake,
                                     tilt=wing.line.tilt_halves.shape[1] > 0)
        self.unsteady = isinstance(wing, UnsteadyWingPair)
        self._act_slice = slice(0, 0)
        if self.unsteady:
            a = ix.aero_states
            if a is None:
                raise ValueError("the unsteady model needs the aero_states actuator (ModelOptions.aero_states)")
            adr, num = int(model.actuator_actadr[a]), int(model.actuator_actnum[a])
            if num != N_STATES * wing.n_stations:
                raise ValueError(f"aero_states: {num} activations for {N_STATES * wing.n_stations} states")
            self._act_slice = slice(adr, adr + num)
        self.ints = self.layout.new_ints(body_ids, chains, self._act_slice.start if self.unsteady else -1)
        self.static, sv = self.layout.new_static()
        _fill_stations(sv["stat"], wing)
        sv["g_halves"][:] = wing.solve_halves
        if self.layout.tilt:
            sv["tilt"][:] = wing.line.tilt_halves
        if self.layout.wake:
            sv["wake"][0], sv["wake"][1] = wing.wake_v.reshape(N_FILTERS, 2, -1), wing.wake_ut.reshape(N_FILTERS, 2, -1)
        for s, (grid, tab) in enumerate(((wing.phi_down, wing.table_down), (wing.phi_up, wing.table_up))):
            sv["twist_grid"][s, :grid.size] = grid
            sv["twist_table"][s, :grid.size] = tab
        self.prm, self.stat = sv["prm"], sv["stat"]
        _fill_parameters(self.prm, vehicle, wing, wind.steady_w_mps, apply, rigid, pitch_rate_damping_nms,
                         eq517_extra_iyy_kgm2)
        if samples is not None:   # the frozen field along world x (fwuav_mj.sim.wind_kernel)
            sv["wind_field"][:] = samples
            self.prm[L.P_FIELD_X0], self.prm[L.P_FIELD_STEP] = wind.x0_m, wind.step_m
        if lateral:   # the fin (on the tail, if any) and the fuselage's side force
            fin = vehicle.fin
            self.prm[L.P_FIN_AREA], self.prm[L.P_FIN_CLA] = fin.area_m2, fin.lift_slope_per_rad
            self.prm[L.P_FIN_AC_X], self.prm[L.P_FIN_AC_Z] = fin.ac_from_hinge_m, fin.ac_height_m
            self.prm[L.P_FUS_SIDE] = vehicle.fuselage.side_force_area_m2
        _fill_hinges(self.prm, model, (ix.wing_left, ix.wing_right))
        if self.unsteady:
            self.prm[L.P_MODEL] = L.MODEL_UNSTEADY
            u = sv["unsteady"]
            u[L.U_POLAR:L.U_LAG], u[L.U_LAG:L.U_SOLVER], u[L.U_SOLVER:] = wing.polar_vec, wing.lag, wing.solver
        self.out, ov = self.layout.new_out()
        self.wrench, self.stations, self.scalars = ov["wrench"], ov["stations"], ov["scalars"]
        self.rates = ov["rates"]
        # Views into MjData stay valid for the data's lifetime: take them once.
        self._args = (data.xpos, data.xmat, data.cvel, data.subtree_com, data.cdof, data.qfrc_passive,
                      data.act, data.userdata, self.ints, self.static, self.out)
        self._act_dot = data.act_dot[self._act_slice]
        self._rates_flat = self.rates.reshape(-1)
        self.installed = False
        native.passive_pointer()       # compiled now (once per process), not in the run's time

    @property
    def aero_states(self) -> np.ndarray:
        """The unsteady states (N_STATES, 2N), a view of d.act; (N_STATES, 0) for the thesis model."""
        a = self.data.act[self._act_slice]
        return a.reshape(N_STATES, -1) if a.size else np.zeros((N_STATES, 0))

    @property
    def aero_state_slice(self) -> slice:
        """Where the unsteady model's states are in d.act (empty for the thesis model)."""
        return self._act_slice

    @property
    def apply(self) -> bool:
        """Whether the aerodynamic loads act on the model."""
        return self.prm[L.P_AERO] != 0.0

    def set_flap_clock(self, clock: FlapClock) -> None:
        """The flap law's clock (frequency and phase) the kernel flaps by."""
        self.prm[L.P_OMEGA], self.prm[L.P_FLAP_T0], self.prm[L.P_FLAP_PHASE0] = (
            clock.omega_radps, clock.t0_s, clock.phase0_rad)

    def compute(self) -> None:
        """Evaluate the loads at the data's current state, applying nothing."""
        keep = self.prm[L.P_APPLY]
        self.prm[L.P_APPLY] = 0.0
        try:
            K.vehicle_loads(self.data.time, *self._args)
        finally:
            self.prm[L.P_APPLY] = keep

    def start_run(self) -> None:
        """A run starts from the data's state: the unsteady states at rest for
        its flow (settle_states) and the run's section extremes
        (sc[RUN_SCALARS]) anew."""
        self.settle_states()
        self.scalars[L.RUN_SCALARS] = 0.0

    def settle_states(self, passes: int = 40) -> None:
        """The unsteady states at rest for the data's current flow: lag states
        A_i alpha_qs and the attached fraction f_static (fixed-point passes),
        then mj_forward at them. Nothing for the thesis model."""
        if not self.unsteady:
            return
        n = self.wing.n_stations
        states = self.data.act[self._act_slice].reshape(N_STATES, n)
        for _ in range(passes):
            self.compute()
            rest_states(self.stations[L.S_AQS], self.stations[L.S_AE], self.wing.lag, self.wing.polar_vec, states,
                        self.stations[L.S_GAMMA])
        self.data.act[self._act_slice] = states.reshape(-1)
        mujoco.mj_forward(self.model, self.data)

    def install(self) -> None:
        """Let MuJoCo's passive (and, for the unsteady model, act_dyn) callback
        serve this data: the native cfuncs (fwuav_mj.sim.native), installed
        by address, find its buffers by the data's address, so several
        simulations may step at once. Refused (CallbackBusyError) if another
        (Python) passive or act_dyn callback is installed."""
        # mj_forward computes the passive forces (the kernel, which leaves the unsteady rates in
        # ``rates``) before the actuation, so the rates belong to the same state; with actdim > 1
        # the act_dyn callback writes act_dot itself
        try:
            native.attach(self.data, self.ints, self.static, self.out, self._act_dot if self.unsteady else None,
                          self._rates_flat if self.unsteady else None)
        except native.ForeignCallbackError as exc:
            raise CallbackBusyError(str(exc)) from None
        # never leave a freed data's addresses behind, even if remove() is not called
        self._finalizer = weakref.finalize(self, native.detach, native.address(self.data))
        self.installed = True

    def remove(self) -> None:
        """Serve this data no more; the last one out uninstalls the cfuncs."""
        if self.installed:
            self._finalizer.detach()
            native.detach(self.data)
            self.installed = False

    def __enter__(self) -> AeroCallback:
        self.install()
        return self

    def __exit__(self, *exc: object) -> bool:
        self.remove()
        return False


def _fill_stations(stat: np.ndarray, wing: WingPair) -> None:
    """Static station rows: strip point (x, +-y, 0) in its wing frame, wing, y, chord, width,
    the lifting line's downwash per circulation."""
    stat[L.T_RY] = wing.side * wing.span_y_m
    stat[L.T_WING] = np.where(wing.side > 0, 0.0, 1.0)
    half = wing.n_stations // 2   # the kernel's per-wing loops take stations 0..N-1 as the left wing
    if not (np.all(stat[L.T_WING, :half] == 0.0) and np.all(stat[L.T_WING, half:] == 1.0)):
        raise ValueError("stations: the left wing's must come first (aero.lifting_line's order)")
    stat[L.T_SPAN_Y] = wing.span_y_m
    stat[L.T_CHORD] = wing.chord_m
    stat[L.T_WIDTH] = wing.width_m
    stat[L.T_RX] = wing.quarter_chord_x_m
    stat[L.T_W_PER_GAMMA] = wing.w_per_gamma


def _fill_parameters(prm: np.ndarray, vehicle: Vehicle, wing: WingPair, wind_w: Sequence[float] | np.ndarray, apply: bool,
                     rigid: bool, pitch_rate_damping_nms: float, eq517_extra_iyy_kgm2: float) -> None:
    """The float parameters of the kernel from the vehicle file and the run."""
    kin, tw, t = wing.kinematics, wing.twist_table, vehicle.tail
    prm[L.P_RHO] = vehicle.environment.air_density_kgpm3
    prm[L.P_CD0] = vehicle.wing.profile_drag_coeff
    prm[L.P_OMEGA] = kin.omega_radps
    prm[L.P_TOP], prm[L.P_BOT], prm[L.P_BLEND] = tw.top_phase, tw.bottom_phase, tw.blend_fraction
    prm[L.P_TAIL_AC_X] = -t.ac_from_hinge_m
    prm[L.P_TAIL_AREA], prm[L.P_TAIL_CL0] = t.area_m2, t.lift_coeff_zero
    prm[L.P_TAIL_CLA], prm[L.P_TAIL_AV] = t.lift_slope_per_rad, t.wake_factor
    prm[L.P_FUS_CDA] = vehicle.fuselage.drag_area_m2
    prm[L.P_WIND_X:L.P_WIND_Z + 1] = wind_w
    # apply = the aero loads act. The rigid model's eq 3.18 wing inertia
    # force is not aerodynamic: it acts with aero off too.
    prm[L.P_AERO] = 1.0 if apply else 0.0
    prm[L.P_APPLY] = 1.0 if (apply or rigid or pitch_rate_damping_nms) else 0.0
    prm[L.P_EQ517_IYY] = eq517_extra_iyy_kgm2
    # the real section's stall, whichever model flies: the physical check of every run
    u = vehicle.unsteady
    prm[L.P_STALL_ALPHA0] = np.radians(u.zero_lift_aoa_deg)
    prm[L.P_STALL_RANGE] = np.radians(u.stall_aoa_deg - u.zero_lift_aoa_deg)
    prm[L.P_RIGID] = 1.0 if rigid else 0.0
    prm[L.P_WING_MASS] = vehicle.wing.mass_kg
    prm[L.P_WING_CG_R] = vehicle.wing.cg_from_hinge_m
    # eq 5.7: cm per deg -> m per rad
    prm[L.P_CG_SHIFT_M_PER_RAD] = vehicle.rigid.cg_shift_slope_cm_per_deg * 0.01 * 180.0 / np.pi
    prm[L.P_PITCH_DAMPING] = pitch_rate_damping_nms
    nh = len(kin.fourier_b_rad)
    prm[L.P_FOURIER:L.P_FOURIER + nh + 1] = kin.a_array
    prm[L.P_FOURIER + nh + 1:L.P_FOURIER + 2 * nh + 1] = kin.b_array


def _fill_hinges(prm: np.ndarray, model: mujoco.MjModel, wing_bodies: Sequence[int]) -> None:
    """Hinge positions and axes in the fuselage frame (the rigid model poses the wings with them)."""
    for w, b in enumerate(wing_bodies):
        j = model.body_jntadr[b]
        prm[L.P_HINGE + 3 * w:L.P_HINGE + 3 * w + 3] = model.body_pos[b]
        axis = np.empty(3)
        mujoco.mju_rotVecQuat(axis, model.jnt_axis[j], model.body_quat[b])  # in the fuselage frame
        prm[L.P_AXIS + 3 * w:L.P_AXIS + 3 * w + 3] = axis
