/* A tracing shim for an FMI 2.0 co-simulation binary, to see what a master calls.
 *
 * scripts/probe_masters.py builds it and repackages an FMU with it: the shim takes the
 * place of binaries/linux64/<id>.so, the real binary sits beside it as <id>.so.real, and
 * every call is forwarded to the real one. Environment:
 *   FMI_TRACE=path          append one line per call: instance, function, arguments, status
 *                           (times as %.17g and as C99 hex floats, values as %.17g);
 *                           the FMU's log messages are traced too and forwarded unchanged
 *   FMI_TRACE_INJECT=function:instance:n:status
 *                           the n-th call (1-based) of that function on that instance is made,
 *                           then reports `status` (0 ok .. 4 fatal) instead of its own
 * The FMI 2.0 types are declared here, so that the shim builds with a bare C compiler.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef int fmi2Status;
typedef int fmi2Type;
typedef int fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

static void *real;
static FILE *trace;
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

/* Instances: the component, its name, the callbacks handed to the real FMU (kept for its
 * lifetime, as FMI 2.0 allows the FMU to keep the pointer) and the master's logger. */
#define MAX_INSTANCES 64
static struct {
    fmi2Component c;
    char name[1024];
    fmi2CallbackFunctions cb;
    fmi2CallbackLogger master_logger;
    fmi2ComponentEnvironment env;
} inst[MAX_INSTANCES];

/* The injection: function, instance, call number, status; and the calls counted so far. */
static char inj_fn[64], inj_inst[1024];
static long inj_n, inj_count;
static int inj_status = -1;

static void *resolve(const char *fn)
{
    void *f = dlsym(real, fn);
    if (!f) {
        fprintf(stderr, "fmi_trace: %s missing in the real binary\n", fn);
        abort();
    }
    return f;
}

__attribute__((constructor)) static void load_real(void)
{
    Dl_info info;
    char path[4096];
    if (!dladdr((void *)&load_real, &info) || snprintf(path, sizeof path, "%s.real", info.dli_fname) >= (int)sizeof path) {
        fprintf(stderr, "fmi_trace: cannot find my own path\n");
        abort();
    }
    real = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!real) {
        fprintf(stderr, "fmi_trace: %s\n", dlerror());
        abort();
    }
    const char *p = getenv("FMI_TRACE");
    if (p && *p) trace = fopen(p, "a");
    const char *j = getenv("FMI_TRACE_INJECT");
    if (j && sscanf(j, "%63[^:]:%1023[^:]:%ld:%d", inj_fn, inj_inst, &inj_n, &inj_status) != 4) inj_status = -1;
}

static const char *name_of(fmi2Component c)
{
    for (int i = 0; i < MAX_INSTANCES; i++)
        if (inst[i].c == c && c) return inst[i].name;
    return "?";
}

static void out(const char *fmt, ...)
{
    if (!trace) return;
    va_list ap;
    va_start(ap, fmt);
    pthread_mutex_lock(&lock);
    vfprintf(trace, fmt, ap);
    fflush(trace);
    pthread_mutex_unlock(&lock);
    va_end(ap);
}

/* The status the master sees: the real one, or the injected one on the chosen call. */
static fmi2Status outcome(const char *fn, fmi2Component c, fmi2Status s)
{
    if (inj_status < 0 || strcmp(fn, inj_fn) || strcmp(name_of(c), inj_inst)) return s;
    pthread_mutex_lock(&lock);
    long n = ++inj_count;
    pthread_mutex_unlock(&lock);
    if (n != inj_n) return s;
    out("%s %s INJECTED status %d (real %d)\n", name_of(c), fn, inj_status, s);
    return inj_status;
}

static void shim_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                        fmi2String message, ...)
{
    char buf[8192];
    va_list ap;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap);
    va_end(ap);
    out("%s LOG status %d [%s] %s\n", name, status, category, buf);
    for (int i = 0; i < MAX_INSTANCES; i++)
        if (inst[i].env == env && inst[i].master_logger && !strcmp(inst[i].name, name)) {
            inst[i].master_logger(env, name, status, category, "%s", buf);
            return;
        }
}

