/* The benchmark circuits written by hand in C, as a performance-minded C programmer would:
 * quad4 (circuits/bench/quad4.circuit) and the Matsuoka ring (circuits/bench/ring1000.circuit,
 * any N), forward Euler, every operation in the order of Spinal's interpreter so that the
 * outputs are its outputs bit for bit. peers.py builds this with
 *   gcc -O3 -march=native -ffp-contract=off -fno-fast-math -shared -fPIC
 * and calls it through ctypes: one call runs every step, so the state stays in registers or
 * the cache for the whole run, as in a C program's own loop. */
#include <stddef.h>
#include <stdlib.h>

#define TAU 0.04
#define TAU_A 0.6
#define BETA 2.5
#define W_FE -2.0
#define U0 1.0
#define W_C -2.0
#define DT 0.001

/* max(0, u) as Spinal defines it: if 0 > u then 0 else u. */
static inline double max0(double u) { return 0.0 > u ? 0.0 : u; }

/* One Matsuoka oscillator with neighbours l and r (their outputs ye are this step's). The
 * ring's interior loop writes the same body out, so that gcc sees `restrict` and vectorises. */
static inline void osc(size_t i, size_t l, size_t r, double *restrict ue, double *restrict uf,
                       double *restrict ve, double *restrict vf, const double *restrict ye,
                       const double *restrict yf, double k1, double k2) {
    double se = W_C * ye[l] + W_C * ye[r];
    double due = (((-ue[i] + W_FE * yf[i]) - BETA * ve[i]) + U0) + se;
    double duf = ((-uf[i] + W_FE * ye[i]) - BETA * vf[i]) + U0;
    ue[i] += k1 * due;
    uf[i] += k1 * duf;
    ve[i] += k2 * (-ve[i] + ye[i]);
    vf[i] += k2 * (-vf[i] + yf[i]);
}

/* `steps` steps of quad4 from its initial state; trace[t * 4 + i] gets leg i's torque after
 * step t (when trace is not NULL); last[i] the torques after the last step. */
void quad4_run(size_t steps, double *trace, double *last) {
    double ue[4] = {0.01, 0.02, 0.03, 0.04}, uf[4] = {0, 0, 0, 0};
    double ve[4] = {0, 0, 0, 0}, vf[4] = {0, 0, 0, 0};
    const double k1 = DT / TAU, k2 = DT / TAU_A;
    for (size_t t = 0; t < steps; t++) {
        double ye[4], yf[4];
        for (int i = 0; i < 4; i++) {
            ye[i] = max0(ue[i]);
            yf[i] = max0(uf[i]);
        }
        for (size_t i = 0; i < 4; i++) {
            osc(i, (i + 3) & 3, (i + 1) & 3, ue, uf, ve, vf, ye, yf, k1, k2);
        }
        if (trace) {
            for (int i = 0; i < 4; i++) {
                trace[t * 4 + i] = -ue[i] + uf[i];
            }
        }
    }
    for (int i = 0; i < 4; i++) {
        last[i] = -ue[i] + uf[i];
    }
}

/* `steps` steps of the ring of `n` oscillators; trace[t] gets oscillator 0's torque after step
 * t (when not NULL); returns it after the last step, or NaN if memory ran out. */
double ring_run(size_t n, size_t steps, double *trace) {
    double *m = calloc(6 * n, sizeof(double));
    if (!m || n < 3) {
        free(m);
        return 0.0 / 0.0;
    }
    /* Disjoint slices of one allocation: `restrict` tells gcc so. */
    double *restrict ue = m, *restrict uf = m + n, *restrict ve = m + 2 * n;
    double *restrict vf = m + 3 * n, *restrict ye = m + 4 * n, *restrict yf = m + 5 * n;
    for (size_t i = 0; i < n; i++) {
        ue[i] = 0.01 * (double)((i % 7) + 1);
    }
    const double k1 = DT / TAU, k2 = DT / TAU_A;
    for (size_t t = 0; t < steps; t++) {
        for (size_t i = 0; i < n; i++) {
            ye[i] = max0(ue[i]);
            yf[i] = max0(uf[i]);
        }
        /* The two oscillators whose neighbours wrap around, then the interior without a
         * branch, which gcc vectorises. */
        osc(0, n - 1, 1, ue, uf, ve, vf, ye, yf, k1, k2);
        osc(n - 1, n - 2, 0, ue, uf, ve, vf, ye, yf, k1, k2);
        for (size_t i = 1; i + 1 < n; i++) {
            double se = W_C * ye[i - 1] + W_C * ye[i + 1];
            double due = (((-ue[i] + W_FE * yf[i]) - BETA * ve[i]) + U0) + se;
            double duf = ((-uf[i] + W_FE * ye[i]) - BETA * vf[i]) + U0;
            ue[i] += k1 * due;
            uf[i] += k1 * duf;
            ve[i] += k2 * (-ve[i] + ye[i]);
            vf[i] += k2 * (-vf[i] + yf[i]);
        }
        if (trace) {
            trace[t] = -ue[0] + uf[0];
        }
    }
    double out = -ue[0] + uf[0];
    free(m);
    return out;
}
