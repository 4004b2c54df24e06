"""Fixed-step classical RK4 as plain `lax` loops over a grid of known motion.

Why not diffrax for fixed steps: each diffrax step carries the bookkeeping of a general solver
(step-size controller, dense output, event and save handling), which costs more than the
vector field of a small modal model (measured 9.5 us against 3.6 us a step at 2 modes). And the
wheels move at constant speeds, so everything that depends on time only (contact positions, the
mode shapes and slopes there, the road under each wheel: `KnownMotion`) can be evaluated ahead
for many stage times in one vectorised batch instead of in three small evaluations per step.

Layout: [0, t_end] is split into `n_save - 1` save intervals of `m` steps (every saved time is a
step). An outer `lax.scan` runs over the intervals; each interval first evaluates the known
motion at its `2 m_bound + 1` stage times t0 + j h / 2, then takes its steps:

- `reverse=True`: a `lax.scan` of static length `m_bound`, steps past `m` masked (so traced step
  counts below one bound share a compile). Reverse mode keeps every step's residuals (measured
  3.5 KB a step on the paper's B2 case, 6 dynamic modes, 12 wheels) rather than recomputing the
  steps: with `jax.checkpoint` per save interval the gradient cost 3.3x the forward pass, and
  2.8x without.
- `reverse=False`: a `lax.fori_loop` with the traced count `m`, which takes exactly `m` steps
  (under `vmap`, the largest `m` of the batch); forward mode only.
"""

import math

import jax
import jax.numpy as jnp
from jax.flatten_util import ravel_pytree

from ._state import State
from ._system import CoupledSystem


def interval_bound(m: int) -> int:
    """The static step bound for `m` steps per save interval: `m` itself up to 8, then the
    next number of the form a * 2**k with a in 4..8, so that the masked steps waste at most a
    quarter and nearby counts share one compilation."""
    m = max(1, int(m))
    if m <= 8:
        return m
    scale = 2 ** (math.floor(math.log2(m)) - 2)
    return math.ceil(m / scale) * scale


def solve_rk4(system: CoupledSystem, y0: State, t_end, n_save: int, m, m_bound: int,
              reverse: bool) -> State:
    """The states at the `n_save` times linspace(0, t_end, n_save), from `m` (traced, <=
    `m_bound`) RK4 steps per save interval."""
    n_intervals = n_save - 1
    m = jnp.asarray(m, float)
    h = t_end / (n_intervals * m)
    half = jnp.arange(2 * m_bound + 1) * 0.5
    tracks = system.mode_tracks()
    flat0, unravel = ravel_pytree(y0)

    def field(y, known):  # on the flat state vector: one array op per RK4 combination
        return ravel_pytree(system.vector_field(None, unravel(y), known))[0]

    def rk4_step(y, known, j):
        at = lambda i: jax.tree.map(lambda a: a[i], known)  # noqa: E731
        k_mid = at(2 * j + 1)
        k1 = field(y, at(2 * j))
        k2 = field(y + (h / 2) * k1, k_mid)
        k3 = field(y + (h / 2) * k2, k_mid)
        k4 = field(y + h * k3, at(2 * j + 2))
        return y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)

    def interval(y, i):
        t0 = i * m * h
        known = jax.vmap(lambda t: system.known_motion(t, tracks))(t0 + half * h)
        if reverse:
            def body(y, j):
                return jnp.where(j < m, rk4_step(y, known, j), y), None

            y, _ = jax.lax.scan(body, y, jnp.arange(m_bound))
        else:
            y = jax.lax.fori_loop(0, m.astype(int), lambda j, y: rk4_step(y, known, j), y)
        return y, y

    _, ys = jax.lax.scan(interval, flat0, jnp.arange(n_intervals, dtype=float))
    return jax.vmap(unravel)(jnp.concatenate([flat0[None], ys]))
