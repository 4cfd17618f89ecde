/* Spectral radius of each matrix of a stack: balance, Hessenberg, Francis double-shift QR.
 *
 * Compiled at run time by hybrid_opt/rho_kernel.py (cached by a hash of this source).
 * Per matrix (row-major, n x n, copied; the input is not modified):
 *   1. diagonal balancing by powers of two (EISPACK balanc / LAPACK dgebal, job 'S'),
 *   2. reduction to upper Hessenberg form by stabilised elimination (EISPACK elmhes),
 *   3. eigenvalues by the Francis double-shift QR iteration (EISPACK hqr, eigenvalues only),
 *   4. rho = max |lambda| and a flag for the a-posteriori guard:
 *        0  accepted,
 *        1  QR did not converge in ITMAX iterations per eigenvalue,
 *        2  the dominant eigenvalue has another eigenvalue within GAP * rho (nearly
 *           repeated or defective: ill-conditioned, the caller recomputes it),
 *        3  non-finite result, or sum of eigenvalues != trace beyond TRACE_TOL * ||A||_F
 *           (similarity invariant: catches a broken iteration).
 */
#include <math.h>
#include <string.h>

#define ITMAX 60
#define STOP 1e-2  /* early stop margin; must be >= the gap of the guard */

static void balance(int n, double *a)
{
    const double radix = 2.0, sqrdx = 4.0;
    int noconv = 1, sweeps = 0;
    while (noconv && sweeps++ < 200) {
        noconv = 0;
        for (int i = 0; i < n; i++) {
            double c = 0.0, r = 0.0;
            for (int j = 0; j < n; j++) {
                if (j != i) {
                    c += fabs(a[j * n + i]);
                    r += fabs(a[i * n + j]);
                }
            }
            if (c == 0.0 || r == 0.0 || !isfinite(c) || !isfinite(r))
                continue;
            double g = r / radix, f = 1.0, s = c + r;
            int k = 0;
            while (c < g && k++ < 1000) { f *= radix; c *= sqrdx; }
            g = r * radix;
            k = 0;
            while (c >= g && k++ < 1000) { f /= radix; c /= sqrdx; }
            if ((c + r) / f < 0.95 * s) {
                noconv = 1;
                g = 1.0 / f;
                for (int j = 0; j < n; j++) a[i * n + j] *= g;
                for (int j = 0; j < n; j++) a[j * n + i] *= f;
            }
        }
    }
}

/* Reduction to upper Hessenberg form by stabilised elementary similarity transformations
 * (EISPACK elmhes: Gaussian elimination with partial pivoting, half the flops of orthes). */
static void hessenberg(int n, double *a)
{
    for (int m = 1; m < n - 1; m++) {
        double x = 0.0;
        int i = m;
        for (int j = m; j < n; j++) {
            if (fabs(a[j * n + m - 1]) > fabs(x)) {
                x = a[j * n + m - 1];
                i = j;
            }
        }
        if (i != m) {
            for (int j = m - 1; j < n; j++) {
                double t = a[i * n + j]; a[i * n + j] = a[m * n + j]; a[m * n + j] = t;
            }
            for (int j = 0; j < n; j++) {
                double t = a[j * n + i]; a[j * n + i] = a[j * n + m]; a[j * n + m] = t;
            }
        }
        if (x != 0.0) {
            for (i = m + 1; i < n; i++) {
                double y = a[i * n + m - 1];
                if (y != 0.0) {
                    y /= x;
                    a[i * n + m - 1] = 0.0;
                    for (int j = m; j < n; j++) a[i * n + j] -= y * a[m * n + j];
                    for (int j = 0; j < n; j++) a[j * n + m] += y * a[j * n + i];
                }
            }
        }
    }
}

#define A(i, j) a[((i) - 1) * n + ((j) - 1)]
#define SIGN(x, y) ((y) >= 0.0 ? fabs(x) : -fabs(x))

