/* The FMI 3.0 Co-Simulation driver: the common and co-simulation functions of
 * fmi3FunctionTypes.h, the co-simulation state machine (FMI 3.0 section 4.2; these FMUs have
 * no Event Mode, clocks or structural parameters), and the invariants that need FMI 3.0 types. */
#define _GNU_SOURCE
#include "fuzz_common.h"

#include <dlfcn.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

#define FMI3_FUNCS(X)                                                                                                          \
    X(GetVersion) X(SetDebugLogging) X(InstantiateModelExchange) X(InstantiateCoSimulation) X(InstantiateScheduledExecution)     \
    X(FreeInstance) X(EnterInitializationMode) X(ExitInitializationMode) X(EnterEventMode) X(Terminate) X(Reset)               \
    X(GetFloat32) X(GetFloat64) X(GetInt8) X(GetUInt8) X(GetInt16) X(GetUInt16) X(GetInt32) X(GetUInt32) X(GetInt64)            \
    X(GetUInt64) X(GetBoolean) X(GetString) X(GetBinary) X(GetClock) X(SetFloat32) X(SetFloat64) X(SetInt8) X(SetUInt8)        \
    X(SetInt16) X(SetUInt16) X(SetInt32) X(SetUInt32) X(SetInt64) X(SetUInt64) X(SetBoolean) X(SetString) X(SetBinary)          \
    X(SetClock) X(GetNumberOfVariableDependencies) X(GetVariableDependencies) X(GetFMUState) X(SetFMUState) X(FreeFMUState)     \
    X(SerializedFMUStateSize) X(SerializeFMUState) X(DeserializeFMUState) X(GetDirectionalDerivative)                          \
    X(GetAdjointDerivative) X(EnterConfigurationMode) X(ExitConfigurationMode) X(GetIntervalDecimal) X(GetIntervalFraction)     \
    X(GetShiftDecimal) X(GetShiftFraction) X(SetIntervalDecimal) X(SetIntervalFraction) X(SetShiftDecimal)                     \
    X(SetShiftFraction) X(EvaluateDiscreteStates) X(UpdateDiscreteStates) X(EnterStepMode) X(GetOutputDerivatives) X(DoStep)

typedef struct Fmi3Api {
#define FIELD(n) fmi3##n##TYPE *n;
    FMI3_FUNCS(FIELD)
#undef FIELD
} Fmi3Api;

#define API(in) ((Fmi3Api *)(in)->m->api)

