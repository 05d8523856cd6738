/* The FMI 2.0 Co-Simulation driver: the 34 functions, the state machine of the standard's
 * section 4.2.4, and the invariants that need FMI 2.0 types. */
#define _GNU_SOURCE
#include "fuzz_common.h"

#include <dlfcn.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#define FMI2_FUNCS(X)                                                                                                          \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance) X(SetupExperiment)                       \
    X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) X(Reset) X(GetReal) X(GetInteger) X(GetBoolean)            \
    X(GetString) X(SetReal) X(SetInteger) X(SetBoolean) X(SetString) X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate)               \
    X(SerializedFMUstateSize) X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative)                          \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep) X(CancelStep) X(GetStatus) X(GetRealStatus)               \
    X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

typedef struct Fmi2Api {
#define FIELD(n) fmi2##n##TYPE *n;
    FMI2_FUNCS(FIELD)
#undef FIELD
} Fmi2Api;

#define API(in) ((Fmi2Api *)(in)->m->api)

int fmi2_load(Model *m) {
    m->dl = dlopen(m->path, RTLD_NOW | RTLD_LOCAL);
    if (!m->dl) {
        fprintf(stderr, "fuzz: dlopen %s: %s\n", m->path, dlerror());
        return -1;
    }
    Fmi2Api *api = calloc(1, sizeof *api);
#define LOAD(n)                                                                                                                \
    if (!(api->n = (fmi2##n##TYPE *)dlsym(m->dl, "fmi2" #n))) {                                                                \
        fprintf(stderr, "fuzz: %s does not export fmi2" #n "\n", m->path);                                                     \
        return -1;                                                                                                             \
    }
    FMI2_FUNCS(LOAD)
#undef LOAD
    m->api = api;
    return 0;
}

/* ---- the logger: every message a valid string, from a known instance, of a declared category ---- */

static Inst *g_instantiating; /* the instance fmi2Instantiate is making (its environment) */
static int g_name_null;       /* ... with instanceName NULL: the FMU logs under a name of its own */

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category, fmi2String message, ...) {
    g_stats.logs++;
    Inst *in = env;
    int known = in == g_instantiating;
    for (int i = 0; g_seq && i < g_seq->ninst && !known; i++) known = in == &g_seq->inst[i];
    if (!known) {
        anomaly("log-bad-environment", "logger called with componentEnvironment %p, which is no instance's", env);
        return;
    }
    in->logs++;
    const char *why;
    if (!check_string(name, 4096, &why)) anomaly("log-bad-string", "instanceName is %s", why);
    else if (!(g_name_null && in == g_instantiating) && strcmp(name, in->name) != 0) anomaly("log-bad-string", "instanceName \"%.60s\", the instance is \"%s\"", name, in->name);
    if (!check_string(category, 4096, &why)) anomaly("log-bad-string", "category is %s", why);
    else {
        int declared = 0;
        for (int i = 0; i < in->m->ncats && !declared; i++) declared = strcmp(category, in->m->cats[i]) == 0;
        if (!declared) anomaly("log-undeclared-category", "category \"%.60s\" is not among the model's LogCategories", category);
    }
    if ((unsigned)status > fmi2Pending) anomaly("log-bad-status", "status %d", (int)status);
    if (!check_string(message, 1 << 20, &why)) anomaly("log-bad-string", "message is %s", why);
    else if (!check_log_format(message)) anomaly("log-bad-format", "message has a lone %%: \"%.120s\"", message);
    else if (check_string(category, 4096, &why) && in != g_instantiating) log_seen(in, (int)status, category, message);
    if (g_opt.verbose) printf("    log [%s] %s: %.300s\n", category ? category : "?", in->name, message ? message : "?");
}

static fmi2CallbackFunctions g_cb[MAX_INST], g_cb_nolog[MAX_INST];

/* ---- admissible calls (FMI 2.0 section 4.2.4, co-simulation) ---- */

#define A_GETSET_DBG (M_ANY_LIVE)
#define A_SETUP (M(S_INSTANTIATED))
#define A_ENTER (M(S_INSTANTIATED))
#define A_EXIT (M(S_INIT))
#define A_TERMINATE (M(S_STEP) | M(S_STEPFAILED))
#define A_RESET (M_ANY_LIVE)
#define A_GET (M(S_INIT) | M(S_STEP) | M(S_STEPFAILED) | M(S_TERMINATED) | M(S_ERROR))
#define A_SET (M(S_INSTANTIATED) | M(S_INIT) | M(S_STEP))
#define A_STATE (M_ANY_LIVE)
#define A_DIRDER (M(S_INIT) | M(S_STEP) | M(S_STEPFAILED) | M(S_TERMINATED) | M(S_ERROR))
#define A_INDER (M(S_INSTANTIATED) | M(S_INIT) | M(S_STEP))
#define A_OUTDER (M(S_STEP) | M(S_STEPFAILED) | M(S_TERMINATED) | M(S_ERROR))
#define A_DOSTEP (M(S_STEP))
#define A_CANCEL 0u /* StepInProgress only, which a synchronous fmi2DoStep never leaves */
#define A_STATUS (M(S_STEP) | M(S_STEPFAILED) | M(S_TERMINATED))

/* Is the call admitted in every state the instance may be in? */
static int adm_all(const Inst *in, unsigned mask) { return (in->maybe & mask) == in->maybe; }

/* May fmi2SetXXX set this variable in this state (section 4.2.4, footnotes of the table)? */
static int settable2(const Var *v, State st) {
    if (v->variability == 'k' || (v->causality != 'p' && v->causality != 'i')) return 0;
    switch (st) {
    case S_INSTANTIATED: return v->initial == 'e' || v->initial == 'a' || v->causality == 'i';
    case S_INIT: return v->initial == 'e' || v->causality == 'i';
    case S_STEP: return v->causality == 'i' || v->variability == 't';
    default: return 0;
    }
}

static const Var *pick_var(Seq *s, const Model *m, VarType t, int settable, State st) {
    int idx[256], n = 0;
    for (int i = 0; i < m->nvars && n < 256; i++) {
        const Var *v = &m->vars[i];
        if (v->type == t && (!settable || settable2(v, st))) idx[n++] = i;
    }
    return n ? &m->vars[idx[rng_below(&s->rng, (uint32_t)n)]] : NULL;
}

/* A value reference no variable has, or one of another type than t. */
static unsigned bad_vr(Seq *s, const Model *m, VarType t) {
    if (rng_chance(&s->rng, 0.5)) {
        for (int tries = 0; tries < 8; tries++) {
            const Var *v = &m->vars[rng_below(&s->rng, (uint32_t)m->nvars)];
            if (v->type != t) return v->vr;
        }
    }
    return rng_chance(&s->rng, 0.5) ? m->max_vr + 1 + rng_below(&s->rng, 1000) : 0xffffffffu - rng_below(&s->rng, 3);
}

static int nreals(const Model *m, unsigned *vrs, int outputs_only) {
    int n = 0;
    for (int i = 0; i < m->nvars; i++)
        if (m->vars[i].type == T_REAL && (!outputs_only || m->vars[i].causality == 'o')) vrs[n++] = m->vars[i].vr;
    return n;
}

static int idx_of(const Seq *s, const Inst *in) { return (int)(in - s->inst); }

#define BEGIN(in, fn, kind, ...) call_begin(fn, idx_of(s, in), (in)->m->name, 2, (in)->st, kind, __VA_ARGS__)

/* fmi2GetReal of n value references; judged; values checked when OK. */
static int get_reals(Seq *s, Inst *in, const unsigned *vrs, size_t n, double *out, CallKind kind) {
    BEGIN(in, "fmi2GetReal", kind, "nvr=%zu, vr[0]=%u", n, n ? vrs[0] : 0);
    int st = API(in)->GetReal(in->c, vrs, n, out);
    call_end(st);
    int ok = verdict(in, st, kind, A_GET, KEEP);
    if (ok) check_finite(in, vrs, out, n);
    return ok;
}

static int get_time(Seq *s, Inst *in, double *t, CallKind kind) {
    BEGIN(in, "fmi2GetRealStatus", kind, "fmi2LastSuccessfulTime");
    int st = API(in)->GetRealStatus(in->c, fmi2LastSuccessfulTime, t);
    call_end(st);
    int ok = verdict(in, st, kind, A_STATUS, KEEP);
    if (ok && !isfinite(*t)) anomaly("nonfinite-ok", "fmi2LastSuccessfulTime = %g with OK", *t);
    return ok;
}

/* ---- instantiate, free ---- */

static fmi2Component instantiate_raw(Inst *in, const char *name, fmi2Type type, const char *guid, const fmi2CallbackFunctions *cb, int logging) {
    g_instantiating = in;
    g_name_null = name == NULL;
    fmi2Component c = ((Fmi2Api *)in->m->api)->Instantiate(name, type, guid, "file:///nonexistent/resources", cb, fmi2False, logging);
    g_instantiating = NULL;
    return c;
}

/* Instantiate in->m in slot in: sometimes after a refused attempt (bad GUID, no name, Model
 * Exchange), sometimes with no logger. Returns 0 when there is no instance. */
int fmi2_instantiate(Seq *s, Inst *in) {
    int slot = idx_of(s, in);
    Model *m = in->m;
    fmi2CallbackFunctions *cb = &g_cb[slot];
    *cb = (fmi2CallbackFunctions){.logger = logger2, .componentEnvironment = in};
    g_cb_nolog[slot] = (fmi2CallbackFunctions){.logger = NULL, .componentEnvironment = in};
    snprintf(in->name, sizeof in->name, "%s#%d", m->name, slot);
    in->fmi = 2;
    become(in, S_NONE);
    in->error_call = -1;
    if (rng_chance(&s->rng, 0.15)) {
        char guid[128];
        const char *g = guid, *name = in->name;
        fmi2Type type = fmi2CoSimulation;
        const char *what;
        snprintf(guid, sizeof guid, "%s", m->token);
        switch (rng_below(&s->rng, 5)) {
        case 0: guid[1 + rng_below(&s->rng, (uint32_t)strlen(guid) - 2)] ^= 1; what = "a GUID off by one bit"; break;
        case 1: g = NULL; what = "guid NULL"; break;
        case 2: name = NULL; what = "instanceName NULL"; break;
        case 3: type = fmi2ModelExchange; what = "fmi2ModelExchange"; break;
        default: g = ""; what = "an empty GUID"; break;
        }
        call_begin("fmi2Instantiate", slot, m->name, 2, S_NONE, C_INVALID, "%s", what);
        fmi2Component c = instantiate_raw(in, name, type, g, cb, rng_below(&s->rng, 2));
        call_end(c ? -3 : -2);
        if (c) {
            anomaly("accepted-invalid", "fmi2Instantiate returned an instance for %s", what);
            ((Fmi2Api *)m->api)->FreeInstance(c);
        }
    }
    int nolog = rng_chance(&s->rng, 0.1);
    int logging = rng_chance(&s->rng, 0.3);
    call_begin("fmi2Instantiate", slot, m->name, 2, S_NONE, C_VALID, "\"%s\", fmi2CoSimulation, guid, %s, loggingOn=%d", in->name,
               nolog ? "logger NULL" : "logger", logging);
    in->c = instantiate_raw(in, in->name, fmi2CoSimulation, m->token, nolog ? &g_cb_nolog[slot] : cb, logging);
    call_end(in->c ? -3 : -2);
    if (!in->c) {
        anomaly("instantiate-failed", "fmi2Instantiate with the model's GUID returned NULL");
        return 0;
    }
    in->live = 1;
    Mirror fresh = mirror_fresh();
    mirror_apply(in, &fresh);
    in->log_filter = LOG_STATUS | (logging ? LOG_CALLS : 0); /* status: whatever loggingOn says (src/fmu/log.rs) */
    in->after_reset = 1;
    return 1;
}

static void free_states_of(Seq *s, int i);

void fmi2_free(Seq *s, int i) {
    Inst *in = &s->inst[i];
    if (!in->live) return;
    free_states_of(s, i);
    BEGIN(in, "fmi2FreeInstance", C_VALID, "c");
    API(in)->FreeInstance(in->c);
    call_end(-1);
    in->live = 0;
    become(in, S_NONE);
    in->c = NULL;
}

/* Free the FMU states an instance owns, through that instance (before it goes). */
static void free_states_of(Seq *s, int i) {
    Inst *in = &s->inst[i];
    for (int k = 0; k < s->nfs; k++) {
        FState *f = &s->fs[k];
        if (f->inst != i || !f->p || f->m != in->m) continue;
        if (in->st == S_FATAL) continue;
        BEGIN(in, "fmi2FreeFMUstate", C_VALID, "own state %d", k);
        fmi2FMUstate p = f->p;
        int st = API(in)->FreeFMUstate(in->c, &p);
        call_end(st);
        if (verdict(in, st, C_VALID, A_STATE, KEEP)) {
            if (p) anomaly("state-not-freed", "fmi2FreeFMUstate returned OK and left the pointer non-NULL");
            f->freed = f->p;
            f->p = NULL;
        }
    }
}

/* ---- the fresh-instance check and the probe ---- */

/* An initialisation: setup at start without stop time, enter, exit. */
static int init_at(Seq *s, Inst *in, double start) {
    BEGIN(in, "fmi2SetupExperiment", C_VALID, "tol undefined, start %.17g, stop undefined", start);
    int st = API(in)->SetupExperiment(in->c, fmi2False, 0.0, start, fmi2False, 0.0);
    call_end(st);
    if (!verdict(in, st, C_VALID, A_SETUP, KEEP)) return 0;
    in->start = start;
    in->stop = INFINITY;
    in->clk = clock_at(start);
    in->t_known = 1;
    BEGIN(in, "fmi2EnterInitializationMode", C_VALID, "c");
    st = API(in)->EnterInitializationMode(in->c);
    call_end(st);
    if (!verdict(in, st, C_VALID, A_ENTER, S_INIT)) return 0;
    BEGIN(in, "fmi2ExitInitializationMode", C_VALID, "c");
    st = API(in)->ExitInitializationMode(in->c);
    call_end(st);
    if (!verdict(in, st, C_VALID, A_EXIT, S_STEP)) return 0;
    in->clk = clock_at(in->start);
    return 1;
}

/* The default initialisation: at t = 0. */
static int default_init(Seq *s, Inst *in) { return init_at(s, in, 0.0); }

static void fresh_check(Seq *s, Inst *in) {
    Model *m = in->m;
    in->after_reset = 0;
    if (!m->fresh_known || !default_init(s, in)) return;
    unsigned vrs[512];
    double got[512];
    int n = nreals(m, vrs, 0);
    if (!get_reals(s, in, vrs, (size_t)n, got, C_VALID)) return;
    for (int k = 0; k < n; k++)
        if (got[k] != m->fresh[k] && !(isnan(got[k]) && isnan(m->fresh[k]))) {
            char a[32], b[32];
            anomaly("reset-not-fresh", "after fmi2Reset and the default initialisation, value reference %u = %s; a new instance has %s", vrs[k],
                    fmt_double(got[k], a), fmt_double(m->fresh[k], b));
            return;
        }
}

/* The values of every Real after the default initialisation of a new instance. */
void fmi2_fresh(Model *m) {
    static Seq one;
    Seq *saved = g_seq;
    memset(&one, 0, sizeof one);
    g_seq = &one;
    one.ninst = 1;
    Inst *in = &one.inst[0];
    in->m = m;
    unsigned vrs[512];
    int n = nreals(m, vrs, 0);
    m->fresh = calloc((size_t)n, sizeof(double));
    rng_seed(&one.rng, 0, 0);
    g_cb[0] = (fmi2CallbackFunctions){.logger = logger2, .componentEnvironment = in};
    snprintf(in->name, sizeof in->name, "%s#fresh", m->name);
    in->fmi = 2;
    in->c = instantiate_raw(in, in->name, fmi2CoSimulation, m->token, &g_cb[0], fmi2False);
    if (in->c) {
        in->live = 1;
        Mirror fresh = mirror_fresh();
        mirror_apply(in, &fresh);
        in->log_filter = LOG_STATUS;
        in->error_call = -1;
        if (default_init(&one, in) && get_reals(&one, in, vrs, (size_t)n, m->fresh, C_VALID)) m->fresh_known = 1;
        API(in)->FreeInstance(in->c);
    }
    g_seq = saved;
}

/* After a refused call: a valid call in the same state must succeed (judged only when it is
 * valid in every state the instance may be in). */
static void probe(Seq *s, Inst *in) {
    in->probe = 0;
    int ok = 1;
    static const unsigned mask[] = {[S_INSTANTIATED] = A_SET, [S_INIT] = A_GET, [S_STEP] = A_GET, [S_TERMINATED] = A_GET, [S_ERROR] = A_GET, [S_STEPFAILED] = A_STATUS};
    if (in->st > S_ERROR || !adm_all(in, mask[in->st])) return;
    unsigned vrs[512];
    double vals[512];
    switch (in->st) {
    case S_INSTANTIATED: {
        const Var *v = pick_var(s, in->m, T_REAL, 1, in->st);
        if (!v || !v->has_start) return;
        double x = v->start;
        BEGIN(in, "fmi2SetReal", C_VALID, "probe: %s = its start %g", v->name, x);
        int st = API(in)->SetReal(in->c, &v->vr, 1, &x);
        call_end(st);
        ok = verdict(in, st, C_VALID, A_SET, KEEP);
        break;
    }
    case S_INIT:
    case S_STEP:
    case S_TERMINATED:
    case S_ERROR: {
        int n = nreals(in->m, vrs, 1);
        ok = get_reals(s, in, vrs, (size_t)n, vals, C_VALID);
        break;
    }
    case S_STEPFAILED: {
        double t;
        ok = get_time(s, in, &t, C_VALID);
        break;
    }
    default: return;
    }
    if (!ok && in->probe_trusted) anomaly("unusable-after-refusal", "a valid call failed after the refused call %s", in->refused);
}

/* ---- the actions: one FMI function each, with valid or invalid arguments ---- */

static void a_platform(Seq *s, Inst *in) {
    BEGIN(in, "fmi2GetTypesPlatform", C_VALID, "%s", "-");
    const char *p = API(in)->GetTypesPlatform();
    call_end(-1);
    const char *why;
    if (!check_string(p, 256, &why)) anomaly("bad-string", "fmi2GetTypesPlatform returned a string that is %s", why);
    else if (strcmp(p, fmi2TypesPlatform) != 0) anomaly("bad-string", "fmi2GetTypesPlatform returned \"%.40s\", not \"%s\"", p, fmi2TypesPlatform);
    BEGIN(in, "fmi2GetVersion", C_VALID, "%s", "-");
    p = API(in)->GetVersion();
    call_end(-1);
    if (!check_string(p, 256, &why)) anomaly("bad-string", "fmi2GetVersion returned a string that is %s", why);
    else if (strcmp(p, "2.0") != 0) anomaly("bad-string", "fmi2GetVersion returned \"%.40s\", not \"2.0\"", p);
}

static void a_debug_logging(Seq *s, Inst *in) {
    const char *cats[4];
    size_t n = 0;
    const char **arg = cats;
    CallKind kind = C_VALID;
    const char *what;
    switch (rng_below(&s->rng, 6)) {
    case 0: arg = NULL; what = "all categories"; break;
    case 1: case 2:
        n = 1 + rng_below(&s->rng, 3);
        for (size_t k = 0; k < n; k++) cats[k] = in->m->ncats ? in->m->cats[rng_below(&s->rng, (uint32_t)in->m->ncats)] : "logAll";
        what = "declared categories";
        break;
    case 3: n = 1; cats[0] = "noSuchCategory"; kind = C_INVALID; what = "an unknown category"; break;
    case 4: n = 2; arg = NULL; kind = C_INVALID; what = "n = 2, categories NULL"; break;
    default: n = 1; cats[0] = NULL; kind = C_INVALID; what = "categories[0] NULL"; break;
    }
    int on = (int)rng_below(&s->rng, 2);
    BEGIN(in, "fmi2SetDebugLogging", kind, "loggingOn=%d, n=%zu: %s", on, n, what);
    int st = API(in)->SetDebugLogging(in->c, on, n, arg);
    call_end(st);
    if (verdict(in, st, kind, A_GETSET_DBG, KEEP) && kind != C_INVALID) log_apply(&in->log_filter, on, (const char *const *)cats, n);
}

static void a_setup(Seq *s, Inst *in) {
    double start = 0, stop = 0, tol = 1e-6;
    int stop_defined = 0;
    CallKind kind = C_VALID;
    switch (rng_below(&s->rng, 8)) {
    case 0: case 1: case 2: break;
    case 3: stop_defined = 1; stop = in->m->stop; break;
    case 4:
        start = real_valid(&s->rng, &(Var){.has_start = 1, .start = 10.0});
        if ((g_opt.avoid & AVOID_HUGE_TIME) && fabs(start) > 1e6) start = 1e6 * rng_unit(&s->rng);
        stop = start + 1.0 + rng_unit(&s->rng) * 50;
        stop_defined = (int)rng_below(&s->rng, 2);
        if (!isfinite(stop)) stop_defined = 0;
        break;
    case 5: start = NAN; kind = C_INVALID; break;
    case 6: stop_defined = 1; stop = -1.0; kind = C_INVALID; break;
    default: start = rng_chance(&s->rng, 0.5) ? INFINITY : -INFINITY; kind = C_INVALID; break;
    }
    if (kind == C_VALID && stop_defined && stop < start) kind = C_INVALID;
    if (kind == C_VALID && stop_defined && stop == start) kind = C_UNSURE;
    int tol_defined = (int)rng_below(&s->rng, 2);
    BEGIN(in, "fmi2SetupExperiment", kind, "tolDefined=%d, start=%.17g, stopDefined=%d, stop=%.17g", tol_defined, start, stop_defined, stop);
    int st = API(in)->SetupExperiment(in->c, tol_defined, tol, start, stop_defined, stop);
    call_end(st);
    if (verdict(in, st, kind, A_SETUP, KEEP)) {
        /* the experiment and the clock start there (an invalid one taken: not known) */
        in->start = start;
        in->stop = stop_defined ? stop : INFINITY;
        in->clk = clock_at(start);
        in->t_known = kind != C_INVALID;
    }
}

static void a_enter(Seq *s, Inst *in) {
    BEGIN(in, "fmi2EnterInitializationMode", C_VALID, "c");
    int st = API(in)->EnterInitializationMode(in->c);
    call_end(st);
    verdict(in, st, C_VALID, A_ENTER, S_INIT);
}

static void a_exit(Seq *s, Inst *in) {
    BEGIN(in, "fmi2ExitInitializationMode", C_VALID, "c");
    int st = API(in)->ExitInitializationMode(in->c);
    call_end(st);
    if (verdict(in, st, C_VALID, A_EXIT, S_STEP)) in->clk = clock_at(in->start); /* a refusal: still in Initialization Mode */
}

static void a_terminate(Seq *s, Inst *in) {
    BEGIN(in, "fmi2Terminate", C_VALID, "c");
    int st = API(in)->Terminate(in->c);
    call_end(st);
    verdict(in, st, C_VALID, A_TERMINATE, S_TERMINATED);
}

static void a_reset(Seq *s, Inst *in) {
    State before = in->st;
    BEGIN(in, "fmi2Reset", C_VALID, "c");
    int st = API(in)->Reset(in->c);
    call_end(st);
    int allowed = (in->maybe & A_RESET) != 0;
    if (verdict(in, st, C_VALID, A_RESET, S_INSTANTIATED)) {
        in->after_reset = 1;
        Mirror fresh = mirror_fresh();
        mirror_apply(in, &fresh);
    } else if (allowed || before == S_UNKNOWN) {
        anomaly("reset-failed", "fmi2Reset returned %d in %s: the instance cannot be made fresh", st, state_name(before));
    }
}

/* fmi2GetReal/Integer/Boolean/String with valid, unknown or wrong-type references, nvr 0, NULL arrays. */
static void a_get(Seq *s, Inst *in) {
    VarType t = (VarType)rng_below(&s->rng, 4);
    static const char *fns[] = {"fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString"};
    unsigned vrs[8];
    union { double r[8]; int i[8]; const char *s[8]; } val;
    size_t n = 1 + rng_below(&s->rng, 8);
    CallKind kind = C_VALID;
    const char *what = "valid references";
    for (size_t k = 0; k < n; k++) {
        const Var *v = pick_var(s, in->m, t, 0, in->st);
        if (!v) { kind = C_INVALID; what = "no variable has this type"; vrs[k] = bad_vr(s, in->m, t); continue; }
        vrs[k] = v->vr;
    }
    void *values = &val;
    const unsigned *vr_arg = vrs;
    switch (rng_below(&s->rng, 8)) {
    case 0: vrs[rng_below(&s->rng, (uint32_t)n)] = bad_vr(s, in->m, t); kind = C_INVALID; what = "an unknown or wrong-type reference"; break;
    case 1: n = 0; values = NULL; vr_arg = NULL; kind = C_VALID; what = "nvr 0, NULL arrays"; break;
    case 2: values = NULL; kind = C_INVALID; what = "value NULL"; break;
    case 3: vr_arg = NULL; kind = C_INVALID; what = "vr NULL"; break;
    default: break;
    }
    BEGIN(in, fns[t], kind, "nvr=%zu, vr[0]=%u: %s", n, n ? vrs[0] : 0, what);
    Fmi2Api *api = API(in);
    int st = t == T_REAL ? api->GetReal(in->c, vr_arg, n, values)
           : t == T_INT ? api->GetInteger(in->c, vr_arg, n, values)
           : t == T_BOOL ? api->GetBoolean(in->c, vr_arg, n, values)
           : api->GetString(in->c, vr_arg, n, values);
    call_end(st);
    if (verdict(in, st, kind, A_GET, KEEP) && values) {
        if (t == T_REAL) check_finite(in, vrs, val.r, n);
        if (t == T_STRING)
            for (size_t k = 0; k < n; k++) {
                const char *why;
                if (!check_string(val.s[k], 1 << 16, &why)) anomaly("bad-string", "fmi2GetString returned OK with a string that is %s", why);
            }
    }
}

/* fmi2SetReal/Integer/Boolean/String: variables settable in this state with valid or extreme
 * values, or one that is not settable, a non-finite value, a value beyond min/max, an unknown
 * reference, NULL arrays. A refused set of several variables must have written none of them. */
static void a_set(Seq *s, Inst *in) {
    VarType t = (VarType)rng_below(&s->rng, 8);
    if (t > T_STRING) t = T_REAL; /* Reals most often */
    static const char *fns[] = {"fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString"};
    unsigned vrs[6];
    double r[6];
    int32_t iv[6];
    const char *sv[6];
    size_t n = 1 + (rng_chance(&s->rng, 0.7) ? 0 : rng_below(&s->rng, 6));
    CallKind kind = C_VALID;
    char what[400] = "valid";
    const Var *first = NULL;
    for (size_t k = 0; k < n; k++) {
        const Var *v = pick_var(s, in->m, t, 1, in->st);
        if (!v) v = pick_var(s, in->m, t, 0, in->st), kind = C_INVALID, snprintf(what, sizeof what, "a variable not settable in this state");
        if (!v) { vrs[k] = bad_vr(s, in->m, t); kind = C_INVALID; snprintf(what, sizeof what, "no variable has this type"); r[k] = 0; iv[k] = 0; sv[k] = ""; continue; }
        if (!first) first = v;
        vrs[k] = v->vr;
        r[k] = real_valid(&s->rng, v);
        iv[k] = t == T_BOOL ? (int)rng_below(&s->rng, 2) : int_valid(&s->rng, v);
        sv[k] = "text";
    }
    const void *values = t == T_REAL ? (void *)r : t == T_STRING ? (void *)sv : (void *)iv;
    const unsigned *vr_arg = vrs;
    size_t bad = rng_below(&s->rng, (uint32_t)n);
    const Var *bv = NULL;
    for (int i = 0; i < in->m->nvars; i++)
        if (in->m->vars[i].vr == vrs[bad] && in->m->vars[i].type == t) bv = &in->m->vars[i];
    switch (rng_below(&s->rng, 12)) {
    case 0:
        if (bv && t == T_REAL) { real_invalid(&s->rng, bv, &r[bad]); kind = C_INVALID; snprintf(what, sizeof what, "%s = %g", bv->name, r[bad]); }
        else if (bv && t == T_INT && int_invalid(&s->rng, bv, &iv[bad])) { kind = C_INVALID; snprintf(what, sizeof what, "%s = %d beyond its bounds", bv->name, iv[bad]); }
        break;
    case 1: {
        const Var *v = pick_var(s, in->m, t, 0, in->st);
        if (v && !settable2(v, in->st)) { vrs[bad] = v->vr; kind = C_INVALID; snprintf(what, sizeof what, "%s (%c/%c) not settable in this state", v->name, v->causality, v->variability); }
        break;
    }
    case 2: vrs[bad] = bad_vr(s, in->m, t); kind = C_INVALID; snprintf(what, sizeof what, "an unknown or wrong-type reference"); break;
    case 3: n = 0; values = NULL; vr_arg = NULL; snprintf(what, sizeof what, "nvr 0, NULL arrays"); kind = C_VALID; break;
    case 4: values = NULL; kind = C_INVALID; snprintf(what, sizeof what, "value NULL"); break;
    case 5: if (t == T_BOOL && kind == C_VALID) { iv[bad] = rng_chance(&s->rng, 0.5) ? 2 : -1; kind = C_UNSURE; snprintf(what, sizeof what, "Boolean %d", iv[bad]); } break;
    case 6: if (t == T_STRING) { sv[bad] = NULL; kind = C_INVALID; snprintf(what, sizeof what, "string NULL"); } break;
    default: break;
    }
    if (kind == C_VALID && n && t == T_REAL && bv) describe_values(what, sizeof what, in->m, vrs, n, r, NULL);
    if (kind == C_VALID && n && t == T_INT && bv) describe_values(what, sizeof what, in->m, vrs, n, NULL, iv);
    /* For the all-or-nothing check: the first variable's value before a mixed set. */
    int check_atomic = kind == C_INVALID && n > 1 && first && t == T_REAL && first->vr == vrs[0] && vrs[0] != vrs[bad] && bad != 0 &&
                       adm_all(in, A_GET) && values && vr_arg;
    double before = 0;
    if (check_atomic && !get_reals(s, in, &vrs[0], 1, &before, C_VALID)) check_atomic = 0;
    BEGIN(in, fns[t], kind, "nvr=%zu: %s", n, what);
    Fmi2Api *api = API(in);
    int st = t == T_REAL ? api->SetReal(in->c, vr_arg, n, values)
           : t == T_INT ? api->SetInteger(in->c, vr_arg, n, values)
           : t == T_BOOL ? api->SetBoolean(in->c, vr_arg, n, values)
           : api->SetString(in->c, vr_arg, n, values);
    call_end(st);
    if (verdict(in, st, kind, A_SET, KEEP)) {
        if (n) in->after_reset = 0;
    } else if (check_atomic) {
        double after;
        if (get_reals(s, in, &vrs[0], 1, &after, C_VALID) && memcmp(&after, &before, sizeof after) != 0 && after == r[0])
            anomaly("partial-set", "a refused %s wrote value reference %u (%g, was %g)", fns[t], vrs[0], after, before);
    }
}

static double h0_or(const Inst *in) { return in->m->step > 0 ? in->m->step : 0.01; }

/* A step size: mostly valid (the default, smaller, larger, tiny, denormal, long), sometimes
 * not (zero, negative, NaN, infinite). */
static double pick_h(Seq *s, const Inst *in, CallKind *kind) {
    double h0 = in->m->step > 0 ? in->m->step : 0.01;
    *kind = C_VALID;
    switch (rng_below(&s->rng, 40)) {
    case 0: *kind = C_INVALID; return 0.0;
    case 1: *kind = C_INVALID; return -0.0;
    case 2: *kind = C_INVALID; return -h0;
    case 3: *kind = C_INVALID; return NAN;
    case 4: *kind = C_INVALID; return INFINITY;
    case 5: *kind = C_INVALID; return -INFINITY;
    case 6: return 1e-9;
    case 7: return 4.9e-324;
    case 8: return exp(log(1e-6) + rng_unit(&s->rng) * (log(1.0) - log(1e-6)));
    case 9: case 10: return 1.0 + 39.0 * rng_unit(&s->rng);
    case 11: return (g_opt.avoid & AVOID_HUGE_STEP) ? 10.0 : 100.0 * (1 + rng_below(&s->rng, 10));
    case 12: return (g_opt.avoid & AVOID_HUGE_STEP) ? 10.0 : 1e9;
    case 13: case 14: case 15: return h0 * (0.1 + 9.9 * rng_unit(&s->rng));
    default: return h0;
    }
}

static int outputs_equal(const double *a, const double *b, int n) { return memcmp(a, b, (size_t)n * sizeof(double)) == 0; }

/* The model's internal step, read from the FMU when a step of h could take too many of them;
 * NAN when it cannot be read, INFINITY when it does not matter. */
static double read_dt(Seq *s, Inst *in, double h) {
    unsigned vrs[2];
    double vals[2];
    int n = internal_step_vars(in->m, vrs);
    if (!internal_step_may_refuse(in->m, h)) return INFINITY;
    /* A differential schedule's lazy instance is not read here: its twin, of the same
     * parameters, tells the internal step. */
    Inst *src = in->dt_source ? in->dt_source : in;
    if (!(src->maybe & A_GET)) return NAN;
    BEGIN(src, "fmi2GetReal", C_VALID, "nvr=%d, vr[0]=%u: the internal step, for the step's verdict", n, vrs[0]);
    int st = API(src)->GetReal(src->c, vrs, (size_t)n, vals);
    call_end(st);
    if (verdict(src, st, C_VALID, A_GET, KEEP)) return internal_step(in->m, n, vals);
    in->probe = 0; /* the step comes next */
    return NAN;
}

/* fmi2DoStep(t, h), judged. An Error is a refusal (nothing changed) when the step's rules
 * refuse it, a failure of the model (the error state) when they do not; where they cannot tell
 * (and the FMU sent no message that does), the instance may be in either. An OK step moves the
 * mirrored clock, and fmi2LastSuccessfulTime must be that clock's time exactly; after a Discard
 * the instance is in StepFailed at the last successful time it reports. Returns the status; *tl
 * is the last successful time read after it (NAN when not read). */
static int step2(Seq *s, Inst *in, double t, double h, int nsp, const char *what, double *tl) {
    const char *why;
    Refusal r = step_refusal(in, t, h, NAN, &why);
    if (r == R_MAYBE && in->t_known) r = step_refusal(in, t, h, read_dt(s, in, h), &why);
    CallKind kind = r == R_YES ? C_INVALID : r == R_MAYBE ? C_UNSURE : C_VALID;
    double now = inst_now(in);
    int t_known = in->t_known;
    unsigned before = in->maybe;
    int admitted = (before & A_DOSTEP) != 0, unknown = in->st == S_UNKNOWN;
    BEGIN(in, "fmi2DoStep", kind, "t=%.17g, h=%.17g, noSetFMUStatePriorToCurrentPoint=%d: %s%s%s", t, h, nsp, what, r == R_YES ? "; refused: " : "",
          r == R_YES ? why : "");
    int st = API(in)->DoStep(in->c, t, h, nsp);
    call_end(st);
    *tl = NAN;
    int ok = verdict(in, st, kind, A_DOSTEP, KEEP);
    if (unknown) {
        in->t_known = 0;
        return st;
    }
    if (ok) {
        clock_advance(&in->clk, h);
        if (get_time(s, in, tl, C_VALID) && t_known && *tl != inst_now(in))
            anomaly("time-mismatch", "after an OK fmi2DoStep(%.17g, %.17g) from the FMU's time %.17g, fmi2LastSuccessfulTime = %.17g; its clock is at %.17g", t, h,
                    now, *tl, inst_now(in));
        else if (t_known && !(inst_now(in) > now))
            anomaly("time-mismatch", "after an OK fmi2DoStep(%.17g, %.17g) the FMU's time is %.17g, not later than %.17g", t, h, inst_now(in), now);
    } else if (st == fmi2Discard && admitted) {
        /* the step ran and stopped at the last successful time: StepFailed */
        in->probe = 0;
        if (r == R_YES) anomaly("accepted-invalid", "returned Discard: the FMU ran a step its rules refuse (%s)", why);
        become(in, S_STEPFAILED);
        if (get_time(s, in, tl, C_VALID)) {
            if (t_known && !(*tl >= now && *tl <= now + h))
                anomaly("discard-time-mismatch", "fmi2LastSuccessfulTime = %.17g after a discarded step from %.17g of %.17g", *tl, now, h);
            in->clk = clock_at(*tl);
        } else {
            in->t_known = 0;
        }
    } else if (st == fmi2Error && admitted) {
        int msg = step_error_message(in), failed = r == R_NO ? 1 : r == R_YES ? 0 : -1;
        if (msg == 1) {
            if (r == R_YES) anomaly("step-rule-mismatch", "the FMU ran a step its rules refuse (%s), and the model failed: %s", why, in->error_msg);
            failed = 1;
        } else if (msg == 0) {
            if (r == R_NO && before == M(S_STEP)) anomaly("refused-valid-step", "refused a step that no rule refuses: %s", in->error_msg);
            if (in->error_state && (before & ~A_DOSTEP)) in->maybe = before & ~A_DOSTEP, in->st = (State)__builtin_ctz(in->maybe);
            failed = 0;
        }
        if (failed == 1) {
            become(in, S_ERROR); /* the model failed: the last good state is kept */
            in->probe = 0;
        } else if (failed < 0) {
            in->maybe |= M(S_ERROR);
            in->probe = 0;
        }
    }
    return st;
}

/* fmi2DoStep from the FMU's time, or from a point off it, of a valid or invalid size; after
 * it the outputs are read. After a Discard they must belong to the time it reports: they
 * cannot be those of the step's start when that time is later. */
static void a_dostep(Seq *s, Inst *in) {
    CallKind hk;
    double h = pick_h(s, in, &hk), now = inst_now(in), t = now;
    const char *what = "t = the FMU's time", *why;
    double tol = isfinite(h) && h > 0 ? clock_tolerance(&in->clk, h) : 0;
    switch (rng_below(&s->rng, 13)) {
    case 0: t = now + 1.0; what = "t one second ahead"; break;
    case 1: t = now - h0_or(in); what = "t one step back"; break;
    case 2: t = NAN; what = "t NaN"; break;
    case 3: t = nextafter(now, INFINITY); what = "t one ulp ahead (within the tolerance)"; break;
    case 4: t = now + (rng_chance(&s->rng, 0.5) ? 1 : -1) * tol * 0.999; what = "t just within the tolerance"; break;
    case 5: t = now + (rng_chance(&s->rng, 0.5) ? 1 : -1) * tol * 1.001; what = "t just beyond the tolerance"; break;
    case 6:
        if (isfinite(in->stop) && in->stop > now) {
            h = in->stop - now + (double)((int)rng_below(&s->rng, 3) - 1) * 1.001 * clock_tolerance(&in->clk, in->stop - now);
            what = "a step to stopTime, or just within or beyond its tolerance";
        }
        break;
    default: break;
    }
    unsigned vrs[512];
    double prev[512], out[512], tl;
    int n = nreals(in->m, vrs, 1);
    int have_prev = in->maybe == M(S_STEP) && step_refusal(in, t, h, INFINITY, &why) != R_YES && get_reals(s, in, vrs, (size_t)n, prev, C_VALID);
    int t_known = in->t_known;
    int nsp = (int)rng_below(&s->rng, 2);
    int st = step2(s, in, t, h, nsp, what, &tl);
    if (in->st == S_UNKNOWN) return;
    if (st == fmi2OK && rng_chance(&s->rng, 0.5)) get_reals(s, in, vrs, (size_t)n, out, C_VALID);
    if (st == fmi2Discard && in->st == S_STEPFAILED && !isnan(tl)) {
        if (!get_reals(s, in, vrs, (size_t)n, out, C_VALID)) return;
        if (have_prev && t_known && tl != now && outputs_equal(prev, out, n))
            anomaly("discard-time-mismatch", "after fmi2Discard the outputs are those of t = %.17g, but fmi2LastSuccessfulTime = %.17g", now, tl);
    }
}

static void a_cancel(Seq *s, Inst *in) {
    BEGIN(in, "fmi2CancelStep", C_INVALID, "no step in progress");
    int st = API(in)->CancelStep(in->c);
    call_end(st);
    verdict(in, st, C_INVALID, A_CANCEL, KEEP);
}

/* fmi2GetStatus and its typed siblings: the kinds the standard defines for each, others, NULL. */
static void a_status(Seq *s, Inst *in) {
    Fmi2Api *api = API(in);
    int which = (int)rng_below(&s->rng, 5);
    fmi2StatusKind kind_arg = (fmi2StatusKind)rng_below(&s->rng, 4);
    CallKind kind = C_UNSURE;
    int null_out = rng_chance(&s->rng, 0.1);
    if (null_out) kind = C_INVALID;
    else if ((which == 2 && kind_arg == fmi2LastSuccessfulTime) || (which == 4 && kind_arg == fmi2Terminated)) kind = C_VALID;
    fmi2Status sv = fmi2OK;
    fmi2Real rv = 0;
    fmi2Integer iv = 0;
    fmi2Boolean bv = 0;
    fmi2String strv = NULL;
    static const char *fns[] = {"fmi2GetStatus", "fmi2GetIntegerStatus", "fmi2GetRealStatus", "fmi2GetStringStatus", "fmi2GetBooleanStatus"};
    BEGIN(in, fns[which], kind, "kind=%d%s", (int)kind_arg, null_out ? ", value NULL" : "");
    int st;
    switch (which) {
    case 0: st = api->GetStatus(in->c, kind_arg, null_out ? NULL : &sv); break;
    case 1: st = api->GetIntegerStatus(in->c, kind_arg, null_out ? NULL : &iv); break;
    case 2: st = api->GetRealStatus(in->c, kind_arg, null_out ? NULL : &rv); break;
    case 3: st = api->GetStringStatus(in->c, kind_arg, null_out ? NULL : &strv); break;
    default: st = api->GetBooleanStatus(in->c, kind_arg, null_out ? NULL : &bv); break;
    }
    call_end(st);
    if (verdict(in, st, kind, A_STATUS, KEEP) && !null_out) {
        const char *why;
        if (which == 2 && !isfinite(rv)) anomaly("nonfinite-ok", "%s returned OK with %g", fns[which], rv);
        if (which == 3 && !check_string(strv, 1 << 16, &why)) anomaly("bad-string", "fmi2GetStringStatus returned OK with a string that is %s", why);
        if (which == 0 && (unsigned)sv > fmi2Pending) anomaly("bad-status", "fmi2GetStatus returned OK with the value %d", (int)sv);
        if (which == 2 && kind_arg == fmi2LastSuccessfulTime && in->t_known && in->st != S_UNKNOWN && rv != inst_now(in))
            anomaly("time-mismatch", "fmi2LastSuccessfulTime = %.17g; the FMU's clock is at %.17g", rv, inst_now(in));
    }
}

/* The optional derivative functions: these FMUs declare none, so each must be refused. */
static void a_derivatives(Seq *s, Inst *in) {
    Fmi2Api *api = API(in);
    unsigned vr[2] = {in->m->vars[0].vr, in->m->vars[in->m->nvars - 1].vr};
    double v[2] = {1, 1}, d[2];
    int order[2] = {1, 1};
    int which = (int)rng_below(&s->rng, 3), st;
    unsigned mask = which == 0 ? A_DIRDER : which == 1 ? A_INDER : A_OUTDER;
    static const char *fns[] = {"fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives"};
    BEGIN(in, fns[which], C_INVALID, "nvr=1 (the capability flag says no)");
    if (which == 0) st = api->GetDirectionalDerivative(in->c, &vr[1], 1, &vr[0], 1, v, d);
    else if (which == 1) st = api->SetRealInputDerivatives(in->c, vr, 1, order, v);
    else st = api->GetRealOutputDerivatives(in->c, vr, 1, order, d);
    call_end(st);
    verdict(in, st, C_INVALID, mask, KEEP);
}

/* ---- FMU states ---- */

/* An FMU state of this model: of this instance when own, else of any instance; -1 none. */
static int pick_state(Seq *s, const Inst *in, int own) {
    int cand[MAX_FSTATE], n = 0, i = idx_of(s, in);
    for (int k = 0; k < s->nfs; k++)
        if (s->fs[k].p && s->fs[k].m == in->m && (!own || s->fs[k].inst == i)) cand[n++] = k;
    return n ? cand[rng_below(&s->rng, (uint32_t)n)] : -1;
}

static int pick_freed(Seq *s, const Inst *in) {
    for (int k = 0; k < s->nfs; k++)
        if (!s->fs[k].p && s->fs[k].freed && s->fs[k].m == in->m) return k;
    return -1;
}

static int has_slot(const Seq *s) {
    for (int j = 0; j < s->nfs; j++)
        if (!s->fs[j].p) return 1;
    return s->nfs < MAX_FSTATE;
}

/* A state at p (new, or written over the one in slot k) that brings back mr. */
static int remember_state(Seq *s, const Inst *in, int k, void *p, const Mirror *mr) {
    forget_freed(s, p); /* a new state where a freed one was: that pointer is alive again */
    if (k < 0 && s->nfs < MAX_FSTATE) k = s->nfs++;
    for (int j = 0; k < 0 && j < s->nfs; j++)
        if (!s->fs[j].p) k = j; /* a freed one's slot */
    if (k < 0) return -1;
    FState *f = &s->fs[k];
    f->p = p;
    f->freed = NULL;
    f->inst = idx_of(s, in);
    f->m = in->m;
    f->mr = *mr;
    return k;
}

static void a_get_state(Seq *s, Inst *in) {
    int k = -1;
    fmi2FMUstate p = NULL, *arg = &p;
    CallKind kind = C_VALID;
    const char *what = "a new state";
    uint32_t r = rng_below(&s->rng, 10);
    if (r == 0) arg = NULL, kind = C_INVALID, what = "FMUstate NULL";
    else if (r == 1 && !(g_opt.avoid & AVOID_CROSS_MODEL)) p = foreign_state(s, in), kind = C_INVALID, what = "*FMUstate: another model's state";
    else if (r <= 4 && (k = pick_state(s, in, 1)) >= 0) p = s->fs[k].p, what = "overwrite an own state";
    if (kind == C_VALID && k < 0 && !has_slot(s)) return;
    BEGIN(in, "fmi2GetFMUstate", kind, "%s", what);
    Mirror mr = mirror_of(in);
    void *foreign = kind == C_INVALID && arg ? p : NULL;
    int st = API(in)->GetFMUstate(in->c, arg);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && kind == C_VALID) {
        if (!p) anomaly("state-null", "fmi2GetFMUstate returned OK and no state");
        else remember_state(s, in, k, p, &mr);
    } else if (foreign && (st == 0 || st == 1)) {
        if (p == foreign) anomaly("foreign-state-overwritten", "%s wrote this instance's state over another model's state in place", g_call.fn);
        else remember_state(s, in, -1, p, &mr); /* a new state; the foreign pointer was ignored */
    }
}

static void a_set_state(Seq *s, Inst *in) {
    int k = pick_state(s, in, rng_chance(&s->rng, 0.7));
    void *p = k >= 0 ? s->fs[k].p : NULL;
    CallKind kind = k >= 0 ? (s->fs[k].inst == idx_of(s, in) ? C_VALID : C_UNSURE) : C_INVALID;
    const char *what = k < 0 ? "NULL" : kind == C_VALID ? "an own state" : "a state of another instance of this model";
    uint32_t r = rng_below(&s->rng, 10);
    if (r == 0) p = NULL, kind = C_INVALID, what = "NULL";
    else if (r == 1 && !(g_opt.avoid & AVOID_CROSS_MODEL)) p = foreign_state(s, in), kind = C_INVALID, what = "another model's state";
    else if (r == 2) p = s->fake, kind = C_INVALID, what = "a block of random bytes";
    else if (r == 3 && !(g_opt.avoid & AVOID_DANGLING)) {
        int f = pick_freed(s, in);
        if (f >= 0) p = s->fs[f].freed, kind = C_INVALID, what = "a freed state";
    }
    BEGIN(in, "fmi2SetFMUstate", kind, "%s", what);
    int st = API(in)->SetFMUstate(in->c, p);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && kind != C_INVALID && k >= 0 && p == s->fs[k].p) {
        /* everything comes back: the state it was taken in, its clock, its experiment */
        mirror_apply(in, &s->fs[k].mr);
        in->after_reset = 0;
    }
}

