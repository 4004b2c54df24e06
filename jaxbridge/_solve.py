"""Solving a built `CoupledSystem` over [0, t_end]: the solver settings and the one compiled
solve under every passage (diffrax's adaptive Tsit5 and RK4, and jaxbridge's own fixed-step RK4
and ETDRK4 loops of `_fixed_step`)."""

import dataclasses
import math
from typing import ClassVar

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from . import _checks, _divergence, _tracing
from ._bridge import AbstractModalBridge, ModeSelection
from ._contact import Contact
from ._fixed_step import interval_bound, solve_fixed_step
from ._fleet import Fleet
from ._result import Result
from ._road import AbstractRoad, SmoothRoad
from ._system import CoupledSystem
from ._tmd import TMDSet

SOLVERS = ("tsit5", "rk4", "etdrk4", "rk4-diffrax")
OWN_LOOPS = ("rk4", "etdrk4")  # jaxbridge's fixed-step loops over the known motion (_fixed_step)
ADJOINTS = ("checkpoint", "forward")


class RK4(dfx.AbstractERK):
    """The classical fourth-order Runge-Kutta method (diffrax has none built in), for fixed
    steps. Its embedded error estimate is zero: use it with `ConstantStepSize` only."""

    tableau: ClassVar[dfx.ButcherTableau] = dfx.ButcherTableau(
        a_lower=(np.array([0.5]), np.array([0.0, 0.5]), np.array([0.0, 0.0, 1.0])),
        b_sol=np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
        b_error=np.zeros(4),
        c=np.array([0.5, 0.5, 1.0]),
    )
    interpolation_cls: ClassVar = dfx.ThirdOrderHermitePolynomialInterpolation.from_k

    def order(self, terms):
        del terms
        return 4