/* Values of a Get/Set call, as "vr=value" pairs. */
static void values_real(const char *fn, fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Real *v,
                        fmi2Status s)
{
    if (!trace) return;
    char line[16384];
    int k = snprintf(line, sizeof line, "%s %s n=%zu", name_of(c), fn, n);
    for (size_t i = 0; i < n && k < (int)sizeof line - 64; i++) k += snprintf(line + k, sizeof line - k, " %u=%.17g", vr[i], v[i]);
    out("%s -> %d\n", line, s);
}

static void values_int(const char *fn, fmi2Component c, const fmi2ValueReference *vr, size_t n, const int *v, fmi2Status s)
{
    if (!trace) return;
    char line[16384];
    int k = snprintf(line, sizeof line, "%s %s n=%zu", name_of(c), fn, n);
    for (size_t i = 0; i < n && k < (int)sizeof line - 32; i++) k += snprintf(line + k, sizeof line - k, " %u=%d", vr[i], v[i]);
    out("%s -> %d\n", line, s);
}

#define REAL(fn, ret, params) \
    typedef ret(*fn##_t) params;    \
    static fn##_t real_##fn;        \
    static fn##_t get_##fn(void) { return real_##fn ? real_##fn : (real_##fn = (fn##_t)resolve(#fn)); }

REAL(fmi2GetTypesPlatform, const char *, (void))
REAL(fmi2GetVersion, const char *, (void))
REAL(fmi2SetDebugLogging, fmi2Status, (fmi2Component, fmi2Boolean, size_t, const fmi2String[]))
REAL(fmi2Instantiate, fmi2Component, (fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean))
REAL(fmi2FreeInstance, void, (fmi2Component))
REAL(fmi2SetupExperiment, fmi2Status, (fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real))
REAL(fmi2EnterInitializationMode, fmi2Status, (fmi2Component))
REAL(fmi2ExitInitializationMode, fmi2Status, (fmi2Component))
REAL(fmi2Terminate, fmi2Status, (fmi2Component))
REAL(fmi2Reset, fmi2Status, (fmi2Component))
REAL(fmi2GetReal, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]))
REAL(fmi2GetInteger, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]))
REAL(fmi2GetBoolean, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]))
REAL(fmi2GetString, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]))
REAL(fmi2SetReal, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]))
REAL(fmi2SetInteger, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[]))
REAL(fmi2SetBoolean, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Boolean[]))
REAL(fmi2SetString, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2String[]))
REAL(fmi2GetFMUstate, fmi2Status, (fmi2Component, fmi2FMUstate *))
REAL(fmi2SetFMUstate, fmi2Status, (fmi2Component, fmi2FMUstate))
REAL(fmi2FreeFMUstate, fmi2Status, (fmi2Component, fmi2FMUstate *))
REAL(fmi2SerializedFMUstateSize, fmi2Status, (fmi2Component, fmi2FMUstate, size_t *))
REAL(fmi2SerializeFMUstate, fmi2Status, (fmi2Component, fmi2FMUstate, fmi2Byte[], size_t))
REAL(fmi2DeSerializeFMUstate, fmi2Status, (fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *))
REAL(fmi2GetDirectionalDerivative, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2ValueReference[], size_t, const fmi2Real[], fmi2Real[]))
REAL(fmi2SetRealInputDerivatives, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], const fmi2Real[]))
REAL(fmi2GetRealOutputDerivatives, fmi2Status, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], fmi2Real[]))
REAL(fmi2DoStep, fmi2Status, (fmi2Component, fmi2Real, fmi2Real, fmi2Boolean))
REAL(fmi2CancelStep, fmi2Status, (fmi2Component))
REAL(fmi2GetStatus, fmi2Status, (fmi2Component, const fmi2StatusKind, fmi2Status *))
REAL(fmi2GetRealStatus, fmi2Status, (fmi2Component, const fmi2StatusKind, fmi2Real *))
REAL(fmi2GetIntegerStatus, fmi2Status, (fmi2Component, const fmi2StatusKind, fmi2Integer *))
REAL(fmi2GetBooleanStatus, fmi2Status, (fmi2Component, const fmi2StatusKind, fmi2Boolean *))
REAL(fmi2GetStringStatus, fmi2Status, (fmi2Component, const fmi2StatusKind, fmi2String *))

