/* hgrbs FMI 2.0 loader: the binary a host opens (binaries/linux64/<id>.so), in front of pythonfmu's.
 *
 * Why it exists (measured with pythonfmu 0.7):
 *  - pythonfmu's binary does not link libpython: a C host without Python fails with
 *    "undefined symbol: _Py_NoneStruct".  Here, when the process has no Python yet, the libpython the
 *    FMU was built with is loaded RTLD_GLOBAL and the interpreter is started HERE with a PyConfig that
 *    points at the build's environment (recorded in <id>.hgrbs-python.cfg next to this file, each
 *    entry overridable by an environment variable).  pythonfmu then sees Py_IsInitialized() and only
 *    uses PyGILState_Ensure, which works because the GIL is released with PyEval_SaveThread.
 *    Starting the interpreter here (not via pythonfmu's Py_Initialize) also means a Python that cannot
 *    start gives an error status instead of Py_FatalError's abort().
 *  - pythonfmu forwards log messages only when debug logging is on and passes a NULL category:
 *    it is instantiated with loggingOn = true and this file's logger, which never passes NULL,
 *    forwards warning-and-worse always and OK-level messages only when the host turned logging on.
 *  - a slave method refusing a value only logs an error (the call returns OK) and a failed do_step
 *    returns fmi2Discard: a call during which the slave logged an error returns fmi2Error here.
 *
 *  - pythonfmu's fmi2GetReal builds a Python list of the references and calls the slave for every read
 *    (~3 us for the 38 outputs of a step, more than a fifth of what a host pays per step): Reals that are
 *    up to date are read here straight from the slave's value array (the slave hands its arrays over
 *    right after it is constructed: hgrbs_fmi.direct_read.take, holding a reference to the arrays while it
 *    reads them); a reference that is not a Real,
 *    or whose value needs a refresh first (the slave's stale bits), goes to pythonfmu as before.
 *    HGRBS_FMU_DIRECT_READ=0 turns this off; with debug logging on, fmi2Terminate logs how many reads
 *    were direct.
 *
 *  - pythonfmu 0.7's binary corrupts the heap at process exit (the "corrupted double-linked list" abort,
 *    docs/hosts.md): its global std::shared_ptr<PyState> is destroyed by exit()'s C++ static destructors,
 *    then its __attribute__((destructor)) onLibraryUnload, run later by _dl_fini, assigns nullptr to the
 *    destroyed shared_ptr, whose pointer still names the freed control block: a `lock xadd -1` into a
 *    freed 128-byte block (valgrind: "Invalid read of size 4 at finalizePythonInterpreter ... 8 bytes
 *    inside a block of size 128 free'd ... by __run_exit_handlers").  The PyState only starts (and at
 *    unload finalizes) an interpreter pythonfmu started itself, which it never does here (ensure_python
 *    comes first) and no instance holds it, so right after pythonfmu's fmi2Instantiate returns, and no
 *    other is in flight, the loader calls pythonfmu's own finalizePythonInterpreter(): the shared_ptr is
 *    empty when the process exits, and neither destructor touches freed memory.
 *
 * pythonfmu's binary stays in the FMU as <id>.pythonfmu.so; it is opened RTLD_LOCAL | RTLD_DEEPBIND
 * from this file's folder so its fmi2* names never bind to ours.  Neither it nor libpython is ever
 * closed (an interpreter with numba's threads cannot be finalized safely at dlclose time).
 *
 * Python.h is included for the types (PyConfig, PyStatus) only: every Python function is called
 * through dlsym, so this file has no undefined Python symbol and loads in a process without Python.
 * Environment variables: HGRBS_FMU_LIBPYTHON, HGRBS_FMU_PYTHONHOME, HGRBS_FMU_PYTHONPATH (':'-separated),
 * HGRBS_FMU_PYTHON (the interpreter named in the install hint).
 */
#define _GNU_SOURCE
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- FMI 2.0 types (the standard's ABI; declared here so the loader needs no FMI headers) ---------- */
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef void* fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char* fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void* (*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void*);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))
#define MSG_MAX 4096

/* ---- one instance ----------------------------------------------------------------------------- */
typedef struct {
    void* inner;                      /* pythonfmu's fmi2Component */
    fmi2CallbackFunctions host;       /* the host's callbacks (copied: the host may free its struct) */
    fmi2CallbackFunctions mine;       /* handed to pythonfmu, which keeps a pointer to it */
    int debug_on;                     /* the host's fmi2SetDebugLogging / loggingOn flag */
    size_t n_categories;
    char** categories;                /* the host's categories (NULL/0: all) */
    int logged_error;                 /* the slave logged error/fatal during the current call */
    char* name;
    /* direct read (see the top): the slave's arrays, NULL when off; valid while its slave lives */
    const double* d_values;           /* the value of every value reference */
    const unsigned char* d_real;      /* 1 for a Real */
    const long long* d_needs;         /* the refresh bits a read of each reference needs */
    const long long* d_stale;         /* the slave's stale bits: a read needing any of them goes to Python */
    size_t d_n;
    PyObject* d_owner;                /* a reference to the tuple holding those arrays, kept while they are read:
                                         they cannot be freed under the loader (released at reset and free) */
    unsigned long long n_direct, n_reads;
} Inst;

