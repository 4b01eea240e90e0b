/* Memory and lifecycle driver for tests/test_memory.py: runs FMU lifecycles through the FMI 2.0
 * C API of one or more FMU binaries, with errors provoked in between, under valgrind memcheck
 * or natively.
 *
 *   memcheck_driver MODE N SPEC...
 *
 * MODE
 *   cycles   load every library once; N times, for every FMU: one lifecycle (below); FMU states
 *            all freed before fmi2FreeInstance. Prints the heap in use (mallinfo2) after
 *            cycle N/10 and after cycle N, and the thread counts.
 *   states   as cycles, but every lifecycle leaves two FMU states (one from fmi2GetFMUstate, one
 *            from fmi2DeSerializeFMUstate) allocated at fmi2FreeInstance: the FMU must free them.
 *   load     N times, for every FMU: dlopen, one short lifecycle, dlclose. Prints how many
 *            dlclose calls really unloaded the library (dlopen RTLD_NOLOAD fails afterwards).
 *
 * SPEC: a text file describing one FMU, one item a line:
 *   so PATH | guid GUID | resources URI | step H | steps K
 *   real VR X | integer VR X | boolean VR X     parameters set before initialization
 *   input VR | output VR                          a Real input set and a Real output read each step
 *   bad_real VR X                                 a parameter value that makes
 *                                                 fmi2ExitInitializationMode fail (error state)
 *
 * One lifecycle: fmi2Instantiate with a wrong GUID (NULL); fmi2Instantiate; fmi2DoStep before
 * initialization (error); fmi2SetupExperiment; parameters; fmi2GetReal of an unknown value
 * reference, fmi2SetReal of NaN (errors); enter/exit initialization; K steps (input, step,
 * output) and a step from the wrong time (error); fmi2GetFMUstate, steps, fmi2SetFMUstate;
 * serialize (too small a buffer: error; then right), deserialize it, restore it; deserialize
 * garbage and a truncated copy (errors); fmi2SetFMUstate(NULL) (error); fmi2FreeFMUstate;
 * fmi2Terminate; fmi2Reset; a parameter that fails initialization (error state); fmi2Reset;
 * fmi2FreeInstance.
 *
 * Output: "key value" lines on stdout. Exit status 0 unless a call that must succeed failed
 * (then the message is on stderr and the status is 2).
 */
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <malloc.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef int fmi2Boolean;
typedef double fmi2Real;
typedef int fmi2Integer;
enum { OK = 0, WARNING = 1, DISCARD = 2, ERROR = 3, FATAL = 4 };

typedef void (*Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} Callbacks;

typedef struct {
    void *dll;
    fmi2Component (*Instantiate)(const char *, int, const char *, const char *, const Callbacks *, fmi2Boolean, fmi2Boolean);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*Reset)(fmi2Component);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Integer *);
    fmi2Status (*SetBoolean)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Boolean *);
    fmi2Status (*GetFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SetFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*FreeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SerializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*SerializeFMUstate)(fmi2Component, fmi2FMUstate, char *, size_t);
    fmi2Status (*DeSerializeFMUstate)(fmi2Component, const char *, size_t, fmi2FMUstate *);
    fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
} Api;

#define MAXP 32
typedef struct {
    char so[4096], guid[128], resources[4096];
    double step;
    int steps;
    int np;
    char ptype[MAXP];
    unsigned pvr[MAXP];
    double pval[MAXP];
    unsigned input, output;
    unsigned bad_vr;
    double bad_val;
    int has_bad;
    Api api;
} Fmu;

static long n_messages, n_errors_logged;

static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[4096];
    va_list ap;
    (void)env; (void)name; (void)category;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    n_messages++;
    if (status >= ERROR) n_errors_logged++;
    if (getenv("MEMCHECK_VERBOSE")) fprintf(stderr, "[%d] %s\n", status, buf);
}

static const Callbacks callbacks = {logger, NULL, NULL, NULL, NULL};

static void die(const char *what, const Fmu *f) {
    fprintf(stderr, "memcheck_driver: %s failed (%s)\n", what, f ? f->so : "");
    exit(2);
}

static int count_threads(void) {
    int n = 0;
    DIR *d = opendir("/proc/self/task");
    struct dirent *e;
    if (!d) return -1;
    while ((e = readdir(d)))
        if (e->d_name[0] != '.') n++;
    closedir(d);
    return n;
}

static void read_spec(const char *path, Fmu *f) {
    FILE *fp = fopen(path, "r");
    char key[64], rest[4096];
    memset(f, 0, sizeof *f);
    f->step = 1e-3;
    f->steps = 5;
    if (!fp) die("open spec", NULL);
    while (fscanf(fp, "%63s %4095[^\n]", key, rest) == 2) {
        if (!strcmp(key, "so")) strcpy(f->so, rest);
        else if (!strcmp(key, "guid")) strcpy(f->guid, rest);
        else if (!strcmp(key, "resources")) strcpy(f->resources, rest);
        else if (!strcmp(key, "step")) f->step = atof(rest);
        else if (!strcmp(key, "steps")) f->steps = atoi(rest);
        else if (!strcmp(key, "input")) f->input = (unsigned)atol(rest);
        else if (!strcmp(key, "output")) f->output = (unsigned)atol(rest);
        else if (!strcmp(key, "bad_real")) { f->has_bad = 1; sscanf(rest, "%u %lf", &f->bad_vr, &f->bad_val); }
        else if (f->np < MAXP && (!strcmp(key, "real") || !strcmp(key, "integer") || !strcmp(key, "boolean"))) {
            f->ptype[f->np] = key[0];
            sscanf(rest, "%u %lf", &f->pvr[f->np], &f->pval[f->np]);
            f->np++;
        }
    }
    fclose(fp);
}

