"""The passive-force callback: MuJoCo kinematics in, per-strip aero out.

``mujoco.set_mjcb_passive`` is process-global (DESIGN.md section 10): one
callback serves every model in the process. :class:`AeroCallback` is installed
after the model is compiled, removed when the run ends (also on error), and a
second one is refused while one is installed. Forces are added to
``d.qfrc_passive`` (never written over), one wrench per wing, one for the
tail and one for the fuselage, as J^T [f; tau] inside the kernel (see
fwuav_mj.sim.kernel for why not mj_applyFT).
"""
from __future__ import annotations

import mujoco
import numpy as np

from fwuav_mj.sim import kernel as K


class CallbackBusyError(RuntimeError):
    """Another simulation already owns MuJoCo's process-global passive callback."""


def dof_chain(model: mujoco.MjModel, body_id: int) -> np.ndarray:
    """The dofs that move ``body_id``, from its own up to the root (nv,), -1 padded."""
    chain = np.full(model.nv, -1, dtype=np.int64)
    if body_id < 0:
        return chain
    b = body_id
    while b > 0 and model.body_dofnum[b] == 0:
        b = model.body_parentid[b]
    j = model.body_dofadr[b] + model.body_dofnum[b] - 1 if b > 0 else -1
    i = 0
    while j >= 0:
        chain[i] = j
        i += 1
        j = model.dof_parentid[j]
    return chain


