/* The delayed-inflow flap blade of examples/05_delayed_inflow_blade.py as an FMI 2.0
 * co-simulation FMU: the same fixed-step RK4, the same ring buffer of (beta, beta') over the
 * delay, the same Hermite midpoint values and the same RK4 quadrature of the constraint
 * integrands, operation for operation, so that the two agree to round-off.
 *
 *   beta'' + (g/8)(1 + (4/3)mu sin psi) beta' + [P + (g/8)((4/3)mu cos psi + mu^2 sin 2psi)] beta
 *     = (g/8)[theta (1 + (8/3)mu sin psi + 2mu^2 sin^2 psi) - lambda (4/3 + 2mu sin psi)],
 *   theta = theta0 + theta_s sin psi + theta_c cos psi,  lambda = lam0 + k_lambda beta(psi - tau).
 *
 * Time is psi (rad); one revolution is 2 pi. Inputs theta0, theta_s, theta_c (rad) are held over
 * each doStep. Outputs: beta, beta_dot now, and the running integrals from t = 0 of beta,
 * 2 beta cos psi and 2 beta sin psi (rad^2): the importer differences them over a period and
 * divides by the period to get the constraint means. The initial history is the blade at rest.
 * doStep sizes must be whole multiples of the internal step 2 pi / N (N = steps_per_period).
 * Get/set/serialize FMU state copy everything, the history buffer included.
 *
 * Build: cc -shared -fPIC -O2 -I<fmpy>/c-code delayed_blade.c -o delayed_blade.so -lm
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{8c4e0b1a-5d2f-4d7e-9a61-delayedblade2}"
#define TWO_PI 6.283185307179586

/* Real value references. */
enum { VR_GAMMA, VR_P, VR_MU, VR_LAM0, VR_K, VR_TAU,
       VR_TH0 = 10, VR_THS, VR_THC,
       VR_BETA = 20, VR_DBETA, VR_Q0, VR_Q1, VR_Q2 };
#define VR_N 100 /* Integer: steps_per_period */

typedef struct {
    double gamma, P, mu, lam0, k, tau;
    double th[3];
    double q[3];
    long long step;
    int n, d;
    double h;
} Core;

typedef struct {
    Core c;
    double *bb, *bv; /* ring buffers, d + 1 entries each, or NULL before initialization */
    int initialized;
    fmi2CallbackFunctions cb;
    char name[64];
} Blade;

typedef struct {
    Core c;
    double *bb, *bv;
    int initialized;
} State;

static void logmsg(Blade *b, fmi2Status s, const char *msg) {
    if (b->cb.logger) b->cb.logger(b->cb.componentEnvironment, b->name, s, "error", "%s", msg);
}