static void a_free_state(Seq *s, Inst *in) {
    int k = pick_state(s, in, rng_chance(&s->rng, 0.8));
    fmi2FMUstate p = k >= 0 ? s->fs[k].p : NULL, *arg = &p;
    CallKind kind = k < 0 || s->fs[k].inst == idx_of(s, in) ? C_VALID : C_UNSURE;
    const char *what = k < 0 ? "*FMUstate NULL (ignored)" : kind == C_VALID ? "an own state" : "a state of another instance of this model";
    uint32_t r = rng_below(&s->rng, 10);
    if (r == 0) arg = NULL, kind = C_INVALID, what = "FMUstate NULL";
    else if (r == 1 && !(g_opt.avoid & AVOID_CROSS_MODEL)) p = foreign_state(s, in), k = -1, kind = C_INVALID, what = "another model's state";
    else if (r == 2 && !(g_opt.avoid & AVOID_DANGLING)) {
        int f = pick_freed(s, in);
        if (f >= 0) p = s->fs[f].freed, k = -1, kind = C_INVALID, what = "a freed state (twice)";
    }
    BEGIN(in, "fmi2FreeFMUstate", kind, "%s", what);
    int st = API(in)->FreeFMUstate(in->c, arg);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && k >= 0 && arg) {
        if (p) anomaly("state-not-freed", "fmi2FreeFMUstate returned OK and left the pointer non-NULL");
        s->fs[k].freed = s->fs[k].p;
        s->fs[k].p = NULL;
    }
}

