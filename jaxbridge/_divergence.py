"""Telling a failed or diverged passage from a right one.

Two guards, one before and one after every solve (`docs/numerics.md`, "Divergence"):

- **Before a fixed-step solve** (`check_step`): an explicit step h outside the method's
  stability region for one of the modes it integrates explicitly grows that mode by |R(lambda
  h)| > 1 every step, whatever the loads. RK4 ("rk4", "rk4-diffrax") integrates the bridge's
  dynamic modes, the vehicles and the TMDs explicitly; ETDRK4 takes the bridge modes' free
  vibration exactly and the vehicles and TMDs by the same RK4 stages. Such a step is refused
  before any work, naming the step count needed. The check takes each part on its own (the
  vehicles on a rigid road, the TMDs on a fixed base), where the coupling moves the frequencies
  by little; what it cannot see is left to the second guard.
- **After every solve** (`response_ratio`, `status`): a physical bound. The bridge's peak
  strain energy in the fine record, ``U = 1/2 sum_n k_n q_n^2``, is compared with the energy
  the loads can put in: the largest static strain energy under the wheel loads at their
  positions, plus, per wheel, the work of its load and its tyre spring over the road's
  elevation range under it, ``(P + k_t d / 2) d``, plus the initial state's strain energy. The
  square root of the ratio is a deck-wide amplification factor: a right passage stays near its
  dynamic amplification (1-3 on real roads, resonance of a periodic train on a lightly damped
  span perhaps 10-30), a diverged one grows without bound. A passage above
  `divergence_limit(zeta)` (100, raised for light damping as 2 / zeta) is marked diverged.

`Result.status` holds the outcome (`OK`, `NOT_FINITE`, `MAX_STEPS`, `SOLVER_FAILED`,
`DIVERGED`); `failure_reason(status)` says it in words; `SolverError` is raised by the calls that
must not return a failed passage as a result (`simulate`, scenario runs).
"""

import math
import warnings

import jax
import jax.numpy as jnp
import numpy as np

from ._checks import is_concrete
from ._system import contract_contacts

OK, NOT_FINITE, MAX_STEPS, SOLVER_FAILED, DIVERGED = 0, 1, 2, 3, 4
REASONS = {
    OK: "succeeded",
    NOT_FINITE: "the solution is not finite (NaN or inf)",
    MAX_STEPS: "the adaptive solver reached max_steps before t_end",
    SOLVER_FAILED: "the adaptive solver failed (its step size collapsed)",
    DIVERGED: "the response diverged (beyond the physical bound of the static response and "
              "the road input)",
}
FIXES = {
    NOT_FINITE: "take more steps (n_steps or steps_per_period), fewer dynamic_modes, or check "
                "the inputs",
    MAX_STEPS: "raise max_steps, loosen rtol/atol, or use a fixed-step solver",
    SOLVER_FAILED: "check the inputs, or use a fixed-step solver",
    DIVERGED: "take more steps (n_steps or steps_per_period) or fewer dynamic_modes",
}

DIVERGENCE_FACTOR = 100.0
"""The deck-wide amplification (square root of peak strain energy over the loads' energy)
above which a passage counts as diverged, at 2 % modal damping or more."""


class SolverError(RuntimeError):
    """A passage failed or diverged (its reason in words, one line)."""


class PlausibilityWarning(UserWarning):
    """A valid but physically absurd input or response (e.g. a deflection of a sizeable
    fraction of the span): the linear model does not hold there."""


def failure_reason(status) -> str:
    """The outcome `status` (a `Result.status` code) in words."""
    return REASONS.get(int(status), f"unknown status {int(status)}")


def failure_message(status, solver: str, ratio=None, limit=None) -> str:
    """One line: what failed, why and the fix."""
    status = int(status)
    text = f"the {solver} passage failed: {failure_reason(status)}"
    if status == DIVERGED and ratio is not None:
        text += f"; its deck-wide amplification is {float(ratio):.3g}, above {float(limit):.3g}"
    return f"{text}: {FIXES.get(status, 'check the inputs')}"


def divergence_limit(damping_ratios):
    """The largest deck-wide amplification a right passage may have, for a bridge whose
    (dynamic) modes have `damping_ratios` (traceable): `DIVERGENCE_FACTOR`, or 2 / zeta_min when
    that is larger (a resonant build-up grows to about 1 / (2 zeta) times a single passage's;
    zeta floored at 1e-4)."""
    zeta = jnp.maximum(jnp.min(jnp.asarray(damping_ratios, float)), 1e-4)
    return jnp.maximum(DIVERGENCE_FACTOR, 2.0 / zeta)


