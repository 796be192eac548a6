/* A minimal FMI 2.0 and 3.0 co-simulation master, one source for Windows (mingw, LoadLibrary) and
 * Linux on x86-64 and aarch64 (gcc, dlopen). It loads each model's binary from an unzipped .fmu
 * by its standard path (FMI 2.0: binaries/win64/<id>.dll, binaries/linux64/<id>.so,
 * binaries/aarch64-linux/<id>.so; FMI 3.0: binaries/x86_64-windows, x86_64-linux,
 * aarch64-linux), speaks the version of its modelDescription.xml (fmiVersion), instantiates by
 * its GUID or instantiationToken, and runs the paper's closed loop in the main job's exchange
 * order (read plant x -> set controller x -> read u -> set plant u -> doStep controller, plant),
 * as runner/src/closed_loop.rs does. Every double is written as the 16 hex digits of its bit
 * pattern, so no printf difference between msvcrt and glibc can hide or fake a difference.
 *
 *   loader run    PLANT_DIR CONTROLLER_DIR L STOP_TIME RECORD_EVERY OUT [STATE_PREFIX]
 *   loader resume PLANT_DIR CONTROLLER_DIR L STOP_TIME RECORD_EVERY OUT STATE_PREFIX
 *
 * run: the whole loop from t = 0; at the middle step it saves both FMU states, serializes them
 * (to STATE_PREFIX.plant / STATE_PREFIX.controller when given), and after the loop it restores the
 * deserialized states and runs the second half again, checking that it gives the same bits.
 * resume: instantiates and initializes, then sets both states from STATE_PREFIX.* (written by
 * either platform) and runs the second half only, writing those rows.
 * Exit status 0 only when every call returned OK and the round trip was bit-identical.
 * Built with -ffp-contract=off: the master computes only the step's time, and no compiler may fuse
 * its multiply and add on one platform and not on another.
 */
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _WIN32
#include <windows.h>
#define PLATFORM2 "win64"
#define PLATFORM3 "x86_64-windows"
#define LIBEXT ".dll"
typedef HMODULE lib_t;
static lib_t lib_open(const char *path) {
    char p[4096];
    size_t i;
    snprintf(p, sizeof p, "%s", path);
    for (i = 0; p[i]; i++) if (p[i] == '/') p[i] = '\\';
    return LoadLibraryA(p);
}
static void *lib_sym(lib_t l, const char *name) { return (void *)GetProcAddress(l, name); }
static const char *lib_error(void) {
    static char msg[64];
    snprintf(msg, sizeof msg, "Windows error %lu", (unsigned long)GetLastError());
    return msg;
}
#else
#include <dlfcn.h>
#if defined(__aarch64__)
/* FMI 2.0.4 §2.3: the FMI 2.0 folders name x86 only; other platforms use FMI 3.0's tuples. */
#define PLATFORM2 "aarch64-linux"
#define PLATFORM3 "aarch64-linux"
#elif defined(__x86_64__)
#define PLATFORM2 "linux64"
#define PLATFORM3 "x86_64-linux"
#else
#error "an x86-64 or aarch64 Linux master"
#endif
#define LIBEXT ".so"
typedef void *lib_t;
static lib_t lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t l, const char *name) { return dlsym(l, name); }
static const char *lib_error(void) { return dlerror(); }
#endif

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef int fmi2Status;
typedef char fmi2Byte;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef void *fmi3Instance;
typedef void *fmi3FMUState;
typedef int fmi3Status;

typedef struct {
    const char *dir;
    int v3; /* FMI 3.0, else FMI 2.0 */
    char id[256], guid[256], xml_path[4096];
    char *xml;
    lib_t lib;
    struct {
        fmi2Component (*instantiate)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
        fmi2Status (*setup_experiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
        fmi2Status (*enter_init)(fmi2Component);
        fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
        fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
        fmi2Status (*do_step)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    } f2;
    struct {
        fmi3Instance (*instantiate)(const char *, const char *, const char *, bool, bool, bool, bool, const fmi2ValueReference *, size_t, void *,
                                    void (*)(void *, fmi3Status, const char *, const char *), void *);
        fmi3Status (*enter_init)(fmi3Instance, bool, double, double, bool, double);
        fmi3Status (*get_float64)(fmi3Instance, const fmi2ValueReference *, size_t, double *, size_t);
        fmi3Status (*set_float64)(fmi3Instance, const fmi2ValueReference *, size_t, const double *, size_t);
        fmi3Status (*do_step)(fmi3Instance, double, double, bool, bool *, bool *, bool *, double *);
    } f3;
    /* The same signature in both versions (an fmi3Status is an int, an fmi3Byte a byte). */
    void (*free_instance)(fmi2Component);
    fmi2Status (*exit_init)(fmi2Component);
    fmi2Status (*terminate)(fmi2Component);
    fmi2Status (*get_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*set_state)(fmi2Component, fmi2FMUstate);
    fmi2Status (*free_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*state_size)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*serialize)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
    fmi2Status (*deserialize)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);
    uint64_t (*caught_panics)(void);
} Fmu;