class SolverSettings(eqx.Module):
    """How a passage is integrated (all static: changing one recompiles).

    **Arguments:**
    - `solver`: "tsit5" (diffrax, adaptive, the default for single passages), "rk4" (fixed
      step, jaxbridge's own loop over the known motion evaluated ahead: the default for sweeps
      and gradients, with finite-difference checks exact to ~1e-7), "etdrk4" (the same loop
      with exponential steps, Cox-Matthews ETDRK4: each deck mode's free vibration exact, so
      the step is set by the vehicles, the TMDs and the moving load, not by the stiffest mode;
      every mode can stay dynamic) or "rk4-diffrax" (RK4 through diffrax, kept as a
      cross-check).
    - `n_save`: number of equally spaced saved times over [0, t_end] (the output histories;
      peaks and RMS come from the fine record at the solver's own resolution, whatever
      `n_save`).
    - `save_rate`: [samples per second] instead of a count: the saved times follow the
      duration, n_save = ceil(save_rate * t_end) + 1, fixed once t_end is known (a single
      passage or a scenario run; each new n_save compiles once). Sweeps and design problems
      share one n_save across passages of different durations: give them `n_save`.
    - `n_steps`: fixed steps over [0, t_end] (None: from `steps_per_period`). "rk4" and
      "etdrk4" round it up to a multiple of `n_save - 1`, so that every saved time is a step.
    - `steps_per_period`: fixed steps per period of `step_frequency` (default 20): the highest
      dynamic mode for RK4; for "etdrk4" the highest of the vehicles' own frequencies (on a
      rigid road), the TMDs' and the load's passing frequency. Used when `n_steps` is None;
      needs concrete (untraced) t_end. Neither rule sees the road: a uniform step longer than
      a faulting ramp's duration (length / speed) smears the impact: give more steps there
      (`docs/numerics.md` gives the errors on the paper's case).
    - `rtol`, `atol`: Tsit5 tolerances (atol in metres of modal coordinate).
    - `max_steps`: Tsit5 step budget.
    - `adjoint`: "checkpoint" (reverse mode: diffrax's RecursiveCheckpointAdjoint; "rk4" and
      "etdrk4" keep every step's residuals instead, a few KB a step) or "forward" (forward
      mode only, cheaper for a few parameters; "rk4" and "etdrk4" then take exactly their
      step count even when it is traced).
    - `dynamic_modes`: integrate only the lowest this many modes dynamically; the bridge's
      remaining modes respond quasi-statically to the contact and TMD forces at each saved time
      (a residual-flexibility correction of the deflection). The explicit step is then set by
      the highest *dynamic* mode. None: every mode is dynamic. Velocities and accelerations
      come from the dynamic modes only.
    - `dynamic_cutoff`: [Hz] the same by frequency: the modes up to this frequency are dynamic
      (at least one; with `dynamic_modes` too, the fewer). The bridge's modes must be in
      ascending order of frequency (every jaxbridge bridge's are).
    """

    solver: str = eqx.field(static=True)
    n_save: int = eqx.field(static=True)
    n_steps: int | None = eqx.field(static=True)
    steps_per_period: float = eqx.field(static=True)
    rtol: float = eqx.field(static=True)
    atol: float = eqx.field(static=True)
    max_steps: int = eqx.field(static=True)
    adjoint: str = eqx.field(static=True)
    dynamic_modes: int | None = eqx.field(static=True)
    dynamic_cutoff: float | None = eqx.field(static=True)
    save_rate: float | None = eqx.field(static=True)

    def __init__(self, solver="tsit5", n_save=1001, n_steps=None, steps_per_period=20.0,
                 rtol=1e-7, atol=1e-10, max_steps=200_000, adjoint="checkpoint",
                 dynamic_modes=None, dynamic_cutoff=None, save_rate=None):
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if adjoint not in ADJOINTS:
            raise ValueError(f"adjoint must be one of {ADJOINTS}, got {adjoint!r}")
        self.solver, self.adjoint = solver, adjoint
        self.n_save = _checks.whole_number("n_save", n_save, low=2)
        self.n_steps = _checks.whole_number("n_steps", n_steps, allow_none=True)
        self.steps_per_period = _checks.number("steps_per_period", steps_per_period)
        self.rtol = _checks.number("rtol", rtol)
        self.atol = _checks.number("atol", atol)
        self.max_steps = _checks.whole_number("max_steps", max_steps)
        self.dynamic_modes = _checks.whole_number("dynamic_modes", dynamic_modes,
                                                  allow_none=True)
        if dynamic_cutoff is not None and not (isinstance(dynamic_cutoff, int | float)
                                               and math.isfinite(dynamic_cutoff)
                                               and dynamic_cutoff > 0):
            raise ValueError(f"dynamic_cutoff must be a frequency > 0 [Hz] or None, got "
                             f"{dynamic_cutoff!r}")
        self.dynamic_cutoff = None if dynamic_cutoff is None else float(dynamic_cutoff)
        self.save_rate = _checks.number("save_rate", save_rate, allow_none=True)

    def for_duration(self, t_end) -> "SolverSettings":
        """These settings with `save_rate` turned into an `n_save` for a run of `t_end` [s]
        (concrete); unchanged without `save_rate`."""
        if self.save_rate is None:
            return self
        if not _checks.is_concrete(t_end):
            raise ValueError("save_rate needs a concrete t_end (a single passage): inside jit, "
                             "vmap or a sweep give SolverSettings(n_save=...) instead")
        n_save = max(2, math.ceil(self.save_rate * float(np.max(np.asarray(t_end)))) + 1)
        return dataclasses.replace(self, n_save=n_save, save_rate=None)

    @property
    def fixed_step(self) -> bool:
        return self.solver != "tsit5"

    def for_bridge(self, bridge: AbstractModalBridge) -> "SolverSettings":
        """These settings with `dynamic_cutoff` turned into a `dynamic_modes` count for
        `bridge` (needs its frequencies as concrete values, i.e. outside `jit`)."""
        if self.dynamic_cutoff is None:
            return self
        freqs = bridge.frequencies
        if not _checks.is_concrete(freqs):
            raise ValueError("dynamic_cutoff needs the bridge's frequencies outside jit: call "
                             "settings.for_bridge(bridge) before tracing, or give "
                             "dynamic_modes")
        n = max(1, int(np.sum(np.asarray(freqs) <= self.dynamic_cutoff)))
        if self.dynamic_modes is not None:
            n = min(n, self.dynamic_modes)
        return dataclasses.replace(self, dynamic_modes=n, dynamic_cutoff=None)

    def highest_dynamic_frequency(self, bridge: AbstractModalBridge) -> float:
        """[Hz] the highest frequency integrated dynamically, which sets the RK4 step."""
        freqs = np.asarray(bridge.frequencies)
        n = self.for_bridge(bridge).dynamic_modes
        return float(np.max(freqs if n is None else freqs[:n]))

    def step_frequency(self, model, speed=None, tmd_frequency=None, t_end=None):
        """[Hz] the frequency whose period `steps_per_period` divides.

        RK4: the highest dynamic mode of `model` (a bridge or a `CoupledSystem`), or the
        highest load harmonic of its vehicles when that is higher. ETDRK4 (`model` must be the
        `CoupledSystem`): the highest of the vehicles' natural frequencies on a rigid road,
        their load harmonics, the TMDs' (and `tmd_frequency`, e.g. a sweep's designs), and the
        rate v k / 2 pi at which the fastest wheel (`speed` [m/s] at t = 0, scalar or array;
        default the fleet's; plus what an acceleration adds by `t_end` [s] when given) runs
        through the dynamic modes, k = max |d phi/dx| / max |phi| along the wheel lines
        (n pi / L for a beam's mode n). An array for an array `speed`."""
        harmonic = 0.0
        if isinstance(model, CoupledSystem):
            harmonic = _highest_harmonic(model.fleet)
        if self.solver != "etdrk4":
            bridge = model.bridge if isinstance(model, CoupledSystem) else model
            return max(self.highest_dynamic_frequency(bridge), harmonic)
        if not isinstance(model, CoupledSystem):
            raise ValueError("etdrk4 sets its step by the vehicles and TMDs: give the "
                             "CoupledSystem (build_system(...)), not the bridge, or n_steps")
        fleet, tmds = model.fleet, model.tmds
        if not _checks.is_concrete((fleet.mass_inverse, fleet.stiffness, tmds.frequency)):
            raise ValueError("etdrk4's step needs the vehicles and TMDs outside jit: give "
                             "SolverSettings(n_steps=...)")
        rates = [harmonic]
        if fleet.n_vehicles:
            m_inv_k = np.asarray(fleet.mass_inverse) @ np.asarray(fleet.stiffness_on_rigid_road())
            rates.append(float(np.sqrt(np.max(np.abs(np.linalg.eigvals(m_inv_k)))) / (2 * np.pi)))
        for f in (np.asarray(tmds.frequency)[np.asarray(tmds.mask)],
                  np.ravel(np.asarray([] if tmd_frequency is None else tmd_frequency, float))):
            rates.append(float(np.max(f, initial=0.0)))
        n_dynamic = self.for_bridge(model.bridge).dynamic_modes or model.bridge.n_modes
        y = np.unique(np.asarray(fleet.contact_y())[np.asarray(fleet.contact_mask)])
        wavenumber = float(np.max(_wavenumbers(model.bridge, jnp.asarray(y))[:n_dynamic],
                                  initial=0.0)) if y.size else 0.0
        v = np.max(np.asarray(fleet.speed)) if speed is None else np.asarray(speed, float)
        if t_end is not None and _checks.is_concrete(fleet.acceleration):
            a = np.asarray(fleet.acceleration)[np.asarray(fleet.vehicle_mask)]
            v = v + max(float(np.max(a, initial=0.0)), 0.0) * np.asarray(t_end, float)
        return np.maximum(max(rates), v * wavenumber / (2 * np.pi))

    def fixed_steps(self, model, t_end, speed=None, tmd_frequency=None):
        """Fixed steps over [0, t_end]: `n_steps`, else `steps_per_period` per period of
        `step_frequency(model, speed, tmd_frequency)`, rounded up to a multiple of
        `n_save - 1` (so that every saved time is a step). An int for one t_end; a float
        array for an array of them (or of speeds)."""
        if self.n_steps is not None and np.ndim(t_end) == 0:
            return self.n_steps
        if not _checks.is_concrete(t_end):
            raise ValueError("with a traced t_end, give SolverSettings(n_steps=...) for fixed "
                             "steps")
        t = np.asarray(t_end, float)
        if self.n_steps is not None:
            n = np.full(t.shape, float(self.n_steps))
        else:
            intervals = self.n_save - 1
            frequency = self.step_frequency(model, speed, tmd_frequency, t_end=t)
            n = np.ceil(t * frequency * self.steps_per_period)
            n = np.maximum(intervals, np.ceil(n / intervals) * intervals)
        return int(n) if n.ndim == 0 else n


