r"""The harmonic string (case ii, ``Omega = pi + eps delta``) to O(eps^2), evaluated with numpy.

The engine (:mod:`perturb.continuum.second_order_chain`) derives, for a symbolic mode ``k``, the first-order
chain ``dA_k/dtau = p(k) e^{-i delta tau} A_{k+1} + q(k) e^{i delta tau} A_{k-1} + r(k) A_k``, the
particular parts ``P_{k,s}(xi)`` of ``w_1`` (harmonic ``z^{k+s}``, ``z = e^{i pi t}``; ``P_{1,-1}`` the
harmonic ``z^0``), the second-order chain ``c_s(k)`` (``s = -2..2``, row 1 with ``conj(A_1)``) and the
O(eps) velocity operator ``V[w] = v(xi) w_xi`` of the data.  A generated module prints them as small
functions and hands them to :class:`HarmonicField`; everything numerical happens here.

**The field.**  Reconstituted, ``Ahat = A + eps B`` obeys ``dAhat/dtau = (M_1 + eps M_2) Ahat`` to
O(eps^2); in the gauge ``Ahat_k = e^{i k delta tau} C_k`` the coefficients are constant.  Split
``B = B^h + B^f``: ``B^h = exp(tau M_1) B(0)`` carries the free waves of ``w_1`` (every mode,
``|B_n(0)| ~ 1/n^2``: the kink of the exact solution), and ``Atilde = A + eps B^f =
exp(tau (M_1 + eps M_2)) A(0)`` only the data's finite modes.  Then, with ``phi = delta tau + pi t``,

.. math::
    u_2 = \sum_k 2\mathrm{Re}[C_k e^{ik\phi}] \sin k\pi\xi
          + \varepsilon \sum_{k,s} 2\mathrm{Re}[C_k e^{i(k+s)\phi} P_{k,s}(\xi)]
          + \varepsilon\, \mathrm{Im}[S_B(w_+) - S_B(w_-)],\qquad \xi = x/l(t),

* ``C = exp(tau G) C(0)`` on ``k <= N`` (``G`` the real form of ``M_1 + eps M_2`` with row 1's
  ``conj(C_1)``; :class:`TruncatedChain`).  The chain is conservative: with ``d_k`` from
  ``d_{k+1}^2/d_k^2 = -M_{k,k+1}/conj(M_{k+1,k})`` (``d_k = sqrt(k)`` here) ``D (M_1 + eps M_2) D^{-1}`` is
  skew-Hermitian, and the phases ``i^k`` make ``i`` times it real symmetric (both checked from the numbers,
  not assumed; every step on the five diagonals, :class:`Banded`): one real ``eigh`` of the pentadiagonal
  ``N x N`` matrix, and row 1's ``conj(C_1)`` (a rank-two
  perturbation of the doubled system) by its secular equation, each root the fixed point next to its pole
  (checked: residuals, distinct roots, ``C(0)`` reproduced; the dense ``eig`` of the ``2N`` real form, 15x
  slower, when a check fails).  Then ``C_k = (i^k/d_k) (Q y)_k`` with ``y_j = c_j e^{lambda_j tau}`` plus
  the conjugate-coupling terms on the few eigenvectors with mode-1 content: two real products per block of
  times (:meth:`TruncatedChain.blocks`).  Outside the band ``|alpha| > 2`` the amplitudes decay
  geometrically in ``k``: ``N`` is doubled from a start until the modes above ``7N/8`` (:data:`MARGIN`) carry at
  most a quarter of ``tol = TRUNCATION eps^2 sum_k |A_k(0)|`` of the field (weights ``2(1 + eps sum_s
  max|P_{k,s}|)``, at up to 64 sampled tau per unit tau; :data:`MAX_MODES` at most), and only the modes
  with the tail beyond them above ``tol/2`` are summed (:meth:`HarmonicField.truncated`).  The start is the ``N``
  at which the first-order chain's exact amplitudes (its closed mode sum at the sampled tau where its Möbius
  map spreads most) pass the same test, ``max(64, 2J + 16)`` at least: the doubling then usually stops at
  once (the second-order amplitudes differ by O(eps)).  Inside the band
  (``|alpha| <= 2``) the first-order chain carries the energy to modes ``~ e^{2 lambda tau}``: refused unless
  ``band=True``, then the same check decides ``N`` (it refuses by name when it is not met).  The mode
  spreading of the elliptic flow is multiplicative (mode ``j`` reaches modes ``~ j/ln(1/|C/D|)``), so data
  in many modes need many: a_k = 1/k^2 in 32 modes at alpha = 3, eps = 0.02 keeps 217 of N = 256;
* the modal sum on a tensor grid grouped by its time factors (:meth:`HarmonicField._modal_groups`: ``re``,
  ``im cos phi``, ``re sin phi`` against the rows of ``sin(k pi xi)`` and the real and imaginary parts of
  ``P_{k,s}``, printed by the generated module in real arithmetic): one matrix product per block of times;
* the free waves by the chain's closed mode sum (``ChainSolution.mode_sum_formula``, ``k c_k = 1``,
  ``nu = 2``, ``kappa = 0``): ``sum_k B^h_k zeta^k = S_B(Phi_tau(e^{i delta tau} zeta)) - S_B(B/D)``,
  ``w_+- = Phi_tau(e^{i (phi +- pi xi)})``, ``S_B(zeta) = sum_n B_n(0) zeta^n``.  The chain's Möbius map
  is in SU(1,1) (checked; ``D = conj(A)``, ``C = conj(B)``), so it maps the unit circle to itself:
  ``arg Phi(u) = arg u + 2 arg A + 2 atan(Im w/Re w)``, ``w = conj(A)(A + B conj(u))``, ``Re w > 0``
  (an arithmetic atan: half-angle steps and the Taylor series, :func:`_atan_small`; on a tensor grid
  ``atan = arg(1 + rho e^{i(psi -+ pi xi)}) = Im sum_m (-1)^{m+1} rho^m e^{im(psi -+ pi xi)}/m``,
  ``rho = |B|/|A| < 1``, as two matrix products over the harmonics of ``pi xi``, tail bound :data:`ANGLE_TAIL`
  or less (a quarter of the table's bound at most, :meth:`FreeWaveTable.angle_error`),
  :func:`_atan_series`), and only ``Im S_B`` on the circle is needed (:class:`FreeWaveTable`), evaluated in
  blocks of :data:`FREE_BLOCK` points.

**The free-wave data.**  ``w_1(xi, 0) = 0`` and ``d_T0 w_1 + d_tau w_0 = V[w_0]`` at ``t = 0`` give
``B_n(0) = -s_n(G) - i s_n(H)/(n pi)``, ``s_n(f) = int_0^1 f sin(n pi xi) dxi``, with ``G`` the particular
part of ``w_1`` at ``t = 0`` and ``H = V[w_0] - d_tau w_0 - d_T0 w_1^{part}``.  Writing
``H = H(0)(1 - xi) + H(1) xi + h``: ``B_n = (c_e + c_o (-1)^n)/(n(n+1)) + R_n``,
``c_e = -i H(0)/pi^2``, ``c_o = i H(1)/pi^2``, ``R_n = O(n^{-3})`` computed from the trapezoid sine transform
(FFT) of ``G`` and ``h`` on :data:`FREE_MODES` ``x 2`` intervals (aliasing error ``O(L^{-3})`` per
coefficient: the odd extensions of ``G`` and ``h`` are ``C^1``).  ``G`` and ``H`` are entire in ``xi``, of
exponential type ``(J + 1) pi`` (data in ``J`` modes): they are evaluated on a coarse grid of spacing ``h_c``
with ``(J + 2) pi h_c <= 0.25`` (and :data:`UPSAMPLE_PAD` points beyond each end) and upsampled by
``2 UPSAMPLE_PAD``-point Lagrange interpolation (error about ``1.3e-5 ((J + 2) pi h_c)^14 max|f|``, checked
against direct values at :data:`UPSAMPLE_CHECKS` points to 1e-11).  The ``1/(n(n+1))`` tail is summed in closed
form: ``E(zeta) = sum_n zeta^n/(n(n+1)) = 1 + (1 - zeta) log(1 - zeta)/zeta``.

**The table.**  ``Im S_B`` at ``Q = 2 FREE_MODES`` points of the circle (one inverse FFT of ``R_n`` plus
``E`` at the nodes), linear interpolation, and in the :data:`NEAR` cells around the logarithmic points
``zeta = +-1`` of ``E`` the interpolation error of ``E`` replaced by ``E`` itself.  Bound (``M`` =
FREE_MODES, ``h = 2 pi/Q``, ``R_3 = max_n n^3 |R_n|``): truncation ``R_3/(2 M^2)``, interpolation of the
``R`` part ``h^2/8 sum_n n^2 |R_n| <= h^2 R_3 (1 + ln M)/8``, of ``E`` outside the near cells
``(|c_e| + |c_o|) h/(8 NEAR)``: with the defaults about ``2e-7 R_3 + 7.5e-7 (|c_e| + |c_o|)`` in ``S_B``
(``R_3 = 4.5``, ``|c_o| = 1`` for mode-1 data at alpha = 3: 1.6e-6), twice that times ``eps`` in the field (the
table is built for ``eps Im S_B``, so :meth:`FreeWaveTable.bound` already carries the ``eps``; two lookups per
point), plus on a tensor grid the Möbius-angle series' share ``2 angle_error(2 tail)``, at most a quarter of the
table's share (:data:`ANGLE_TAIL`, :meth:`FreeWaveTable.angle_error`); ``HarmonicField.free_bound`` holds the sum
after a call: at ``eps = 0.005`` some 1e-8, three orders below ``eps^2``.

On a tensor grid the Möbius angles are summed directly in table cells (:func:`_cell_series`, :func:`_cell_rows`)
and both lookups of a block are done at once in buffers reused block by block (:meth:`FreeWaveTable.difference`).

Memory: blocks of times (tensor grids of ``xi`` and ``t``, :data:`TIME_BLOCK_BYTES` of temporaries, the block's
buffers allocated once per call: fresh pages cost more than the arithmetic on them) or of points,
:data:`BLOCK_BYTES` at a time.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable

import numpy as np

from .field import _cis, _powers, _powers_shape, _trig_table, check_data, check_modes
from .spectral import exp_flow

__all__ = ["FREE_MODES", "MAX_MODES", "NEAR", "Banded", "FreeWaveTable", "HarmonicField", "TruncatedChain", "exp_table",
           "free_wave_data", "sine_coefficients"]

#: the truncated chain's margin: its modes above ``N - N/MARGIN`` must carry at most a quarter of the tolerance.  The
#: error this leaves in the kept modes (against the chain on twice as many modes, weighted as the tail), measured on
#: alpha = 2.2, 2.5, 3, 5, eps = 0.04, 0.02, 0.005, data in 1 and 32 modes: at most 3.4e-4 of the tolerance with
#: MARGIN = 8 (1e-5 with 4, 1.7e-3 with 16); ``test_the_truncation_margin_leaves_the_kept_modes_exact`` asserts 1e-3
#: (it fails at MARGIN = 16)
MARGIN = 8
#: the largest tail (radians) of the free waves' Möbius-angle series on tensor grids; smaller when the table's
#: error bound asks for it (:meth:`FreeWaveTable.angle_error`: the series then costs at most a quarter of it)
ANGLE_TAIL = 1e-8
#: modes of the free-wave data resolved by the FFT (the table has 2 x this many points)
FREE_MODES = 1 << 13
#: cells around zeta = +-1 where the closed tail E is evaluated exactly
NEAR = 64
#: the most modes of the truncated chain
MAX_MODES = 1024
#: the truncated chain's N: its amplitudes change by at most this times eps^2 sum|A(0)| from N to 2N
TRUNCATION = 1e-3
#: bytes per block of evaluation
BLOCK_BYTES = 1 << 25
#: bytes the tensor-grid path holds per (position, kept mode), with a margin: the six grouped modal rows (48),
#: the angle series' harmonics and the block buffers; above ``4 BLOCK_BYTES`` in all, a tensor grid goes through
#: the scattered path
TENSOR_BYTES_PER_ENTRY = 200
#: bytes of temporaries per block of times on a tensor grid (small blocks: the allocator reuses their memory
#: from block to block; fresh pages cost more than the arithmetic on them)
TIME_BLOCK_BYTES = 1 << 22
#: positions per block of rows when a 2-D grid of positions is checked for a tensor grid
GRID_BLOCK = 1 << 16
#: points per block of the free waves' elementwise arithmetic (temporaries that stay in cache)
FREE_BLOCK = 1 << 15
#: (mode, point) entries per call of the printed particular parts (its complex temporaries stay in cache)
PARTICULAR_BLOCK = 1 << 13
#: half the stencil of the free-wave data's upsampling (Lagrange interpolation on 2 x this many points)
UPSAMPLE_PAD = 7
#: direct evaluations that check the upsampled free-wave data
UPSAMPLE_CHECKS = 16


def _fail(fname: str, msg: str) -> None:
    raise ValueError(f"{fname}(): {msg}")


#: Taylor coefficients (-1)^n/(2n+1) of atan(t)/t, n = 0..7: after two half-angle reductions t <= tan(pi/16),
#: where the first term left out, 4 t^17/17, is below 4e-13 (the angle's error: it moves S_B by far less than
#: the table's own bound)
_ATAN = tuple((-1.0) ** n / (2 * n + 1) for n in range(8))


def sine_coefficients(f: np.ndarray, count: int) -> np.ndarray:
    """``s_n = int_0^1 f sin(n pi xi) dxi``, ``n = 1..count``, by the trapezoid rule on the samples
    ``f[m] = f(m/L)``, ``m = 0..L`` (``f(0) = f(1) = 0``; one real FFT of the odd extension)."""
    L = f.size - 1
    if count >= L:
        raise ValueError(f"sine_coefficients: {count} coefficients need more than {L} intervals")
    y = np.concatenate([f[:L], [0.0], -f[L - 1:0:-1]])
    y[0] = 0.0
    Y = np.fft.rfft(y)
    return -Y.imag[1:count + 1] / (2 * L)


def _tail_sum(zeta: np.ndarray) -> np.ndarray:
    """``E(zeta) = sum_{n>=1} zeta^n/(n(n+1)) = 1 + (1 - zeta) log(1 - zeta)/zeta`` on ``|zeta| <= 1``
    (``E(1) = 1``)."""
    zeta = np.asarray(zeta, dtype=complex)
    one = zeta == 1
    w = np.where(one, 0.5, 1 - zeta)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 1 + w * np.log(w) / np.where(zeta == 0, 1, zeta)
    out = np.where(zeta == 0, 0, out)
    return np.where(one, 1.0 + 0j, out)


def _tail_circle(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(Re E, Im E)`` at ``zeta = e^{i theta}``, ``0 <= theta < 2 pi`` (:func:`_tail_sum` on the unit circle, in
    real arithmetic): with ``s = sin(theta/2)``, ``1 - zeta = 2 s e^{i (theta - pi)/2}`` and ``(1 - zeta)/zeta =
    -2 s^2 - i sin theta``, so ``E = 1 + (-2 s^2 - i sin theta)(ln(2 s) + i (theta - pi)/2)`` (``E(1) = 1``: ``s``
    floored at 1e-300, where ``s^2 ln s`` and ``s ln s`` vanish in floating point)."""
    half = 0.5 * theta
    s = np.maximum(np.sin(half), 1e-300)
    sin = 2 * s * np.cos(half)
    lr, li = np.log(2 * s), half - 0.5 * np.pi
    s2 = -2 * s * s
    return 1 + s2 * lr + sin * li, s2 * li - sin * lr


