"""The coupled vehicle-bridge-TMD system: a pure vector field over `State`.

Equations (all displacements downward, from static equilibrium under self weight):

- bridge mode n: $m_n(\\ddot q_n + 2\\zeta_n\\omega_n\\dot q_n + \\omega_n^2 q_n)
  = \\sum_c \\phi_n(x_c, y_c) F_c + \\sum_T \\phi_n(x_T, y_T) f_T$;
- vehicle: $M\\ddot z + C\\dot z + K z = B^T (P - F)$;
- TMD: $m_T \\ddot u_T = -f_T$, $f_T = k_T s_T + c_T \\dot s_T$, $s_T = u_T - w(x_T, y_T)$;
- tyre (source paper Eq. 3): $F_c = \\mathrm{limit}(P_c + k_t\\delta_c + c_t\\dot\\delta_c)$ with
  $\\delta_c = B_c z - w(x_c, y_c) + r(x_c, y_c)$ and
  $\\dot\\delta_c = B_c\\dot z - (\\phi\\cdot\\dot q + v\\,\\partial_x\\phi\\cdot q)
  + r'(x_c, y_c)\\,v$
  (the deck's displacement at a moving point changes also because the point moves; v is the
  vehicle's speed at t, which a constant acceleration changes), with the contact's prescribed
  load $P_c(t)$ (`Fleet.contact_load`: the static load plus any load harmonics) for $P_c$.

The road elevation r is the road's, read at each contact's own position on the deck
(`road.elevation_at(x_c, y_c)`: the wheel-track line nearest to y_c), not at its vehicle's.

A contact off the span (x < 0 or x > L) rides on the rigid road (w = 0) and loads no mode.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._bridge import AbstractModalBridge, AbstractModeLine
from ._contact import Contact
from ._fleet import Fleet
from ._road import AbstractRoad
from ._state import State
from ._tmd import TMDSet


def _over_contacts(fn):
    """Maps a point function f(x, y) over (vehicles, contacts) arrays."""
    return jax.vmap(jax.vmap(fn))


class ContactKinematics(eqx.Module):
    """Everything about the contacts at one instant (vehicles, contacts[, modes])."""

    x: Float[Array, "vehicles contacts"]
    y: Float[Array, "vehicles contacts"]
    phi: Float[Array, "vehicles contacts modes"]
    force: Float[Array, "vehicles contacts"]


class KnownMotion(eqx.Module):
    """What the vector field needs at one instant that depends on time only, not on the
    state: the wheels' motion is prescribed, so this can be evaluated ahead on a step grid."""

    x: Float[Array, "vehicles contacts"]
    speed: Float[Array, " vehicles"]  # [m/s] at this instant
    load: Float[Array, "vehicles contacts"]  # prescribed contact load P(t) [N, down]
    phi: Float[Array, "vehicles contacts modes"]
    dphi_dx: Float[Array, "vehicles contacts modes"]
    road: Float[Array, "vehicles contacts"]  # elevation r [m, up]
    road_rate: Float[Array, "vehicles contacts"]  # dr/dt = v dr/dx [m/s]
    tmd_phi: Float[Array, "tmds modes"]  # constant in time

    def first_modes(self, n: int) -> "KnownMotion":
        """The same for the lowest `n` modes (any leading axes)."""
        return KnownMotion(x=self.x, speed=self.speed, load=self.load, phi=self.phi[..., :n],
                           dphi_dx=self.dphi_dx[..., :n], road=self.road,
                           road_rate=self.road_rate,
                           tmd_phi=self.tmd_phi[..., :n])


