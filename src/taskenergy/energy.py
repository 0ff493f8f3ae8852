"""From joint torques and speeds to electric power and energy, with a breakdown.

Per-sample power terms (:func:`sample_power`), the split into consumed and
recovered power (Eq. 19), the time integral (Eq. 20) and the energy the drives
draw under each regeneration mode.  The compiled pipeline
(:mod:`taskenergy.pipeline`) calls these for every joint and time sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._jit import kernel
from .drives import electric_power, motor_current, motor_shaft_torque, motor_torque, motor_voltage

#: Names of the energy breakdown terms [J]; they add up to the drawn energy.
BREAKDOWN_TERMS = (
    "copper",
    "friction",
    "gravity",
    "kinetic",
    "gearbox",
    "driver",
    "emf_mismatch",
    "dumped",
)

BREAKDOWN_DOC = {
    "copper": "Joule loss R i^2 in the windings",
    "friction": "work of Coulomb and viscous friction",
    "gravity": "work against gravity (potential-energy change)",
    "kinetic": "kinetic-energy change (zero rest to rest, up to the time grid)",
    "gearbox": "gearbox loss",
    "driver": "driver (inverter) loss",
    "emf_mismatch": "energy created by a back-emf constant that differs from K_t "
    "(nonzero only in the 'printed' variants)",
    "dumped": "braking energy not recovered (burnt in the braking resistor)",
}

REGENERATION_MODES = ("none", "per_axis", "shared_bus")


@kernel
def split_power(P: float) -> tuple[float, float]:
    """Consumed and recovered power [W]: Par4 paper, Eq. 19, P_e = P_c - P_r."""
    if P >= 0.0:
        return P, 0.0
    return 0.0, -P


@kernel
def sample_power(qd, qdd, tau, K_r, eta_r, gear_printed, I_m, f_v, f_s, K_t, K_e, R, eta_d, regen):
    """Drive chain of one joint at one sample (Par4 paper, Eqs. 16-18; SCARA paper, Eqs. 18-23).

    Parameters: joint speed ``qd`` [rad/s], acceleration ``qdd`` [rad/s^2],
    load torque ``tau`` [N m] (what the robot's dynamics gives at the joint)
    and the joint's drive constants (see :class:`taskenergy.drives.DriveArrays`).

    Returns
    -------
    (P_e [W], i [A], copper loss R i^2 [W], power into the gearbox
    tau_gear qd_m [W], terminal power v i [W], motor-shaft friction power
    [W], rotor power I_m qdd_m qd_m [W]).
    """
    qd_m = K_r * qd
    qdd_m = K_r * qdd
    tau_gear = motor_torque(tau, qd, K_r, eta_r, gear_printed)
    tau_m = motor_shaft_torque(tau_gear, qd_m, qdd_m, I_m, f_v, f_s)
    i = motor_current(tau_m, K_t)
    v = motor_voltage(i, qd_m, R, K_e)
    rotor = I_m * qdd_m * qd_m
    friction = (tau_m - tau_gear) * qd_m - rotor
    return electric_power(v, i, eta_d, regen), i, R * i * i, tau_gear * qd_m, v * i, friction, rotor


def motor_sum(x: np.ndarray) -> np.ndarray:
    """Sum over the motors of x (n, n_joints): (n,), the columns added in order.

    numpy reduces a short contiguous axis through its general iterator: ``x.sum(axis=1)`` of
    10,000 x 3 took 144 us against 15 us column by column (2026-12-16), and a map takes five.
    """
    out = x[:, 0].copy()
    for j in range(1, x.shape[1]):
        out += x[:, j]
    return out


def torque_index(tau_sq: np.ndarray, duration: float) -> np.ndarray:
    """Gravity-aware index of a trajectory [N m]: sqrt(sum_j int_0^T tau_j^2 dt / T), tau_sq (n, n_joints).

    The RMS of the rigid-body joint torques (inertia, velocity terms and
    gravity; not friction, not the drives): the copper loss of identical unit
    motors on every joint.  Unlike the TEI (SCARA paper, Eq. 7), which sees
    only the inertia ellipse along the path, it carries the cost of holding a
    spatial arm against gravity (docs/model-notes.md, "Serial arms", LEI/TEI).
    """
    return np.sqrt(motor_sum(tau_sq) / duration)


@dataclass
class EnergyArrays:
    """Per-trajectory energies of n placements (Par4 paper, Eq. 20).

    E_c, E_e, E_r : (n, n_joints) [J] consumed, net and recovered energy per
        motor (Eq. 20 before the sum over motors).
    E_bus_c, E_bus_r : (n,) [J] energy drawn from / returned to a DC bus shared
        by all drives (motor powers summed before clipping).
    breakdown : dict of (n,) [J], keys :data:`BREAKDOWN_TERMS` but ``dumped``
        (which depends on the regeneration mode, see :meth:`dumped`).
    peak_torque : (n, n_joints) [N m] max |tau|; peak_current : (n, n_joints) [A].
    tau_sq : (n, n_joints) [N^2 m^2 s] integral of the squared rigid-body joint
        torque (tau without joint friction), for :func:`torque_index`.
    feasible : (n,) bool; infeasible rows are NaN.
    coarse : (n, 2 n_joints + 2 [+ 7]) [J] with twice the time step (for the error estimate,
        :mod:`taskenergy.sampling`): E_c and E_r of each motor, the bus's E_c and E_r [and the
        breakdown terms but ``dumped``, when computed]; (n, 0) when not computed
        (:meth:`with_twice_the_step`).
    """

    E_c: np.ndarray
    E_e: np.ndarray
    E_r: np.ndarray
    E_bus_c: np.ndarray
    E_bus_r: np.ndarray
    breakdown: dict[str, np.ndarray]
    peak_torque: np.ndarray
    peak_current: np.ndarray
    feasible: np.ndarray
    tau_sq: np.ndarray
    coarse: np.ndarray

    def drawn(self, regeneration: str) -> np.ndarray:
        """The energy the drives draw [J], shape (n,), under a regeneration mode.

        ``none``: only consumed power counts (Par4 paper, Eqs. 19-20), E_c;
        ``per_axis``: each drive returns its braking power, E_e;
        ``shared_bus``: the motors' powers are summed before clipping.
        """
        if regeneration == "none":
            return motor_sum(self.E_c)
        if regeneration == "per_axis":
            return motor_sum(self.E_e)
        if regeneration == "shared_bus":
            return self.E_bus_c
        raise ValueError(f"regeneration must be one of {REGENERATION_MODES}, not {regeneration!r}")

    def dumped(self, regeneration: str) -> np.ndarray:
        """Braking energy [J], shape (n,), that the regeneration mode throws away."""
        return self.drawn(regeneration) - motor_sum(self.E_e)

    @classmethod
    def in_sequence(cls, parts: list[EnergyArrays]) -> EnergyArrays:
        """The energies of moves executed one after the other (a cycle): sums, peak maxima."""
        add = lambda name: sum(getattr(p, name) for p in parts)  # noqa: E731
        peak = lambda name: np.maximum.reduce([getattr(p, name) for p in parts])  # noqa: E731
        return cls(
            add("E_c"), add("E_e"), add("E_r"), add("E_bus_c"), add("E_bus_r"),
            {k: sum(p.breakdown[k] for p in parts) for k in parts[0].breakdown},
            peak("peak_torque"), peak("peak_current"),
            np.logical_and.reduce([p.feasible for p in parts]), add("tau_sq"), add("coarse"),
        )  # fmt: skip

    def with_twice_the_step(self) -> EnergyArrays:
        """The energies integrated with twice the time step, from ``coarse`` (E_e = E_c - E_r);
        peaks, tau_sq and feasibility are this result's."""
        n_j, c = self.E_c.shape[1], self.coarse
        E_c, E_r, terms = c[:, :n_j], c[:, n_j:2 * n_j], c[:, 2 * n_j + 2:]
        return EnergyArrays(
            E_c, E_c - E_r, E_r, c[:, 2 * n_j], c[:, 2 * n_j + 1],
            {name: terms[:, m] for m, name in enumerate(BREAKDOWN_TERMS[:-1])} if terms.shape[1] else {},
            self.peak_torque, self.peak_current, self.feasible, self.tau_sq, c[:, :0],
        )  # fmt: skip

    def reported(self, regeneration: str) -> np.ndarray:
        """Every energy a result reports [J], shape (k, n): the drawn energy, E_c, E_e and E_r
        summed over the motors, E_c of each motor, then the breakdown terms (if computed), in the
        order of :data:`BREAKDOWN_TERMS`; the energies whose accuracy ``rtol`` bounds
        (:mod:`taskenergy.sampling`)."""
        totals = [self.drawn(regeneration), motor_sum(self.E_c), motor_sum(self.E_e), motor_sum(self.E_r)]
        terms = list(self.breakdown_of(regeneration).values()) if self.breakdown else []
        return np.vstack([*totals, *self.E_c.T, *terms])

    def torque_index(self, duration: float) -> np.ndarray:
        """Gravity-aware torque index [N m], (n,): the RMS rigid-body joint torque over ``duration`` [s],
        sqrt(sum_j int tau_j^2 dt / T).  See :func:`torque_index`."""
        return torque_index(self.tau_sq, duration)

    def breakdown_of(self, regeneration: str) -> dict[str, np.ndarray]:
        """All :data:`BREAKDOWN_TERMS` [J], each (n,); they sum to :meth:`drawn`."""
        return {**self.breakdown, "dumped": self.dumped(regeneration)}