#define SYM(name) do { *(void **)&f->api.name = dlsym(f->api.dll, "fmi2" #name); if (!f->api.name) die("dlsym fmi2" #name, f); } while (0)

static void load(Fmu *f) {
    f->api.dll = dlopen(f->so, RTLD_NOW | RTLD_LOCAL);
    if (!f->api.dll) { fprintf(stderr, "%s\n", dlerror()); die("dlopen", f); }
    SYM(Instantiate); SYM(FreeInstance); SYM(SetupExperiment); SYM(EnterInitializationMode);
    SYM(ExitInitializationMode); SYM(Terminate); SYM(Reset); SYM(GetReal); SYM(SetReal); SYM(SetInteger);
    SYM(SetBoolean); SYM(GetFMUstate); SYM(SetFMUstate); SYM(FreeFMUstate); SYM(SerializedFMUstateSize);
    SYM(SerializeFMUstate); SYM(DeSerializeFMUstate); SYM(DoStep);
}

static int unload(Fmu *f) {
    /* 1 if the library is really gone afterwards */
    void *again;
    dlclose(f->api.dll);
    f->api.dll = NULL;
    again = dlopen(f->so, RTLD_NOW | RTLD_NOLOAD);
    if (again) { dlclose(again); return 0; }
    return 1;
}

static void expect(fmi2Status s, int want_ok, const char *what, const Fmu *f) {
    if (want_ok && s > WARNING) die(what, f);
    if (!want_ok && s <= WARNING) { fprintf(stderr, "memcheck_driver: %s should have failed\n", what); exit(2); }
}

static void set_params(const Fmu *f, fmi2Component c) {
    for (int k = 0; k < f->np; k++) {
        fmi2ValueReference vr = f->pvr[k];
        if (f->ptype[k] == 'r') { double x = f->pval[k]; expect(f->api.SetReal(c, &vr, 1, &x), 1, "set real parameter", f); }
        else if (f->ptype[k] == 'i') { int x = (int)f->pval[k]; expect(f->api.SetInteger(c, &vr, 1, &x), 1, "set integer parameter", f); }
        else { int x = (int)f->pval[k]; expect(f->api.SetBoolean(c, &vr, 1, &x), 1, "set boolean parameter", f); }
    }
}

static double t_now;

static void steps(const Fmu *f, fmi2Component c, int k) {
    const Api *a = &f->api;
    for (int i = 0; i < k; i++) {
        double u = 0.1 * sin(0.37 * (t_now / f->step + i)), y;
        expect(a->SetReal(c, &f->input, 1, &u), 1, "set input", f);
        expect(a->DoStep(c, t_now, f->step, 0), 1, "fmi2DoStep", f);
        t_now += f->step;
        expect(a->GetReal(c, &f->output, 1, &y), 1, "get output", f);
    }
}