class CoupledSystem(eqx.Module):
    """Bridge, fleet, TMDs, road and contact law; `vector_field(t, y, args)` for diffrax."""

    bridge: AbstractModalBridge
    fleet: Fleet
    tmds: TMDSet
    road: AbstractRoad
    contact: Contact

    def mode_lines(self) -> AbstractModeLine:
        """The bridge's mode shapes along each contact's line (vehicles, contacts), prepared
        once for `known_motion`."""
        return _over_contacts(self.bridge.mode_line)(self.fleet.contact_y())

    def known_motion(self, t, mode_lines: AbstractModeLine | None = None) -> KnownMotion:
        """The time-only part of the kinematics at time t (faster with `mode_lines()`
        given)."""
        fleet = self.fleet
        x = fleet.contact_x(t)
        if mode_lines is None:
            phi, dphi_dx = _over_contacts(self.bridge.mode_shapes_and_slopes)(
                x, fleet.contact_y())
        else:
            phi, dphi_dx = _over_contacts(lambda tr, x_: tr.shapes_and_slopes(x_))(mode_lines, x)
        y = fleet.contact_y()
        road = _over_contacts(self.road.elevation_at)(x, y)
        speed = fleet.velocity(t)
        road_rate = _over_contacts(self.road.slope_at)(x, y) * speed[:, None]
        return KnownMotion(x=x, speed=speed, load=fleet.contact_load(t), phi=phi,
                           dphi_dx=dphi_dx, road=road, road_rate=road_rate,
                           tmd_phi=self.tmd_phi())

    def contacts(self, t, state: State, known: KnownMotion | None = None) -> ContactKinematics:
        """Contact positions, mode shapes and tyre forces; `known` (from `known_motion(t)`)
        may be given when it was evaluated ahead."""
        fleet = self.fleet
        known = self.known_motion(t) if known is None else known
        speed = known.speed[:, None]
        w = known.phi @ state.q
        w_dot = known.phi @ state.q_dot + speed * (known.dphi_dx @ state.q)
        # Both rows at once, through the block-diagonal map of every vehicle: one product whose
        # batch (vmapped passages) is a matrix dimension, with no transposed copies.
        n_v, n_a = fleet.contact_mask.shape
        tops = jnp.stack([state.z.reshape(-1), state.z_dot.reshape(-1)]) @ _block_diagonal(
            fleet.contact_map).T
        top, top_dot = tops.reshape(2, n_v, n_a)
        delta = top - w + known.road
        delta_dot = top_dot - w_dot + known.road_rate
        force = known.load + fleet.tyre_stiffness * delta + fleet.tyre_damping * delta_dot
        force = jnp.where(fleet.contact_mask, self.contact.limit(force), 0.0)
        return ContactKinematics(x=known.x, y=fleet.contact_y(), phi=known.phi, force=force)

    def tmd_phi(self) -> Float[Array, "tmds modes"]:
        return jax.vmap(self.bridge.mode_shapes)(self.tmds.x, self.tmds.y)

    def tmd_force(self, state: State, phi=None) -> Float[Array, " tmds"]:
        """Force of each TMD on the deck [N, down] (zero for padding)."""
        phi = self.tmd_phi() if phi is None else phi
        return self.tmds.force_on_deck(state.u - phi @ state.q, state.u_dot - phi @ state.q_dot)

    def vector_field(self, t, state: State, args=None) -> State:
        """dy/dt; `args` may hold the `KnownMotion` at t, evaluated ahead."""
        q_ddot, z_ddot, u_ddot = self.accelerations(t, state, args)
        return State(q=state.q_dot, q_dot=q_ddot, z=state.z_dot, z_dot=z_ddot, u=state.u_dot,
                     u_dot=u_ddot)

    def forcing_field(self, t, state: State, known: KnownMotion | None = None) -> State:
        """dy/dt less each bridge mode's free vibration $L_n (q_n, \\dot q_n)$: what an
        exponential integrator leaves to its stages (q: 0; q_dot: modal force / modal mass)."""
        q_ddot, z_ddot, u_ddot = self.accelerations(t, state, known, free_modes=False)
        return State(q=jnp.zeros_like(state.q), q_dot=q_ddot, z=state.z_dot, z_dot=z_ddot,
                     u=state.u_dot, u_dot=u_ddot)

    def accelerations(self, t, state: State, known: KnownMotion | None = None,
                      free_modes: bool = True, kin: ContactKinematics | None = None):
        """(q_ddot, z_ddot, u_ddot) from the equations of motion; with `free_modes=False` the
        bridge's q_ddot leaves out the modes' own damping and stiffness terms; `kin` may hold
        `contacts(t, state, known)` when already computed."""
        bridge, fleet, tmds = self.bridge, self.fleet, self.tmds
        known = self.known_motion(t) if known is None else known
        kin = self.contacts(t, state, known) if kin is None else kin
        f_tmd = self.tmd_force(state, known.tmd_phi)
        modal_force = contract_contacts(kin.force, kin.phi) + f_tmd @ known.tmd_phi
        q_ddot = modal_force / bridge.modal_masses
        if free_modes:
            omega, zeta = bridge.angular_frequencies, bridge.damping_ratios
            q_ddot = q_ddot - 2 * zeta * omega * state.q_dot - omega**2 * state.q
        vehicle_load = jnp.where(fleet.contact_mask, known.load - kin.force, 0.0)
        # M^-1 (-K z - C z_dot + B^T (P - F)) for all vehicles by block-diagonal products (the
        # passages of a vmapped chunk on a matrix dimension; the block-diagonal matrices are
        # small next to the products).
        operator = jnp.concatenate([-_block_diagonal(fleet.stiffness).T,
                                    -_block_diagonal(fleet.damping).T,
                                    _block_diagonal(fleet.contact_map)])
        generalised = jnp.concatenate([state.z.reshape(-1), state.z_dot.reshape(-1),
                                       vehicle_load.reshape(-1)]) @ operator
        z_ddot = (generalised @ _block_diagonal(fleet.mass_inverse).T).reshape(state.z.shape)
        u_ddot = jnp.where(tmds.mask, -f_tmd / tmds.mass, 0.0)
        return q_ddot, z_ddot, u_ddot

    def static_modal_response(self, t, known: KnownMotion | None = None
                              ) -> Float[Array, " modes"]:
        """Modal coordinates of static equilibrium under the static wheel loads at their
        positions at time t (no dynamics, no road)."""
        load = jnp.where(self.fleet.contact_mask, self.fleet.static_load, 0.0)
        if known is None:
            x, y = self.fleet.contact_x(t), self.fleet.contact_y()
            return self.bridge.static_modal_response(x.ravel(), y.ravel(), load.ravel())
        return contract_contacts(load, known.phi) / self.bridge.modal_stiffnesses

    def residual_modal_response(self, t, state: State, contact_force, first: int,
                                known: KnownMotion | None = None):
        """Quasi-static coordinates of modes `first`... under the given contact forces and the
        TMD forces of `state` (whose dynamic modes are the first `first`); `known` is this
        (full) system's known motion at t, when evaluated ahead."""
        if known is None:
            x, y = self.fleet.contact_x(t), self.fleet.contact_y()
            phi = _over_contacts(self.bridge.mode_shapes)(x, y)
            phi_tmd = self.tmd_phi()
        else:
            phi, phi_tmd = known.phi, known.tmd_phi
        modal_force = jnp.einsum("vam,va->m", phi[..., first:], contact_force)
        f_tmd = self.tmds.force_on_deck(state.u - phi_tmd[:, :first] @ state.q,
                                        state.u_dot - phi_tmd[:, :first] @ state.q_dot)
        modal_force = modal_force + phi_tmd[:, first:].T @ f_tmd
        return modal_force / self.bridge.modal_stiffnesses[first:]

    def initial_state(self) -> State:
        """Static equilibrium of bridge and vehicles at t = 0, with the tyres on the road at the
        initial contact positions, under the contacts' loads at t = 0, and everything at rest.

        Solves the coupled static problem $K_b q = \\sum \\phi F$, $K_v z = B^T (P - F)$ with
        $F = P + k_t (B z - \\phi\\cdot q + r)$, so a vehicle that starts on the span starts
        on a deck already deflected under it. TMDs start at rest on their springs' equilibrium.
        """
        fleet, bridge = self.fleet, self.bridge
        n_m = bridge.n_modes
        n_v, n_d = fleet.start.shape[0], fleet.mass_inverse.shape[1]
        x, y = fleet.contact_x(0.0), fleet.contact_y()
        phi = _over_contacts(bridge.mode_shapes)(x, y)  # v a m
        r = _over_contacts(self.road.elevation_at)(x, y)
        mask = fleet.contact_mask
        k_t = jnp.where(mask, fleet.tyre_stiffness, 0.0)
        p = fleet.contact_load(0.0)
        b = fleet.contact_map
        # Unknowns [q (m), z (v*d)].
        k_qq = jnp.diag(bridge.modal_stiffnesses) + jnp.einsum("vam,va,van->mn", phi, k_t, phi)
        k_qz = -jnp.einsum("vam,va,vad->mvd", phi, k_t, b).reshape(n_m, n_v * n_d)
        k_zz = jax.scipy.linalg.block_diag(*fleet.stiffness_on_rigid_road()) if n_v else None
        rhs_q = jnp.einsum("vam,va->m", phi, p + k_t * r)
        rhs_z = -jnp.einsum("vad,va->vd", b, k_t * r).reshape(-1)
        matrix = jnp.block([[k_qq, k_qz], [k_qz.T, k_zz]])
        solution = solve_spd(matrix, jnp.concatenate([rhs_q, rhs_z]))
        q0 = solution[:n_m]
        z0 = solution[n_m:].reshape(n_v, n_d)
        u0 = self.tmd_phi() @ q0
        zeros = jnp.zeros_like
        return State(q=q0, q_dot=zeros(q0), z=z0, z_dot=zeros(z0), u=u0, u_dot=zeros(u0))

    def jump_times(self) -> Float[Array, " jumps"]:
        """Times when a contact crosses a support or a road breakpoint (-1 for padding and for
        marks a contact never reaches)."""
        fleet = self.fleet
        marks = jnp.concatenate([jnp.stack([jnp.zeros(()), self.bridge.span]),
                                 jnp.atleast_1d(self.road.breakpoints)])
        t = fleet.time_to_travel(marks[None, None, :] + fleet.contact_offset[..., None]
                                 - fleet.start[:, None, None])
        t = jnp.where(fleet.contact_mask[..., None] & jnp.isfinite(t), t, -1.0)
        return jnp.sort(t.ravel())