@eqx.filter_jit
def _highest_harmonic(fleet) -> float:
    """[Hz] the highest load harmonic h f of the fleet's existing contacts (0 for none)."""
    if not fleet.harmonic_amplitude.shape[-1] or not _checks.is_concrete(
            (fleet.harmonic_amplitude, fleet.harmonic_frequency)):
        return 0.0
    amplitude = np.asarray(fleet.harmonic_amplitude)
    used = (np.abs(amplitude) > 0) & np.asarray(fleet.contact_mask)[..., None]
    order = np.arange(1, amplitude.shape[-1] + 1)
    f = np.asarray(fleet.harmonic_frequency)[:, None, None] * order
    return float(np.max(np.where(used, f, 0.0), initial=0.0))


@eqx.filter_jit
def _wavenumbers(bridge: AbstractModalBridge, y) -> Float[Array, " modes"]:
    """[1/m] each mode's largest longitudinal wavenumber max |d phi/dx| / max |phi| along the
    lines y (sampled at 401 points of the span). Compiled: op by op, a first call compiles
    every operation on its own (seconds for a deck)."""
    x = jnp.linspace(0.0, 1.0, 401) * bridge.span
    shapes, slopes = jax.vmap(jax.vmap(bridge.mode_shapes_and_slopes, (0, None)), (None, 0))(
        x, y)
    return jnp.max(jnp.abs(slopes), axis=(0, 1)) / jnp.max(jnp.abs(shapes), axis=(0, 1))