/* fmi2SerializedFMUstateSize then fmi2SerializeFMUstate; a valid serialisation is kept for
 * the deserialisation tests. */
static void a_serialize(Seq *s, Inst *in) {
    int k = pick_state(s, in, 0);
    if (k < 0) {
        a_get_state(s, in);
        return;
    }
    void *p = s->fs[k].p;
    CallKind kind = C_VALID;
    const char *what = "a state of this model";
    size_t size = 0, *size_arg = &size;
    uint32_t r = rng_below(&s->rng, 12);
    if (r == 0) p = NULL, kind = C_INVALID, what = "NULL";
    else if (r == 1 && !(g_opt.avoid & AVOID_CROSS_MODEL)) p = foreign_state(s, in), kind = C_INVALID, what = "another model's state";
    else if (r == 2) size_arg = NULL, kind = C_INVALID, what = "size NULL";
    BEGIN(in, "fmi2SerializedFMUstateSize", kind, "%s", what);
    int st = API(in)->SerializedFMUstateSize(in->c, p, size_arg);
    call_end(st);
    if (!verdict(in, st, kind, A_STATE, KEEP) || kind != C_VALID) return;
    if (size < 16 || size > (1u << 24)) {
        anomaly("bad-state-size", "fmi2SerializedFMUstateSize = %zu", size);
        return;
    }
    unsigned char *buf = malloc(size + 16);
    size_t n = size;
    unsigned char *buf_arg = buf;
    kind = C_VALID;
    what = "the size it told";
    r = rng_below(&s->rng, 8);
    if (r == 0) n = size - 1 - rng_below(&s->rng, (uint32_t)size - 1), kind = C_INVALID, what = "a smaller size";
    else if (r == 1) buf_arg = NULL, kind = C_INVALID, what = "buffer NULL";
    else if (r == 2) n = size + 16, kind = C_UNSURE, what = "a larger buffer";
    BEGIN(in, "fmi2SerializeFMUstate", kind, "size=%zu (told %zu): %s", n, size, what);
    st = API(in)->SerializeFMUstate(in->c, p, (fmi2Byte *)buf_arg, n);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && kind == C_VALID) {
        /* the format (src/fmu/saved.rs) with the state, clock and experiment the state holds */
        check_serialization(in->m, buf, size, &s->fs[k].mr);
        keep_buffer(s, buf, size, in->m, &s->fs[k].mr);
    }
    free(buf);
}

