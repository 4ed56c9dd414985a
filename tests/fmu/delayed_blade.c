/* The delayed-inflow flap blade (blade_core.h) as an FMI 2.0 co-simulation FMU.
 *
 * Inputs theta0, theta_s, theta_c (rad) are held over each doStep. Outputs: beta, beta_dot now,
 * and the running integrals from t = 0 of beta, 2 beta cos psi and 2 beta sin psi: the importer
 * differences them over a period and divides by the period to get the constraint means.
 * doStep sizes must be whole multiples of the internal step 2 pi / N (N = steps_per_period).
 * Get/set/serialize FMU state copy everything, the history buffer included.
 *
 * Build: cc -shared -fPIC -O2 -I<fmpy>/c-code delayed_blade.c -o delayed_blade.so -lm
 */
#include "fmi2Functions.h"
#include "blade_core.h"

#define GUID "{8c4e0b1a-5d2f-4d7e-9a61-delayedblade2}"

typedef struct {
    Sim s;
    fmi2CallbackFunctions cb;
    char name[64];
} Blade;

static fmi2Status fail(Blade *b, fmi2Status st, const char *msg) {
    if (b->cb.logger) b->cb.logger(b->cb.componentEnvironment, b->name, st, "error", "%s", msg);
    return st;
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
    sim_defaults(&b->s);
    return b;
}

void fmi2FreeInstance(fmi2Component c) {
    Blade *b = c;
    if (!b) return;
    sim_free(&b->s);
    free(b);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    return start == 0.0 ? fmi2OK : fail(c, fmi2Error, "the start time must be 0");
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Blade *b = c;
    int r = sim_initialize(&b->s);
    if (r == -1) return fail(b, fmi2Error, "steps_per_period must make tau*N/(2 pi) a whole number >= 1");
    return r == 0 ? fmi2OK : fmi2Fatal;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    sim_defaults(&((Blade *)c)->s);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Blade *b = c;
    for (size_t i = 0; i < n; i++)
        if (sim_get(&b->s, vr[i], &v[i])) return fail(b, fmi2Error, "no such Real variable now");
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Blade *b = c;
    for (size_t i = 0; i < n; i++)
        if (sim_set(&b->s, vr[i], v[i])) return fail(b, fmi2Error, "that variable cannot be set now");
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Blade *b = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_N) return fmi2Error;
        v[i] = b->s.c.n;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Blade *b = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_N || b->s.initialized) return fail(b, fmi2Error, "that variable cannot be set now");
        b->s.c.n = v[i];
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
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) {
    Sim *s = *st ? *st : calloc(1, sizeof(Sim));
    if (!s || sim_copy(s, &((Blade *)c)->s)) return fmi2Fatal;
    *st = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) {
    if (!st) return fmi2Error;
    return sim_copy(&((Blade *)c)->s, st) ? fmi2Fatal : fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) {
    (void)c;
    if (*st) {
        sim_free(*st);
        free(*st);
    }
    *st = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *size) {
    (void)c;
    *size = sim_serialized_size(st);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte out[], size_t size) {
    (void)c;
    return sim_serialize(st, (unsigned char *)out, size) ? fmi2Error : fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *st) {
    (void)c;
    Sim *s = *st ? *st : calloc(1, sizeof(Sim));
    if (!s) return fmi2Fatal;
    *st = s;
    return sim_deserialize(s, (const unsigned char *)in, size) ? fmi2Error : fmi2OK;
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
    switch (sim_do_step(&b->s, dt)) {
    case 0: return fmi2OK;
    case -3: return fail(b, fmi2Error, "the blade diverged");
    default: return fail(b, fmi2Error, "the communication step must be a whole number of steps 2 pi/N");
    }
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)c; (void)k; *v = fmi2OK; return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Blade *b = c;
    if (k != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = (double)b->s.c.step * b->s.c.h;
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