def step_budget(n_steps: int) -> int:
    """The static step budget for `n_steps` fixed steps: the next power of two, so that runs
    with different step counts share one compilation."""
    return 1 << max(4, math.ceil(math.log2(n_steps + 1)))


def solve_system(system: CoupledSystem, t_end, settings: SolverSettings, n_steps=None,
                 throw: bool = True, max_n_steps: int | None = None) -> Result:
    """Solves one passage of a built `CoupledSystem` over [0, t_end].

    Jit-compiled once per static configuration (settings, capacities, bridge type);
    differentiable; vmappable over systems with equal shapes. `n_steps` (fixed-step solvers
    only) may be a traced step count: runs with different counts below one bound share a
    compilation. The bound comes from a concrete `n_steps`, else from `max_n_steps`, else from
    `settings.max_steps`.

    Before the solve, a concrete fixed step outside the method's stability region for one of
    the parts it integrates explicitly is refused (`ValueError` naming the step count needed).
    After it, `Result.status` says whether the passage succeeded, and why not (`_divergence`:
    not finite, out of max_steps, or diverged beyond the physical bound). With `throw`, a
    failed passage raises `SolverError` (concrete) or a runtime error (under `jit`) instead
    of returning.
    """
    settings = settings.for_bridge(system.bridge).for_duration(t_end)
    bound = 0
    if settings.fixed_step:
        if n_steps is None:
            n_steps = settings.fixed_steps(system, t_end)
        if _checks.is_concrete(n_steps):
            most = int(np.max(np.asarray(n_steps)))
        else:
            most = settings.max_steps if max_n_steps is None else int(max_n_steps)
        intervals = settings.n_save - 1
        if _checks.is_concrete((n_steps, t_end, system)):
            own = settings.solver in OWN_LOOPS
            total = (np.ceil(np.asarray(n_steps, float) / intervals) * intervals if own
                     else np.asarray(n_steps, float))
            _divergence.check_step(system, settings.solver, t_end, total,
                                   granularity=intervals if own else 1,
                                   n_dynamic=settings.dynamic_modes)
        if settings.solver in OWN_LOOPS:
            bound = interval_bound(math.ceil(most / intervals))
            n_steps = jnp.ceil(jnp.asarray(n_steps, float) / intervals)  # steps per interval
        else:
            bound = step_budget(most)
            n_steps = jnp.asarray(n_steps, float)
        # The count travels as a traced value; keep it out of the static settings.
        settings = dataclasses.replace(settings, n_steps=None)
    else:
        n_steps, bound = _fine_grid(system, t_end, settings, n_steps, max_n_steps)
        settings = dataclasses.replace(settings, n_steps=None)
    if _checks.is_concrete(n_steps):
        _check_record_memory(system, settings, bound)
    result = _solve_jit(system, t_end, settings, n_steps, bound)
    if throw:
        result = raise_failure(result, settings.solver)
    return result