/* fmi2DeSerializeFMUstate: a buffer of this model, or one truncated, extended, corrupted,
 * random, of another model or FMI version, NULL; or forged (a field of the envelope or body
 * bytes changed, the checksum made right: forge_any), which the FMU must refuse when the
 * envelope is not one it can be in, and may take otherwise: then the state brings back what
 * the buffer holds. */
static void a_deserialize(Seq *s, Inst *in) {
    int own[MAX_SBUF], other[MAX_SBUF], no = 0, nx = 0;
    for (int k = 0; k < s->nsb; k++) (s->sb[k].m == in->m ? own : other)[s->sb[k].m == in->m ? no++ : nx++] = k;
    if (!no) {
        a_serialize(s, in);
        return;
    }
    SBuf *b = &s->sb[own[rng_below(&s->rng, (uint32_t)no)]];
    size_t n = b->size;
    unsigned char *buf = malloc(n + 64);
    memcpy(buf, b->buf, n);
    CallKind kind = C_VALID;
    const char *what = "a serialisation of this model";
    const unsigned char *arg = buf;
    Mirror mr = b->mr;
    char forgery[240];
    switch (rng_below(&s->rng, 14)) {
    case 0: n = rng_below(&s->rng, (uint32_t)n); kind = C_INVALID; what = "truncated"; break;
    case 1: for (int i = 0; i < 16; i++) buf[n + (size_t)i] = (unsigned char)rng_u64(&s->rng); n += 1 + rng_below(&s->rng, 16); kind = C_INVALID; what = "bytes left over"; break;
    case 2: buf[rng_below(&s->rng, (uint32_t)n)] ^= (unsigned char)(1u << rng_below(&s->rng, 8)); kind = C_INVALID; what = "one bit flipped"; break;
    case 3: n = 8 + rng_below(&s->rng, (uint32_t)n); for (size_t i = 0; i < n; i++) buf[i] = (unsigned char)rng_u64(&s->rng); kind = C_INVALID; what = "random bytes"; break;
    case 4:
        if (nx) {
            SBuf *o = &s->sb[other[rng_below(&s->rng, (uint32_t)nx)]];
            free(buf);
            buf = malloc(o->size + 1);
            memcpy(buf, o->buf, o->size);
            arg = buf;
            n = o->size;
            kind = C_INVALID;
            what = o->m->fmi == 2 ? "another model's serialisation" : "an FMI 3.0 serialisation";
        }
        break;
    case 5: arg = NULL; kind = C_INVALID; what = "buffer NULL"; break;
    case 6: n = 0; kind = C_INVALID; what = "size 0"; break;
    case 7: case 8: case 9:
        if (!(g_opt.avoid & AVOID_FORGED)) {
            kind = forge_any(&s->rng, in->m, buf, n, &mr, forgery, sizeof forgery);
            what = forgery;
        }
        break;
    default: break;
    }
    int k = -1;
    fmi2FMUstate p = NULL, *parg = &p;
    if (rng_chance(&s->rng, 0.1)) parg = NULL, kind = C_INVALID, what = "FMUstate NULL";
    else if (rng_chance(&s->rng, 0.3) && (k = pick_state(s, in, 1)) >= 0) p = s->fs[k].p;
    if (!p && !has_slot(s) && kind != C_INVALID) {
        free(buf);
        return;
    }
    BEGIN(in, "fmi2DeSerializeFMUstate", kind, "size=%zu%s: %s", n, p ? ", into an own state" : "", what);
    int st = API(in)->DeSerializeFMUstate(in->c, (const fmi2Byte *)arg, n, parg);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && kind != C_INVALID) {
        if (!p) anomaly("state-null", "fmi2DeSerializeFMUstate returned OK and no state");
        else remember_state(s, in, k, p, &mr); /* what the buffer holds */
    }
    free(buf);
}

