/* The differential mode (fuzz --differential): does a model give the same values, bit for bit,
 * whatever its importer's read schedule?
 *
 * Schedule SEQ of seed SEED is a function of the two numbers only. It takes the model of the
 * table at SEQ modulo their number (so that every model and FMI version gets its share of the
 * schedules), makes two instances of it, gives both the same random parameters, initialises
 * both, and steps them together through 1-150 steps of random sizes (runs of one size, changes
 * of it), the same inputs and tunable parameters set on both between steps. The eager instance
 * reads every Real output after every step; the lazy one reads on a random schedule (never, now
 * and then, or at almost every step), and now and then saves its FMU state and sets it again, in
 * memory or through a serialisation. At every read of the lazy instance the eager one reads too,
 * and:
 *
 *   differential-value     the values are the same bits;
 *   differential-status    the two fail alike: a failure of the eager instance (its step, or the
 *                          read after it) is reported by the lazy one at that step or at its next
 *                          read, and the lazy one fails nowhere the eager one does not;
 *   differential-rollback  a read of the lazy instance that fails leaves it as it was: its
 *                          serialised state is the same bytes after the read as before, and a
 *                          second read fails again.
 *
 * Every call is judged by the harness's usual invariants as well (fuzz_common.c). With
 * --mutate-lazy the lazy instance gets one tunable parameter of its own (1.5 times the start
 * value), so that the comparison must report a difference: a check of the check. */
#define _GNU_SOURCE
#include "fuzz_common.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_OUT 512

static Seq g_diff_seq;

static const Ops *ops_of(const Model *m) { return m->fmi == 2 ? &fmi2_ops : &fmi3_ops; }

/* A value near the variable's start (a factor of 0.1-10, either sign where it has none), or now
 * and then anywhere valid (extremes included), within its bounds. */
static double near_start(Rng *r, const Var *v) {
    if (rng_chance(r, 0.1)) return real_valid(r, v);
    double base = v->has_start && v->start != 0.0 ? v->start : 1.0;
    double x = base * pow(10.0, 2.0 * rng_unit(r) - 1.0);
    if (!(v->has_start && v->start != 0.0) && rng_chance(r, 0.5)) x = -x;
    if (v->has_start && v->start == 0.0 && rng_chance(r, 0.3)) x = 0.0;
    if (v->has_min && x < v->min) x = v->min;
    if (v->has_max && x > v->max) x = v->max;
    return real_in_bounds(v, x) ? x : real_valid(r, v);
}

static int32_t int_near_start(Rng *r, const Var *v) {
    if (rng_chance(r, 0.5) && v->has_start) return (int32_t)v->start;
    return int_valid(r, v);
}

/* The same value of variable v set on both instances; 1 when both took it. */
static int set_both(Seq *s, Inst *a, Inst *b, const Var *v) {
    const Ops *o = ops_of(a->m);
    if (v->type == T_INT) {
        int32_t x = int_near_start(&s->rng, v);
        int ka = o->set_int(s, a, v->vr, x, C_UNSURE), kb = o->set_int(s, b, v->vr, x, C_UNSURE);
        if (ka != kb) anomaly("differential-status", "setting %s = %d: the eager instance %s, the lazy one %s", v->name, x, ka ? "took it" : "refused it", kb ? "took it" : "refused it");
        return ka && kb;
    }
    double x = near_start(&s->rng, v);
    int ka = o->set_real(s, a, v->vr, x, C_UNSURE), kb = o->set_real(s, b, v->vr, x, C_UNSURE);
    if (ka != kb) anomaly("differential-status", "setting %s = %.17g: the eager instance %s, the lazy one %s", v->name, x, ka ? "took it" : "refused it", kb ? "took it" : "refused it");
    return ka && kb;
}

static int is_param(const Var *v, int tunable_only) {
    return v->causality == 'p' && (v->type == T_REAL || v->type == T_INT) && (v->variability == 't' || (!tunable_only && v->variability == 'f'));
}

/* The lazy instance's FMU state taken and set again, in memory or serialised; 0 when a call of
 * it was refused (reported by the harness's invariants if it should not have been). */