static void die(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "loader: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    exit(1);
}

static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *msg, ...) {
    va_list ap;
    (void)env;
    va_start(ap, msg);
    fprintf(stderr, "[%s %d %s] ", name ? name : "?", status, category ? category : "?");
    vfprintf(stderr, msg, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

static void log_message(void *env, fmi3Status status, const char *category, const char *msg) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", status, category ? category : "?", msg ? msg : "");
}

static char *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc((size_t)n + 1);
    if (!buf || fread(buf, 1, (size_t)n, f) != (size_t)n) die("cannot read %s", path);
    buf[n] = 0;
    fclose(f);
    if (len) *len = (size_t)n;
    return buf;
}

static void write_file(const char *path, const void *data, size_t len) {
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, len, f) != len || fclose(f) != 0) die("cannot write %s", path);
}

/* The value of attribute `attr` in the first element that starts at or after `from`. */
static int attribute(const char *from, const char *attr, char *out, size_t size) {
    char key[128];
    const char *p, *end, *q;
    snprintf(key, sizeof key, " %s=\"", attr);
    end = strchr(from, '>');
    p = strstr(from, key);
    if (!p || (end && p > end)) return 0;
    p += strlen(key);
    q = strchr(p, '"');
    if (!q || (size_t)(q - p) >= size) return 0;
    memcpy(out, p, (size_t)(q - p));
    out[q - p] = 0;
    return 1;
}

static fmi2ValueReference vr(const Fmu *m, const char *name) {
    char key[300], value[64];
    const char *p;
    snprintf(key, sizeof key, m->v3 ? "<Float64 name=\"%s\"" : "<ScalarVariable name=\"%s\"", name);
    p = strstr(m->xml, key);
    if (!p || !attribute(p, "valueReference", value, sizeof value)) die("%s: no variable %s", m->xml_path, name);
    /* Reals only in this master (FMI 3.0: the element is the type). */
    if (!m->v3) {
        const char *close = strstr(p, "</ScalarVariable>"), *real = strstr(p, "<Real");
        if (!real || (close && real > close)) die("%s: %s is not a Real", m->xml_path, name);
    }
    return (fmi2ValueReference)strtoul(value, NULL, 10);
}

static void *need(Fmu *m, const char *name) {
    void *f = lib_sym(m->lib, name);
    if (!f) die("%s: no symbol %s", m->id, name);
    return f;
}

