/* Random call-sequence fuzzer for FMI 2.0 and FMI 3.0 co-simulation FMUs: what the
 * version-independent part (fuzz_common.c, fuzz_main.c) shares with the two API drivers
 * (fuzz_fmi2.c, fuzz_fmi3.c). Nothing here includes an FMI header: each driver includes
 * only its own version's. */
#ifndef FUZZ_COMMON_H
#define FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>

/* ---- models, as the driver (fuzz.py) writes them from modelDescription.xml ---- */

typedef enum { T_REAL, T_INT, T_BOOL, T_STRING, T_OTHER } VarType;

typedef struct {
    unsigned vr;
    VarType type;
    char causality;   /* p parameter, c calculatedParameter, i input, o output, l local, n independent, s structural */
    char variability; /* k constant, f fixed, t tunable, d discrete, c continuous */
    char initial;     /* e exact, a approx, c calculated, - none */
    int has_start, has_min, has_max;
    double start, min, max;
    char name[64];
} Var;

typedef struct Model {
    int fmi;           /* 2 or 3 */
    int index;         /* position in g_models */
    char name[64];
    char token[128];   /* FMI 2.0 guid, FMI 3.0 instantiationToken */
    double step, stop; /* default experiment */
    char path[1024];   /* the shared library */
    int nvars;
    Var *vars;
    int ncats;
    char cats[16][64]; /* declared log categories */
    unsigned max_vr;
    void *dl;
    void *api;         /* struct Fmi2Api / struct Fmi3Api */
    /* every Real/Float64 variable after a default initialisation at t = 0, for the check
     * that fmi2Reset/fmi3Reset give a fresh instance; NaN where not known */
    double *fresh;
    int fresh_known;
} Model;

#define MAX_MODELS 16
extern Model g_models[MAX_MODELS];
extern int g_nmodels;

int load_models(const char *table_path);
const Var *find_var(const Model *m, const char *name);
int var_is_real(const Var *v);

/* ---- the PRNG: xoshiro256**, seeded from (seed, sequence) with splitmix64 ---- */

typedef struct { uint64_t s[4]; } Rng;
void rng_seed(Rng *r, uint64_t seed, uint64_t seq);
uint64_t rng_u64(Rng *r);
uint32_t rng_below(Rng *r, uint32_t n); /* uniform in [0, n) */
double rng_unit(Rng *r);                /* uniform in [0, 1) */
int rng_chance(Rng *r, double p);

/* ---- what the fuzzer believes an instance to be in (both versions) ---- */

typedef enum {
    S_NONE,          /* not instantiated, or freed */
    S_INSTANTIATED,
    S_INIT,          /* Initialization Mode */
    S_STEP,          /* FMI 2.0 StepComplete, FMI 3.0 Step Mode */
    S_STEPFAILED,    /* FMI 2.0 only: after fmi2Discard */
    S_TERMINATED,
    S_ERROR,
    S_FATAL,
    S_UNKNOWN        /* after a forged FMU state was accepted: only the state-free invariants hold */
} State;
const char *state_name(State s);

/* Bit masks of states, for the tables of admissible calls and for the set of states an
 * instance may be in. */
#define M(s) (1u << (s))
#define M_ANY_LIVE (M(S_INSTANTIATED) | M(S_INIT) | M(S_STEP) | M(S_STEPFAILED) | M(S_TERMINATED) | M(S_ERROR))
/* "Step or Error" for a set of states (a static buffer) */
const char *states_name(unsigned set);

/* The FMU's communication clock, mirrored exactly (src/fmu/clock.rs): base + n h, base moved
 * to the current time when h changes, n counting the steps of the same h. */
typedef struct {
    double base, h;
    uint64_t n;
} Clock;
Clock clock_at(double t);
double clock_now(const Clock *c);
void clock_advance(Clock *c, double h);
/* How far a master's communication point may be from the FMU's: 1e-9 max(1, |now|) + 1e-6 h. */
double clock_tolerance(const Clock *c, double h);