/* A call through this model's functions with an instance pointer that is not one of its
 * instances: another model's (FMI 2.0 or 3.0), a block of random bytes, NULL. Every such call
 * must be refused, and the instance it belongs to must be unharmed. */
static void a_foreign(Seq *s, Inst *in) {
    void *c = NULL;
    const char *what = "NULL";
    if (rng_chance(&s->rng, 0.7)) {
        c = (g_opt.avoid & AVOID_CROSS_MODEL) ? s->fake : foreign_instance(s, in);
        what = c == s->fake ? "a block of random bytes" : "another model's instance";
    }
    Inst *owner = NULL;
    for (int i = 0; i < s->ninst; i++)
        if (s->inst[i].live && s->inst[i].c == c && c) owner = &s->inst[i];
    if (owner && owner->fmi == 3) what = "an FMI 3.0 instance";
    Fmi2Api *api = API(in);
    unsigned vr = in->m->vars[0].vr;
    double x = 1.0, t = 0;
    fmi2FMUstate fs = NULL;
    size_t size = 0;
    int which = (int)rng_below(&s->rng, 12), st = -1;
    static const char *fns[] = {"fmi2DoStep", "fmi2GetReal", "fmi2SetReal", "fmi2Terminate", "fmi2Reset", "fmi2EnterInitializationMode",
                                "fmi2SetupExperiment", "fmi2GetFMUstate", "fmi2SetDebugLogging", "fmi2GetRealStatus", "fmi2FreeInstance",
                                "fmi2ExitInitializationMode"};
    call_begin(fns[which], idx_of(s, in), in->m->name, 2, in->st, C_INVALID, "component: %s", what);
    switch (which) {
    case 0: st = api->DoStep(c, 0.0, in->m->step, fmi2False); break;
    case 1: st = api->GetReal(c, &vr, 1, &x); break;
    case 2: st = api->SetReal(c, &vr, 1, &x); break;
    case 3: st = api->Terminate(c); break;
    case 4: st = api->Reset(c); break;
    case 5: st = api->EnterInitializationMode(c); break;
    case 6: st = api->SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0); break;
    case 7: st = api->GetFMUstate(c, &fs); break;
    case 8: st = api->SetDebugLogging(c, fmi2True, 0, NULL); break;
    case 9: st = api->GetRealStatus(c, fmi2LastSuccessfulTime, &t); break;
    case 10: if (c) api->FreeInstance(c); break; /* FreeInstance(NULL) is a no-op by the standard */
    default: st = api->ExitInitializationMode(c); break;
    }
    call_end(st);
    (void)size;
    if (st == fmi2OK || st == fmi2Warning) anomaly("accepted-foreign", "%s returned OK for %s", fns[which], what);
    if (owner) owner->probe = 1, owner->probe_trusted = owner->pre_ok, snprintf(owner->refused, sizeof owner->refused, "%s of %s given this instance", fns[which], in->m->name);
}