int fmi3_load(Model *m) {
    m->dl = dlopen(m->path, RTLD_NOW | RTLD_LOCAL);
    if (!m->dl) {
        fprintf(stderr, "fuzz: dlopen %s: %s\n", m->path, dlerror());
        return -1;
    }
    Fmi3Api *api = calloc(1, sizeof *api);
#define LOAD(n)                                                                                                                \
    if (!(api->n = (fmi3##n##TYPE *)dlsym(m->dl, "fmi3" #n))) {                                                                \
        fprintf(stderr, "fuzz: %s does not export fmi3" #n "\n", m->path);                                                     \
        return -1;                                                                                                             \
    }
    FMI3_FUNCS(LOAD)
#undef LOAD
    m->api = api;
    return 0;
}

/* ---- the log callback ---- */

static Inst *g_instantiating;

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    g_stats.logs++;
    Inst *in = env;
    int known = in == g_instantiating;
    for (int i = 0; g_seq && i < g_seq->ninst && !known; i++) known = in == &g_seq->inst[i];
    if (!known) {
        anomaly("log-bad-environment", "logMessage called with instanceEnvironment %p, which is no instance's", env);
        return;
    }
    in->logs++;
    const char *why;
    if (!check_string(category, 4096, &why)) anomaly("log-bad-string", "category is %s", why);
    else {
        int declared = 0;
        for (int i = 0; i < in->m->ncats && !declared; i++) declared = strcmp(category, in->m->cats[i]) == 0;
        if (!declared) anomaly("log-undeclared-category", "category \"%.60s\" is not among the model's LogCategories", category);
    }
    if ((unsigned)status > fmi3Fatal) anomaly("log-bad-status", "status %d", (int)status);
    if (!check_string(message, 1 << 20, &why)) anomaly("log-bad-string", "message is %s", why);
    else if (check_string(category, 4096, &why) && in != g_instantiating) log_seen(in, (int)status, category, message);
    if (g_opt.verbose) printf("    log [%s] %s: %.300s\n", category ? category : "?", in->name, message ? message : "?");
}

/* ---- admissible calls ---- */

#define A_DBG (M_ANY_LIVE)
#define A_ENTER (M(S_INSTANTIATED))
#define A_EXIT (M(S_INIT))
#define A_TERMINATE (M(S_STEP))
#define A_RESET (M_ANY_LIVE)
/* FMI 3.0 after fmi3Error: "it is possible to restore a previously retrieved FMU state by
 * calling fmi3SetFMUState. Otherwise fmi3FreeInstance or fmi3Reset must be called": no gets. */
#define A_GET (M(S_INIT) | M(S_STEP) | M(S_TERMINATED))
#define A_SET (M(S_INSTANTIATED) | M(S_INIT) | M(S_STEP))
#define A_STATE (M_ANY_LIVE)
#define A_DEPS (M(S_INIT) | M(S_STEP) | M(S_TERMINATED) | M(S_ERROR))
#define A_DOSTEP (M(S_STEP))
#define A_NONE 0u /* Event Mode, clocks, configuration: none of these FMUs has them */

/* Is the call admitted in every state the instance may be in? */
static int adm_all(const Inst *in, unsigned mask) { return (in->maybe & mask) == in->maybe; }

static int settable3(const Var *v, State st) {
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
        if (v->type == t && (!settable || settable3(v, st))) idx[n++] = i;
    }
    return n ? &m->vars[idx[rng_below(&s->rng, (uint32_t)n)]] : NULL;
}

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

#define BEGIN(in, fn, kind, ...) call_begin(fn, idx_of(s, in), (in)->m->name, 3, (in)->st, kind, __VA_ARGS__)

/* VR 0 read with OK is the FMU's time: its clock's, exactly. */
static void check_time(const Inst *in, const unsigned *vrs, const double *values, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (vrs[i] == 0 && in->t_known && in->st != S_UNKNOWN && values[i] != inst_now(in)) {
            anomaly("time-mismatch", "the time variable (VR 0) is %.17g; the FMU's clock is at %.17g", values[i], inst_now(in));
            return;
        }
}

static int get_reals(Seq *s, Inst *in, const unsigned *vrs, size_t n, double *out, CallKind kind) {
    BEGIN(in, "fmi3GetFloat64", kind, "nvr=%zu, vr[0]=%u", n, n ? vrs[0] : 0);
    int st = API(in)->GetFloat64(in->c, vrs, n, out, n);
    call_end(st);
    int ok = verdict(in, st, kind, A_GET, KEEP);
    if (ok) check_finite(in, vrs, out, n);
    if (ok) check_time(in, vrs, out, n);
    return ok;
}

/* fmi3GetFloat64 of VR 0, the FMU's time. */
static int get_time(Seq *s, Inst *in, double *t) {
    unsigned vr = 0;
    BEGIN(in, "fmi3GetFloat64", C_VALID, "nvr=1, vr[0]=0 (time)");
    int st = API(in)->GetFloat64(in->c, &vr, 1, t, 1);
    call_end(st);
    int ok = verdict(in, st, C_VALID, A_GET, KEEP);
    if (ok && !isfinite(*t)) anomaly("nonfinite-ok", "time = %g with OK", *t);
    else if (ok) check_time(in, &vr, t, 1);
    return ok;
}

/* ---- instantiate, free ---- */

static fmi3Instance instantiate_raw(Inst *in, const char *name, const char *token, int event_mode, int early, fmi3LogMessageCallback log) {
    g_instantiating = in;
    fmi3Instance c = ((Fmi3Api *)in->m->api)->InstantiateCoSimulation(name, token, "file:///nonexistent/resources/", fmi3False, fmi3False,
                                                                      event_mode, early, NULL, 0, in, log, NULL);
    g_instantiating = NULL;
    return c;
}

int fmi3_instantiate(Seq *s, Inst *in) {
    int slot = idx_of(s, in);
    Model *m = in->m;
    snprintf(in->name, sizeof in->name, "%s#%d", m->name, slot);
    in->fmi = 3;
    become(in, S_NONE);
    in->error_call = -1;
    Fmi3Api *api = m->api;
    if (rng_chance(&s->rng, 0.15)) {
        char token[128];
        const char *tk = token, *name = in->name, *what;
        int event_mode = 0, other = 0;
        snprintf(token, sizeof token, "%s", m->token);
        switch (rng_below(&s->rng, 6)) {
        case 0: token[1 + rng_below(&s->rng, (uint32_t)strlen(token) - 2)] ^= 1; what = "a token off by one bit"; break;
        case 1: tk = NULL; what = "instantiationToken NULL"; break;
        case 2: name = NULL; what = "instanceName NULL"; break;
        case 3: event_mode = 1; what = "eventModeUsed (the FMU has no Event Mode)"; break;
        case 4: other = 1; what = "fmi3InstantiateModelExchange (co-simulation only)"; break;
        default: other = 2; what = "fmi3InstantiateScheduledExecution (co-simulation only)"; break;
        }
        call_begin(other == 1 ? "fmi3InstantiateModelExchange" : other == 2 ? "fmi3InstantiateScheduledExecution" : "fmi3InstantiateCoSimulation",
                   slot, m->name, 3, S_NONE, C_INVALID, "%s", what);
        fmi3Instance c;
        g_instantiating = in;
        if (other == 1) c = api->InstantiateModelExchange(name, tk, NULL, fmi3False, fmi3False, in, logger3);
        else if (other == 2) c = api->InstantiateScheduledExecution(name, tk, NULL, fmi3False, fmi3False, in, logger3, NULL, NULL, NULL);
        else c = instantiate_raw(in, name, tk, event_mode, 0, logger3);
        g_instantiating = NULL;
        call_end(c ? -3 : -2);
        if (c) {
            anomaly("accepted-invalid", "returned an instance for %s", what);
            api->FreeInstance(c);
        }
    }
    int nolog = rng_chance(&s->rng, 0.1), early = rng_chance(&s->rng, 0.1);
    call_begin("fmi3InstantiateCoSimulation", slot, m->name, 3, S_NONE, C_VALID, "\"%s\", token, %s%s", in->name, nolog ? "logMessage NULL" : "logMessage",
               early ? ", earlyReturnAllowed" : "");
    in->c = instantiate_raw(in, in->name, m->token, 0, early, nolog ? NULL : logger3);
    call_end(in->c ? -3 : -2);
    if (!in->c) {
        anomaly("instantiate-failed", "fmi3InstantiateCoSimulation with the model's token returned NULL");
        return 0;
    }
    in->live = 1;
    Mirror fresh = mirror_fresh();
    mirror_apply(in, &fresh);
    in->log_filter = LOG_STATUS; /* loggingOn = false; status: whatever it says (src/fmu/log.rs) */
    in->after_reset = 1;
    return 1;
}

static void free_states_of(Seq *s, int i) {
    Inst *in = &s->inst[i];
    for (int k = 0; k < s->nfs; k++) {
        FState *f = &s->fs[k];
        if (f->inst != i || !f->p || f->m != in->m || in->st == S_FATAL) continue;
        BEGIN(in, "fmi3FreeFMUState", C_VALID, "own state %d", k);
        fmi3FMUState p = f->p;
        int st = API(in)->FreeFMUState(in->c, &p);
        call_end(st);
        if (verdict(in, st, C_VALID, A_STATE, KEEP)) {
            if (p) anomaly("state-not-freed", "fmi3FreeFMUState returned OK and left the pointer non-NULL");
            f->freed = f->p;
            f->p = NULL;
        }
    }
}

void fmi3_free(Seq *s, int i) {
    Inst *in = &s->inst[i];
    if (!in->live) return;
    free_states_of(s, i);
    BEGIN(in, "fmi3FreeInstance", C_VALID, "instance");
    API(in)->FreeInstance(in->c);
    call_end(-1);
    in->live = 0;
    become(in, S_NONE);
    in->c = NULL;
}

/* ---- the fresh-instance check and the probe ---- */

/* An initialisation: enter at start without stop time, exit. */
static int init_at(Seq *s, Inst *in, double start) {
    BEGIN(in, "fmi3EnterInitializationMode", C_VALID, "tol undefined, start %.17g, stop undefined", start);
    int st = API(in)->EnterInitializationMode(in->c, fmi3False, 0.0, start, fmi3False, 0.0);
    call_end(st);
    if (!verdict(in, st, C_VALID, A_ENTER, S_INIT)) return 0;
    in->start = start;
    in->stop = INFINITY;
    in->clk = clock_at(start);
    in->t_known = 1;
    BEGIN(in, "fmi3ExitInitializationMode", C_VALID, "instance");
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
            anomaly("reset-not-fresh", "after fmi3Reset and the default initialisation, value reference %u = %s; a new instance has %s", vrs[k],
                    fmt_double(got[k], a), fmt_double(m->fresh[k], b));
            return;
        }
}

void fmi3_fresh(Model *m) {
    static Seq one;
    Seq *saved = g_seq;
    memset(&one, 0, sizeof one);
    g_seq = &one;
    one.ninst = 1;
    Inst *in = &one.inst[0];
    in->m = m;
    in->fmi = 3;
    unsigned vrs[512];
    int n = nreals(m, vrs, 0);
    m->fresh = calloc((size_t)n, sizeof(double));
    snprintf(in->name, sizeof in->name, "%s#fresh", m->name);
    in->c = instantiate_raw(in, in->name, m->token, 0, 0, logger3);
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
 * valid in every state the instance may be in; the error state has none to make). */