def record_bytes(system: CoupledSystem, settings: SolverSettings, bound: int) -> int:
    """Bytes of one passage's record: the saved histories (`n_save` times) and the fine record
    (the static step bound), three times over for the copies a solve makes on the way."""
    n_m = system.bridge.n_modes
    n_v, n_d = system.fleet.mass_inverse.shape[:2]
    n_a = system.fleet.static_load.shape[1]
    n_k = system.tmds.n_tmds
    per_save = 4 * n_m + 3 * n_v * n_d + 3 * n_k + 4 * n_v * n_a
    fine = (settings.n_save - 1) * bound + 2 if settings.solver in OWN_LOOPS else bound + 1
    return 3 * 8 * (settings.n_save * per_save + fine * (2 * n_m + 1))


def _check_record_memory(system, settings, bound) -> None:
    per = " per save interval" if settings.solver in OWN_LOOPS else ""
    _checks.check_memory(
        f"the passage's record (n_save={settings.n_save}, {system.bridge.n_modes} modes, a "
        f"fine record of {bound} steps{per})",
        record_bytes(system, settings, bound),
        "save fewer times (n_save), keep fewer modes, or shorten the record (t_end)")


def raise_failure(result: Result, solver: str) -> Result:
    """`result`, or `SolverError` naming why it failed (concrete); under tracing a runtime
    check that raises when the compiled passage fails."""
    if _checks.is_concrete(result.status):
        status = np.asarray(result.status)
        if status.ndim == 0 and status != _divergence.OK:
            raise _divergence.SolverError(_divergence.failure_message(
                status, solver, result.response_ratio, result.divergence_limit))
        return result
    return eqx.error_if(result, result.status != _divergence.OK,
                        f"the {solver} passage failed (not finite, out of max_steps, or "
                        "diverged): solve with throw=False and read Result.status")


FINE_PER_SAVE = 8
"""Fine-record points per save interval for Tsit5 when no fine count can be derived (a traced
t_end without `n_steps`)."""


def _fine_grid(system, t_end, settings, n_steps, max_n_steps):
    """(fine intervals over [0, t_end], static bound) of Tsit5's fine record: `n_steps` when
    given (or `settings.n_steps`), else the fixed-step rule for this system (`steps_per_period`
    per period of the highest dynamic mode, concrete t_end; not rounded to the save intervals,
    so that the fine record does not depend on `n_save`), else `FINE_PER_SAVE` per save
    interval. The bound is a power of two, so that nearby counts (and passages of other
    lengths) share one compilation."""
    if n_steps is None:
        n_steps = settings.n_steps
    if n_steps is None and _checks.is_concrete(t_end):
        frequency = settings.highest_dynamic_frequency(system.bridge)
        n_steps = int(np.ceil(float(t_end) * frequency * settings.steps_per_period))
    if n_steps is None or (_checks.is_concrete(n_steps) and np.max(n_steps) <= 0):
        n_steps = FINE_PER_SAVE * (settings.n_save - 1)
    if _checks.is_concrete(n_steps):
        most = int(np.max(np.asarray(n_steps)))
    elif max_n_steps is not None:
        most = int(max_n_steps)
    else:
        most = settings.max_steps
    n_steps = jnp.asarray(n_steps, float)
    # A traced count of 0 (a sweep's placeholder for Tsit5) falls back likewise.
    n_steps = jnp.where(n_steps > 0, n_steps, FINE_PER_SAVE * (settings.n_save - 1))
    return n_steps, step_budget(max(most, FINE_PER_SAVE * (settings.n_save - 1)))


