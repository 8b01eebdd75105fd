"""Linearization of the AUV about any operating point, keeping the drift term.

At an operating point (x0, u0) that need not be an equilibrium, a first-order Taylor expansion of
ẋ = f(x, u) in the deviations x̃ = x − x0, ũ = u − u0 is::

    x̃̇ = A x̃ + B ũ + d,     A = ∂f/∂x|₀,  B = ∂f/∂u|₀,  d = f(x0, u0),     ỹ = C x̃.

The paper's eq. (11) (Ghenaati & Aghaei 2016) drops d; that is exact only at an equilibrium, and the
successive-linearization MPC linearizes at the current, moving state, where d ≠ 0.

The Jacobians are computed by central differences, all 2·(nx+nu) perturbed points in one call of
:func:`auvlab.dynamics.state_derivative_batch`, with a relative step per variable
(h_j = ε^{1/3}·max(|z_j|, 1), so the propeller speed in the hundreds of RPM and angles in rad each
get a step that balances truncation against round-off; error O(h²) ≈ 1e-10 relative).
``control.linearize`` uses a one-sided difference with a fixed absolute step of 1e-6 instead.
``method="analytic"`` gives the exact derivatives of the vehicle's equations instead, as does
:func:`jacobian` (A and B only, differentiated analytically by the chain rule through the compiled
form of the forces, exact to round-off, no step size to choose; the central differences are its
cross-check); that is what :class:`~auvlab.mpc.MPCController` uses at every sample. The old
module path ``auvlab.jacobians`` (and ``auvlab.jacobian``) is this module.

Examples
--------
>>> import numpy as np, auvlab as auv
>>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
>>> lin = auv.linearize(None, x0, u0, inputs=["n", "delta_s"])
>>> lin.A.shape, lin.B.shape, lin.input_names
((12, 12), (12, 2), ('n', 'delta_s'))
>>> lin.drift.round(9).tolist()[:7]   # straight flight: only x moves, at 1 m/s
[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ._fast import REL_STEP, FastModel, finite_differences
from ._validation import as_vector, check_choice, is_control_instance
from .conventions import INPUTS, N_INPUTS, N_STATES, STATES, StateIdx, name_indices
from .dynamics import check_state_input, check_vehicle, state_derivative_batch
from .exceptions import ConfigurationError, NonFiniteError
from .kinematics import THETA_SINGULARITY_MARGIN, euler_rate_matrix
from .vehicles.npsauv import NPSAUV

if TYPE_CHECKING:
    import control as ct

__all__ = ["AffineModel", "jacobian", "linearize"]


@dataclass(frozen=True)
class AffineModel:
    """Continuous affine model ``x̃̇ = A x̃ + B ũ + drift``, ``ỹ = C x̃`` about (x0, u0).

    Attributes
    ----------
    A : (nx, nx) ndarray
        ∂f/∂x at (x0, u0) [1/s, in state units].
    B : (nx, nu) ndarray
        ∂f/∂u for the selected inputs (columns in the order of ``input_names``).
    C : (ny, nx) ndarray
        Output selection matrix (rows of the identity for ``output_names``).
    drift : (nx,) ndarray
        f(x0, u0) [state units / s]; zero at an equilibrium.
    x0 : (nx,) ndarray
        Operating-point state.
    u0 : (5,) ndarray
        The full operating-point input (all inputs, also those not selected), planes in rad, n in
        RPM; the unselected inputs stay fixed at these values.
    state_names, input_names, output_names : tuple of str
        Labels; ``input_names`` is the selected subset.
    input_indices : tuple of int
        Position of each selected input in the full input vector.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    drift: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    input_indices: tuple[int, ...] = ()

    def to_statespace(self, name: str | None = None) -> ct.StateSpace:
        """Return ``(A, B, C, 0)`` as a labelled continuous ``control.StateSpace``.

        The drift is not part of a StateSpace: the result describes the deviations only when the
        drift is zero (an equilibrium). Use :func:`auvlab.discretize` on the AffineModel itself to
        keep it.

        Examples
        --------
        >>> import auvlab as auv
        >>> x0, u0 = auv.trim()
        >>> sys = auv.linearize(None, x0, u0, inputs=["n"], outputs=["u"]).to_statespace()
        >>> sys.input_labels, sys.output_labels, sys.nstates
        (['n'], ['u'], 12)
        """
        import control as ct

        kw: dict[str, object] = {} if name is None else {"name": name}
        return ct.ss(
            self.A,
            self.B,
            self.C,
            np.zeros((self.C.shape[0], self.B.shape[1])),
            states=list(self.state_names),
            inputs=list(self.input_names),
            outputs=list(self.output_names),
            **kw,
        )