static void load(Fmu *m, const char *dir) {
    char lib_path[4096], version[16];
    const char *cs, *root, *f;
    m->dir = dir;
    snprintf(m->xml_path, sizeof m->xml_path, "%s/modelDescription.xml", dir);
    m->xml = read_file(m->xml_path, NULL);
    if (!m->xml) die("cannot read %s", m->xml_path);
    root = strstr(m->xml, "<fmiModelDescription");
    if (!root || !attribute(root, "fmiVersion", version, sizeof version)) die("%s: no fmiVersion", m->xml_path);
    m->v3 = version[0] == '3';
    if (!attribute(root, m->v3 ? "instantiationToken" : "guid", m->guid, sizeof m->guid)) die("%s: no GUID or instantiationToken", m->xml_path);
    cs = strstr(m->xml, "<CoSimulation");
    if (!cs || !attribute(cs, "modelIdentifier", m->id, sizeof m->id)) die("%s: no CoSimulation modelIdentifier", m->xml_path);
    snprintf(lib_path, sizeof lib_path, "%s/binaries/%s/%s" LIBEXT, dir, m->v3 ? PLATFORM3 : PLATFORM2, m->id);
    m->lib = lib_open(lib_path);
    if (!m->lib) die("cannot load %s: %s", lib_path, lib_error());
    f = m->v3 ? "fmi3" : "fmi2";
#define NEED(field, name) do { char n_[64]; snprintf(n_, sizeof n_, "%s%s", f, name); *(void **)&m->field = need(m, n_); } while (0)
    if (m->v3) {
        *(void **)&m->f3.instantiate = need(m, "fmi3InstantiateCoSimulation");
        *(void **)&m->f3.enter_init = need(m, "fmi3EnterInitializationMode");
        *(void **)&m->f3.get_float64 = need(m, "fmi3GetFloat64");
        *(void **)&m->f3.set_float64 = need(m, "fmi3SetFloat64");
        *(void **)&m->f3.do_step = need(m, "fmi3DoStep");
    } else {
        *(void **)&m->f2.instantiate = need(m, "fmi2Instantiate");
        *(void **)&m->f2.setup_experiment = need(m, "fmi2SetupExperiment");
        *(void **)&m->f2.enter_init = need(m, "fmi2EnterInitializationMode");
        *(void **)&m->f2.get_real = need(m, "fmi2GetReal");
        *(void **)&m->f2.set_real = need(m, "fmi2SetReal");
        *(void **)&m->f2.do_step = need(m, "fmi2DoStep");
    }
    NEED(free_instance, "FreeInstance");
    NEED(exit_init, "ExitInitializationMode");
    NEED(terminate, "Terminate");
    NEED(get_state, m->v3 ? "GetFMUState" : "GetFMUstate");
    NEED(set_state, m->v3 ? "SetFMUState" : "SetFMUstate");
    NEED(free_state, m->v3 ? "FreeFMUState" : "FreeFMUstate");
    NEED(state_size, m->v3 ? "SerializedFMUStateSize" : "SerializedFMUstateSize");
    NEED(serialize, m->v3 ? "SerializeFMUState" : "SerializeFMUstate");
    NEED(deserialize, m->v3 ? "DeserializeFMUState" : "DeSerializeFMUstate");
#undef NEED
    *(void **)&m->caught_panics = lib_sym(m->lib, "fmu_core_caught_panics"); /* optional */
}

/* The calls whose signatures differ between the versions. */
static fmi2Status get_real(const Fmu *m, fmi2Component c, const fmi2ValueReference *vrs, size_t n, double *x) {
    return m->v3 ? m->f3.get_float64(c, vrs, n, x, n) : m->f2.get_real(c, vrs, n, x);
}

static fmi2Status set_real(const Fmu *m, fmi2Component c, const fmi2ValueReference *vrs, size_t n, const double *x) {
    return m->v3 ? m->f3.set_float64(c, vrs, n, x, n) : m->f2.set_real(c, vrs, n, x);
}

static fmi2Status do_step(const Fmu *m, fmi2Component c, double t, double h) {
    bool event = false, terminate = false, early = false;
    double last = 0.0;
    fmi2Status s;
    if (!m->v3) return m->f2.do_step(c, t, h, 1);
    s = m->f3.do_step(c, t, h, true, &event, &terminate, &early, &last);
    if (s == 0 && (event || terminate || early)) die("fmi3DoStep(%s) at t = %g: event %d, terminate %d, early return %d", m->id, t, event, terminate, early);
    return s;
}

#define OK(call) do { fmi2Status s_ = (call); if (s_ != 0) die("%s returned status %d (line %d)", #call, s_, __LINE__); } while (0)

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static fmi2Component start(Fmu *m, const char *name, const fmi2ValueReference *vrs, const fmi2Real *values, size_t n) {
    char uri[4200];
    fmi2Component c;
    if (m->v3) {
        /* FMI 3.0: the resources' native path, with its separator at the end. */
        snprintf(uri, sizeof uri, "%s/resources/", m->dir);
        c = m->f3.instantiate(name, m->guid, uri, false, false, false, false, NULL, 0, NULL, log_message, NULL);
    } else {
        snprintf(uri, sizeof uri, "file:///%s/resources", m->dir[0] == '/' ? m->dir + 1 : m->dir);
        c = m->f2.instantiate(name, 1 /* fmi2CoSimulation */, m->guid, uri, &callbacks, 0, 0);
    }
    if (!c) die("instantiating %s returned NULL", m->id);
    if (!m->v3) OK(m->f2.setup_experiment(c, 0, 0.0, 0.0, 0, 0.0));
    if (n) OK(set_real(m, c, vrs, n, values));
    OK(m->v3 ? m->f3.enter_init(c, false, 0.0, 0.0, false, 0.0) : m->f2.enter_init(c));
    OK(m->exit_init(c));
    return c;
}

