"""The compiled chunk of a sweep: a batch of passages solved by the passage layer inside
`jax.vmap` (over the chunk), inside `jax.shard_map` (over a 1-D mesh of devices), inside one
`eqx.filter_jit`.

Each passage is a `_passage.Sample` (speed, starts, road sample, TMDs) of the template system,
solved by `_passage.solve_passage` and measured by `_passage.measures`; only the static `_Spec`,
the array shapes and the mesh are compiled in, so new values never recompile.
"""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from .. import _tracing
from .._passage import Sample, measures, solve_passage
from .._solve import OWN_LOOPS, SolverSettings, step_budget
from .._tmd import TMDSet
from ._plan import TMD_FIELDS, SweepPlan
from ._result import DIAGNOSTICS, INPUTS, MEASURES


@dataclasses.dataclass(frozen=True)
class _Spec:
    """What is static in the compiled chunk function (changing it recompiles)."""

    settings: SolverSettings
    has_designs: bool
    histories: bool
    max_n_steps: int | None = None  # static bound of the fixed-step counts


def chunk_spec(settings: SolverSettings, plan: SweepPlan, has_designs: bool,
               histories: bool) -> _Spec:
    """The static part of a sweep's chunks: the settings (forward mode for jaxbridge's own
    loops, which lets each passage of a batch take its own step count; a sweep is not
    differentiated) and the static bound of the plan's fixed-step counts."""
    if settings.solver in OWN_LOOPS:
        settings = dataclasses.replace(settings, adjoint="forward")
    max_n_steps = None
    if settings.fixed_step:
        most = int(np.max(plan.params["n_steps"]))
        # jaxbridge's loops bound the steps per save interval (`interval_bound`, which already
        # groups nearby counts): a power-of-two budget over the whole passage would double the
        # bound, and the known motion evaluated ahead, at one or two steps per interval.
        max_n_steps = most if settings.solver in OWN_LOOPS else step_budget(most)
    return _Spec(settings=settings, has_designs=has_designs, histories=histories,
                 max_n_steps=max_n_steps)


def _one_passage(template, sample: Sample, t_end, n_steps, points, spec: _Spec) -> dict:
    """The kept measures (and histories) of one passage; NaN measures where it failed."""
    passage = solve_passage(template, sample, spec.settings, t_end=t_end, n_steps=n_steps,
                            max_n_steps=spec.max_n_steps, throw=False)
    result = passage.result
    with jax.named_scope("measures"):
        every = measures(result, passage.t_exit, points)
    success = every["success"]
    out = {k: every[k] for k in MEASURES if k not in DIAGNOSTICS}
    if spec.histories:
        out["deflection"] = result.deflection(points[:, 0], points[:, 1])
        out["acceleration"] = result.acceleration(points[:, 0], points[:, 1])
    out = {k: jnp.where(success, v, jnp.nan) for k, v in out.items()}
    out["num_steps"] = jnp.asarray(every["num_steps"], jnp.int64)
    out["success"] = success
    out["status"] = jnp.asarray(every["status"], jnp.int64)
    out["response_ratio"] = every["response_ratio"]
    return out


@eqx.filter_jit
def _run_chunk(template, samples: Sample, t_end, n_steps, points, spec: _Spec, mesh: Mesh):
    _tracing.traced("sweep")
    dynamic, static = eqx.partition(template, eqx.is_array)

    def local(dynamic, samples, t_end, n_steps, points):
        system = eqx.combine(dynamic, static)
        return jax.vmap(lambda s, te, ns: _one_passage(system, s, te, ns, points, spec))(
            samples, t_end, n_steps)

    batch = P("batch")
    sharded = jax.shard_map(local, mesh=mesh, in_specs=(P(), batch, batch, batch, P()),
                            out_specs=batch, check_vma=False)
    return sharded(dynamic, samples, t_end, n_steps, points)


def chunk_samples(plan: SweepPlan, params: dict, has_designs: bool) -> Sample:
    """The batched `Sample` of a chunk's parameters: speeds and starts per slot, the road
    samples picked from the plan's, and the design TMDs (None where the template's apply)."""
    roughness = None
    if plan.roughness is not None:
        roughness = jax.tree.map(lambda a: a[params["sample"]], plan.roughness)
    tmds = None
    if has_designs:
        tmds = TMDSet(**{name: params[f"tmd_{name}"] for name in TMD_FIELDS})
    return Sample(speed=params["speed"], start=params["start"], roughness=roughness, tmds=tmds)


def solve_chunk(template, plan: SweepPlan, index: int, spec: _Spec, mesh: Mesh) -> dict:
    """Solves chunk `index` of `plan` (padded to the chunk size; the padding is dropped):
    per-passage NumPy arrays of the measures, the inputs `INPUTS` and `passage_index`."""
    params = plan.chunk_params(index)
    samples = chunk_samples(plan, params, spec.has_designs)
    n_steps = params["n_steps"] if spec.settings.fixed_step else None
    sharding = NamedSharding(mesh, P("batch"))
    samples, t_end, n_steps = jax.device_put((samples, params["t_end"], n_steps), sharding)
    out = jax.device_get(_run_chunk(template, samples, t_end, n_steps,
                                    jnp.asarray(plan.coords["point"]), spec, mesh))
    idx = plan.chunk_passages(index)
    out = {k: np.asarray(v)[: idx.shape[0]] for k, v in out.items()}
    for name in INPUTS:
        out[name] = plan.params[name][idx]
    out["passage_index"] = idx
    return out