/* ---- choosing the next call ---- */

typedef void (*Action)(Seq *, Inst *);
typedef struct { Action f; int w; } Choice;

static void a_free_inst(Seq *s, Inst *in) { fmi2_free(s, idx_of(s, in)); }

static Action choose(Seq *s, const Choice *c, int n) {
    int total = 0;
    for (int i = 0; i < n; i++) total += c[i].w;
    int r = (int)rng_below(&s->rng, (uint32_t)total);
    for (int i = 0; i < n; i++)
        if ((r -= c[i].w) < 0) return c[i].f;
    return c[0].f;
}

static const Choice any_call[] = {
    {a_platform, 1}, {a_debug_logging, 3}, {a_setup, 3}, {a_enter, 3}, {a_exit, 3}, {a_terminate, 2}, {a_reset, 3},
    {a_get, 8}, {a_set, 10}, {a_dostep, 10}, {a_cancel, 1}, {a_status, 4}, {a_derivatives, 2}, {a_get_state, 4},
    {a_set_state, 4}, {a_free_state, 3}, {a_serialize, 3}, {a_deserialize, 5}, {a_foreign, 3}, {a_free_inst, 1},
};
static const Choice go_instantiated[] = {{a_set, 40}, {a_setup, 25}, {a_enter, 35}};
static const Choice go_init[] = {{a_set, 40}, {a_get, 15}, {a_exit, 45}};
static const Choice go_step[] = {{a_dostep, 55}, {a_set, 25}, {a_get, 8}, {a_get_state, 5}, {a_set_state, 3}, {a_terminate, 2}, {a_serialize, 2}};
static const Choice go_failed[] = {{a_status, 25}, {a_get, 20}, {a_set_state, 25}, {a_terminate, 15}, {a_reset, 15}};
static const Choice go_terminated[] = {{a_get, 40}, {a_reset, 40}, {a_free_inst, 20}};
static const Choice go_error[] = {{a_reset, 60}, {a_get, 20}, {a_set_state, 20}};
static const Choice go_unknown[] = {{a_reset, 40}, {a_dostep, 30}, {a_get, 30}};
#define N(a) ((int)(sizeof a / sizeof *a))