def _integrate(system, y0, ts, settings, n_steps, bound, observe=None):
    """(states at ts, accepted steps, (max_steps reached, other solver failure), `observe(t,
    state, known motion)` at ts or None, fine record) by the chosen solver (jaxbridge's loops
    observe on the way, diffrax does not), never raising: the caller turns failures into a
    status. The fine record is (t, mask, q, q_ddot) without its final time (own loops: every
    step's start) or (t, mask, states) on diffrax's fine grid (accelerations still to come)."""
    t_end = ts[-1]
    if settings.solver in OWN_LOOPS:
        ys, seen, fine = solve_fixed_step(system, y0, t_end, settings.n_save, n_steps, bound,
                             reverse=settings.adjoint == "checkpoint",
                             exponential=settings.solver == "etdrk4", observe=observe)
        no = jnp.zeros((), bool)
        return ys, (n_steps * (settings.n_save - 1)).astype(int), (no, no), seen, fine
    adjoint = dfx.ForwardMode() if settings.adjoint == "forward" else (
        dfx.RecursiveCheckpointAdjoint())
    if settings.solver == "rk4-diffrax":
        solver, controller = RK4(), dfx.ConstantStepSize()
        dt0, max_steps = t_end / n_steps, bound
    else:
        solver = dfx.Tsit5()
        controller = dfx.ClipStepSizeController(
            dfx.PIDController(rtol=settings.rtol, atol=settings.atol),
            jump_ts=system.jump_times(),
        )
        dt0, max_steps = None, settings.max_steps
    # The fine grid: `n_steps` uniform intervals (rk4-diffrax: its steps), padded to the
    # static `bound` with copies of t_end.
    k = jnp.arange(bound + 1)
    fine_mask = k <= n_steps
    fine_t = jnp.minimum(k * (t_end / n_steps), t_end)  # non-decreasing, as diffrax needs
    saveat = dfx.SaveAt(subs=[dfx.SubSaveAt(ts=ts), dfx.SubSaveAt(ts=fine_t)])
    sol = dfx.diffeqsolve(
        dfx.ODETerm(system.vector_field), solver, 0.0, t_end, dt0, y0, saveat=saveat,
        stepsize_controller=controller, max_steps=max_steps, adjoint=adjoint, throw=False,
    )
    ys, fine_ys = sol.ys
    out_of_steps = sol.result == dfx.RESULTS.max_steps_reached
    failed = (sol.result != dfx.RESULTS.successful) & ~out_of_steps
    return ys, sol.stats["num_accepted_steps"], (out_of_steps, failed), None, (
        fine_t, fine_mask, fine_ys)


