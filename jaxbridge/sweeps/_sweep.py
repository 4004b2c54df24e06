"""`sweep`: plans the passages, solves the chunks (or loads them from the resume store), puts
them back on the sweep's axes and reports failed passages; `daf_curve` is a sweep reduced to
DAF against speed in one call. How a sweep works is described in the package docstring."""

import dataclasses
import warnings
from pathlib import Path

import jax
import numpy as np

from .._progress import Progress
from .._solve import SolverSettings, build_system
from . import _store
from ._chunk import chunk_spec, solve_chunk
from ._plan import (
    chunks_for_process,
    cpu_chunk_cap,
    device_memory_budget,
    device_mesh,
    plan_sweep,
)
from ._result import SweepResult, assemble, result_dims


class SweepWarning(UserWarning):
    """Some passages of a sweep failed (their measures are NaN, `success` is False)."""


class SweepError(RuntimeError):
    """Raised with `on_failure="raise"` when passages failed."""


def sweep(bridge, vehicles, *, speeds, road_class: str | None = None, road_keys=None, seed=0,
          road_options: dict | None = None, starts=None, tmd_designs=None, tmds=(), road=None,
          contact=None, settings: SolverSettings | None = None, t_end_factor=1.0,
          free_vibration=1.0, points=None, histories: bool = False, memory_budget=None,
          chunk_size=None, max_chunk_per_device="auto", devices=None, directory=None,
          overwrite: bool = False,
          progress=None, callback=None, on_failure: str = "warn", process_index=None,
          process_count=None, max_vehicles=None, max_tmds=None) -> SweepResult | None:
    """Solves every passage of speeds x road samples x start offsets x TMD designs.

    **Arguments:**
    - `bridge`, `vehicles`, `road`, `contact`, `max_vehicles`: as `simulate`; `vehicles` is the
      template fleet (every vehicle drives at the swept speed).
    - `speeds`: [m/s] (S,), > 0.
    - `road_class`: ISO 8608 class "A"-"H" for random roughness (None: the template road only).
    - `road_keys`: a number of road samples (`road_sample_keys(n, seed)`: sample k of a seed is
      the same road as in a scenario run or a design problem), an array of `jax.random.key`s,
      or raw uint32 key data (R, 2). Default: one sample.
    - `road_options`: passed to `HarmonicRoad.iso8608` (`n_harmonics`, `n_min`, `n_max`,
      `psd_n0`).
    - `starts`: fleet shifts (N_start,) or per-vehicle starts (N_start, V) [m] (None: as
      placed).
    - `tmd_designs`: a list of designs, each a list of `TMD`s (an empty list: no TMD), padded to
      `max_tmds` (default the largest design); or a `TMDSet` with (N_design, K) leaves. None:
      the fixed `tmds` (one design).
    - `settings`: `SolverSettings` (default RK4 with `n_save=501`; sweeps solve with
      `throw=False`).
    - `t_end_factor`, `free_vibration` [s]: t_end = factor x exit time + free vibration.
    - `points`: measuring points, x (P,) or (x, y) (P, 2) [m] (default mid-span).
    - `histories`: also keep deflection and acceleration histories at the points.
    - `memory_budget`: [bytes] for one chunk; or give `chunk_size`. Default: on accelerators
      half of the devices' free memory (`device_memory_budget`), on CPU 512 MiB.
    - `max_chunk_per_device`: a cap on passages per device in a chunk ("auto": on CPU
      `cpu_chunk_cap`, 8 to 64, where larger vmapped batches are no faster per passage while
      short and long passages mixed in one chunk waste steps; none on GPU/TPU, where large
      batches pay; None: no cap).
    - `devices`: devices to shard each chunk over (default `jax.local_devices()`).
    - `directory`: where finished chunks are kept (resumable); None keeps them in memory.
    - `overwrite`: replace another sweep found in `directory`.
    - `progress`: show progress on stderr (None: in a terminal or a notebook only).
    - `callback`: `callback(index, n_chunks, chunk)` after each chunk is solved and saved
      (`chunk` a dict of per-passage arrays); an exception from it interrupts the sweep (what
      is saved stays saved).
    - `on_failure`: "warn" (default), "raise" (`SweepError`) or "ignore" when passages failed.
    - `process_index`, `process_count`: this process's share of the chunks (default from
      `jax.process_index()` / `jax.process_count()`, i.e. after `jax.distributed.initialize()`);
      with several processes `directory` is required.

    **Returns:** a `SweepResult` (axes speed, sample, start, design), or None in a process of a
    multi-process sweep whose other chunks are not on disk yet.

    **Raises:** `ValueError` for bad input, a fixed step outside the solver's stability
    region or a directory holding another sweep; `OutputSetBusy` when another sweep holds
    `directory` (it is locked while this one runs); `SweepError` with `on_failure="raise"`;
    whatever `callback` raises.
    """
    if on_failure not in ("warn", "raise", "ignore"):
        raise ValueError(f"on_failure must be 'warn', 'raise' or 'ignore', got {on_failure!r}")
    if settings is None:
        settings = SolverSettings(solver="rk4", n_save=501)
    speeds_arr = np.atleast_1d(np.asarray(speeds, float))
    first = float(speeds_arr[0]) if speeds_arr.size and speeds_arr[0] > 0 else 1.0
    template_tmds = tmds if tmd_designs is None else ()
    template = build_system(bridge, vehicles, first, template_tmds, road, contact,
                            max_vehicles, max_tmds)
    settings = settings.for_bridge(template.bridge)
    mesh = device_mesh(devices)
    n_devices = mesh.devices.size
    if process_index is None:
        process_index = jax.process_index()
    if process_count is None:
        process_count = jax.process_count()
    if process_count > 1 and directory is None:
        raise ValueError("a multi-process sweep needs a shared directory=...")
    if memory_budget is None:
        memory_budget = device_memory_budget(mesh.devices.flat)
    if max_chunk_per_device == "auto":
        max_chunk_per_device = (cpu_chunk_cap(template) if mesh.devices.flat[0].platform == "cpu"
                                else None)
    plan = plan_sweep(template, speeds=speeds_arr, settings=settings, road_class=road_class,
                      road_keys=road_keys, seed=seed, road_options=road_options, starts=starts,
                      tmd_designs=tmd_designs, max_tmds=max_tmds, t_end_factor=t_end_factor,
                      free_vibration=free_vibration, points=points,
                      memory_budget=memory_budget, chunk_size=chunk_size, n_devices=n_devices,
                      histories=histories, max_chunk_per_device=max_chunk_per_device)
    chunks_for_process(plan.n_chunks, process_index, process_count)  # checks them now
    spec = chunk_spec(settings, plan, has_designs=tmd_designs is not None,
                      histories=histories)
    dims = result_dims(histories)

    folder = None if directory is None else Path(directory)
    if folder is not None:
        # One sweep at a time in a directory: a second one is refused now, not mixed in.
        store_lock = _store.lock_directory(folder, shared=process_count > 1)
        try:
            fingerprint = _store.fingerprint(template, plan, spec)
            resumed_size = _store.prepare_directory(folder, fingerprint, overwrite)
            if resumed_size is not None and resumed_size != plan.chunk_size:
                if resumed_size % n_devices:
                    raise ValueError(
                        f"{folder} was swept in chunks of {resumed_size}, not a multiple of the "
                        f"{n_devices} devices now in use: resume with as many devices as before"
                    )
                plan = dataclasses.replace(plan, chunk_size=resumed_size)
            if resumed_size is None or not (folder / "coords.npz").exists():
                _store.write_manifest(folder, fingerprint, plan, dims)
        except BaseException:
            store_lock.release()
            raise

    mine = set(chunks_for_process(plan.n_chunks, process_index, process_count))
    chunks: list[dict | None] = [None] * plan.n_chunks
    n_computed = n_loaded = 0
    names = [*dims, "passage_index"]
    with (_store.held(store_lock if folder is not None else None),
          Progress(len(mine), "sweep", enabled=progress, unit="passages") as bar):
        for i in range(plan.n_chunks):
            rows = plan.chunk_passages(i).shape[0]
            path = None if folder is None else _store.chunk_path(folder, i)
            if path is not None and path.exists():
                chunks[i] = _store.read_chunk(path, names, rows, fingerprint)
                if chunks[i] is not None:
                    n_loaded += 1
                    if i in mine:
                        bar.step(f"chunk {i} loaded")
                    continue
            if i not in mine:
                continue
            bar.start(f"chunk {i}: {rows} passages")
            chunk = solve_chunk(template, plan, i, spec, mesh)
            if path is not None:
                _store.write_chunk(path, chunk, fingerprint)
            chunks[i] = chunk
            n_computed += 1
            bar.step(f"chunk {i} solved", count=rows)
            if callback is not None:
                callback(i, plan.n_chunks, chunk)
    if any(c is None for c in chunks):
        return None
    result = assemble(plan.shape, plan.coords, dims, chunks, n_computed, n_loaded)
    _report_failures(result, on_failure)
    return result


