"""Spectral radius of 4 x 4 matrices as straight-line arithmetic, with an error estimate.

Written once for two back ends, numpy arrays (a batch per entry) and CasADi ``SX`` (so that
it compiles into the mapped kernels of :mod:`hybrid_opt.continuous.kernels`):

1. the characteristic polynomial ``x^4 + a x^3 + b x^2 + c x + d`` from the sums of
   principal minors (every term is a product over a permutation, so the result does not
   depend on a diagonal scaling of the matrix), with the rounding bound of each
   coefficient from the same sums of the absolute terms (permanents of ``|A|``);
2. scaling ``x = s xi`` by a power of two (exact) so that the coefficients are <= 1;
3. a factorisation into two real quadratics by Ferrari's resolvent cubic (largest root,
   polished by Newton on the cubic; of the two formulas for the second coefficient the one
   with the smaller residual is kept), refined by Newton on the four factor coefficients
   (the Jacobian is the resultant of the factors);
4. the largest root modulus of each quadratic without cancellation
   (``|alpha|/2 + sqrt(disc)`` for real roots, ``sqrt(beta)`` for a complex pair);
5. a first-order relative error estimate of rho from bounds of the perturbations of the
   coefficients (rounding plus factorisation residual): over ``|p'(lambda)| |lambda|`` for
   a real dominant root; for a complex pair through the perturbation of the factor's
   constant term ``beta = rho^2`` (finite as the pair approaches the real axis).

Callers use the result only where the estimate is below their tolerance and fall back to
``numpy.linalg.eigvals`` elsewhere (near-double dominant roots, near-real complex pairs,
non-finite values), so correctness never depends on this path.
"""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np

__all__ = ["charpoly4", "quartic_rho", "rho4", "rho4_numpy", "NEWTON_STEPS"]

#: Newton steps on the quadratic factorisation
NEWTON_STEPS = 3
_U = np.finfo(float).eps / 2


class _Np:
    where = staticmethod(np.where)
    sqrt = staticmethod(np.sqrt)
    fabs = staticmethod(np.abs)
    cbrt = staticmethod(np.cbrt)
    cos = staticmethod(np.cos)
    arccos = staticmethod(np.arccos)
    fmax = staticmethod(np.maximum)
    fmin = staticmethod(np.minimum)
    sign = staticmethod(np.sign)
    land = staticmethod(np.logical_and)

    @staticmethod
    def pow2_ceil(x):
        """Smallest power of two >= x (x > 0), exactly."""
        m, e = np.frexp(x)
        return np.ldexp(1.0, np.where(m == 0.5, e - 1, e))


class _Sx:
    where = staticmethod(ca.if_else)
    sqrt = staticmethod(ca.sqrt)
    fabs = staticmethod(ca.fabs)
    cos = staticmethod(ca.cos)
    arccos = staticmethod(ca.acos)
    fmax = staticmethod(ca.fmax)
    fmin = staticmethod(ca.fmin)
    sign = staticmethod(ca.sign)
    land = staticmethod(ca.logic_and)

    @staticmethod
    def cbrt(x):
        return ca.sign(x) * ca.fabs(x) ** (1.0 / 3.0)

    @staticmethod
    def pow2_ceil(x):
        # pow(2, integer) is exact; the log only has to pick the exponent (off by one is
        # harmless, the scaling just has to be a power of two of the right order)
        return 2.0 ** ca.ceil(ca.log(x) / np.log(2.0))


def charpoly4(A, absA):
    """``(a, b, c, d)`` of ``det(x I - A)`` and bounds ``(ea, eb, ec, ed)`` of their errors.

    ``A`` and ``absA`` are 4 x 4 nested lists of entries (numpy arrays or SX) and of their
    absolute values.

    Parameters
    ----------
    A : nested list
        The 4 x 4 entries (numpy arrays of one batch, or CasADi SX).
    absA : nested list
        Their absolute values (for the error bounds).
    """
    memo: dict = {}

    def minor(rows, cols, M, sign):
        key = (rows, cols, sign)
        if key in memo:
            return memo[key]
        if len(rows) == 1:
            v = M[rows[0]][cols[0]]
        else:
            v = 0
            for j, cj in enumerate(cols):
                t = M[rows[0]][cj] * minor(rows[1:], cols[:j] + cols[j + 1:], M, sign)
                v = v - t if (sign and j % 2) else v + t
        memo[key] = v
        return v

    E, P = [], []
    for k in range(1, 5):
        e = p = 0
        for S in itertools.combinations(range(4), k):
            e = e + minor(S, S, A, True)
            p = p + minor(S, S, absA, False)
        E.append(e)
        P.append(p)
    # products of <= 4 factors and sums of <= 24 terms: |error| <= 28 u sum|terms|
    eta = [32 * _U * p for p in P]
    return (-E[0], E[1], -E[2], E[3]), tuple(eta)