void fmi2_action(Seq *s, int i) {
    Inst *in = &s->inst[i];
    if (!in->live) {
        fmi2_instantiate(s, in);
        return;
    }
    if (in->probe) {
        probe(s, in);
        return;
    }
    if (in->st == S_FATAL) {
        fmi2_free(s, i);
        return;
    }
    if (in->after_reset && in->st == S_INSTANTIATED && rng_chance(&s->rng, 0.3)) {
        fresh_check(s, in);
        return;
    }
    Action a;
    if (rng_chance(&s->rng, 0.5)) {
        a = choose(s, any_call, N(any_call));
    } else {
        switch (in->st) {
        case S_INSTANTIATED: a = choose(s, go_instantiated, N(go_instantiated)); break;
        case S_INIT: a = choose(s, go_init, N(go_init)); break;
        case S_STEP: a = choose(s, go_step, N(go_step)); break;
        case S_STEPFAILED: a = choose(s, go_failed, N(go_failed)); break;
        case S_TERMINATED: a = choose(s, go_terminated, N(go_terminated)); break;
        case S_ERROR: a = choose(s, go_error, N(go_error)); break;
        default: a = choose(s, go_unknown, N(go_unknown)); break;
        }
    }
    a(s, in);
}

/* ---- plain calls for the scenarios ---- */

