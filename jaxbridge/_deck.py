"""Bridge decks by finite elements: Kirchhoff plates, optionally stiffened by longitudinal girders.

The deck is a rectangle $0 \\le x \\le L$, $-b/2 \\le y \\le b/2$ (coordinates as in `_bridge`: `x`
along the span from the left support, `y` across from the centreline), simply supported along
x = 0 and x = L and free along the long edges y = ±b/2. Deflection `w` is positive downward.

**Elements.** Bogner-Fox-Schmit rectangles: 16 degrees of freedom per element, $(w, w_x, w_y,
w_{xy})$ at each corner, bicubic Hermite shape functions. The element is C1-conforming on a
rectangular mesh, so a mode evaluated anywhere through its shape functions is continuous with
continuous first derivatives in x and y (what gradients with respect to wheel positions need).
Because the shape functions are products of 1-D cubic Hermite functions, the global plate matrices
are Kronecker products of 1-D matrices:

$$K = D_{11} K_2^x\\otimes M_0^y + D_{12}(C^x\\otimes C^{y\\top} + C^{x\\top}\\otimes C^y)
      + D_{22} M_0^x\\otimes K_2^y + 4 D_{66} K_1^x\\otimes K_1^y,\\qquad
  M = \\rho h\\, M_0^x\\otimes M_0^y,$$

with $M_0 = \\int N N^\\top$, $K_1 = \\int N' N'^\\top$, $K_2 = \\int N'' N''^\\top$,
$C = \\int N'' N^\\top$ over the 1-D mesh, from the strain energy
$U = \\tfrac12\\int D_{11}w_{xx}^2 + 2D_{12}w_{xx}w_{yy} + D_{22}w_{yy}^2 + 4D_{66}w_{xy}^2\\,dA$.

**Girders** run along mesh lines $y = y_g$ as Hermite beam elements sharing the plate's degrees of
freedom on that line: bending $EI\\int w_{xx}^2$, St Venant torsion $GJ\\int w_{xy}^2$ (the girder's
rotation about its axis is $w_y$, its twist rate $w_{xy}$) and mass $\\bar m\\int w^2$.

**Supports.** Simply supported ends: $w = 0$ and $w_y = 0$ along x = 0 and x = L (those degrees of
freedom are removed); $w_x$ and $w_{xy}$ stay free. Long edges free (natural conditions).

**Eigenproblem.** Assembled in NumPy (float64) at construction and solved once by a Cholesky
transform and `numpy.linalg.eigh` (no SciPy), split exactly into the blocks of modes symmetric
and antisymmetric about mid-span and (when the deck is mirror-symmetric) about the centreline.
The default meshes build in well under 0.1 s. The construction is not traceable: deck parameters
must be concrete numbers, and the frequencies are not differentiable with respect to them. The
mode shapes are stored as nodal values and evaluated in `jax.numpy` (the element is found by
`searchsorted` on the node coordinates, clipped to the mesh, which also serves the non-uniform
meshes across girder decks), so they are differentiable (and jit/vmap-able) with respect to the
position (x, y).

**Normalisation.** Each mode is scaled so that its largest |w| over the mesh nodes is 1 (that
node's w is +1); modal masses $\\phi^\\top M\\phi$ are then physical (about half the total mass
for a beam-like first bending mode).

**Mode classification** (for comparisons such as the source paper's Table 1): each mode gets its
number of longitudinal half-waves `m` (the sine $\\sin(m\\pi x/L)$ that carries most of it), the
number of sign changes `n` of that component across the width (0 bending, 1 torsion, 2 first
transverse bending, ...) and whether it is symmetric about the centreline.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Bool, Float, Int

from . import _checks
from ._bridge import AbstractModalBridge, AbstractTrack

# Four-point Gauss-Legendre on [0, 1]: exact for the degree-6 products of cubics.
_GAUSS_POINTS, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)
_GAUSS_POINTS = 0.5 * (_GAUSS_POINTS + 1.0)
_GAUSS_WEIGHTS = 0.5 * _GAUSS_WEIGHTS


# --------------------------------------------------------------------------------------------
# 1-D cubic Hermite functions (shared by the NumPy assembly and the jnp evaluation)


def _hermite(s, h, xp=np):
    """Cubic Hermite shape functions at local coordinate s in [0, 1] of an element of length h,
    for the degrees of freedom (w_0, w'_0, w_1, w'_1); the last axis has length 4."""
    s2 = s * s
    s3 = s2 * s
    return xp.stack(
        [1.0 - 3.0 * s2 + 2.0 * s3, h * (s - 2.0 * s2 + s3), 3.0 * s2 - 2.0 * s3, h * (s3 - s2)],
        axis=-1,
    )


def _hermite_d1(s, h, xp=np):
    """First x-derivatives of `_hermite`."""
    return xp.stack(
        [
            (6.0 * s * s - 6.0 * s) / h,
            1.0 - 4.0 * s + 3.0 * s * s,
            (6.0 * s - 6.0 * s * s) / h,
            3.0 * s * s - 2.0 * s,
        ],
        axis=-1,
    )


def _hermite_d2(s, h):
    """Second x-derivatives of `_hermite` (NumPy)."""
    return np.stack(
        [
            (12.0 * s - 6.0) / h**2,
            (6.0 * s - 4.0) / h,
            (6.0 - 12.0 * s) / h**2,
            (6.0 * s - 2.0) / h,
        ],
        axis=-1,
    )


def _matrices_1d(nodes: np.ndarray) -> dict[str, np.ndarray]:
    """Global 1-D Hermite matrices on a mesh with the given node coordinates.

    Degrees of freedom are ordered (w, w') per node. Returns `m0` = ∫N N^T, `k1` = ∫N' N'^T,
    `k2` = ∫N'' N''^T and `c` = ∫N'' N^T (not symmetric), each (2 n_nodes, 2 n_nodes).
    """
    n = 2 * nodes.shape[0]
    out = {key: np.zeros((n, n)) for key in ("m0", "k1", "k2", "c")}
    for e, h in enumerate(np.diff(nodes)):
        n0 = _hermite(_GAUSS_POINTS, h)  # (4 points, 4 dofs)
        n1 = _hermite_d1(_GAUSS_POINTS, h)
        n2 = _hermite_d2(_GAUSS_POINTS, h)
        w = _GAUSS_WEIGHTS * h
        sl = slice(2 * e, 2 * e + 4)
        out["m0"][sl, sl] += np.einsum("q,qa,qb->ab", w, n0, n0)
        out["k1"][sl, sl] += np.einsum("q,qa,qb->ab", w, n1, n1)
        out["k2"][sl, sl] += np.einsum("q,qa,qb->ab", w, n2, n2)
        out["c"][sl, sl] += np.einsum("q,qa,qb->ab", w, n2, n0)
    return out


def _basis_matrix(nodes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(points, 2 n_nodes) matrix of the global 1-D Hermite basis at `points` (NumPy)."""
    n_el = nodes.shape[0] - 1
    e = np.clip(np.searchsorted(nodes, points, side="right") - 1, 0, n_el - 1)
    h = nodes[e + 1] - nodes[e]
    values = _hermite((points - nodes[e]) / h, h)
    out = np.zeros((points.shape[0], 2 * nodes.shape[0]))
    for a in range(4):
        out[np.arange(points.shape[0]), 2 * e + a] = values[:, a]
    return out


# --------------------------------------------------------------------------------------------
# Assembly and eigen-solution (NumPy, float64, at construction)


def _mirror_bases(nodes: np.ndarray, constrained: set[int], mirror: bool):
    """Bases (as columns) of a 1-D Hermite space with the `constrained` dofs removed.

    Without `mirror`, one block. With it (the mesh, and everything on it, mirror-symmetric about
    the mesh's midpoint), a symmetric and an antisymmetric block: under the mirror the value dof
    of node i maps to that of node n-1-i with sign +1 and the slope dof with sign -1 (and both
    signs flip for antisymmetric functions). Returns `[(label, basis)]` with label True
    (symmetric), False (antisymmetric) or None (no split).
    """
    n2 = 2 * nodes.shape[0]
    if not mirror:
        keep = [p for p in range(n2) if p not in constrained]
        return [(None, np.eye(n2)[:, keep])]
    blocks = []
    for parity, label in ((1.0, True), (-1.0, False)):
        cols = []
        for p in range(n2):
            node, slope = divmod(p, 2)
            q = 2 * (nodes.shape[0] - 1 - node) + slope
            sign = parity * (-1.0 if slope else 1.0)
            if q < p or p in constrained:
                continue
            col = np.zeros(n2)
            if q == p:
                if sign < 0:
                    continue  # the centre dof vanishes in this block
                col[p] = 1.0
            else:
                col[p], col[q] = 1.0, sign
            cols.append(col)
        blocks.append((label, np.stack(cols, axis=1)))
    return blocks


def _is_mirror(nodes: np.ndarray) -> bool:
    centred = nodes - 0.5 * (nodes[0] + nodes[-1])
    return bool(np.allclose(centred, -centred[::-1], rtol=0.0, atol=1e-12 * np.ptp(nodes)))


def _modal_analysis(
    x_nodes: np.ndarray,
    y_nodes: np.ndarray,
    *,
    d11: float,
    d12: float,
    d22: float,
    d66: float,
    mass_per_area: float,
    n_modes: int,
    girders: tuple = (),
    simply_supported_long_edges: bool = False,
):
    """Assembles and solves the plate (plus girders) eigenproblem.

    **Arguments:**
    - `x_nodes`, `y_nodes`: mesh node coordinates [m], increasing.
    - `d11`, `d12`, `d22`, `d66`: plate rigidities [N m] (isotropic: D, νD, D, (1-ν)D/2).
    - `mass_per_area`: ρh [kg/m^2].
    - `n_modes`: number of (lowest) modes returned.
    - `girders`: tuples `(j, EI, GJ, mass_per_length, end_restraint)` for a girder along
      y-node `j` (see `GirderDeck` for the end restraint).
    - `simply_supported_long_edges`: also impose w = w_x = 0 along y = y_0 and y = y_end
      (used only to check the element against the closed-form all-round simply supported plate).

    The properties do not vary along x, so on a mesh symmetric about mid-span the problem splits
    exactly into modes symmetric and antisymmetric about x = L/2; likewise about y = 0 when the
    y-mesh and the girders are mirror-symmetric. Up to four blocks are solved separately, each
    by a Cholesky transform and `numpy.linalg.eigh` (much cheaper than one dense solve).

    **Returns:** `(omega, modal_mass, nodal, symmetric)`: angular frequencies [rad/s] ascending,
    modal masses [kg], nodal degrees of freedom of shape (2 nx_nodes, 2 ny_nodes, n_modes), and
    per mode True/False for symmetric/antisymmetric about y = 0 (None without mirror symmetry).
    The x-index of `nodal` runs over (w, w_x) per x-node and the y-index over (., ·_y) per y-node:
    `nodal[2i, 2j]` is w, `nodal[2i+1, 2j]` w_x, `nodal[2i, 2j+1]` w_y, `nodal[2i+1, 2j+1]` w_xy.
    """
    mx = _matrices_1d(x_nodes)
    my = _matrices_1d(y_nodes)
    nx2, ny2 = mx["m0"].shape[0], my["m0"].shape[0]
    n_y = y_nodes.shape[0]
    mirror_y = _is_mirror(y_nodes)
    by_node = {g[0]: tuple(g[1:]) for g in girders}
    for j, props in by_node.items():
        other = by_node.get(n_y - 1 - j)
        mirror_y = mirror_y and other is not None and np.allclose(props, other, rtol=1e-12)
    ends = np.zeros(nx2)  # w_x(L) - w_x(0), for the girders' end restraint
    ends[[1, nx2 - 1]] = -1.0, 1.0
    mx["ends"] = np.outer(ends, ends)
    x_blocks = _mirror_bases(x_nodes, {0, nx2 - 2}, _is_mirror(x_nodes))  # w = 0 at x = 0, L
    y_constrained = {0, ny2 - 2} if simply_supported_long_edges else set()
    y_blocks = _mirror_bases(y_nodes, y_constrained, mirror_y)

    results = []  # (eigenvalue, y label, x basis, y basis, coefficients (x, y), modal mass)
    n_free = 0
    for _, tx in x_blocks:
        rx = {key: tx.T @ value @ tx for key, value in mx.items()}
        for label, ty in y_blocks:
            ry = {key: ty.T @ value @ ty for key, value in my.items()}
            k = (
                d11 * np.kron(rx["k2"], ry["m0"])
                + d12 * (np.kron(rx["c"], ry["c"].T) + np.kron(rx["c"].T, ry["c"]))
                + d22 * np.kron(rx["m0"], ry["k2"])
                + 4.0 * d66 * np.kron(rx["k1"], ry["k1"])
            )
            m = mass_per_area * np.kron(rx["m0"], ry["m0"])
            for j, ei, gj, mass, k_end in girders:
                t_w = ty[2 * j]  # the girder line's w in this block's coordinates
                t_r = ty[2 * j + 1]  # and its rotation w_y
                k += np.kron(ei * rx["k2"] + k_end * rx["ends"], np.outer(t_w, t_w))
                k += gj * np.kron(rx["k1"], np.outer(t_r, t_r))
                m += mass * np.kron(rx["m0"], np.outer(t_w, t_w))
            n_free += k.shape[0]
            chol_inv = np.linalg.inv(np.linalg.cholesky(m))
            a = chol_inv @ k @ chol_inv.T
            lam, vec = np.linalg.eigh(0.5 * (a + a.T))
            count = min(n_modes, lam.shape[0])
            vec = chol_inv.T @ vec[:, :count]
            for c in range(count):
                v = vec[:, c]
                coef = v.reshape(tx.shape[1], ty.shape[1])
                results.append((lam[c], label, tx, ty, coef, float(v @ m @ v)))
    if n_modes > n_free:
        raise ValueError(f"n_modes ({n_modes}) exceeds the mesh's {n_free} degrees of freedom")
    results.sort(key=lambda r: r[0])
    results = results[:n_modes]
    nodal = np.stack([tx @ coef @ ty.T for _, _, tx, ty, coef, _ in results], axis=-1)
    w_nodes = nodal[0::2, 0::2, :].reshape(-1, n_modes)
    peak = w_nodes[np.argmax(np.abs(w_nodes), axis=0), np.arange(n_modes)]
    nodal = nodal / peak
    modal_mass = np.array([r[-1] for r in results]) / peak**2
    omega = np.sqrt(np.clip(np.array([r[0] for r in results]), 0.0, None))
    symmetric = np.array([r[1] for r in results], bool) if mirror_y else None
    return omega, modal_mass, nodal, symmetric


def _classify(x_nodes, y_nodes, nodal, span, width, symmetric=None):
    """Longitudinal half-waves m, transverse sign changes n, symmetry about y = 0 (NumPy).

    `symmetric` (from a mirror-split solve) is returned as given; without it the symmetry is
    judged by comparing each mode with its mirror image."""
    n_modes = nodal.shape[-1]
    nx_el = x_nodes.shape[0] - 1
    xs = np.linspace(0.0, span, 4 * nx_el + 1)
    ys = np.linspace(-width / 2, width / 2, 4 * (y_nodes.shape[0] - 1) + 1)
    hx = _basis_matrix(x_nodes, xs)
    hy = _basis_matrix(y_nodes, ys)
    w = np.tensordot(hx, np.tensordot(hy, nodal, axes=([1], [1])), axes=([1], [1]))  # x, y, k
    w = np.moveaxis(w, -1, 0)  # modes, xs, ys
    weights = np.full(xs.shape[0], xs[1] - xs[0])
    weights[[0, -1]] *= 0.5
    m_all = np.arange(1, nx_el + 1)
    sines = np.sin(np.outer(m_all, np.pi * xs / span)) * weights * (2.0 / span)  # m, xs
    coef = np.moveaxis(np.tensordot(sines, w, axes=([1], [1])), 0, 1)  # modes, m, ys
    m_idx = np.argmax(np.sum(coef**2, axis=-1), axis=-1)
    half_waves = m_all[m_idx]
    nodal_lines = np.zeros(n_modes, int)
    for k in range(n_modes):
        p = coef[k, m_idx[k]]
        p = p[np.abs(p) > 1e-3 * np.max(np.abs(p))]
        nodal_lines[k] = int(np.sum(np.sign(p[1:]) != np.sign(p[:-1])))
    if symmetric is not None:
        return half_waves, nodal_lines, symmetric
    flipped = w[:, :, ::-1]
    symmetric = np.linalg.norm((w + flipped).reshape(n_modes, -1), axis=1) >= np.linalg.norm(
        (w - flipped).reshape(n_modes, -1), axis=1
    )
    return half_waves, nodal_lines, symmetric


# --------------------------------------------------------------------------------------------
# Input helpers


def _concrete(name: str, value: jax.Array) -> np.ndarray:
    if not _checks.is_concrete(value):
        raise ValueError(
            f"{name} must be a concrete number: a deck's eigenproblem is solved in NumPy at "
            "construction, so decks cannot be built inside jit, vmap or grad"
        )
    return np.asarray(value, dtype=float)


def _size(name: str, value, minimum: int = 1) -> int:
    if not isinstance(value, int | np.integer) or isinstance(value, bool) or value < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return int(value)


def _poissons_ratio(name: str, value) -> jax.Array:
    nu = _checks.finite(name, value)
    return _checks.check(name, nu, lambda a: (a < 0) | (a >= 0.5), "must lie in [0, 0.5)")


def _damping(value, n_modes: int) -> jax.Array:
    zeta = _checks.non_negative("damping_ratio", value)
    if zeta.ndim > 1 or (zeta.ndim == 1 and zeta.shape[0] != n_modes):
        raise ValueError(
            f"damping_ratio must be a number or have one value per mode ({n_modes}), "
            f"got shape {zeta.shape}"
        )
    return jnp.broadcast_to(zeta, (n_modes,))


# --------------------------------------------------------------------------------------------
# Models


class AbstractPlateDeck(AbstractModalBridge):
    """A deck whose modes come from the Bogner-Fox-Schmit plate model of this module.

    Besides the `AbstractModalBridge` fields, subclasses hold:

    - `x_nodes`, `y_nodes`: mesh node coordinates [m] (y from the centreline);
    - `nodal_modes`: modal nodal values, (2 x-nodes, 2 y-nodes, modes): `[2i, 2j]` is w,
      `[2i+1, 2j]` w_x, `[2i, 2j+1]` w_y and `[2i+1, 2j+1]` w_xy at node (i, j);
    - `longitudinal_half_waves` (m), `transverse_nodal_lines` (n, sign changes across the width)
      and `symmetric` (about y = 0), per mode: the classification used by `mode_index`.

    This base evaluates the modes (`mode_shapes`) and finds them by class (`mode_index`).
    """

    x_nodes: eqx.AbstractVar[Float[Array, " x_nodes"]]
    y_nodes: eqx.AbstractVar[Float[Array, " y_nodes"]]
    nodal_modes: eqx.AbstractVar[Float[Array, "x_dofs y_dofs modes"]]
    longitudinal_half_waves: eqx.AbstractVar[Int[Array, " modes"]]
    transverse_nodal_lines: eqx.AbstractVar[Int[Array, " modes"]]
    symmetric: eqx.AbstractVar[Bool[Array, " modes"]]

    def mode_shapes(self, x: Float[Array, ""], y: Float[Array, ""]) -> Float[Array, " modes"]:
        """All mode shapes at (x, y) [m] through the elements' bicubic Hermite functions.

        Zero for x outside [0, span] and for |y| > width/2: a point off the deck carries no
        load. On the deck the shapes are C1 in x and y. Pure `jax.numpy` (jit/vmap/grad).
        """
        x = jnp.asarray(x, float)
        y = jnp.asarray(y, float)
        half = 0.5 * self.width
        on_deck = (x >= 0) & (x <= self.span) & (y >= -half) & (y <= half)
        # The double where keeps gradients finite off the deck.
        x_in = jnp.where(on_deck, x, 0.5 * self.span)
        y_in = jnp.where(on_deck, y, 0.0)
        i, sx, hx = _locate(self.x_nodes, x_in)
        j, sy, hy = _locate(self.y_nodes, y_in)
        nx_ = _hermite(sx, hx, jnp)
        ny_ = _hermite(sy, hy, jnp)
        j = j.astype(i.dtype)
        block = jax.lax.dynamic_slice(
            self.nodal_modes, (2 * i, 2 * j, jnp.zeros_like(i)), (4, 4, self.nodal_modes.shape[-1])
        )
        phi = jnp.einsum("a,b,abk->k", nx_, ny_, block)
        return jnp.where(on_deck, phi, 0.0)

    def track(self, y) -> "HermiteTrack":
        """Along a line y = const the bicubic elements reduce to cubic Hermite elements in x,
        whose nodal values and slopes are the y-interpolated nodal modes: exact, and about 4x
        cheaper to evaluate than the 4 x 4 element blocks."""
        y = jnp.asarray(y, float)
        half = 0.5 * self.width
        on_deck = (y >= -half) & (y <= half)
        j, sy, hy = _locate(self.y_nodes, jnp.where(on_deck, y, 0.0))
        block = jax.lax.dynamic_slice_in_dim(self.nodal_modes, 2 * j, 4, axis=1)
        rows = jnp.einsum("b,abk->ak", _hermite(sy, hy, jnp), block)
        return HermiteTrack(x_nodes=self.x_nodes, rows=rows, span=self.span, on_deck=on_deck)

    def mode_index(self, half_waves: int, nodal_lines: int) -> int:
        """Index of the lowest kept mode with `half_waves` longitudinal half-waves and
        `nodal_lines` sign changes across the width (1st bending: (1, 0); 1st torsion: (1, 1);
        1st transverse bending: (1, 2); 2nd bending: (2, 0)).

        **Raises:** `ValueError` when no kept mode matches (keep more modes).
        """
        match = np.flatnonzero(
            (np.asarray(self.longitudinal_half_waves) == half_waves)
            & (np.asarray(self.transverse_nodal_lines) == nodal_lines)
        )
        if match.size == 0:
            raise ValueError(
                f"no mode with {half_waves} half-waves and {nodal_lines} transverse sign "
                f"changes among the {self.n_modes} kept modes; increase n_modes"
            )
        return int(match[0])


class HermiteTrack(AbstractTrack):
    """A plate deck's modes along one line y = const: cubic Hermite elements in x."""

    x_nodes: Float[Array, " x_nodes"]
    rows: Float[Array, "x_dofs modes"]  # [2i] w, [2i+1] w_x at x-node i on the line
    span: Float[Array, ""]
    on_deck: Bool[Array, ""]

    def shapes_and_slopes(self, x):
        x = jnp.asarray(x, float)
        on = self.on_deck & (x >= 0) & (x <= self.span)
        i, s, h = _locate(self.x_nodes, jnp.where(on, x, 0.5 * self.span))
        block = jax.lax.dynamic_slice_in_dim(self.rows, 2 * i, 4, axis=0)
        phi = _hermite(s, h, jnp) @ block
        slope = _hermite_d1(s, h, jnp) @ block
        return jnp.where(on, phi, 0.0), jnp.where(on, slope, 0.0)

    def select(self, modes):
        return eqx.tree_at(lambda t: t.rows, self, self.rows[:, jnp.asarray(modes)])


def _locate(nodes, t):
    """Element index, local coordinate in [0, 1] and element length for a point (jnp)."""
    n_el = nodes.shape[0] - 1
    # compare_all: a few dozen nodes compare faster at once than by a sequential binary search
    # (the vector field's cost halves on CPU).
    e = jnp.clip(jnp.searchsorted(nodes, t, side="right", method="compare_all") - 1, 0, n_el - 1)
    h = nodes[e + 1] - nodes[e]
    return e, (t - nodes[e]) / h, h


def _uniform(length: float, n: int) -> np.ndarray:
    return np.linspace(0.0, length, n + 1)


class SlabDeck(AbstractPlateDeck):
    """Solid slab deck: isotropic Kirchhoff plate, simply supported at x = 0 and x = span, free
    along y = ±width/2, on a uniform mesh of Bogner-Fox-Schmit rectangles.

    $D = E h^3 / (12(1-\\nu^2))$, mass $\\rho h$ per area.

    **Arguments:**
    - `span`: L [m], > 0.
    - `width`: b [m], > 0.
    - `thickness`: h [m], > 0.
    - `youngs_modulus`: E [Pa], > 0.
    - `poissons_ratio`: ν, in [0, 0.5).
    - `density`: ρ [kg/m^3], > 0.
    - `damping_ratio`: modal damping ratio, one for all modes or one per mode, >= 0.
    - `n_modes`: number of (lowest) modes kept (static: changing it recompiles).
    - `n_elements_x`, `n_elements_y`: mesh size along and across the span (static). The
      default 16 x 12 gives the four lowest mode families within 4e-5 of a 32 x 24 mesh and of
      the exact Levy solution for the paper's slabs.

    All physical arguments must be concrete numbers (the eigenproblem is solved at construction).
    """

    span: Float[Array, ""]
    width: Float[Array, ""]
    thickness: Float[Array, ""]
    youngs_modulus: Float[Array, ""]
    poissons_ratio: Float[Array, ""]
    density: Float[Array, ""]
    angular_frequencies: Float[Array, " modes"]
    modal_masses: Float[Array, " modes"]
    damping_ratios: Float[Array, " modes"]
    x_nodes: Float[Array, " x_nodes"]
    y_nodes: Float[Array, " y_nodes"]
    nodal_modes: Float[Array, "x_dofs y_dofs modes"]
    longitudinal_half_waves: Int[Array, " modes"]
    transverse_nodal_lines: Int[Array, " modes"]
    symmetric: Bool[Array, " modes"]
    n_elements_x: int = eqx.field(static=True)
    n_elements_y: int = eqx.field(static=True)

    def __init__(
        self,
        span,
        width,
        thickness,
        youngs_modulus,
        poissons_ratio=0.2,
        density=2400.0,
        damping_ratio=0.0,
        n_modes: int = 10,
        n_elements_x: int = 16,
        n_elements_y: int = 12,
    ):
        n_modes = _size("n_modes", n_modes)
        self.n_elements_x = _size("n_elements_x", n_elements_x)
        self.n_elements_y = _size("n_elements_y", n_elements_y)
        self.span = _checks.positive("span", span)
        self.width = _checks.positive("width", width)
        self.thickness = _checks.positive("thickness", thickness)
        self.youngs_modulus = _checks.positive("youngs_modulus", youngs_modulus)
        self.poissons_ratio = _poissons_ratio("poissons_ratio", poissons_ratio)
        self.density = _checks.positive("density", density)
        self.damping_ratios = _damping(damping_ratio, n_modes)
        L, b, h, E, nu, rho = (
            float(_concrete(name, value))
            for name, value in [
                ("span", self.span),
                ("width", self.width),
                ("thickness", self.thickness),
                ("youngs_modulus", self.youngs_modulus),
                ("poissons_ratio", self.poissons_ratio),
                ("density", self.density),
            ]
        )
        d = E * h**3 / (12.0 * (1.0 - nu**2))
        x_nodes = _uniform(L, self.n_elements_x)
        y_nodes = _uniform(b, self.n_elements_y) - 0.5 * b
        omega, modal_mass, nodal, sym_exact = _modal_analysis(
            x_nodes,
            y_nodes,
            d11=d,
            d12=nu * d,
            d22=d,
            d66=0.5 * (1.0 - nu) * d,
            mass_per_area=rho * h,
            n_modes=n_modes,
        )
        m, n, sym = _classify(x_nodes, y_nodes, nodal, L, b, sym_exact)
        self.angular_frequencies = jnp.asarray(omega)
        self.modal_masses = jnp.asarray(modal_mass)
        self.x_nodes = jnp.asarray(x_nodes)
        self.y_nodes = jnp.asarray(y_nodes)
        self.nodal_modes = jnp.asarray(nodal)
        self.longitudinal_half_waves = jnp.asarray(m)
        self.transverse_nodal_lines = jnp.asarray(n)
        self.symmetric = jnp.asarray(sym)


class GirderDeck(AbstractPlateDeck):
    """Slab-on-girder deck: an orthotropic-in-bending plate (the slab) with longitudinal girders
    along mesh lines $y = y_g$, simply supported at x = 0 and x = span, free along y = ±width/2.

    The slab is isotropic ($D = E h^3/(12(1-\\nu^2))$, $D_{12} = \\nu D$, $D_{66} = (1-\\nu)D/2$)
    except that its transverse rigidity is $D_{22} = f_t D$: `transverse_stiffness_factor` $f_t$
    smears transverse diaphragms (or cracking, $f_t < 1$) into the slab. Each girder adds
    bending EI (about the composite section: the girder line carries the whole composite
    stiffness minus the slab strip's own plate bending, which the plate already has), St Venant
    torsion GJ and its own mass per length (the slab's mass is in the plate). The composite
    action of an eccentric girder is thereby lumped into EI; the girder's offset below the slab
    is not modelled otherwise.

    **Arguments:**
    - `span`: L [m], > 0.
    - `width`: deck width b [m], > 0.
    - `deck_thickness`: slab thickness h [m], > 0.
    - `deck_youngs_modulus`: slab E [Pa], > 0.
    - `girder_positions`: y_g [m] of each girder, increasing, within [-b/2, b/2].
    - `girder_flexural_rigidity`: EI [N m^2] added along each girder line (one value or one per
      girder), > 0.
    - `girder_torsional_rigidity`: GJ [N m^2] (one value or one per girder), >= 0.
    - `girder_mass_per_length`: girder mass [kg/m] (one value or one per girder), >= 0.
    - `deck_poissons_ratio`: ν of the slab, in [0, 0.5).
    - `deck_density`: slab density [kg/m^3], > 0.
    - `transverse_stiffness_factor`: $f_t$, > 0.
    - `end_restraint`: $k_r$ [N m] per girder (one value or one per girder), >= 0: adds the
      energy $\\tfrac12 k_r\\,(w_x(L, y_g) - w_x(0, y_g))^2$, the stiffness that a longitudinal
      restraint of the girder's bottom at both bearings (pinned-pinned, a depth e below the
      composite neutral axis, axial stiffness $k_a$ of bearings and girder in series) adds,
      $k_r = e^2 k_a$. It stiffens the modes with an odd number of half-waves and leaves those
      with an even number alone. 0 (the default) is the ideal pin-roller support.
    - `damping_ratio`: modal damping ratio, one for all modes or one per mode, >= 0.
    - `n_modes`: number of (lowest) modes kept (static).
    - `n_elements_x`: elements along the span (static).
    - `elements_per_bay`: elements between adjacent girders (static); the overhangs get as many
      elements of at most that size as they need. The defaults (16 along, 2 per bay) give the
      paper's girder decks within 0.1 % of a 16 x 4-per-bay mesh.

    All physical arguments must be concrete numbers (the eigenproblem is solved at construction).
    """

    span: Float[Array, ""]
    width: Float[Array, ""]
    deck_thickness: Float[Array, ""]
    deck_youngs_modulus: Float[Array, ""]
    deck_poissons_ratio: Float[Array, ""]
    deck_density: Float[Array, ""]
    girder_positions: Float[Array, " girders"]
    girder_flexural_rigidity: Float[Array, " girders"]
    girder_torsional_rigidity: Float[Array, " girders"]
    girder_mass_per_length: Float[Array, " girders"]
    transverse_stiffness_factor: Float[Array, ""]
    end_restraint: Float[Array, " girders"]
    angular_frequencies: Float[Array, " modes"]
    modal_masses: Float[Array, " modes"]
    damping_ratios: Float[Array, " modes"]
    x_nodes: Float[Array, " x_nodes"]
    y_nodes: Float[Array, " y_nodes"]
    nodal_modes: Float[Array, "x_dofs y_dofs modes"]
    longitudinal_half_waves: Int[Array, " modes"]
    transverse_nodal_lines: Int[Array, " modes"]
    symmetric: Bool[Array, " modes"]
    n_elements_x: int = eqx.field(static=True)
    elements_per_bay: int = eqx.field(static=True)

    def __init__(
        self,
        span,
        width,
        deck_thickness,
        deck_youngs_modulus,
        girder_positions,
        girder_flexural_rigidity,
        girder_torsional_rigidity,
        girder_mass_per_length,
        deck_poissons_ratio=0.2,
        deck_density=2400.0,
        transverse_stiffness_factor=1.0,
        end_restraint=0.0,
        damping_ratio=0.0,
        n_modes: int = 10,
        n_elements_x: int = 16,
        elements_per_bay: int = 2,
    ):
        n_modes = _size("n_modes", n_modes)
        self.n_elements_x = _size("n_elements_x", n_elements_x)
        self.elements_per_bay = _size("elements_per_bay", elements_per_bay)
        self.span = _checks.positive("span", span)
        self.width = _checks.positive("width", width)
        self.deck_thickness = _checks.positive("deck_thickness", deck_thickness)
        self.deck_youngs_modulus = _checks.positive("deck_youngs_modulus", deck_youngs_modulus)
        self.deck_poissons_ratio = _poissons_ratio("deck_poissons_ratio", deck_poissons_ratio)
        self.deck_density = _checks.positive("deck_density", deck_density)
        self.transverse_stiffness_factor = _checks.positive(
            "transverse_stiffness_factor", transverse_stiffness_factor
        )
        self.damping_ratios = _damping(damping_ratio, n_modes)
        L, b, h, E, nu, rho, ft = (
            float(_concrete(name, value))
            for name, value in [
                ("span", self.span),
                ("width", self.width),
                ("deck_thickness", self.deck_thickness),
                ("deck_youngs_modulus", self.deck_youngs_modulus),
                ("deck_poissons_ratio", self.deck_poissons_ratio),
                ("deck_density", self.deck_density),
                ("transverse_stiffness_factor", self.transverse_stiffness_factor),
            ]
        )
        y_g = _checks.finite("girder_positions", girder_positions)
        if y_g.ndim != 1 or y_g.shape[0] < 1:
            raise ValueError(
                f"girder_positions must be a 1-D array of at least one position, got shape "
                f"{y_g.shape}"
            )
        yg = _concrete("girder_positions", y_g)
        if np.any(np.diff(yg) <= 0):
            raise ValueError(f"girder_positions must be strictly increasing, got {yg.tolist()}")
        if yg[0] < -0.5 * b or yg[-1] > 0.5 * b:
            raise ValueError(
                f"girder_positions must lie within [-width/2, width/2] = [{-0.5 * b}, {0.5 * b}], "
                f"got {yg.tolist()}"
            )
        n_g = yg.shape[0]
        self.girder_positions = y_g

        def per_girder(name, value, check):
            arr = check(name, value)
            if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != n_g):
                raise ValueError(
                    f"{name} must be a number or have one value per girder ({n_g}), "
                    f"got shape {arr.shape}"
                )
            return jnp.broadcast_to(arr, (n_g,))

        self.girder_flexural_rigidity = per_girder(
            "girder_flexural_rigidity", girder_flexural_rigidity, _checks.positive
        )
        self.girder_torsional_rigidity = per_girder(
            "girder_torsional_rigidity", girder_torsional_rigidity, _checks.non_negative
        )
        self.girder_mass_per_length = per_girder(
            "girder_mass_per_length", girder_mass_per_length, _checks.non_negative
        )
        self.end_restraint = per_girder("end_restraint", end_restraint, _checks.non_negative)
        ei = _concrete("girder_flexural_rigidity", self.girder_flexural_rigidity)
        gj = _concrete("girder_torsional_rigidity", self.girder_torsional_rigidity)
        mg = _concrete("girder_mass_per_length", self.girder_mass_per_length)
        kr = _concrete("end_restraint", self.end_restraint)

        x_nodes = _uniform(L, self.n_elements_x)
        y_nodes = _girder_mesh(b, yg, self.elements_per_bay)
        j_g = [int(np.argmin(np.abs(y_nodes - y))) for y in yg]
        d = E * h**3 / (12.0 * (1.0 - nu**2))
        omega, modal_mass, nodal, sym_exact = _modal_analysis(
            x_nodes,
            y_nodes,
            d11=d,
            d12=nu * d,
            d22=ft * d,
            d66=0.5 * (1.0 - nu) * d,
            mass_per_area=rho * h,
            n_modes=n_modes,
            girders=tuple(zip(j_g, ei, gj, mg, kr)),
        )
        m, n, sym = _classify(x_nodes, y_nodes, nodal, L, b, sym_exact)
        self.angular_frequencies = jnp.asarray(omega)
        self.modal_masses = jnp.asarray(modal_mass)
        self.x_nodes = jnp.asarray(x_nodes)
        self.y_nodes = jnp.asarray(y_nodes)
        self.nodal_modes = jnp.asarray(nodal)
        self.longitudinal_half_waves = jnp.asarray(m)
        self.transverse_nodal_lines = jnp.asarray(n)
        self.symmetric = jnp.asarray(sym)


def _girder_mesh(width: float, girder_positions: np.ndarray, elements_per_bay: int) -> np.ndarray:
    """y-nodes through the deck edges and every girder line; bays split into `elements_per_bay`
    elements, other intervals (overhangs) into elements no longer than that."""
    breaks = np.unique(np.concatenate([[-0.5 * width], girder_positions, [0.5 * width]]))
    spacing = np.diff(girder_positions)
    target = (np.min(spacing) if spacing.size else width) / elements_per_bay
    nodes = [breaks[:1]]
    for a, c in zip(breaks[:-1], breaks[1:]):
        n = max(1, math.ceil((c - a) / target - 1e-9))
        nodes.append(np.linspace(a, c, n + 1)[1:])
    return np.concatenate(nodes)