static void probe(Seq *s, Inst *in) {
    in->probe = 0;
    int ok = 1;
    static const unsigned mask[] = {[S_INSTANTIATED] = A_SET, [S_INIT] = A_GET, [S_STEP] = A_GET, [S_TERMINATED] = A_GET};
    if (in->st > S_TERMINATED || !mask[in->st] || !adm_all(in, mask[in->st])) return;
    unsigned vrs[512];
    double vals[512];
    switch (in->st) {
    case S_INSTANTIATED: {
        const Var *v = pick_var(s, in->m, T_REAL, 1, in->st);
        if (!v || !v->has_start) return;
        double x = v->start;
        BEGIN(in, "fmi3SetFloat64", C_VALID, "probe: %s = its start %g", v->name, x);
        int st = API(in)->SetFloat64(in->c, &v->vr, 1, &x, 1);
        call_end(st);
        ok = verdict(in, st, C_VALID, A_SET, KEEP);
        break;
    }
    case S_INIT:
    case S_STEP:
    case S_TERMINATED: {
        int n = nreals(in->m, vrs, 1);
        ok = get_reals(s, in, vrs, (size_t)n, vals, C_VALID);
        break;
    }
    default: return;
    }
    if (!ok && in->probe_trusted) anomaly("unusable-after-refusal", "a valid call failed after the refused call %s", in->refused);
}

/* ---- the actions ---- */

static void a_version(Seq *s, Inst *in) {
    BEGIN(in, "fmi3GetVersion", C_VALID, "%s", "-");
    const char *p = API(in)->GetVersion();
    call_end(-1);
    const char *why;
    if (!check_string(p, 256, &why)) anomaly("bad-string", "fmi3GetVersion returned a string that is %s", why);
    else if (strncmp(p, "3.", 2) != 0) anomaly("bad-string", "fmi3GetVersion returned \"%.40s\"", p);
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
    BEGIN(in, "fmi3SetDebugLogging", kind, "loggingOn=%d, n=%zu: %s", on, n, what);
    int st = API(in)->SetDebugLogging(in->c, on, n, arg);
    call_end(st);
    if (verdict(in, st, kind, A_DBG, KEEP) && kind != C_INVALID) log_apply(&in->log_filter, on, (const char *const *)cats, n);
}

static void a_enter(Seq *s, Inst *in) {
    double start = 0, stop = 0, tol = 1e-6;
    int stop_defined = 0, tol_defined = (int)rng_below(&s->rng, 2);
    CallKind kind = C_VALID;
    switch (rng_below(&s->rng, 10)) {
    case 0: case 1: case 2: case 3: break;
    case 4: stop_defined = 1; stop = in->m->stop; break;
    case 5:
        start = real_valid(&s->rng, &(Var){.has_start = 1, .start = 10.0});
        if ((g_opt.avoid & AVOID_HUGE_TIME) && fabs(start) > 1e6) start = 1e6 * rng_unit(&s->rng);
        stop = start + 1.0 + rng_unit(&s->rng) * 50;
        stop_defined = isfinite(stop) && rng_below(&s->rng, 2);
        break;
    case 6: start = NAN; kind = C_INVALID; break;
    case 7: stop_defined = 1; stop = -1.0; kind = C_INVALID; break;
    case 8: tol_defined = 1; tol = rng_chance(&s->rng, 0.5) ? -1.0 : NAN; kind = C_UNSURE; break;
    default: start = rng_chance(&s->rng, 0.5) ? INFINITY : -INFINITY; kind = C_INVALID; break;
    }
    if (kind == C_VALID && stop_defined && stop < start) kind = C_INVALID;
    if (kind == C_VALID && stop_defined && stop == start) kind = C_UNSURE;
    BEGIN(in, "fmi3EnterInitializationMode", kind, "tolDefined=%d, tol=%g, start=%.17g, stopDefined=%d, stop=%.17g", tol_defined, tol, start,
          stop_defined, stop);
    int st = API(in)->EnterInitializationMode(in->c, tol_defined, tol, start, stop_defined, stop);
    call_end(st);
    if (verdict(in, st, kind, A_ENTER, S_INIT)) {
        /* the experiment and the clock start there (an invalid one taken: not known) */
        in->start = start;
        in->stop = stop_defined ? stop : INFINITY;
        in->clk = clock_at(start);
        in->t_known = kind != C_INVALID;
    }
}

static void a_exit(Seq *s, Inst *in) {
    BEGIN(in, "fmi3ExitInitializationMode", C_VALID, "instance");
    int st = API(in)->ExitInitializationMode(in->c);
    call_end(st);
    if (verdict(in, st, C_VALID, A_EXIT, S_STEP)) in->clk = clock_at(in->start); /* a refusal: still in Initialization Mode */
}

static void a_terminate(Seq *s, Inst *in) {
    BEGIN(in, "fmi3Terminate", C_VALID, "instance");
    int st = API(in)->Terminate(in->c);
    call_end(st);
    verdict(in, st, C_VALID, A_TERMINATE, S_TERMINATED);
}

static void a_reset(Seq *s, Inst *in) {
    State before = in->st;
    BEGIN(in, "fmi3Reset", C_VALID, "instance");
    int st = API(in)->Reset(in->c);
    call_end(st);
    int allowed = (in->maybe & A_RESET) != 0;
    if (verdict(in, st, C_VALID, A_RESET, S_INSTANTIATED)) {
        in->after_reset = 1;
        Mirror fresh = mirror_fresh();
        mirror_apply(in, &fresh);
    } else if (allowed || before == S_UNKNOWN) {
        anomaly("reset-failed", "fmi3Reset returned %d in %s: the instance cannot be made fresh", st, state_name(before));
    }
}

/* The 14 types of fmi3Get/SetXXX; these models use Float64, Int32 and Boolean. */
static const char *getnames[] = {"fmi3GetFloat32", "fmi3GetFloat64", "fmi3GetInt8", "fmi3GetUInt8", "fmi3GetInt16", "fmi3GetUInt16", "fmi3GetInt32",
                                 "fmi3GetUInt32", "fmi3GetInt64", "fmi3GetUInt64", "fmi3GetBoolean", "fmi3GetString", "fmi3GetBinary", "fmi3GetClock"};
static const char *setnames[] = {"fmi3SetFloat32", "fmi3SetFloat64", "fmi3SetInt8", "fmi3SetUInt8", "fmi3SetInt16", "fmi3SetUInt16", "fmi3SetInt32",
                                 "fmi3SetUInt32", "fmi3SetInt64", "fmi3SetUInt64", "fmi3SetBoolean", "fmi3SetString", "fmi3SetBinary", "fmi3SetClock"};
static VarType model_type(int ty) { return ty == 1 ? T_REAL : ty == 6 ? T_INT : ty == 10 ? T_BOOL : T_OTHER; }
static int pick_type(Seq *s) {
    uint32_t r = rng_below(&s->rng, 20);
    return r < 10 ? 1 : r < 13 ? 6 : r < 15 ? 10 : (int)rng_below(&s->rng, 14);
}

