"""The passive-force callback: MuJoCo kinematics in, per-strip aero out.

``mujoco.set_mjcb_passive`` is process-global (DESIGN.md section 10): one
callback serves every model in the process. :class:`AeroCallback` is installed
after the model is compiled, removed when the run ends (also on error), and a
second one is refused while one is installed. Forces are added to
``d.qfrc_passive`` with one ``mj_applyFT`` per wrench (two wings, tail,
fuselage), never written over it.
"""
from __future__ import annotations

import mujoco
import numpy as np

from fwuav_mj import aero_kernel as K


class CallbackBusyError(RuntimeError):
    """Another simulation already owns MuJoCo's process-global passive callback."""


class AeroCallback:
    """Aerodynamic loads of one vehicle model, ready to install.

    wing: aero.wing.WingPair; model/data: the compiled vehicle; vehicle: the
    vehicle file. Per-step outputs are kept in ``wrench`` (4, 9), ``stations``
    (2N, N_ST) and ``scalars`` (N_SC,) for logging (see aero_kernel).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, wing, vehicle,
                 wind_w=(0.0, 0.0, 0.0), apply=True):
        self.model, self.data, self.wing = model, data, wing
        self.apply = apply
        name2id = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n)
        fus = name2id("fuselage")
        tail = name2id("tail")
        self.body_ids = np.array([model.body_rootid[fus], name2id("wing_left"), name2id("wing_right"),
                                  tail, fus], dtype=np.int64)
        self.has_tail = tail >= 0
        n = wing.n_stations
        # Station quarter-chord points in their own wing frame: (0, +-y, 0).
        self.strip_r = np.zeros((n, 3))
        self.strip_r[:, 1] = wing.side * wing.span_y_m
        self.strip_wing = np.where(wing.side > 0, 0, 1).astype(np.int64)
        kin = wing.kinematics
        tw = wing.twist_table
        t = vehicle.tail
        prm = np.zeros(K.N_PRM)
        prm[K.P_RHO] = vehicle.environment.air_density_kgpm3
        prm[K.P_CD0] = vehicle.wing.profile_drag_coeff
        prm[K.P_OMEGA] = kin.omega_radps
        prm[K.P_TOP], prm[K.P_BOT], prm[K.P_BLEND] = tw.top_phase, tw.bottom_phase, tw.blend_fraction
        prm[K.P_TAIL_AC_X] = -t.ac_from_hinge_m
        prm[K.P_TAIL_AREA], prm[K.P_TAIL_CL0] = t.area_m2, t.lift_coeff_zero
        prm[K.P_TAIL_CLA], prm[K.P_TAIL_AV] = t.lift_slope_per_rad, t.wake_factor
        prm[K.P_FUS_CDA] = vehicle.fuselage.drag_area_m2
        prm[K.P_WIND_X:K.P_WIND_Z + 1] = wind_w
        self.prm = prm
        self.fourier_a, self.fourier_b = kin.a_array, kin.b_array
        self.wrench = np.zeros((4, 9))
        self.stations = np.zeros((n, K.N_ST))
        self.scalars = np.zeros(K.N_SC)
        # Views into MjData stay valid for the data's lifetime: take them once.
        self._xpos, self._xmat, self._cvel = data.xpos, data.xmat, data.cvel
        self._com, self._qfrc = data.subtree_com, data.qfrc_passive
        targets = [self.body_ids[K.I_WING_L], self.body_ids[K.I_WING_R], tail, fus]
        self._applies = [(self.wrench[i, 0:3], self.wrench[i, 3:6], self.wrench[i, 6:9], int(b))
                         for i, b in enumerate(targets) if b >= 0]
        self._args = (self._xpos, self._xmat, self._cvel, self._com, self.body_ids, self.prm,
                      self.fourier_a, self.fourier_b, self.strip_r, self.strip_wing,
                      wing.span_y_m, wing.chord_m, wing.width_m, wing.G, wing.W,
                      wing.phi_down, wing.table_down, wing.phi_up, wing.table_up,
                      self.wrench, self.stations, self.scalars)
        self.installed = False

    def compute(self) -> None:
        """Evaluate the loads at the data's current state (no forces applied)."""
        K.vehicle_loads(self.data.time, *self._args)

    def __call__(self, m, d) -> None:
        if d is not self.data:
            return  # another model's step: not ours to load
        K.vehicle_loads(d.time, *self._args)
        if self.apply:
            for force, torque, point, body in self._applies:
                mujoco.mj_applyFT(m, d, force, torque, point, body, self._qfrc)

    def install(self) -> None:
        """Become MuJoCo's passive callback (after the model is compiled)."""
        current = mujoco.get_mjcb_passive()
        if current is not None:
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