def _report_failures(result: SweepResult, on_failure: str):
    failed = result.failures()
    if not failed or on_failure == "ignore":
        return
    shown = "; ".join(
        f"speed {f['speed_m_s']:g} m/s (indices speed={f['speed']}, sample={f['sample']}, "
        f"start={f['start']}, design={f['design']}): {f['reason']}" for f in failed[:5]
    )
    more = f" and {len(failed) - 5} more" if len(failed) > 5 else ""
    message = (
        f"{len(failed)} of {result.n_passages} passages failed: {shown}{more}. Their measures "
        "are NaN; see SweepResult.failures()."
    )
    if on_failure == "raise":
        raise SweepError(message)
    warnings.warn(message, SweepWarning, stacklevel=3)


def daf_curve(bridge, vehicles, speeds, *, point: int = 0, design: int = 0,
              reduce: str = "mean", **sweep_options):
    """DAF against speed in one call: `sweep(...)` then `SweepResult.daf_curve`.

    **Returns:** `(speeds, daf)`, NumPy arrays (S,)."""
    if reduce not in ("mean", "max", "none"):
        raise ValueError(f"reduce must be 'mean', 'max' or 'none', got {reduce!r}")
    result = sweep(bridge, vehicles, speeds=speeds, **sweep_options)
    return result.daf_curve(point=point, design=design, reduce=reduce)