@eqx.filter_jit
def _solve_jit(system, t_end, settings, n_steps, bound):
    _tracing.traced("passage")
    t_end = jnp.asarray(t_end, float)
    full = system
    n_total = system.bridge.n_modes
    n_dynamic = n_total if settings.dynamic_modes is None else min(settings.dynamic_modes,
                                                                   n_total)
    if n_dynamic < n_total:
        system = eqx.tree_at(lambda s: s.bridge, system,
                             ModeSelection(system.bridge, tuple(range(n_dynamic))))
    ts = jnp.linspace(0.0, 1.0, settings.n_save) * t_end

    def observe(t, y, known):
        """What the Result needs beyond the state at a saved time; `known` is the full
        system's known motion at t."""
        known_dynamic = known.first_modes(n_dynamic)
        kin = system.contacts(t, y, known_dynamic)
        q_ddot, z_ddot, u_ddot = system.accelerations(t, y, known_dynamic, kin=kin)
        out = dict(q=y.q, q_dot=y.q_dot, q_ddot=q_ddot, z_ddot=z_ddot, u_ddot=u_ddot,
                   q_static=full.static_modal_response(t, known), x=kin.x, force=kin.force)
        if n_dynamic < n_total:  # the quasi-static modes
            pad = jnp.zeros(n_total - n_dynamic)
            out["q"] = jnp.concatenate([y.q, full.residual_modal_response(
                t, y, kin.force, n_dynamic, known)])
            out["q_dot"], out["q_ddot"] = (jnp.concatenate([a, pad])
                                           for a in (y.q_dot, q_ddot))
        return out

    # jaxbridge's loops observe at the saved times on the way, where the known motion is at
    # hand; they only know the dynamic modes, so with quasi-static modes (and with diffrax)
    # the full known motion is evaluated at the saved times afterwards.
    in_loop = settings.solver in OWN_LOOPS and n_dynamic == n_total
    with jax.named_scope("initial_state"):
        y0 = system.initial_state()
    ys, num_steps, (out_of_steps, failed), seen, fine = _integrate(
        system, y0, ts, settings, n_steps, bound, observe if in_loop else None)
    if not in_loop:
        lines = full.mode_lines()
        known = jax.vmap(lambda t: full.known_motion(t, lines))(ts)
        seen = jax.vmap(observe)(ts, ys, known)
    q, q_dot, q_ddot, q_static = seen["q"], seen["q_dot"], seen["q_ddot"], seen["q_static"]
    if settings.solver in OWN_LOOPS:
        # Every step's start, then t_end (observed at the last saved time).
        fine_t, fine_mask, fine_q, fine_q_ddot = fine
        fine_t = jnp.concatenate([fine_t, t_end[None]])
        fine_mask = jnp.concatenate([fine_mask, jnp.ones(1, bool)])
        fine_q = jnp.concatenate([fine_q, q[-1:, :n_dynamic]])
        fine_q_ddot = jnp.concatenate([fine_q_ddot, q_ddot[-1:, :n_dynamic]])
    else:
        fine_t, fine_mask, fine_ys = fine
        lines_dynamic = system.mode_lines()
        fine_q = fine_ys.q
        fine_q_ddot = jax.vmap(lambda t, y: system.accelerations(
            t, y, system.known_motion(t, lines_dynamic))[0])(fine_t, fine_ys)
    if n_dynamic < n_total:
        # The quasi-static modes follow the forces: interpolated from the saved times.
        residual = jax.vmap(lambda a: jnp.interp(fine_t, ts, a), in_axes=1, out_axes=1)(
            q[:, n_dynamic:])
        fine_q = jnp.concatenate([fine_q, residual], axis=1)
        fine_q_ddot = jnp.concatenate([fine_q_ddot, jnp.zeros_like(residual)], axis=1)
    z_ddot, u_ddot = seen["z_ddot"], seen["u_ddot"]
    contact_y = jnp.broadcast_to(system.fleet.contact_y(), seen["x"].shape)
    finite = jnp.all(jnp.stack([jnp.all(jnp.isfinite(a)) for a in jax.tree.leaves(
        (ys, q, q_dot, q_ddot, z_ddot, u_ddot, seen["force"], fine_q, fine_q_ddot))]))
    with jax.named_scope("divergence_guard"):
        ratio = _divergence.response_ratio(full, t_end, jnp.concatenate(
            [y0.q, jnp.zeros(n_total - n_dynamic)]), fine_q[:, :n_dynamic], fine_mask)
    limit = _divergence.divergence_limit(full.bridge.damping_ratios[:n_dynamic])
    status = _divergence.status_code(finite, out_of_steps, failed, ratio, limit)
    return Result(
        t=ts, q=q, q_dot=q_dot, q_ddot=q_ddot, q_static=q_static,
        z=ys.z, z_dot=ys.z_dot, z_ddot=z_ddot, u=ys.u, u_dot=ys.u_dot, u_ddot=u_ddot,
        contact_x=seen["x"], contact_y=contact_y, contact_force=seen["force"],
        contact_mask=system.fleet.contact_mask, num_steps=num_steps, status=status,
        response_ratio=ratio, divergence_limit=limit,
        bridge=full.bridge, tmds=system.tmds, fine_t=fine_t, fine_mask=fine_mask,
        fine_q=fine_q, fine_q_ddot=fine_q_ddot,
        static_load=jnp.where(system.fleet.contact_mask, system.fleet.static_load, 0.0),
    )


