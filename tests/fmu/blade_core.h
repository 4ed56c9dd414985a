/* The delayed-inflow flap blade of examples/05_delayed_inflow_blade.py, independent of any FMI
 * version: the same fixed-step RK4, the same ring buffer of (beta, beta') over the delay, the
 * same Hermite midpoint values and the same RK4 quadrature of the constraint integrands,
 * operation for operation, so that C and Python agree to round-off. delayed_blade.c (FMI 2.0)
 * and delayed_blade_fmi3.c (FMI 3.0) wrap it.
 *
 *   beta'' + (g/8)(1 + (4/3)mu sin psi) beta' + [P + (g/8)((4/3)mu cos psi + mu^2 sin 2psi)] beta
 *     = (g/8)[theta (1 + (8/3)mu sin psi + 2mu^2 sin^2 psi) - lambda (4/3 + 2mu sin psi)],
 *   theta = theta0 + theta_s sin psi + theta_c cos psi,  lambda = lam0 + k_lambda beta(psi - tau).
 *
 * Time is psi (rad); one revolution is 2 pi. The initial history is the blade at rest.
 */
#ifndef BLADE_CORE_H
#define BLADE_CORE_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TWO_PI 6.283185307179586

/* Value references (FMI 2.0: Real, except VR_N Integer; FMI 3.0: Float64, VR_N Int32). */
enum { VR_GAMMA, VR_P, VR_MU, VR_LAM0, VR_K, VR_TAU,
       VR_TH0 = 10, VR_THS, VR_THC,
       VR_BETA = 20, VR_DBETA, VR_Q0, VR_Q1, VR_Q2,
       VR_N = 100 };

typedef struct {
    double gamma, P, mu, lam0, k, tau;
    double th[3];
    double q[3]; /* running integrals of beta, 2 beta cos psi, 2 beta sin psi from psi = 0 */
    long long step;
    int n, d;
    double h;
} Core;

/* The whole state: parameters, inputs, integrals, step count and the history buffers. */
typedef struct {
    Core c;
    double *bb, *bv; /* ring buffers of beta, beta' at psi_j, j = step - d .. step, index j mod (d+1) */
    int initialized;
} Sim;

static void sim_defaults(Sim *s) {
    free(s->bb);
    free(s->bv);
    memset(s, 0, sizeof *s);
    s->c.gamma = 5.0;
    s->c.P = 1.05 * 1.05;
    s->c.mu = 0.3;
    s->c.lam0 = 0.03;
    s->c.k = 0.5;
    s->c.tau = TWO_PI / 4.0;
    s->c.n = 256;
}

/* 0 ok; -1 steps_per_period does not fit the delay; -2 out of memory. */
static int sim_initialize(Sim *s) {
    Core *c = &s->c;
    double ds = c->tau * c->n / TWO_PI;
    if (c->n <= 0 || fabs(ds - floor(ds + 0.5)) > 1e-9 || floor(ds + 0.5) < 1) return -1;
    c->d = (int)floor(ds + 0.5);
    c->h = TWO_PI / c->n;
    free(s->bb);
    free(s->bv);
    s->bb = calloc((size_t)c->d + 1, sizeof(double));
    s->bv = calloc((size_t)c->d + 1, sizeof(double));
    if (!s->bb || !s->bv) return -2;
    s->initialized = 1;
    return 0;
}

static void sim_free(Sim *s) {
    free(s->bb);
    free(s->bv);
    s->bb = s->bv = NULL;
}

/* Deep copy src into dst (dst's buffers are replaced); 0 ok, -2 out of memory. */
static int sim_copy(Sim *dst, const Sim *src) {
    size_t m = ((size_t)src->c.d + 1) * sizeof(double);
    sim_free(dst);
    dst->c = src->c;
    dst->initialized = src->initialized;
    if (!src->initialized) return 0;
    dst->bb = malloc(m);
    dst->bv = malloc(m);
    if (!dst->bb || !dst->bv) return -2;
    memcpy(dst->bb, src->bb, m);
    memcpy(dst->bv, src->bv, m);
    return 0;
}

static size_t sim_serialized_size(const Sim *s) {
    return sizeof(Core) + sizeof(int) + (s->initialized ? 2 * ((size_t)s->c.d + 1) * sizeof(double) : 0);
}

static int sim_serialize(const Sim *s, unsigned char *out, size_t size) {
    size_t m = s->initialized ? ((size_t)s->c.d + 1) * sizeof(double) : 0;
    if (size < sim_serialized_size(s)) return -1;
    memcpy(out, &s->c, sizeof(Core));
    memcpy(out + sizeof(Core), &s->initialized, sizeof(int));
    if (m) {
        memcpy(out + sizeof(Core) + sizeof(int), s->bb, m);
        memcpy(out + sizeof(Core) + sizeof(int) + m, s->bv, m);
    }
    return 0;
}

/* 0 ok, -1 malformed, -2 out of memory. */
static int sim_deserialize(Sim *s, const unsigned char *in, size_t size) {
    if (size < sizeof(Core) + sizeof(int)) return -1;
    sim_free(s);
    memcpy(&s->c, in, sizeof(Core));
    memcpy(&s->initialized, in + sizeof(Core), sizeof(int));
    if (size != sim_serialized_size(s)) {
        s->initialized = 0;
        return -1;
    }
    if (s->initialized) {
        size_t m = ((size_t)s->c.d + 1) * sizeof(double);
        s->bb = malloc(m);
        s->bv = malloc(m);
        if (!s->bb || !s->bv) return -2;
        memcpy(s->bb, in + sizeof(Core) + sizeof(int), m);
        memcpy(s->bv, in + sizeof(Core) + sizeof(int) + m, m);
    }
    return 0;
}