static void lifecycle(const Fmu *f, int leave_states, int short_one) {
    const Api *a = &f->api;
    fmi2Component c;
    fmi2FMUstate s1 = NULL, s2 = NULL, s3 = NULL;
    fmi2ValueReference bad_vr = 999999;
    double y, nan_ = NAN;
    size_t size = 0;
    char *buf, small[8], garbage[64];

    if (!short_one && a->Instantiate("wrong", 1, "{00000000-0000-0000-0000-000000000000}", f->resources, &callbacks, 0, 0))
        die("fmi2Instantiate with a wrong GUID should return NULL", f);
    c = a->Instantiate("inst", 1, f->guid, f->resources, &callbacks, 0, 0);
    if (!c) die("fmi2Instantiate", f);
    t_now = 0.0;
    if (!short_one) expect(a->DoStep(c, 0.0, f->step, 0), 0, "fmi2DoStep before initialization", f);
    expect(a->SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 1, "fmi2SetupExperiment", f);
    set_params(f, c);
    if (!short_one) {
        expect(a->GetReal(c, &bad_vr, 1, &y), 0, "fmi2GetReal of an unknown value reference", f);
        expect(a->SetReal(c, &f->input, 1, &nan_), 0, "fmi2SetReal of NaN", f);
    }
    expect(a->EnterInitializationMode(c), 1, "fmi2EnterInitializationMode", f);
    expect(a->ExitInitializationMode(c), 1, "fmi2ExitInitializationMode", f);
    steps(f, c, f->steps);
    if (short_one) { a->Terminate(c); a->FreeInstance(c); return; }
    expect(a->DoStep(c, t_now + 1.0, f->step, 0), 0, "fmi2DoStep from the wrong time", f);

    expect(a->GetFMUstate(c, &s1), 1, "fmi2GetFMUstate", f);
    double t_saved = t_now;
    steps(f, c, 2);
    expect(a->SetFMUstate(c, s1), 1, "fmi2SetFMUstate", f);
    t_now = t_saved;
    expect(a->SerializedFMUstateSize(c, s1, &size), 1, "fmi2SerializedFMUstateSize", f);
    expect(a->SerializeFMUstate(c, s1, small, sizeof small), 0, "fmi2SerializeFMUstate into too small a buffer", f);
    buf = malloc(size);
    expect(a->SerializeFMUstate(c, s1, buf, size), 1, "fmi2SerializeFMUstate", f);
    expect(a->DeSerializeFMUstate(c, buf, size, &s2), 1, "fmi2DeSerializeFMUstate", f);
    expect(a->SetFMUstate(c, s2), 1, "fmi2SetFMUstate (deserialized)", f);
    memset(garbage, 0xA5, sizeof garbage);
    expect(a->DeSerializeFMUstate(c, garbage, sizeof garbage, &s3), 0, "fmi2DeSerializeFMUstate of garbage", f);
    expect(a->DeSerializeFMUstate(c, buf, size / 2, &s3), 0, "fmi2DeSerializeFMUstate of a truncated state", f);
    free(buf);
    expect(a->SetFMUstate(c, NULL), 0, "fmi2SetFMUstate(NULL)", f);
    steps(f, c, 1);
    if (!leave_states) {
        expect(a->FreeFMUstate(c, &s1), 1, "fmi2FreeFMUstate", f);
        expect(a->FreeFMUstate(c, &s2), 1, "fmi2FreeFMUstate", f);
    }
    expect(a->Terminate(c), 1, "fmi2Terminate", f);
    expect(a->Reset(c), 1, "fmi2Reset", f);
    expect(a->SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 1, "fmi2SetupExperiment after reset", f);
    if (f->has_bad) {
        expect(a->SetReal(c, &f->bad_vr, 1, &f->bad_val), 1, "set the failing parameter", f);
        expect(a->EnterInitializationMode(c), 1, "fmi2EnterInitializationMode", f);
        expect(a->ExitInitializationMode(c), 0, "fmi2ExitInitializationMode with a failing parameter", f);
        expect(a->DoStep(c, 0.0, f->step, 0), 0, "fmi2DoStep in the error state", f);
        expect(a->Reset(c), 1, "fmi2Reset from the error state", f);
    }
    a->FreeInstance(c);
}

int main(int argc, char **argv) {
    int nf, n, leave;
    Fmu *fmus;
    const char *mode;
    if (argc < 4) { fprintf(stderr, "usage: %s cycles|states|load N SPEC...\n", argv[0]); return 2; }
    mode = argv[1];
    n = atoi(argv[2]);
    nf = argc - 3;
    fmus = calloc((size_t)nf, sizeof *fmus);
    for (int k = 0; k < nf; k++) read_spec(argv[3 + k], &fmus[k]);
    printf("threads_before_load %d\n", count_threads());
    if (!strcmp(mode, "load")) {
        int unloaded = 0, peak = 0;
        for (int i = 0; i < n; i++)
            for (int k = 0; k < nf; k++) {
                load(&fmus[k]);
                lifecycle(&fmus[k], 0, 1);
                int t = count_threads();
                if (t > peak) peak = t;
                unloaded += unload(&fmus[k]);
            }
        printf("threads_peak %d\n", peak);
        printf("unloaded %d of %d\n", unloaded, n * nf);
        printf("threads_after_unload %d\n", count_threads());
    } else {
        struct mallinfo2 m10 = {0}, mend;
        int peak = 0;
        leave = !strcmp(mode, "states");
        for (int k = 0; k < nf; k++) load(&fmus[k]);
        printf("threads_after_load %d\n", count_threads());
        for (int i = 0; i < n; i++) {
            for (int k = 0; k < nf; k++) {
                lifecycle(&fmus[k], leave, 0);
            }
            int t = count_threads();
            if (t > peak) peak = t;
            if (i + 1 == (n + 1) / 2) m10 = mallinfo2();
            if (getenv("MEMCHECK_TRACE") && (i + 1) % ((n + 9) / 10) == 0) {
                struct mallinfo2 m = mallinfo2();
                printf("heap_at_%d %zu\n", i + 1, m.uordblks + m.hblkhd);
            }
        }
        mend = mallinfo2();
        printf("threads_peak %d\n", peak);
        printf("threads_after_last_free %d\n", count_threads());
        printf("heap_in_use_at_half %zu\n", m10.uordblks + m10.hblkhd);
        printf("heap_in_use_at_end %zu\n", mend.uordblks + mend.hblkhd);
        for (int k = 0; k < nf; k++) unload(&fmus[k]);
        printf("threads_after_unload %d\n", count_threads());
    }
    printf("messages %ld\n", n_messages);
    printf("errors_logged %ld\n", n_errors_logged);
    printf("cycles %d\n", n);
    free(fmus);
    return 0;
}