/* ---- the inner binary ------------------------------------------------------------------------- */
static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static void* g_inner_lib = NULL;
static char g_inner_error[MSG_MAX];
static char g_dir[2048];              /* folder of this file */
static char g_stem[2048];             /* this file's path without ".so" */

static int g_instantiating = 0;       /* pythonfmu fmi2Instantiate calls in flight (under g_lock) */

static void* inner_sym(const char* name) { return g_inner_lib ? dlsym(g_inner_lib, name) : NULL; }

/* ---- Python ----------------------------------------------------------------------------------- */
enum { PY_UNKNOWN, PY_READY, PY_FAILED };
static int g_py = PY_UNKNOWN;
static int g_py_started_here = 0;
static char g_py_error[MSG_MAX];
static char g_python_exe[2048];       /* interpreter named in the install hint */
static char g_pythonpath[8192];       /* sys.path entries given to the interpreter started here */
static int g_pythonpath_overridden = 0;

#define PYFN(name) static __typeof__(&name) p_##name
PYFN(Py_IsInitialized); PYFN(Py_GetVersion); PYFN(PyGILState_Ensure); PYFN(PyGILState_Release);
PYFN(PyImport_ImportModule); PYFN(PyErr_Fetch); PYFN(PyErr_NormalizeException); PYFN(PyErr_Clear);
PYFN(PyObject_Str); PYFN(PyUnicode_AsUTF8); PYFN(Py_DecRef); PYFN(PySys_GetObject);
PYFN(PyObject_GetAttrString);
PYFN(PyConfig_InitIsolatedConfig); PYFN(PyConfig_SetBytesString); PYFN(PyConfig_Clear);
PYFN(Py_InitializeFromConfig); PYFN(PyStatus_Exception); PYFN(PyEval_SaveThread);
PYFN(PyList_Insert); PYFN(PyUnicode_DecodeFSDefault);
PYFN(PyObject_CallObject); PYFN(PyTuple_Size); PYFN(PyTuple_GetItem); PYFN(PyLong_AsVoidPtr);
PYFN(PyLong_AsSsize_t);

static int bind_python(void* h, int with_init)
{
#define B(name) if (!(p_##name = (__typeof__(p_##name))dlsym(h, #name))) return 0
    B(Py_IsInitialized); B(Py_GetVersion); B(PyGILState_Ensure); B(PyGILState_Release);
    B(PyImport_ImportModule); B(PyErr_Fetch); B(PyErr_NormalizeException); B(PyErr_Clear);
    B(PyObject_Str); B(PyUnicode_AsUTF8); B(Py_DecRef); B(PySys_GetObject); B(PyObject_GetAttrString);
    B(PyObject_CallObject); B(PyTuple_Size); B(PyTuple_GetItem); B(PyLong_AsVoidPtr); B(PyLong_AsSsize_t);
    if (with_init) {
        B(PyConfig_InitIsolatedConfig); B(PyConfig_SetBytesString); B(PyConfig_Clear);
        B(Py_InitializeFromConfig); B(PyStatus_Exception); B(PyEval_SaveThread);
        B(PyList_Insert); B(PyUnicode_DecodeFSDefault);
    }
#undef B
    return 1;
}

/* ---- helpers ---------------------------------------------------------------------------------- */
static void copy(char* dst, size_t n, const char* src)
{
    if (!src) src = "";
    snprintf(dst, n, "%s", src);
}

/* our own composed text goes to the host's logger as a format string: double its '%' */
static void escape_percent(const char* in, char* out, size_t n)
{
    size_t j = 0;
    for (size_t i = 0; in[i] && j + 2 < n; i++) {
        out[j++] = in[i];
        if (in[i] == '%') out[j++] = '%';
    }
    out[j] = '\0';
}

static const char* status_category(fmi2Status s)
{
    switch (s) {
        case fmi2Warning: return "logStatusWarning";
        case fmi2Discard: return "logStatusDiscard";
        case fmi2Error: return "logStatusError";
        case fmi2Fatal: return "logStatusFatal";
        default: return "logAll";
    }
}