def linearize(
    vehicle_or_sys: NPSAUV | ct.NonlinearIOSystem | None,
    x0: ArrayLike,
    u0: ArrayLike,
    *,
    inputs: Sequence[str] | str | None = None,
    outputs: Sequence[str] | str | None = None,
    method: str = "central",
) -> AffineModel:
    """Linearize the AUV (or any continuous ``control.NonlinearIOSystem``) about (x0, u0).

    Parameters
    ----------
    vehicle_or_sys : NPSAUV, control.NonlinearIOSystem or None
        A vehicle (``None`` = the default ``NPSAUV()``), differentiated through the vectorized
        :func:`auvlab.dynamics.state_derivative_batch`; or a continuous-time I/O system, whose
        ``dynamics(t, x, u)`` is evaluated once per perturbed point at t = 0.
    x0 : (12,) array_like
        Operating-point state [SI, rad] (``sys.nstates`` entries for a system).
    u0 : (5,) array_like
        The full operating-point input (planes in rad, n in RPM).
    inputs : list of str, optional
        The inputs to keep as columns of B, in this order (default all, e.g. ``["n", "delta_s"]``);
        the others are held at u0.
    outputs : list of str, optional
        State names measured by C (default all states).
    method : {"central", "forward", "analytic"}
        Central differences (default, error O(h²)), one-sided (O(h), as python-control), or
        the exact derivatives of the vehicle's equations (:func:`auvlab.jacobian`, what
        :class:`~auvlab.mpc.MPCController` uses; vehicles only).

    Returns
    -------
    AffineModel

    Raises
    ------
    ConfigurationError
        Unknown or repeated input/output name, unknown method, a discrete-time system.
    DimensionError, NonFiniteError
        x0 or u0 of the wrong length or not finite.

    Notes
    -----
    The drift is f(x0, u0) (corrected eq. 11, see the module docstring). For the vehicle it is
    computed as in :func:`auvlab.dynamics.state_derivative`, so ``drift`` equals
    ``state_derivative(x0, u0)`` exactly. For the vehicle the cost is one single-point
    evaluation (the drift) and one call of :func:`~auvlab.dynamics.state_derivative_batch` (all
    perturbed points at once): about 0.15 ms, over ten times less than ``control.linearize``.
    Step per variable: h_j = ε^{1/3}·max(|z_j|, 1) (central) or ε^{1/2}·max(|z_j|, 1)
    (forward); Nocedal & Wright (2006), *Numerical Optimization*, sec. 8.1.

    Examples
    --------
    >>> import numpy as np, control as ct, auvlab as auv
    >>> x0, u0 = auv.trim()
    >>> ours = auv.linearize(None, x0, u0)
    >>> theirs = ct.linearize(auv.auv_nlsys(), x0, u0)
    >>> bool(np.allclose(ours.A, theirs.A, rtol=1e-3, atol=1e-5))
    True
    """
    method = check_choice(method, "method", (*REL_STEP, "analytic"))
    if is_control_instance(vehicle_or_sys, "NonlinearIOSystem"):
        if method == "analytic":
            raise ConfigurationError(
                'method: "analytic" needs an auvlab vehicle (a control.NonlinearIOSystem is '
                'differentiated numerically: use "central" or "forward")'
            )
        sys: Any = vehicle_or_sys
        if not sys.isctime():
            raise ConfigurationError(
                f"vehicle_or_sys: expected a continuous-time system, got dt = {sys.dt}"
            )
        state_names, all_inputs = tuple(sys.state_labels), tuple(sys.input_labels)
        x = as_vector(x0, "x0", sys.nstates, labels=state_names)
        u = as_vector(u0, "u0", sys.ninputs, labels=all_inputs)

        def fbatch(X: np.ndarray, U: np.ndarray) -> np.ndarray:
            cols = [sys.dynamics(0.0, X[:, k], U[:, k]) for k in range(X.shape[1])]
            return np.stack([np.asarray(c, dtype=float).reshape(-1) for c in cols], axis=1)

        drift = np.asarray(sys.dynamics(0.0, x, u), dtype=float).reshape(-1)
    else:
        vehicle = check_vehicle(vehicle_or_sys, "vehicle_or_sys")
        state_names, all_inputs = STATES, INPUTS
        x, u = check_state_input(x0, u0, ("x0", "u0"), pitch_limit=np.pi / 2)
        # exactly what the validated state_derivative(x, u, vehicle) computes, minus its checks
        drift = state_derivative_batch(x[:, None], u[:, None], vehicle)[:, 0]

        fbatch = FastModel.of(vehicle).f_batch  # the same f, compiled (about 4x faster)

    if drift.shape != x.shape or not np.all(np.isfinite(drift)):
        raise NonFiniteError(f"linearize: f(x0, u0) is not a finite ({x.size},) vector: {drift}")
    in_idx = name_indices(inputs, all_inputs, "inputs")
    out_idx = name_indices(outputs, state_names, "outputs")
    if method == "analytic":
        model = FastModel.of(vehicle)
        if not model.exact:
            raise ConfigurationError(
                'method: "analytic" is not available for this vehicle (its forces have no '
                'compiled form, see auvlab.dynamics); use "central"'
            )
        A, B, _ = model.linearize(x, u, in_idx)
    else:
        rows = np.concatenate([np.arange(x.size), x.size + np.asarray(in_idx, dtype=int)])
        A, B, _ = finite_differences(fbatch, x, u, rows, method, drift)
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise NonFiniteError(
            f"linearize: the Jacobians at x0, u0 are not finite (overflow); largest |x0| entry "
            f"{np.max(np.abs(x)):g}, largest |u0| entry {np.max(np.abs(u)):g}"
        )
    return AffineModel(
        A=A,
        B=B,
        C=np.eye(x.size)[list(out_idx)],
        drift=drift,
        x0=x,
        u0=u,
        state_names=tuple(state_names),
        input_names=tuple(all_inputs[i] for i in in_idx),
        output_names=tuple(state_names[i] for i in out_idx),
        input_indices=in_idx,
    )