static int o_instantiate(Seq *s, Inst *in) {
    int slot = idx_of(s, in);
    g_cb[slot] = (fmi2CallbackFunctions){.logger = logger2, .componentEnvironment = in};
    snprintf(in->name, sizeof in->name, "%s#%d", in->m->name, slot);
    in->fmi = 2;
    call_begin("fmi2Instantiate", slot, in->m->name, 2, S_NONE, C_VALID, "\"%s\", fmi2CoSimulation, guid, logger", in->name);
    in->c = instantiate_raw(in, in->name, fmi2CoSimulation, in->m->token, &g_cb[slot], fmi2False);
    call_end(in->c ? -3 : -2);
    if (!in->c) {
        anomaly("instantiate-failed", "fmi2Instantiate with the model's GUID returned NULL");
        return 0;
    }
    in->live = 1;
    Mirror fresh = mirror_fresh();
    mirror_apply(in, &fresh);
    in->log_filter = LOG_STATUS;
    in->error_call = -1;
    return 1;
}

static int o_set_real(Seq *s, Inst *in, unsigned vr, double x, CallKind kind) {
    BEGIN(in, "fmi2SetReal", kind, "vr %u = %.17g", vr, x);
    int st = API(in)->SetReal(in->c, &vr, 1, &x);
    call_end(st);
    return verdict(in, st, kind, A_SET, KEEP);
}

static int o_set_int(Seq *s, Inst *in, unsigned vr, int x, CallKind kind) {
    BEGIN(in, "fmi2SetInteger", kind, "vr %u = %d", vr, x);
    int st = API(in)->SetInteger(in->c, &vr, 1, &x);
    call_end(st);
    return verdict(in, st, kind, A_SET, KEEP);
}

static int o_dostep(Seq *s, Inst *in, double t, double h, double *tl) { return step2(s, in, t, h, fmi2False, "a scenario's step", tl); }

static int o_terminate(Seq *s, Inst *in) {
    BEGIN(in, "fmi2Terminate", C_VALID, "c");
    int st = API(in)->Terminate(in->c);
    call_end(st);
    return verdict(in, st, C_VALID, A_TERMINATE, S_TERMINATED);
}

static int o_reset(Seq *s, Inst *in) {
    State before = in->st;
    BEGIN(in, "fmi2Reset", C_VALID, "c");
    int st = API(in)->Reset(in->c);
    call_end(st);
    int ok = verdict(in, st, C_VALID, A_RESET, S_INSTANTIATED);
    if (!ok) anomaly("reset-failed", "fmi2Reset returned %d in %s: the instance cannot be made fresh", st, state_name(before));
    Mirror fresh = mirror_fresh();
    if (ok) mirror_apply(in, &fresh);
    return ok;
}

static void *o_get_state(Seq *s, Inst *in) {
    fmi2FMUstate p = NULL;
    BEGIN(in, "fmi2GetFMUstate", C_VALID, "a new state");
    int st = API(in)->GetFMUstate(in->c, &p);
    call_end(st);
    return verdict(in, st, C_VALID, A_STATE, KEEP) ? p : NULL;
}

static int o_set_state(Seq *s, Inst *in, void *p, CallKind kind) {
    BEGIN(in, "fmi2SetFMUstate", kind, "%p", p);
    int st = API(in)->SetFMUstate(in->c, p);
    call_end(st);
    return verdict(in, st, kind, A_STATE, KEEP);
}

static size_t o_serialize(Seq *s, Inst *in, void *p, unsigned char **buf) {
    size_t size = 0;
    BEGIN(in, "fmi2SerializedFMUstateSize", C_VALID, "%p", p);
    int st = API(in)->SerializedFMUstateSize(in->c, p, &size);
    call_end(st);
    if (!verdict(in, st, C_VALID, A_STATE, KEEP) || size == 0) return 0;
    *buf = malloc(size);
    BEGIN(in, "fmi2SerializeFMUstate", C_VALID, "size=%zu", size);
    st = API(in)->SerializeFMUstate(in->c, p, (fmi2Byte *)*buf, size);
    call_end(st);
    if (verdict(in, st, C_VALID, A_STATE, KEEP)) return size;
    free(*buf);
    return 0;
}

static void *o_deserialize(Seq *s, Inst *in, const unsigned char *buf, size_t size, CallKind kind) {
    fmi2FMUstate p = NULL;
    BEGIN(in, "fmi2DeSerializeFMUstate", kind, "size=%zu", size);
    int st = API(in)->DeSerializeFMUstate(in->c, (const fmi2Byte *)buf, size, &p);
    call_end(st);
    return verdict(in, st, kind, A_STATE, KEEP) ? p : NULL;
}

static void o_free_state(Seq *s, Inst *in, void *p) {
    fmi2FMUstate q = p;
    BEGIN(in, "fmi2FreeFMUstate", C_VALID, "%p", p);
    int st = API(in)->FreeFMUstate(in->c, &q);
    call_end(st);
    verdict(in, st, C_VALID, A_STATE, KEEP);
}

static void o_foreign(Seq *s, Inst *in, void *c, void *state) {
    Fmi2Api *api = API(in);
    unsigned vr = in->m->vars[0].vr;
    double x = 0, t = 0;
    size_t size = 0;
    fmi2FMUstate fs = NULL;
    static const char *fns[] = {"fmi2DoStep", "fmi2GetReal", "fmi2SetReal", "fmi2GetRealStatus", "fmi2GetFMUstate", "fmi2SetDebugLogging",
                                "fmi2Terminate", "fmi2SetFMUstate (own instance, foreign state)", "fmi2SerializedFMUstateSize (foreign state)",
                                "fmi2FreeFMUstate (foreign state)", "fmi2Reset"};
    for (int which = 0; which < 11; which++) {
        int st;
        call_begin(fns[which], idx_of(s, in), in->m->name, 2, in->st, C_INVALID, "%s", which >= 7 && which <= 9 ? "another model's FMU state" : "another model's instance");
        switch (which) {
        case 0: st = api->DoStep(c, 0.0, in->m->step, fmi2False); break;
        case 1: st = api->GetReal(c, &vr, 1, &x); break;
        case 2: st = api->SetReal(c, &vr, 1, &x); break;
        case 3: st = api->GetRealStatus(c, fmi2LastSuccessfulTime, &t); break;
        case 4: st = api->GetFMUstate(c, &fs); break;
        case 5: st = api->SetDebugLogging(c, fmi2True, 0, NULL); break;
        case 6: st = api->Terminate(c); break;
        case 7: st = state ? api->SetFMUstate(in->c, state) : fmi2Error; break;
        case 8: st = state ? api->SerializedFMUstateSize(in->c, state, &size) : fmi2Error; break;
        case 9: fs = state; st = state ? api->FreeFMUstate(in->c, &fs) : fmi2Error; break;
        default: st = api->Reset(c); break;
        }
        call_end(st);
        if (st == fmi2OK || st == fmi2Warning) anomaly("accepted-foreign", "%s returned OK", fns[which]);
    }
}

const Ops fmi2_ops = {o_instantiate, default_init, o_set_real, o_set_int, get_reals, o_dostep, o_terminate, o_reset,
                      o_get_state, o_set_state, o_serialize, o_deserialize, o_free_state, fmi2_free, o_foreign, init_at};
