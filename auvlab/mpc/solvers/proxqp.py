"""ProxSuite's dense ProxQP on condensed QPs: one workspace per problem size, updated each call.

:class:`ProxQP` keeps a ``proxsuite.proxqp.dense.QP`` per size (variables, equality rows,
inequality rows), warm-starts it from the previous result and, when ProxQP's duality gap is not
tiny, certifies the answer with :func:`~auvlab.mpc.solvers.polish.polish`. The settings come from
the :class:`~auvlab.mpc.solvers.QPSolver` that owns it (:class:`ProxQPSettings`), read when a
workspace is created.

The ProxSuite 0.8.0 traps handled here (the initial-guess mode set before ``init``, an
``init`` or ``update`` before every solve, no Ruiz preconditioning, the duality gap checked, a
failed workspace dropped) are described in ``docs/solver_notes.md``.

Rows that come in pairs ``G_j = −G_i`` (the builder's upper and lower input bounds) are handed to
ProxQP as one two-sided row ``−h_j <= G_i z <= h_i`` (:class:`RowForm`): ProxQP takes ``l <= C z <=
u`` natively, and fewer rows make each warm solve cheaper from ``TWO_SIDED_MIN_SIZE`` entries of
``G`` (``benchmarks/RESULTS_two_sided.md``: same iterations and answers, 1.06× at Np = 20, 1.07× at
40, 1.11× at 160; 0.83× at Np = 10, where checking the pairs costs more than it saves).
"""

from __future__ import annotations

import weakref
from typing import Any, Protocol

import numpy as np

from ...exceptions import SolverError
from ..qp import CondensedQP, SampleShift
from .polish import polish

__all__ = [
    "PROXSUITE_STATUS",
    "SHIFT_MIN_MOVES",
    "TWO_SIDED_MIN_SIZE",
    "ProxQP",
    "ProxQPSettings",
    "RowForm",
    "shifts",
]

PROXSUITE_STATUS: dict[str, str] = {
    "PROXQP_SOLVED": "solved",
    "PROXQP_MAX_ITER_REACHED": "max_iter",
    "PROXQP_PRIMAL_INFEASIBLE": "infeasible",
    "PROXQP_DUAL_INFEASIBLE": "dual_infeasible",
    "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE": "closest_feasible",
    "PROXQP_NOT_RUN": "not_run",
}
"""ProxSuite status names -> auvlab status strings."""


TWO_SIDED_MIN_SIZE = 4_000
"""From this many entries of ``G`` (rows × variables; Np = Nc ≥ 20 on the paper's loop) the
row pairs go to ProxQP as two-sided rows (:class:`RowForm`). Below it the rows go as they are:
checking the pairs and copying the rows costs ~10 µs per solve, more than the smaller ProxQP
saves at Np = 10 (73 against 61 µs per warm solve, ``benchmarks/RESULTS_two_sided.md``)."""

SHIFT_MIN_MOVES = 60
"""With ``shift_warm_start="auto"`` (the default), the warm start is shifted one sample for QPs
of at least this many moves (Nc · nu; Nc ≥ 30 with two inputs) whose control horizon covers at least
half the prediction horizon (2 Nc ≥ Np). Measured on the paper's loop
(``benchmarks/RESULTS_shift.md``): the shift saves ProxQP iterations from Nc = Np = 30 (a quarter
at 40, half at 160, where it removes the transient's 66-iteration solves) and at Np = 80, Nc = 40;
it saved none at Np = Nc ≤ 20 or Nc = 10, where its cost (~20 µs) exceeds what it saves, and
took more iterations at Np = 160 with Nc = 20 or 40."""

PRIMAL_DUAL_MIN_VARIABLES = 150
"""From this many variables (Np ≥ 75 with two inputs), ProxQP's workspaces use the primal-dual
dense backend instead of ProxSuite's automatic choice."""


class ProxQPSettings(Protocol):
    """The settings :class:`ProxQP` reads (those of :class:`~auvlab.mpc.solvers.QPSolver`)."""

    eps_abs: float
    max_iter: int
    max_iter_in: int
    warm_start: bool
    shift_warm_start: bool | str
    check_duality_gap: bool
    eps_infeasible: float
    polish: bool | str
    polish_gap: float


