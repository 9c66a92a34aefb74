"""Linear blocks, their interconnection into one LTI system, exact discretisation, fast runs.

Every part of the simulation (car, driver, wheel, controller, torque sharing) is a
:class:`LinearBlock`: a continuous-time state-space system ``x' = A x + B u, y = C x + D u``
whose inputs and outputs are *named signals*. :func:`assemble` connects the blocks by name
(an input is the output of another block, or else an exogenous signal) and closes every loop
in continuous time, giving one system ``x' = A x + B w``, ``y = C x + D w`` driven only by
the exogenous signals ``w``. :func:`discretize` turns it into ``x[k+1] = Phi x[k] + b[k]`` with
the exact matrix exponential, and :func:`propagate` solves that recurrence for all k at once
with a doubling (parallel-prefix) scan: log2(N) matrix products instead of N Python steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from pipeline.errors import PipelineError


@dataclass(frozen=True)
class LinearBlock:
    """A continuous-time linear block with named input and output signals.

    ``A`` is (n, n), ``B`` (n, m), ``C`` (p, n), ``D`` (p, m) for n states, m inputs, p
    outputs; a static gain has n = 0.
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def __post_init__(self) -> None:
        n, m, p = self.A.shape[0], len(self.inputs), len(self.outputs)
        shapes = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
        for key, shape in shapes.items():
            got = np.shape(getattr(self, key))
            if got != shape:
                raise PipelineError(f"block '{self.name}': {key} has shape {got}, expected {shape}")

    @property
    def n_states(self) -> int:
        return self.A.shape[0]


def static_block(name: str, gains: dict[str, dict[str, float]], inputs: tuple[str, ...]) -> LinearBlock:
    """A memoryless block: ``output = sum(gain * input)`` for each output in ``gains``."""
    outputs = tuple(gains)
    D = np.array([[gains[o].get(i, 0.0) for i in inputs] for o in outputs], dtype=float)
    return LinearBlock(name, np.zeros((0, 0)), np.zeros((0, len(inputs))), np.zeros((len(outputs), 0)), D, inputs, outputs)