class AeroCallback:
    """Aerodynamic loads of one vehicle model, ready to install.

    wing: aero.wing.WingPair; model/data: the compiled vehicle; vehicle: the
    vehicle file; apply: the aero loads act on the model (False evaluates them
    for logging only); rigid: the thesis' rigid model (aero_kernel P_RIGID). Per-step outputs are kept in ``wrench`` (4, 9),
    ``stations`` (N_ST, 2N) and ``scalars`` (N_SC,) (see aero_kernel).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, wing, vehicle,
                 wind_w=(0.0, 0.0, 0.0), apply=True, rigid=False, pitch_rate_damping_nms=0.0,
                 eq517_extra_iyy_kgm2=0.0):
        self.model, self.data, self.wing = model, data, wing
        name2id = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n)
        fus = name2id("fuselage")
        tail = name2id("tail")
        wl, wr = name2id("wing_left"), name2id("wing_right")
        self.body_ids = np.array([model.body_rootid[fus], wl, wr, tail, fus], dtype=np.int64)
        # Rigid model: the wings' loads act on the one rigid body (fuselage dofs).
        wing_targets = (fus, fus) if rigid else (wl, wr)
        chains = np.stack([dof_chain(model, b) for b in (*wing_targets, tail, fus)])
        self.ints = np.concatenate([self.body_ids, chains.ravel()])
        self.has_tail = tail >= 0
        n = wing.n_stations
        n_phi = max(wing.phi_down.size, wing.phi_up.size)
        kin = wing.kinematics
        if len(kin.fourier_b_rad) > K.MAX_HARMONICS:
            raise ValueError(f"kinematics: at most {K.MAX_HARMONICS} harmonics")
        self.static = np.zeros(K.static_size(n, n_phi))
        views, o = [], 0
        for shape in ((K.N_PRM,), (K.N_STAT, n), wing.G_halves.shape, wing.W_halves.shape,
                      (2, n_phi), (2, n_phi, n)):
            size = int(np.prod(shape))
            views.append(self.static[o:o + size].reshape(shape))
            o += size
        prm, stat, g_halves, w_halves, tw_grid, tw_tab = views
        stat[K.T_RY] = wing.side * wing.span_y_m    # strip point (0, +-y, 0) in its wing frame
        stat[K.T_WING] = np.where(wing.side > 0, 0.0, 1.0)
        stat[K.T_SPAN_Y] = wing.span_y_m
        stat[K.T_CHORD] = wing.chord_m
        stat[K.T_WIDTH] = wing.width_m
        g_halves[:] = wing.G_halves
        w_halves[:] = wing.W_halves
        for s, (grid, tab) in enumerate(((wing.phi_down, wing.table_down), (wing.phi_up, wing.table_up))):
            tw_grid[s, :grid.size] = grid
            tw_tab[s, :grid.size] = tab
        tw = wing.twist_table
        t = vehicle.tail
        prm[K.P_RHO] = vehicle.environment.air_density_kgpm3
        prm[K.P_CD0] = vehicle.wing.profile_drag_coeff
        prm[K.P_OMEGA] = kin.omega_radps
        prm[K.P_TOP], prm[K.P_BOT], prm[K.P_BLEND] = tw.top_phase, tw.bottom_phase, tw.blend_fraction
        prm[K.P_TAIL_AC_X] = -t.ac_from_hinge_m
        prm[K.P_TAIL_AREA], prm[K.P_TAIL_CL0] = t.area_m2, t.lift_coeff_zero
        prm[K.P_TAIL_CLA], prm[K.P_TAIL_AV] = t.lift_slope_per_rad, t.wake_factor
        prm[K.P_FUS_CDA] = vehicle.fuselage.drag_area_m2
        prm[K.P_WIND_X:K.P_WIND_Z + 1] = wind_w
        # apply = the aero loads act. The rigid model's eq 3.18 wing inertia
        # force is not aerodynamic: it acts with aero off too.
        prm[K.P_AERO] = 1.0 if apply else 0.0
        prm[K.P_APPLY] = 1.0 if (apply or rigid or pitch_rate_damping_nms) else 0.0
        prm[K.P_EQ517_IYY] = eq517_extra_iyy_kgm2
        prm[K.P_RIGID] = 1.0 if rigid else 0.0
        prm[K.P_WING_MASS] = vehicle.wing.mass_kg
        prm[K.P_WING_CG_R] = vehicle.wing.cg_from_hinge_m
        # eq 5.7: cm per deg -> m per rad
        prm[K.P_CG_SHIFT_M_PER_RAD] = vehicle.rigid.cg_shift_slope_cm_per_deg * 0.01 * 180.0 / np.pi
        prm[K.P_PITCH_DAMPING] = pitch_rate_damping_nms
        for w, b in enumerate((wl, wr)):
            j = model.body_jntadr[b]
            prm[K.P_HINGE + 3 * w:K.P_HINGE + 3 * w + 3] = model.body_pos[b]
            axis = np.empty(3)
            mujoco.mju_rotVecQuat(axis, model.jnt_axis[j], model.body_quat[b])  # in the fuselage frame
            prm[K.P_AXIS + 3 * w:K.P_AXIS + 3 * w + 3] = axis
        prm[K.P_N_PHI_DOWN], prm[K.P_N_PHI_UP] = wing.phi_down.size, wing.phi_up.size
        prm[K.P_N_STATIONS], prm[K.P_N_PHI_MAX] = n, n_phi
        nh = len(kin.fourier_b_rad)
        prm[K.P_N_HARM] = nh
        prm[K.P_FOURIER:K.P_FOURIER + nh + 1] = kin.a_array
        prm[K.P_FOURIER + nh + 1:K.P_FOURIER + 2 * nh + 1] = kin.b_array
        self.prm = prm
        self.out = np.zeros(K.out_size(n))
        self.wrench = self.out[:36].reshape(4, 9)
        self.stations = self.out[36:36 + K.N_ST * n].reshape(K.N_ST, n)
        self.scalars = self.out[36 + K.N_ST * n:]
        # Views into MjData stay valid for the data's lifetime: take them once.
        self._args = (data.xpos, data.xmat, data.cvel, data.subtree_com, data.cdof, data.qfrc_passive,
                      self.ints, self.static, self.out)
        self._kernel = K.vehicle_loads
        self.installed = False

    @property
    def apply(self) -> bool:
        """Whether the aerodynamic loads act on the model."""
        return self.prm[K.P_AERO] != 0.0

    def compute(self) -> None:
        """Evaluate the loads at the data's current state, applying nothing."""
        keep = self.prm[K.P_APPLY]
        self.prm[K.P_APPLY] = 0.0
        try:
            K.vehicle_loads(self.data.time, *self._args)
        finally:
            self.prm[K.P_APPLY] = keep

    def __call__(self, m, d) -> None:
        if d is self.data:  # another model's step is not ours to load
            self._kernel(d.time, *self._args)

    def install(self) -> None:
        """Become MuJoCo's passive callback (after the model is compiled)."""
        if mujoco.get_mjcb_passive() is not None:
            raise CallbackBusyError(
                "another simulation is running in this process (MuJoCo's passive callback is "
                "process-global); run simulations one after another or in separate processes")
        mujoco.set_mjcb_passive(self)
        self.installed = True

    def remove(self) -> None:
        """Uninstall, if installed by us."""
        if self.installed:
            if mujoco.get_mjcb_passive() is self:
                mujoco.set_mjcb_passive(None)
            self.installed = False

    def __enter__(self):
        self.install()
        return self

    def __exit__(self, *exc):
        self.remove()
        return False
