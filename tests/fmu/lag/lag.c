/* A first-order lag as an FMI 2.0 co-simulation FMU, written by hand in C for blocksim's tests
 * and the `fmu` block's example: y' = (k u - y) / T, stepped exactly for the input held over
 * each communication step, y(t + h) = k u + (y(t) - k u) exp(-h / T). Build: ./build.sh. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef const char *fmi2String;
typedef int fmi2Boolean;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Status; /* 0 OK, 3 error */
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define GUID "{blocksim-test-lag-1}"
enum { VR_U, VR_Y, VR_K, VR_T, N_VARS };

typedef struct {
    double v[N_VARS];
    double t;
    fmi2CallbackFunctions cb;
    char name[64];
} Lag;

static fmi2Status fail(Lag *c, const char *message) {
    if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, 3, "logStatusError", "%s", message);
    return 3;
}

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }

fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources; (void)visible; (void)logging;
    if (type != 1 || !guid || strcmp(guid, GUID) != 0) return NULL;
    Lag *c = calloc(1, sizeof(Lag));
    if (!c) return NULL;
    if (cb) c->cb = *cb;
    strncpy(c->name, name ? name : "lag", sizeof c->name - 1);
    c->v[VR_K] = 2.0;
    c->v[VR_T] = 0.5;
    return c;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cats) {
    (void)c; (void)on; (void)n; (void)cats; return 0;
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start, fmi2Boolean sd, fmi2Real stop) {
    (void)td; (void)tol; (void)sd; (void)stop;
    ((Lag *)c)->t = start;
    return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Lag *l = c;
    if (!(l->v[VR_T] > 0)) return fail(l, "T must be > 0");
    return 0;
}
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return 0; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *value) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VARS) return fail(c, "no such value reference");
        value[i] = ((Lag *)c)->v[vr[i]];
    }
    return 0;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Real *value) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VARS || vr[i] == VR_Y) return fail(c, "cannot set this variable");
        ((Lag *)c)->v[vr[i]] = value[i];
    }
    return 0;
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Lag *l = c;
    (void)no_prior;
    if (fabs(t - l->t) > 1e-9 * (1 + fabs(t))) return fail(l, "doStep from the wrong time");
    double target = l->v[VR_K] * l->v[VR_U];
    l->v[VR_Y] = target + (l->v[VR_Y] - target) * exp(-h / l->v[VR_T]);
    l->t = t + h;
    return 0;
}

/* The rest of the FMI 2.0 co-simulation API: not provided (an error). */
#define UNSUPPORTED(name, ...) fmi2Status name(fmi2Component c, __VA_ARGS__) { return fail(c, #name " is not provided"); }
UNSUPPORTED(fmi2GetInteger, const fmi2ValueReference *vr, size_t n, int *v)
UNSUPPORTED(fmi2GetBoolean, const fmi2ValueReference *vr, size_t n, fmi2Boolean *v)
UNSUPPORTED(fmi2GetString, const fmi2ValueReference *vr, size_t n, fmi2String *v)
UNSUPPORTED(fmi2SetInteger, const fmi2ValueReference *vr, size_t n, const int *v)
UNSUPPORTED(fmi2SetBoolean, const fmi2ValueReference *vr, size_t n, const fmi2Boolean *v)
UNSUPPORTED(fmi2SetString, const fmi2ValueReference *vr, size_t n, const fmi2String *v)
UNSUPPORTED(fmi2GetFMUstate, void **s)
UNSUPPORTED(fmi2SetFMUstate, void *s)
UNSUPPORTED(fmi2FreeFMUstate, void **s)
UNSUPPORTED(fmi2SerializedFMUstateSize, void *s, size_t *n)
UNSUPPORTED(fmi2SerializeFMUstate, void *s, char *b, size_t n)
UNSUPPORTED(fmi2DeSerializeFMUstate, const char *b, size_t n, void **s)
UNSUPPORTED(fmi2GetDirectionalDerivative, const fmi2ValueReference *u, size_t nu, const fmi2ValueReference *k, size_t nk, const fmi2Real *dk, fmi2Real *du)
UNSUPPORTED(fmi2SetRealInputDerivatives, const fmi2ValueReference *vr, size_t n, const int *o, const fmi2Real *v)
UNSUPPORTED(fmi2GetRealOutputDerivatives, const fmi2ValueReference *vr, size_t n, const int *o, fmi2Real *v)
UNSUPPORTED(fmi2GetStatus, int kind, int *v)
UNSUPPORTED(fmi2GetRealStatus, int kind, fmi2Real *v)
UNSUPPORTED(fmi2GetIntegerStatus, int kind, int *v)
UNSUPPORTED(fmi2GetBooleanStatus, int kind, fmi2Boolean *v)
UNSUPPORTED(fmi2GetStringStatus, int kind, fmi2String *v)
fmi2Status fmi2CancelStep(fmi2Component c) { return fail(c, "fmi2CancelStep is not provided"); }