static int round_trip(Seq *s, Inst *b) {
    const Ops *o = ops_of(b->m);
    void *p = o->get_state(s, b);
    if (!p) return 0;
    int ok = 1;
    if (rng_chance(&s->rng, 0.5)) {
        unsigned char *buf = NULL;
        size_t size = o->serialize(s, b, p, &buf);
        if (size) {
            void *q = o->deserialize(s, b, buf, size, C_VALID);
            free(buf);
            if (q) {
                ok = o->set_state(s, b, q, C_VALID);
                o->free_state(s, b, q);
            } else {
                ok = 0;
            }
        }
    } else {
        ok = o->set_state(s, b, p, C_VALID);
    }
    o->free_state(s, b, p);
    return ok;
}

/* The lazy instance's serialised state (malloc'd), or NULL. */
static unsigned char *snapshot(Seq *s, Inst *b, size_t *size) {
    const Ops *o = ops_of(b->m);
    void *p = o->get_state(s, b);
    unsigned char *buf = NULL;
    *size = p ? o->serialize(s, b, p, &buf) : 0;
    if (p) o->free_state(s, b, p);
    return *size ? buf : NULL;
}

/* A read of the lazy instance that must fail, and leave it as it was. */
static void expect_failed_read(Seq *s, Inst *b, const unsigned *vrs, size_t n, double *out, int k) {
    const Ops *o = ops_of(b->m);
    size_t before_size, after_size;
    unsigned char *before = snapshot(s, b, &before_size);
    if (o->get_reals(s, b, vrs, n, out, C_UNSURE)) {
        anomaly("differential-status", "after step %d the eager instance had failed, but a read of the lazy one succeeded", k);
        free(before);
        return;
    }
    unsigned char *after = snapshot(s, b, &after_size);
    if (before && after && (before_size != after_size || memcmp(before, after, before_size) != 0))
        anomaly("differential-rollback", "after step %d a failed read changed the lazy instance: its serialised state differs (%zu bytes before, %zu after)", k, before_size, after_size);
    if (o->get_reals(s, b, vrs, n, out, C_UNSURE)) anomaly("differential-rollback", "after step %d a read of the lazy instance failed, and the next one succeeded", k);
    free(before);
    free(after);
}

static double step_size(Rng *r, const Model *m) {
    static const double factors[] = {1.0, 1.0, 0.1, 10.0, 0.37, 2.9, 50.0, 0.0125};
    if (rng_chance(r, 0.3)) return 1e-3 * pow(3000.0, rng_unit(r)); /* 1 ms to 3 s */
    return m->step * factors[rng_below(r, sizeof factors / sizeof *factors)];
}

