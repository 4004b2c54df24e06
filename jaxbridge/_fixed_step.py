"""jaxbridge's fixed-step solvers, classical RK4 and ETDRK4, as plain `lax` loops over a grid of
known motion.

Why not diffrax for fixed steps: each diffrax step carries the bookkeeping of a general solver
(step-size controller, dense output, event and save handling), which costs more than the
vector field of a small modal model (see `benchmarks/README.md`). And the
wheels move at constant speeds, so everything that depends on time only (contact positions, the
mode shapes and slopes there, the road under each wheel: `KnownMotion`) can be evaluated ahead
for many stage times in one vectorised batch instead of in three small evaluations per step.

Layout: [0, t_end] is split into `n_save - 1` save intervals of `m` steps (every saved time is a
step). An outer `lax.scan` runs over the intervals; each interval first evaluates the known
motion at its stage times t0 + j h / 2, j = 1..2 m_bound (j = 0 is carried from the previous
interval's end, so each time is evaluated once), then takes its steps, then observes what the
post-processing needs at the saved time it reached:

- `reverse=True`: a `lax.scan` of static length `m_bound`, steps past `m` masked (so traced step
  counts below one bound share a compile). Reverse mode keeps every step's residuals (a few KB
  a step) rather than recomputing the steps per save interval with `jax.checkpoint`, which
  costs more time than the memory saves (`docs/numerics.md`).
- `reverse=False`: a `lax.fori_loop` with the traced count `m`, which takes exactly `m` steps
  (under `vmap`, the largest `m` of the batch); forward mode only. Up to `EXACT_BOUND` steps
  per interval forward mode takes the masked `lax.scan` as well (see `EXACT_BOUND`).

Every step also records, at its start, the dynamic modes' coordinates q and accelerations
q_ddot (the fine record of `Result`, from which peaks and RMS are taken independently of
`n_save`): RK4's first stage k1 = f(t_n, y_n) already holds q_ddot(t_n); ETDRK4's first
forcing n1 holds it less the modes' own damping and stiffness terms, which are added back. The
record is (n_intervals, m_bound) entries, those past `m` masked (in forward mode they stay zero).

`exponential=True` takes Cox-Matthews ETDRK4 steps instead (`_exponential`): each bridge mode's
free vibration exactly, the forces and the vehicles by the same four stages at the same times
(for L = 0 the step is classical RK4). A mode's 2x2 matrix acts on the pair (q, q_dot) as
two elementwise combinations; the vehicles and TMDs get its L = 0 scalar. The state stays a
`State` of separate arrays throughout: a flat vector would make every combination a
concatenation, which XLA's CPU loops evaluate element by element.
"""

import math

import jax
import jax.numpy as jnp

from ._exponential import etd_coefficients, modal_generators
from ._state import State
from ._system import CoupledSystem

PHASES = ("known_motion", "steps", "forcing", "observe")
"""The names of the loops' phases in the compiled program (`jax.named_scope`), by which a
profile attributes its time (`benchmarks/sweep_throughput.py`): the known motion of each save
interval, the steps (within them the vector field's evaluations, `forcing`; the rest is the
steps' combinations), and what is observed at the saved times."""


EXACT_BOUND = 8
"""Up to this many steps per save interval the bound is the count itself (`interval_bound`),
so forward mode takes its masked steps in a loop of static length too: under `vmap` a loop to
a traced count is a while loop over the batch, which tests every member and selects every
state at every step, and one of length 1 (the sweeps of the paper's case) is no loop at all."""


def interval_bound(m: int) -> int:
    """The static step bound for `m` steps per save interval: `m` itself up to 8, then the
    next number of the form a * 2**k with a in 4..8, so that the masked steps waste at most a
    quarter and nearby counts share one compilation."""
    m = max(1, int(m))
    if m <= EXACT_BOUND:
        return m
    scale = 2 ** (math.floor(math.log2(m)) - 2)
    return math.ceil(m / scale) * scale


