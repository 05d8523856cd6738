/* The version-independent part of the fuzzer: the model table, the PRNG, the bookkeeping of
 * calls, anomaly reports, the crash handler and the watchdog. */
#define _GNU_SOURCE
#include "fuzz_common.h"

#include <errno.h>
#include <float.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#if defined(__has_include)
#if __has_include(<valgrind/memcheck.h>)
#include <valgrind/memcheck.h>
#define HAVE_VALGRIND 1
#endif
#endif

Model g_models[MAX_MODELS];
int g_nmodels;
Options g_opt = {.time_limit = 1.0, .hang_limit = 2.0, .max_reports = 3, .replay_prefix = "fuzz"};
Stats g_stats;
volatile CallCtx g_call;
Seq *g_seq;

/* ---- the table ---- */

static int parse_num(const char *tok, double *out) {
    if (strcmp(tok, "-") == 0) return 0;
    *out = strtod(tok, NULL);
    return 1;
}

int load_models(const char *table_path) {
    FILE *f = fopen(table_path, "r");
    if (!f) {
        fprintf(stderr, "fuzz: cannot open %s: %s\n", table_path, strerror(errno));
        return -1;
    }
    char line[2048];
    Model *m = NULL;
    int cap = 0;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\n")] = 0;
        if (strncmp(line, "model ", 6) == 0) {
            if (g_nmodels == MAX_MODELS) {
                fprintf(stderr, "fuzz: more than %d models\n", MAX_MODELS);
                fclose(f);
                return -1;
            }
            m = &g_models[g_nmodels];
            memset(m, 0, sizeof *m);
            m->index = g_nmodels++;
            int off = 0;
            if (sscanf(line, "model %d %63s %127s %lf %lf %n", &m->fmi, m->name, m->token, &m->step, &m->stop, &off) < 5 || !off) {
                fprintf(stderr, "fuzz: bad line in %s: %s\n", table_path, line);
                fclose(f);
                return -1;
            }
            snprintf(m->path, sizeof m->path, "%s", line + off);
            cap = 0;
        } else if (strncmp(line, "cat ", 4) == 0 && m) {
            if (m->ncats < 16) snprintf(m->cats[m->ncats++], 64, "%.63s", line + 4);
        } else if (strncmp(line, "var ", 4) == 0 && m) {
            if (m->nvars == cap) {
                cap = cap ? 2 * cap : 64;
                m->vars = realloc(m->vars, (size_t)cap * sizeof(Var));
            }
            Var *v = &m->vars[m->nvars];
            memset(v, 0, sizeof *v);
            char type, cz, vb, ini, st[64], mn[64], mx[64];
            if (sscanf(line, "var %u %c %c %c %c %63s %63s %63s %63s", &v->vr, &type, &cz, &vb, &ini, st, mn, mx, v->name) != 9) {
                fprintf(stderr, "fuzz: bad line in %s: %s\n", table_path, line);
                fclose(f);
                return -1;
            }
            v->type = type == 'R' ? T_REAL : type == 'I' ? T_INT : type == 'B' ? T_BOOL : type == 'S' ? T_STRING : T_OTHER;
            v->causality = cz;
            v->variability = vb;
            v->initial = ini;
            v->has_start = parse_num(st, &v->start);
            v->has_min = parse_num(mn, &v->min);
            v->has_max = parse_num(mx, &v->max);
            if (v->vr > m->max_vr) m->max_vr = v->vr;
            m->nvars++;
        }
    }
    fclose(f);
    if (g_nmodels == 0) {
        fprintf(stderr, "fuzz: no model in %s\n", table_path);
        return -1;
    }
    return 0;
}

const Var *find_var(const Model *m, const char *name) {
    for (int i = 0; i < m->nvars; i++)
        if (strcmp(m->vars[i].name, name) == 0) return &m->vars[i];
    return NULL;
}

int var_is_real(const Var *v) { return v->type == T_REAL; }

/* ---- PRNG ---- */