/* a message composed by the loader, sent straight to the host (no debug filter for error/fatal) */
static void host_log(const fmi2CallbackFunctions* f, const char* instance, fmi2Status s, const char* fmt, ...)
{
    char raw[MSG_MAX], esc[2 * MSG_MAX];
    va_list ap;
    if (!f || !f->logger) return;
    va_start(ap, fmt);
    vsnprintf(raw, sizeof raw, fmt, ap);
    va_end(ap);
    escape_percent(raw, esc, sizeof esc);
    f->logger(f->componentEnvironment, instance ? instance : "?", s, status_category(s), esc);
}

/* the logger handed to pythonfmu */
static void inner_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status s,
                         fmi2String category, fmi2String message, ...)
{
    Inst* in = (Inst*)env;
    int forward;
    if (!in) return;
    if (s == fmi2Error || s == fmi2Fatal) in->logged_error = 1;
    if (!category || !category[0]) category = status_category(s);
    if (!message) message = "(pythonfmu passed no message)";
    if (!instance) instance = in->name;
    if (s == fmi2Warning || s == fmi2Discard || s == fmi2Error || s == fmi2Fatal) {
        forward = 1;
    } else {
        forward = in->debug_on;
        if (forward && in->n_categories) {
            forward = 0;
            for (size_t i = 0; i < in->n_categories; i++)
                if (strcmp(in->categories[i], category) == 0) forward = 1;
        }
    }
    /* the slave already doubled '%': the message is passed on as the format with no arguments */
    if (forward && in->host.logger) in->host.logger(in->host.componentEnvironment, instance, s, category, message);
}

/* ---- recorded configuration ------------------------------------------------------------------- */
static void locate_self(void)
{
    Dl_info info;
    if (g_dir[0]) return;
    if (dladdr((void*)&locate_self, &info) && info.dli_fname) {
        copy(g_stem, sizeof g_stem, info.dli_fname);
        size_t n = strlen(g_stem);
        if (n > 3 && strcmp(g_stem + n - 3, ".so") == 0) g_stem[n - 3] = '\0';
        copy(g_dir, sizeof g_dir, info.dli_fname);
        char* slash = strrchr(g_dir, '/');
        if (slash) *slash = '\0'; else copy(g_dir, sizeof g_dir, ".");
    }
}

/* value of key in <stem>.hgrbs-python.cfg (lines "key=value", '#' comments); env var wins */
static int config_value(const char* key, const char* env, char* out, size_t n)
{
    const char* e = getenv(env);
    char path[4096], line[8192];
    FILE* fp;
    if (e) { copy(out, n, e); return 2; }
    out[0] = '\0';
    snprintf(path, sizeof path, "%s.hgrbs-python.cfg", g_stem);
    fp = fopen(path, "r");
    if (!fp) return 0;
    while (fgets(line, sizeof line, fp)) {
        size_t k = strlen(key), l = strlen(line);
        while (l && (line[l - 1] == '\n' || line[l - 1] == '\r')) line[--l] = '\0';
        if (strncmp(line, key, k) == 0 && line[k] == '=') { copy(out, n, line + k + 1); fclose(fp); return 1; }
    }
    fclose(fp);
    return 0;
}

static int load_inner(void)
{
    char path[4096];
    if (g_inner_lib) return 1;
    snprintf(path, sizeof path, "%s.pythonfmu.so", g_stem);
    g_inner_lib = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
    if (!g_inner_lib) {
        const char* err = dlerror();
        snprintf(g_inner_error, sizeof g_inner_error, "cannot load pythonfmu's binary %s: %s", path,
                 err ? err : "unknown dlopen error");
        return 0;
    }
    return 1;
}

