"""Exponential integration of the bridge modes: the phi-functions of each mode's 2x2 free
vibration matrix, and the coefficients of the Cox-Matthews ETDRK4 step built from them.

Why: an explicit step must resolve the highest retained mode (RK4 needs ~10 steps a period),
yet on a deck the highest modes carry almost none of the response. Each mode's free vibration
$\\dot{(q, \\dot q)} = L_n (q, \\dot q)$, $L_n = [[0, 1], [-\\omega_n^2, -2\\zeta_n\\omega_n]]$,
is linear with constant coefficients, so it can be integrated exactly by $e^{hL_n}$, leaving
only the contact and TMD forces (and the vehicles) to the Runge-Kutta stages. The step is then
set by the vehicles, the TMDs and the moving load, not by the deck's stiffest mode.

Cox & Matthews (2002), "Exponential time differencing for stiff systems", J. Comput. Phys. 176,
430-455, Eq. (26)-(29); in the phi-function form of Hochbruck & Ostermann (2010), Acta
Numerica 19, 209-286.
"""

import jax.numpy as jnp
from jaxtyping import Array, Float

# exp(A / 2**s) by a Taylor series, then s squarings. A fixed s keeps the count static (h may
# be traced): 2**-20 scales |hL| up to ~1e5 below 0.1, where 14 terms reach 1e-17.
_SQUARINGS = 20
_TERMS = 14


def phi_functions(a: Float[Array, "... n n"], order: int = 3) -> list[Float[Array, "... n n"]]:
    """[phi_0(a), ..., phi_order(a)] of square matrices, phi_0 = exp and
    phi_{k+1}(a) = a^{-1} (phi_k(a) - I / k!), computed without that cancelling difference:
    they are the top block row of the exponential of the block matrix
    [[a, I, 0, ...], [0, 0, I, ...], ..., [0, ..., 0]] (Saad 1992, Sidje 1998)."""
    n = a.shape[-1]
    size = n * (order + 1)
    m = jnp.zeros(a.shape[:-2] + (size, size), a.dtype).at[..., :n, :n].set(a)
    for k in range(order):
        m = m.at[..., k * n:(k + 1) * n, (k + 1) * n:(k + 2) * n].set(jnp.eye(n, dtype=a.dtype))
    # d = exp(x) - I, squared as (I + d)^2 - I = d (d + 2I): the identity's rounding never
    # enters, so 20 squarings of a matrix close to I keep its small part accurate.
    x = m / 2.0**_SQUARINGS
    term = x
    d = x
    for i in range(2, _TERMS):
        term = term @ x / i
        d = d + term
    for _ in range(_SQUARINGS):
        d = d @ d + 2 * d
    e = d + jnp.eye(size, dtype=a.dtype)
    return [e[..., :n, k * n:(k + 1) * n] for k in range(order + 1)]


def modal_generators(omega: Float[Array, " modes"], zeta: Float[Array, " modes"]
                     ) -> Float[Array, "modes 2 2"]:
    """Each mode's free-vibration matrix L_n acting on (q_n, q_dot_n)."""
    zero, one = jnp.zeros_like(omega), jnp.ones_like(omega)
    return jnp.stack([jnp.stack([zero, one], -1),
                      jnp.stack([-omega**2, -2 * zeta * omega], -1)], -2)


def etd_coefficients(generators: Float[Array, "modes 2 2"], h):
    """The matrices of one ETDRK4 step of length h, per mode (modes, 2, 2), each paired with
    its value for L = 0 (classical RK4's, what the vehicles and TMDs get): e^{hL/2} (1),
    (h/2) phi_1(hL/2) (h/2), e^{hL} (1), and the weights of the stage forcings in the update:
    h (phi_1 - 3 phi_2 + 4 phi_3) (h/6) for stage 1, 2 h (phi_2 - 2 phi_3) (h/3) for the sum
    of stages 2 and 3, h (4 phi_3 - phi_2) (h/6) for stage 4; phi_k of hL."""
    p_half = phi_functions(generators * (h / 2))
    p = phi_functions(generators * h)
    return ((p_half[0], 1.0), ((h / 2) * p_half[1], h / 2), (p[0], 1.0),
            (h * (p[1] - 3 * p[2] + 4 * p[3]), h / 6), (2 * h * (p[2] - 2 * p[3]), h / 3),
            (h * (4 * p[3] - p[2]), h / 6))