static double accel(const Core *c, double psi, double beta, double v, double bd) {
    double s = sin(psi), co = cos(psi), g8 = c->gamma / 8.0, mu = c->mu;
    double theta = c->th[0] + c->th[1] * s + c->th[2] * co;
    double lam = c->lam0 + c->k * bd;
    double damping = g8 * (1.0 + 4.0 / 3.0 * mu * s);
    double stiffness = c->P + g8 * (4.0 / 3.0 * mu * co + mu * mu * 2.0 * s * co);
    double forcing = g8 * (theta * (1.0 + 8.0 / 3.0 * mu * s + 2.0 * mu * mu * s * s)
                           - lam * (4.0 / 3.0 + 2.0 * mu * s));
    return forcing - damping * v - stiffness * beta;
}

static void rk4_step(Sim *sim) {
    Core *c = &sim->c;
    double *bb = sim->bb, *bv = sim->bv, h = c->h;
    long long k = c->step, d1 = c->d + 1;
    double psi = (double)(k % c->n) * h;
    long long i0 = (k - c->d) % d1, i1 = (k - c->d + 1) % d1;
    if (i0 < 0) i0 += d1;
    if (i1 < 0) i1 += d1;
    double bd0 = bb[i0], bd1 = bb[i1];
    double bdm = 0.5 * (bd0 + bd1) + h * (bv[i0] - bv[i1]) / 8.0;
    double b = bb[k % d1], v = bv[k % d1];
    double pm = psi + 0.5 * h, pe = psi + h;
    double a1 = accel(c, psi, b, v, bd0);
    double b2 = b + 0.5 * h * v, v2 = v + 0.5 * h * a1;
    double a2 = accel(c, pm, b2, v2, bdm);
    double b3 = b + 0.5 * h * v2, v3 = v + 0.5 * h * a2;
    double a3 = accel(c, pm, b3, v3, bdm);
    double b4 = b + h * v3, v4 = v + h * a3;
    double a4 = accel(c, pe, b4, v4, bd1);
    double cm = cos(pm), sm = sin(pm), w1 = b, w4 = b4, w23 = b2 + b3;
    c->q[0] += h / 6.0 * (w1 + 2.0 * w23 + w4);
    c->q[1] += h / 6.0 * (2.0 * w1 * cos(psi) + 4.0 * w23 * cm + 2.0 * w4 * cos(pe));
    c->q[2] += h / 6.0 * (2.0 * w1 * sin(psi) + 4.0 * w23 * sm + 2.0 * w4 * sin(pe));
    double nb = b + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
    double nv = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    c->step = k + 1;
    bb[c->step % d1] = nb;
    bv[c->step % d1] = nv;
}

/* Advance by dt (a whole number of internal steps): 0 ok, -1 dt does not fit, -3 diverged. */
static int sim_do_step(Sim *s, double dt) {
    if (!s->initialized) return -1;
    double steps = dt / s->c.h;
    long long m = (long long)floor(steps + 0.5);
    if (m < 0 || fabs(steps - (double)m) > 1e-8 * (steps > 1.0 ? steps : 1.0)) return -1;
    for (long long i = 0; i < m; i++) rk4_step(s);
    long long j = s->c.step % (s->c.d + 1);
    if (!isfinite(s->bb[j]) || !isfinite(s->bv[j]) || !isfinite(s->c.q[0])) return -3;
    return 0;
}

/* Read a real variable: 0 ok, -1 unknown (or beta before initialization). */
static int sim_get(const Sim *s, unsigned vr, double *v) {
    const Core *c = &s->c;
    switch (vr) {
    case VR_GAMMA: *v = c->gamma; return 0;
    case VR_P: *v = c->P; return 0;
    case VR_MU: *v = c->mu; return 0;
    case VR_LAM0: *v = c->lam0; return 0;
    case VR_K: *v = c->k; return 0;
    case VR_TAU: *v = c->tau; return 0;
    case VR_TH0: case VR_THS: case VR_THC: *v = c->th[vr - VR_TH0]; return 0;
    case VR_Q0: case VR_Q1: case VR_Q2: *v = c->q[vr - VR_Q0]; return 0;
    case VR_BETA: case VR_DBETA:
        if (!s->initialized) return -1;
        *v = (vr == VR_BETA ? s->bb : s->bv)[c->step % (c->d + 1)];
        return 0;
    default: return -1;
    }
}

/* Set a real variable: parameters only before initialization, inputs any time. 0 ok, -1 not. */
static int sim_set(Sim *s, unsigned vr, double v) {
    Core *c = &s->c;
    if (vr >= VR_TH0 && vr <= VR_THC) {
        c->th[vr - VR_TH0] = v;
        return 0;
    }
    if (s->initialized) return -1;
    switch (vr) {
    case VR_GAMMA: c->gamma = v; return 0;
    case VR_P: c->P = v; return 0;
    case VR_MU: c->mu = v; return 0;
    case VR_LAM0: c->lam0 = v; return 0;
    case VR_K: c->k = v; return 0;
    case VR_TAU: c->tau = v; return 0;
    default: return -1;
    }
}

#endif