/* Recorded columns: time, then the plant's 4 outputs, then the controller's. */
static const char *PLANT_OUT[] = {"pitch", "yaw", "pitch_rate", "yaw_rate"};
static const char *CTRL_IN[] = {"pitch", "yaw", "pitch_rate", "yaw_rate"};
static const char *CTRL_OUT[] = {"u1", "u2", "pitch_ref", "yaw_ref", "u1_unquantized", "u2_unquantized", "z1", "z2", "z3", "z4", "z_norm", "mu", "z_track", "u_total"};
#define NX 4
#define NC 14
#define WIDTH (1 + NX + NC)

typedef struct {
    Fmu *p, *c;
    fmi2Component pi, ci;
    fmi2ValueReference x_out[NX], x_in[NX], u_out[NC], u_in[2];
    double h;
    size_t n, every;
} Loop;

/* Steps k0..n; row for step k goes to rows[(k / every) * WIDTH] when recorded. Returns rows written. */
static size_t run_steps(Loop *L, size_t k0, double *rows, size_t *mid_k, fmi2FMUstate *mid_state) {
    double x[NX], u[NC];
    size_t k, r = 0;
    for (k = k0; k <= L->n; k++) {
        double t = (double)k * L->h;
        if (mid_k && k == *mid_k) {
            OK(L->p->get_state(L->pi, &mid_state[0]));
            OK(L->c->get_state(L->ci, &mid_state[1]));
        }
        OK(get_real(L->p, L->pi, L->x_out, NX, x));
        OK(set_real(L->c, L->ci, L->x_in, NX, x));
        OK(get_real(L->c, L->ci, L->u_out, NC, u));
        if (k % L->every == 0 || k == L->n) {
            double *row = rows + r * WIDTH;
            row[0] = t;
            memcpy(row + 1, x, sizeof x);
            memcpy(row + 1 + NX, u, sizeof u);
            r++;
        }
        OK(set_real(L->p, L->pi, L->u_in, 2, u));
        if (k == L->n) break;
        OK(do_step(L->c, L->ci, t, L->h));
        OK(do_step(L->p, L->pi, t, L->h));
    }
    return r;
}

static void write_rows(const char *path, const double *rows, size_t nrows) {
    static const char hex[] = "0123456789abcdef";
    FILE *f = fopen(path, "wb");
    size_t i, j;
    int b;
    char line[WIDTH * 17 + 1];
    if (!f) die("cannot write %s", path);
    for (i = 0; i < nrows; i++) {
        char *o = line;
        for (j = 0; j < WIDTH; j++) {
            uint64_t bits;
            memcpy(&bits, &rows[i * WIDTH + j], 8);
            for (b = 60; b >= 0; b -= 4) *o++ = hex[(bits >> b) & 15];
            *o++ = j + 1 < WIDTH ? ' ' : '\n';
        }
        fwrite(line, 1, (size_t)(o - line), f);
    }
    if (fclose(f) != 0) die("cannot write %s", path);
}

static char *serialize(Fmu *m, fmi2Component c, fmi2FMUstate s, size_t *size) {
    char *bytes;
    OK(m->state_size(c, s, size));
    bytes = malloc(*size);
    OK(m->serialize(c, s, bytes, *size));
    return bytes;
}