@functools.cache
def _tail_nodes(Q: int) -> np.ndarray:
    """``E(zeta_j)`` at the nodes ``zeta_j = e^{2 pi i j/Q}`` (read-only; the same for every table of ``Q`` points)."""
    E = _tail_sum(np.exp(2j * np.pi * np.arange(Q) / Q))
    E.flags.writeable = False
    return E


def free_wave_data(G: np.ndarray, H: np.ndarray, count: int) -> tuple[np.ndarray, complex, complex]:
    """``(R, c_e, c_o)`` of ``B_n(0) = -s_n(G) - i s_n(H)/(n pi) = (c_e + c_o (-1)^n)/(n(n+1)) + R_n``
    (module docstring) from the samples of ``G``, ``H`` at ``m/L``, ``m = 0..L``."""
    L = G.size - 1
    xi = np.arange(L + 1) / L
    H0, H1 = float(H[0]), float(H[-1])
    h = H - (H0 * (1 - xi) + H1 * xi)
    h[0] = h[-1] = 0.0
    n = np.arange(1, count + 1, dtype=float)
    sgn = np.where(np.arange(1, count + 1) % 2 == 0, 1.0, -1.0)
    ce, co = -1j * H0 / np.pi**2, 1j * H1 / np.pi**2
    R = (-sine_coefficients(G, count) - 1j * sine_coefficients(h, count) / (n * np.pi)
         + (ce + co * sgn) / (n * n * (n + 1)))
    return R, complex(ce), complex(co)