const char *fmi2GetTypesPlatform(void) { return get_fmi2GetTypesPlatform()(); }
const char *fmi2GetVersion(void) { return get_fmi2GetVersion()(); }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging_on)
{
    int i = 0;
    pthread_mutex_lock(&lock);
    while (i < MAX_INSTANCES && (inst[i].c || inst[i].name[0])) i++;
    if (i == MAX_INSTANCES) {
        pthread_mutex_unlock(&lock);
        return NULL;
    }
    snprintf(inst[i].name, sizeof inst[i].name, "%s", name ? name : "");
    inst[i].cb = *cb;
    inst[i].master_logger = cb->logger;
    inst[i].env = cb->componentEnvironment;
    inst[i].cb.logger = shim_logger;
    pthread_mutex_unlock(&lock);
    fmi2Component c = get_fmi2Instantiate()(name, type, guid, resources, &inst[i].cb, visible, logging_on);
    inst[i].c = c;
    out("%s fmi2Instantiate type=%d visible=%d loggingOn=%d logger=%s -> %s\n", inst[i].name, type, visible, logging_on,
        cb->logger ? "set" : "NULL", c ? "ok" : "NULL");
    if (!c) inst[i].name[0] = 0;
    return c;
}

void fmi2FreeInstance(fmi2Component c)
{
    out("%s fmi2FreeInstance\n", name_of(c));
    get_fmi2FreeInstance()(c);
    for (int i = 0; i < MAX_INSTANCES; i++)
        if (inst[i].c == c) inst[i].c = NULL, inst[i].name[0] = 0;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[])
{
    fmi2Status s = get_fmi2SetDebugLogging()(c, on, n, cats);
    out("%s fmi2SetDebugLogging on=%d n=%zu -> %d\n", name_of(c), on, n, s);
    return outcome("fmi2SetDebugLogging", c, s);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stop_defined, fmi2Real stop)
{
    fmi2Status s = get_fmi2SetupExperiment()(c, tol_defined, tol, start, stop_defined, stop);
    out("%s fmi2SetupExperiment tolerance=%d:%.17g start=%.17g stop=%d:%.17g -> %d\n", name_of(c), tol_defined, tol, start,
        stop_defined, stop, s);
    return outcome("fmi2SetupExperiment", c, s);
}