/* Make sure an initialized interpreter exists; 1 if so, else 0 with g_py_error set. */
static int ensure_python(void)
{
    char libpython[4096], home[4096], buf[64];
    void* h;
    if (g_py == PY_READY) return 1;
    if (g_py == PY_FAILED) return 0;
    config_value("python", "HGRBS_FMU_PYTHON", g_python_exe, sizeof g_python_exe);

    h = dlsym(RTLD_DEFAULT, "Py_IsInitialized") ? RTLD_DEFAULT : NULL;
    if (h) {
        /* the host already has Python (fmpy, libcosimpy): load nothing, set no paths */
        if (!bind_python(RTLD_DEFAULT, 0)) {
            snprintf(g_py_error, sizeof g_py_error, "the process has a Python without the C API the FMU needs");
            g_py = PY_FAILED; return 0;
        }
        if (p_Py_IsInitialized()) { g_py = PY_READY; return 1; }
        /* Python linked in but never started: start it below if it is the build's version */
    } else {
        config_value("libpython", "HGRBS_FMU_LIBPYTHON", libpython, sizeof libpython);
        if (!libpython[0]) {
            snprintf(g_py_error, sizeof g_py_error, "no libpython recorded for this FMU (%s.hgrbs-python.cfg "
                     "missing) and HGRBS_FMU_LIBPYTHON is not set", g_stem);
            g_py = PY_FAILED; return 0;
        }
        h = dlopen(libpython, RTLD_NOW | RTLD_GLOBAL);
        if (!h) {
            const char* err = dlerror();
            snprintf(g_py_error, sizeof g_py_error, "cannot load libpython %s: %s (set HGRBS_FMU_LIBPYTHON to the "
                     "libpython%d.%d of an environment with the FMU's requirements)", libpython,
                     err ? err : "?", PY_MAJOR_VERSION, PY_MINOR_VERSION);
            g_py = PY_FAILED; return 0;
        }
    }
    if (!bind_python(h, 1)) {
        snprintf(g_py_error, sizeof g_py_error, "%s is not a usable libpython (no PyConfig C API: Python >= 3.8 "
                 "needed; set HGRBS_FMU_LIBPYTHON)", h == RTLD_DEFAULT ? "the process's Python" : libpython);
        g_py = PY_FAILED; return 0;
    }
    snprintf(buf, sizeof buf, "%d.%d", PY_MAJOR_VERSION, PY_MINOR_VERSION);
    {
        const char* v = p_Py_GetVersion();
        size_t k = strlen(buf);
        if (strncmp(v, buf, k) != 0 || (v[k] >= '0' && v[k] <= '9')) {
            snprintf(g_py_error, sizeof g_py_error, "libpython is version %.20s but the FMU's loader was built "
                     "for Python %s", v, buf);
            g_py = PY_FAILED; return 0;
        }
    }
    if (p_Py_IsInitialized()) { g_py = PY_READY; return 1; }   /* another FMU's loader started it */

    config_value("pythonhome", "HGRBS_FMU_PYTHONHOME", home, sizeof home);
    g_pythonpath_overridden = config_value("pythonpath", "HGRBS_FMU_PYTHONPATH", g_pythonpath,
                                           sizeof g_pythonpath) == 2;
    {
        PyConfig config;
        PyStatus st;
        memset(&st, 0, sizeof st);                /* _PyStatus_TYPE_OK */
        p_PyConfig_InitIsolatedConfig(&config);   /* ignores the host's PYTHON* variables, argv, signals */
        config.site_import = 0;     /* sys.path is exactly home's stdlib + the recorded entries */
        config.user_site_directory = 0;
        config.write_bytecode = 0;
        if (home[0])
            st = p_PyConfig_SetBytesString(&config, &config.home, home);
        if (!p_PyStatus_Exception(st) && g_python_exe[0])
            st = p_PyConfig_SetBytesString(&config, &config.executable, g_python_exe);
        if (!p_PyStatus_Exception(st))
            st = p_Py_InitializeFromConfig(&config);
        p_PyConfig_Clear(&config);
        if (p_PyStatus_Exception(st)) {
            snprintf(g_py_error, sizeof g_py_error, "Python %s cannot start (PYTHONHOME %s, PYTHONPATH %s): %s%s%s; "
                     "set HGRBS_FMU_PYTHONHOME / HGRBS_FMU_PYTHONPATH / HGRBS_FMU_LIBPYTHON to a working environment",
                     buf, home[0] ? home : "(default)", g_pythonpath[0] ? g_pythonpath : "(none)",
                     st.func ? st.func : "", st.func ? ": " : "", st.err_msg ? st.err_msg : "unknown error");
            g_py = PY_FAILED; return 0;
        }
        /* the recorded entries go in front of the stdlib (pythonpath_env is ignored by an isolated config) */
        {
            PyObject* path = p_PySys_GetObject("path");
            char entries[sizeof g_pythonpath];
            char* save = NULL;
            Py_ssize_t k = 0;
            copy(entries, sizeof entries, g_pythonpath);
            for (char* e = strtok_r(entries, ":", &save); path && e; e = strtok_r(NULL, ":", &save)) {
                PyObject* u = p_PyUnicode_DecodeFSDefault(e);
                if (u) { p_PyList_Insert(path, k++, u); p_Py_DecRef(u); }
                else p_PyErr_Clear();
            }
        }
        p_PyEval_SaveThread();       /* release the GIL: pythonfmu takes it with PyGILState_Ensure */
        g_py_started_here = 1;
    }
    g_py = PY_READY;
    return 1;
}