def jacobian(
    x: ArrayLike,
    u: ArrayLike,
    vehicle: NPSAUV | None = None,
    inputs: Sequence[str] | str | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact Jacobians A = ∂f/∂x and B = ∂f/∂u of the vehicle model ẋ = f(x, u).

    Parameters
    ----------
    x : (12,) array_like
        State [x, y, z, φ, θ, ψ, u, v, w, p, q, r] in m, rad, m/s, rad/s.
    u : (5,) array_like
        Inputs [δ_r, δ_s, δ_bp, δ_bs] in rad and propeller speed n in RPM.
    vehicle : NPSAUV, optional
        Vehicle parameters; default ``NPSAUV()``.
    inputs : list of str, optional
        The inputs whose columns form B, in this order (default all five, e.g.
        ``["n", "delta_s"]``).

    Returns
    -------
    A : (12, 12) ndarray
        ∂f/∂x [1/s in state units].
    B : (12, n_inputs) ndarray
        ∂f/∂u for ``inputs`` [state units/s per rad, per RPM].

    Raises
    ------
    DimensionError, NonFiniteError
        ``x`` or ``u`` of the wrong length or not finite; NonFiniteError also where the model
        itself is not finite (the MSS propeller for an astern propeller at low forward speed).
    SingularityError
        θ within about 1e-6 rad of ±90°.
    ConfigurationError
        ``vehicle`` is not a vehicle, or an unknown or repeated input name.

    Notes
    -----
    ν̇ = M⁻¹ τ, η̇ = J(η) ν (the paper's eqs. (1)–(3) corrected; forces of MSS ``npsauv.m``, see
    :mod:`auvlab.vehicles.npsauv`), differentiated by the chain rule through the compiled form of
    :mod:`auvlab.dynamics` (module docstring):
    ∂ν̇/∂z = M⁻¹C·(∂m/∂S)(∂S/∂z) + M⁻¹ ∂τ_cf/∂ν·∂ν/∂z, z = [x; u], and ∂(J(η)ν)/∂η from
    R_zyx = R_z(ψ)R_y(θ)R_x(φ) and T_zyx(φ, θ) (Fossen 2011, eqs. (2.18), (2.29)). The propeller
    factors are differentiated in the vehicle's form (``"continuous"`` or ``"mss"``, see
    :func:`~auvlab.vehicles.npsauv.propeller_terms`); at the kink of u·ε at u = 0 (continuous
    form) the two one-sided slopes are averaged, as a central difference does. Vehicles
    without a compiled form are differentiated by central differences
    (:func:`auvlab.linearize`).

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> x = auv.state_vector(u=1.2, w=0.1, q=0.02, theta=0.1, z=10.0)
    >>> u = auv.input_vector(delta_s=0.1, n=900.0)
    >>> A, B = jacobian(x, u, inputs=["n", "delta_s"])
    >>> lin = auv.linearize(None, x, u, inputs=["n", "delta_s"])
    >>> bool(np.allclose(A, lin.A, rtol=1e-7, atol=1e-9)), bool(np.allclose(B, lin.B, atol=1e-9))
    (True, True)
    """
    vehicle = check_vehicle(vehicle)
    xv = as_vector(x, "x", N_STATES, labels=STATES)
    uv = as_vector(u, "u", N_INPUTS, labels=INPUTS)
    if abs(math.cos(xv[StateIdx.THETA])) < THETA_SINGULARITY_MARGIN:
        euler_rate_matrix(xv[StateIdx.PHI], xv[StateIdx.THETA])  # raises, naming theta
    in_idx = name_indices(inputs, INPUTS, "inputs")
    A, B, _ = FastModel.of(vehicle).linearize(xv, uv, in_idx)
    return np.array(A), np.array(B)