def _solve_newton(al1, be1, al2, be2, r1, r2, r3, r4):
    """Newton correction of the factorisation (Cramer's rule on the 3 x 3 reduced system)."""
    # unknowns (x, y, z) = (d al1, d be1, d be2), d al2 = r1 - x
    m00, m01, m02 = al2 - al1, 1.0, 1.0
    m10, m11, m12 = be2 - be1, al2, al1
    m20, m21, m22 = 0.0, be2, be1
    f0, f1, f2 = r2 - al1 * r1, r3 - be1 * r1, r4

    def det3(a, b, c, d, e, f, g, h, i):
        return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)

    D = det3(m00, m01, m02, m10, m11, m12, m20, m21, m22)
    x = det3(f0, m01, m02, f1, m11, m12, f2, m21, m22) / D
    y = det3(m00, f0, m02, m10, f1, m12, m20, f2, m22) / D
    z = det3(m00, m01, f0, m10, m11, f1, m20, m21, f2) / D
    return x, y, r1 - x, z


def _residual(a, b, c, d, al1, be1, al2, be2):
    return (a - (al1 + al2), b - (be1 + be2 + al1 * al2), c - (al1 * be2 + al2 * be1),
            d - be1 * be2)


def _factor(a, b, c, d, o):
    """Initial factorisation ``(x^2 + al1 x + be1)(x^2 + al2 x + be2)`` (Ferrari)."""
    a2 = a * a
    P = b - 0.375 * a2
    Q = c - 0.5 * a * b + 0.125 * a2 * a
    R = d - 0.25 * a * c + a2 * b / 16 - 3 * a2 * a2 / 256
    # resolvent z^3 + B z^2 + C z + D = 0, z = s^2 >= 0 its largest root
    B, C, D = 2 * P, P * P - 4 * R, -Q * Q
    p3 = C - B * B / 3
    q3 = 2 * B * B * B / 27 - B * C / 3 + D
    disc = 0.25 * q3 * q3 + p3 * p3 * p3 / 27
    sgn = o.where(q3 >= 0, 1.0, -1.0)
    At = -sgn * o.cbrt(0.5 * o.fabs(q3) + o.sqrt(o.fmax(disc, 0)))
    v1 = o.where(At != 0, At - p3 / (3 * o.where(At != 0, At, 1.0)), 0.0)
    mm = 2 * o.sqrt(o.fmax(-p3 / 3, 0))
    arg = o.where(mm > 0, 3 * q3 / (p3 * o.where(mm > 0, mm, 1.0)), 0.0)
    arg = o.fmin(o.fmax(arg, -1.0), 1.0)
    v3 = mm * o.cos(o.arccos(arg) / 3)
    z = o.where(disc >= 0, v1, v3) - B / 3
    for _ in range(2):
        g = ((z + B) * z + C) * z + D
        gp = (3 * z + 2 * B) * z + C
        z = o.where(gp != 0, z - g / o.where(gp != 0, gp, 1.0), z)
    z = o.fmax(z, 0)
    s = o.sqrt(z)
    sq = o.sqrt(o.fmax((P + z) * (P + z) - 4 * R, 0))
    best = None
    for dif in (o.where(s > 0, Q / o.where(s > 0, s, 1.0), 0.0), o.where(Q >= 0, sq, -sq)):
        t = 0.5 * (P + z - dif)
        w = 0.5 * (P + z + dif)
        h = 0.25 * a
        al1, al2 = 0.5 * a + s, 0.5 * a - s
        be1 = h * h + s * h + t
        be2 = h * h - s * h + w
        F = _residual(a, b, c, d, al1, be1, al2, be2)
        err = sum(o.fabs(f) for f in F)
        if best is None:
            best = (err, al1, be1, al2, be2)
        else:
            use = err < best[0]
            best = tuple(o.where(use, n, m) for n, m in zip((err, al1, be1, al2, be2), best,
                                                             strict=True))
    return best[1:]


def _qrho(al, be, o):
    """Largest root modulus of ``x^2 + al x + be`` and ``disc = al^2/4 - be``."""
    disc = 0.25 * al * al - be
    r = o.where(disc >= 0, 0.5 * o.fabs(al) + o.sqrt(o.fmax(disc, 0)),
                o.sqrt(o.fmax(be, 0)))
    return r, disc