def status_code(finite, max_steps_reached, solver_failed, ratio, limit):
    """The `Result.status` of a solve (traceable): the solver's own failure first, then a
    non-finite solution, then a response above the physical bound."""
    return jnp.where(max_steps_reached, MAX_STEPS,
                     jnp.where(solver_failed, SOLVER_FAILED,
                               jnp.where(~finite, NOT_FINITE,
                                         jnp.where(ratio > limit, DIVERGED, OK))))


REFERENCE_POINTS = 129
"""Times at which the loads' reference energy is sampled over the crossing (and the road over
the record): independent of `n_save`, fine enough for the static energy's smooth peak."""
REFERENCE_BATCH = 32  # times evaluated together in `reference_energy`


def reference_energy(system, t_end, q0):
    """[J] the energy the loads can put into the bridge (traceable): the largest static strain
    energy under the wheel loads (their peaks: static load plus load harmonics) over the
    crossing, plus per wheel the work of its load and its
    tyre spring over the road's elevation range d under it during the record, (P + k_t d / 2) d,
    plus the strain energy of the initial modal coordinates `q0`."""
    fleet, bridge = system.fleet, system.bridge
    k = bridge.modal_stiffnesses
    mask = fleet.contact_mask
    load = fleet.peak_load()
    # The window in which some wheel is on the span.
    enter = jnp.min(jnp.where(mask, fleet.time_to_travel(
        fleet.contact_offset - fleet.start[:, None]), jnp.inf))
    leave = jnp.max(jnp.where(mask, fleet.time_to_travel(
        bridge.span + fleet.contact_offset - fleet.start[:, None]), -jnp.inf))
    t0 = jnp.clip(enter, 0.0, t_end)
    t1 = jnp.clip(leave, t0, t_end)
    ts = t0 + (t1 - t0) * jnp.linspace(0.0, 1.0, REFERENCE_POINTS)
    lines = system.mode_lines()

    def energy(t):  # the static strain energy under the peak loads at time t
        q_static = contract_contacts(load, system.known_motion(t, lines).phi) / k
        return 0.5 * jnp.sum(k * q_static**2)

    # The mode shapes at every wheel and time at once fill (times, wheels, modes) times the
    # chunk of a sweep (hundreds of MB for a deck): a few times at a time instead.
    static = jnp.max(jax.lax.map(energy, ts, batch_size=REFERENCE_BATCH))
    y = fleet.contact_y()
    road = jax.vmap(lambda t: jax.vmap(jax.vmap(system.road.elevation_at))(
        fleet.contact_x(t), y))(jnp.linspace(0.0, 1.0, 2 * REFERENCE_POINTS - 1) * t_end)
    d = jnp.where(mask, jnp.max(road, axis=0) - jnp.min(road, axis=0), 0.0)
    k_t = jnp.where(mask & jnp.isfinite(fleet.tyre_stiffness), fleet.tyre_stiffness, 0.0)
    return static + jnp.sum((load + 0.5 * k_t * d) * d) + 0.5 * jnp.sum(k * q0**2)


def response_ratio(system, t_end, q0, fine_q, fine_mask):
    """The deck-wide amplification of a solve (traceable): sqrt(peak strain energy of the
    fine record's dynamic modes / `reference_energy`), see the module docstring. `fine_q` (F,
    Md) holds the fine record of the first Md (dynamic) modes."""
    reference = reference_energy(system, t_end, q0)
    k = system.bridge.modal_stiffnesses
    n = fine_q.shape[1]
    energy = 0.5 * jnp.sum(k[:n] * fine_q**2, axis=1)
    peak = jnp.max(jnp.where(fine_mask & jnp.isfinite(energy), energy, 0.0))
    safe = jnp.where(reference > 0, reference, 1.0)
    return jnp.where(peak > 0, jnp.where(reference > 0, jnp.sqrt(peak / safe), jnp.inf), 0.0)


# ---------------------------------------------------------------------------------------------
# Stability of the explicit steps
# ---------------------------------------------------------------------------------------------


def _rk4_growth(z):
    """|R(z)| of classical RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24."""
    return np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


_RAY = np.linspace(1e-3, 4.0, 4000)