static int get_any(Inst *in, int ty, const unsigned *vr, size_t n, void *v, size_t nv, size_t *sizes) {
    Fmi3Api *a = API(in);
    void *c = in->c;
    switch (ty) {
    case 0: return a->GetFloat32(c, vr, n, v, nv);
    case 1: return a->GetFloat64(c, vr, n, v, nv);
    case 2: return a->GetInt8(c, vr, n, v, nv);
    case 3: return a->GetUInt8(c, vr, n, v, nv);
    case 4: return a->GetInt16(c, vr, n, v, nv);
    case 5: return a->GetUInt16(c, vr, n, v, nv);
    case 6: return a->GetInt32(c, vr, n, v, nv);
    case 7: return a->GetUInt32(c, vr, n, v, nv);
    case 8: return a->GetInt64(c, vr, n, v, nv);
    case 9: return a->GetUInt64(c, vr, n, v, nv);
    case 10: return a->GetBoolean(c, vr, n, v, nv);
    case 11: return a->GetString(c, vr, n, v, nv);
    case 12: return a->GetBinary(c, vr, n, sizes, v, nv);
    default: return a->GetClock(c, vr, n, v);
    }
}

static int set_any(Inst *in, int ty, const unsigned *vr, size_t n, const void *v, size_t nv, const size_t *sizes) {
    Fmi3Api *a = API(in);
    void *c = in->c;
    switch (ty) {
    case 0: return a->SetFloat32(c, vr, n, v, nv);
    case 1: return a->SetFloat64(c, vr, n, v, nv);
    case 2: return a->SetInt8(c, vr, n, v, nv);
    case 3: return a->SetUInt8(c, vr, n, v, nv);
    case 4: return a->SetInt16(c, vr, n, v, nv);
    case 5: return a->SetUInt16(c, vr, n, v, nv);
    case 6: return a->SetInt32(c, vr, n, v, nv);
    case 7: return a->SetUInt32(c, vr, n, v, nv);
    case 8: return a->SetInt64(c, vr, n, v, nv);
    case 9: return a->SetUInt64(c, vr, n, v, nv);
    case 10: return a->SetBoolean(c, vr, n, v, nv);
    case 11: return a->SetString(c, vr, n, v, nv);
    case 12: return a->SetBinary(c, vr, n, sizes, v, nv);
    default: return a->SetClock(c, vr, n, v);
    }
}

static void a_get(Seq *s, Inst *in) {
    int ty = pick_type(s);
    VarType t = model_type(ty);
    unsigned vrs[8];
    union { double r[8]; int32_t i[8]; uint64_t u[8]; const char *str[8]; } val;
    size_t sizes[8];
    size_t n = 1 + rng_below(&s->rng, 8), nv;
    CallKind kind = C_VALID;
    const char *what = "valid references";
    for (size_t k = 0; k < n; k++) {
        const Var *v = t == T_OTHER ? NULL : pick_var(s, in->m, t, 0, in->st);
        if (!v) { kind = C_INVALID; what = "no variable has this type"; vrs[k] = bad_vr(s, in->m, t); continue; }
        vrs[k] = v->vr;
    }
    void *values = &val;
    const unsigned *vr_arg = vrs;
    switch (rng_below(&s->rng, 9)) {
    case 0: vrs[rng_below(&s->rng, (uint32_t)n)] = bad_vr(s, in->m, t); kind = C_INVALID; what = "an unknown or wrong-type reference"; break;
    case 1: n = 0; values = NULL; vr_arg = NULL; kind = t == T_OTHER ? C_UNSURE : C_VALID; what = "nvr 0, NULL arrays"; break;
    case 2: values = NULL; kind = C_INVALID; what = "values NULL"; break;
    case 3: vr_arg = NULL; kind = C_INVALID; what = "valueReferences NULL"; break;
    case 4: nv = n + 1; kind = C_INVALID; what = "nValues = nValueReferences + 1"; goto call;
    default: break;
    }
    nv = n;
call:
    BEGIN(in, getnames[ty], kind, "nvr=%zu, vr[0]=%u: %s", n, n ? vrs[0] : 0, what);
    int st = get_any(in, ty, vr_arg, n, values, nv, sizes);
    call_end(st);
    if (verdict(in, st, kind, A_GET, KEEP) && values && ty == 1) {
        check_finite(in, vrs, val.r, n);
        check_time(in, vrs, val.r, n);
    }
}

static void a_set(Seq *s, Inst *in) {
    int ty = pick_type(s);
    VarType t = model_type(ty);
    unsigned vrs[6];
    double r[6];
    int32_t iv[6];
    unsigned char bv[6];
    uint64_t other[6] = {0};
    size_t n = 1 + (rng_chance(&s->rng, 0.7) ? 0 : rng_below(&s->rng, 6)), nv;
    CallKind kind = C_VALID;
    char what[400] = "valid";
    const Var *bvar = NULL;
    size_t bad = 0;
    for (size_t k = 0; k < n; k++) {
        const Var *v = t == T_OTHER ? NULL : pick_var(s, in->m, t, 1, in->st);
        if (!v && t != T_OTHER) v = pick_var(s, in->m, t, 0, in->st), kind = C_INVALID, snprintf(what, sizeof what, "a variable not settable in this state");
        if (!v) { vrs[k] = bad_vr(s, in->m, t); kind = C_INVALID; snprintf(what, sizeof what, "no variable has this type"); r[k] = 0; iv[k] = 0; bv[k] = 0; continue; }
        vrs[k] = v->vr;
        r[k] = real_valid(&s->rng, v);
        iv[k] = int_valid(&s->rng, v);
        bv[k] = (unsigned char)rng_below(&s->rng, 2);
        if (!bvar || rng_chance(&s->rng, 0.5)) bvar = v, bad = k;
    }
    const void *values = ty == 1 ? (void *)r : ty == 6 ? (void *)iv : ty == 10 ? (void *)bv : (void *)other;
    const char *strs[6] = {"a", "b", "c", "d", "e", "f"};
    if (ty == 11) values = strs;
    size_t sizes[6] = {1, 1, 1, 1, 1, 1};
    const unsigned *vr_arg = vrs;
    nv = n;
    switch (rng_below(&s->rng, 12)) {
    case 0:
        if (bvar && ty == 1) { real_invalid(&s->rng, bvar, &r[bad]); kind = C_INVALID; snprintf(what, sizeof what, "%s = %g", bvar->name, r[bad]); }
        else if (bvar && ty == 6 && int_invalid(&s->rng, bvar, &iv[bad])) { kind = C_INVALID; snprintf(what, sizeof what, "%s = %d beyond its bounds", bvar->name, iv[bad]); }
        break;
    case 1: {
        const Var *v = t == T_OTHER ? NULL : pick_var(s, in->m, t, 0, in->st);
        if (v && !settable3(v, in->st)) { vrs[bad] = v->vr; kind = C_INVALID; snprintf(what, sizeof what, "%s (%c/%c) not settable in this state", v->name, v->causality, v->variability); }
        break;
    }
    case 2: vrs[bad] = bad_vr(s, in->m, t); kind = C_INVALID; snprintf(what, sizeof what, "an unknown or wrong-type reference"); break;
    case 3: n = 0; nv = 0; values = NULL; vr_arg = NULL; snprintf(what, sizeof what, "nvr 0, NULL arrays"); kind = t == T_OTHER ? C_UNSURE : C_VALID; break;
    case 4: values = NULL; kind = C_INVALID; snprintf(what, sizeof what, "values NULL"); break;
    case 5: if (ty == 10 && kind == C_VALID) { bv[bad] = 2; kind = C_UNSURE; snprintf(what, sizeof what, "a Boolean byte of 2"); } break;
    case 6: nv = n + 1; kind = C_INVALID; snprintf(what, sizeof what, "nValues = nValueReferences + 1"); break;
    default: break;
    }
    if (kind == C_VALID && n && ty == 1 && bvar) describe_values(what, sizeof what, in->m, vrs, n, r, NULL);
    if (kind == C_VALID && n && ty == 6 && bvar) describe_values(what, sizeof what, in->m, vrs, n, NULL, iv);
    BEGIN(in, setnames[ty], kind, "nvr=%zu: %s", n, what);
    int st = set_any(in, ty, vr_arg, n, values, nv, sizes);
    call_end(st);
    if (verdict(in, st, kind, A_SET, KEEP) && n) in->after_reset = 0;
}