/* Eigenvalues of the upper Hessenberg matrix a (1-based indexing through A). */
static int hqr(int n, double *a, double *wr, double *wi, int *found, double *rest)
{
    int nn, m, l, k, j, its, i, mmin;
    double z = 0, y, x, w, v, u, t, s, r = 0, q = 0, p = 0, anorm = 0.0;
    wr--; wi--;
    for (i = 1; i <= n; i++)
        for (j = (i - 1 > 1 ? i - 1 : 1); j <= n; j++) anorm += fabs(A(i, j));
    nn = n;
    t = 0.0;
    while (nn >= 1) {
        if (nn < n) {
            /* early stop: the eigenvalues left (those of rows/columns 1..nn) lie in the
               disc of radius ||H(1:nn, 1:nn)||_inf; if that is below (1 - STOP) times the
               largest modulus found, none of them is dominant or near the dominant one */
            double best = 0.0, bound = 0.0;
            for (i = nn + 1; i <= n; i++) {
                double mod = hypot(wr[i], wi[i]);
                if (mod > best) best = mod;
            }
            for (i = 1; i <= nn; i++) {
                double rs = 0.0;
                for (j = (i - 1 > 1 ? i - 1 : 1); j <= nn; j++) rs += fabs(A(i, j) + (i == j ? t : 0.0));
                if (rs > bound) bound = rs;
            }
            if (bound < (1.0 - STOP) * best) {
                double tr = 0.0;
                for (i = 1; i <= nn; i++) tr += A(i, i) + t;
                *found = n - nn;
                *rest = tr;
                return 0;
            }
        }
        its = 0;
        do {
            for (l = nn; l >= 2; l--) {
                s = fabs(A(l - 1, l - 1)) + fabs(A(l, l));
                if (s == 0.0) s = anorm;
                if (fabs(A(l, l - 1)) + s == s) {
                    A(l, l - 1) = 0.0;
                    break;
                }
            }
            x = A(nn, nn);
            if (l == nn) {
                wr[nn] = x + t;
                wi[nn--] = 0.0;
            } else {
                y = A(nn - 1, nn - 1);
                w = A(nn, nn - 1) * A(nn - 1, nn);
                if (l == nn - 1) {
                    p = 0.5 * (y - x);
                    q = p * p + w;
                    z = sqrt(fabs(q));
                    x += t;
                    if (q >= 0.0) {
                        z = p + SIGN(z, p);
                        wr[nn - 1] = wr[nn] = x + z;
                        if (z != 0.0) wr[nn] = x - w / z;
                        wi[nn - 1] = wi[nn] = 0.0;
                    } else {
                        wr[nn - 1] = wr[nn] = x + p;
                        wi[nn - 1] = -(wi[nn] = z);
                    }
                    nn -= 2;
                } else {
                    if (its == ITMAX) return 1;
                    if (its == 10 || its == 20 || its == 40) {
                        t += x;
                        for (i = 1; i <= nn; i++) A(i, i) -= x;
                        s = fabs(A(nn, nn - 1)) + fabs(A(nn - 1, nn - 2));
                        y = x = 0.75 * s;
                        w = -0.4375 * s * s;
                    }
                    ++its;
                    for (m = nn - 2; m >= l; m--) {
                        z = A(m, m);
                        r = x - z;
                        s = y - z;
                        p = (r * s - w) / A(m + 1, m) + A(m, m + 1);
                        q = A(m + 1, m + 1) - z - r - s;
                        r = A(m + 2, m + 1);
                        s = fabs(p) + fabs(q) + fabs(r);
                        p /= s;
                        q /= s;
                        r /= s;
                        if (m == l) break;
                        u = fabs(A(m, m - 1)) * (fabs(q) + fabs(r));
                        v = fabs(p) * (fabs(A(m - 1, m - 1)) + fabs(z) + fabs(A(m + 1, m + 1)));
                        if (u + v == v) break;
                    }
                    for (i = m + 2; i <= nn; i++) {
                        A(i, i - 2) = 0.0;
                        if (i != m + 2) A(i, i - 3) = 0.0;
                    }
                    for (k = m; k <= nn - 1; k++) {
                        if (k != m) {
                            p = A(k, k - 1);
                            q = A(k + 1, k - 1);
                            r = 0.0;
                            if (k != nn - 1) r = A(k + 2, k - 1);
                            if ((x = fabs(p) + fabs(q) + fabs(r)) != 0.0) {
                                p /= x;
                                q /= x;
                                r /= x;
                            }
                        }
                        if ((s = SIGN(sqrt(p * p + q * q + r * r), p)) != 0.0) {
                            if (k == m) {
                                if (l != m) A(k, k - 1) = -A(k, k - 1);
                            } else {
                                A(k, k - 1) = -s * x;
                            }
                            p += s;
                            x = p / s;
                            y = q / s;
                            z = r / s;
                            q /= p;
                            r /= p;
                            {   /* rows k, k+1 (, k+2), columns k..nn: hoisted, unaliased */
                                double *restrict r0 = &A(k, 1), *restrict r1 = &A(k + 1, 1);
                                if (k != nn - 1) {
                                    double *restrict r2 = &A(k + 2, 1);
                                    for (j = k - 1; j < nn; j++) {
                                        double pj = r0[j] + q * r1[j] + r * r2[j];
                                        r2[j] -= pj * z;
                                        r1[j] -= pj * y;
                                        r0[j] -= pj * x;
                                    }
                                } else {
                                    for (j = k - 1; j < nn; j++) {
                                        double pj = r0[j] + q * r1[j];
                                        r1[j] -= pj * y;
                                        r0[j] -= pj * x;
                                    }
                                }
                            }
                            mmin = nn < k + 3 ? nn : k + 3;
                            for (i = l; i <= mmin; i++) {
                                p = x * A(i, k) + y * A(i, k + 1);
                                if (k != nn - 1) {
                                    p += z * A(i, k + 2);
                                    A(i, k + 2) -= p * r;
                                }
                                A(i, k + 1) -= p * q;
                                A(i, k) -= p;
                            }
                        }
                    }
                }
            }
        } while (l < nn - 1);
    }
    *found = n;
    *rest = 0.0;
    return 0;
}