/* URI file:///a%20b/resources -> /a b/resources */
static void uri_to_path(const char* uri, char* out, size_t n)
{
    size_t j = 0;
    if (!uri) { out[0] = '\0'; return; }
    if (strncmp(uri, "file://", 7) == 0) uri += 7;
    else if (strncmp(uri, "file:", 5) == 0) uri += 5;
    if (strncmp(uri, "localhost/", 10) == 0) uri += 9;
    for (size_t i = 0; uri[i] && j + 1 < n; i++) {
        if (uri[i] == '%' && uri[i + 1] && uri[i + 2]) {
            char hex[3] = {uri[i + 1], uri[i + 2], 0};
            out[j++] = (char)strtol(hex, NULL, 16);
            i += 2;
        } else out[j++] = uri[i];
    }
    out[j] = '\0';
    while (j > 1 && out[j - 1] == '/') out[--j] = '\0';
}

/* Import every requirement of <resources>/requirements.txt; 0 with msg set on the first failure. */
static int check_requirements(const char* resources, char* msg, size_t n)
{
    char path[4096], line[1024], module[256], exe[2048];
    FILE* fp;
    int ok = 1;
    snprintf(path, sizeof path, "%s/requirements.txt", resources);
    fp = fopen(path, "r");
    if (!fp) return 1;
    PyGILState_STATE gs = p_PyGILState_Ensure();
    copy(exe, sizeof exe, g_python_exe);
    if (!g_py_started_here) {   /* the host's own Python: name its interpreter */
        PyObject* e = p_PySys_GetObject("executable");
        const char* s = e ? p_PyUnicode_AsUTF8(e) : NULL;
        if (s && s[0]) copy(exe, sizeof exe, s);
        else p_PyErr_Clear();
    }
    if (!exe[0]) copy(exe, sizeof exe, "python3");
    while (ok && fgets(line, sizeof line, fp)) {
        size_t j = 0;
        const char* p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '#' || *p == '-') continue;
        for (size_t i = 0; p[i] && j + 1 < sizeof module; i++) {
            char c = p[i];
            if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.')) break;
            module[j++] = c == '-' ? '_' : c;   /* distribution name -> module name (numpy, scipy, numba) */
        }
        module[j] = '\0';
        if (!j) continue;
        PyObject* m = p_PyImport_ImportModule(module);
        if (m) { p_Py_DecRef(m); continue; }
        ok = 0;
        {
            PyObject *t = NULL, *v = NULL, *tb = NULL, *s = NULL, *tn = NULL;
            const char *text = NULL, *tname = NULL;
            p_PyErr_Fetch(&t, &v, &tb);
            p_PyErr_NormalizeException(&t, &v, &tb);
            if (v) s = p_PyObject_Str(v);
            if (s) text = p_PyUnicode_AsUTF8(s);
            if (t) tn = p_PyObject_GetAttrString(t, "__name__");
            if (tn) tname = p_PyUnicode_AsUTF8(tn);
            p_PyErr_Clear();
            if (g_py_started_here && g_pythonpath_overridden) {
                char first[2048];
                copy(first, sizeof first, g_pythonpath);
                char* colon = strchr(first, ':');
                if (colon) *colon = '\0';
                snprintf(msg, n, "cannot import '%s' (%s: %s): install the FMU's requirements with: %s -m pip install "
                         "--target %s -r %s", module, tname ? tname : "ImportError", text ? text : "?", exe,
                         first[0] ? first : "<dir on HGRBS_FMU_PYTHONPATH>", path);
            } else {
                snprintf(msg, n, "cannot import '%s' (%s: %s): install the FMU's requirements with: %s -m pip install "
                         "-r %s", module, tname ? tname : "ImportError", text ? text : "?", exe, path);
            }
            if (s) p_Py_DecRef(s);
            if (tn) p_Py_DecRef(tn);
            if (t) p_Py_DecRef(t);
            if (v) p_Py_DecRef(v);
            if (tb) p_Py_DecRef(tb);
        }
    }
    p_PyGILState_Release(gs);
    fclose(fp);
    return ok;
}

/* Empty pythonfmu's global shared_ptr<PyState> (see the top): called with g_lock held and no pythonfmu
 * fmi2Instantiate in flight, so pythonfmu's createInstance, the only other user of that pointer, cannot
 * run meanwhile.  The PyState's thread has done its only work (Python was running before pythonfmu
 * was called, so the thread only checked that, and returns): the join in its destructor waits for
 * nothing else, and no GIL is needed.  The next fmi2Instantiate makes a new PyState the same way. */
static void release_pythonfmu_state(void)
{
    void (*fin)(void) = (void (*)(void))inner_sym("finalizePythonInterpreter");
    if (fin && p_Py_IsInitialized && p_Py_IsInitialized()) fin();
}

/* ---- FMI functions ---------------------------------------------------------------------------- */
EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

