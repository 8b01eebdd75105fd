"""ProxSuite's dense ProxQP on condensed QPs: one workspace per problem size, updated each call.

:class:`ProxQP` keeps a ``proxsuite.proxqp.dense.QP`` per size (variables, equality rows,
inequality rows), warm-starts it from the previous result and, when ProxQP's duality gap is not
tiny, certifies the answer with :func:`~auvlab.mpc.solvers.polish.polish`. The settings come from
the :class:`~auvlab.mpc.solvers.QPSolver` that owns it (:class:`ProxQPSettings`), read when a
workspace is created.

The ProxSuite 0.8.0 traps handled here (the initial-guess mode set before ``init``, an
``init`` or ``update`` before every solve, no Ruiz preconditioning, the duality gap checked, a
failed workspace dropped) are described in ``docs/solver_notes.md``.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from ...exceptions import SolverError
from ..qp import CondensedQP
from .polish import polish

__all__ = ["PROXSUITE_STATUS", "ProxQP", "ProxQPSettings"]

PROXSUITE_STATUS: dict[str, str] = {
    "PROXQP_SOLVED": "solved",
    "PROXQP_MAX_ITER_REACHED": "max_iter",
    "PROXQP_PRIMAL_INFEASIBLE": "infeasible",
    "PROXQP_DUAL_INFEASIBLE": "dual_infeasible",
    "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE": "closest_feasible",
    "PROXQP_NOT_RUN": "not_run",
}
"""ProxSuite status names -> auvlab status strings."""


PRIMAL_DUAL_MIN_VARIABLES = 150
"""From this many variables (Np ≥ 75 with two inputs), ProxQP's workspaces use the primal-dual
dense backend instead of ProxSuite's automatic choice."""


class ProxQPSettings(Protocol):
    """The settings :class:`ProxQP` reads (those of :class:`~auvlab.mpc.solvers.QPSolver`)."""

    eps_abs: float
    max_iter: int
    max_iter_in: int
    warm_start: bool
    check_duality_gap: bool
    eps_infeasible: float
    polish: bool | str
    polish_gap: float