def stable_steps(lams) -> np.ndarray:
    """[s] for each eigenvalue of `lams` (complex, 1/s, non-positive real parts) the longest step
    h for which RK4 is stable (|R(lambda h)| <= 1) at every step up to h; inf for 0. Scans each
    ray from the origin, then bisects to the boundary, all eigenvalues at once."""
    lams = np.atleast_1d(np.asarray(lams, complex))
    size = np.abs(lams)
    direction = np.where(size > 0, lams / np.where(size > 0, size, 1.0), -1.0)
    growth = _rk4_growth(_RAY[None, :] * direction[:, None])  # (K, rays)
    bad = growth > 1 + 1e-12
    first = np.argmax(bad, axis=1)
    found = bad.any(axis=1)
    hi = np.where(found, _RAY[first], _RAY[-1])
    lo = np.where(found & (first > 0), _RAY[np.maximum(first - 1, 0)], 0.0)
    lo = np.where(found, lo, _RAY[-1])
    for _ in range(60):  # bisection to the boundary
        mid = 0.5 * (lo + hi)
        out = _rk4_growth(mid * direction) > 1 + 1e-12
        hi = np.where(found & out, mid, hi)
        lo = np.where(found & ~out, mid, lo)
    return np.where(size > 0, lo / np.where(size > 0, size, 1.0), np.inf)


def stable_step(lam) -> float:
    """`stable_steps` of one eigenvalue, as a float."""
    return float(stable_steps([lam])[0])


def _second_order_roots(omega, zeta):
    """Eigenvalues of x'' + 2 zeta omega x' + omega^2 x = 0 (one of a conjugate pair)."""
    disc = complex(zeta * zeta - 1.0)
    return [omega * (-zeta + np.sqrt(disc)), omega * (-zeta - np.sqrt(disc))]


def explicit_modes(system, solver: str, n_dynamic: int | None = None,
                   tmd_names=None) -> list:
    """[(label, eigenvalue)] of the parts `solver` integrates explicitly (concrete values):
    the bridge's first `n_dynamic` modes (RK4 only), each existing vehicle on a rigid road and
    each TMD on a fixed base (`tmd_names(i)` labels TMD slot i; default "TMD i+1")."""
    out = []
    bridge, fleet, tmds = system.bridge, system.fleet, system.tmds
    if solver != "etdrk4":
        omega = np.asarray(bridge.angular_frequencies)
        zeta = np.asarray(bridge.damping_ratios)
        n = omega.size if n_dynamic is None else min(n_dynamic, omega.size)
        for i in range(n):
            for lam in _second_order_roots(omega[i], zeta[i]):
                out.append((f"bridge mode {i + 1} ({omega[i] / (2 * np.pi):.4g} Hz)", lam))
    vehicle_mask = np.asarray(fleet.vehicle_mask)
    if fleet.n_vehicles and fleet.mass_inverse.shape[1]:
        m_inv = np.asarray(fleet.mass_inverse)
        k = np.asarray(fleet.stiffness_on_rigid_road())
        b = np.asarray(fleet.contact_map)
        c_t = np.where(np.asarray(fleet.contact_mask), np.asarray(fleet.tyre_damping), 0.0)
        c = np.asarray(fleet.damping) + np.einsum("vad,va,vae->vde", b, c_t, b)
        for v in np.nonzero(vehicle_mask)[0]:
            d = m_inv.shape[1]
            a = np.block([[np.zeros((d, d)), np.eye(d)], [-m_inv[v] @ k[v], -m_inv[v] @ c[v]]])
            for lam in np.linalg.eigvals(a):
                if abs(lam) > 0:
                    out.append((f"vehicle {v + 1} ({abs(lam) / (2 * np.pi):.4g} Hz)", lam))
    if tmds.n_tmds:
        mask = np.asarray(tmds.mask)
        f = np.asarray(tmds.frequency)
        z = np.asarray(tmds.damping_ratio)
        for i in np.nonzero(mask)[0]:
            name = f"TMD {i + 1}" if tmd_names is None else tmd_names(int(i))
            for lam in _second_order_roots(2 * np.pi * f[i], z[i]):
                out.append((f"{name} ({f[i]:.4g} Hz)", lam))
    return out