typedef fmi2Component (*instantiate_t)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                       const fmi2CallbackFunctions*, fmi2Boolean, fmi2Boolean);

static void free_inst(Inst* in)
{
    if (!in) return;
    for (size_t i = 0; i < in->n_categories; i++) free(in->categories[i]);
    free(in->categories);
    free(in->name);
    free(in);
}

/* the direct read: take the arrays of the slave pythonfmu has just constructed in this thread (the slave
 * registers them per thread; see the top).  Anything unexpected leaves the direct read off. */
static int direct_read_enabled(void)
{
    static int v = -1;
    if (v < 0) {
        const char* e = getenv("HGRBS_FMU_DIRECT_READ");
        v = !(e && strcmp(e, "0") == 0);
    }
    return v;
}

/* the direct read off, and the reference to the slave's arrays given back (under the GIL) */
static void direct_read_release(Inst* in)
{
    PyObject* owner = in->d_owner;
    in->d_values = NULL; in->d_real = NULL; in->d_needs = NULL; in->d_stale = NULL; in->d_n = 0;
    in->d_owner = NULL;
    if (owner && g_py == PY_READY && p_Py_IsInitialized && p_Py_IsInitialized()) {
        PyGILState_STATE gs = p_PyGILState_Ensure();
        p_Py_DecRef(owner);
        p_PyGILState_Release(gs);
    }
}

/* The slave registers (values, is_real, needs, stale, n, arrays): four addresses, the count and the tuple of
 * the four numpy arrays themselves.  The loader keeps its reference to that tuple (r) for as long as it reads
 * the addresses, so the arrays live at least as long as their reads, whatever the slave does. */
static void direct_read_attach(Inst* in)
{
    PyGILState_STATE gs;
    PyObject *mod, *fn, *r;
    direct_read_release(in);
    if (!direct_read_enabled() || g_py != PY_READY) return;
    gs = p_PyGILState_Ensure();
    mod = p_PyImport_ImportModule("hgrbs_fmi.direct_read");
    fn = mod ? p_PyObject_GetAttrString(mod, "take") : NULL;
    r = fn ? p_PyObject_CallObject(fn, NULL) : NULL;
    if (r && p_PyTuple_Size(r) == 6) {
        void* v = p_PyLong_AsVoidPtr(p_PyTuple_GetItem(r, 0));
        void* k = p_PyLong_AsVoidPtr(p_PyTuple_GetItem(r, 1));
        void* d = p_PyLong_AsVoidPtr(p_PyTuple_GetItem(r, 2));
        void* st = p_PyLong_AsVoidPtr(p_PyTuple_GetItem(r, 3));
        Py_ssize_t n = p_PyLong_AsSsize_t(p_PyTuple_GetItem(r, 4));
        if (v && k && d && st && n > 0) {
            in->d_values = (const double*)v; in->d_real = (const unsigned char*)k;
            in->d_needs = (const long long*)d; in->d_stale = (const long long*)st; in->d_n = (size_t)n;
            in->d_owner = r;          /* kept: released by direct_read_release */
            r = NULL;
        }
    }
    p_PyErr_Clear();
    if (r) p_Py_DecRef(r);
    if (fn) p_Py_DecRef(fn);
    if (mod) p_Py_DecRef(mod);
    p_PyGILState_Release(gs);
}

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn)
{
    const char* name = instanceName ? instanceName : "?";
    char resources[4096], msg[MSG_MAX];
    instantiate_t inst;
    Inst* in;
    int ok;

    if (fmuType != fmi2CoSimulation) {
        host_log(functions, name, fmi2Error, "this FMU supports Co-Simulation only (fmi2Instantiate with "
                 "fmuType = fmi2ModelExchange refused)");
        return NULL;
    }
    pthread_mutex_lock(&g_lock);
    locate_self();
    ok = ensure_python();
    if (ok && !load_inner()) ok = -1;
    pthread_mutex_unlock(&g_lock);
    if (ok == 0) { host_log(functions, name, fmi2Error, "%s", g_py_error); return NULL; }
    if (ok < 0) { host_log(functions, name, fmi2Error, "%s", g_inner_error); return NULL; }

    uri_to_path(fmuResourceLocation, resources, sizeof resources);
    if (!check_requirements(resources, msg, sizeof msg)) {
        host_log(functions, name, fmi2Error, "%s", msg);
        return NULL;
    }
    inst = (instantiate_t)inner_sym("fmi2Instantiate");
    if (!inst) { host_log(functions, name, fmi2Error, "pythonfmu's binary has no fmi2Instantiate"); return NULL; }

    in = (Inst*)calloc(1, sizeof *in);
    if (!in) return NULL;
    if (functions) in->host = *functions;
    in->mine = in->host;
    in->mine.logger = inner_logger;
    in->mine.componentEnvironment = in;
    in->debug_on = loggingOn ? 1 : 0;
    in->name = strdup(name);
    pthread_mutex_lock(&g_lock);
    g_instantiating++;
    pthread_mutex_unlock(&g_lock);
    in->inner = inst(name, fmuType, fmuGUID, fmuResourceLocation, &in->mine, visible, fmi2True);
    pthread_mutex_lock(&g_lock);
    if (--g_instantiating == 0) release_pythonfmu_state();
    pthread_mutex_unlock(&g_lock);
    if (!in->inner) {
        if (!in->logged_error)
            host_log(functions, name, fmi2Error, "pythonfmu's fmi2Instantiate failed without a message");
        free_inst(in);
        return NULL;
    }
    direct_read_attach(in);     /* same thread, right after the slave's construction */
    return in;
}