class FreeWaveTable:
    """``Im S_B(e^{i Theta})`` for ``S_B(zeta) = sum_n B_n zeta^n``, ``B_n = (c_e + c_o (-1)^n)/(n(n+1)) + R_n``
    (``R`` given for ``n = 1..M``): a table of ``Q = 2M`` points, linear interpolation, ``E`` exact near
    ``zeta = +-1`` (module docstring; :meth:`bound` the error bound)."""

    def __init__(self, R: np.ndarray, ce: complex, co: complex) -> None:
        M = R.size
        Q = 2 * M
        if M < 2 * NEAR or M & (M - 1):
            raise ValueError(f"FreeWaveTable: the number of modes {M} must be a power of two >= {2 * NEAR}")
        coef = np.zeros(Q, dtype=complex)
        coef[1:M + 1] = R
        S = Q * np.fft.ifft(coef)
        self.E = None
        if ce != 0 or co != 0:
            E = _tail_nodes(Q)                                        # E(-zeta_j) = E(zeta_{j + Q/2})
            S += ce * E + co * np.roll(E, -(Q // 2))
            self.E = np.append(E, E[0])
            cell = np.arange(Q)
            self.near = np.zeros(Q, dtype=np.uint8)
            if ce != 0:
                self.near[((cell + NEAR) & (Q - 1)) < 2 * NEAR] = 1
            if co != 0:
                self.near[((cell - (Q // 2 - NEAR)) & (Q - 1)) < 2 * NEAR] = 2
        self.table = np.append(S.imag, S.imag[0])
        self.slope = np.diff(self.table)
        self._pairs = np.stack([self.table[:-1], self.slope], axis=1)     # one gather per point
        self.Q, self.M, self.ce, self.co = Q, M, ce, co
        n = np.arange(1, M + 1, dtype=float)
        self.R3 = float(np.max(np.abs(R) * n**3)) if M else 0.0
        self.R1 = float(np.sum(np.abs(R) * n)) if M else 0.0          # the Lipschitz constant of Im sum R_n zeta^n

    def bound(self) -> float:
        """The error bound of :meth:`__call__` (module docstring)."""
        h = 2 * np.pi / self.Q
        return (self.R3 / (2 * self.M**2) + h * h * self.R3 * (1 + np.log(self.M)) / 8
                + (abs(self.ce) + abs(self.co)) * h / (8 * NEAR))

    def angle_error(self, delta: float) -> float:
        """A bound of ``|Im S_B(e^{i(Theta + d)}) - Im S_B(e^{i Theta})|`` for ``|d| <= delta`` (an error of the angles
        passed to the table): ``delta sum_n n |R_n|`` for the ``R`` part, and for the closed tail, whose derivative
        ``sum_n zeta^n/(n + 1) = -(log(1 - zeta) + zeta)/zeta`` is at most ``ln(pi/(2 theta)) + 2 + pi/2`` at the
        distance ``theta`` from its logarithmic point (``2 sin(theta/2) >= 2 theta/pi``), the integral of that over
        ``delta``: ``(|c_e| + |c_o|) delta (ln(pi/(2 delta)) + 3 + pi/2)``."""
        if delta <= 0:
            return 0.0
        return delta * self.R1 + (abs(self.ce) + abs(self.co)) * delta * (max(np.log(np.pi / (2 * delta)), 0.0)
                                                                           + 3 + np.pi / 2)

    def __call__(self, Theta: np.ndarray) -> np.ndarray:
        """``Im S_B(e^{i Theta})``."""
        return self.at_cells(Theta * (self.Q / (2 * np.pi)))

    def at_cells(self, s: np.ndarray) -> np.ndarray:
        """``Im S_B(e^{2 pi i s/Q})`` (``s`` in table cells; overwritten)."""
        Q = self.Q
        jf = np.floor(s)
        s -= jf                                     # the fraction within the cell
        j = jf.astype(np.intp)
        j &= Q - 1                                  # Q is a power of two: j mod Q, also for j < 0
        g = np.take(self._pairs, j, axis=0, mode="clip")   # j in [0, Q): "clip" only skips the bounds check
        out = g[..., 1] * s
        out += g[..., 0]
        if self.E is not None:
            flat = out.reshape(-1)                     # out is a new contiguous array: a view
            self._near(flat, j.reshape(-1), s.reshape(-1))
        return out

    def workspace(self, n: int) -> dict:
        """Buffers for :meth:`difference` of up to ``n`` points (allocated once, reused block by block)."""
        return {"c": np.empty(2 * n), "j": np.empty(2 * n, dtype=np.intp), "g": np.empty((2 * n, 2)),
                "v": np.empty(2 * n), "f": np.empty(2 * n, dtype=np.uint8)}

    def difference(self, U: np.ndarray, V: np.ndarray, work: dict, positive: bool = False,
                   out: np.ndarray | None = None, add_to: np.ndarray | None = None) -> np.ndarray:
        """``at_cells(U - V) - at_cells(U + V)`` (the free waves from :func:`_cell_rows`; ``U``, ``V`` not modified),
        both lookups at once in the buffers ``work`` of :meth:`workspace`: no temporaries per block.
        ``positive``: ``U -+ V > 0`` is known (then the cell is the truncation, no ``floor``); ``out``: a contiguous
        array of ``U.size`` entries for the result; ``add_to``: an array of ``U``'s shape the result is added to
        (in place, and returned; ``out`` is then not used)."""
        n = U.size
        c, j, g, v = work["c"][:2 * n], work["j"][:2 * n], work["g"][:2 * n], work["v"][:2 * n]
        u, w = U.reshape(-1), V.reshape(-1)
        np.subtract(u, w, out=c[:n])
        np.add(u, w, out=c[n:])
        if positive:
            np.copyto(j, c, casting="unsafe")       # truncation = floor for c > 0
            c -= j                                  # the fraction within the cell
        else:
            jf = np.floor(c)
            c -= jf
            np.copyto(j, jf, casting="unsafe")
        j &= self.Q - 1
        np.take(self._pairs, j, axis=0, out=g, mode="clip")  # j in [0, Q): "clip" skips the bounds check (1.5x)
        np.multiply(g[:, 1], c, out=v)
        v += g[:, 0]
        if self.E is not None:
            self._near(v, j, c, work["f"][:2 * n])
        if add_to is not None:
            if not add_to.flags.c_contiguous:
                raise ValueError("FreeWaveTable.difference: add_to must be C-contiguous")
            acc = add_to.reshape(-1)                # a view of add_to
            acc += v[:n]
            acc -= v[n:]
            return add_to
        res = np.subtract(v[:n], v[n:], out=None if out is None else out.reshape(-1)[:n])
        return res.reshape(U.shape)

    def _near(self, out: np.ndarray, j: np.ndarray, s: np.ndarray, flags: np.ndarray | None = None) -> None:
        """``out`` corrected in the cells within NEAR of ``zeta = 1`` (flag 1, when ``c_e != 0``) or ``-1`` (flag 2,
        when ``c_o != 0``): the interpolated closed tail ``E`` replaced by ``E`` itself (``j`` the cells, ``s`` the
        fractions, flat, ``out`` flat and written in place; the flags found by one gather and, being rare, eight at
        a time)."""
        Q = self.Q
        h = 2 * np.pi / Q
        flags = (np.take(self.near, j, mode="clip") if flags is None
                 else np.take(self.near, j, out=flags, mode="clip"))
        if flags.size % 8 == 0 and flags.flags.c_contiguous:
            words = np.flatnonzero(flags.view(np.uint64))
            idx = (words[:, None] * 8 + np.arange(8)).ravel()
            idx = idx[flags[idx] != 0]
        else:
            idx = np.flatnonzero(flags)
        if not idx.size:
            return
        jn, fn, one = j[idx], s[idx], flags[idx] == 1
        cell = (jn + np.where(one, 0, Q // 2)) & (Q - 1)      # E(+-zeta) at the cell's nodes
        e0, e1 = self.E[cell], self.E[cell + 1]
        er, ei = _tail_circle(h * (cell + fn))              # E(+-zeta) itself, in real arithmetic
        er -= e0.real * (1 - fn) + e1.real * fn
        ei -= e0.imag * (1 - fn) + e1.imag * fn
        c = np.where(one, self.ce, self.co)
        out[idx] += c.real * ei + c.imag * er


class TruncatedChain:
    r"""``C(tau) = exp(tau G) C(0)`` for ``C' = M C + K conj(C)`` on ``N`` modes (``G`` the real form).

    **The structured decomposition** (used when its checks hold; module docstring).  With
    ``d_1 = 1``, ``d_{k+1}^2/d_k^2 = -M_{k,k+1}/conj(M_{k+1,k})`` (real and positive, checked) the weighted
    ``W = D M D^{-1}`` is skew-Hermitian (checked to 1e-12), and with the phases ``ph_{k+1}/ph_k`` that make
    ``i W_{k,k+1} conj(ph_k) ph_{k+1}`` real, ``H_r = conj(ph) (i W) ph`` is real symmetric (checked): one
    real ``eigh`` ``H_r = Q diag(theta) Q^T`` (residual checked) gives ``M = V diag(Lambda) V^{-1}``,
    ``V = D^{-1} ph Q``, ``Lambda = -i theta``.  The conjugate coupling must be ``K = kappa e_1 e_1^T``
    (row 1's ``conj(C_1)``); in ``y = V^{-1} C`` it reads ``y' = Lambda y + kappa' q q^T conj(y)``,
    ``q = Q_{1,:}`` (real), ``kappa' = kappa conj(ph_1)^2``: the doubled matrix
    ``[[Lambda, kappa' q q^T], [conj(kappa') q q^T, conj(Lambda)]]`` is diagonal plus rank two.  Its
    eigenvalues solve the secular equation ``|kappa'|^2 f(lam) g(lam) = 1``, ``f = sum_l q_l^2/(lam - Lambda_l)``,
    ``g = sum_l q_l^2/(lam - conj(Lambda_l))``; the root next to ``Lambda_j`` is the fixed point of
    ``lam = Lambda_j + q_j^2 X_j``, ``X_j = |kappa'|^2 g/(1 - |kappa'|^2 f_j g)`` (``f_j``: ``f`` without the
    term ``l = j``), with the eigenvectors ``y_j = 1``, ``y_l = q_j q_l X_j/(lam - Lambda_l)``,
    ``z_l = conj(kappa') q_j (1 + X_j f_j) q_l/(lam - conj(Lambda_l))`` (left: ``kappa'`` for
    ``conj(kappa')``), and their conjugate partners at ``conj(lam)``.  Checked: the fixed point converged, the
    secular residual, the ``2N`` eigenvalues distinct, and the expansion of ``C(0)`` reproduces it (1e-10).
    Eigen-components whose largest contribution ``|c_j| max_k |Q_kj|`` is below 1e-16 of the sum are dropped
    (together below ``N`` 1e-16 of ``C``; data in the low modes reach some 120 of 320 eigenvectors).
    Then ``C = D^{-1} ph (Q y)``, ``y(tau) = E + Y E + conj(Z E)``, ``E_j = c_j e^{lam_j tau}``, ``Y``, ``Z`` the
    eigenvectors' parts beyond ``y_j = 1``.  ``q`` decays fast along the spectrum, and every correction carries
    ``q_j`` (the shifts ``q_j^2``, the entries of ``Y``, ``Z`` ``q_j q_l``): the fixed point and the eigenvector
    parts are computed on the eigenvectors ``S`` with ``|q_j| > 1e-14 max|q|`` (some 35 of 320), the roots outside
    ``S`` one step from their poles, and what that drops is bounded (:func:`_secular`) below 1e-14 ``sum|c|``
    (else every eigenvector is kept).  ``Y``, ``Z`` are folded into four real factors: two real products
    ``rows x N x times`` per call (:meth:`parts`).

    **The dense decomposition** (otherwise): ``eig`` of the real ``2N`` form (checked: ``V Lambda V^{-1} = G``
    to 1e-8), a conjugate pair of eigenvalues summed as twice the real part of one of them.

    ``self.method`` says which was used."""

    def __init__(self, M, K: np.ndarray | None, C0: np.ndarray, fname: str) -> None:
        band = M if isinstance(M, Banded) else Banded.of(M, K)
        self.N = band.N if band is not None else M.shape[0]
        got = _structured(band, C0) if band is not None else None
        if got is not None:
            self.method = "structured"
            lam, c, self._pd, S, Qa, self._Qb, Qc, self._Qd = got
            # the eigen-components that reach the field: |c_j| max_k (|Qa_kj| + |Qc_kj|) above 1e-16 of the sum
            # (the dropped ones change C by less than N 1e-16 of it), and those of S
            imp = np.abs(c) * np.max(np.abs(Qa) + np.abs(Qc), axis=0)
            keep = imp > 1e-16 * float(np.sum(imp))
            keep[S] = True
            idx = np.nonzero(keep)[0]
            pos = np.cumsum(keep) - 1
            self.lam, self.c, self._S = lam[idx], c[idx], pos[S]
            self._Qa, self._Qc = np.ascontiguousarray(Qa[:, idx]), np.ascontiguousarray(Qc[:, idx])
            return
        self.method = "dense"
        if isinstance(M, Banded):
            M, K = M.dense()
        G = np.block([[M.real + K.real, -M.imag + K.imag], [M.imag + K.imag, M.real - K.real]])
        lam, V = np.linalg.eig(G)
        Vi = np.linalg.inv(V)
        err = np.max(np.abs((V * lam) @ Vi - G)) / max(np.max(np.abs(G)), 1.0)
        if not err < 1e-8:
            _fail(fname, f"the truncated second-order chain's matrix is not diagonalised to 1e-8 ({err:.1e}); "
                  "pass another modes=")
        c0 = Vi @ np.concatenate([C0.real, C0.imag])
        # for real G the eigenvalues come in conjugate pairs (eigenvectors and c0 conjugate too)
        up = lam.imag > 0
        keep = up | (lam.imag == 0)
        weight = np.where(up, 2.0, 1.0)[keep]
        self.lam, self.c = lam[keep], (weight * c0[keep])
        self._V = V[:, keep]
        self._flush()

    def _flush(self) -> None:
        """Coefficients below 1e-30 of ``sum|c|`` set to zero (they change ``C`` by less than ``N`` 1e-30 of it, and
        subnormal products would slow the matrix products by orders of magnitude)."""
        self.c = np.where(np.abs(self.c) < 1e-30 * float(np.sum(np.abs(self.c))), 0, self.c)

    def __call__(self, taus: np.ndarray, rows: int | None = None) -> np.ndarray:
        """``C_k(tau)``, ``k = 1..rows`` (default ``N``): complex ``(rows, len(taus))``."""
        f, cr, ci = self.parts(taus, rows)
        return f[:, None] * (cr + 1j * ci)

    def parts(self, taus: np.ndarray, rows: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(f, X, Y)`` with ``C_k(tau) = f_k (X + i Y)_k(tau)``: ``f`` complex ``(rows,)`` (the weights and phases
        ``ph_k/d_k`` of the structured decomposition, ones for the dense one), ``X``, ``Y`` real
        ``(rows, len(taus))``."""
        N = self.N
        rows = N if rows is None else rows
        E = exp_table(self.lam, self.c, taus)
        if self.method == "dense":
            V = self._V[np.r_[0:rows, N:N + rows]]
            Y = V.real @ np.ascontiguousarray(E.real) - V.imag @ np.ascontiguousarray(E.imag)     # Re(V E)
            return np.ones(rows, complex), Y[:rows], Y[rows:]
        S = self._S
        er, ei = E.real.copy(), E.imag.copy()
        X = self._Qa[:rows] @ er
        Y = self._Qc[:rows] @ ei
        if S.size:
            X += self._Qb[:rows] @ ei[S]
            Y += self._Qd[:rows] @ er[S]
        return self._pd[:rows], X, Y


    def blocks(self, taus: np.ndarray, rows: int, step: int) -> Callable:
        """``part(sl)``: :meth:`parts` at ``taus[sl]`` for consecutive blocks of at most ``step`` times (in buffers
        reused from call to call).  On a uniform
        grid of ``taus`` (as :func:`exp_table` decides) ``E_j = c_j e^{lam_j tau_0} e^{lam_j r h}``, the second
        factor one table for every block; the two real products of the structured decomposition with the
        mode-1 parts appended (``[Qa Qb] [Re E; Im E_S]``, ``[Qc Qd] [Im E; Re E_S]``: one product each)."""
        if self.method == "dense":
            return lambda sl: self.parts(taus[sl], rows)
        lam, c, S = self.lam, self.c, self._S
        L, nS = lam.size, S.size
        QX = np.ascontiguousarray(np.hstack([self._Qa[:rows], self._Qb[:rows]]))
        QY = np.ascontiguousarray(np.hstack([self._Qc[:rows], self._Qd[:rows]]))
        fine = None
        T = taus.size
        width = min(step, T)
        h = _uniform_step(taus)
        if h is not None:
            # e^{lam r h}, r = 0..width-1, as powers of e^{lam h} (2 sqrt(width) ulp; see _trig_table)
            fine = np.empty((L, width), dtype=complex)
            fine[:, 0] = 1.0
            if width > 1:
                fine[:, 1:] = _powers(_exp_direct(lam, np.array([h]))[:, 0], width - 1).T
        B, Eb, Xb, Yb = (np.empty((L + nS, width)), np.empty((L, width), dtype=complex), np.empty((rows, width)),
                         np.empty((rows, width)))
        pd = self._pd[:rows]

        def part(sl):
            """``(f, X, Y)`` at ``taus[sl]``; ``X``, ``Y`` are buffers, overwritten by the next call."""
            n = sl.stop - sl.start
            if fine is None:
                E = exp_table(lam, c, taus[sl])
            else:
                E0 = _exp_direct(lam, taus[sl.start:sl.start + 1])[:, 0] * c
                E = np.multiply(E0[:, None], fine[:, :n], out=Eb[:, :n])
            b = B[:, :n]
            b[:L] = E.real
            b[L:] = E.imag[S]
            X = np.matmul(QX, b, out=Xb[:, :n])
            b[:L] = E.imag
            b[L:] = E.real[S]
            return pd, X, np.matmul(QY, b, out=Yb[:, :n])
        return part


def _exp_direct(lam: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """``e^{lam tau}`` at the times ``ts``: ``(len(lam), len(ts))`` by ``cos``, ``sin`` (and ``exp`` of ``Re lam`` where
    it is not zero)."""
    arg = np.outer(lam.imag, ts)
    out = _cis(arg)
    if np.any(lam.real != 0):
        out *= np.exp(np.outer(lam.real, ts))
    return out


def _uniform_step(ts: np.ndarray) -> float | None:
    """The step ``h`` of ``ts`` when ``ts_n = ts_0 + n h`` to 1e-14 of its largest value (at least 64 values), else
    None (the test of :func:`exp_table`, :meth:`TruncatedChain.blocks` and the phases of a tensor grid)."""
    T = ts.size
    if T < 64:
        return None
    h = (ts[-1] - ts[0]) / (T - 1)
    if np.max(np.abs(ts - (ts[0] + h * np.arange(T)))) <= 1e-14 * max(float(np.max(np.abs(ts))), 1e-300):
        return float(h)
    return None


def exp_table(lam: np.ndarray, c: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """``E_j(tau) = c_j e^{lam_j tau}``, complex ``(len(lam), len(taus))``.  On a uniform grid
    ``tau_n = tau_0 + n h`` (to 1e-14 of its largest value: the phases then move by at most ``|lam|`` 1e-14
    ``max|tau|``) as the products ``e^{lam (tau_0 + m b h)} e^{lam r h}``, ``n = m b + r``, ``b ~ sqrt(n)`` (one
    complex multiplication per entry instead of an exponential); else by ``cos``, ``sin`` (and ``exp`` of
    ``Re lam`` where it is not zero)."""
    taus = np.asarray(taus, dtype=float)
    T = taus.size

    def direct(ts):
        return _exp_direct(lam, ts)

    h = _uniform_step(taus)
    if h is not None:
        b = int(np.ceil(np.sqrt(T)))
        m = -(-T // b)
        coarse = direct(taus[0] + h * b * np.arange(m)) * c[:, None]
        fine = direct(h * np.arange(b))
        return (coarse[:, :, None] * fine[:, None, :]).reshape(lam.size, m * b)[:, :T]
    return direct(taus) * c[:, None]


class Banded:
    """A chain matrix ``M`` (``N x N``) by its nonzero diagonals and the conjugate coupling ``K`` by its first row
    (the truncated chain's ``C' = M C + K conj(C)``; ``K`` vanishes outside row 1).  ``diag[s]`` holds
    ``M_{r, r+s}`` in the order of ``numpy.diag(M, s)``; :meth:`dense` gives ``(M, K)``."""

    def __init__(self, N: int, diag: dict[int, np.ndarray], krow: np.ndarray) -> None:
        self.N, self.diag, self.krow = N, {s: np.asarray(d, dtype=complex) for s, d in sorted(diag.items())}, krow

    @classmethod
    def of(cls, M: np.ndarray, K: np.ndarray) -> Banded | None:
        """The diagonals of a dense ``M`` (those with a nonzero entry) and ``K``'s first row; None when ``K`` has
        entries outside its first row (the dense decomposition then)."""
        N = M.shape[0]
        if np.any(K[1:] != 0):
            return None
        r, c = np.nonzero(M)
        return cls(N, {int(s): np.diag(M, s).astype(complex) for s in np.unique(c - r)}, K[0].astype(complex))

    def rows(self, s: int) -> np.ndarray:
        """The rows ``r`` of the entries ``(r, r + s)`` of diagonal ``s``."""
        return np.arange(max(0, -s), self.N - max(0, s))

    def get(self, s: int) -> np.ndarray:
        """Diagonal ``s`` (zeros when absent)."""
        d = self.diag.get(s)
        return np.zeros(self.N - abs(s), dtype=complex) if d is None else d

    def dense(self) -> tuple[np.ndarray, np.ndarray]:
        M = np.zeros((self.N, self.N), dtype=complex)
        for s, d in self.diag.items():
            r = self.rows(s)
            M[r, r + s] = d
        K = np.zeros((self.N, self.N), dtype=complex)
        K[0, :self.krow.size] = self.krow[:self.N]
        return M, K


def _structured(band: Banded, C0: np.ndarray):
    """``(lam, c, ph/d, S, Qa, Qb, Qc, Qd)`` of :class:`TruncatedChain`'s structured decomposition (the roots,
    the coefficients, the weights and phases of ``C``, the eigenvectors with mode-1 content and the four real
    factors of :meth:`TruncatedChain.parts`), or None when one of its checks fails (then the dense
    decomposition is used).  Every step on the diagonals of ``M`` (:class:`Banded`): the weighted ``W`` and the
    real symmetric ``H_r`` have the diagonals of ``M``; only ``eigh`` sees the dense ``H_r``."""
    N = band.N
    offs = sorted(set(band.diag) | {-s for s in band.diag})
    Md = {s: band.get(s) for s in offs}
    scale = max(max((float(np.max(np.abs(d))) for d in Md.values() if d.size), default=0.0), 1.0)
    if N < 2 or np.any(band.krow[1:] != 0):
        return None
    up, lo = Md.get(1, np.zeros(N - 1, complex)), Md.get(-1, np.zeros(N - 1, complex))
    if np.any(lo == 0):
        return None
    ratio = -up / np.conj(lo)
    if not (np.all(np.isfinite(ratio)) and np.all(np.abs(ratio.imag) <= 1e-13 * np.abs(ratio))
            and np.all(ratio.real > 0)):
        return None
    d = np.sqrt(np.concatenate([[1.0], np.cumprod(ratio.real)]))
    if not (np.all(np.isfinite(d)) and np.all(d > 0)):
        return None
    rows = {s: band.rows(s) for s in offs}
    W = {s: (d[rows[s]] * Md[s]) / d[rows[s] + s] for s in offs}
    wmax = max(float(np.max(np.abs(w))) for w in W.values() if w.size)
    # W + W^H = 0: diag(W, s)[r] = W_{r, r+s}, diag(W, -s)[r] = W_{r+s, r}
    if not max(float(np.max(np.abs(W[s] + np.conj(W[-s])))) for s in offs if W[s].size) <= 1e-12 * max(wmax, 1.0):
        return None
    off = 1j * W[1]
    rot = np.where(off == 0, 1.0, np.exp(-1j * np.angle(off)))
    ph = np.concatenate([[1j], 1j * np.cumprod(rot)])            # ph_1 = i (any unit phase works)
    Hc = {s: (np.conj(ph)[rows[s]] * (1j * W[s])) * ph[rows[s] + s] for s in offs}
    hs = max(max(float(np.max(np.abs(h))) for h in Hc.values() if h.size), 1.0)
    if not max(float(np.max(np.abs(h.imag))) for h in Hc.values() if h.size) <= 1e-12 * hs:
        return None
    Hd = {s: 0.5 * (Hc[s].real + Hc[-s].real) for s in offs}
    Hr = np.zeros((N, N))
    for s in offs:
        Hr[rows[s], rows[s] + s] = Hd[s]
    theta, Q = np.linalg.eigh(Hr)
    res = -(Q * theta)                                            # Hr Q - Q theta, on the diagonals of Hr
    for s in offs:
        res[rows[s]] += Hd[s][:, None] * Q[rows[s] + s]
    if not np.max(np.abs(res)) <= 1e-11 * hs:
        return None
    Lam = -1j * theta
    q = Q[0].copy()
    kap = complex(band.krow[0]) * np.conj(ph[0]) ** 2
    y0 = Q.T @ (np.conj(ph) * d * C0)
    c = y0.astype(complex)
    lam = Lam.astype(complex)
    S = np.zeros(0, dtype=np.intp)
    YS = ZS = np.zeros((0, 0), complex)
    if kap != 0:
        got = None
        for thr in (1e-14 * float(np.max(np.abs(q))), -1.0):
            got = _secular(Lam, theta, q, kap, y0, scale, np.nonzero(np.abs(q) > thr)[0])
            if got is not False:
                break
        if got is None or got is False:
            return None
        lam, c, S, YS, ZS = got
    # X + i Y = Q y, y = E + YS E_S + conj(ZS E_S) on S: X = Qa Re E + Qb Im E_S, Y = Qc Im E + Qd Re E_S
    QS = Q[:, S]
    Qa, Qc = Q.copy(), Q.copy()
    Qa[:, S] += QS @ (YS.real + ZS.real)
    Qc[:, S] += QS @ (YS.real - ZS.real)
    Qb = -QS @ (YS.imag + ZS.imag)
    Qd = QS @ (YS.imag - ZS.imag)
    return lam, c, ph / d, S, Qa, Qb, Qc, Qd


def _secular(Lam, theta, q, kap, y0, scale, S):
    """The roots, coefficients and eigenvector parts of the doubled system ``y' = Lambda y + kappa' q q^T
    conj(y)`` (:class:`TruncatedChain`), computed on the eigenvectors ``S`` with mode-1 content: the roots of
    ``j in S`` by the fixed point (sums over every ``l``), the others one step from their poles (sums over ``S``:
    ``|q_l|`` outside is below 1e-14 ``max|q|``), the eigenvector parts ``y^(j)_l``, ``z^(j)_l`` on ``S x S``.
    What it drops (``|y^(j)_l|, |z^(j)_l| <= |q_j| |q_l| (|X_j| + |kappa'| |1 + X_j f_j|)/dist`` for ``j`` or
    ``l`` outside ``S``) is bounded, times ``|c_j|``, and must stay below 1e-14 ``sum|c|``, else False (then
    the caller takes ``S`` = every eigenvector).  None when a check of the decomposition fails."""
    N = Lam.size
    k2 = abs(kap) ** 2
    q2 = q * q
    aq = np.abs(q)
    inS = np.zeros(N, bool)
    inS[S] = True
    o = np.nonzero(~inS)[0]
    LS, q2S = Lam[S], q2[S]
    lamS = LS.copy()
    diag = S[:, None] == np.arange(N)[None, :]
    for _ in range(40):
        Rf = 1.0 / np.where(diag, np.inf, lamS[:, None] - Lam[None, :])
        fj = Rf @ q2
        g = (1.0 / (lamS[:, None] - np.conj(Lam)[None, :])) @ q2
        X = k2 * g / (1 - k2 * fj * g)
        new = LS + q2S * X
        change = np.max(np.abs(new - lamS)) if S.size else 0.0
        lamS = new
        if change <= 1e-15 * scale:
            break
    else:
        return None
    Rf = 1.0 / np.where(diag, np.inf, lamS[:, None] - Lam[None, :])
    fj = Rf @ q2
    Rg = 1.0 / (lamS[:, None] - np.conj(Lam)[None, :])
    g = Rg @ q2
    X = k2 * g / (1 - k2 * fj * g)
    # secular residual: (lam - Lambda_j)(1 - k2 f_j g) = q_j^2 k2 g
    if S.size and not np.max(np.abs((lamS - LS) * (1 - k2 * fj * g) - q2S * k2 * g)) <= 1e-12 * scale:
        return None
    lam = Lam.astype(complex)
    lam[S] = lamS
    Xo = fo = np.zeros(0)
    if o.size:
        Ro = 1.0 / (Lam[o][:, None] - LS[None, :])
        Rgo = 1.0 / (Lam[o][:, None] - np.conj(LS)[None, :])
        fo, go = Ro @ q2S, Rgo @ q2S
        Xo = k2 * go / (1 - k2 * fo * go)
        lam[o] = Lam[o] + q2[o] * Xo
    allr = np.concatenate([lam, np.conj(lam)])
    allr = allr[np.argsort(allr.imag)]                      # the roots lie near the imaginary axis
    if not np.min(np.abs(np.diff(allr))) > 1e-9 * scale:
        return None
    # the eigenvector parts on S x S (row j: y^(j)_l - delta_jl, z^(j)_l right, z'^(j)_l left)
    qS = q[S]
    Y1 = (qS * X)[:, None] * qS[None, :] * Rf[:, S]
    s = qS * (1 + X * fj)
    Zt = (np.conj(kap) * s)[:, None] * qS[None, :] * Rg[:, S]
    Zl = (kap * s)[:, None] * qS[None, :] * Rg[:, S]
    norm = 1 + np.sum(Y1 * Y1, axis=1) + np.sum(Zl * Zt, axis=1)
    if S.size and not np.min(np.abs(norm)) > 0.5:
        return None
    c = y0.astype(complex)
    y0S = y0[S]
    c[S] = (y0S + Y1 @ y0S + Zl @ np.conj(y0S)) / norm
    cS = c[S]
    back = cS + Y1.T @ cS + np.conj(Zt.T @ cS)
    if S.size and not np.max(np.abs(back - y0S)) <= 1e-10 * max(float(np.max(np.abs(y0))), 1e-300):
        return None
    if o.size:
        # the dropped parts: rows in S against columns outside S (exact sums), rows outside S against S (exact)
        # and outside S (the nearest pole at least delta away)
        poles = np.sort(np.concatenate([theta, -theta]))
        shift = float(np.max(np.abs(lam - Lam)))
        delta = float(np.min(np.diff(poles))) - 2 * shift if poles.size > 1 else np.inf
        if not delta > 0:
            return False
        # (in the vectors, weighted by |c_j|, and in the coefficients c, weighted by |y0_l|)
        ay = np.abs(y0)
        amp = aq[S] * (np.abs(X) + abs(kap) * np.abs(1 + X * fj))
        RS = np.abs(Rf[:, o]) + np.abs(Rg[:, o])
        rowsS = np.sum(amp * (np.abs(cS) * (RS @ aq[o]) + RS @ (aq[o] * ay[o])))
        ampo = aq[o] * (np.abs(Xo) + abs(kap) * np.abs(1 + Xo * fo))
        Ro_ = np.abs(Ro) + np.abs(Rgo)
        rowso = np.sum(ampo * (np.abs(c[o]) * (Ro_ @ aq[S] + 2 * np.sum(aq[o]) / delta)
                               + Ro_ @ (aq[S] * ay[S]) + 2 * np.sum(aq[o] * ay[o]) / delta))
        if not rowsS + rowso <= 1e-14 * float(np.sum(np.abs(c))):
            return False
    return lam, c, S, Y1.T, Zt.T


class HarmonicField:
    """``u(x, t)`` of the harmonic string to O(eps^2) (module docstring); the callables are the printed
    records of the derivation (parameters as keywords, arrays broadcasting):

    ``length(t, eps, **p)`` ``l(t)``; ``chain(eps, **p)`` the first-order chain's
    :class:`.chain.Chain` (Möbius numbers); ``initial(k, a_k, b_k, eps, **p)`` ``A_k(0)``;
    ``first(k, eps, **p)`` ``(p, q, r)(k)``; ``second(k, eps, **p)`` ``(c_-2, .., c_2)(k)`` (rows
    ``k >= 2``); ``row1(eps, **p)`` ``(c_0, c_1, c_2)`` of row 1; ``conj1(eps, **p)`` ``(d_0, d_1)``, the
    coefficients of ``e^{i(2+s) delta tau} conj(A_{1+s})`` in row 1; ``particular(k, xi, eps, **p)``
    ``(P_{k,-1}, P_{k,0}, P_{k,1})``; ``parts(k, xi, eps, **p)`` (optional) their real and imaginary parts
    ``(Re P_{k,-1}, Im P_{k,-1}, .., Im P_{k,1})`` (real arithmetic for the modal rows); ``tables(k, xi,
    sin_kxi, cos_kxi, eps, **p)`` (optional, with ``table_w``) the same parts from the tables
    ``sin(table_w k xi)``, ``cos(table_w k xi)`` (two trigonometric tables per grid, the sine one shared with the
    modal sum when ``table_w = pi``); ``edge(xi, eps, **p)`` ``P_{1,-1}``; ``velocity(xi, eps, **p)``
    ``v(xi)``; ``detuning`` the name of ``delta``; ``alpha(eps, **p)`` the chain parameter (band);
    ``refuse(t, eps, **p)`` ``((condition, message), ...)``.
    """

    def __init__(self, name: str, *, length: Callable, chain: Callable, initial: Callable, first: Callable,
                 second: Callable, row1: Callable, conj1: Callable, particular: Callable, edge: Callable,
                 velocity: Callable, detuning: str, alpha: Callable, refuse: Callable | None = None,
                 band: bool = False, parts: Callable | None = None, tables: Callable | None = None,
                 table_w: float | None = None) -> None:
        length, chain, initial, first, second, row1, conj1, particular, edge, velocity, alpha, refuse = (
            _keywords(f) for f in (length, chain, initial, first, second, row1, conj1, particular, edge, velocity,
                                   alpha, refuse))
        self.name, self.length, self.chain, self.initial = name, length, chain, initial
        self.first, self.second, self.row1, self.conj1 = first, second, row1, conj1
        self.particular, self.edge, self.velocity = particular, edge, velocity
        self.detuning, self.alpha, self.refuse, self.band = detuning, alpha, refuse, band
        self.parts = _keywords(parts)
        if (tables is None) != (table_w is None) or (table_w is not None and not (np.isfinite(table_w) and table_w)):
            raise ValueError(f"{name}: tables and a finite nonzero table_w come together (got table_w={table_w!r})")
        self.tables, self.table_w = _keywords(tables), (None if table_w is None else float(table_w))
        self.modes_used = None
        self.free_bound = None

    # -- the pieces -----------------------------------------------------------------------------------
    def _part_values(self, kb: np.ndarray, xs: np.ndarray, eps: float, p: dict) -> tuple[list, np.ndarray | None]:
        """``(V, S)``: ``V`` the six real parts ``Re P_{k,-1}, Im P_{k,-1}, .., Im P_{k,1}`` on the grid of the modes
        ``kb`` (rows) and the positions ``xs`` (columns), ``(kb.size, xs.size)`` each (read-only views where
        broadcast), with ``P_{1,-1}`` the edge when ``kb`` starts at mode 1; ``S = sin(k pi xi)`` on the grid when
        the tables gave it (``table_w = pi``), else None."""
        shape, S = (kb.size, xs.size), None
        if self.tables is not None:                 # two trigonometric tables for all the parts
            sin, cos = _trig_table(self.table_w, kb, xs)
            V = [np.broadcast_to(np.asarray(v, dtype=float), shape)
                 for v in self.tables(kb[:, None], xs[None, :], sin, cos, eps, **p)]
            S = sin if self.table_w == np.pi else None
        elif self.parts is not None:                # Re P_{k,-1}, Im P_{k,-1}, .., Im P_{k,1}: real arithmetic
            V = [np.broadcast_to(np.asarray(v, dtype=float), shape)
                 for v in self.parts(kb[:, None], xs[None, :], eps, **p)]
        else:
            V = [getattr(np.broadcast_to(np.asarray(v, dtype=complex), shape), part)
                 for v in self.particular(kb[:, None], xs[None, :], eps, **p) for part in ("real", "imag")]
        if kb.size and kb[0] == 1:                  # P_{1,-1}: the edge
            edge = np.broadcast_to(np.asarray(self.edge(xs, eps, **p), dtype=complex), xs.shape)
            V[0], V[1] = V[0].copy(), V[1].copy()
            V[0][0], V[1][0] = edge.real, edge.imag
        return V, S

    def _vec(self, f, k, eps, p):
        return [np.broadcast_to(np.asarray(c, dtype=complex), k.shape).copy() for c in f(k, eps, **p)]

    def matrices(self, N: int, eps: float, p: dict, order: int) -> tuple[np.ndarray, np.ndarray]:
        """``(M, K)``: gauged ``M_1 + eps M_2`` and the conjugate coupling of row 1 (``order=1``: ``M_1``, 0),
        dense (:meth:`banded` gives their diagonals)."""
        return self.banded(N, eps, p, order).dense()

    def banded(self, N: int, eps: float, p: dict, order: int) -> Banded:
        """:meth:`matrices` by the diagonals ``s = -2..2`` of ``M`` and the first row of ``K``."""
        delta = float(p[self.detuning])
        k = np.arange(1.0, N + 1)
        pk, qk, rk = self._vec(self.first, k, eps, p)
        diag = {0: rk - 1j * k * delta, 1: pk[:-1].copy(), -1: qk[1:].copy()}
        krow = np.zeros(min(N, 2), dtype=complex)
        if order == 2:
            c = self._vec(self.second, k, eps, p)
            for s, cs in zip(range(-2, 3), c):
                # rows r >= 1 (k >= 2) with 0 <= r + s < N; diagonal s holds the rows max(0, -s)..N-1-max(0, s)
                lo, hi = max(1, -s), N - max(0, s)
                if hi <= lo:
                    continue
                d = diag.setdefault(s, np.zeros(N - abs(s), dtype=complex))
                d[lo - max(0, -s):hi - max(0, -s)] += eps * cs[lo:hi]
            for s, cs in enumerate(self.row1(eps, **p)):
                if s < N:
                    d = diag.setdefault(s, np.zeros(N - s, dtype=complex))
                    d[0] += eps * complex(cs)
            for s, ds in enumerate(self.conj1(eps, **p)):
                if s < N:
                    krow[s] = eps * complex(ds)
        return Banded(N, diag, krow)

    def free_data(self, a0: np.ndarray, eps: float, p: dict) -> tuple[np.ndarray, np.ndarray]:
        """``(G, H)`` at ``xi = m/L``, ``m = 0..L``, ``L = 2 FREE_MODES`` (module docstring): evaluated on the
        coarse grid of :func:`_coarse_grid` (a few points beyond the ends too: the records are entire in
        ``xi``) and upsampled by :func:`_upsample`; checked against direct evaluations at
        :data:`UPSAMPLE_CHECKS` points between the coarse nodes (1e-11 of the largest value), else evaluated
        on the whole grid."""
        L = 2 * FREE_MODES
        J = a0.size
        Lc = _coarse_grid(J, L)
        G = H = None
        if Lc < L:
            up = L // Lc
            xc = np.arange(-UPSAMPLE_PAD, Lc + UPSAMPLE_PAD + 1) / Lc
            with np.errstate(all="ignore"):
                Gc, Hc = self._free_fields(a0, eps, p, xc)
                G, H = _upsample(Gc, up), _upsample(Hc, up)
                m = (np.arange(UPSAMPLE_CHECKS) * (2 * L // UPSAMPLE_CHECKS + 1) + up // 2 + 1) % L
                Gd, Hd = self._free_fields(a0, eps, p, m / L)
            scale = max(float(np.max(np.abs(G))), float(np.max(np.abs(H))), 1e-300)
            if not (np.all(np.isfinite(G)) and np.all(np.isfinite(H))
                    and max(np.max(np.abs(G[m] - Gd)), np.max(np.abs(H[m] - Hd))) <= 1e-11 * scale):
                G = H = None
        if G is None:
            G, H = self._free_fields(a0, eps, p, np.arange(L + 1) / L)
        scale = max(float(np.max(np.abs(G))), float(np.max(np.abs(H))), 1e-300)
        if not (abs(G[0]) <= 1e-10 * scale and abs(G[-1]) <= 1e-10 * scale):
            _fail(self.name, f"the particular part of w_1 does not vanish at the ends (G(0) = {G[0]:.3g}, "
                  f"G(1) = {G[-1]:.3g}): the records are inconsistent")
        G[0] = G[-1] = 0.0
        return G, H

    def _free_fields(self, a0: np.ndarray, eps: float, p: dict, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``G`` (the particular part of ``w_1`` at ``t = 0``) and ``H = V[w_0] - d_tau w_0 - d_T0 w_1^{part}`` at
        the points ``xi`` (module docstring), summed over blocks of modes (``BLOCK_BYTES`` of temporaries)."""
        J = a0.size
        rows = max(1, BLOCK_BYTES // (16 * 8 * max(xi.size, 1)))      # ~8 complex (modes x points) arrays
        live = np.nonzero(a0)[0]
        G = np.zeros(xi.size)
        dT = np.zeros(xi.size)
        for r in range(0, live.size, rows):
            blk = live[r:r + rows]
            V = self._part_values(blk + 1.0, xi, eps, p)[0]   # Re, Im of P_{k,-1}, P_{k,0}, P_{k,1}
            ar, ai = a0[blk].real, a0[blk].imag
            for s, Pr, Pi in zip((-1, 0, 1), V[0::2], V[1::2]):
                # 2 Re(a P) = 2 (ar Pr - ai Pi); 2 Re(i pi (k + s) a P) = -2 pi (k + s) (ar Pi + ai Pr), summed over k
                ks = blk + 1.0 + s
                for c_g, c_t, X in ((ar, ai * ks, Pr), (-ai, ar * ks, Pi)):
                    if np.any(X):
                        G += 2 * (c_g @ X)
                        dT -= 2 * np.pi * (c_t @ X)
        # dA/dtau at tau = 0 (the first-order chain, ungauged), modes 1..J+1
        kk = np.arange(1.0, J + 2)
        A = np.concatenate([a0, [0]])
        pk, qk, rk = self._vec(self.first, kk, eps, p)
        dA = rk * A
        dA[:-1] += pk[:-1] * A[1:]
        dA[1:] += qk[1:] * A[:-1]
        dw0 = np.zeros(xi.size)
        wx = np.zeros(xi.size)
        for r in range(0, kk.size, rows):
            ang = np.pi * xi[None, :] * kk[r:r + rows, None]
            dw0 += 2 * np.real(dA[r:r + rows]) @ np.sin(ang)
            wx += (2 * np.real(A[r:r + rows]) * np.pi * kk[r:r + rows]) @ np.cos(ang)
        v = np.broadcast_to(np.asarray(self.velocity(xi, eps, **p), dtype=float), xi.shape)
        return G, v * wx - dw0 - dT

    def free_table(self, a0, eps, p, factor: float = 1.0) -> FreeWaveTable:
        """The table of ``factor Im S_B`` (the data ``B_n`` scaled: the table is linear in them)."""
        G, H = self.free_data(a0, eps, p)
        R, ce, co = free_wave_data(G, H, FREE_MODES)
        return FreeWaveTable(factor * R, factor * ce, factor * co)

    def _weights(self, N, eps, p, order, start: int = 0):
        """``w_k``, ``k = start+1..N``, with ``|u - u_truncated| <= sum_{k > n} w_k |C_k|`` (``2 (1 + eps sum_s
        max |P_{k,s}|)``, the maximum over 33 points of ``xi``)."""
        if order == 1:
            return np.full(N - start, 2.0)
        kk, xs = np.arange(start + 1.0, N + 1), np.linspace(0.0, 1.0, 33)
        V = self._part_values(kk, xs, eps, p)[0]
        return 2 * (1 + eps * sum(np.max(np.hypot(Pr, Pi), axis=1) for Pr, Pi in zip(V[0::2], V[1::2])))

    def truncated(self, a0, taus, eps, p, order, modes, band):
        """``(TruncatedChain, n)``: the modes that matter for ``C`` at ``taus``: ``N`` grown (by 1.25 after a predicted
        start, then doubled; clamped to ``MAX_MODES``, refused only when ``MAX_MODES`` itself fails, and data in
        more than ``MAX_MODES`` modes refused before any chain is built) from a start until the
        modes above ``N - N/MARGIN`` hold at most a quarter of the tolerance ``tol = TRUNCATION eps^2 sum|A(0)|``
        (weighted by :meth:`_weights`, at up to 64 sampled tau per unit tau); then only the modes
        ``k <= n`` with the weighted tail beyond ``n`` below ``tol/2`` are kept (``modes``: ``N`` fixed, all
        kept).  ``self.modes_used = (N, n)``.  The start: ``max(64, 2 J + 16)``, or the ``N`` at which the
        first-order chain's exact amplitudes would pass the same test (:meth:`_first_order_modes`; the
        second-order amplitudes differ by O(eps)), so that the doubling usually stops at its first ``N``."""
        fname = self.name
        J = a0.size

        def build(N):
            C0 = np.zeros(N, dtype=complex)
            C0[:J] = a0
            return TruncatedChain(self.banded(N, eps, p, order), None, C0, fname)

        if modes is not None:
            if modes > MAX_MODES:
                _fail(fname, f"modes = {modes} is more than MAX_MODES = {MAX_MODES} (the second-order chain "
                      f"holds N^2 complex numbers); pass modes <= {MAX_MODES} or modes=None (automatic)")
            if modes < J:
                _fail(fname, f"modes = {modes} is fewer than the {J} modes of the data")
            self.modes_used = (modes, modes)
            return build(modes), modes
        tol = TRUNCATION * eps**2 * max(float(np.sum(np.abs(a0))), 1e-300)
        lo, hi = float(np.min(taus)), float(np.max(taus))
        count = int(min(taus.size, 64 * np.ceil(hi - lo + 1e-12) + 1))
        sample = taus if count == taus.size else np.linspace(lo, hi, count)
        if J > MAX_MODES:
            _fail(fname, f"the data have {J} modes, more than MAX_MODES = {MAX_MODES} (the second-order chain "
                  f"holds N^2 complex numbers); pass data in at most {MAX_MODES} modes")
        N = min(max(64, 2 * J + 16), MAX_MODES)
        w = np.zeros(0)
        pred, w = self._first_order_modes(a0, sample, eps, p, order, tol, N, w)
        predicted = pred > N                # the start is the first order's prediction (a few % short at worst)
        N = max(N, min(pred, MAX_MODES))
        while True:
            tc = build(N)
            if w.size < N:                          # the weights of the new modes only
                w = np.concatenate([w, self._weights(N, eps, p, order, start=w.size)])
            tail = np.cumsum((np.max(np.abs(tc(sample)), axis=1) * w[:N])[::-1])[::-1]   # tail[n] = sum_{k>n}
            if tail[N - max(N // MARGIN, 1)] <= tol / 4:
                break
            if N >= MAX_MODES:          # MAX_MODES itself was tried (a doubling is clamped to it)
                why = (" (inside the band the first-order chain carries the energy to modes ~ e^{2 lambda tau})"
                       if band else "")
                _fail(fname, f"the truncated chain does not converge to {tol:.1e} within {MAX_MODES} modes{why}; "
                      "evaluate at smaller t or pass modes= explicitly")
            N = min(-(-5 * N // 32) * 8 if predicted else 2 * N, MAX_MODES)   # 1.25 N (to 8) after a prediction
            predicted = False
        n = int(np.argmax(tail <= tol / 2))
        n = max(n, J, 1)
        self.modes_used = (N, n)
        return tc, n

    def _first_order_modes(self, a0, sample, eps, p, order, tol, N0, w):
        """``(N, w)``: the smallest multiple of 8 with ``N - N/MARGIN`` past the mode ``n1`` beyond which the first-order
        chain's exact amplitudes (its closed mode sum, :meth:`.chain.Chain.direct`, on ``K`` modes, ``K`` doubled
        from ``max(2 N0, 10 J)`` until the tail is resolved) hold at most ``tol/4`` (weighted as in :meth:`truncated`), at the
        six sampled tau where its Möbius map is farthest from a rotation (largest ``|B/A|``) and the last; ``w``
        the weights, extended.  0 when the closed mode sum does not answer (then the doubling starts at ``N0``)."""
        ch = self.chain(eps, **p)
        mA, mB = exp_flow(np.sqrt(complex(ch.lam2)), ch.gen, sample)[:2]
        with np.errstate(all="ignore"):
            rho = np.abs(mB) / np.abs(mA)
        if not np.all(np.isfinite(rho)):
            return 0, w
        taus = sample[np.union1d(np.argsort(rho, kind="stable")[-6:], [sample.size - 1])]
        K = max(2 * N0, 10 * a0.size)
        while K <= 2 * MAX_MODES:
            try:
                amp = np.max(np.abs(ch.direct(taus, a0, K)), axis=1)[:K]
            except (ValueError, FloatingPointError, OverflowError):
                return 0, w
            if w.size < K:
                w = np.concatenate([w, self._weights(K, eps, p, order, start=w.size)])
            tail = np.cumsum((amp * w[:K])[::-1])[::-1]
            if np.all(np.isfinite(tail)) and tail[-1] <= tol / 4:
                n1 = int(np.argmax(tail <= tol / 4))
                N = 8 * int(np.ceil(n1 * MARGIN / (MARGIN - 1) / 8 + 1e-12))
                while N - max(N // MARGIN, 1) < n1:     # the floor of N/MARGIN
                    N += 8
                return N, w
            K *= 2
        return 0, w

    def _alpha(self, eps, p) -> float:
        """``Re alpha`` of the chain; a zero denominator (``beta = 0``: no length oscillation, no coupling)
        is ``|alpha| = inf``, far outside the band (the printed ``alpha`` divides Python floats, so
        ``beta = 0`` raises ZeroDivisionError; in numpy it is ``inf`` or ``nan``)."""
        try:
            with np.errstate(divide="ignore", invalid="ignore"):
                al = float(np.real(self.alpha(eps, **p)))
        except ZeroDivisionError:
            return np.inf
        return al if np.isfinite(al) else np.inf

    # -- the call -------------------------------------------------------------------------------------
    def __call__(self, x, t, eps, p: dict, a, b, modes, shape, order: int = 2, band: bool | None = None):
        """``u`` at the broadcast arrays ``x, t``; float array of ``shape``.  ``p``: parameter values, scalars
        or arrays broadcasting with ``x, t`` (then one evaluation per distinct set of values, at its points)."""
        fname = self.name
        band = self.band if band is None else band
        if order not in (1, 2):
            _fail(fname, f"order must be 1 or 2, got {order!r}")
        modes = check_modes(fname, modes)
        if not (np.ndim(eps) == 0 and np.isfinite(eps) and eps > 0):
            _fail(fname, f"eps must be a finite positive number (got {eps!r})")
        if any(np.ndim(v) != 0 for v in p.values()):
            # parameter arrays: one evaluation per distinct row of parameter values, at its points
            arrays = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float),
                                         *(np.asarray(v, dtype=float) for v in p.values()))
            names = list(p)
            values = np.stack([arr.ravel() for arr in arrays[2:]], axis=-1)
            if not np.all(np.isfinite(values)):
                _fail(fname, "the parameters must be finite")
            rows, which = np.unique(values, axis=0, return_inverse=True)
            which = np.ravel(which)
            xr, tr = arrays[0].ravel(), arrays[1].ravel()
            out = np.empty(xr.size)
            for g, row in enumerate(rows):
                idx = np.nonzero(which == g)[0]
                out[idx] = self(xr[idx], tr[idx], eps, dict(zip(names, row.tolist())), a, b, modes, (idx.size,),
                                order, band)
            return out.reshape(shape)
        for n, v in p.items():
            if not np.isfinite(v):
                _fail(fname, f"{n} must be finite (got {v!r})")
        p = {n: float(v) for n, v in p.items()}
        a, b = check_data(fname, "a", a), check_data(fname, "b", b)   # the messages of every evaluator
        x, t = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float))
        # t on its distinct layout (a broadcast t repeats its values along stride-0 axes)
        tc = t[tuple(slice(None) if st or n == 1 else slice(0, 1) for st, n in zip(t.strides, t.shape))]
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(tc))):
            _fail(fname, "x and t must be finite")
        if self.refuse is not None:
            for cond, msg in self.refuse(tc, eps, **p):
                if np.any(cond):
                    _fail(fname, msg)
        al = self._alpha(eps, p)
        if abs(al) <= 2 and not band:
            _fail(fname, f"alpha = {al:.4g} is inside the band |alpha| <= 2: the first-order chain carries the "
                  "energy to ever higher modes (~ e^{2 lambda tau}), so the truncated part of the second-order "
                  "field is not uniformly valid; take |alpha| > 2, or order=1 (the first-order approximation, "
                  "every mode of the exact chain), or band=True in the runtime (the truncation's convergence check "
                  "then decides, up to MAX_MODES)")
        J = max(a.size, b.size)
        aa = np.zeros(J)
        bb = np.zeros(J)
        aa[:a.size], bb[:b.size] = a, b
        k = np.arange(1.0, J + 1)
        a0 = np.asarray(self.initial(k, aa, bb, eps, **p), dtype=complex) + 0j * k
        a0 = np.where((aa != 0) | (bb != 0), a0, 0)
        if not np.all(np.isfinite(a0)):
            _fail(fname, "the initial amplitudes are not finite")
        if not np.any(a0) or x.size == 0:
            return np.zeros(x.shape).reshape(shape)
        # the field is linear in the data: evaluated for a0 / max|a0| and scaled back, so that the relative
        # tolerances and floors below hold for data of any size (1e-305 as well as 1e300)
        size = float(np.max(np.abs(a0)))
        a0 = a0 / size
        ell = np.asarray(self.length(tc, eps, **p), dtype=float) + 0 * tc
        tensor, xi, lo, hi = _grid(t, x, ell)
        if lo < -1e-12 or hi > 1 + 1e-12:
            _fail(fname, "x must lie in the domain 0 <= x <= l(t)")
        delta = p[self.detuning]
        if tensor is not None:
            axis, tu, xs = tensor
        else:
            tflat, xflat, tu, tid = _points(t, xi)
        taus = eps * tu
        tc, Nl = self.truncated(a0, taus, eps, p, order, modes, band)
        if tensor is not None and TENSOR_BYTES_PER_ENTRY * xs.size * Nl > 4 * BLOCK_BYTES:
            # so many positions that the tensor path's position x mode matrices would pass the block budget:
            # the scattered path instead (blocks of points; the same field)
            tensor = None
            tflat, xflat, tu, tid = _points(t, x / ell)
            taus = eps * tu
        phi = delta * taus + np.pi * tu
        kk = np.arange(1.0, Nl + 1)
        shifts = (-1, 0, 1) if order == 2 else (0,)
        table, mob = None, None
        if order == 2:
            table = self.free_table(a0, eps, p, factor=eps)     # eps Im S_B: the free waves' factor in the table
            # the Moebius angles' series (tensor grids) to the tail that costs at most a quarter of the table's bound:
            # the angles 2 atan are off by at most 2 tail, each of the two lookups by angle_error(2 tail)
            atan_tol = ANGLE_TAIL
            while 2 * table.angle_error(2 * atan_tol) > table.bound() / 4 and atan_tol > 1e-13:
                atan_tol /= 4
            atan_tol = max(atan_tol, 1e-13)
            self.free_bound = 2 * table.bound() * size
            mob = self._mobius(taus, tu, eps, p)
        if tensor is not None:
            res = np.empty((tu.size, xs.size))             # time x position (transposed at the end if need be)
            # the live column blocks (s, Re/Im) of the modal sum and their rows (mode, position)
            groups, leftT = self._modal_groups(kk, xs, eps, p, order)
            rot = np.exp(1j * phi)
            series = _atan_series(mob, xs, tol=atan_tol) if order == 2 else None
            if series is not None:                      # the series' share of the bound
                self.free_bound += 2 * table.angle_error(2 * atan_tol) * size
            cells = _cell_series(series, table, mob[3], xs) if series is not None else None
            # the angle series' left factors for windows of times (BLOCK_BYTES each), several blocks at a time
            window, AU, AV = slice(0, 0), None, None
            work = table.workspace(max(1, FREE_BLOCK // xs.size) * xs.size) if series is not None else None
            # per time: the eigen-components (complex, real and imaginary copies), the modal rows (X, Y, the
            # phases, Re/Im, the stack), the angle sums and their harmonics
            M = series[0] if series is not None else 0
            step = max(1, TIME_BLOCK_BYTES // (8 * (4 * tc.lam.size + 11 * Nl + 2 * xs.size + 2 * M)))
            sub = max(1, FREE_BLOCK // xs.size)          # times per block of the free waves' lookups
            step = max(sub, step // sub * sub) if order == 2 else step
            if series is not None:                       # the free waves' buffers of one block
                Ub, Vb = np.empty((step, xs.size)), np.empty((step, xs.size))
            block_parts = tc.blocks(taus, Nl, step)
            # buffers of one block, reused block by block (the phases, re, im, the stack)
            nmax = min(step, tu.size)
            pw = _powers_shape(Nl)
            Fb, reb, imb, tmpb = (np.empty((pw[0] * pw[1], nmax), dtype=complex), np.empty((Nl, nmax)),
                                  np.empty((Nl, nmax)), np.empty((Nl, nmax)))
            stackb = np.empty((len(groups) * Nl, nmax))
            # re and im written straight into the stack's rows of the groups without a time factor
            direct = {part: g for g, (part, factor) in enumerate(groups) if factor is None}
            # on a uniform grid of phi (to 1e-14 of its largest value, as exp_table) e^{i k phi} for a block is
            # e^{i k phi_0} e^{i k r h}: one table of the second factor and one complex product per entry
            dphi = _uniform_step(phi)
            fine = None if dphi is None else _powers(_cis(dphi * np.arange(nmax)), Nl)   # e^{i k r h}, k = 1..Nl
            for r in range(0, tu.size, step):
                sl = slice(r, min(r + step, tu.size))
                n = sl.stop - sl.start
                stack = stackb[:, :n]
                # R_k = C_k e^{i k phi} = F_k (X + i Y)_k, F_k = f_k e^{i k phi}
                f, X, Y = block_parts(sl)
                if fine is None:                        # running products over k
                    F = _powers(rot[sl], Nl, out=Fb[:, :n])
                    F *= f[:, None]
                else:
                    F = np.multiply((f * _cis(phi[sl.start] * kk))[:, None], fine[:, :n], out=Fb[:Nl, :n])
                re = stack[direct[0] * Nl:(direct[0] + 1) * Nl] if 0 in direct else reb[:, :n]
                im = stack[direct[1] * Nl:(direct[1] + 1) * Nl] if 1 in direct else imb[:, :n]
                tmp = tmpb[:, :n]
                np.multiply(F.real, X, out=re)
                re -= np.multiply(F.imag, Y, out=tmp)
                np.multiply(F.real, Y, out=im)
                im += np.multiply(F.imag, X, out=tmp)
                del F, X, Y
                cs, sn = rot[sl].real, rot[sl].imag
                for g, (part, factor) in enumerate(groups):
                    if factor is not None:
                        np.multiply((re, im)[part], (cs, sn)[factor], out=stack[g * Nl:(g + 1) * Nl])
                np.matmul(stack.T, leftT, out=res[sl])
                del stack
                if order == 2:
                    if series is not None:
                        if sl.stop > window.stop:
                            width = max(step, BLOCK_BYTES // (16 * (M + 1)))
                            window = slice(sl.start, min(sl.start + width, tu.size))
                            AU, AV = _cell_rows(mob, cells, window)
                        ws = slice(sl.start - window.start, sl.stop - window.start)
                        U = np.matmul(AU[ws], cells[1], out=Ub[:n])
                        V = np.matmul(AV[ws], cells[2], out=Vb[:n])
                    # the free waves in cache-sized blocks (elementwise arithmetic; no large temporaries)
                    for q in range(sl.start, sl.stop, sub):
                        sq = slice(q, min(q + sub, sl.stop))
                        if series is None:
                            res[sq] += self._free(table, [m[sq][:, None] for m in mob], xs[None, :])
                        else:
                            rq = slice(sq.start - sl.start, sq.stop - sl.start)
                            table.difference(U[rq], V[rq], work, positive=True, add_to=res[sq])
            res *= size
            return (res if axis == 0 else res.T).reshape(shape)
        # scattered points: sorted by time, in blocks (amplitudes at the block's distinct times only)
        res = np.empty(tflat.size)
        order_ = np.argsort(tid, kind="stable")
        step = max(256, BLOCK_BYTES // (16 * 8 * Nl))
        for r in range(0, tflat.size, step):
            where = order_[r:r + step]
            ti, xv = tid[where], xflat[where]
            lo, hi = int(ti[0]), int(ti[-1]) + 1
            E = tc(taus[lo:hi], rows=Nl)[:, ti - lo] * np.exp(1j * np.outer(kk, phi[ti]))
            val = np.sum(2 * E.real * np.sin(np.pi * kk[:, None] * xv[None, :]), axis=0)
            if order == 2:
                P = self._particular(kk, xv[None, :], eps, p)
                for s, Ps in zip(shifts, P):
                    val += eps * np.sum(2 * np.real(Ps * E * np.exp(1j * s * phi[ti])[None, :]), axis=0)
                for q in range(0, xv.size, FREE_BLOCK):
                    sq = slice(q, q + FREE_BLOCK)
                    val[sq] += self._free(table, [m[ti[sq]] for m in mob], xv[sq])
            res[where] = val
        return size * res.reshape(shape)

    def _particular(self, kk, xs, eps, p):
        """``P_{k,s}(xi)`` with ``P_{1,-1}`` the edge (when ``kk`` starts at mode 1): three complex arrays
        ``(N,) + xs.shape[1:]``."""
        shape = (kk.size,) + np.shape(xs)[1:]
        P = [np.empty(shape, dtype=complex) for _ in range(3)]
        kcol = kk.reshape((-1,) + (1,) * (np.ndim(xs) - 1))
        step = max(1, PARTICULAR_BLOCK // max(1, int(np.prod(shape[1:]))))
        for r in range(0, kk.size, step):                  # blocks of modes: the printed temporaries stay in cache
            for out, v in zip(P, self.particular(kcol[r:r + step], xs, eps, **p)):
                out[r:r + step] = v
        if kk.size and kk[0] == 1:                    # P_{1,-1}: the edge (only when mode 1 is among kk)
            P[0][0] = np.broadcast_to(np.asarray(self.edge(xs[0], eps, **p), dtype=complex), shape[1:])
        return P

    def _modal_groups(self, kk, xs, eps, p, order):
        """``(groups, G)``: the modal sum on a tensor grid, ``u = sum_g sum_k stack_{g,k}(t) G_{g,k}(xi)``, grouped by
        the time factors.  With ``R_k = C_k e^{i k phi} = re + i im`` and ``e^{i s phi} = cs + i s sn``, the rows
        ``L_(s,Re) = 2 eps Re P_{k,s}`` (plus ``2 sin(k pi xi)`` for ``s = 0``) and ``L_(s,Im) = -2 eps Im P_{k,s}``
        of ``Re(R e^{i s phi})`` and ``Im(R e^{i s phi})`` (module docstring): ``Re(R e^{i s phi}) = re cs - s im
        sn``, ``Im(R e^{i s phi}) = im cs + s re sn``, so the groups are ``re: L_(0,Re)``, ``im: L_(0,Im)``,
        ``re cs: L_(-1,Re) + L_(1,Re)``, ``im sn: L_(-1,Re) - L_(1,Re)``, ``im cs: L_(-1,Im) + L_(1,Im)``,
        ``re sn: L_(1,Im) - L_(-1,Im)``.  ``groups``: ``(part, factor)`` of those with a part of ``P_{k,s}`` that does
        not vanish identically (``part`` 0: ``re``, 1: ``im``; ``factor`` None, 0: ``cs``, 1: ``sn``; e.g. three when
        every ``P_{k,s}`` is real or imaginary), ``G`` their rows, ``(len(groups) N, len(xs))``, mode by mode within
        each group."""
        if order == 1:
            return [(0, None)], 2 * np.sin(np.pi * xs[None, :] * kk[:, None])
        N = kk.size
        # (group, coefficient, [(part of P, sign)]): parts 0..5 = Re P_{k,-1}, Im P_{k,-1}, .., Im P_{k,1}
        table = (((0, None), 2 * eps, ((2, 1.0),)), ((1, None), -2 * eps, ((3, 1.0),)),
                 ((0, 0), 2 * eps, ((0, 1.0), (4, 1.0))), ((1, 1), 2 * eps, ((0, 1.0), (4, -1.0))),
                 ((1, 0), -2 * eps, ((1, 1.0), (5, 1.0))), ((0, 1), 2 * eps, ((1, 1.0), (5, -1.0))))
        # the groups' rows, filled in blocks of modes; only the groups live so far have rows (slot[g]), a group
        # found live in a later block gets its rows then (zeros for the earlier modes)
        slot, G = {}, np.empty((0, xs.size))
        step = max(1, PARTICULAR_BLOCK // max(1, xs.size))
        for r in range(0, N, step):
            kb = kk[r:r + step]
            V, sin = self._part_values(kb, xs, eps, p)
            zero = [not np.any(v) for v in V]           # e.g. a real or imaginary P_{k,s}
            live = [g for g, (_, _, terms) in enumerate(table) if g == 0 or any(not zero[i] for i, _ in terms)]
            new = [g for g in live if g not in slot]
            if new:                                     # (a cancelling sum is kept: zeros, not wrong)
                grown = np.empty(((len(slot) + len(new)) * N, xs.size))
                grown[:len(slot) * N] = G
                for g in new:
                    slot[g] = len(slot)
                    grown[slot[g] * N:slot[g] * N + r] = 0.0
                G = grown
            for g, b in slot.items():
                out = G[b * N + r:b * N + r + kb.size]
                terms = [(i, sign) for i, sign in table[g][2] if not zero[i]]
                if terms:
                    np.multiply(table[g][1] * terms[0][1], V[terms[0][0]], out=out)
                    for i, sign in terms[1:]:
                        out += (table[g][1] * sign) * V[i]
                else:
                    out.fill(0.0)
                if g == 0:
                    sin = np.sin(np.pi * xs[None, :] * kb[:, None]) if sin is None else sin
                    out += 2 * sin
        return [table[g][0] for g in slot], G

    def _mobius(self, taus, tu, eps, p):
        """Per time: ``(A, B conj(rot), arg rot)`` of ``w = Phi_tau(rot e^{+-i pi xi})``, ``rot = e^{i phi}``."""
        fname = self.name
        ch = self.chain(eps, **p)
        if not (ch.nu == 2 and ch.shift is not None and complex(ch.shift) == 1 and complex(ch.kappa) == 0):
            _fail(fname, "the first-order chain has no closed mode sum (needs nu = 2, k c_k = 1, kappa = 0): the "
                  "free waves of w_1 cannot be summed")
        g = complex(ch.gauge)
        if g.real != 0:
            _fail(fname, f"the chain's gauge {g} is not a pure phase: the free waves leave the unit circle")
        lam = np.sqrt(complex(ch.lam2))
        mA, mB, mC, mD = exp_flow(lam, ch.gen, taus)
        scale = np.maximum(np.abs(mA), 1.0)
        if not (np.all(np.abs(mD - np.conj(mA)) <= 1e-10 * scale) and np.all(np.abs(mC - np.conj(mB)) <= 1e-10 * scale)):
            _fail(fname, "the first-order chain's Moebius map is not in SU(1,1): it does not map the unit circle "
                  "to itself, so the free waves' table does not apply")
        arg_rot = g.imag * taus + np.pi * tu
        # z = A + B conj(rot) e^{-+ i pi xi} = A (1 + ...): with w = conj(A) z = |A|^2 + gam e^{-+ i pi xi},
        # gam = conj(A) B conj(rot), Re w >= |A| (|A| - |B|) > 0 and |Im w / Re w| <= |B| (|A|^2 - |B|^2 = 1)
        gam = np.conj(mA) * mB * np.exp(-1j * arg_rot)
        return np.abs(mA) ** 2, gam.real, gam.imag, arg_rot + 2 * np.angle(mA), np.abs(mB)

    @staticmethod
    def _free(table, mob, xs):
        """``Im[S_B(w+) - S_B(w-)]``, ``w+- = Phi(e^{i(arg rot +- pi xi)})`` (per-time arrays ``mob``, module
        docstring): ``arg Phi(u) = arg u + 2 arg A + 2 atan(Im w/Re w)``, ``w = conj(A)(A + B conj(u))``."""
        a2, gr, gi, base, bmax = mob
        c, s = np.cos(np.pi * xs), np.sin(np.pi * xs)
        grc, gis, gic, grs = gr * c, gi * s, gi * c, gr * s
        scale = table.Q / (2 * np.pi)
        rot, half = base * scale, xs * (np.pi * scale)
        # half-angle steps until |t| <= tan(pi/16) for |t| <= max |B| (at most 3: atan < pi/2)
        top = float(np.max(bmax)) if np.size(bmax) else 0.0
        steps = max(0, int(np.ceil(np.log2(max(16 * np.arctan(top) / np.pi, 1.0)))))
        out = None
        for sign in (1.0, -1.0):
            re = grc + gis if sign > 0 else grc - gis
            re += a2
            t = gic - grs if sign > 0 else gic + grs
            t /= re
            cells = _atan_small(t, steps)
            cells *= 2 * scale
            cells += rot + half if sign > 0 else rot - half
            val = table.at_cells(cells)
            out = val if out is None else out - val
        return out


def _atan_series(mob, xs, limit: int = 192, tol: float = 1e-13):
    """The free waves' Möbius angles on a tensor grid as a sum of ``m <= M`` harmonics of ``pi xi``:
    ``w = conj(A)(A + B conj(u)) = |A|^2 (1 + rho e^{i(psi -+ pi xi)})``, ``rho e^{i psi} = gam/|A|^2``,
    ``rho = |B|/|A| < 1``, and ``arg(1 + z) = Im sum_{m >= 1} (-1)^{m+1} z^m/m``: ``atan_+- =
    sum_m [Im W_m cos(m pi xi) -+ Re W_m sin(m pi xi)]``, ``W_m = (-1)^{m+1} (rho e^{i psi})^m/m`` (two matrix
    products per block of times, in table cells: :func:`_cell_series`, :func:`_cell_rows`).  ``M`` from the tail bound
    ``rho^{M+1}/((M+1)(1 - rho)) <= tol`` at the largest ``rho`` (radians; the caller balances it against the
    free-wave table's bound, :meth:`FreeWaveTable.angle_error`); None when ``M`` would exceed ``limit`` (then
    the elementwise atan of :meth:`HarmonicField._free`).  Returns ``(M, cos, sin)``, ``(M, positions)``."""
    a2, gr, gi = mob[0], mob[1], mob[2]
    rho = float(np.max(np.hypot(gr, gi) / a2)) if a2.size else 0.0
    if not rho < 1:
        return None
    M = 1
    while rho ** (M + 1) / ((M + 1) * (1 - rho)) > tol:
        M += 1
        if M > limit:
            return None
    ang = np.pi * np.arange(1, M + 1)[:, None] * xs[None, :]
    return M, np.cos(ang), np.sin(ang)


def _cell_series(series, table: FreeWaveTable, base: np.ndarray, xs: np.ndarray):
    """:func:`_atan_series` for :func:`_cell_rows`: ``(M, cu, sv, rot)``, the harmonics scaled to table cells
    (``2 Q/(2 pi)`` per radian of ``atan``) with one more row each, ones and ``-pi xi`` in cells, for the parts
    of the angles without ``atan``: the times' ``rot = (base Q/(2 pi)) mod Q`` (exact: ``Q`` is a power of two)."""
    M, cosb, sinb = series
    scale = table.Q / (2 * np.pi)
    w = (-2 * scale / np.arange(1.0, M + 1))[:, None]         # W_m = -z^m/m (z = -rho e^{i psi}) in cells
    cu = np.vstack([w * cosb, np.ones((1, xs.size))])
    sv = np.vstack([w * sinb, -(xs * (np.pi * scale))[None, :]])
    # rot in [2Q, 3Q): both Moebius angles atan_+- lie in (-pi/2, pi/2), so |2 scale sum Im W cos| and |2 scale sum
    # Re W sin| are below Q/2, pi xi in cells in [0, Q/2]: Theta_+- = U -+ V > Q/2 > 0 (HarmonicField: positive)
    return M, cu, sv, np.mod(base * scale, table.Q) + 2 * table.Q


def _cell_rows(mob, cells, window: slice | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The left factors ``(AU, AV)`` of the Möbius angles in table cells at the times ``window`` (default all),
    ``(times, M + 1)`` twice: for a block ``sl`` of the window ``U = AU[sl] @ cu = rot + 2 scale sum_m Im W_m cos(m pi
    xi)`` and ``V = AV[sl] @ sv = 2 scale sum_m Re W_m sin(m pi xi) - scale pi xi`` (:func:`_cell_series`), so that
    ``Theta_+ = U - V`` and ``Theta_- = U + V``; ``|W_m| < 1e-30`` set to zero (only where ``min |z|^M`` is that
    small: no subnormal numbers in the products)."""
    M, rot = cells[0], cells[3]
    window = slice(0, rot.size) if window is None else window
    T = window.stop - window.start
    AU, AV = np.empty((T, M + 1)), np.empty((T, M + 1))
    step = max(1, FREE_BLOCK // max(M, 1))
    for r in range(0, T, step):                  # the powers in blocks of times (bounded temporaries)
        sl = slice(r, min(r + step, T))
        ms = slice(window.start + sl.start, window.start + sl.stop)
        z = -(mob[1][ms] + 1j * mob[2][ms]) / mob[0][ms]
        W = _powers(z, M)
        if z.size and float(np.min(np.abs(z))) ** M < 1e-30:
            W[np.abs(W) < 1e-30 * np.arange(1.0, M + 1)[:, None]] = 0
        AU[sl, :M], AV[sl, :M] = W.imag.T, W.real.T
    AU[:, M], AV[:, M] = rot[window], 1.0
    return AU, AV


def _atan_small(t: np.ndarray, steps: int) -> np.ndarray:
    """``atan(t)`` (overwrites ``t``) for ``|t| <= tan(2^steps pi/16)``: ``steps`` half-angle steps, then the
    Taylor series :data:`_ATAN` (error below 4e-13 times ``2^steps/4``)."""
    for _ in range(steps):
        r = t * t
        r += 1
        np.sqrt(r, out=r)
        r += 1
        t /= r
    t2 = t * t
    acc = np.full(t.shape, _ATAN[-1])
    for c in _ATAN[-2::-1]:
        acc *= t2
        acc += c
    acc *= t
    if steps:
        acc *= 2.0 ** steps
    return acc


def _coarse_grid(J: int, L: int) -> int:
    """Intervals of the coarse grid of :meth:`HarmonicField.free_data` for data in ``J`` modes: a power of two
    with ``(J + 2) pi h <= 0.25`` (``G``, ``H`` have frequencies up to ``(J + 1) pi``, times polynomials), at least
    256 and at most ``L``."""
    need = 4 * (J + 2) * np.pi
    Lc = 256
    while Lc < need and Lc < L:
        Lc *= 2
    return min(Lc, L)


@functools.cache
def _upsample_weights(up: int) -> np.ndarray:
    """``(2 UPSAMPLE_PAD, up)``: the Lagrange weights of the nodes ``-PAD+1..PAD`` at ``r/up``, ``r = 0..up-1``."""
    nodes = np.arange(-UPSAMPLE_PAD + 1, UPSAMPLE_PAD + 1, dtype=float)
    u = np.arange(up) / up
    w = np.ones((nodes.size, up))
    for i, xi_ in enumerate(nodes):
        for j, xj in enumerate(nodes):
            if i != j:
                w[i] *= (u - xj) / (xi_ - xj)
    return w


def _upsample(fc: np.ndarray, up: int) -> np.ndarray:
    """Values at ``m/(up Lc)``, ``m = 0..up Lc``, from ``fc`` at ``i/Lc``, ``i = -PAD..Lc+PAD``, by the
    ``2 PAD``-point Lagrange interpolation centred on each cell (error ``<= h^{2 PAD} max|f^{(2 PAD)}|
    max|omega|/(2 PAD)!``, ``max|omega| / (2 PAD)! = 1.3e-5`` for PAD = 7: ``5e-14 max|f|`` at ``T h = 0.25`` for a
    function of exponential type ``T``; checked by :meth:`HarmonicField.free_data`)."""
    P = UPSAMPLE_PAD
    Lc = fc.size - 2 * P - 1
    win = np.lib.stride_tricks.sliding_window_view(fc[1:Lc + 2 * P], 2 * P)[:Lc]   # cell i: nodes i-P+1..i+P
    out = np.empty(Lc * up + 1)
    out[:-1] = (win @ _upsample_weights(up)).ravel()
    out[-1] = fc[P + Lc]
    return out


def _keywords(f):
    """``f`` called with only the keyword parameters its signature names (all of them if it takes ``**kw``), so
    that a printed function of some of the parameters (e.g. the chain's, without ``gamma``) can be passed."""
    if f is None:
        return None
    try:
        params = inspect.signature(f).parameters.values()
    except (TypeError, ValueError):
        return f
    if any(q.kind == q.VAR_KEYWORD for q in params):
        return f
    names = {q.name for q in params if q.kind in (q.POSITIONAL_OR_KEYWORD, q.KEYWORD_ONLY)}
    return lambda *args, **kw: f(*args, **{n: v for n, v in kw.items() if n in names})


def _points(t, xi):
    """``(times, positions, distinct times, index of each point's time)``: the scattered layout of ``t``, ``xi``."""
    tflat, xflat = t.ravel(), xi.ravel()
    tu, tid = np.unique(tflat, return_inverse=True)
    return tflat, xflat, tu, tid.ravel()


def _constant_along(a: np.ndarray, axis: int) -> bool:
    """``a`` (2-D) takes one value along ``axis``: a broadcast axis (stride 0) or length 1 without looking."""
    return a.shape[axis] <= 1 or a.strides[axis] == 0 or bool(np.all(np.ptp(a, axis=axis) == 0))


def _grid(t, x, ell):
    """``(tensor, xi, lo, hi)``: ``tensor = (axis, times, positions)`` when ``t`` varies along one axis of a 2-D grid
    only (``axis``) and ``xi = x/l(t)`` along the other (e.g. ``x = xi l(t)`` from ``xi[None, :]``, ``t[:, None]``:
    ``axis = 0``; positions equal to 1e-14 along the time axis), else None; ``xi`` the positions (None on a
    tensor grid: there they are computed in blocks of rows, :data:`GRID_BLOCK` entries at a time, and never
    held whole); ``lo``, ``hi`` the smallest and largest ``xi``."""
    if t.ndim != 2 or t.size < 16:
        xi = x / ell
        return None, xi, float(np.min(xi)) if xi.size else 0.0, float(np.max(xi)) if xi.size else 0.0
    ellb = np.broadcast_to(ell, x.shape)
    rows = max(1, GRID_BLOCK // max(x.shape[1], 1))
    # the axis t varies along (constant along the other: stride 0 when broadcast, else compared; axis 0 first,
    # axis 1 only when t is not constant along axis 1)
    along = [0] if _constant_along(t, 1) else [1] if _constant_along(t, 0) else []
    lo, hi, colmin, colmax, rows_ok, first_row, first_col = np.inf, -np.inf, None, None, True, None, []
    for r in range(0, x.shape[0], rows):
        blk = x[r:r + rows] / ellb[r:r + rows]
        bmin, bmax = np.min(blk, axis=0), np.max(blk, axis=0)
        colmin = bmin if colmin is None else np.minimum(colmin, bmin)
        colmax = bmax if colmax is None else np.maximum(colmax, bmax)
        if 1 in along and 0 not in along:          # rows of one position each (times along axis 1)
            rows_ok = rows_ok and bool(np.all(np.ptp(blk, axis=1) <= 1e-14))
            first_col.append(blk[:, 0].copy())
        first_row = blk[0].copy() if first_row is None else first_row
    lo, hi = float(np.min(colmin)), float(np.max(colmax))
    tensor = None
    for ax in along:
        if np.all(colmax - colmin <= 1e-14) if ax == 0 else (rows_ok and first_col):
            tu = t[:, 0] if ax == 0 else t[0]
            xs = first_row if ax == 0 else np.concatenate(first_col)
            if np.unique(tu).size == tu.size:
                tensor = ax, np.ascontiguousarray(tu), np.ascontiguousarray(xs)
                break
    return tensor, (x / ell if tensor is None else None), lo, hi