int main(int argc, char **argv) {
    Fmu plant = {0}, ctrl = {0};
    Loop L;
    double l, stop;
    size_t i, mid, nrows, half_rows;
    double *rows;
    int resume;
    const char *out, *prefix;
    char path[4200];
    fmi2ValueReference lvr[2];
    double lval[2];

    if (argc < 8 || (strcmp(argv[1], "run") && strcmp(argv[1], "resume")) || (!strcmp(argv[1], "resume") && argc < 9))
        die("usage: loader run|resume PLANT_DIR CONTROLLER_DIR L STOP_TIME RECORD_EVERY OUT [STATE_PREFIX]");
    resume = !strcmp(argv[1], "resume");
    l = strtod(argv[4], NULL);
    stop = strtod(argv[5], NULL);
    L.every = (size_t)strtoul(argv[6], NULL, 10);
    out = argv[7];
    prefix = argc > 8 ? argv[8] : NULL;
    L.h = 1e-3;
    L.n = (size_t)(stop / L.h + 0.5);
    if (L.every == 0 || L.n == 0) die("bad STOP_TIME or RECORD_EVERY");
    mid = (L.n / 2 / L.every) * L.every; /* a recorded step */

    load(&plant, argv[2]);
    load(&ctrl, argv[3]);
    if (plant.v3 != ctrl.v3) die("the plant and the controller are of different FMI versions");
    L.p = &plant;
    L.c = &ctrl;
    for (i = 0; i < NX; i++) L.x_out[i] = vr(&plant, PLANT_OUT[i]);
    for (i = 0; i < NX; i++) L.x_in[i] = vr(&ctrl, CTRL_IN[i]);
    for (i = 0; i < NC; i++) L.u_out[i] = vr(&ctrl, CTRL_OUT[i]);
    L.u_in[0] = vr(&plant, "u1");
    L.u_in[1] = vr(&plant, "u2");
    lvr[0] = vr(&ctrl, "l1");
    lvr[1] = vr(&ctrl, "l2");
    lval[0] = lval[1] = l;

    nrows = L.n / L.every + 2;
    rows = calloc(nrows * WIDTH, sizeof(double));
    /* The main job's order: the plant first, then the controller with l1 = l2 = l set before
     * fmiXEnterInitializationMode. */
    L.pi = start(&plant, "plant", NULL, NULL, 0);
    L.ci = start(&ctrl, "controller", lvr, lval, 2);

    if (resume) {
        fmi2FMUstate s[2] = {NULL, NULL};
        size_t len;
        char *bytes;
        snprintf(path, sizeof path, "%s.plant", prefix);
        if (!(bytes = read_file(path, &len))) die("cannot read %s", path);
        OK(plant.deserialize(L.pi, bytes, len, &s[0]));
        free(bytes);
        snprintf(path, sizeof path, "%s.controller", prefix);
        if (!(bytes = read_file(path, &len))) die("cannot read %s", path);
        OK(ctrl.deserialize(L.ci, bytes, len, &s[1]));
        free(bytes);
        OK(plant.set_state(L.pi, s[0]));
        OK(ctrl.set_state(L.ci, s[1]));
        nrows = run_steps(&L, mid, rows, NULL, NULL);
        write_rows(out, rows, nrows);
        OK(plant.free_state(L.pi, &s[0]));
        OK(ctrl.free_state(L.ci, &s[1]));
        printf("resumed at step %lu: %lu rows -> %s\n", (unsigned long)mid, (unsigned long)nrows, out);
    } else {
        fmi2FMUstate s[2] = {NULL, NULL}, d[2] = {NULL, NULL};
        char *bytes[2];
        size_t len[2];
        double *again;
        size_t differ = 0, first_row = mid / L.every;
        nrows = run_steps(&L, 0, rows, &mid, s);
        write_rows(out, rows, nrows);
        /* Serialize, deserialize into fresh states, restore them and run the second half again. */
        bytes[0] = serialize(&plant, L.pi, s[0], &len[0]);
        bytes[1] = serialize(&ctrl, L.ci, s[1], &len[1]);
        if (prefix) {
            snprintf(path, sizeof path, "%s.plant", prefix);
            write_file(path, bytes[0], len[0]);
            snprintf(path, sizeof path, "%s.controller", prefix);
            write_file(path, bytes[1], len[1]);
        }
        OK(plant.deserialize(L.pi, bytes[0], len[0], &d[0]));
        OK(ctrl.deserialize(L.ci, bytes[1], len[1], &d[1]));
        OK(plant.set_state(L.pi, d[0]));
        OK(ctrl.set_state(L.ci, d[1]));
        again = calloc(nrows * WIDTH, sizeof(double));
        half_rows = run_steps(&L, mid, again, NULL, NULL);
        if (half_rows != nrows - first_row) die("round trip: %lu rows, expected %lu", (unsigned long)half_rows, (unsigned long)(nrows - first_row));
        for (i = 0; i < half_rows * WIDTH; i++)
            if (memcmp(&again[i], &rows[first_row * WIDTH + i], 8) != 0) differ++;
        for (i = 0; i < 2; i++) {
            Fmu *m = i ? &ctrl : &plant;
            fmi2Component c = i ? L.ci : L.pi;
            OK(m->free_state(c, &s[i]));
            OK(m->free_state(c, &d[i]));
            free(bytes[i]);
        }
        free(again);
        printf("%lu steps, %lu rows -> %s; FMU state at step %lu (%lu + %lu bytes serialized): second half again %s (%lu values differ)\n",
               (unsigned long)L.n, (unsigned long)nrows, out, (unsigned long)mid, (unsigned long)len[0], (unsigned long)len[1],
               differ ? "DIFFERS" : "bit-identical", (unsigned long)differ);
        if (differ) return 1;
    }
    OK(ctrl.terminate(L.ci));
    ctrl.free_instance(L.ci);
    OK(plant.terminate(L.pi));
    plant.free_instance(L.pi);
    if (plant.caught_panics) printf("fmu_core_caught_panics() = %llu\n", (unsigned long long)plant.caught_panics());
    free(rows);
    return 0;
}