#undef A

/* work: n*n + 3*n doubles (a, wr, wi, v).  Returns the number of flagged matrices. */
int rho_stack(long count, int n, const double *mats, double gap, double trace_tol,
              double *rho, int *flag, double *work)
{
    double *a = work, *wr = work + (long)n * n, *wi = wr + n, *v = wi + n;
    int bad = 0;
    for (long c = 0; c < count; c++) {
        const double *src = mats + c * (long)n * n;
        double tr = 0.0, fro = 0.0;
        for (int i = 0; i < n; i++) tr += src[i * n + i];
        for (long i = 0; i < (long)n * n; i++) fro += src[i] * src[i];
        fro = sqrt(fro);
        memcpy(a, src, sizeof(double) * (size_t)n * (size_t)n);
        balance(n, a);
        hessenberg(n, a);
        int found = 0;
        double rest = 0.0;
        int f = hqr(n, a, wr, wi, &found, &rest);
        double best = -1.0, sum = rest;
        int d = n - 1;
        /* hqr stores eigenvalues from the bottom: the found ones are n-found .. n-1 */
        if (f == 0) {
            for (int i = n - found; i < n; i++) {
                double mod = hypot(wr[i], wi[i]);
                sum += wr[i];
                if (mod > best) { best = mod; d = i; }
            }
            if (!isfinite(best) || !isfinite(sum) || !(fabs(sum - tr) <= trace_tol * fro))
                f = 3;
        }
        if (f == 0) {
            for (int i = n - found; i < n; i++) {
                if (i != d && hypot(wr[i] - wr[d], wi[i] - wi[d]) <= gap * best) {
                    f = 2;
                    break;
                }
            }
        }
        rho[c] = best;
        flag[c] = f;
        bad += f != 0;
    }
    return bad;
}
