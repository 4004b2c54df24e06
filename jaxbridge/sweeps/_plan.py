"""The plan of a sweep: every passage's inputs as concrete NumPy arrays, their solving order and
the chunk size, worked out before anything is solved.

A sweep is the product of four axes (`AXES`): speeds, road samples, start offsets and TMD
designs. `plan_sweep` flattens it into per-passage arrays (speeds and starts per fleet slot,
the road sample, the design's TMDs, the end time and the fixed-step count), orders the passages
longest first, and sizes the chunks from a memory budget (`passage_bytes`, `chunk_size_for`,
`cpu_chunk_cap`). `chunks_for_process` deals the chunks to processes and `device_mesh` is the
mesh each chunk is sharded over.
"""

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh

from .. import _checks, _divergence
from .._fixed_step import interval_bound
from .._passage import (
    Sample,
    passage_end,
    passage_system,
    points_array,
    road_sample_keys,
    road_samples,
)
from .._road import HarmonicRoad
from .._solve import FINE_PER_SAVE, OWN_LOOPS, SolverSettings, step_budget
from .._system import CoupledSystem
from .._tmd import TMD, TMDSet

AXES = ("speed", "sample", "start", "design")
DEFAULT_MEMORY_BUDGET = 512 * 2**20
TMD_FIELDS = ("mass", "frequency", "damping_ratio", "x", "y", "mask")


# ---------------------------------------------------------------------------------------------
# Chunk sizing and slicing
# ---------------------------------------------------------------------------------------------


def passage_bytes(system: CoupledSystem, settings: SolverSettings, n_points: int = 1,
                  histories: bool = False, n_steps: int = 0) -> int:
    """Estimated bytes one passage holds while it is solved in a vmapped chunk.

    Counts the float64 arrays of one `Result` at `settings.n_save` times (state and its
    derivatives, the quasi-static response, contact positions and forces), its fine record
    (modal coordinates and accelerations at every one of up to `n_steps` steps, padded to the
    static bound, and the point histories on it), the point histories the measures are computed
    from, and the kept outputs; doubled for XLA temporaries. The solver's own state (a few
    copies of the state vector, and the jump times) is negligible.
    """
    m = system.bridge.n_modes
    v, a = system.fleet.static_load.shape
    d = system.fleet.mass_inverse.shape[1]
    k = system.tmds.n_tmds
    t = settings.n_save
    # State and derivatives, contacts, points, and the mode shapes and slopes at the contacts.
    per_time = 4 * m + 3 * v * d + 4 * k + 3 * v * a + 4 * n_points + 2 * v * a * m
    kept = 4 * n_points + k + v * a + 4 + (2 * t * n_points if histories else 0)
    intervals = t - 1
    if settings.solver in ("rk4", "etdrk4"):
        fine = intervals * interval_bound(math.ceil(max(int(n_steps), 1) / intervals)) + 1
    else:  # diffrax's fine grid (Tsit5 without a count: FINE_PER_SAVE per save interval)
        fine = step_budget(max(int(n_steps), FINE_PER_SAVE * intervals)) + 1
    per_fine = 2 * m + 3 + 2 * n_points
    return int(8 * (2 * (t * per_time + fine * per_fine + kept)
                    + 64 * (2 * m + 2 * v * d + 2 * k)))