def build_system(bridge, vehicles, speed=None, tmds=(), road=None, contact=None,
                 max_vehicles=None, max_tmds=None) -> CoupledSystem:
    """Checks and stacks the parts of a passage into a `CoupledSystem`.

    Capacities: `max_vehicles` (default: the vehicles given) and `max_tmds` (default: the TMDs
    given, at least 1, so that a passage without TMDs and one with a TMD share a compilation;
    give more to add and remove TMDs without recompiling). Padded slots are masked out.

    **Raises:** `ValueError` for a bridge that is no modal bridge, an empty or invalid fleet, a
    TMD off the span, or a road or contact of the wrong type.
    """
    if not isinstance(bridge, AbstractModalBridge):
        raise ValueError(
            f"bridge must be a jaxbridge bridge (e.g. SimplySupportedBeam), got "
            f"{type(bridge).__name__}"
        )
    if isinstance(vehicles, Fleet):
        fleet = vehicles
    else:
        if not isinstance(vehicles, list | tuple):
            vehicles = [vehicles]
        fleet = Fleet.from_vehicles(vehicles, speed=speed, max_vehicles=max_vehicles)
    if isinstance(tmds, TMDSet):
        tmd_set = tmds
    else:
        tmd_set = TMDSet.from_tmds(tmds, max_tmds)
        if max_tmds is None and tmd_set.n_tmds == 0:
            # One masked slot: a run without TMDs then shares its compilation with one TMD.
            tmd_set = TMDSet.from_tmds([], 1)
    if tmd_set.n_tmds and _checks.is_concrete((tmd_set.x, bridge.span)):
        span = float(bridge.span)
        x = np.asarray(tmd_set.x)[np.asarray(tmd_set.mask)]
        if ((x < 0) | (x > span)).any():
            raise ValueError(
                f"TMD x must lie on the span [0, {span:g}] m, got {x.tolist()}: place it on the "
                "deck"
            )
        half = float(bridge.width) / 2
        y = np.asarray(tmd_set.y)[np.asarray(tmd_set.mask)]
        if half > 0 and (np.abs(y) > half).any():
            raise ValueError(
                f"TMD y must lie on the deck [-{half:g}, {half:g}] m, got {y.tolist()}"
            )
    half = float(bridge.width) / 2 if _checks.is_concrete(bridge.width) else 0.0
    if half > 0 and _checks.is_concrete(fleet.lateral):
        y = np.asarray(fleet.contact_y())[np.asarray(fleet.contact_mask)]
        if (np.abs(y) > half + 1e-9).any():
            raise ValueError(
                f"vehicle lateral position puts wheels at y = {y.min():.2f}..{y.max():.2f} m, off "
                f"the deck [-{half:g}, {half:g}] m: choose a lane on the deck"
            )
    if _checks.is_concrete(fleet.speed):
        _divergence.check_speeds("speed", np.asarray(fleet.speed)[np.asarray(
            fleet.vehicle_mask)])
    road = SmoothRoad() if road is None else road
    if not isinstance(road, AbstractRoad):
        raise ValueError(f"road must be a jaxbridge road profile, got {type(road).__name__}")
    contact = Contact() if contact is None else contact
    if not isinstance(contact, Contact):
        raise ValueError(f"contact must be a jaxbridge.Contact, got {type(contact).__name__}")
    return CoupledSystem(bridge=bridge, fleet=fleet, tmds=tmd_set, road=road, contact=contact)