static int outputs_equal_any(const double *a, const double *b, int n) { return memcmp(a, b, (size_t)n * sizeof(double)) == 0; }

static double h0_or(const Inst *in) { return in->m->step > 0 ? in->m->step : 0.01; }

static double pick_h(Seq *s, const Inst *in, CallKind *kind) {
    double h0 = h0_or(in);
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
    BEGIN(src, "fmi3GetFloat64", C_VALID, "nvr=%d, vr[0]=%u: the internal step, for the step's verdict", n, vrs[0]);
    int st = API(src)->GetFloat64(src->c, vrs, (size_t)n, vals, (size_t)n);
    call_end(st);
    if (verdict(src, st, C_VALID, A_GET, KEEP)) return internal_step(in->m, n, vals);
    in->probe = 0; /* the step comes next */
    return NAN;
}

/* fmi3DoStep(t, h), judged. An Error is a refusal (nothing changed) when the step's rules
 * refuse it, a failure of the model (the error state) when they do not; where they cannot tell
 * (and the FMU sent no message that does), the instance may be in either. An OK step moves the
 * mirrored clock: lastSuccessfulTime and the time variable (VR 0) must be that clock's time
 * exactly, and no event or early return is claimed. After a Discard the instance is still in
 * Step Mode, at lastSuccessfulTime, where the next step must start. null_out: one of the
 * out-arguments NULL (1-4). Returns the status; *tl is lastSuccessfulTime (NAN when not
 * told). */
