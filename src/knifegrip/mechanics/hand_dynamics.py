"""Hand dynamics with the arm eliminated (paper II-E, eqs. (4)-(5)).

The robot's joint-space dynamics, split into the eliminated joints ``a`` (the arm) and the kept
joints ``h`` (thumb and index finger), are eq. (4):

    tau_a = M11 th_a'' + M12 th_h'' + N1 + J1^T w
    tau_h = M21 th_a'' + M22 th_h'' + N2 + J2^T w

with ``J = [J1 J2]`` the (m x (k_a + k_h)) Jacobian of the two contact points (m = 12: a
6-row point Jacobian per contact, rows in the order of ``w``) split into its arm and hand
columns, and ``w = (w1, w2)`` the wrenches the fingers exert *on the environment* (the +J^T w
sign of (4); MuJoCo's ``xfrc_applied`` on the finger is ``-w``). ``N`` is every generalized
force that is neither actuation nor contact, taken to the left: in MuJoCo
``N = qfrc_bias - qfrc_passive``.

Linear joint couplings ``th_h' = V q_h'`` (the Shadow index finger's J1 = J2) make V constant, so
``th_h'' = V q_h''``. Solving the first row for ``th_a''``, substituting it into the second and
projecting with V^T (which removes the coupling's workless constraint torques, ``V^T G^T = 0``)
gives eq. (5), ``tau_h = M_h q_h'' + N_h + J_h^T w``, with

    M_h = V^T (M22 - M21 M11^-1 M12) V                          (k_q x k_q)
    N_h = V^T (N2 - M21 M11^-1 N1 + M21 M11^-1 tau_a)           (k_q)
    J_h = (J2 - J1 M11^-1 M12) V                                (m x k_q)

and ``tau_h`` now the generalized force of q_h, ``V^T`` times the joint torques on th_h (for
the Shadow hand: the J2 motor's torque; J1 has none).

Corrections to the paper
------------------------
* J_h: the paper prints ``V^T (J2 - J1 M11^-1 M12)``, which does not conform (V^T is
  k_q x k_h, J2 is m x k_h). The derivation gives ``J_h^T = V^T (J2^T - M21 M11^-1 J1^T)``,
  i.e. V multiplies on the *right* of the m x k_h bracket, as above; then ``J_h^T w`` in (5)
  has the size of q_h.
* M_h and N_h are as printed, including the **+** sign of ``M21 M11^-1 tau_a`` (it comes from
  moving ``-M21 M11^-1 tau_a`` to the right-hand side), read with ``tau_h`` of (5) = V^T times
  the ``tau_h`` of (4), which the paper writes with the same symbol.

Which joints go where
---------------------
``arm_dofs`` must be every dof whose torque is known (the UR10, the wrist, and whichever other
fingers are free to move, with their motor torques in ``tau_arm``). Dofs in neither set are
treated as *locked* (zero acceleration, held by ideal constraint torques): taking principal
blocks of M is exactly that. This is exact for dofs of another kinematic tree (the knife's free
joint, whose M blocks with the robot are zero) and the paper's simplification for the unused
middle, ring and little fingers.

Cost: one gather of ``[M | N | J^T]``, one Cholesky factorization of M11 (LAPACK ``dpotrf``)
and one triangular solve with ``k_h + 1 + m`` right-hand sides (``dtrtrs``); no inverse. With
``Z = L^-1 [M12 | N1 - tau_a | J1^T]`` and ``Y = L^-1 M12`` every product with M11^-1 is one
``Y^T Z``. The dof order and V are fixed once in a `HandPartition`. About 25 us per call for
the UR10 + Shadow Hand (k_a = 21, k_h = 9, m = 12).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg.lapack import dpotrf, dtrtrs

Array = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class ReducedHandDynamics:
    """Eq. (5) at one state: ``tau_h = M_h q_h'' + N_h + J_h^T w``.

    Attributes:
        M_h: (k_q, k_q) hand mass matrix, symmetric positive definite [kg m^2].
        N_h: (k_q,) nonlinear terms with the arm torques' coupling [N m].
        J_h: (m, k_q) contact Jacobian of the independent hand coordinates [m or 1].
    """

    M_h: Array
    N_h: Array
    J_h: Array

    def acceleration(self, tau_h: ArrayLike, w: ArrayLike) -> Array:
        """Hand accelerations ``q_h'' = M_h^-1 (tau_h - N_h - J_h^T w)`` [rad/s^2].

        Args:
            tau_h: (k_q,) generalized forces of the independent hand coordinates [N m].
            w: (m,) wrenches the fingers exert on the environment [N, N m].
        """
        rhs = np.asarray(tau_h, dtype=float) - self.N_h - self.J_h.T @ np.asarray(w, dtype=float)
        return np.linalg.solve(self.M_h, rhs)


@dataclass(frozen=True, eq=False)
class HandPartition:
    """Split of the nv dofs into eliminated (arm) and kept (hand) ones, validated once.

    Attributes:
        nv: number of dofs of the full model (size of M).
        arm_dofs: (k_a,) dof indices eliminated through their known torques (eq. (4) row 1).
        hand_dofs: (k_h,) dof indices of th_h, in the row order of `V`.
        V: (k_h, k_q) coupling ``th_h' = V q_h'``; identity when omitted.
    """

    nv: int
    arm_dofs: IntArray
    hand_dofs: IntArray
    V: Array
    _order: IntArray = field(init=False, repr=False)
    """arm_dofs then hand_dofs: the row and column order of the gathered blocks."""
    _identity: bool = field(init=False, repr=False)

    def __init__(
        self, nv: int, arm_dofs: ArrayLike, hand_dofs: ArrayLike, V: ArrayLike | None = None
    ) -> None:
        """Validate and freeze the partition.

        Raises:
            ValueError: indices not distinct integers in [0, nv), an empty set, or V not
                (k_h, k_q) with 1 <= k_q <= k_h and full column rank.
        """
        if int(nv) != nv or nv < 2:
            raise ValueError(f"nv must be an integer >= 2, got {nv!r}")
        arm = _dofs(arm_dofs, "arm_dofs", int(nv))
        hand = _dofs(hand_dofs, "hand_dofs", int(nv))
        shared = np.intersect1d(arm, hand)
        if shared.size:
            raise ValueError(f"arm_dofs and hand_dofs share dofs {shared.tolist()}")
        v = np.eye(hand.size) if V is None else np.array(V, dtype=float)
        if v.ndim != 2 or v.shape[0] != hand.size or not 1 <= v.shape[1] <= hand.size:
            raise ValueError(f"V must be ({hand.size}, k_q) with 1 <= k_q <= {hand.size}, "
                             f"got shape {v.shape}")
        if not np.all(np.isfinite(v)) or np.linalg.matrix_rank(v) < v.shape[1]:
            raise ValueError("V must be finite with full column rank")
        for array in (arm, hand, v):
            array.flags.writeable = False
        setattr_ = object.__setattr__
        setattr_(self, "nv", int(nv))
        setattr_(self, "arm_dofs", arm)
        setattr_(self, "hand_dofs", hand)
        setattr_(self, "V", v)
        order = np.concatenate((arm, hand))
        order.flags.writeable = False
        setattr_(self, "_order", order)
        identity = v.shape[0] == v.shape[1] and np.array_equal(v, np.eye(hand.size))
        setattr_(self, "_identity", identity)

    @property
    def k_q(self) -> int:
        """Number of independent hand coordinates (columns of V)."""
        return int(self.V.shape[1])


def _dofs(value: ArrayLike, name: str, nv: int) -> IntArray:
    raw = np.asarray(value)
    if raw.ndim != 1 or raw.size == 0 or not np.issubdtype(raw.dtype, np.integer):
        raise ValueError(f"{name} must be a non-empty 1-D array of integers, got {value!r}")
    out = raw.astype(np.intp)
    if out.min() < 0 or out.max() >= nv or np.unique(out).size != out.size:
        raise ValueError(f"{name} must be distinct indices in [0, {nv}), got {out.tolist()}")
    return out


def coupling_matrix(
    hand_joint_names: Sequence[str], coupled: Mapping[str, str], selected: Sequence[str]
) -> Array:
    """V of ``th_h' = V q_h'`` for 1:1 couplings ``follower = leader`` (paper II-E).

    Rows are the `selected` joints in `hand_joint_names` order (the order of their dofs, so
    ``hand_dofs`` lists them the same way); columns are the selected joints that follow no
    other, in the same order. A follower's row copies its leader's column.

    Args:
        hand_joint_names: every hand joint, in dof order (e.g. ``HAND_JOINTS``).
        coupled: follower -> leader joint names (e.g. ``COUPLED_JOINTS``: J1 -> J2).
        selected: the joints of th_h (the thumb's and index finger's), any order.

    Raises:
        ValueError: an unknown or repeated name, a follower selected without its leader, or a
            leader that itself follows another joint.
    """
    order = {name: i for i, name in enumerate(hand_joint_names)}
    if len(order) != len(hand_joint_names):
        raise ValueError("hand_joint_names has repeated names")
    for name in (*coupled, *coupled.values(), *selected):
        if name not in order:
            raise ValueError(f"unknown joint {name!r}; hand joints are {list(hand_joint_names)}")
    if len(set(selected)) != len(selected):
        raise ValueError(f"selected has repeated names: {list(selected)}")
    rows = sorted(selected, key=order.__getitem__)
    columns = [name for name in rows if name not in coupled]
    v = np.zeros((len(rows), len(columns)))
    for i, name in enumerate(rows):
        leader = coupled.get(name, name)
        if leader in coupled:
            raise ValueError(f"{name!r} follows {leader!r}, which itself follows "
                             f"{coupled[leader]!r}; chains are not supported")
        if leader not in columns:
            raise ValueError(f"{name!r} follows {leader!r}, which is not selected")
        v[i, columns.index(leader)] = 1.0
    return v


def reduced_hand_dynamics(
    M: ArrayLike,
    bias: ArrayLike,
    J_contact: ArrayLike,
    tau_arm: ArrayLike,
    *,
    partition: HandPartition,
) -> ReducedHandDynamics:
    """M_h, N_h, J_h of eq. (5) (with the J_h correction in the module docstring).

    Args:
        M: (nv, nv) joint-space mass matrix, armature included [kg m^2].
        bias: (nv,) N = Coriolis, centrifugal, gravity minus passive forces [N m]
            (MuJoCo: ``qfrc_bias - qfrc_passive``).
        J_contact: (m, nv) Jacobian of the contact points, rows in the order of w
            (m = 12 for two 6-row point Jacobians).
        tau_arm: (k_a,) known torques of ``partition.arm_dofs`` [N m].
        partition: the dof split and V.

    Raises:
        ValueError: an argument of the wrong shape (the message names it).
        numpy.linalg.LinAlgError: M11 is not positive definite.
    """
    p = partition
    m_full, n_full, j_full, tau = (
        np.asarray(x, dtype=float) for x in (M, bias, J_contact, tau_arm)
    )
    nv = p.nv
    if m_full.shape != (nv, nv):
        raise ValueError(f"M must be ({nv}, {nv}), got {m_full.shape}")
    if n_full.shape != (nv,):
        raise ValueError(f"bias must be ({nv},), got {n_full.shape}")
    if j_full.ndim != 2 or j_full.shape[1] != nv:
        raise ValueError(f"J_contact must be (m, {nv}), got {j_full.shape}")
    if tau.shape != p.arm_dofs.shape:
        raise ValueError(f"tau_arm must be {p.arm_dofs.shape}, got {tau.shape}")

    k_a, k_h, order = p.arm_dofs.size, p.hand_dofs.size, p._order
    # One gather of [M | N | J^T] into arm-then-hand order, rows and columns:
    #   P = [[M11, M12, N1, J1^T],
    #        [M21, M22, N2, J2^T]]
    columns = np.concatenate((order, np.arange(nv, nv + 1 + j_full.shape[0])))
    p_all = np.concatenate((m_full, n_full[:, None], j_full.T), axis=1)[order[:, None], columns]
    p_all[:k_a, nv] -= tau  # N1 - tau_a
    # M11 = L L^T; Z = L^-1 [M12 | N1 - tau_a | J1^T]; Y = Z[:, :k_h] = L^-1 M12.
    lower, info = dpotrf(p_all[:k_a, :k_a], lower=1, clean=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"M11 (arm block of M) is not positive definite ({info=})")
    z, info = dtrtrs(lower, p_all[:k_a, k_a:], lower=1)
    # [M22 - M21 M11^-1 M12 | N2 - M21 M11^-1 (N1 - tau_a) | J2^T - M21 M11^-1 J1^T]
    reduced = p_all[k_a:, k_a:] - z[:, :k_h].T @ z
    if not p._identity:
        reduced = p.V.T @ reduced
    m_h = reduced[:, :k_h] if p._identity else reduced[:, :k_h] @ p.V
    return ReducedHandDynamics(
        M_h=0.5 * (m_h + m_h.T), N_h=reduced[:, k_h].copy(), J_h=reduced[:, k_h + 1:].T.copy()
    )