def check_step(system, solver: str, t_end, n_steps, granularity: int = 1,
               n_dynamic: int | None = None, tmd_names=None, tmd_frequency=None) -> None:
    """Refuses (ValueError) fixed steps of `solver` outside RK4's stability region for any
    explicitly integrated part of `system` (`explicit_modes`): `n_steps` steps over [0,
    `t_end`] (scalars, or arrays of one per passage), step counts taken in multiples of
    `granularity`. `tmd_frequency` [Hz] adds an undamped TMD at that frequency (the highest a
    design may reach). Names the part, the passage (for arrays) and the step count needed."""
    modes = explicit_modes(system, solver, n_dynamic, tmd_names)
    if tmd_frequency is not None:
        modes.append((f"the design's highest TMD frequency ({float(tmd_frequency):.4g} Hz)",
                      2j * np.pi * float(tmd_frequency)))
    if not modes:
        return
    steps = stable_steps([lam for _, lam in modes])
    worst_mode = int(np.argmin(steps))
    h_max = float(steps[worst_mode])
    label, lam = modes[worst_mode]
    if not math.isfinite(h_max):
        return
    t_end = np.atleast_1d(np.asarray(t_end, float))
    n_steps = np.broadcast_to(np.atleast_1d(np.asarray(n_steps, float)), t_end.shape)
    h = t_end / n_steps
    worst = int(np.argmax(h))
    if h[worst] <= h_max * (1 + 1e-9):
        return
    need = math.ceil(t_end[worst] / h_max / granularity) * granularity
    where = "" if t_end.size == 1 else f"passage {worst} of {t_end.size}: "
    raise ValueError(
        f"{solver} step {h[worst]:.3g} s ({where}{int(n_steps[worst])} steps over "
        f"{t_end[worst]:.3g} s) is outside its stability region for {label}: "
        f"|lambda h| = {abs(lam) * h[worst]:.3g} > {abs(lam) * h_max:.3g}; give n_steps >= "
        f"{need} (or more steps_per_period, or fewer dynamic_modes)")


# ---------------------------------------------------------------------------------------------
# Valid but absurd
# ---------------------------------------------------------------------------------------------

MAX_SPEED = 340.0
"""[m/s] the fastest speed accepted, the speed of sound: no ground vehicle reaches it (the
high-speed load models of EN 1991-2 run to 420 km/h, 117 m/s), while moving-load studies of the
speed parameter v / (2 f1 L) reach its critical value 1 below it on most spans; beyond it a
speed is a unit mistake or a passage too short to measure."""


def check_speeds(name: str, speeds) -> None:
    """Refuses speeds above `MAX_SPEED` (concrete), naming `name`."""
    speeds = np.asarray(speeds, float)
    if speeds.size and np.nanmax(speeds) > MAX_SPEED:
        raise ValueError(f"{name} must be at most {MAX_SPEED:g} m/s (the speed of sound), got "
                         f"{np.nanmax(speeds):g} m/s: give speeds in m/s")


HEAVY_FACTOR = 10.0
"""A vehicle heavier than this many times the bridge's total mass draws a warning."""
DEFLECTION_FRACTION = 1.0 / 20.0
"""A peak deflection above this fraction of the span draws a warning."""


def warn_heavy_vehicles(system) -> None:
    """Warns when a vehicle weighs more than `HEAVY_FACTOR` times the bridge (nothing under
    tracing)."""
    fleet = system.fleet
    if not is_concrete((fleet.static_load, system.bridge)):
        return
    weight = np.sum(np.where(np.asarray(fleet.contact_mask), np.asarray(fleet.static_load),
                             0.0), axis=1) / 9.81
    bridge_mass = float(system.bridge.total_mass())
    if weight.size and bridge_mass > 0 and weight.max() > HEAVY_FACTOR * bridge_mass:
        v = int(np.argmax(weight))
        warnings.warn(
            f"vehicle {v + 1} weighs {weight[v]:.3g} kg, {weight[v] / bridge_mass:.3g} times the "
            f"bridge's {bridge_mass:.3g} kg: check its mass and loads", PlausibilityWarning,
            stacklevel=3)


def warn_large_deflection(result) -> None:
    """Warns when the deck's peak deflection (fine record, at 41 points along the centreline
    and each wheel line) exceeds `DEFLECTION_FRACTION` of the span (nothing under tracing or
    for a failed passage)."""
    if not is_concrete(result) or not bool(result.success):
        return
    span = float(result.bridge.span)
    y = np.unique(np.concatenate([[0.0], np.asarray(result.contact_y[0])[
        np.asarray(result.contact_mask)]]))
    xx, yy = np.meshgrid(np.linspace(0.0, span, 41), y, indexing="ij")
    phi = np.asarray(result._phi(jnp.asarray(xx.ravel()), jnp.asarray(yy.ravel())))  # (P, M)
    fine_q = np.asarray(result.fine_q)[np.asarray(result.fine_mask)]
    # An upper bound first (|w| <= sum_n |q_n| max|phi_n|): most passages stop here.
    if fine_q.size == 0 or np.max(np.abs(fine_q) @ np.max(np.abs(phi), axis=0)) <= (
            DEFLECTION_FRACTION * span):
        return
    peak = float(np.max(np.abs(fine_q @ phi.T)))
    if peak > DEFLECTION_FRACTION * span:
        warnings.warn(
            f"the peak deflection {peak:.3g} m is {peak / span:.3g} of the {span:g} m span, "
            "beyond the small deflections the modal model assumes: check the loads, masses and "
            "stiffness", PlausibilityWarning, stacklevel=3)