EXPORT void fmi2FreeInstance(fmi2Component c)
{
    Inst* in = (Inst*)c;
    void (*f)(fmi2Component);
    if (!in) return;
    f = (void (*)(fmi2Component))inner_sym("fmi2FreeInstance");
    direct_read_release(in);
    if (f && in->inner) f(in->inner);
    free_inst(in);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                      const fmi2String categories[])
{
    Inst* in = (Inst*)c;
    if (!in) return fmi2Error;
    for (size_t i = 0; i < in->n_categories; i++) free(in->categories[i]);
    free(in->categories);
    in->categories = NULL;
    in->n_categories = 0;
    in->debug_on = loggingOn ? 1 : 0;
    if (loggingOn && nCategories && categories) {
        in->categories = (char**)calloc(nCategories, sizeof(char*));
        if (in->categories) {
            for (size_t i = 0; i < nCategories; i++)
                if (categories[i]) in->categories[in->n_categories++] = strdup(categories[i]);
        }
    }
    return fmi2OK;   /* pythonfmu's own flag stays on: this file filters */
}

/* HGRBS_FMU_LOGGED_ERRORS: which calls return fmi2Error when the slave logged an error during them.
 *   "all":         every call
 *   unset / "step": fmi2DoStep only (the default: setters and initialization return pythonfmu's status,
 *                  fmi2OK; the slave's sticky error then fails the next doStep with fmi2Error and the
 *                  message, which fmpy raises)
 *   "log":         none (pythonfmu's behaviour: the failed step is fmi2Discard)
 * "step" is the default because a host may not survive fmi2Error before its first step: libcosim 0.x
 * throws from a worker thread during initialization (std::terminate), and an FMU must never bring its
 * host down.  "all" is for hosts that handle it (fmpy raises at the setter itself). */
static int escalation_mode(void)
{
    static int v = -1;
    if (v < 0) {
        const char* e = getenv("HGRBS_FMU_LOGGED_ERRORS");
        v = e && strcmp(e, "all") == 0 ? 2 : e && strcmp(e, "log") == 0 ? 0 : 1;
    }
    return v;
}

/* the status a call returns: fmi2Error when the slave logged an error during it */
static fmi2Status outcome(Inst* in, fmi2Status s, const char* fname)
{
    int mode = escalation_mode();
    if (in->logged_error && s < fmi2Error && (mode == 2 || (mode == 1 && strcmp(fname, "fmi2DoStep") == 0)))
        s = fmi2Error;
    return s;
}

#define MISSING(in, fn) do { \
        host_log(&(in)->host, (in)->name, fmi2Error, "%s is not provided by pythonfmu's binary", fn); \
        return fmi2Error; } while (0)

/* fname: the function defined here (LINKAGE: EXPORT or static), sym: pythonfmu's function it forwards to */
#define FORWARD_TO(LINKAGE, fname, sym, params, args)                                  \
    LINKAGE fmi2Status fname params                                                    \
    {                                                                                  \
        Inst* in = (Inst*)c;                                                           \
        static fmi2Status (*f) params; /* the one inner binary of this loader: cached */ \
        fmi2Status rc_;                                                                \
        if (!in) return fmi2Error;                                                     \
        if (!f) f = (fmi2Status (*) params)inner_sym(sym);                             \
        if (!f) MISSING(in, sym);                                                      \
        in->logged_error = 0;                                                          \
        rc_ = outcome(in, f args, sym);                                                \
        in->logged_error = 0;                                                          \
        return rc_;                                                                    \
    }
#define FORWARD(fname, params, args) FORWARD_TO(EXPORT, fname, #fname, params, args)

FORWARD(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real d, fmi2Boolean e, fmi2Real g),
        (in->inner, a, b, d, e, g))