def cpu_chunk_cap(system: CoupledSystem, cache_bytes: int = 1 << 20) -> int:
    """Passages per device in a CPU chunk: the largest power of two, 8 to 64, whose step
    working sets (the known motion at three stage times, a dozen copies of the state) fit in
    `cache_bytes`. On CPU larger vmapped batches are no faster per passage, while short and
    long passages mixed in one chunk waste steps (measurements in benchmarks/README.md)."""
    m = system.bridge.n_modes
    v, a = system.fleet.static_load.shape
    state = 2 * (m + v * system.fleet.mass_inverse.shape[1] + system.tmds.n_tmds)
    per_passage = 8 * (3 * v * a * (2 * m + 3) + 12 * state)
    cap = max(1, cache_bytes // per_passage)
    return int(min(64, max(8, 1 << int(math.floor(math.log2(cap))))))


DEVICE_MEMORY_FRACTION = 0.5
"""The share of an accelerator's free memory a sweep's chunk may fill by default (the rest is
XLA's workspace and the compiled program)."""


def device_memory_budget(devices, fraction=DEVICE_MEMORY_FRACTION, stats=None) -> int | None:
    """[bytes] a chunk's memory budget from the devices' free memory: `fraction` of the least
    free memory of any device (its `memory_stats()`: `bytes_limit - bytes_in_use`), times the
    number of devices (a chunk is split evenly over them). None when a device reports no memory
    (CPU devices: the host's memory is shared, and `DEFAULT_MEMORY_BUDGET` applies). `stats`
    may give the devices' memory statistics instead of asking them."""
    devices = list(devices)
    stats = [d.memory_stats() for d in devices] if stats is None else list(stats)
    if not stats or any(not s or "bytes_limit" not in s for s in stats):
        return None
    free = min(int(s["bytes_limit"]) - int(s.get("bytes_in_use", 0)) for s in stats)
    return max(int(fraction * free), 1) * len(stats)


def chunk_size_for(memory_budget, bytes_per_passage: int, n_devices: int = 1,
                   n_passages: int | None = None) -> int:
    """Passages per chunk: as many as `memory_budget` [bytes] holds, rounded down to a multiple
    of `n_devices` (at least one per device). With `n_passages`, no more than a power of two of
    passages per device that covers them (small sweeps need no huge padded chunk, and sizes stay
    few so that compilations are shared)."""
    memory_budget = _checks.number("memory_budget", memory_budget)
    bytes_per_passage = _checks.whole_number("bytes_per_passage", bytes_per_passage)
    n_devices = _checks.whole_number("n_devices", n_devices)
    n_passages = _checks.whole_number("n_passages", n_passages, low=0, allow_none=True)
    per_device = max(1, int(memory_budget) // (bytes_per_passage * n_devices))
    if n_passages is not None:
        need = max(1, math.ceil(n_passages / n_devices))
        per_device = min(per_device, 1 << math.ceil(math.log2(need)))
    return per_device * n_devices


def chunks_for_process(n_chunks: int, process_index: int, process_count: int) -> range:
    """The chunks process `process_index` of `process_count` solves: every `process_count`-th,
    starting at its index (interleaved, so that slow and fast passages spread evenly). The
    ranges of all processes partition `range(n_chunks)`."""
    n_chunks = _checks.whole_number("n_chunks", n_chunks, low=0)
    process_count = _checks.whole_number("process_count", process_count)
    process_index = _checks.whole_number("process_index", process_index, low=0)
    if process_index >= process_count:
        raise ValueError(
            f"need 0 <= process_index < process_count, got {process_index}, {process_count}"
        )
    return range(process_index, n_chunks, process_count)


def device_mesh(devices=None) -> Mesh:
    """A 1-D mesh (axis "batch") over `devices` (default: this process's local devices)."""
    devices = jax.local_devices() if devices is None else list(devices)
    return Mesh(np.asarray(devices), ("batch",))


# ---------------------------------------------------------------------------------------------
# The plan
# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class SweepPlan:
    """Every passage's inputs, flattened in C order over `shape` (axes `AXES`).

    - `coords`: coordinate values per axis (`speed` (S,), `sample_key` (R, 2) uint32 key data,
      `start` (N_start, V) absolute starts [m] of the active vehicles, design TMD arrays
      `design_mass`, `design_frequency`, `design_damping_ratio`, `design_x`, `design_y`,
      `design_mask` (N_design, K)), and `point` (P, 2) (x, y) [m].
    - `params`: per passage (N, ...): `speed` and `start` per fleet slot (N, V_capacity),
      `t_end`, `n_steps`, `sample` (the road sample's index) and the design TMD arrays
      `tmd_mass`, ... (N, K).
    - `roughness`: the R road samples (a `HarmonicRoad` whose leaves lead with the sample
      axis), or None without `road_class`.
    - `order`: the passages (flat indices) in the order they are solved: longest first (by
      fixed-step count, or by t_end for Tsit5; stable), so that each chunk (and each device's
      block of it) holds passages of similar length: a vmapped loop runs every member to the
      longest one's step count.
    """

    shape: tuple[int, ...]
    coords: dict
    params: dict
    chunk_size: int
    passage_bytes: int
    n_devices: int
    order: np.ndarray
    roughness: HarmonicRoad | None = None

    @property
    def n_passages(self) -> int:
        return math.prod(self.shape)

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.n_passages / self.chunk_size)

    def chunk_passages(self, index: int) -> np.ndarray:
        """Flat indices of the passages in chunk `index` (without padding)."""
        lo = index * self.chunk_size
        return self.order[lo: min(lo + self.chunk_size, self.n_passages)]

    def chunk_params(self, index: int) -> dict:
        """The inputs of chunk `index`, padded to `chunk_size` by repeating its last passage."""
        idx = self.chunk_passages(index)
        idx = idx[np.minimum(np.arange(self.chunk_size), idx.shape[0] - 1)]
        return {k: v[idx] for k, v in self.params.items()}


def _key_data(road_keys, road_class, seed) -> np.ndarray:
    """(R, 2) uint32 key data of the road samples; one zero key without `road_class`."""
    if road_keys is None:
        road_keys = 1 if road_class is not None else None
    if road_keys is None:
        return np.zeros((1, 2), np.uint32)
    if road_class is None:
        raise ValueError("road_keys needs road_class (an ISO 8608 class 'A'-'H')")
    if isinstance(road_keys, int | np.integer):
        n = _checks.whole_number("road_keys", road_keys)
        return np.asarray(jax.random.key_data(road_sample_keys(n, seed)), np.uint32)
    if isinstance(road_keys, jax.Array) and jax.dtypes.issubdtype(road_keys.dtype,
                                                                  jax.dtypes.prng_key):
        data = np.asarray(jax.random.key_data(road_keys))
    else:
        data = np.asarray(road_keys)
    if data.ndim == 1 and data.shape[0] == 2:
        data = data[None]
    if data.ndim != 2 or data.shape[1] != 2 or not np.issubdtype(data.dtype, np.integer):
        raise ValueError(
            "road_keys must be a number of samples, an array of jax.random.key's, or raw "
            f"uint32 key data of shape (n, 2); got shape {data.shape}, dtype {data.dtype}"
        )
    return data.astype(np.uint32)


def _designs(tmd_designs, max_tmds) -> TMDSet:
    """Stacks designs (lists of TMDs, or a TMDSet with a leading design axis) into a TMDSet
    with (n_design, K) NumPy leaves."""
    if isinstance(tmd_designs, TMDSet):
        if tmd_designs.mass.ndim != 2:
            raise ValueError("a TMDSet of designs needs leaves of shape (n_design, n_tmds)")
        return jax.tree.map(np.asarray, tmd_designs)
    designs = [list(d) if isinstance(d, list | tuple) else [d] for d in tmd_designs]
    if not designs:
        raise ValueError("tmd_designs must hold at least one design (a list of TMDs)")
    for i, d in enumerate(designs):
        for t in d:
            if not isinstance(t, TMD):
                raise ValueError(f"tmd_designs[{i}] must be a list of jaxbridge.TMD, got "
                                 f"{type(t).__name__}")
    k = max(len(d) for d in designs) if max_tmds is None else max_tmds
    sets = [TMDSet.from_tmds(d, k) for d in designs]
    return jax.tree.map(lambda *x: np.stack([np.asarray(a) for a in x]), *sets)


def _starts(fleet, starts) -> np.ndarray:
    """(N_start, V) absolute starts [m] of the active vehicles."""
    active = np.asarray(fleet.vehicle_mask)
    n_active = int(active.sum())
    base = np.asarray(fleet.start, float)[active]
    if starts is None:
        return base[None]
    s = np.asarray(starts, float)
    if s.ndim == 1:
        out = base[None] + s[:, None]
    elif s.ndim == 2 and s.shape[1] == n_active:
        out = s
    else:
        raise ValueError(
            f"starts must be shifts (n_start,) or starts per vehicle (n_start, {n_active}) "
            f"[m], got shape {s.shape}"
        )
    if not np.all(np.isfinite(out)) or out.shape[0] < 1:
        raise ValueError("starts must be finite and hold at least one entry")
    return out


def _end_times(template: CoupledSystem, speed, start, t_end_factor, free_vibration):
    """(N,) end times [s] of the passages with per-slot speeds and starts (N, V): the passage
    layer's `passage_end`, vmapped."""
    # The factors as arrays: traced, so that new values do not recompile.
    return np.asarray(_vmapped_end_times(template, speed, start, jnp.asarray(t_end_factor, float),
                                         jnp.asarray(free_vibration, float)), float)


@eqx.filter_jit
def _vmapped_end_times(template, speed, start, t_end_factor, free_vibration):
    # Compiled: op by op, each operation's first call compiles on its own (seconds in all).
    def end(sample):
        return passage_end(passage_system(template, sample), free_vibration, t_end_factor)[1]

    return jax.vmap(end)(Sample(speed=speed, start=start))


def plan_sweep(template: CoupledSystem, *, speeds, settings: SolverSettings, road_class=None,
               road_keys=None, seed=0, road_options: dict | None = None, starts=None,
               tmd_designs=None, max_tmds=None, t_end_factor=1.0, free_vibration=1.0,
               points=None, memory_budget=None, chunk_size=None, n_devices=1,
               histories=False, max_chunk_per_device=None) -> SweepPlan:
    """The concrete inputs of every passage and the chunk size (no solving); see `sweep`."""
    speeds = np.atleast_1d(np.asarray(speeds, float))
    if speeds.ndim != 1 or speeds.size == 0 or not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ValueError(f"speeds must be a 1-D array of finite speeds > 0 [m/s], got "
                         f"{speeds!r}")
    _divergence.check_speeds("speeds", speeds)
    n_devices = _checks.whole_number("n_devices", n_devices)
    max_chunk_per_device = _checks.whole_number("max_chunk_per_device", max_chunk_per_device,
                                                allow_none=True)
    fleet = template.fleet
    active = np.asarray(fleet.vehicle_mask)
    start_c = _starts(fleet, starts)
    keys = _key_data(road_keys, road_class, seed)
    roughness = None
    if road_class is not None:
        roughness = jax.tree.map(np.asarray,
                                 road_samples(road_class, keys, **dict(road_options or {})))
    if tmd_designs is None:
        designs = jax.tree.map(lambda x: np.asarray(x)[None], template.tmds)
    else:
        designs = _designs(tmd_designs, max_tmds)
    for name in ("mass", "frequency"):
        value = np.asarray(getattr(designs, name))[np.asarray(designs.mask)]
        if not np.all(np.isfinite(value) & (value > 0)):
            raise ValueError(f"TMD {name} must be > 0 in every design, got {value.tolist()}")
    pts = points_array(points, template.bridge)
    shape = (speeds.shape[0], keys.shape[0], start_c.shape[0], designs.mass.shape[0])
    n = math.prod(shape)
    i_speed, i_sample, i_start, i_design = (a.ravel() for a in np.indices(shape))

    base_start = np.asarray(fleet.start, float)
    speed = np.where(active[None], speeds[i_speed][:, None], np.asarray(fleet.speed)[None])
    start = np.broadcast_to(base_start, (n, base_start.shape[0])).copy()
    start[:, active] = start_c[i_start]
    t_end = _end_times(template, speed, start, t_end_factor, free_vibration)
    if not np.all(np.isfinite(t_end) & (t_end > 0)):
        raise ValueError("t_end = t_end_factor * crossing time + free_vibration must be finite "
                         "and > 0 for every passage (a vehicle that stops on the span never "
                         "crosses it: sweep it with vehicles that leave the span)")
    params = {"speed": speed, "start": start, "t_end": t_end, "sample": i_sample}
    if settings.fixed_step:
        tmd_frequency = np.asarray(designs.frequency)[np.asarray(designs.mask)]
        n_steps = settings.fixed_steps(template, t_end, speed=np.max(speed, axis=1),
                                       tmd_frequency=tmd_frequency)
        budget = step_budget(settings.max_steps)
        if np.max(n_steps) >= budget:
            raise ValueError(
                f"a passage needs {int(np.max(n_steps))} {settings.solver} steps, over the "
                f"traced step budget {budget}: raise SolverSettings(max_steps=...)"
            )
        # Every design's TMDs, side by side, against the stability region of the steps.
        every_design = jax.tree.map(lambda a: np.asarray(a).reshape(-1), designs)
        intervals = settings.n_save - 1
        own = settings.solver in OWN_LOOPS
        _divergence.check_step(
            passage_system(template, Sample(tmds=every_design)), settings.solver, t_end,
            np.ceil(n_steps / intervals) * intervals if own else n_steps,
            granularity=intervals if own else 1, n_dynamic=settings.dynamic_modes,
            tmd_names=lambda i: f"design {i // designs.mass.shape[1]}'s TMD "
                                f"{i % designs.mass.shape[1] + 1}")
    else:
        n_steps = np.zeros(n)
    params["n_steps"] = n_steps
    for name in TMD_FIELDS:
        params[f"tmd_{name}"] = np.asarray(getattr(designs, name))[i_design]
    coords = {"speed": speeds, "sample_key": keys, "start": start_c, "point": pts}
    for name in TMD_FIELDS:
        coords[f"design_{name}"] = np.asarray(getattr(designs, name))
    per = passage_bytes(template, settings, pts.shape[0], histories,
                        n_steps=int(np.max(n_steps)))
    if chunk_size is None:
        chunk_size = chunk_size_for(memory_budget or DEFAULT_MEMORY_BUDGET, per, n_devices, n)
        if max_chunk_per_device is not None:
            chunk_size = min(chunk_size, max_chunk_per_device * n_devices)
    elif (_checks.whole_number("chunk_size", chunk_size) % n_devices):
        raise ValueError(f"chunk_size must be a positive multiple of the device count "
                         f"({n_devices}), got {chunk_size}")
    cost = n_steps if settings.fixed_step else t_end
    order = np.argsort(-cost, kind="stable")
    return SweepPlan(shape=shape, coords=coords, params=params, chunk_size=int(chunk_size),
                     passage_bytes=per, n_devices=n_devices, order=order, roughness=roughness)