/* What the fuzzer mirrors of an instance, and what an FMU state brings back: the state (or
 * the set of states it may be in), the clock, the start and stop time. */
typedef struct {
    State st;          /* the state believed; when not sure, one of maybe (Step if it is) */
    unsigned maybe;    /* the states the instance may be in; M(st) when sure */
    Clock clk;
    double start;      /* the start time set up (the clock starts there at initialisation) */
    double stop;       /* the stop time set up, INFINITY: none */
    int t_known;       /* the clock is known */
} Mirror;

/* How the fuzzer meant a call. */
typedef enum {
    C_VALID,   /* admissible in the believed state, well-formed arguments: expect OK; Error is a model failure */
    C_INVALID, /* deliberately wrong (argument or state): expect non-OK and no change of state */
    C_UNSURE   /* either answer is acceptable; OK applies the transition */
} CallKind;

/* ---- the call being made, for reports, the watchdog and the crash handler ---- */

typedef struct {
    const char *fn;
    char args[640];
    const char *model;
    int fmi;
    int inst;          /* index of the instance in the sequence, -1 none */
    State state;       /* believed state before the call */
    unsigned maybe;    /* the states it may be in */
    CallKind kind;
    uint64_t seq;
    int call;          /* index of the call in the sequence */
    double t0;         /* CLOCK_MONOTONIC at its start; 0 outside calls */
} CallCtx;

extern volatile CallCtx g_call;

/* ---- run-wide options and counters ---- */

typedef struct {
    uint64_t seed;
    int verbose;              /* print every call */
    double time_limit;        /* seconds; a call longer than this is an anomaly */
    double hang_limit;        /* seconds; the watchdog ends the run */
    int max_reports;          /* full reports per anomaly kind */
    unsigned avoid;           /* AVOID_* bits: generators of known defects turned off */
    const char *replay_prefix;/* the command that replays: "<prefix> --replay SEED:SEQ" */
    int replay_exact;         /* a scenario: the prefix is the whole command */
    int valgrind;             /* running under valgrind: check its error count after each call */
    int differential;         /* the sequences are differential schedules (fuzz_differential.c) */
    int mutate_lazy;          /* ... whose lazy instance gets a tunable parameter of its own */
} Options;

#define AVOID_HUGE_STEP   1u  /* steps longer than 10 s; parameters with a tiny positive minimum below 1e-3 */
#define AVOID_CROSS_MODEL 2u  /* instances and FMU states of another model or FMI version */
#define AVOID_FORGED      4u  /* serialised states with a mutated body and a recomputed checksum */
#define AVOID_DANGLING    8u  /* FMU states used after fmi2FreeFMUstate/fmi3FreeFMUState */
#define AVOID_HUGE_TIME  16u  /* start times beyond 1e6 s */
extern Options g_opt;

#define MAX_KINDS 64
typedef struct {
    uint64_t sequences, calls, logs, anomalies;
    int nkinds;
    char kind[MAX_KINDS][48];
    uint64_t count[MAX_KINDS];
    uint64_t first_seq[MAX_KINDS];
} Stats;
extern Stats g_stats;

/* ---- calls and verdicts (fuzz_common.c) ---- */

/* Before each FMI call: what, with which arguments, on which instance. */
void call_begin(const char *fn, int inst, const char *model, int fmi, State st, CallKind kind, const char *fmt, ...)
    __attribute__((format(printf, 7, 8)));
/* After it: its status as an int (-1 for void functions, -2 for instantiate returning NULL,
 * -3 for instantiate returning an instance); measures the time, counts, prints in verbose mode. */
void call_end(int status);