def quartic_rho(a, b, c, d, eta, o):
    """``(rho, relative error estimate)`` of the largest root modulus of the monic quartic.

    Parameters
    ----------
    a, b, c, d : numpy.ndarray or casadi.SX
        Coefficients of ``x^4 + a x^3 + b x^2 + c x + d``.
    eta : sequence
        Bounds of the coefficients' absolute errors (:func:`charpoly4`).
    o : type
        The back end's operations (numpy or SX: ``fmax``, ``sqrt``, ``where``, ...).
    """
    sig = o.fmax(o.fmax(o.fabs(a), o.sqrt(o.fabs(b))),
                 o.fmax(o.cbrt(o.fabs(c)), o.sqrt(o.sqrt(o.fabs(d)))))
    s = o.where(sig > 0, o.pow2_ceil(o.where(sig > 0, sig, 1.0)), 1.0)
    s2 = s * s
    a, b, c, d = a / s, b / s2, c / (s2 * s), d / (s2 * s2)
    ea, eb, ec, ed = eta[0] / s, eta[1] / s2, eta[2] / (s2 * s), eta[3] / (s2 * s2)
    al1, be1, al2, be2 = _factor(a, b, c, d, o)
    for _ in range(NEWTON_STEPS):
        F = _residual(a, b, c, d, al1, be1, al2, be2)
        dx = _solve_newton(al1, be1, al2, be2, *F)
        al1, be1, al2, be2 = al1 + dx[0], be1 + dx[1], al2 + dx[2], be2 + dx[3]
    F = _residual(a, b, c, d, al1, be1, al2, be2)
    r1, disc1 = _qrho(al1, be1, o)
    r2, disc2 = _qrho(al2, be2, o)
    first = r1 >= r2
    rho = o.fmax(r1, r2)
    al, be, disc = (o.where(first, u, v) for u, v in ((al1, al2), (be1, be2), (disc1, disc2)))
    alo, beo = o.where(first, al2, al1), o.where(first, be2, be1)
    # dominant root lambda = x + i y of x^2 + al x + be
    x = o.where(disc >= 0, o.where(al >= 0, -rho, rho), -0.5 * al)
    y = o.where(disc >= 0, 0.0, o.sqrt(o.fmax(-disc, 0)))
    qre = x * x - y * y + alo * x + beo
    qim = 2 * x * y + alo * y
    dp = 2 * o.sqrt(o.fabs(disc)) * o.sqrt(qre * qre + qim * qim)  # |p'(lambda)|
    # perturbation bounds of (a, b, c, d): rounding of the coefficients plus the
    # factorisation residual with its own rounding
    e = (ea + o.fabs(F[0]) + 4 * _U * (o.fabs(al1) + o.fabs(al2)),
         eb + o.fabs(F[1]) + 4 * _U * (o.fabs(be1) + o.fabs(be2) + o.fabs(al1 * al2)),
         ec + o.fabs(F[2]) + 4 * _U * (o.fabs(al1 * be2) + o.fabs(al2 * be1)),
         ed + o.fabs(F[3]) + 4 * _U * o.fabs(be1 * be2))
    # real dominant root: |d lambda| <= sum_k e_k |lambda|^(3-k) / |p'(lambda)|
    r = rho
    est_real = (((e[0] * r + e[1]) * r + e[2]) * r + e[3]) / (dp * r)
    # complex pair: rho = sqrt(be), d be = sum_k g_k d coef_k with d q1 = u x + v from
    # d q1(lambda) = d p(lambda) / q2(lambda): g_k = Re mu - Re lambda Im mu / Im lambda,
    # mu = lambda^(3-k) / q2(lambda); finite as Im lambda -> 0 (no 1/Im lambda blow-up)
    q2 = qre * qre + qim * qim
    mre, mim = qre / q2, -qim / q2
    ysafe = o.where(y != 0, y, 1.0)
    acc = o.fabs(mre - x * mim / ysafe) * e[3]
    dal = o.fabs(mim / ysafe) * e[3]
    for k in (2, 1, 0):
        mre, mim = x * mre - y * mim, x * mim + y * mre
        acc = acc + o.fabs(mre - x * mim / ysafe) * e[k]
        dal = dal + o.fabs(mim / ysafe) * e[k]
    # the pair must stay complex under the perturbation (rho is not smooth where
    # disc = al^2/4 - be changes sign): |d disc| <= |al|/2 |d al| + |d be| << |disc|
    keep = o.land(y != 0, 8 * (0.5 * o.fabs(al) * dal + acc) < o.fabs(disc))
    est_cplx = o.where(keep, acc / (2 * be), np.inf)
    est = o.where(disc >= 0, est_real, est_cplx)
    return rho * s, est


def rho4(A, o=_Sx):
    """``(rho, relative error estimate)`` for a 4 x 4 matrix (SX by default).

    Parameters
    ----------
    A : casadi.SX or numpy.ndarray
        The 4 x 4 matrix (indexable as ``A[i, j]``).
    o : type
        The back end's operations (default SX).
    """
    M = [[A[i, j] for j in range(4)] for i in range(4)]
    Mabs = [[o.fabs(v) for v in row] for row in M]
    coef, eta = charpoly4(M, Mabs)
    return quartic_rho(*coef, eta, o)


def rho4_numpy(mats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched :func:`rho4` on an ``(m, 4, 4)`` array: ``(rho, estimate)``, each ``(m,)``."""
    mats = np.asarray(mats, dtype=float)
    M = [[np.ascontiguousarray(mats[:, i, j]) for j in range(4)] for i in range(4)]
    Mabs = [[np.abs(v) for v in row] for row in M]
    with np.errstate(all="ignore"):
        coef, eta = charpoly4(M, Mabs)
        return quartic_rho(*coef, eta, _Np)