static int step3(Seq *s, Inst *in, double t, double h, int nsp, int null_out, const char *what, double *tl) {
    const char *why;
    Refusal r = step_refusal(in, t, h, NAN, &why);
    if (r == R_MAYBE && in->t_known) r = step_refusal(in, t, h, read_dt(s, in, h), &why);
    if (null_out) r = R_YES, why = "an out-argument is NULL";
    CallKind kind = r == R_YES ? C_INVALID : r == R_MAYBE ? C_UNSURE : C_VALID;
    double now = inst_now(in);
    int t_known = in->t_known;
    unsigned before = in->maybe;
    int admitted = (before & A_DOSTEP) != 0, unknown = in->st == S_UNKNOWN;
    fmi3Boolean event = 0, terminate = 0, early = 0;
    double last = NAN;
    BEGIN(in, "fmi3DoStep", kind, "t=%.17g, h=%.17g, noSetFMUStatePriorToCurrentPoint=%d: %s%s%s", t, h, nsp, what, r == R_YES ? "; refused: " : "",
          r == R_YES ? why : "");
    int st = API(in)->DoStep(in->c, t, h, nsp, null_out == 1 ? NULL : &event, null_out == 2 ? NULL : &terminate, null_out == 3 ? NULL : &early,
                             null_out == 4 ? NULL : &last);
    call_end(st);
    *tl = NAN;
    int ok = verdict(in, st, kind, A_DOSTEP, KEEP);
    if (unknown) {
        in->t_known = 0;
        *tl = last;
        return st;
    }
    if (ok) {
        clock_advance(&in->clk, h);
        *tl = last;
        double tv;
        if (t_known && last != inst_now(in))
            anomaly("time-mismatch", "after an OK fmi3DoStep(%.17g, %.17g) from the FMU's time %.17g, lastSuccessfulTime = %.17g; its clock is at %.17g", t, h, now,
                    last, inst_now(in));
        else if (t_known && !(inst_now(in) > now))
            anomaly("time-mismatch", "after an OK fmi3DoStep(%.17g, %.17g) the FMU's time is %.17g, not later than %.17g", t, h, inst_now(in), now);
        if (event || early) anomaly("bad-dostep-flags", "fmi3DoStep returned OK with eventHandlingNeeded=%d, earlyReturn=%d (no Event Mode, no early return asked)", event, early);
        get_time(s, in, &tv); /* checked against the clock (check_time) */
    } else if (st == fmi3Discard && admitted) {
        /* the step ran and stopped at lastSuccessfulTime: still Step Mode, there */
        in->probe = 0;
        if (r == R_YES) anomaly("accepted-invalid", "returned Discard: the FMU ran a step its rules refuse (%s)", why);
        become(in, S_STEP);
        *tl = last;
        if (t_known && !(last >= now && last <= now + h))
            anomaly("discard-time-mismatch", "lastSuccessfulTime = %.17g after a discarded step from %.17g of %.17g", last, now, h);
        if (isfinite(last)) {
            double tv;
            in->clk = clock_at(last);
            get_time(s, in, &tv); /* the time variable is lastSuccessfulTime (check_time) */
        } else {
            in->t_known = 0;
        }
    } else if (st == fmi3Error && admitted) {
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

/* fmi3DoStep from the FMU's time, or from a point off it, of a valid or invalid size; after
 * it the outputs are read. After a Discard they must belong to lastSuccessfulTime: they cannot
 * be those of the step's start when that time is later. */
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
    int null_out = 0;
    if (rng_chance(&s->rng, 0.03)) null_out = 1 + (int)rng_below(&s->rng, 4), what = "an out-argument NULL";
    unsigned vrs[512];
    double prev[512], out[512], tl;
    int n = nreals(in->m, vrs, 1);
    int have_prev = !null_out && in->maybe == M(S_STEP) && step_refusal(in, t, h, INFINITY, &why) != R_YES && get_reals(s, in, vrs, (size_t)n, prev, C_VALID);
    int t_known = in->t_known;
    int nsp = (int)rng_below(&s->rng, 2);
    int st = step3(s, in, t, h, nsp, null_out, what, &tl);
    if (in->st == S_UNKNOWN) return;
    if (st == fmi3OK && rng_chance(&s->rng, 0.5)) get_reals(s, in, vrs, (size_t)n, out, C_VALID);
    if (st == fmi3Discard && in->st == S_STEP && !isnan(tl)) {
        if (!get_reals(s, in, vrs, (size_t)n, out, C_VALID)) return;
        if (have_prev && t_known && tl != now && outputs_equal_any(prev, out, n))
            anomaly("discard-time-mismatch", "after fmi3Discard the outputs are those of t = %.17g, but lastSuccessfulTime = %.17g", now, tl);
    }
}

/* What these FMUs do not have (Event Mode, clocks, configuration, derivatives, dependencies):
 * every call must be refused, except the dependency queries, which may answer. */
static void a_unsupported(Seq *s, Inst *in) {
    Fmi3Api *a = API(in);
    void *c = in->c;
    unsigned vr[2] = {in->m->vars[1 % in->m->nvars].vr, in->m->vars[in->m->nvars - 1].vr};
    double d[4] = {1, 1, 1, 1};
    uint64_t u[4] = {0};
    int32_t order[2] = {1, 1};
    fmi3IntervalQualifier q[2];
    fmi3Clock clk[2] = {0};
    fmi3Boolean b[6];
    size_t sz[4] = {0}, ndep = 0;
    fmi3ValueReference ind[4];
    fmi3DependencyKind dk[4];
    static const char *fns[] = {"fmi3EnterEventMode", "fmi3EnterStepMode", "fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode",
                                "fmi3GetDirectionalDerivative", "fmi3GetAdjointDerivative", "fmi3GetIntervalDecimal", "fmi3GetIntervalFraction",
                                "fmi3GetShiftDecimal", "fmi3GetShiftFraction", "fmi3SetIntervalDecimal", "fmi3SetIntervalFraction",
                                "fmi3SetShiftDecimal", "fmi3SetShiftFraction", "fmi3EvaluateDiscreteStates", "fmi3UpdateDiscreteStates",
                                "fmi3GetOutputDerivatives", "fmi3GetNumberOfVariableDependencies", "fmi3GetVariableDependencies"};
    int which = (int)rng_below(&s->rng, 19), st;
    CallKind kind = which >= 17 ? C_UNSURE : C_INVALID;
    BEGIN(in, fns[which], kind, "nvr=1 (%s)", which >= 17 ? "dependencies are in ModelStructure" : "not declared");
    switch (which) {
    case 0: st = a->EnterEventMode(c); break;
    case 1: st = a->EnterStepMode(c); break;
    case 2: st = a->EnterConfigurationMode(c); break;
    case 3: st = a->ExitConfigurationMode(c); break;
    case 4: st = a->GetDirectionalDerivative(c, &vr[1], 1, &vr[0], 1, d, 1, d + 2, 1); break;
    case 5: st = a->GetAdjointDerivative(c, &vr[1], 1, &vr[0], 1, d, 1, d + 2, 1); break;
    case 6: st = a->GetIntervalDecimal(c, vr, 1, d, q); break;
    case 7: st = a->GetIntervalFraction(c, vr, 1, u, u + 1, q); break;
    case 8: st = a->GetShiftDecimal(c, vr, 1, d); break;
    case 9: st = a->GetShiftFraction(c, vr, 1, u, u + 1); break;
    case 10: st = a->SetIntervalDecimal(c, vr, 1, d); break;
    case 11: st = a->SetIntervalFraction(c, vr, 1, u, u + 1); break;
    case 12: st = a->SetShiftDecimal(c, vr, 1, d); break;
    case 13: st = a->SetShiftFraction(c, vr, 1, u, u + 1); break;
    case 14: st = a->EvaluateDiscreteStates(c); break;
    case 15: st = a->UpdateDiscreteStates(c, &b[0], &b[1], &b[2], &b[3], &b[4], d); break;
    case 16: st = a->GetOutputDerivatives(c, &vr[1], 1, order, d, 1); break;
    case 17: st = a->GetNumberOfVariableDependencies(c, vr[1], &ndep); break;
    default: st = a->GetVariableDependencies(c, vr[1], sz, ind, sz + 2, dk, 0); break;
    }
    (void)clk;
    call_end(st);
    unsigned mask = which >= 17 ? A_DEPS : A_NONE;
    verdict(in, st, kind, mask, KEEP);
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
    fmi3FMUState p = NULL, *arg = &p;
    CallKind kind = C_VALID;
    const char *what = "a new state";
    uint32_t r = rng_below(&s->rng, 10);
    if (r == 0) arg = NULL, kind = C_INVALID, what = "FMUstate NULL";
    else if (r == 1 && !(g_opt.avoid & AVOID_CROSS_MODEL)) p = foreign_state(s, in), kind = C_INVALID, what = "*FMUstate: another model's state";
    else if (r <= 4 && (k = pick_state(s, in, 1)) >= 0) p = s->fs[k].p, what = "overwrite an own state";
    if (kind == C_VALID && k < 0 && !has_slot(s)) return;
    BEGIN(in, "fmi3GetFMUState", kind, "%s", what);
    Mirror mr = mirror_of(in);
    void *foreign = kind == C_INVALID && arg ? p : NULL;
    int st = API(in)->GetFMUState(in->c, arg);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && kind == C_VALID) {
        if (!p) anomaly("state-null", "fmi3GetFMUState returned OK and no state");
        else remember_state(s, in, k, p, &mr);
    } else if (foreign && (st == 0 || st == 1)) {
        if (p == foreign) anomaly("foreign-state-overwritten", "%s wrote this instance's state over another model's state in place", g_call.fn);
        else remember_state(s, in, -1, p, &mr); /* a new state; the foreign pointer was ignored */
    }
}

static void a_set_state(Seq *s, Inst *in) {
    int k = pick_state(s, in, rng_chance(&s->rng, 0.7));
    void *p = k >= 0 ? s->fs[k].p : NULL;
    /* any state of this model, in any mode but the fatal one (src/fmi3/abi.rs) */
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
    BEGIN(in, "fmi3SetFMUState", kind, "%s", what);
    int st = API(in)->SetFMUState(in->c, p);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && kind != C_INVALID && k >= 0 && p == s->fs[k].p) {
        /* everything comes back: the mode it was taken in, its clock, its experiment */
        mirror_apply(in, &s->fs[k].mr);
        in->after_reset = 0;
    }
}

static void a_free_state(Seq *s, Inst *in) {
    int k = pick_state(s, in, rng_chance(&s->rng, 0.8));
    fmi3FMUState p = k >= 0 ? s->fs[k].p : NULL, *arg = &p;
    CallKind kind = k < 0 || s->fs[k].inst == idx_of(s, in) ? C_VALID : C_UNSURE;
    const char *what = k < 0 ? "*FMUstate NULL (ignored)" : kind == C_VALID ? "an own state" : "a state of another instance of this model";
    uint32_t r = rng_below(&s->rng, 10);
    if (r == 0) arg = NULL, kind = C_INVALID, what = "FMUstate NULL";
    else if (r == 1 && !(g_opt.avoid & AVOID_CROSS_MODEL)) p = foreign_state(s, in), k = -1, kind = C_INVALID, what = "another model's state";
    else if (r == 2 && !(g_opt.avoid & AVOID_DANGLING)) {
        int f = pick_freed(s, in);
        if (f >= 0) p = s->fs[f].freed, k = -1, kind = C_INVALID, what = "a freed state (twice)";
    }
    BEGIN(in, "fmi3FreeFMUState", kind, "%s", what);
    int st = API(in)->FreeFMUState(in->c, arg);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && k >= 0 && arg) {
        if (p) anomaly("state-not-freed", "fmi3FreeFMUState returned OK and left the pointer non-NULL");
        s->fs[k].freed = s->fs[k].p;
        s->fs[k].p = NULL;
    }
}

