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

import equinox as eqx
import jax
import jax.numpy as jnp
from jax.flatten_util import ravel_pytree
from jaxtyping import Array, Bool, Float

from ._state import State
from ._system import CoupledSystem, KnownMotion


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
    field = FlatField.from_system(system)
    flat0, unravel = ravel_pytree(y0)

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


class FlatField(eqx.Module):
    """`CoupledSystem.vector_field` on the flat state vector y = [q, q_dot, z, z_dot, u, u_dot]
    (the order of `State`'s fields), with everything constant in time prepared once per
    passage: the suspensions as -M^-1 [K C] per vehicle, the wheel loads into the vehicles as
    -M^-1 B^T, the TMDs' springs with their mode shapes. Only the mode shapes at the moving
    wheels change, and they come from `KnownMotion`. The same equations as `vector_field`
    (checked to 1e-15), in fewer and larger kernels.
    """

    n_modes: int = eqx.field(static=True)
    omega2: Float[Array, " modes"]
    two_zeta_omega: Float[Array, " modes"]
    modal_mass: Float[Array, " modes"]
    suspension: Float[Array, "vehicles dofs 2dofs"]  # -M^-1 [K C]
    load_in: Float[Array, "vehicles dofs contacts"]  # -M^-1 B^T
    load_static: Float[Array, "vehicles dofs"]  # M^-1 B^T P
    contact_map: Float[Array, "vehicles contacts dofs"]
    static_load: Float[Array, "vehicles contacts"]
    tyre_stiffness: Float[Array, "vehicles contacts"]
    tyre_damping: Float[Array, "vehicles contacts"]
    speed: Float[Array, "vehicles 1"]
    mask: Bool[Array, "vehicles contacts"]
    tmd_phi: Float[Array, "tmds modes"]
    tmd_stiffness: Float[Array, " tmds"]
    tmd_damping: Float[Array, " tmds"]
    tmd_mass: Float[Array, " tmds"]
    contact: object

    @staticmethod
    def from_system(system: CoupledSystem) -> "FlatField":
        bridge, fleet, tmds = system.bridge, system.fleet, system.tmds
        omega = bridge.angular_frequencies
        m_inv = fleet.mass_inverse
        suspension = -jnp.einsum("vde,vef->vdf", m_inv,
                                 jnp.concatenate([fleet.stiffness, fleet.damping], axis=2))
        load_in = -jnp.einsum("vde,vae->vda", m_inv, fleet.contact_map)
        mask = fleet.contact_mask
        return FlatField(
            n_modes=bridge.n_modes, omega2=omega**2,
            two_zeta_omega=2 * bridge.damping_ratios * omega, modal_mass=bridge.modal_masses,
            suspension=suspension, load_in=load_in,
            load_static=-jnp.einsum("vda,va->vd", load_in, jnp.where(mask, fleet.static_load,
                                                                     0.0)),
            contact_map=fleet.contact_map, static_load=fleet.static_load,
            tyre_stiffness=fleet.tyre_stiffness, tyre_damping=fleet.tyre_damping,
            speed=fleet.speed[:, None], mask=mask, tmd_phi=system.tmd_phi(),
            tmd_stiffness=jnp.where(tmds.mask, tmds.stiffness, 0.0),
            tmd_damping=jnp.where(tmds.mask, tmds.damping, 0.0),
            tmd_mass=jnp.where(tmds.mask, tmds.mass, 1.0), contact=system.contact,
        )

    def __call__(self, y: Float[Array, " n"], known: KnownMotion) -> Float[Array, " n"]:
        n_m = self.n_modes
        n_v, n_d = self.load_static.shape
        n_t = self.tmd_mass.shape[0]
        vd = n_v * n_d
        q, q_dot = y[:n_m], y[n_m: 2 * n_m]
        zz = y[2 * n_m: 2 * n_m + 2 * vd].reshape(2, n_v, n_d)
        u, u_dot = y[2 * n_m + 2 * vd: 2 * n_m + 2 * vd + n_t], y[2 * n_m + 2 * vd + n_t:]
        w = known.phi @ q
        w_dot = known.phi @ q_dot + self.speed * (known.dphi_dx @ q)
        top = jnp.einsum("vad,svd->sva", self.contact_map, zz)
        delta = top[0] - w + known.road
        delta_dot = top[1] - w_dot + known.road_rate
        force = self.contact.limit(self.static_load + self.tyre_stiffness * delta
                                   + self.tyre_damping * delta_dot)
        force = jnp.where(self.mask, force, 0.0)
        z_ddot = (jnp.einsum("vdf,vf->vd", self.suspension,
                             jnp.concatenate([zz[0], zz[1]], axis=1))
                  + jnp.einsum("vda,va->vd", self.load_in, force) + self.load_static)
        f_tmd = (self.tmd_stiffness * (u - self.tmd_phi @ q)
                 + self.tmd_damping * (u_dot - self.tmd_phi @ q_dot))
        modal_force = jnp.einsum("vam,va->m", known.phi, force) + self.tmd_phi.T @ f_tmd
        q_ddot = modal_force / self.modal_mass - self.two_zeta_omega * q_dot - self.omega2 * q
        u_ddot = -f_tmd / self.tmd_mass
        return jnp.concatenate([q_dot, q_ddot, zz[1].ravel(), z_ddot.ravel(), u_dot, u_ddot])