class RowForm:
    """How a workspace holds the rows ``G z <= h``: each pair ``G_j = −G_i`` as one two-sided row.

    ``keep`` are the rows of ``G`` handed to ProxQP (in their order), ``partner[k]`` the row
    ``j`` with ``G_j = −G_keep[k]`` exactly, or −1 for a one-sided row; ProxQP's row ``k`` is
    then ``−h_j <= G_keep[k] z <= h_keep[k]`` (``−inf`` below for a one-sided row). Found once
    per workspace (:meth:`of`), checked on every later QP of that size (:meth:`holds_for`).

    Examples
    --------
    >>> import numpy as np
    >>> G = np.array([[1.0, 2.0], [0.0, 1.0], [-1.0, -2.0]])
    >>> form = RowForm.of(G)
    >>> form.keep.tolist(), form.partner.tolist()
    ([0, 1], [2, -1])
    >>> form.bounds(np.array([3.0, 4.0, 5.0]))   # -5 <= z0 + 2 z1 <= 3, z1 <= 4
    (array([ -5., -inf]), array([3., 4.]))
    """

    def __init__(self, m: int, keep: np.ndarray, partner: np.ndarray) -> None:
        self.m = m
        self.keep = keep
        self.partner = partner
        self._all = keep.size == m  # nothing paired: hand G over as it is
        self._unbounded = np.full(keep.size, -np.inf)  # the lower bounds without pairs
        if self._all:  # (a cold step makes one: nothing more to prepare)
            return
        paired = partner >= 0
        # index arrays, or slices (views, no copies) where they are contiguous, as the
        # builder's rows are: upper input bounds, lower input bounds, state rows
        self._upper: Any = _as_slice(keep[paired])  # the rows of a pair that ProxQP holds
        self._lower: Any = _as_slice(partner[paired])  # their partners (lower sides)
        self._paired: Any = _as_slice(np.flatnonzero(paired))  # their places in ProxQP's rows
        self._keep: Any = keep
        lower = partner[paired]
        if isinstance(self._lower, slice) and lower.size and keep.size + lower.size == m:
            # every row not kept is in the contiguous block of lower sides: two slices
            self._keep = (slice(0, int(lower[0])), slice(int(lower[-1]) + 1, m))

    @classmethod
    def one_sided(cls, m: int) -> RowForm:
        """Every row as it is (no pairs)."""
        return cls(m, np.arange(m), np.full(m, -1, dtype=np.intp))  # ~2 µs

    @classmethod
    def of(cls, G: np.ndarray) -> RowForm:
        """The pairs of ``G`` (exact negatives; every row in at most one pair)."""
        m = G.shape[0]
        rows = np.ascontiguousarray(G, dtype=float) + 0.0  # + 0.0: -0.0 and 0.0 alike
        negated = 0.0 - rows
        where: dict[bytes, list[int]] = {}
        for i in range(m - 1, -1, -1):  # lists in descending order: pop() takes the first
            where.setdefault(rows[i].tobytes(), []).append(i)
        taken = np.zeros(m, dtype=bool)
        keep, partner = [], []
        for i in range(m):
            if taken[i]:
                continue
            taken[i] = True
            j = -1
            candidates = where.get(negated[i].tobytes(), [])
            while candidates:
                c = candidates.pop()
                if not taken[c]:
                    j = c
                    taken[c] = True
                    break
            keep.append(i)
            partner.append(j)
        return cls(m, np.array(keep, dtype=np.intp), np.array(partner, dtype=np.intp))

    def holds_for(self, G: np.ndarray) -> bool:
        """Whether ``G`` (of this size) still has these pairs, exactly."""
        if G.shape[0] != self.m:
            return False
        return self._all or not np.any(G[self._upper] + G[self._lower])

    def _kept(self, a: np.ndarray) -> np.ndarray:
        if self._all:
            return a
        if isinstance(self._keep, tuple):
            first, rest = self._keep
            return np.concatenate((a[first], a[rest]))
        return a[self._keep]

    def rows(self, G: np.ndarray) -> np.ndarray:
        """ProxQP's row matrix ``C``."""
        return self._kept(G)

    def bounds(self, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ProxQP's row bounds ``(l, u)``."""
        if self._all:
            return self._unbounded, h
        lo = self._unbounded.copy()
        lo[self._paired] = -h[self._lower]
        return lo, self._kept(h)

    @property
    def pairs(self) -> int:
        """How many pairs became two-sided rows."""
        return self.m - self.keep.size

    def expand(self, y: np.ndarray) -> np.ndarray:
        """The multipliers of the rows of ``G`` (m,) from ProxQP's (> 0: upper side active)."""
        if self._all:
            return np.asarray(y, dtype=float)
        lam = np.zeros(self.m)
        lam[self.keep] = np.maximum(y, 0.0)
        lam[self._lower] = np.maximum(-y[self._paired], 0.0)
        return lam

    def compress(self, lam: np.ndarray) -> np.ndarray:
        """ProxQP's row multipliers from those of the rows of ``G`` (the inverse of expand)."""
        if self._all:
            return np.asarray(lam, dtype=float)
        y = np.asarray(lam, dtype=float)[self.keep].copy()
        y[self._paired] -= lam[self._lower]
        return y


def shifts(shift: SampleShift, setting: bool | str) -> bool:
    """Whether a warm start is shifted: ``setting`` True, False, or "auto" (SHIFT_MIN_MOVES)."""
    if setting == "auto":
        return shift.Nc * shift.nu >= SHIFT_MIN_MOVES and 2 * shift.Nc >= shift.Np
    return bool(setting)


def _shift_results(ws: Any, form: RowForm | None, shift: SampleShift, n: int) -> None:
    """Replace a workspace's previous answer by the answer shifted one sample (the warm start).

    ProxQP's ``results.z`` holds the multipliers of its rows (in ``form``), then those of the
    variable bounds (> 0 upper side, < 0 lower side); both move with the rows and variables
    they belong to (:class:`~auvlab.mpc.qp.SampleShift`), and 0 starts what continues nothing.
    """
    z = np.asarray(ws.results.z, dtype=float)
    k = z.size - n  # ProxQP's rows
    if form is None:  # the rows as they are
        y = shift.of_rows(z[:k]) if k else z[:0]
    else:
        y = form.compress(shift.of_rows(form.expand(z[:k])))
    ws.results.x = shift.of_variables(np.asarray(ws.results.x, dtype=float))
    ws.results.z = np.concatenate([y, shift.of_variables(z[k:])])


def _form(G: np.ndarray) -> RowForm:
    """The rows' form of a new workspace: pairs two-sided from TWO_SIDED_MIN_SIZE entries."""
    return RowForm.of(G) if G.size >= TWO_SIDED_MIN_SIZE else RowForm.one_sided(G.shape[0])


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice when it is a contiguous ascending range, else as it is."""
    if index.size and index[-1] - index[0] == index.size - 1 and (np.diff(index) == 1).all():
        return slice(int(index[0]), int(index[-1]) + 1)
    return index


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
        self._workspaces: dict[tuple[int, int, int], tuple[Any, RowForm | None]] = {}
        self._seeded: set[tuple[int, int, int]] = set()  # seeded, not solved by ProxQP since
        # the QP each workspace last answered or was seeded with (the same QP again is not
        # the next sample: its warm start is not shifted)
        self._last: dict[tuple[int, int, int], weakref.ref[CondensedQP]] = {}
        # the rows' form last found for each size: structure, not a warm start, so kept by
        # reset() and checked (RowForm.holds_for) before a new workspace takes it
        self._forms: dict[tuple[int, int, int], RowForm] = {}

    def reset(self) -> None:
        """Forget every workspace (the next solve of each size starts cold).

        The rows' forms found so far are kept: a new workspace takes one only after checking
        that its QP's rows still pair as they did (:meth:`RowForm.holds_for`).
        """
        self._workspaces.clear()
        self._seeded.clear()
        self._last.clear()

    def prepare_rows(self, n: int, G: np.ndarray) -> None:
        """Find the rows' form of QPs with ``n`` variables and rows like ``G`` now.

        For a controller's constant rows (the input bounds; the state rows' entries may be
        zero here): pairing the rows of a long horizon takes milliseconds (6 ms at
        Np = Nc = 160), which the first step would otherwise spend. A QP whose rows do not
        pair as ``G``'s do gets its own form, as without this call.
        """
        key = (int(n), 0, int(G.shape[0]))
        self._forms[key] = _form(np.asarray(G, dtype=float))

    def _form_for(self, key: tuple[int, int, int], G: np.ndarray) -> RowForm:
        """The rows' form of a new workspace for ``G``: the last one found if it holds."""
        form = self._forms.get(key)
        if form is None or not form.holds_for(G):
            form = self._forms[key] = _form(G)
        return form

    @staticmethod
    def _key(qp: CondensedQP) -> tuple[int, int, int]:
        """The workspace key of ``qp``: (variables, equality rows, inequality rows)."""
        return qp.n, 0 if qp.A is None else int(qp.A.shape[0]), 0 if qp.G is None else len(qp.G)

    def is_fresh(self, qp: CondensedQP) -> bool:
        """No workspace of this size: none yet since :meth:`reset`, or a failure dropped it."""
        return self._key(qp) not in self._workspaces

    @staticmethod
    def _rows(
        qp: CondensedQP, form: RowForm | None
    ) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """ProxQP's rows ``(C, l, u)`` of ``qp`` in ``form`` (None without rows)."""
        if form is None or qp.G is None or qp.h is None:
            return None, None, None
        lo, up = form.bounds(qp.h)
        return form.rows(qp.G), lo, up

    def _create(self, qp: CondensedQP, form: RowForm | None = None) -> tuple[Any, RowForm | None]:
        """A new workspace initialised with ``qp`` (``init``; not solved), stored by size."""
        pq, opt = self._pq, self.settings
        n, n_eq, _ = key = self._key(qp)
        if form is None and qp.G is not None:
            form = self._form_for(key, qp.G)
        C, lo, up = self._rows(qp, form)
        n_in = 0 if C is None else C.shape[0]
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
            qp.P, qp.q, qp.A, qp.b, C, lo, up, qp.lb, qp.ub,
            compute_preconditioner=False,
        )  # fmt: skip
        self._workspaces[key] = (ws, form)
        return ws, form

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
        ws, form = self._create(qp)
        y = np.zeros(0) if form is None else form.compress(lam_in)
        ws.results.x = np.asarray(z, dtype=float).copy()
        ws.results.z = np.concatenate([y, lam_box]).astype(float)
        self._seeded.add(self._key(qp))
        self._last[self._key(qp)] = weakref.ref(qp)

    def solve(self, qp: CondensedQP) -> tuple[np.ndarray | None, str, int, bool]:
        """Solve ``qp``: (z, status, iterations, polished); a polish that fails is "inaccurate".

        Raises
        ------
        SolverError
            ProxSuite itself raised (bad data it did not accept).
        """
        opt = self.settings
        key = self._key(qp)
        n_eq = key[1]
        ws, form = self._workspaces.get(key, (None, None))
        if ws is not None and form is not None and (qp.G is None or not form.holds_for(qp.G)):
            ws = form = None  # other rows of the same size: a new workspace
        if ws is None and qp.G is not None:
            form = self._form_for(key, qp.G)
        C, lo, up = self._rows(qp, form)
        if form is not None and form.pairs and lo is not None and bool(np.any(lo > up)):
            # a pair with −h_j > h_i: no z has both G_i z <= h_i and −G_i z <= h_j
            self._workspaces.pop(key, None)
            return None, "infeasible", 0, False
        try:
            if ws is None:
                ws, form = self._create(qp, form)
            else:
                last = self._last.get(key)
                if (
                    qp.shift is not None
                    and opt.warm_start
                    and shifts(qp.shift, opt.shift_warm_start)
                    and (last is None or last() is not qp)
                    and qp.shift.variables.size == qp.n
                    and qp.shift.rows.size == key[2]  # a shift of this QP's size only
                ):
                    _shift_results(ws, form, qp.shift, qp.n)
                ws.update(
                    qp.P, qp.q, qp.A, qp.b, C, lo, up, qp.lb, qp.ub,
                    update_preconditioner=False,
                )  # fmt: skip
            ws.solve()
        except (ValueError, RuntimeError, TypeError) as exc:  # pragma: no cover - defensive
            self._workspaces.pop(key, None)
            raise SolverError(f"proxsuite: solve failed with {exc}") from exc
        self._last[key] = weakref.ref(qp)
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
            k = 0 if C is None else C.shape[0]
            lam_in = np.zeros(0) if form is None else form.expand(lam[:k])
            zp = polish(qp, lam_in, lam[k:])
            if zp is None:
                status = "inaccurate"
            else:
                z, polished = zp, True
        if status != "solved":
            self._workspaces.pop(key, None)
        return z, status, int(info.iter), polished