/* fmi3SerializedFMUStateSize then fmi3SerializeFMUState; a valid serialisation is kept for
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
    BEGIN(in, "fmi3SerializedFMUStateSize", kind, "%s", what);
    int st = API(in)->SerializedFMUStateSize(in->c, p, size_arg);
    call_end(st);
    if (!verdict(in, st, kind, A_STATE, KEEP) || kind != C_VALID) return;
    if (size < 16 || size > (1u << 24)) {
        anomaly("bad-state-size", "fmi3SerializedFMUStateSize = %zu", size);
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
    BEGIN(in, "fmi3SerializeFMUState", kind, "size=%zu (told %zu): %s", n, size, what);
    st = API(in)->SerializeFMUState(in->c, p, (fmi3Byte *)buf_arg, n);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && kind == C_VALID) {
        /* the format (src/fmu/saved.rs) with the state, clock and experiment the state holds */
        check_serialization(in->m, buf, size, &s->fs[k].mr);
        keep_buffer(s, buf, size, in->m, &s->fs[k].mr);
    }
    free(buf);
}

/* fmi3DeserializeFMUState: a buffer of this model, or one truncated, extended, corrupted,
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
            what = o->m->fmi == 3 ? "another model's serialisation" : "an FMI 2.0 serialisation";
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
    fmi3FMUState p = NULL, *parg = &p;
    if (rng_chance(&s->rng, 0.1)) parg = NULL, kind = C_INVALID, what = "FMUstate NULL";
    else if (rng_chance(&s->rng, 0.3) && (k = pick_state(s, in, 1)) >= 0) p = s->fs[k].p;
    if (!p && !has_slot(s) && kind != C_INVALID) {
        free(buf);
        return;
    }
    BEGIN(in, "fmi3DeserializeFMUState", kind, "size=%zu%s: %s", n, p ? ", into an own state" : "", what);
    int st = API(in)->DeserializeFMUState(in->c, (const fmi3Byte *)arg, n, parg);
    call_end(st);
    if (verdict(in, st, kind, A_STATE, KEEP) && kind != C_INVALID) {
        if (!p) anomaly("state-null", "fmi3DeserializeFMUState returned OK and no state");
        else remember_state(s, in, k, p, &mr); /* what the buffer holds */
    }
    free(buf);
}

/* A call through this model's functions with an instance pointer that is not one of its
 * instances: another model's (FMI 3.0 or 2.0), a block of random bytes, NULL. */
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
    if (owner && owner->fmi == 2) what = "an FMI 2.0 instance";
    Fmi3Api *api = API(in);
    unsigned vr = in->m->vars[0].vr;
    double x = 1.0, tl = 0;
    fmi3Boolean e = 0, term = 0, early = 0;
    fmi3FMUState fs = NULL;
    int which = (int)rng_below(&s->rng, 11), st = -1;
    static const char *fns[] = {"fmi3DoStep", "fmi3GetFloat64", "fmi3SetFloat64", "fmi3Terminate", "fmi3Reset", "fmi3EnterInitializationMode",
                                "fmi3GetFMUState", "fmi3SetDebugLogging", "fmi3FreeInstance", "fmi3ExitInitializationMode", "fmi3EnterStepMode"};
    call_begin(fns[which], idx_of(s, in), in->m->name, 3, in->st, C_INVALID, "instance: %s", what);
    switch (which) {
    case 0: st = api->DoStep(c, 0.0, in->m->step, fmi3False, &e, &term, &early, &tl); break;
    case 1: st = api->GetFloat64(c, &vr, 1, &x, 1); break;
    case 2: st = api->SetFloat64(c, &vr, 1, &x, 1); break;
    case 3: st = api->Terminate(c); break;
    case 4: st = api->Reset(c); break;
    case 5: st = api->EnterInitializationMode(c, fmi3False, 0, 0, fmi3False, 0); break;
    case 6: st = api->GetFMUState(c, &fs); break;
    case 7: st = api->SetDebugLogging(c, fmi3True, 0, NULL); break;
    case 8: if (c) api->FreeInstance(c); break;
    case 9: st = api->ExitInitializationMode(c); break;
    default: st = api->EnterStepMode(c); break;
    }
    call_end(st);
    if (st == fmi3OK || st == fmi3Warning) anomaly("accepted-foreign", "%s returned OK for %s", fns[which], what);
    if (owner) owner->probe = 1, owner->probe_trusted = owner->pre_ok, snprintf(owner->refused, sizeof owner->refused, "%s of %s given this instance", fns[which], in->m->name);
}

/* ---- choosing the next call ---- */

typedef void (*Action)(Seq *, Inst *);
typedef struct { Action f; int w; } Choice;

static void a_free_inst(Seq *s, Inst *in) { fmi3_free(s, idx_of(s, in)); }

static Action choose(Seq *s, const Choice *c, int n) {
    int total = 0;
    for (int i = 0; i < n; i++) total += c[i].w;
    int r = (int)rng_below(&s->rng, (uint32_t)total);
    for (int i = 0; i < n; i++)
        if ((r -= c[i].w) < 0) return c[i].f;
    return c[0].f;
}

static const Choice any_call[] = {
    {a_version, 1}, {a_debug_logging, 3}, {a_enter, 4}, {a_exit, 3}, {a_terminate, 2}, {a_reset, 3}, {a_get, 8}, {a_set, 10},
    {a_dostep, 10}, {a_unsupported, 4}, {a_get_state, 4}, {a_set_state, 4}, {a_free_state, 3}, {a_serialize, 3}, {a_deserialize, 5},
    {a_foreign, 3}, {a_free_inst, 1},
};
static const Choice go_instantiated[] = {{a_set, 50}, {a_enter, 50}};
static const Choice go_init[] = {{a_set, 40}, {a_get, 15}, {a_exit, 45}};
static const Choice go_step[] = {{a_dostep, 55}, {a_set, 25}, {a_get, 8}, {a_get_state, 5}, {a_set_state, 3}, {a_terminate, 2}, {a_serialize, 2}};
static const Choice go_terminated[] = {{a_get, 40}, {a_reset, 40}, {a_free_inst, 20}};
static const Choice go_error[] = {{a_reset, 60}, {a_get, 20}, {a_set_state, 20}};
static const Choice go_unknown[] = {{a_reset, 40}, {a_dostep, 30}, {a_get, 30}};
#define N(a) ((int)(sizeof a / sizeof *a))

void fmi3_action(Seq *s, int i) {
    Inst *in = &s->inst[i];
    if (!in->live) {
        fmi3_instantiate(s, in);
        return;
    }
    if (in->probe) {
        probe(s, in);
        return;
    }
    if (in->st == S_FATAL) {
        fmi3_free(s, i);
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
        case S_TERMINATED: a = choose(s, go_terminated, N(go_terminated)); break;
        case S_ERROR: a = choose(s, go_error, N(go_error)); break;
        default: a = choose(s, go_unknown, N(go_unknown)); break;
        }
    }
    a(s, in);
}