def solve_fixed_step(system: CoupledSystem, y0: State, t_end, n_save: int, m, m_bound: int,
              reverse: bool, exponential: bool = False, observe=None):
    """The states at the `n_save` times linspace(0, t_end, n_save), from `m` (traced, <=
    `m_bound`) RK4 (or, `exponential`, ETDRK4) steps per save interval,
    `observe(t, state, known_motion)` at those times (stacked; None without `observe`), and the
    per-step record `(t, mask, q, q_ddot)` at every step's start, each of leading shape
    ((n_save - 1) * m_bound,), entries past `m` in an interval masked out.

    Why observe inside the loop: there the saved time's known motion is at hand and small;
    stacked for every saved time (and, in a sweep, every passage of a chunk) the deck's mode
    shapes at the wheels fill tens of MB, and reading them back cost more than the steps."""
    n_intervals = n_save - 1
    m = jnp.asarray(m, float)
    h = t_end / (n_intervals * m)
    half = jnp.arange(1, 2 * m_bound + 1) * 0.5
    lines = system.mode_lines()

    if exponential:
        step = _etd_step(system, h)
    else:
        def field(y, known):
            with jax.named_scope("forcing"):
                return system.vector_field(None, y, known)

        def step(y, k_start, k_mid, k_end):
            k1 = field(y, k_start)
            k2 = field(_axpy(h / 2, k1, y), k_mid)
            k3 = field(_axpy(h / 2, k2, y), k_mid)
            k4 = field(_axpy(h, k3, y), k_end)
            # k1's q_dot part is q_ddot at the step's start: the fine record, for free.
            increment = jax.tree.map(lambda a, b, c, d: a + 2 * b + 2 * c + d, k1, k2, k3, k4)
            return _axpy(h / 6, increment, y), (y.q, k1.q_dot)

    def at(known, i):
        return jax.tree.map(lambda a: a[i], known)

    def step_j(y, known, j):
        with jax.named_scope("steps"):
            return step(y, at(known, 2 * j), at(known, 2 * j + 1), at(known, 2 * j + 2))

    def interval(carry, i):
        # The interval's first stage time is the previous interval's last (the saved time
        # observed there): carried, so each time is evaluated once.
        y, k_start = carry
        t0 = i * m * h
        with jax.named_scope("known_motion"):
            ahead = jax.vmap(lambda t: system.known_motion(t, lines))(t0 + half * h)
        known = jax.tree.map(lambda a, b: jnp.concatenate([a[None], b]), k_start, ahead)
        if reverse or m_bound <= EXACT_BOUND:
            def body(y, j):
                y_next, record = step_j(y, known, j)
                return jax.tree.map(lambda a, b: jnp.where(j < m, a, b), y_next, y), record

            y, records = jax.lax.scan(body, y, jnp.arange(m_bound))
        else:
            # The records go into a buffer of the static bound, so that the loop still takes
            # exactly `m` steps; entries past `m` stay zero (masked).
            def body(j, carry):
                y, buffer = carry
                y_next, record = step_j(y, known, j)
                return y_next, jax.tree.map(lambda b, r: b.at[j].set(r), buffer, record)

            empty = (jnp.zeros((m_bound, n_q)), jnp.zeros((m_bound, n_q)))
            y, records = jax.lax.fori_loop(0, m.astype(int), body, (y, empty))
        k_end = at(known, (2 * m).astype(int))
        return (y, k_end), (y, look(t0 + m * h, y, k_end), records)

    def look(t, y, known):
        if observe is None:
            return None
        with jax.named_scope("observe"):
            return observe(t, y, known)

    n_q = y0.q.shape[0]
    k0 = system.known_motion(0.0, lines)
    _, (ys, seen, (q, q_ddot)) = jax.lax.scan(interval, (y0, k0),
                                              jnp.arange(n_intervals, dtype=float))
    stack = lambda first, rest: jnp.concatenate([first[None], rest])  # noqa: E731
    j = jnp.arange(m_bound)
    t = ((jnp.arange(n_intervals)[:, None] * m + j) * h).ravel()
    mask = jnp.broadcast_to(j < m, (n_intervals, m_bound)).ravel()
    fine = (t, mask, q.reshape(-1, n_q), q_ddot.reshape(-1, n_q))
    return (jax.tree.map(stack, y0, ys),
            jax.tree.map(stack, look(0.0, y0, k0), seen), fine)


def _axpy(a, x: State, y: State) -> State:
    """y + a x, field by field."""
    return jax.tree.map(lambda x_, y_: y_ + a * x_, x, y)


def _etd_step(system: CoupledSystem, h):
    """One Cox-Matthews ETDRK4 step, (state, known motion at the step's start, middle and end)
    -> (state after h, (q, q_ddot) at the step's start)."""
    bridge = system.bridge
    omega, zeta = bridge.angular_frequencies, bridge.damping_ratios
    # Per coefficient: the mode's 2x2 matrix C (modes, 2, 2) acting on (q_n, q_dot_n), and the
    # scalar of L = 0 that the vehicles and TMDs get.
    half, half_forcing, full, weight_1, weight_23, weight_4 = etd_coefficients(
        modal_generators(omega, zeta), h)

    def apply(c, y: State) -> State:
        matrix, scalar = c
        return State(q=matrix[:, 0, 0] * y.q + matrix[:, 0, 1] * y.q_dot,
                     q_dot=matrix[:, 1, 0] * y.q + matrix[:, 1, 1] * y.q_dot,
                     z=scalar * y.z, z_dot=scalar * y.z_dot, u=scalar * y.u,
                     u_dot=scalar * y.u_dot)

    def add(*states: State) -> State:
        return jax.tree.map(lambda *a: sum(a[1:], a[0]), *states)

    def forcing(y, known):
        with jax.named_scope("forcing"):
            return system.forcing_field(None, y, known)

    def step(y, k_start, k_mid, k_end):
        n1 = forcing(y, k_start)
        # n1 is the acceleration less each mode's own terms: add them back for the record.
        q_ddot = n1.q_dot - 2 * zeta * omega * y.q_dot - omega**2 * y.q
        y_half = apply(half, y)
        a = add(y_half, apply(half_forcing, n1))
        n2 = forcing(a, k_mid)
        b = add(y_half, apply(half_forcing, n2))
        n3 = forcing(b, k_mid)
        c = add(apply(half, a), apply(half_forcing, jax.tree.map(lambda p, r: 2 * p - r, n3, n1)))
        n4 = forcing(c, k_end)
        return (add(apply(full, y), apply(weight_1, n1), apply(weight_23, add(n2, n3)),
                    apply(weight_4, n4)), (y.q, q_ddot))

    return step