void run_differential(uint64_t index) {
    Seq *s = &g_diff_seq;
    memset(s, 0, sizeof *s);
    g_seq = s;
    s->index = index;
    rng_seed(&s->rng, g_opt.seed, index);
    Model *m = &g_models[index % (uint64_t)g_nmodels];
    const Ops *o = ops_of(m);
    if (g_opt.verbose) printf("differential schedule %" PRIu64 " of seed %" PRIu64 ": %s, FMI %d.0\n", index, g_opt.seed, m->name, m->fmi);
    Inst *a = &s->inst[0], *b = &s->inst[1];
    s->ninst = 2;
    a->m = b->m = m;
    a->fmi = b->fmi = m->fmi;
    b->dt_source = a;
    int ready = o->instantiate(s, a) && o->instantiate(s, b);
    /* The same parameters on both: each one with probability 1/5. */
    for (int i = 0; ready && i < m->nvars; i++)
        if (is_param(&m->vars[i], 0) && rng_chance(&s->rng, 0.2)) set_both(s, a, b, &m->vars[i]);
    if (ready && g_opt.mutate_lazy)
        for (int i = 0; i < m->nvars; i++) {
            const Var *v = &m->vars[i];
            if (!(is_param(v, 1) && v->type == T_REAL)) continue;
            double x = v->has_start && v->start != 0.0 ? 1.5 * v->start : 1.0;
            if (real_in_bounds(v, x)) {
                o->set_real(s, b, v->vr, x, C_VALID);
                break;
            }
        }
    if (ready) {
        int ia = o->init(s, a), ib = o->init(s, b);
        if (ia != ib) anomaly("differential-status", "initialisation: the eager instance %s, the lazy one %s", ia ? "succeeded" : "failed", ib ? "succeeded" : "failed");
        ready = ia && ib;
    }
    unsigned vrs[MAX_OUT];
    int n = 0;
    for (int i = 0; i < m->nvars && n < MAX_OUT; i++)
        if (m->vars[i].type == T_REAL && m->vars[i].causality == 'o') vrs[n++] = m->vars[i].vr;
    double va[MAX_OUT], vb[MAX_OUT];
    /* How often the lazy instance reads: never (but at the end), now and then, or almost always. */
    static const double read_odds[] = {0.0, 0.02, 0.1, 0.5, 0.95};
    double p_read = read_odds[rng_below(&s->rng, sizeof read_odds / sizeof *read_odds)];
    double p_input = rng_chance(&s->rng, 0.5) ? 0.5 : 0.05, p_tune = rng_chance(&s->rng, 0.2) ? 0.05 : 0.0, p_state = rng_chance(&s->rng, 0.3) ? 0.1 : 0.0;
    int steps = 1 + (int)rng_below(&s->rng, rng_chance(&s->rng, 0.7) ? 40 : 150);
    double h = step_size(&s->rng, m);
    int run_left = 1 + (int)rng_below(&s->rng, 40);
    int a_failed = 0;
    for (int k = 0; ready && k < steps; k++) {
        if (--run_left <= 0) h = step_size(&s->rng, m), run_left = 1 + (int)rng_below(&s->rng, 40);
        double t = inst_now(a), tl;
        int sa = o->dostep(s, a, t, h, &tl), sb = o->dostep(s, b, inst_now(b), h, &tl);
        if (sa != 0 && sa == sb) break; /* refused, discarded or failed alike */
        if (sa == 0 && !o->get_reals(s, a, vrs, (size_t)n, va, C_UNSURE)) a_failed = 1;
        if (sa != 0 || a_failed) {
            /* The eager instance failed: the lazy one, whose step went through, must fail at its next read. */
            if (sb == 0) expect_failed_read(s, b, vrs, (size_t)n, vb, k);
            break;
        }
        if (sb != 0) {
            anomaly("differential-status", "step %d from t = %.17g over %.17g: the eager instance succeeded, the lazy one returned %d", k, t, h, sb);
            break;
        }
        int changed = 0;
        for (int i = 0; i < m->nvars; i++) {
            const Var *v = &m->vars[i];
            if ((v->causality == 'i' && rng_chance(&s->rng, p_input)) || (is_param(v, 1) && rng_chance(&s->rng, p_tune))) {
                if (!set_both(s, a, b, v)) break;
                changed = 1;
            }
        }
        if (p_state > 0 && rng_chance(&s->rng, p_state) && !round_trip(s, b)) break;
        int last = k + 1 == steps;
        if (!(last || rng_chance(&s->rng, p_read))) continue;
        int ka = changed ? o->get_reals(s, a, vrs, (size_t)n, va, C_UNSURE) : 1;
        if (!ka) {
            expect_failed_read(s, b, vrs, (size_t)n, vb, k);
            break;
        }
        if (!o->get_reals(s, b, vrs, (size_t)n, vb, C_UNSURE)) {
            anomaly("differential-status", "after step %d the eager instance read its outputs, the lazy one failed to", k);
            break;
        }
        for (int j = 0; j < n; j++)
            if (memcmp(&va[j], &vb[j], sizeof va[j]) != 0) {
                const char *name = "?";
                for (int i = 0; i < m->nvars; i++)
                    if (m->vars[i].vr == vrs[j] && m->vars[i].type == T_REAL) name = m->vars[i].name;
                anomaly("differential-value", "after step %d (t = %.17g, h = %.17g) %s is %.17g read after every step, %.17g read on the lazy schedule (difference %.3g)", k,
                        inst_now(a), h, name, va[j], vb[j], va[j] - vb[j]);
                break;
            }
    }
    for (int i = 0; i < s->ninst; i++)
        if (s->inst[i].live) o->free(s, i);
    g_stats.sequences++;
    g_seq = NULL;
}