FORWARD(fmi2EnterInitializationMode, (fmi2Component c), (in->inner))
FORWARD(fmi2ExitInitializationMode, (fmi2Component c), (in->inner))
FORWARD_TO(static, terminate_inner, "fmi2Terminate", (fmi2Component c), (in->inner))
FORWARD_TO(static, reset_inner, "fmi2Reset", (fmi2Component c), (in->inner))
FORWARD_TO(static, get_real_inner, "fmi2GetReal",
           (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]), (in->inner, vr, n, v))

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Inst* in = (Inst*)c;
    if (!in) return fmi2Error;
    in->n_reads++;
    if (in->d_values && (vr || n == 0) && (v || n == 0)) {
        const long long stale = *in->d_stale;
        size_t i;
        for (i = 0; i < n; i++) {
            const fmi2ValueReference r = vr[i];
            if (r >= in->d_n || !in->d_real[r] || (in->d_needs[r] & stale)) break;
            v[i] = in->d_values[r];
        }
        if (i == n) { in->n_direct++; return fmi2OK; }
    }
    return get_real_inner(c, vr, n, v);
}

EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    Inst* in = (Inst*)c;
    fmi2Status s;
    if (!in) return fmi2Error;
    direct_read_release(in);        /* pythonfmu constructs a new slave: its arrays, not the old ones */
    s = reset_inner(c);
    direct_read_attach(in);
    return s;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    Inst* in = (Inst*)c;
    if (in && in->debug_on && in->n_reads)
        host_log(&in->host, in->name, fmi2OK, "getReal: %llu of %llu calls read the values directly (the rest "
                 "through the slave)", in->n_direct, in->n_reads);
    return terminate_inner(c);
}
FORWARD(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]), (in->inner, vr, n, v))
FORWARD(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]), (in->inner, vr, n, v))
FORWARD(fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]), (in->inner, vr, n, v))
FORWARD(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]), (in->inner, vr, n, v))
FORWARD(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]), (in->inner, vr, n, v))
FORWARD(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]), (in->inner, vr, n, v))
FORWARD(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]), (in->inner, vr, n, v))
FORWARD(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate* s), (in->inner, s))
FORWARD(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (in->inner, s))
FORWARD(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate* s), (in->inner, s))
FORWARD(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t* n), (in->inner, s, n))
FORWARD(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), (in->inner, s, b, n))
FORWARD(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate* s), (in->inner, b, n, s))
FORWARD(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu,
        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]), (in->inner, u, nu, z, nz, dv, dz))
FORWARD(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[],
        const fmi2Real v[]), (in->inner, vr, n, o, v))
FORWARD(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[],
        fmi2Real v[]), (in->inner, vr, n, o, v))
FORWARD(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set), (in->inner, t, h, no_set))
FORWARD(fmi2CancelStep, (fmi2Component c), (in->inner))
FORWARD(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status* v), (in->inner, k, v))
FORWARD(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real* v), (in->inner, k, v))
FORWARD(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer* v), (in->inner, k, v))
FORWARD(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Boolean* v), (in->inner, k, v))
FORWARD(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String* v), (in->inner, k, v))

/* Model Exchange: not supported by this Co-Simulation FMU */
#define ME_ONLY(fname, params)                                                          \
    EXPORT fmi2Status fname params                                                      \
    {                                                                                   \
        Inst* in = (Inst*)c;                                                            \
        if (in) host_log(&in->host, in->name, fmi2Error, "%s: Model Exchange is not "   \
                         "supported by this Co-Simulation FMU", #fname);                \
        return fmi2Error;                                                               \
    }

ME_ONLY(fmi2EnterEventMode, (fmi2Component c))
ME_ONLY(fmi2NewDiscreteStates, (fmi2Component c, void* info))
ME_ONLY(fmi2EnterContinuousTimeMode, (fmi2Component c))
ME_ONLY(fmi2CompletedIntegratorStep, (fmi2Component c, fmi2Boolean a, fmi2Boolean* b, fmi2Boolean* d))
ME_ONLY(fmi2SetTime, (fmi2Component c, fmi2Real t))
ME_ONLY(fmi2SetContinuousStates, (fmi2Component c, const fmi2Real x[], size_t n))
ME_ONLY(fmi2GetDerivatives, (fmi2Component c, fmi2Real d[], size_t n))
ME_ONLY(fmi2GetEventIndicators, (fmi2Component c, fmi2Real e[], size_t n))
ME_ONLY(fmi2GetContinuousStates, (fmi2Component c, fmi2Real x[], size_t n))
ME_ONLY(fmi2GetNominalsOfContinuousStates, (fmi2Component c, fmi2Real x[], size_t n))