@dataclass(frozen=True)
class ClosedLoop:
    """One LTI system ``x' = A x + B w``, ``y = C x + D w``; w exogenous, y every block output."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    exogenous: tuple[str, ...]
    outputs: tuple[str, ...]
    state_names: tuple[str, ...]

    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.A) if self.A.size else np.zeros(0)


def assemble(blocks: list[LinearBlock], exogenous: tuple[str, ...]) -> ClosedLoop:
    """Connect ``blocks`` by signal name and close all loops.

    Stacking the blocks gives ``x' = A x + B u``, ``y = C x + D u`` with u the stacked
    inputs; the wiring is ``u = K y + E w``. Eliminating u, ``y = (I - D K)^-1 (C x + D E w)``,
    so the closed loop is ``x' = (A + B K M C) x + B (K M D E + E) w`` with ``M = (I - D K)^-1``.
    An input that no block outputs must be listed in ``exogenous``.
    """
    outputs = [o for b in blocks for o in b.outputs]
    dupes = sorted({o for o in outputs if outputs.count(o) > 1})
    if dupes:
        raise PipelineError(f"signal(s) {dupes} are produced by more than one block")
    clash = sorted(set(outputs) & set(exogenous))
    if clash:
        raise PipelineError(f"signal(s) {clash} are both exogenous and a block output")
    out_index = {o: i for i, o in enumerate(outputs)}
    exo_index = {e: i for i, e in enumerate(exogenous)}
    inputs = [(b.name, i) for b in blocks for i in b.inputs]
    n = sum(b.n_states for b in blocks)
    m, p, q = len(inputs), len(outputs), len(exogenous)

    A = np.zeros((n, n))
    B = np.zeros((n, m))
    C = np.zeros((p, n))
    D = np.zeros((p, m))
    xs = us = ys = 0
    state_names = []
    for b in blocks:
        nx, nu, ny = b.n_states, len(b.inputs), len(b.outputs)
        A[xs:xs + nx, xs:xs + nx] = b.A
        B[xs:xs + nx, us:us + nu] = b.B
        C[ys:ys + ny, xs:xs + nx] = b.C
        D[ys:ys + ny, us:us + nu] = b.D
        state_names += [f"{b.name}.{k}" for k in range(nx)]
        xs, us, ys = xs + nx, us + nu, ys + ny

    K = np.zeros((m, p))
    E = np.zeros((m, q))
    for row, (block, signal) in enumerate(inputs):
        if signal in out_index:
            K[row, out_index[signal]] = 1.0
        elif signal in exo_index:
            E[row, exo_index[signal]] = 1.0
        else:
            raise PipelineError(
                f"block '{block}' reads signal '{signal}', which no block produces and is not exogenous",
                hint=f"produced signals: {outputs}; exogenous: {list(exogenous)}",
            )
    loop = np.eye(p) - D @ K
    if np.linalg.cond(loop) > 1e12:
        raise PipelineError("the blocks form an algebraic loop without a unique solution (I - D K is singular)")
    M = np.linalg.inv(loop)
    A_cl = A + B @ K @ M @ C
    B_cl = B @ (K @ M @ D @ E + E)
    C_cl = M @ C
    D_cl = M @ D @ E
    return ClosedLoop(A_cl, B_cl, C_cl, D_cl, tuple(exogenous), tuple(outputs), tuple(state_names))


def discretize(A: np.ndarray, B: np.ndarray, dt_s: float, hold: str = "zoh") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation: ``Phi = e^(A dt)``, ``G0``, ``G1`` for the forcing of one step.

    With ``w`` linear over the step (``foh``), ``x[k+1] = Phi x[k] + G0 w[k] + G1 (w[k+1] - w[k])/dt``;
    with ``w`` held (``zoh``) the G1 term is absent (returned as zeros). From one matrix
    exponential of ``[[A, B, 0], [0, 0, I], [0, 0, 0]] dt`` (Van Loan), whose top row is
    ``[Phi, int_0^dt e^(As) ds B, int_0^dt e^(As) (dt - s) ds B]``.
    """
    if not np.isfinite(dt_s) or dt_s <= 0:
        raise PipelineError(f"time step dt_s = {dt_s} must be a positive number of seconds")
    if hold not in ("zoh", "foh"):
        raise PipelineError(f"unknown input hold {hold!r}", hint="use 'zoh' or 'foh'")
    n, m = B.shape
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n] = A
    big[:n, n:n + m] = B
    big[n:n + m, n + m:] = np.eye(m)
    F = expm(big * dt_s)
    Phi, G0, G1 = F[:n, :n], F[:n, n:n + m], F[:n, n + m:]
    if hold == "zoh":
        G1 = np.zeros_like(G1)
    return Phi, G0, G1


def propagate(Phi: np.ndarray, forcing: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """All states of ``x[k+1] = Phi x[k] + forcing[k]`` for k = 0..N-1 (``forcing`` is (N-1, n)).

    Doubling scan: after the pass with shift d, ``z[k] = sum_{i < 2d} Phi^i f[k-i]``;
    ``x[k+1] = z[k]`` once d >= N, with x0 folded into the first forcing. Exact up to rounding;
    log2(N) passes of one (N, n) x (n, n) product each.
    """
    z = np.array(forcing, dtype=float, copy=True)
    if z.shape[0]:
        z[0] += Phi @ x0
    P = Phi.copy()
    shift = 1
    while shift < z.shape[0]:
        z[shift:] += z[:-shift] @ P.T
        P = P @ P
        shift *= 2
    return np.vstack([x0[None, :], z])


def run_discrete(system: ClosedLoop, exogenous: np.ndarray, dt_s: float, hold: str = "zoh",
                 x0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """States (N, n) and outputs (N, p) of ``system`` for exogenous samples (N, q) on a dt grid."""
    w = np.asarray(exogenous, dtype=float)
    if w.ndim != 2 or w.shape[1] != len(system.exogenous):
        raise PipelineError(f"exogenous inputs have shape {w.shape}, expected (N, {len(system.exogenous)})")
    n = system.A.shape[0]
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    Phi, G0, G1 = discretize(system.A, system.B, dt_s, hold)
    forcing = w[:-1] @ G0.T
    if hold == "foh":
        forcing += (np.diff(w, axis=0) / dt_s) @ G1.T
    x = propagate(Phi, forcing, x0)
    y = x @ system.C.T + w @ system.D.T
    return x, y