/* ---- plain calls for the scenarios ---- */

static int o_terminate(Seq *s, Inst *in) {
    BEGIN(in, "fmi3Terminate", C_VALID, "instance");
    int st = API(in)->Terminate(in->c);
    call_end(st);
    return verdict(in, st, C_VALID, A_TERMINATE, S_TERMINATED);
}

static int o_reset(Seq *s, Inst *in) {
    State before = in->st;
    BEGIN(in, "fmi3Reset", C_VALID, "instance");
    int st = API(in)->Reset(in->c);
    call_end(st);
    int ok = verdict(in, st, C_VALID, A_RESET, S_INSTANTIATED);
    if (!ok) anomaly("reset-failed", "fmi3Reset returned %d in %s: the instance cannot be made fresh", st, state_name(before));
    Mirror fresh = mirror_fresh();
    if (ok) mirror_apply(in, &fresh);
    return ok;
}

static void *o_get_state(Seq *s, Inst *in) {
    fmi3FMUState p = NULL;
    BEGIN(in, "fmi3GetFMUState", C_VALID, "a new state");
    int st = API(in)->GetFMUState(in->c, &p);
    call_end(st);
    return verdict(in, st, C_VALID, A_STATE, KEEP) ? p : NULL;
}

static int o_set_state(Seq *s, Inst *in, void *p, CallKind kind) {
    BEGIN(in, "fmi3SetFMUState", kind, "%p", p);
    int st = API(in)->SetFMUState(in->c, p);
    call_end(st);
    return verdict(in, st, kind, A_STATE, KEEP);
}

static size_t o_serialize(Seq *s, Inst *in, void *p, unsigned char **buf) {
    size_t size = 0;
    BEGIN(in, "fmi3SerializedFMUStateSize", C_VALID, "%p", p);
    int st = API(in)->SerializedFMUStateSize(in->c, p, &size);
    call_end(st);
    if (!verdict(in, st, C_VALID, A_STATE, KEEP) || size == 0) return 0;
    *buf = malloc(size);
    BEGIN(in, "fmi3SerializeFMUState", C_VALID, "size=%zu", size);
    st = API(in)->SerializeFMUState(in->c, p, (fmi3Byte *)*buf, size);
    call_end(st);
    if (verdict(in, st, C_VALID, A_STATE, KEEP)) return size;
    free(*buf);
    return 0;
}

static void *o_deserialize(Seq *s, Inst *in, const unsigned char *buf, size_t size, CallKind kind) {
    fmi3FMUState p = NULL;
    BEGIN(in, "fmi3DeserializeFMUState", kind, "size=%zu", size);
    int st = API(in)->DeserializeFMUState(in->c, (const fmi3Byte *)buf, size, &p);
    call_end(st);
    return verdict(in, st, kind, A_STATE, KEEP) ? p : NULL;
}

static void o_free_state(Seq *s, Inst *in, void *p) {
    fmi3FMUState q = p;
    BEGIN(in, "fmi3FreeFMUState", C_VALID, "%p", p);
    int st = API(in)->FreeFMUState(in->c, &q);
    call_end(st);
    verdict(in, st, C_VALID, A_STATE, KEEP);
}

static int o_instantiate(Seq *s, Inst *in) {
    int slot = idx_of(s, in);
    snprintf(in->name, sizeof in->name, "%s#%d", in->m->name, slot);
    in->fmi = 3;
    call_begin("fmi3InstantiateCoSimulation", slot, in->m->name, 3, S_NONE, C_VALID, "\"%s\", token, logMessage", in->name);
    in->c = instantiate_raw(in, in->name, in->m->token, 0, 0, logger3);
    call_end(in->c ? -3 : -2);
    if (!in->c) {
        anomaly("instantiate-failed", "fmi3InstantiateCoSimulation with the model's token returned NULL");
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
    BEGIN(in, "fmi3SetFloat64", kind, "vr %u = %.17g", vr, x);
    int st = API(in)->SetFloat64(in->c, &vr, 1, &x, 1);
    call_end(st);
    return verdict(in, st, kind, A_SET, KEEP);
}

static int o_set_int(Seq *s, Inst *in, unsigned vr, int x, CallKind kind) {
    BEGIN(in, "fmi3SetInt32", kind, "vr %u = %d", vr, x);
    int32_t v = x;
    int st = API(in)->SetInt32(in->c, &vr, 1, &v, 1);
    call_end(st);
    return verdict(in, st, kind, A_SET, KEEP);
}

static int o_dostep(Seq *s, Inst *in, double t, double h, double *tl) { return step3(s, in, t, h, fmi3False, 0, "a scenario's step", tl); }

static void o_foreign(Seq *s, Inst *in, void *c, void *state) {
    Fmi3Api *api = API(in);
    unsigned vr = in->m->vars[0].vr;
    double x = 0, tl = 0;
    size_t size = 0;
    fmi3Boolean e = 0, term = 0, early = 0;
    fmi3FMUState fs = NULL;
    static const char *fns[] = {"fmi3DoStep", "fmi3GetFloat64", "fmi3SetFloat64", "fmi3EnterStepMode", "fmi3GetFMUState", "fmi3SetDebugLogging",
                                "fmi3Terminate", "fmi3SetFMUState (own instance, foreign state)", "fmi3SerializedFMUStateSize (foreign state)",
                                "fmi3FreeFMUState (foreign state)", "fmi3Reset"};
    for (int which = 0; which < 11; which++) {
        int st;
        call_begin(fns[which], idx_of(s, in), in->m->name, 3, in->st, C_INVALID, "%s", which >= 7 && which <= 9 ? "another model's FMU state" : "another model's instance");
        switch (which) {
        case 0: st = api->DoStep(c, 0.0, in->m->step, fmi3False, &e, &term, &early, &tl); break;
        case 1: st = api->GetFloat64(c, &vr, 1, &x, 1); break;
        case 2: st = api->SetFloat64(c, &vr, 1, &x, 1); break;
        case 3: st = api->EnterStepMode(c); break;
        case 4: st = api->GetFMUState(c, &fs); break;
        case 5: st = api->SetDebugLogging(c, fmi3True, 0, NULL); break;
        case 6: st = api->Terminate(c); break;
        case 7: st = state ? api->SetFMUState(in->c, state) : fmi3Error; break;
        case 8: st = state ? api->SerializedFMUStateSize(in->c, state, &size) : fmi3Error; break;
        case 9: fs = state; st = state ? api->FreeFMUState(in->c, &fs) : fmi3Error; break;
        default: st = api->Reset(c); break;
        }
        call_end(st);
        if (st == fmi3OK || st == fmi3Warning) anomaly("accepted-foreign", "%s returned OK", fns[which]);
    }
}

static int o_get_reals(Seq *s, Inst *in, const unsigned *vrs, size_t n, double *out, CallKind kind) { return get_reals(s, in, vrs, n, out, kind); }

const Ops fmi3_ops = {o_instantiate, default_init, o_set_real, o_set_int, o_get_reals, o_dostep, o_terminate, o_reset,
                      o_get_state, o_set_state, o_serialize, o_deserialize, o_free_state, fmi3_free, o_foreign, init_at};
