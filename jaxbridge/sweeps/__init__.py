"""Sweeps: many passages (speeds x road samples x start offsets x TMD designs) by one compiled,
vmapped function, chunked to a memory budget, sharded over every local JAX device, resumable
from disk.

```python
import numpy as np
import jaxbridge as jb

res = jb.sweep(beam, [car], speeds=np.linspace(10, 40, 256), road_class="B", road_keys=8,
               tmd_designs=[[], [tmd]], settings=jb.SolverSettings("rk4", n_save=501),
               directory="sweep-out")          # resumable: rerun the same call after a crash
res.daf.shape            # (256, 8, 1, 2, 1): speed, sample, start, design, then point
res.success.all()        # every passage solved (failures are warned about, measures NaN)
speeds, daf = res.daf_curve(design=1)          # mean over road samples, per speed
res.to_csv("sweep.csv"); res.to_npz("sweep.npz")
same = jb.sweeps.load_sweep("sweep-out")       # the finished sweep, from its directory
```

**How a passage is set up.** Each passage is a `jb.Sample` of the template system (what
`jb.build_system` makes of the bridge, the template fleet, road and contact) solved by
`jb.solve_passage` and measured by `jb.measures`, as a single passage is. Every vehicle of the
template fleet drives at the swept speed (a placement's own speed is replaced). `starts` of
shape (n_start,) shifts the whole fleet (added to each placement's start); of shape
(n_start, n_vehicles) it sets each vehicle's start. Road sample k is sample k
of `jb.road_samples(road_class, jb.road_sample_keys(n, seed))`, added to the template `road`
(e.g. a `FaultingStep`): the same seed gives the same roads at every speed, and the same roads
as a scenario run or a design problem. A design is a list of TMDs (padded to the largest
design; an empty list is the bridge without TMD).

**Time grid.** Each passage ends at $t_{end} = $ `t_end_factor` $\\times$ (time until the last
contact leaves the span, `jb.exit_time`) $+$ `free_vibration`, and saves `settings.n_save`
equally spaced times over $[0, t_{end}]$: every passage has the same shape, and results align
by load position. With fixed steps and `settings.n_steps=None` each passage takes
`settings.fixed_steps` over its own duration (as `jb.simulate`): `steps_per_period` steps per
period of `settings.step_frequency` (RK4: the highest dynamic mode; ETDRK4: the vehicles, the
TMDs of every design and the passing rate at that passage's speed). The vmapped loop runs to
the largest count in a chunk.

**One compilation.** Chunks are solved inside `jax.vmap` (over the chunk) inside
`jax.shard_map` (over a 1-D `Mesh` of the local devices), inside one `eqx.filter_jit`. Speeds,
starts, road samples, TMD parameters and every value of the bridge and fleet are traced
arrays: changing them never recompiles. What does recompile: the chunk size, the capacities
(modes, vehicles, DOFs, contacts, TMDs), `settings`, the number of points, whether road
samples and TMD designs are swept, the roads' number of harmonics, `histories`, and the device
count.

**Memory.** The chunk size comes from `memory_budget` [bytes] over `passage_bytes(...)`, an
estimate of what one passage holds while it is solved (its saved histories and their
post-processing, twice for XLA temporaries), rounded down to a multiple of the device count; the
last chunk is padded (repeating its last passage) to the same size, so it reuses the
compilation. Memory therefore stays bounded for any number of passages. Passages are solved
longest first (by step count): a vmapped loop runs every member of a chunk to the longest
one's step count, so similar passages share a chunk; on CPU a chunk holds at most
`cpu_chunk_cap` (8 to 64) passages per device (larger batches are no faster there per
passage). On an accelerator the budget is half of the devices' free memory
(`device_memory_budget`, from their `memory_stats()`) and there is no cap: a GPU's throughput
grows with the batch.

**Several devices.** The chunk is split over `jax.local_devices()` with a `NamedSharding` over a
1-D mesh (`device_mesh`); each device runs its own vmapped loop (no communication). On CPU,
several host devices come from `XLA_FLAGS=--xla_force_host_platform_device_count=N`, set
before JAX is imported.

**Several machines.** Call `jax.distributed.initialize()` in every process, then the same
`jb.sweep(..., directory=shared_dir)`: process `jax.process_index()` of `jax.process_count()`
solves the chunks `chunks_for_process(n_chunks, index, count)` (every count-th chunk) on its
local devices and writes them to the shared directory. The call returns the full result in the
process that finds every chunk on disk and `None` in the others; after a barrier
(`jax.experimental.multihost_utils.sync_global_devices("sweep")`) any process can
`load_sweep(shared_dir)`.

**Resuming.** With `directory`, each finished chunk is written atomically as
`chunk_NNNNN.npz` beside `manifest.json` (a fingerprint of every input) and `coords.npz`. A
sweep interrupted at any point (an exception, Ctrl-C, a killed job) resumes when called again
with the same inputs: chunks on disk are loaded, not recomputed. Each chunk carries its sweep's
fingerprint and only matching chunks are loaded; a directory holding another sweep is refused
(`overwrite=True` deletes its chunks). The directory is locked while a sweep runs (the
processes of one multi-process sweep share the lock): a second sweep into it is refused at
once (`OutputSetBusy`, naming the holder).

**Failures.** A fixed step outside the solver's stability region for any passage (or any
design's TMDs) is refused while planning. Sweeps solve with `throw=False`: a passage that is
not finite, runs out of Tsit5's `max_steps`, or diverges beyond the physical bound
(`Result.status`, `docs/numerics.md`) gets `success=False`, its `status` and NaN measures,
and the sweep warns naming the passages and why (`on_failure="warn"`, a `SweepWarning`),
raises (`"raise"`, a `SweepError`) or stays silent (`"ignore"`); `SweepResult.failures()`
lists them with their reasons.

The modules, one concept each: `_plan` (the passages' inputs, their order, chunk sizing and the
device mesh), `_chunk` (the compiled, sharded, vmapped chunk), `_result` (`SweepResult` and its
files), `_store` (the resume store and `load_sweep`), `_sweep` (`sweep`, `daf_curve`, failure
reports).
"""

from ._plan import SweepPlan as SweepPlan
from ._plan import chunk_size_for as chunk_size_for
from ._plan import chunks_for_process as chunks_for_process
from ._plan import cpu_chunk_cap as cpu_chunk_cap
from ._plan import device_memory_budget as device_memory_budget
from ._plan import device_mesh as device_mesh
from ._plan import passage_bytes as passage_bytes
from ._plan import plan_sweep as plan_sweep
from ._result import SweepResult as SweepResult
from ._store import load_sweep as load_sweep
from ._sweep import SweepError as SweepError
from ._sweep import SweepWarning as SweepWarning
from ._sweep import daf_curve as daf_curve
from ._sweep import sweep as sweep