/* An invariant does not hold: counted by kind; the first reports of each kind in full. */
void anomaly(const char *kind, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

double now_seconds(void);
void print_stats(double wall); /* the STATS line fuzz.py reads (fuzz_main.c) */
void install_handlers(void);
void begin_sequence(uint64_t seq);
int check_string(const char *s, size_t limit, const char **why);
int check_log_format(const char *s);

/* Values: valid for a variable, extreme, or beyond its bounds. */
double real_valid(Rng *r, const Var *v);
int real_invalid(Rng *r, const Var *v, double *out); /* 0 when the variable has no invalid finite value */
double real_extreme(Rng *r);
int32_t int_valid(Rng *r, const Var *v);
int int_invalid(Rng *r, const Var *v, int32_t *out);
int real_in_bounds(const Var *v, double x);
const char *fmt_double(double x, char *buf);
/* "name = value, ..." of a set of Reals (r) or Integers (iv), for the report of the call. */
void describe_values(char *out, size_t size, const Model *m, const unsigned *vrs, size_t n, const double *r, const int32_t *iv);

/* The FMU state serialisation's checksum: FNV-1a 64 over every byte before the last 8, stored
 * little-endian in those 8 bytes. */
uint64_t fnv1a64(const unsigned char *p, size_t n);
void forge_buffer(Rng *r, unsigned char *buf, size_t size);

/* ---- the drivers ---- */

int fmi2_load(Model *m);
int fmi3_load(Model *m);
void fmi2_fresh(Model *m);
void fmi3_fresh(Model *m);

/* One sequence: a handful of instances of any models and versions, 20-60 calls among them. */
#define MAX_INST 4
#define MAX_FSTATE 8
#define MAX_SBUF 6
#define KEEP (-1) /* verdict(): the call leaves the state as it is */

typedef struct Inst_ {
    int live;            /* instantiated and not freed */
    int fmi;
    Model *m;
    void *c;             /* fmi2Component / fmi3Instance */
    State st;            /* the state believed (one of maybe when not sure) */
    unsigned maybe;      /* the states it may be in: M(st), or {Step, Error} after an Error of a step
                          * that may have been refused or may have failed */
    Clock clk;           /* the FMU's clock, mirrored */
    double start;        /* the start time set up */
    int t_known;         /* clk is known */
    unsigned log_filter; /* LOG_* bits: the categories the FMU may send to the logger */
    char error_msg[240]; /* the last Error message of the call under way (error_call: its index), */
    int error_call;
    int error_failed;    /* ... a model failure in a step ("step from t = ... failed: ...") */
    int error_state;     /* ... a call the state machine does not admit ("not allowed in") */
    char name[80];
    int probe;           /* a call was refused: the next call is a valid one, which must succeed */
    int pre_ok;          /* a read succeeded since the last call that may have changed the instance */
    int probe_trusted;   /* pre_ok when the call was refused: a failing probe is then the refusal's fault */
    char refused[200];   /* that refused call, for the report */
    int after_reset;     /* reset and nothing set since: an initialisation must give m->fresh */
    double stop;         /* the stop time told at initialisation, or INFINITY */
    uint64_t logs;
    struct Inst_ *dt_source; /* a differential schedule's lazy instance: its eager twin, read for the internal step */
} Inst;

/* The log categories both FMI versions declare (src/fmu/log.rs), as bits of Inst.log_filter,
 * the categories a message may come in: the status ones from instantiation (these FMUs send
 * them whatever loggingOn says), logCalls after loggingOn = true at instantiation or
 * SetDebugLogging(on) with no categories, logAll or its name; a category switched off by
 * SetDebugLogging(off) is off. */
#define LOG_WARNING 1u
#define LOG_DISCARD 2u
#define LOG_ERROR 4u
#define LOG_FATAL 8u
#define LOG_CALLS 16u
#define LOG_STATUS (LOG_WARNING | LOG_DISCARD | LOG_ERROR | LOG_FATAL)
unsigned log_bit(const char *category); /* 0: not one of them */
/* The filter after an accepted SetDebugLogging(on, names): n = 0 switches every category on
 * or off. Returns -1 when a name is unknown (the call must be refused). */
int log_apply(unsigned *filter, int on, const char *const *names, size_t n);
/* A message the FMU sent: of a category that is on; an Error one kept for the step's verdict. */
void log_seen(Inst *in, int status, const char *category, const char *message);

/* The mirror of an instance, and back (an FMU state set, a reset, ...). */
Mirror mirror_of(const Inst *in);
void mirror_apply(Inst *in, const Mirror *mr);
/* The state is st, for sure. */
void become(Inst *in, State st);
double inst_now(const Inst *in);
/* A fresh instance's: Instantiated, the clock at 0, no stop time. */
Mirror mirror_fresh(void);

typedef struct {
    void *p;             /* fmi2FMUstate / fmi3FMUState; NULL once freed */
    void *freed;         /* the pointer it had before it was freed */
    int inst;            /* the instance that owns it */
    Model *m;
    Mirror mr;           /* what it brings back: the state it was taken in, its clock, ... */
} FState;

typedef struct {
    unsigned char *buf;
    size_t size;
    Model *m;
    Mirror mr;
} SBuf;

typedef struct Seq {
    Rng rng;
    uint64_t index;
    int call;
    int ninst;
    Inst inst[MAX_INST];
    int nfs;
    FState fs[MAX_FSTATE];
    int nsb;
    SBuf sb[MAX_SBUF];
    unsigned char *fake;  /* a heap block of random bytes posing as an instance or a state */
} Seq;

extern Seq *g_seq;

void run_sequence(uint64_t seq);
void run_differential(uint64_t seq); /* fuzz_differential.c */
int run_scenario(const char *name);

/* The arguments of a scenario: variables by name, as the test that runs it gives them. */
#define MAX_NAMED 8
typedef struct {
    int nset, ninput, nread;
    char set[MAX_NAMED][64], input[MAX_NAMED][64], read[MAX_NAMED][64];
    double set_value[MAX_NAMED], input_value[MAX_NAMED];
    double h, h0, start;
    int steps;
} ScenarioArgs;
extern ScenarioArgs g_sc;

/* The verdict of a call on an instance (see fuzz_common.c): mask is the set of states in which
 * the state machine admits the call; returns 1 when it succeeded. */
int verdict(Inst *in, int status, CallKind kind, unsigned mask, int on_ok);

/* Would the FMU refuse fmi2DoStep/fmi3DoStep(t, h) for its arguments (src/fmu/instance.rs,
 * do_step)? dt is the model's internal step (NAN: not known, INFINITY: none). */
typedef enum { R_NO, R_YES, R_MAYBE } Refusal;
Refusal step_refusal(const Inst *in, double t, double h, double dt, const char **why);
/* The value references of the parameters that set the internal step (h_max, fix_period);
 * returns how many (0: the step's work does not grow with h). */
int internal_step_vars(const Model *m, unsigned vrs[2]);
/* The internal step from their values: the smaller one. */
double internal_step(const Model *m, int n, const double *values);
/* Could the step h be refused for taking too many internal steps, whatever the parameters? */
int internal_step_may_refuse(const Model *m, double h);
/* The most internal steps one doStep may take. */
#define MAX_INTERNAL_STEPS 1e5
/* What a doStep that returned Error was, from its message where the FMU sent one: 1 a model
 * failure ("step from t = ... failed: ..."), 0 a refusal, -1 no message. */
int step_error_message(const Inst *in);
/* A remembered FMU state at p is alive (a new one at the address of a freed one). */
void forget_freed(Seq *s, const void *p);

/* ---- serialised FMU states (src/fmu/saved.rs, format 2) ----
 * header (8 bytes: UUVFMI2S, UUVFMI3S), u64 format, u64 length + model name, u64 length + GUID
 * or instantiation token, u64 phase (src/fmu/instance.rs: Instantiated 0, Initialization 1,
 * Step 2, StepDiscarded 3, Terminated 4, Error 5, Fatal 6), f64 base, f64 h, u64 n, f64 start,
 * u8 has_stop, f64 stop, u8 dirty, f64 last successful time, u64 count + f64 values, the
 * model's own bytes, u64 FNV-1a 64 of everything before it; little-endian. */
#define SAVED_FORMAT 2
typedef struct {
    size_t at_format, at_name, at_id, at_phase, at_base, at_h, at_n, at_start, at_has_stop, at_stop, at_dirty, at_lst, at_count,
        at_values, at_model, at_sum;
    uint64_t format, phase, n, count;
    double base, h, start, stop, lst;
    unsigned has_stop, dirty;
    Mirror mr;           /* what the state brings back, when it opens */
} Saved;
/* Reads a serialisation of m's FMI version: NULL when the FMU must open it as far as the
 * envelope goes (the model's own bytes are its own to judge), else why it must refuse it.
 * out->at_* are set as far as the reading went. */
const char *saved_read(const Model *m, const unsigned char *buf, size_t size, Saved *out);
/* A forgery of a sound serialisation: one field of the envelope (or a byte of the model's
 * part) changed to a value chosen to hurt, the checksum made right; what says which. Returns 0
 * when buf is not a sound serialisation. */
int forge_saved(Rng *r, const Model *m, unsigned char *buf, size_t size, char *what, size_t what_size);
void put_checksum(unsigned char *buf, size_t size);
/* A forged copy of a sound serialisation (one field, or random body bytes, the checksum made
 * right) and how the FMU must take it: C_INVALID when it must refuse it, else C_UNSURE (the
 * model's own part is its to judge), *mr being what it brings back. */
CallKind forge_any(Rng *r, const Model *m, unsigned char *buf, size_t size, Mirror *mr, char *what, size_t what_size);
/* The FMU's own serialisation of a state believed to bring back *mr: it must be one the FMU
 * opens, of that state (narrowed to the phase it holds), clock and experiment. */
void check_serialization(const Model *m, const unsigned char *buf, size_t size, Mirror *mr);
/* After a success: every Real/Float64 returned is finite. */
void check_finite(const Inst *in, const unsigned *vrs, const double *values, size_t n);
/* A pointer of another model or version (an instance or an FMU state), or the fake block. */
void *foreign_instance(Seq *s, const Inst *self);
void *foreign_state(Seq *s, const Inst *self);
/* Serialised buffers kept for later deserialisation, owned by the sequence. */
void keep_buffer(Seq *s, const unsigned char *buf, size_t size, Model *m, const Mirror *mr);

/* Per-version drivers. */
int fmi2_instantiate(Seq *s, Inst *in);
void fmi2_action(Seq *s, int i);
void fmi2_free(Seq *s, int i);
int fmi3_instantiate(Seq *s, Inst *in);
void fmi3_action(Seq *s, int i);
void fmi3_free(Seq *s, int i);

/* Plain calls for the targeted scenarios (fuzz_scenarios.c), each judged like any other. */
typedef struct Ops {
    int (*instantiate)(Seq *s, Inst *in);
    int (*init)(Seq *s, Inst *in); /* the default initialisation: start 0, no stop time */
    int (*set_real)(Seq *s, Inst *in, unsigned vr, double x, CallKind kind);
    int (*set_int)(Seq *s, Inst *in, unsigned vr, int x, CallKind kind);
    int (*get_reals)(Seq *s, Inst *in, const unsigned *vrs, size_t n, double *out, CallKind kind);
    int (*dostep)(Seq *s, Inst *in, double t, double h, double *last_successful_time); /* the status */
    int (*terminate)(Seq *s, Inst *in);
    int (*reset)(Seq *s, Inst *in);
    void *(*get_state)(Seq *s, Inst *in);
    int (*set_state)(Seq *s, Inst *in, void *state, CallKind kind);
    size_t (*serialize)(Seq *s, Inst *in, void *state, unsigned char **buf); /* 0 on failure */
    void *(*deserialize)(Seq *s, Inst *in, const unsigned char *buf, size_t size, CallKind kind);
    void (*free_state)(Seq *s, Inst *in, void *state);
    void (*free)(Seq *s, int i);
    /* Calls of in's model with another instance and another model's state: all must be refused. */
    void (*foreign)(Seq *s, Inst *in, void *other_instance, void *other_state);
    int (*init_at)(Seq *s, Inst *in, double start); /* the initialisation at start, no stop time */
} Ops;
extern const Ops fmi2_ops, fmi3_ops;

#endif