class ProxQP:
    """ProxQP workspaces by problem size, solved with the settings of their owner.

    Parameters
    ----------
    settings : ProxQPSettings
        Read when a workspace is created (so a changed setting applies after :meth:`reset`, or
        after a failed solve, which drops its workspace).
    """

    def __init__(self, settings: ProxQPSettings) -> None:
        import proxsuite

        self._pq = proxsuite.proxqp
        self.settings = settings
        self._workspaces: dict[tuple[int, int, int], tuple[Any, np.ndarray | None]] = {}
        self._seeded: set[tuple[int, int, int]] = set()  # seeded, not solved by ProxQP since

    def reset(self) -> None:
        """Forget every workspace (the next solve of each size starts cold)."""
        self._workspaces.clear()
        self._seeded.clear()

    @staticmethod
    def _key(qp: CondensedQP) -> tuple[int, int, int]:
        """The workspace key of ``qp``: (variables, equality rows, inequality rows)."""
        return qp.n, 0 if qp.A is None else int(qp.A.shape[0]), 0 if qp.G is None else len(qp.G)

    def is_fresh(self, qp: CondensedQP) -> bool:
        """No workspace of this size: none yet since :meth:`reset`, or a failure dropped it."""
        return self._key(qp) not in self._workspaces

    def _create(self, qp: CondensedQP) -> tuple[Any, np.ndarray | None]:
        """A new workspace initialised with ``qp`` (``init``; not solved), stored by size."""
        pq, opt = self._pq, self.settings
        n, n_eq, n_in = key = self._key(qp)
        lo = None if qp.G is None else np.full(n_in, -np.inf)  # one-sided rows
        # Long horizons: the primal-dual factorisation. ProxSuite's automatic choice takes the
        # primal one (H + Cᵀ C / μ, rebuilt at every change of μ) at every size of this problem,
        # which was 2x slower per warm solve at Np = 160 (docs/design/solver.md). Below
        # PRIMAL_DUAL_MIN_VARIABLES the automatic choice stays: with the primal-dual one,
        # QPSolver() at its default budget returned a first move more than 1e-6 of the rate
        # limit off on the Np = 10 loop (the settings study of notebook A1).
        backend = (
            pq.dense.DenseBackend.PrimalDualLDLT
            if n >= PRIMAL_DUAL_MIN_VARIABLES
            else pq.dense.DenseBackend.Automatic
        )
        ws = pq.dense.QP(n, n_eq, n_in, True, pq.dense.HessianType.Dense, backend)
        st = ws.settings
        st.eps_abs = opt.eps_abs
        st.eps_rel = 0.0
        st.max_iter = opt.max_iter
        st.max_iter_in = opt.max_iter_in
        st.check_duality_gap = opt.check_duality_gap
        # ProxSuite's default gap tolerance (1e-4) stopped a fifth of the paper's QPs above
        # polish_gap (Np = 10), each then polished; at a tenth of polish_gap the median
        # iterations are unchanged (Np = 10-80) and the polish is left to the rare answer.
        st.eps_duality_gap_abs = max(0.1 * opt.polish_gap, opt.eps_abs)
        # Trap: at the default 1e-4, a feasible soft-bounded QP with a large exact
        # penalty was declared PRIMAL_INFEASIBLE (3 of 16 test problems).
        st.eps_primal_inf = opt.eps_infeasible
        st.eps_dual_inf = opt.eps_infeasible
        st.verbose = False
        # Trap: the initial-guess mode must be set BEFORE init (else a segfault).
        st.initial_guess = (
            pq.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            if opt.warm_start
            else pq.InitialGuess.NO_INITIAL_GUESS
        )
        ws.init(
            qp.P, qp.q, qp.A, qp.b, qp.G, lo, qp.h, qp.lb, qp.ub,
            compute_preconditioner=False,
        )  # fmt: skip
        self._workspaces[key] = (ws, lo)
        return ws, lo

    def seed(self, qp: CondensedQP, z: np.ndarray, lam_in: np.ndarray, lam_box: np.ndarray) -> None:
        """Make ``qp``'s workspace warm from an exact solution, without running ProxQP.

        The workspace is (re)created with ``init`` on ``qp`` and its results are set to the
        primal ``z`` and the multipliers (``lam_in`` of the rows ``G z <= h``, ``lam_box`` of
        the bounds, > 0 where an upper side is active, < 0 for a lower side), so the next
        :meth:`solve` (``update`` with the next QP, then ``solve`` from the previous result)
        starts where the exact solver ended. ``solve(x, y, z)`` cannot do this with box
        constraints: it accepts the row multipliers only, and from ProxSuite's default proximal
        parameters it ran 200-330 iterations from the exact answer, where a seeded workspace
        runs as many as a warm one (``docs/solver_notes.md``).
        """
        if not self.settings.warm_start or qp.A is not None:
            return
        ws, _ = self._create(qp)
        ws.results.x = np.asarray(z, dtype=float).copy()
        ws.results.z = np.concatenate([lam_in, lam_box]).astype(float)
        self._seeded.add(self._key(qp))

    def solve(self, qp: CondensedQP) -> tuple[np.ndarray | None, str, int, bool]:
        """Solve ``qp``: (z, status, iterations, polished); a polish that fails is "inaccurate".

        Raises
        ------
        SolverError
            ProxSuite itself raised (bad data it did not accept).
        """
        opt = self.settings
        key = self._key(qp)
        n_eq, n_in = key[1], key[2]
        ws, lo = self._workspaces.get(key, (None, None))
        try:
            if ws is None:
                ws, lo = self._create(qp)
            else:
                ws.update(
                    qp.P, qp.q, qp.A, qp.b, qp.G, lo, qp.h, qp.lb, qp.ub,
                    update_preconditioner=False,
                )  # fmt: skip
            ws.solve()
        except (ValueError, RuntimeError, TypeError) as exc:  # pragma: no cover - defensive
            self._workspaces.pop(key, None)
            raise SolverError(f"proxsuite: solve failed with {exc}") from exc
        info = ws.results.info
        status = PROXSUITE_STATUS.get(info.status.name, "error")
        z = np.array(ws.results.x, dtype=float)
        polished = False
        # The first answer from a seeded workspace is always polished (when polishing is on):
        # on the paper's loop at Np = 10 it stopped at a duality gap below polish_gap with a
        # first move 1.5e-6 of the rate limit away from the exact one.
        after_seed = key in self._seeded
        self._seeded.discard(key)
        if (
            status == "solved"
            and n_eq == 0
            and (
                opt.polish is True
                or (opt.polish and (after_seed or abs(info.duality_gap) > opt.polish_gap))
            )
        ):
            lam = np.asarray(ws.results.z, dtype=float)
            zp = polish(qp, lam[:n_in], lam[n_in:])
            if zp is None:
                status = "inaccurate"
            else:
                z, polished = zp, True
        if status != "solved":
            self._workspaces.pop(key, None)
        return z, status, int(info.iter), polished