static uint64_t splitmix64(uint64_t *x) {
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

void rng_seed(Rng *r, uint64_t seed, uint64_t seq) {
    uint64_t x = seed * 0x100000001b3ULL ^ (seq + 0x51ed270b27ULL) * 0xd6e8feb86659fd93ULL;
    for (int i = 0; i < 4; i++) r->s[i] = splitmix64(&x);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t rng_u64(Rng *r) {
    uint64_t *s = r->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

uint32_t rng_below(Rng *r, uint32_t n) { return n ? (uint32_t)((rng_u64(r) >> 32) * n >> 32) : 0; }
double rng_unit(Rng *r) { return (double)(rng_u64(r) >> 11) * 0x1.0p-53; }
int rng_chance(Rng *r, double p) { return rng_unit(r) < p; }

/* ---- states ---- */

const char *state_name(State s) {
    static const char *names[] = {"None", "Instantiated", "InitializationMode", "Step", "StepFailed", "Terminated", "Error", "Fatal", "Unknown"};
    return (unsigned)s < sizeof names / sizeof *names ? names[s] : "?";
}

const char *states_name(unsigned set) {
    static char buf[160];
    buf[0] = 0;
    for (int st = 0; st <= S_UNKNOWN; st++)
        if (set & M(st)) snprintf(buf + strlen(buf), sizeof buf - strlen(buf), "%s%s", buf[0] ? "|" : "", state_name((State)st));
    return buf;
}

/* ---- the mirror of an instance ---- */

Clock clock_at(double t) { return (Clock){.base = t, .h = 0.0, .n = 0}; }

double clock_now(const Clock *c) {
    if (c->n == 0) return c->base;
    return c->base + (double)c->n * c->h;
}

void clock_advance(Clock *c, double h) {
    if (h == c->h) {
        c->n++;
    } else {
        c->base = clock_now(c);
        c->h = h;
        c->n = 1;
    }
}

double clock_tolerance(const Clock *c, double h) { return 1e-9 * fmax(fabs(clock_now(c)), 1.0) + 1e-6 * h; }

Mirror mirror_fresh(void) {
    return (Mirror){.st = S_INSTANTIATED, .maybe = M(S_INSTANTIATED), .clk = clock_at(0.0), .start = 0.0, .stop = INFINITY, .t_known = 1};
}

Mirror mirror_of(const Inst *in) {
    return (Mirror){.st = in->st, .maybe = in->maybe ? in->maybe : M(in->st), .clk = in->clk, .start = in->start, .stop = in->stop, .t_known = in->t_known};
}

void mirror_apply(Inst *in, const Mirror *mr) {
    in->st = mr->st;
    in->maybe = mr->maybe ? mr->maybe : M(mr->st);
    in->clk = mr->clk;
    in->start = mr->start;
    in->stop = mr->stop;
    in->t_known = mr->t_known;
}

void become(Inst *in, State st) {
    in->st = st;
    in->maybe = M(st);
}

double inst_now(const Inst *in) { return clock_now(&in->clk); }

/* ---- logging ---- */

unsigned log_bit(const char *category) {
    static const char *names[] = {"logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logCalls"};
    for (unsigned i = 0; category && i < sizeof names / sizeof *names; i++)
        if (strcmp(category, names[i]) == 0) return 1u << i;
    return 0;
}

int log_apply(unsigned *filter, int on, const char *const *names, size_t n) {
    unsigned bits = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned b = names[i] && strcmp(names[i], "logAll") == 0 ? LOG_STATUS | LOG_CALLS : log_bit(names[i]);
        if (!b) return -1;
        bits |= b;
    }
    /* no names: every category (FMI 2.0 section 2.1.5: "all debug messages shall be output";
     * these FMUs switch the status ones and leave logCalls as it was, which is allowed too) */
    if (n == 0) bits = LOG_STATUS | LOG_CALLS;
    *filter = on ? *filter | bits : *filter & ~bits;
    return 0;
}

void log_seen(Inst *in, int status, const char *category, const char *message) {
    unsigned bit = log_bit(category);
    if (bit && !(in->log_filter & bit))
        anomaly("log-unrequested", "a message of category %s, which is off (%s): \"%.120s\"", category,
                bit == LOG_CALLS ? "logCalls is on only when SetDebugLogging names it or logAll" : "SetDebugLogging switched it off", message ? message : "");
    if (status == 3 && message && g_seq && g_call.inst >= 0 && g_call.inst < g_seq->ninst && &g_seq->inst[g_call.inst] == in) {
        snprintf(in->error_msg, sizeof in->error_msg, "%s", message);
        in->error_call = g_call.call;
        in->error_failed = strstr(message, "step from t = ") && strstr(message, " failed: ");
        in->error_state = strstr(message, "not allowed in") != NULL;
    }
}

int step_error_message(const Inst *in) {
    if (in->error_call != g_call.call || !in->error_msg[0]) return -1;
    return in->error_failed;
}

/* ---- the step's refusals (src/fmu/instance.rs, do_step; src/fmu/model.rs, too_long_a_step) ---- */

int internal_step_vars(const Model *m, unsigned vrs[2]) {
    int n = 0;
    const Var *v = find_var(m, "h_max"), *p = find_var(m, "fix_period");
    if (v) vrs[n++] = v->vr;
    if (v && p) vrs[n++] = p->vr;
    return n;
}

/* How many steps of its parameter one internal step can cost at most: UuvPlant cuts a step at
   every sign change of u, v, r up to three times (1 + 2 + 4 + 8 steps of its method), and
   UuvController's error-controlled step goes down to h_max / 16 (src/models, internal_step). */
static double work_per_internal_step(const Model *m) {
    if (!strcmp(m->name, "UuvPlant")) return 15.0;
    if (!strcmp(m->name, "UuvController")) return 16.0;
    return 1.0;
}

double internal_step(const Model *m, int n, const double *values) {
    if (n == 0) return INFINITY;
    double dt = n == 1 ? values[0] : (values[0] <= values[1] ? values[0] : values[1]);
    return dt / work_per_internal_step(m);
}

int internal_step_may_refuse(const Model *m, double h) {
    unsigned vrs[2];
    int n = internal_step_vars(m, vrs);
    if (n == 0) return 0;
    double lo = INFINITY;
    for (int i = 0; i < m->nvars; i++)
        for (int k = 0; k < n; k++)
            if (m->vars[i].vr == vrs[k]) lo = fmin(lo, m->vars[i].has_min && m->vars[i].min > 0 ? m->vars[i].min : 0.0);
    return !(h / (lo / work_per_internal_step(m)) <= MAX_INTERNAL_STEPS);
}

Refusal step_refusal(const Inst *in, double t, double h, double dt, const char **why) {
    if (!(isfinite(h) && h > 0)) {
        *why = "communicationStepSize is not a positive number";
        return R_YES;
    }
    if (!in->t_known) {
        *why = "the FMU's time is not known";
        return R_MAYBE;
    }
    double now = clock_now(&in->clk), tol = clock_tolerance(&in->clk, h);
    if (!isfinite(t) || fabs(t - now) > tol) {
        *why = "currentCommunicationPoint is not the FMU's time (to within 1e-9 max(1, |t|) + 1e-6 h)";
        return R_YES;
    }
    if (isfinite(in->stop) && now + h > in->stop + tol) {
        *why = "the step goes beyond stopTime";
        return R_YES;
    }
    if (now + h == now) {
        *why = "h is below the resolution of the time (t + h = t)";
        return R_YES;
    }
    if (isnan(dt)) {
        *why = "the internal step is not known";
        return R_MAYBE;
    }
    if (h / dt > MAX_INTERNAL_STEPS) {
        *why = "the step takes more than 1e5 internal steps";
        return R_YES;
    }
    *why = "none";
    return R_NO;
}

void forget_freed(Seq *s, const void *p) {
    for (int k = 0; p && k < s->nfs; k++)
        if (s->fs[k].freed == p) s->fs[k].freed = NULL;
}

/* ---- calls ---- */

double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const char *status_name(int fmi, int status) {
    static char buf[32];
    static const char *names[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    switch (status) {
    case -1: return "(void)";
    case -2: return "NULL";
    case -3: return "instance";
    default:
        if (status >= 0 && status <= (fmi == 2 ? 5 : 4)) {
            snprintf(buf, sizeof buf, "fmi%d%s", fmi, names[status]);
            return buf;
        }
        snprintf(buf, sizeof buf, "status %d", status);
        return buf;
    }
}

#ifdef HAVE_VALGRIND
static unsigned g_vg_errors;
#endif

void call_begin(const char *fn, int inst, const char *model, int fmi, State st, CallKind kind, const char *fmt, ...) {
    CallCtx *c = (CallCtx *)&g_call;
    c->fn = fn;
    c->inst = inst;
    c->model = model;
    c->fmi = fmi;
    c->state = st;
    c->maybe = M(st);
    if (g_seq && inst >= 0 && inst < g_seq->ninst && g_seq->inst[inst].st == st && g_seq->inst[inst].maybe) c->maybe = g_seq->inst[inst].maybe;
    c->kind = kind;
    c->call = g_seq ? g_seq->call++ : 0;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->args, sizeof c->args, fmt, ap);
    va_end(ap);
    g_stats.calls++;
    c->t0 = now_seconds();
}

void call_end(int status) {
    volatile CallCtx *c = &g_call;
    double dt = now_seconds() - c->t0;
    c->t0 = 0;
    if (g_opt.verbose)
        printf("  #%d [%s fmi%d inst %d, %s%s] %s(%s) -> %s (%.3f ms)\n", c->call, c->model, c->fmi, c->inst, states_name(c->maybe ? c->maybe : M(c->state)),
               c->kind == C_INVALID ? ", invalid" : c->kind == C_UNSURE ? ", unsure" : "", c->fn, c->args, status_name(c->fmi, status),
               1e3 * dt);
    if (dt > g_opt.time_limit) anomaly("slow-call", "took %.3f s (limit %.3f s), returned %s", dt, g_opt.time_limit, status_name(c->fmi, status));
#ifdef HAVE_VALGRIND
    if (g_opt.valgrind) {
        unsigned n = VALGRIND_COUNT_ERRORS;
        if (n != g_vg_errors) {
            anomaly("valgrind-error", "valgrind counted %u new error(s) in this call (its report is above on stderr)", n - g_vg_errors);
            g_vg_errors = n;
        }
    }
#endif
}

static void print_replay(FILE *out) {
    if (g_opt.replay_exact) fprintf(out, "  replay: %s\n", g_opt.replay_prefix);
    else fprintf(out, "  replay: %s --replay %" PRIu64 ":%" PRIu64 "\n", g_opt.replay_prefix, g_opt.seed, (uint64_t)(g_seq ? g_seq->index : 0));
}

static void print_context(FILE *out, const char *kind) {
    volatile CallCtx *c = &g_call;
    fprintf(out, "ANOMALY %s seq=%" PRIu64 " call=%d fmi=%d model=%s inst=%d state=%s%s fn=%s(%s)", kind,
            (uint64_t)(g_seq ? g_seq->index : 0), c->call, c->fmi, c->model ? c->model : "-", c->inst, states_name(c->maybe ? c->maybe : M(c->state)),
            c->kind == C_INVALID ? " (deliberately invalid)" : "", c->fn ? c->fn : "-", c->args);
}

void anomaly(const char *kind, const char *fmt, ...) {
    g_stats.anomalies++;
    int k = 0;
    while (k < g_stats.nkinds && strcmp(g_stats.kind[k], kind) != 0) k++;
    if (k == g_stats.nkinds && k < MAX_KINDS) {
        snprintf(g_stats.kind[k], sizeof g_stats.kind[k], "%s", kind);
        g_stats.first_seq[k] = g_seq ? g_seq->index : 0;
        g_stats.nkinds++;
    }
    if (k < MAX_KINDS) g_stats.count[k]++;
    if (k < MAX_KINDS && g_stats.count[k] > (uint64_t)g_opt.max_reports && !g_opt.verbose) return;
    print_context(stdout, kind);
    printf(": ");
    va_list ap;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    printf("\n");
    print_replay(stdout);
    fflush(stdout);
}

/* ---- crashes and hangs ---- */

extern double g_start;

/* The end of a process that cannot go on: the report, the counts (the unfinished sequence
 * counted), and the line that tells fuzz.py where to go on. */
static void final_report(const char *kind, const char *what, const char *tag) {
    g_opt.max_reports = 1 << 30;
    anomaly(kind, "%s", what);
    g_stats.sequences++;
    print_stats(now_seconds() - g_start);
    printf("%s seq=%" PRIu64 "\n", tag, (uint64_t)(g_seq ? g_seq->index : 0));
    fflush(stdout);
}

static void crash_handler(int sig) {
    /* The process is going down: report the call it died in, then exit with code 4. */
    char kind[32], what[64];
    snprintf(kind, sizeof kind, "crash-%s", sig == SIGSEGV ? "SIGSEGV" : sig == SIGBUS ? "SIGBUS" : sig == SIGFPE ? "SIGFPE" : sig == SIGILL ? "SIGILL" : "SIGABRT");
    snprintf(what, sizeof what, "signal %d during the call", sig);
    final_report(kind, what, "CRASH");
    _exit(4);
}

#ifdef __SANITIZE_ADDRESS__
/* AddressSanitizer found an error (in the harness, or a double free it intercepted): it prints
 * its own report after this and exits. */
void __asan_on_error(void);
void __asan_on_error(void) { final_report("crash-asan", "AddressSanitizer reports an error during the call (its report is on stderr)", "CRASH"); }
#endif

static void watchdog(int sig) {
    (void)sig;
    double t0 = g_call.t0;
    if (t0 == 0) return;
    double dt = now_seconds() - t0;
    if (dt < g_opt.hang_limit) return;
    char what[96];
    snprintf(what, sizeof what, "still running after %.1f s (the watchdog's limit); the process stops here", dt);
    final_report("hang", what, "HANG");
    _exit(3);
}

void install_handlers(void) {
    static char altstack[1 << 16];
    stack_t ss = {.ss_sp = altstack, .ss_size = sizeof altstack};
    sigaltstack(&ss, NULL);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = crash_handler;
    sa.sa_flags = SA_ONSTACK | SA_RESETHAND;
    sigemptyset(&sa.sa_mask);
    int sigs[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
    for (size_t i = 0; i < sizeof sigs / sizeof *sigs; i++) sigaction(sigs[i], &sa, NULL);
    /* The watchdog: a periodic SIGALRM looks at the running call's start time, so a call costs
     * no timer system call of its own. */
    struct sigaction wa;
    memset(&wa, 0, sizeof wa);
    wa.sa_handler = watchdog;
    wa.sa_flags = SA_RESTART | SA_ONSTACK;
    sigemptyset(&wa.sa_mask);
    sigaction(SIGALRM, &wa, NULL);
    double period = g_opt.hang_limit / 8;
    struct itimerval it;
    it.it_interval.tv_sec = (time_t)period;
    it.it_interval.tv_usec = (suseconds_t)((period - (double)(time_t)period) * 1e6);
    if (it.it_interval.tv_sec == 0 && it.it_interval.tv_usec < 1000) it.it_interval.tv_usec = 1000;
    it.it_value = it.it_interval;
    setitimer(ITIMER_REAL, &it, NULL);
}

/* ---- strings the FMU hands over ---- */

/* A valid string: not NULL, NUL-terminated within limit bytes, UTF-8. */
int check_string(const char *s, size_t limit, const char **why) {
    if (!s) {
        *why = "NULL";
        return 0;
    }
    size_t n = strnlen(s, limit);
    if (n == limit) {
        *why = "not NUL-terminated within the limit";
        return 0;
    }
    const unsigned char *p = (const unsigned char *)s;
    for (size_t i = 0; i < n;) {
        unsigned c = p[i];
        size_t len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
        if (!len || i + len > n) {
            *why = "not UTF-8";
            return 0;
        }
        for (size_t j = 1; j < len; j++)
            if ((p[i + j] & 0xc0) != 0x80) {
                *why = "not UTF-8";
                return 0;
            }
        i += len;
    }
    return 1;
}

/* FMI 2.0 makes the message a printf format: an FMU that means a '%' doubles it. */
int check_log_format(const char *s) {
    for (; *s; s++)
        if (*s == '%') {
            if (s[1] != '%') return 0;
            s++;
        }
    return 1;
}

/* ---- values ---- */

int real_in_bounds(const Var *v, double x) {
    return isfinite(x) && (!v->has_min || x >= v->min) && (!v->has_max || x <= v->max);
}

/* Finite and extreme: what a careless master may well send. */
double real_extreme(Rng *r) {
    static const double pool[] = {DBL_MAX, -DBL_MAX, DBL_MIN, -DBL_MIN, 4.9e-324, -4.9e-324, 0.0, -0.0, 1e308, -1e308, 1e154, -1e154,
                                  1e30, -1e30, 1e15, -1e15, 1e-300, 1e-15, 2147483648.0, 9007199254740993.0};
    return pool[rng_below(r, sizeof pool / sizeof *pool)];
}

/* A finite value within the variable's bounds: its start scaled, a bound, a random point
 * between them, or (unbounded) an extreme. */
double real_valid(Rng *r, const Var *v) {
    double lo = v->has_min ? v->min : -1e6, hi = v->has_max ? v->max : 1e6, x;
    for (int tries = 0; tries < 8; tries++) {
        switch (rng_below(r, 8)) {
        case 0: x = v->has_start ? v->start : 0.0; break;
        case 1: x = (v->has_start ? v->start : 1.0) * (0.5 + rng_unit(r)); break;
        case 2: x = v->has_min ? v->min : -1.0; break;
        case 3: x = v->has_max ? v->max : 1.0; break;
        case 4: x = lo + (hi - lo) * rng_unit(r); break;
        case 5: x = real_extreme(r); break;
        case 6: x = v->has_min ? nextafter(v->min, INFINITY) : -rng_unit(r) * 1e3; break;
        default: x = (v->has_start ? v->start : 0.0) + (rng_unit(r) - 0.5) * 10.0; break;
        }
        /* Known hang: a parameter with a tiny positive minimum (an internal step size) at that
         * minimum makes a long step take millions of sub-steps. */
        if ((g_opt.avoid & AVOID_HUGE_STEP) && v->has_min && v->min > 0 && v->min < 1e-3 && x < 1e-3) continue;
        if (real_in_bounds(v, x)) return x;
    }
    return v->has_start && real_in_bounds(v, v->start) ? v->start : (g_opt.avoid & AVOID_HUGE_STEP) && v->has_min && v->min > 0 ? fmax(v->min, 1e-3) : v->has_min ? v->min : v->has_max ? v->max : 0.0;
}

/* A value every FMU must refuse: non-finite, or beyond a declared bound. */
int real_invalid(Rng *r, const Var *v, double *out) {
    switch (rng_below(r, 6)) {
    case 0: *out = NAN; return 1;
    case 1: *out = INFINITY; return 1;
    case 2: *out = -INFINITY; return 1;
    case 3: *out = -NAN; return 1;
    case 4:
        if (v->has_min) {
            *out = rng_chance(r, 0.5) ? nextafter(v->min, -INFINITY) : v->min - 1.0 - fabs(v->min);
            if (*out < v->min) return 1;
        }
        /* fall through */
    default:
        if (v->has_max) {
            *out = rng_chance(r, 0.5) ? nextafter(v->max, INFINITY) : v->max + 1.0 + fabs(v->max);
            if (*out > v->max) return 1;
        }
        *out = NAN;
        return 1;
    }
}

int32_t int_valid(Rng *r, const Var *v) {
    int64_t lo = v->has_min ? (int64_t)v->min : INT32_MIN, hi = v->has_max ? (int64_t)v->max : INT32_MAX;
    switch (rng_below(r, 5)) {
    case 0: return (int32_t)lo;
    case 1: return (int32_t)hi;
    case 2: if (v->has_start && v->start >= (double)lo && v->start <= (double)hi) return (int32_t)v->start; /* fall through */
    case 3: return (int32_t)(lo + (int64_t)(rng_unit(r) * (double)(hi - lo + 1)));
    default: {
        int32_t x = (int32_t)rng_below(r, 10) - 3;
        return x < lo ? (int32_t)lo : x > hi ? (int32_t)hi : x;
    }
    }
}

int int_invalid(Rng *r, const Var *v, int32_t *out) {
    if (v->has_min && v->min > INT32_MIN && (!v->has_max || rng_chance(r, 0.5))) {
        *out = rng_chance(r, 0.5) ? (int32_t)v->min - 1 : INT32_MIN;
        return 1;
    }
    if (v->has_max && v->max < INT32_MAX) {
        *out = rng_chance(r, 0.5) ? (int32_t)v->max + 1 : INT32_MAX;
        return 1;
    }
    return 0;
}

const char *fmt_double(double x, char *buf) {
    snprintf(buf, 32, "%.17g", x);
    return buf;
}

void describe_values(char *out, size_t size, const Model *m, const unsigned *vrs, size_t n, const double *r, const int32_t *iv) {
    out[0] = 0;
    for (size_t k = 0; k < n; k++) {
        const char *name = "?";
        for (int i = 0; i < m->nvars; i++)
            if (m->vars[i].vr == vrs[k]) name = m->vars[i].name;
        size_t len = strlen(out);
        if (r) snprintf(out + len, size - len, "%s%s = %.17g", k ? ", " : "", name, r[k]);
        else snprintf(out + len, size - len, "%s%s = %d", k ? ", " : "", name, (int)iv[k]);
    }
}

/* ---- serialised FMU states ---- */

uint64_t fnv1a64(const unsigned char *p, size_t n) {
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 0x100000001b3ULL;
    return h;
}

/* A forgery: a valid serialisation with a few body bytes changed (past the header, whose
 * model name and token the FMU checks anyway) and the checksum made right again. */
void forge_buffer(Rng *r, unsigned char *buf, size_t size) {
    if (size < 48) return;
    size_t body = 32, end = size - 8;
    int edits = 1 + (int)rng_below(r, 3);
    for (int e = 0; e < edits; e++) {
        size_t at = body + rng_below(r, (uint32_t)(end - body));
        switch (rng_below(r, 4)) {
        case 0: buf[at] ^= (unsigned char)(1u << rng_below(r, 8)); break;
        case 1: buf[at] = (unsigned char)rng_u64(r); break;
        default: {
            /* an f64 where an f64 may be: a special value at an 8-byte boundary of the body */
            static const double special[] = {0.0, -0.0, NAN, INFINITY, -INFINITY, DBL_MAX, 4.9e-324, -1.0, 1e300};
            at = body + ((at - body) & ~(size_t)7);
            if (at + 8 <= end) {
                double x = special[rng_below(r, sizeof special / sizeof *special)];
                memcpy(buf + at, &x, 8);
            }
        }
        }
    }
    uint64_t h = fnv1a64(buf, end);
    for (int i = 0; i < 8; i++) buf[end + i] = (unsigned char)(h >> (8 * i));
}

void keep_buffer(Seq *s, const unsigned char *buf, size_t size, Model *m, const Mirror *mr) {
    int slot = s->nsb < MAX_SBUF ? s->nsb++ : (int)rng_below(&s->rng, MAX_SBUF);
    SBuf *b = &s->sb[slot];
    free(b->buf);
    b->buf = malloc(size ? size : 1);
    memcpy(b->buf, buf, size);
    b->size = size;
    b->m = m;
    b->mr = *mr;
}

/* ---- the serialised state's format (src/fmu/saved.rs) ---- */

typedef struct {
    const unsigned char *p;
    size_t at, end;
} Reader;

static int rd_u64(Reader *r, uint64_t *x) {
    if (r->end - r->at < 8) return 0;
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v |= (uint64_t)r->p[r->at + (size_t)i] << (8 * i);
    r->at += 8;
    *x = v;
    return 1;
}

static int rd_f64(Reader *r, double *x) {
    uint64_t v;
    if (!rd_u64(r, &v)) return 0;
    memcpy(x, &v, 8);
    return 1;
}

static int rd_bool(Reader *r, unsigned *x) {
    if (r->end - r->at < 1) return 0;
    *x = r->p[r->at++];
    return 1;
}

/* u64 length + bytes equal to text */
static int rd_bytes_equal(Reader *r, const char *text, int *equal) {
    uint64_t n;
    if (!rd_u64(r, &n) || n > r->end - r->at) return 0;
    *equal = n == strlen(text) && memcmp(r->p + r->at, text, (size_t)n) == 0;
    r->at += (size_t)n;
    return 1;
}

/* The variable whose value is the i-th of the values (FMI 3.0: VR 0 is time, not among them). */
static const Var *value_var(const Model *m, uint64_t i) {
    unsigned vr = (unsigned)i + (m->fmi == 3 ? 1u : 0u);
    for (int k = 0; k < m->nvars; k++)
        if (m->vars[k].vr == vr && m->vars[k].causality != 'n') return &m->vars[k];
    return NULL;
}

static uint64_t value_count(const Model *m) {
    uint64_t n = 0;
    for (int k = 0; k < m->nvars; k++) n += m->vars[k].causality != 'n';
    return n;
}

/* What the state's values must be (src/fmu/saved.rs, check_values): a parameter's or an
 * input's finite, within min and max, of its type; every other one finite. */
static const char *value_refused(const Var *v, double x) {
    if (v->causality == 'p' || v->causality == 'i') {
        if (!isfinite(x)) return "a parameter or input is not finite";
        if ((v->has_min && x < v->min) || (v->has_max && x > v->max)) return "a parameter or input is beyond its min or max";
        if (v->type == T_INT && !(x == trunc(x) && x >= -2147483648.0 && x <= 2147483647.0)) return "an Integer is not a whole number of 32 bits";
        if (v->type == T_BOOL && !(x == 0.0 || x == 1.0)) return "a Boolean is neither 0 nor 1";
        return NULL;
    }
    return isfinite(x) ? NULL : "a computed value is not finite";
}

static State state_of_phase(int fmi, uint64_t phase) {
    static const State two[] = {S_INSTANTIATED, S_INIT, S_STEP, S_STEPFAILED, S_TERMINATED, S_ERROR};
    State st = two[phase];
    return fmi == 3 && st == S_STEPFAILED ? S_STEP : st; /* FMI 3.0: a discarded step stays in Step Mode */
}

/* The models whose fmi2DoStep leaves the outputs to the first read after it
 * (Model::OUTPUTS_READ_LATER in src/fmu/model.rs; MotherSubmarine leaves the whole step,
 * Model::DEFERS_STEP): their serialised outputs' byte may be 2. */
static int outputs_read_later(const Model *m) {
    return strcmp(m->name, "UuvController") == 0 || strcmp(m->name, "UuvFollowController") == 0
        || strcmp(m->name, "MotherSubmarine") == 0;
}

const char *saved_read(const Model *m, const unsigned char *buf, size_t size, Saved *o) {
    memset(o, 0, sizeof *o);
    const char *header = m->fmi == 2 ? "UUVFMI2S" : "UUVFMI3S";
    if (!buf || size < 8 + 16 || memcmp(buf, header, 8) != 0) return "not a serialisation of this FMI version (header)";
    o->at_sum = size - 8;
    uint64_t sum = 0;
    for (int i = 0; i < 8; i++) sum |= (uint64_t)buf[size - 8 + (size_t)i] << (8 * i);
    if (fnv1a64(buf, size - 8) != sum) return "checksum mismatch";
    Reader r = {buf, 8, size - 8};
    int equal;
    o->at_format = r.at;
    if (!rd_u64(&r, &o->format)) return "ends early";
    if (o->format != SAVED_FORMAT) return "another format";
    o->at_name = r.at;
    if (!rd_bytes_equal(&r, m->name, &equal)) return "ends early";
    if (!equal) return "another model's";
    o->at_id = r.at;
    if (!rd_bytes_equal(&r, m->token, &equal)) return "ends early";
    if (!equal) return "another build's (GUID or instantiation token)";
    o->at_phase = r.at;
    if (!rd_u64(&r, &o->phase)) return "ends early";
    if (o->phase > 6) return "an unknown phase";
    o->at_base = r.at;
    if (!rd_f64(&r, &o->base)) return "ends early";
    o->at_h = r.at;
    if (!rd_f64(&r, &o->h)) return "ends early";
    o->at_n = r.at;
    if (!rd_u64(&r, &o->n)) return "ends early";
    o->at_start = r.at;
    if (!rd_f64(&r, &o->start)) return "ends early";
    o->at_has_stop = r.at;
    if (!rd_bool(&r, &o->has_stop)) return "ends early";
    if (o->has_stop > 1) return "has_stop is not a boolean";
    o->at_stop = r.at;
    if (!rd_f64(&r, &o->stop)) return "ends early";
    o->at_dirty = r.at;
    if (!rd_bool(&r, &o->dirty)) return "ends early";
    if (o->dirty > (outputs_read_later(m) ? 2u : 1u)) return "dirty is not 0, 1 (or 2, out of date from the step just taken, for a model that computes its outputs when read)";
    o->at_lst = r.at;
    if (!rd_f64(&r, &o->lst)) return "ends early";
    o->at_count = r.at;
    if (!rd_u64(&r, &o->count)) return "ends early";
    if (o->count != value_count(m)) return "another number of values";
    o->at_values = r.at;
    if (o->count > (r.end - r.at) / 8) return "ends early";
    o->at_model = r.at + (size_t)o->count * 8;
    if (o->phase == 6) return "the Fatal phase, which no state is taken in";
    Clock c = {.base = o->base, .h = o->h, .n = o->n};
    double now = clock_now(&c);
    if (!(isfinite(o->base) && isfinite(o->h) && isfinite(now) && o->h >= 0)) return "its clock is not finite, or its step negative";
    if (!isfinite(o->start) || !isfinite(o->lst)) return "its start or last successful time is not finite";
    if (o->has_stop && !(isfinite(o->stop) && o->stop >= o->start)) return "its stop time is not a finite time after its start";
    for (uint64_t i = 0; i < o->count; i++) {
        double x;
        rd_f64(&r, &x);
        const Var *v = value_var(m, i);
        const char *why = v ? value_refused(v, x) : NULL;
        if (why) return why;
    }
    State st = state_of_phase(m->fmi, o->phase);
    o->mr = (Mirror){.st = st, .maybe = M(st), .clk = c, .start = o->start, .stop = o->has_stop ? o->stop : INFINITY, .t_known = 1};
    return NULL;
}

void put_checksum(unsigned char *buf, size_t size) {
    uint64_t h = fnv1a64(buf, size - 8);
    for (int i = 0; i < 8; i++) buf[size - 8 + (size_t)i] = (unsigned char)(h >> (8 * i));
}

static void put_u64(unsigned char *p, uint64_t x) {
    for (int i = 0; i < 8; i++) p[i] = (unsigned char)(x >> (8 * i));
}

static void put_f64(unsigned char *p, double x) {
    uint64_t v;
    memcpy(&v, &x, 8);
    put_u64(p, v);
}

static double get_f64(const unsigned char *p) {
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v |= (uint64_t)p[i] << (8 * i);
    double x;
    memcpy(&x, &v, 8);
    return x;
}

/* A time that hurts: not finite, negative, huge, one ulp off, ... */
static double bad_time(Rng *r, double x) {
    static const double pool[] = {NAN, INFINITY, -INFINITY, -1.0, 0.0, -0.0, 1e300, DBL_MAX, 4.9e-324, 1e9, 2147483648.0};
    switch (rng_below(r, 4)) {
    case 0: return nextafter(x, INFINITY);
    case 1: return -x - 1.0;
    default: return pool[rng_below(r, sizeof pool / sizeof *pool)];
    }
}

int forge_saved(Rng *r, const Model *m, unsigned char *buf, size_t size, char *what, size_t what_size) {
    Saved sv;
    if (saved_read(m, buf, size, &sv)) return 0;
    switch (rng_below(r, 13)) {
    case 0: {
        static const uint64_t formats[] = {0, 1, 3, UINT64_MAX};
        uint64_t f = formats[rng_below(r, 4)];
        put_u64(buf + sv.at_format, f);
        snprintf(what, what_size, "format := %llu", (unsigned long long)f);
        break;
    }
    case 1: {
        size_t at = rng_chance(r, 0.5) ? sv.at_name : sv.at_id;
        uint64_t n = 0;
        for (int i = 0; i < 8; i++) n |= (uint64_t)buf[at + (size_t)i] << (8 * i);
        uint64_t to = rng_chance(r, 0.5) ? n + 1 : rng_chance(r, 0.5) ? n - 1 : UINT64_MAX;
        put_u64(buf + at, to);
        snprintf(what, what_size, "%s length := %llu", at == sv.at_name ? "model name" : "id", (unsigned long long)to);
        break;
    }
    case 2: case 3: {
        static const uint64_t phases[] = {0, 1, 2, 3, 4, 5, 6, 6, 7, 255, UINT64_MAX};
        uint64_t ph = phases[rng_below(r, sizeof phases / sizeof *phases)];
        put_u64(buf + sv.at_phase, ph);
        snprintf(what, what_size, "phase %llu := %llu", (unsigned long long)sv.phase, (unsigned long long)ph);
        break;
    }
    case 4: case 5: case 6: {
        static const char *names[] = {"clock base", "clock h", "start", "stop", "last successful time"};
        size_t ats[] = {sv.at_base, sv.at_h, sv.at_start, sv.at_stop, sv.at_lst};
        int k = (int)rng_below(r, 5);
        double x = bad_time(r, get_f64(buf + ats[k]));
        put_f64(buf + ats[k], x);
        snprintf(what, what_size, "%s := %.17g", names[k], x);
        break;
    }
    case 7: {
        static const uint64_t ns[] = {0, 1, 2, 1000000, 9007199254740993ULL, UINT64_MAX};
        uint64_t n = rng_chance(r, 0.3) ? sv.n + 1 : ns[rng_below(r, 6)];
        put_u64(buf + sv.at_n, n);
        snprintf(what, what_size, "clock n := %llu", (unsigned long long)n);
        break;
    }
    case 8: {
        static const unsigned char bytes[] = {0, 1, 2, 255};
        size_t at = rng_chance(r, 0.5) ? sv.at_has_stop : sv.at_dirty;
        unsigned char b = bytes[rng_below(r, 4)];
        buf[at] = b;
        snprintf(what, what_size, "%s := %u", at == sv.at_dirty ? "dirty" : "has_stop", b);
        break;
    }
    case 9: {
        uint64_t n = rng_chance(r, 0.5) ? sv.count + 1 : sv.count - 1;
        put_u64(buf + sv.at_count, n);
        snprintf(what, what_size, "value count := %llu", (unsigned long long)n);
        break;
    }
    case 10: case 11: {
        if (!sv.count) return 0;
        uint64_t i = rng_below(r, (uint32_t)sv.count);
        const Var *v = value_var(m, i);
        double x = get_f64(buf + sv.at_values + 8 * (size_t)i), y;
        if (v && v->type == T_REAL && rng_chance(r, 0.5) && real_invalid(r, v, &y)) x = y;
        else if (v && v->type != T_REAL && rng_chance(r, 0.5)) x = rng_chance(r, 0.5) ? x + 0.5 : v->type == T_BOOL ? 2.0 : 4294967296.0;
        else if (v && rng_chance(r, 0.5)) x = real_valid(r, v);
        else x = real_extreme(r);
        put_f64(buf + sv.at_values + 8 * (size_t)i, x);
        snprintf(what, what_size, "value %llu (%s) := %.17g", (unsigned long long)i, v ? v->name : "?", x);
        break;
    }
    default: {
        if (sv.at_sum <= sv.at_model) return 0;
        size_t at = sv.at_model + rng_below(r, (uint32_t)(sv.at_sum - sv.at_model));
        unsigned char b = rng_chance(r, 0.5) ? (unsigned char)(buf[at] ^ (1u << rng_below(r, 8))) : (unsigned char)rng_u64(r);
        buf[at] = b;
        snprintf(what, what_size, "the model's byte %zu := %u", at - sv.at_model, b);
        break;
    }
    }
    put_checksum(buf, size);
    return 1;
}

CallKind forge_any(Rng *r, const Model *m, unsigned char *buf, size_t size, Mirror *mr, char *what, size_t what_size) {
    if (!rng_chance(r, 0.5) || !forge_saved(r, m, buf, size, what, what_size)) {
        forge_buffer(r, buf, size);
        snprintf(what, what_size, "random body bytes");
    }
    Saved sv;
    const char *why = saved_read(m, buf, size, &sv);
    size_t len = strlen(what);
    if (why) {
        snprintf(what + len, what_size - len, ", checksum recomputed: must be refused (%s)", why);
        return C_INVALID;
    }
    snprintf(what + len, what_size - len, ", checksum recomputed: a sound envelope");
    *mr = sv.mr;
    return C_UNSURE;
}

void check_serialization(const Model *m, const unsigned char *buf, size_t size, Mirror *mr) {
    Saved sv;
    const char *why = saved_read(m, buf, size, &sv);
    if (why) {
        anomaly("bad-serialization", "the FMU's own serialisation is not one it may open: %s", why);
        return;
    }
    if (mr->st == S_UNKNOWN) return;
    if (!(mr->maybe & M(sv.mr.st))) {
        anomaly("bad-serialization", "the serialised state holds phase %llu (%s), but the state was taken in %s", (unsigned long long)sv.phase,
                state_name(sv.mr.st), states_name(mr->maybe));
        return;
    }
    if (mr->t_known && (sv.mr.clk.base != mr->clk.base || sv.mr.clk.h != mr->clk.h || sv.mr.clk.n != mr->clk.n || sv.start != mr->start ||
                        (sv.has_stop ? sv.stop != mr->stop : isfinite(mr->stop)))) {
        anomaly("bad-serialization", "the serialised state's clock (base %.17g, h %.17g, n %llu), start %.17g, stop %s%.17g are not the instance's (base %.17g, h %.17g, n %llu, start %.17g, stop %.17g)",
                sv.base, sv.h, (unsigned long long)sv.n, sv.start, sv.has_stop ? "" : "none ", sv.stop, mr->clk.base, mr->clk.h,
                (unsigned long long)mr->clk.n, mr->start, mr->stop);
        return;
    }
    *mr = sv.mr; /* the phase it holds settles which of the states it was */
}

/* ---- verdicts ---- */

/* The rules every call is judged by:
 * - a status the standard does not define is an anomaly;
 * - OK (or Warning) where no state the instance may be in admits the call, or for a call made
 *   deliberately invalid, is an anomaly; otherwise OK narrows the states to those that admit
 *   it and applies the transition on_ok;
 * - any other status (but Fatal) is a refusal: it changes nothing, and the next call on the
 *   instance is a valid probe that must succeed. Only fmi2DoStep/fmi3DoStep can move to the
 *   error state (a failure of the model inside the step): their callers judge Discard and
 *   Error (step_refusal, step_error_message);
 * - Fatal (a caught panic; these models have none to raise) leaves only fmi2FreeInstance. */
int verdict(Inst *in, int status, CallKind kind, unsigned mask, int on_ok) {
    int fmi = in->fmi;
    if (status < 0 || status > (fmi == 2 ? 5 : 4)) {
        anomaly("bad-status", "returned %d, not a status of FMI %d.0", status, fmi);
        return 0;
    }
    int ok = status <= 1;
    if (status == 4) anomaly("fatal", "returned Fatal (a caught panic)");
    if (in->st == S_UNKNOWN) {
        if (ok && on_ok != KEEP) become(in, (State)on_ok);
        if (status == 4) become(in, S_FATAL);
        return ok;
    }
    if (!(in->maybe & M(in->st))) in->maybe = M(in->st);
    /* Reads and copies leave the instance as it is; a successful read shows it works. */
    const char *fn = g_call.fn ? g_call.fn : "";
    int pure = (strstr(fn, "Get") || strstr(fn, "Serializ") || strstr(fn, "DebugLogging")) && on_ok == KEEP;
    int pre_ok = in->pre_ok;
    const char *args = (const char *)g_call.args;
    int empty = strncmp(args, "nvr=0", 5) == 0 && (args[5] < '0' || args[5] > '9');
    /* the evidence is a success of the call the probe of this state makes */
    int probe_like = in->st == S_STEPFAILED ? strcmp(fn, "fmi2GetRealStatus") == 0
                                            : !empty && (strcmp(fn, "fmi2GetReal") == 0 || strcmp(fn, "fmi3GetFloat64") == 0);
    if (ok && probe_like) in->pre_ok = 1;
    else if (!ok || !pure) in->pre_ok = 0;
    unsigned admitting = in->maybe & mask;
    if (ok) {
        if (!admitting) {
            anomaly("ok-in-wrong-state", "returned OK, but the FMI %d.0 state machine does not admit %s in %s", fmi, g_call.fn, states_name(in->maybe));
        } else {
            if (kind == C_INVALID) anomaly("accepted-invalid", "returned OK for a call made invalid on purpose");
            /* the call narrows what the instance may be in */
            in->maybe = admitting;
            if (!(admitting & M(in->st))) in->st = admitting & M(S_STEP) ? S_STEP : (State)__builtin_ctz(admitting);
        }
        if (on_ok != KEEP) become(in, (State)on_ok);
        return 1;
    }
    if (status == 4) {
        become(in, S_FATAL);
        return 0;
    }
    in->probe = 1;
    in->probe_trusted = pre_ok || in->st == S_INSTANTIATED;
    snprintf(in->refused, sizeof in->refused, "%.40s(%.120s) in %s", g_call.fn, g_call.args, states_name(in->maybe));
    return 0;
}

void check_finite(const Inst *in, const unsigned *vrs, const double *values, size_t n) {
    (void)in;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(values[i])) {
            char b[32];
            anomaly("nonfinite-ok", "returned OK with value reference %u = %s", vrs[i], fmt_double(values[i], b));
            return;
        }
}

/* Another model's (or FMI version's) instance pointer in this sequence, else the fake block. */
void *foreign_instance(Seq *s, const Inst *self) {
    int cand[MAX_INST], n = 0;
    for (int i = 0; i < s->ninst; i++)
        if (s->inst[i].live && s->inst[i].m != self->m) cand[n++] = i;
    if (n && rng_chance(&s->rng, 0.8)) return s->inst[cand[rng_below(&s->rng, (uint32_t)n)]].c;
    return s->fake;
}

void *foreign_state(Seq *s, const Inst *self) {
    int cand[MAX_FSTATE], n = 0;
    for (int i = 0; i < s->nfs; i++)
        if (s->fs[i].p && s->fs[i].m != self->m) cand[n++] = i;
    if (n && rng_chance(&s->rng, 0.8)) return s->fs[cand[rng_below(&s->rng, (uint32_t)n)]].p;
    return s->fake;
}