static fmi2Status alloc_buffers(Blade *b) {
    Core *c = &b->c;
    double ds = c->tau * c->n / TWO_PI;
    if (c->n <= 0 || fabs(ds - floor(ds + 0.5)) > 1e-9 || floor(ds + 0.5) < 1) {
        logmsg(b, fmi2Error, "steps_per_period must make tau*N/(2 pi) a whole number >= 1");
        return fmi2Error;
    }
    c->d = (int)floor(ds + 0.5);
    c->h = TWO_PI / c->n;
    free(b->bb);
    free(b->bv);
    b->bb = calloc((size_t)c->d + 1, sizeof(double));
    b->bv = calloc((size_t)c->d + 1, sizeof(double));
    return (b->bb && b->bv) ? fmi2OK : fmi2Fatal;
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

static void rk4_step(Blade *bl) {
    Core *c = &bl->c;
    double *bb = bl->bb, *bv = bl->bv, h = c->h;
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

static void set_defaults(Blade *b) {
    Core *c = &b->c;
    memset(c, 0, sizeof *c);
    c->gamma = 5.0;
    c->P = 1.05 * 1.05;
    c->mu = 0.3;
    c->lam0 = 0.03;
    c->k = 0.5;
    c->tau = TWO_PI / 4.0;
    c->n = 256;
}

static double *real_ref(Blade *b, fmi2ValueReference vr) {
    Core *c = &b->c;
    switch (vr) {
    case VR_GAMMA: return &c->gamma;
    case VR_P: return &c->P;
    case VR_MU: return &c->mu;
    case VR_LAM0: return &c->lam0;
    case VR_K: return &c->k;
    case VR_TAU: return &c->tau;
    case VR_TH0: return &c->th[0];
    case VR_THS: return &c->th[1];
    case VR_THC: return &c->th[2];
    case VR_Q0: return &c->q[0];
    case VR_Q1: return &c->q[1];
    case VR_Q2: return &c->q[2];
    default: return NULL;
    }
}

/* ---- common functions ---- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean log) {
    (void)res; (void)visible; (void)log;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, GUID) != 0) return NULL;
    Blade *b = calloc(1, sizeof *b);
    if (!b) return NULL;
    if (cb) b->cb = *cb;
    strncpy(b->name, name ? name : "", sizeof b->name - 1);
    set_defaults(b);
    return b;
}

void fmi2FreeInstance(fmi2Component c) {
    Blade *b = c;
    if (!b) return;
    free(b->bb);
    free(b->bv);
    free(b);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    Blade *b = c;
    if (start != 0.0) {
        logmsg(b, fmi2Error, "the start time must be 0");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Blade *b = c;
    fmi2Status s = alloc_buffers(b);
    if (s == fmi2OK) b->initialized = 1;
    return s;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    Blade *b = c;
    free(b->bb);
    free(b->bv);
    b->bb = b->bv = NULL;
    b->initialized = 0;
    set_defaults(b);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Blade *b = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_BETA || vr[i] == VR_DBETA) {
            if (!b->initialized) return fmi2Error;
            long long j = b->c.step % (b->c.d + 1);
            v[i] = vr[i] == VR_BETA ? b->bb[j] : b->bv[j];
            continue;
        }
        double *p = real_ref(b, vr[i]);
        if (!p) return fmi2Error;
        v[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Blade *b = c;
    for (size_t i = 0; i < n; i++) {
        double *p = real_ref(b, vr[i]);
        if (!p || vr[i] >= VR_Q0 || (b->initialized && vr[i] < VR_TH0)) {
            logmsg(b, fmi2Error, "that variable cannot be set now");
            return fmi2Error;
        }
        *p = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Blade *b = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_N) return fmi2Error;
        v[i] = b->c.n;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Blade *b = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_N || b->initialized) return fmi2Error;
        b->c.n = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

/* ---- FMU state: a deep copy, history buffer included ---- */
static State *copy_state(const Blade *b, State *into) {
    size_t m = (size_t)b->c.d + 1;
    State *s = into ? into : calloc(1, sizeof *s);
    if (!s) return NULL;
    if (into) {
        free(s->bb);
        free(s->bv);
    }
    s->c = b->c;
    s->initialized = b->initialized;
    s->bb = s->bv = NULL;
    if (b->initialized) {
        s->bb = malloc(m * sizeof(double));
        s->bv = malloc(m * sizeof(double));
        if (!s->bb || !s->bv) return NULL;
        memcpy(s->bb, b->bb, m * sizeof(double));
        memcpy(s->bv, b->bv, m * sizeof(double));
    }
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) {
    State *s = copy_state(c, *st);
    if (!s) return fmi2Fatal;
    *st = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) {
    Blade *b = c;
    const State *s = st;
    if (!s) return fmi2Error;
    size_t m = (size_t)s->c.d + 1;
    free(b->bb);
    free(b->bv);
    b->bb = b->bv = NULL;
    b->c = s->c;
    b->initialized = s->initialized;
    if (s->initialized) {
        b->bb = malloc(m * sizeof(double));
        b->bv = malloc(m * sizeof(double));
        if (!b->bb || !b->bv) return fmi2Fatal;
        memcpy(b->bb, s->bb, m * sizeof(double));
        memcpy(b->bv, s->bv, m * sizeof(double));
    }
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) {
    (void)c;
    State *s = *st;
    if (s) {
        free(s->bb);
        free(s->bv);
        free(s);
    }
    *st = NULL;
    return fmi2OK;
}

static size_t serialized_size(const State *s) {
    return sizeof(Core) + sizeof(int) + (s->initialized ? 2 * ((size_t)s->c.d + 1) * sizeof(double) : 0);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *size) {
    (void)c;
    *size = serialized_size(st);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte out[], size_t size) {
    (void)c;
    const State *s = st;
    if (size < serialized_size(s)) return fmi2Error;
    size_t m = s->initialized ? ((size_t)s->c.d + 1) * sizeof(double) : 0;
    memcpy(out, &s->c, sizeof(Core));
    memcpy(out + sizeof(Core), &s->initialized, sizeof(int));
    if (m) {
        memcpy(out + sizeof(Core) + sizeof(int), s->bb, m);
        memcpy(out + sizeof(Core) + sizeof(int) + m, s->bv, m);
    }
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *st) {
    (void)c;
    if (size < sizeof(Core) + sizeof(int)) return fmi2Error;
    State *s = *st ? *st : calloc(1, sizeof(State));
    if (!s) return fmi2Fatal;
    free(s->bb);
    free(s->bv);
    s->bb = s->bv = NULL;
    memcpy(&s->c, in, sizeof(Core));
    memcpy(&s->initialized, in + sizeof(Core), sizeof(int));
    if (size != serialized_size(s)) return fmi2Error;
    if (s->initialized) {
        size_t m = ((size_t)s->c.d + 1) * sizeof(double);
        s->bb = malloc(m);
        s->bv = malloc(m);
        if (!s->bb || !s->bv) return fmi2Fatal;
        memcpy(s->bb, in + sizeof(Core) + sizeof(int), m);
        memcpy(s->bv, in + sizeof(Core) + sizeof(int) + m, m);
    }
    *st = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                        fmi2Real dz[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return fmi2Error;
}

/* ---- co-simulation ---- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real dt, fmi2Boolean noSetPrior) {
    (void)t; (void)noSetPrior;
    Blade *b = c;
    if (!b->initialized) return fmi2Error;
    double steps = dt / b->c.h;
    long long m = (long long)floor(steps + 0.5);
    if (m < 0 || fabs(steps - (double)m) > 1e-8 * (steps > 1.0 ? steps : 1.0)) {
        logmsg(b, fmi2Error, "the communication step must be a whole number of internal steps 2 pi/N");
        return fmi2Error;
    }
    for (long long i = 0; i < m; i++) rk4_step(b);
    long long j = b->c.step % (b->c.d + 1);
    if (!isfinite(b->bb[j]) || !isfinite(b->bv[j]) || !isfinite(b->c.q[0])) {
        logmsg(b, fmi2Error, "the blade diverged");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)c; (void)k; *v = fmi2OK; return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Blade *b = c;
    if (k != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = (double)b->c.step * b->c.h;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)c; (void)k; (void)v; return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)c; (void)k; (void)v; return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)c; (void)k; (void)v; return fmi2Discard;
}