def contract_contacts(values: Float[Array, "vehicles contacts"],
                       phi: Float[Array, "vehicles contacts modes"]) -> Float[Array, " modes"]:
    """sum over the contacts of values x mode shapes, the values on the left: contracting the
    shapes' leading axes needs no transposed copy of them (vmapped over a sweep's passages,
    XLA's CPU backend makes one at every call for the other order)."""
    return values.reshape(-1) @ phi.reshape(-1, phi.shape[-1])


def _block_diagonal(a: Float[Array, "vehicles rows columns"]) -> Float[Array, "r c"]:
    """The per-vehicle matrices `a` as one block-diagonal matrix (V rows, V columns)."""
    n_v, n_r, n_c = a.shape
    eye = jnp.eye(n_v, dtype=a.dtype)
    return jnp.einsum("vrc,vw->vrwc", a, eye).reshape(n_v * n_r, n_v * n_c)


def solve_spd(a: Float[Array, "n n"], b: Float[Array, " n"]) -> Float[Array, " n"]:
    """x with a x = b for a symmetric positive definite `a`, by Gaussian elimination in `lax`
    (no pivoting: stable for SPD matrices).

    Why not `jnp.linalg.solve`: vmapped over a sweep chunk it becomes jaxlib's batched LAPACK
    kernel, which spreads the batch over the CPU thread pool and waits for it; with several
    host devices sharing that pool, both devices' threads can wait on each other for ever (a
    deadlock in the LU kernel's `ParallelBatchMap`). Elimination in `lax` has no custom call,
    and the static system is small.
    """
    n = a.shape[0]
    ab = jnp.concatenate([a, b[:, None]], axis=1)
    rows = jnp.arange(n)

    def eliminate(k, ab):
        pivot = ab[k] / ab[k, k]
        below = jnp.where(rows > k, ab[:, k], 0.0)
        return ab - below[:, None] * pivot[None, :]

    ab = jax.lax.fori_loop(0, n, eliminate, ab)

    def substitute(i, x):
        k = n - 1 - i
        return x.at[k].set((ab[k, n] - ab[k, :n] @ x) / ab[k, k])

    return jax.lax.fori_loop(0, n, substitute, jnp.zeros(n, ab.dtype))