#define SIMPLE(fn)                                   \
    fmi2Status fn(fmi2Component c)                   \
    {                                                \
        fmi2Status s = get_##fn()(c);                \
        out("%s " #fn " -> %d\n", name_of(c), s);    \
        return outcome(#fn, c, s);                   \
    }
SIMPLE(fmi2EnterInitializationMode)
SIMPLE(fmi2ExitInitializationMode)
SIMPLE(fmi2Terminate)
SIMPLE(fmi2Reset)
SIMPLE(fmi2CancelStep)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    fmi2Status s = get_fmi2GetReal()(c, vr, n, v);
    values_real("fmi2GetReal", c, vr, n, v, s);
    return outcome("fmi2GetReal", c, s);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    fmi2Status s = get_fmi2SetReal()(c, vr, n, v);
    values_real("fmi2SetReal", c, vr, n, v, s);
    return outcome("fmi2SetReal", c, s);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    fmi2Status s = get_fmi2GetInteger()(c, vr, n, v);
    values_int("fmi2GetInteger", c, vr, n, v, s);
    return outcome("fmi2GetInteger", c, s);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    fmi2Status s = get_fmi2SetInteger()(c, vr, n, v);
    values_int("fmi2SetInteger", c, vr, n, v, s);
    return outcome("fmi2SetInteger", c, s);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    fmi2Status s = get_fmi2GetBoolean()(c, vr, n, v);
    values_int("fmi2GetBoolean", c, vr, n, v, s);
    return outcome("fmi2GetBoolean", c, s);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{
    fmi2Status s = get_fmi2SetBoolean()(c, vr, n, v);
    values_int("fmi2SetBoolean", c, vr, n, v, s);
    return outcome("fmi2SetBoolean", c, s);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    fmi2Status s = get_fmi2GetString()(c, vr, n, v);
    out("%s fmi2GetString n=%zu -> %d\n", name_of(c), n, s);
    return outcome("fmi2GetString", c, s);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{
    fmi2Status s = get_fmi2SetString()(c, vr, n, v);
    out("%s fmi2SetString n=%zu -> %d\n", name_of(c), n, s);
    return outcome("fmi2SetString", c, s);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior)
{
    fmi2Status s = get_fmi2DoStep()(c, t, h, no_prior);
    out("%s fmi2DoStep t=%.17g (%a) h=%.17g (%a) noSetFMUStatePriorToCurrentPoint=%d -> %d\n", name_of(c), t, t, h, h,
        no_prior, s);
    return outcome("fmi2DoStep", c, s);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st)
{
    fmi2Status s = get_fmi2GetFMUstate()(c, st);
    out("%s fmi2GetFMUstate -> %d\n", name_of(c), s);
    return outcome("fmi2GetFMUstate", c, s);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st)
{
    fmi2Status s = get_fmi2SetFMUstate()(c, st);
    out("%s fmi2SetFMUstate -> %d\n", name_of(c), s);
    return outcome("fmi2SetFMUstate", c, s);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st)
{
    fmi2Status s = get_fmi2FreeFMUstate()(c, st);
    out("%s fmi2FreeFMUstate -> %d\n", name_of(c), s);
    return outcome("fmi2FreeFMUstate", c, s);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *n)
{
    fmi2Status s = get_fmi2SerializedFMUstateSize()(c, st, n);
    out("%s fmi2SerializedFMUstateSize -> %d\n", name_of(c), s);
    return outcome("fmi2SerializedFMUstateSize", c, s);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n)
{
    fmi2Status s = get_fmi2SerializeFMUstate()(c, st, b, n);
    out("%s fmi2SerializeFMUstate -> %d\n", name_of(c), s);
    return outcome("fmi2SerializeFMUstate", c, s);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st)
{
    fmi2Status s = get_fmi2DeSerializeFMUstate()(c, b, n, st);
    out("%s fmi2DeSerializeFMUstate -> %d\n", name_of(c), s);
    return outcome("fmi2DeSerializeFMUstate", c, s);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real du[], fmi2Real dz[])
{
    fmi2Status s = get_fmi2GetDirectionalDerivative()(c, u, nu, z, nz, du, dz);
    out("%s fmi2GetDirectionalDerivative -> %d\n", name_of(c), s);
    return outcome("fmi2GetDirectionalDerivative", c, s);
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[],
                                       const fmi2Real v[])
{
    fmi2Status s = get_fmi2SetRealInputDerivatives()(c, vr, n, o, v);
    out("%s fmi2SetRealInputDerivatives n=%zu -> %d\n", name_of(c), n, s);
    return outcome("fmi2SetRealInputDerivatives", c, s);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[],
                                        fmi2Real v[])
{
    fmi2Status s = get_fmi2GetRealOutputDerivatives()(c, vr, n, o, v);
    out("%s fmi2GetRealOutputDerivatives n=%zu -> %d\n", name_of(c), n, s);
    return outcome("fmi2GetRealOutputDerivatives", c, s);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v)
{
    fmi2Status s = get_fmi2GetStatus()(c, k, v);
    out("%s fmi2GetStatus kind=%d -> %d\n", name_of(c), k, s);
    return outcome("fmi2GetStatus", c, s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{
    fmi2Status s = get_fmi2GetRealStatus()(c, k, v);
    out("%s fmi2GetRealStatus kind=%d -> %d\n", name_of(c), k, s);
    return outcome("fmi2GetRealStatus", c, s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v)
{
    fmi2Status s = get_fmi2GetIntegerStatus()(c, k, v);
    out("%s fmi2GetIntegerStatus kind=%d -> %d\n", name_of(c), k, s);
    return outcome("fmi2GetIntegerStatus", c, s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
{
    fmi2Status s = get_fmi2GetBooleanStatus()(c, k, v);
    out("%s fmi2GetBooleanStatus kind=%d -> %d\n", name_of(c), k, s);
    return outcome("fmi2GetBooleanStatus", c, s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v)
{
    fmi2Status s = get_fmi2GetStringStatus()(c, k, v);
    out("%s fmi2GetStringStatus kind=%d -> %d\n", name_of(c), k, s);
    return outcome("fmi2GetStringStatus", c, s);
}
