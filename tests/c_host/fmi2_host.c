/* Minimal FMI 2.0 Co-Simulation host for the hgrbs tests: a plain C program (no Python in it).
 *
 *   fmi2_host <binary.so> <resources URI> <guid> <vr=value | -> <steps> <dt> <out vr>...
 *
 * dlopens the FMU binary (the test extracts the FMU), instantiates it, sets one Real start value
 * (or none with "-"), setupExperiment(0), enter/exit initialization, <steps> doSteps of <dt>,
 * prints "t out..." (%.17g) after each step, terminates and frees.  Log messages go to stderr as
 * "LOG <status> <category>: <message>".  Exit codes: 0 done, 3 fmi2Instantiate returned NULL,
 * 4 an FMI call returned a status worse than fmi2Warning, 2 bad usage or binary not loadable.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void* fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef void (*logger_t)(void*, const char*, fmi2Status, const char*, const char*, ...);
typedef struct {
    logger_t logger;
    void* (*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void*);
    void (*stepFinished)(void*, fmi2Status);
    void* componentEnvironment;
} fmi2CallbackFunctions;

static void host_logger(void* env, const char* name, fmi2Status s, const char* cat, const char* msg, ...)
{
    static const char* names[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    va_list ap;
    if (!name || !cat || !msg) {      /* the loader promises never to pass NULL */
        fprintf(stderr, "LOG NULL-STRING name=%p category=%p message=%p\n", (void*)name, (void*)cat, (void*)msg);
        return;
    }
    fprintf(stderr, "LOG %s %s: ", (unsigned)s < 6 ? names[s] : "?", cat);
    va_start(ap, msg);
    vfprintf(stderr, msg, ap);
    va_end(ap);
    fputc('\n', stderr);
}

#define SYM(var, type, name) __typeof__(type) var = (__typeof__(type))dlsym(lib, name); \
    if (!var) { fprintf(stderr, "missing symbol %s\n", name); return 2; }
#define CHECK(call) do { fmi2Status s_ = (call); if (s_ > fmi2Warning) { \
    fprintf(stderr, "%s returned status %d\n", #call, (int)s_); rc = 4; goto done; } } while (0)

int main(int argc, char** argv)
{
    int rc = 0;
    if (argc < 7) {
        fprintf(stderr, "usage: %s binary.so resourcesURI guid vr=value|- steps dt outvr...\n", argv[0]);
        return 2;
    }
    void* lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen failed: %s\n", dlerror()); return 2; }
    SYM(getVersion, const char* (*)(void), "fmi2GetVersion");
    SYM(instantiate, fmi2Component (*)(const char*, int, const char*, const char*, const fmi2CallbackFunctions*, int, int),
        "fmi2Instantiate");
    SYM(freeInstance, void (*)(fmi2Component), "fmi2FreeInstance");
    SYM(setup, fmi2Status (*)(fmi2Component, int, double, double, int, double), "fmi2SetupExperiment");
    SYM(enterInit, fmi2Status (*)(fmi2Component), "fmi2EnterInitializationMode");
    SYM(exitInit, fmi2Status (*)(fmi2Component), "fmi2ExitInitializationMode");
    SYM(setReal, fmi2Status (*)(fmi2Component, const fmi2ValueReference*, size_t, const double*), "fmi2SetReal");
    SYM(getReal, fmi2Status (*)(fmi2Component, const fmi2ValueReference*, size_t, double*), "fmi2GetReal");
    SYM(doStep, fmi2Status (*)(fmi2Component, double, double, int), "fmi2DoStep");
    SYM(terminate, fmi2Status (*)(fmi2Component), "fmi2Terminate");

    fprintf(stderr, "fmi2GetVersion: %s\n", getVersion());
    fmi2CallbackFunctions cb = {host_logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("host", 1 /* fmi2CoSimulation */, argv[3], argv[2], &cb, 0, 0);
    if (!c) { fprintf(stderr, "fmi2Instantiate returned NULL\n"); return 3; }

    int steps = atoi(argv[5]);
    double dt = atof(argv[6]), t = 0.0;
    size_t nout = (size_t)(argc - 7);
    fmi2ValueReference* outs = calloc(nout + 1, sizeof *outs);
    double* vals = calloc(nout + 1, sizeof *vals);
    for (size_t i = 0; i < nout; i++) outs[i] = (fmi2ValueReference)strtoul(argv[7 + i], NULL, 10);

    CHECK(setup(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(enterInit(c));
    if (strcmp(argv[4], "-") != 0) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[4], NULL, 10);
        const char* eq = strchr(argv[4], '=');
        double v = eq ? atof(eq + 1) : 0.0;
        CHECK(setReal(c, &vr, 1, &v));
    }
    CHECK(exitInit(c));
    for (int k = 0; k < steps; k++) {
        CHECK(doStep(c, t, dt, 1));
        t = (k + 1) * dt;
        CHECK(getReal(c, outs, nout, vals));
        printf("%.17g", t);
        for (size_t i = 0; i < nout; i++) printf(" %.17g", vals[i]);
        printf("\n");
    }
    CHECK(terminate(c));
done:
    freeInstance(c);
    free(outs);
    free(vals);
    fflush(stdout);
    return rc;
}
