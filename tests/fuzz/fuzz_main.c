/* The fuzzer's entry point: loads every FMU of the table into one process, runs sequences
 * [first, first + count) of the seed (or one named scenario), prints the counts.
 *
 *   fuzz --table T --seed S [--first F] [--count N] [--verbose] [--time-limit SEC]
 *        [--hang-limit SEC] [--max-reports K] [--avoid huge-step,huge-time,cross-model,forged,dangling]
 *        [--replay-prefix CMD] [--valgrind] [--differential]
 *   fuzz --table T --scenario NAME [--set VAR=X]... [--input VAR=X]... [--read VAR]... [--h H]
 *        [--h0 H0] [--steps N] [--start T] [--verbose]     (the scenarios: fuzz_scenarios.c)
 *
 * --differential runs differential schedules instead of random sequences (fuzz_differential.c);
 * --mutate-lazy gives their lazy instance a tunable parameter of its own (a check of the check).
 *
 * Exit codes: 0 no anomaly, 1 anomalies, 2 usage or load error, 3 a hang (the watchdog),
 * 4 a crash (the signal handler). */
#define _GNU_SOURCE
#include "fuzz_common.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static Seq g_sequence;
double g_start;

static void teardown(Seq *s) {
    for (int i = 0; i < s->ninst; i++) {
        if (s->inst[i].fmi == 2) fmi2_free(s, i);
        else fmi3_free(s, i);
    }
    for (int k = 0; k < s->nsb; k++) free(s->sb[k].buf);
    free(s->fake);
}

void run_sequence(uint64_t index) {
    Seq *s = &g_sequence;
    memset(s, 0, sizeof *s);
    g_seq = s;
    s->index = index;
    rng_seed(&s->rng, g_opt.seed, index);
    s->fake = malloc(64);
    for (int i = 0; i < 64; i++) s->fake[i] = (unsigned char)rng_u64(&s->rng);
    if (g_opt.verbose) printf("sequence %" PRIu64 " of seed %" PRIu64 "\n", index, g_opt.seed);
    s->ninst = 1 + (int)rng_below(&s->rng, 3);
    for (int i = 0; i < s->ninst; i++) {
        Inst *in = &s->inst[i];
        in->m = &g_models[rng_below(&s->rng, (uint32_t)g_nmodels)];
        in->fmi = in->m->fmi;
        if (in->fmi == 2) fmi2_instantiate(s, in);
        else fmi3_instantiate(s, in);
    }
    int target = 20 + (int)rng_below(&s->rng, 41);
    while (s->call < target) {
        int i = (int)rng_below(&s->rng, (uint32_t)s->ninst);
        if (s->inst[i].fmi == 2) fmi2_action(s, i);
        else fmi3_action(s, i);
    }
    teardown(s);
    g_stats.sequences++;
    g_seq = NULL;
}


void print_stats(double wall) {
    printf("STATS sequences=%" PRIu64 " calls=%" PRIu64 " logs=%" PRIu64 " anomalies=%" PRIu64 " wall=%.3f kinds=", g_stats.sequences,
           g_stats.calls, g_stats.logs, g_stats.anomalies, wall);
    for (int k = 0; k < g_stats.nkinds; k++)
        printf("%s%s:%" PRIu64 ":%" PRIu64, k ? "," : "", g_stats.kind[k], g_stats.count[k], g_stats.first_seq[k]);
    printf("\n");
}

static unsigned parse_avoid(const char *list) {
    unsigned bits = 0;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        if (strcmp(tok, "huge-step") == 0) bits |= AVOID_HUGE_STEP;
        else if (strcmp(tok, "cross-model") == 0) bits |= AVOID_CROSS_MODEL;
        else if (strcmp(tok, "forged") == 0) bits |= AVOID_FORGED;
        else if (strcmp(tok, "dangling") == 0) bits |= AVOID_DANGLING;
        else if (strcmp(tok, "huge-time") == 0) bits |= AVOID_HUGE_TIME;
        else {
            fprintf(stderr, "fuzz: --avoid knows huge-step, huge-time, cross-model, forged, dangling; not %s\n", tok);
            exit(2);
        }
    }
    return bits;
}

int main(int argc, char **argv) {
    const char *table = NULL, *scenario = NULL;
    uint64_t first = 0, count = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
#define OPT(name) (strcmp(a, name) == 0 && v && (i++, 1))
        if (OPT("--table")) table = v;
        else if (OPT("--seed")) g_opt.seed = strtoull(v, NULL, 10);
        else if (OPT("--first")) first = strtoull(v, NULL, 10);
        else if (OPT("--count")) count = strtoull(v, NULL, 10);
        else if (OPT("--time-limit")) g_opt.time_limit = strtod(v, NULL);
        else if (OPT("--hang-limit")) g_opt.hang_limit = strtod(v, NULL);
        else if (OPT("--max-reports")) g_opt.max_reports = atoi(v);
        else if (OPT("--avoid")) g_opt.avoid = parse_avoid(v);
        else if (OPT("--replay-prefix")) g_opt.replay_prefix = v;
        else if (OPT("--scenario")) scenario = v, g_opt.replay_exact = 1;
        else if (OPT("--set") || OPT("--input")) {
            int is_set = strcmp(a, "--set") == 0;
            int *n = is_set ? &g_sc.nset : &g_sc.ninput;
            const char *eq = strchr(v, '=');
            if (!eq || *n == MAX_NAMED) {
                fprintf(stderr, "fuzz: %s wants NAME=VALUE (at most %d)\n", a, MAX_NAMED);
                return 2;
            }
            snprintf(is_set ? g_sc.set[*n] : g_sc.input[*n], 64, "%.*s", (int)(eq - v), v);
            (is_set ? g_sc.set_value : g_sc.input_value)[(*n)++] = strtod(eq + 1, NULL);
        } else if (OPT("--read")) {
            if (g_sc.nread < MAX_NAMED) snprintf(g_sc.read[g_sc.nread++], 64, "%s", v);
        } else if (OPT("--h")) g_sc.h = strtod(v, NULL);
        else if (OPT("--h0")) g_sc.h0 = strtod(v, NULL);
        else if (OPT("--start")) g_sc.start = strtod(v, NULL);
        else if (OPT("--steps")) g_sc.steps = atoi(v);
        else if (strcmp(a, "--verbose") == 0) g_opt.verbose = 1;
        else if (strcmp(a, "--valgrind") == 0) g_opt.valgrind = 1;
        else if (strcmp(a, "--differential") == 0) g_opt.differential = 1;
        else if (strcmp(a, "--mutate-lazy") == 0) g_opt.mutate_lazy = 1;
        else {
            fprintf(stderr, "fuzz: unknown argument %s (see the comment at the top of fuzz_main.c)\n", a);
            return 2;
        }
#undef OPT
    }
    if (!table) {
        fprintf(stderr, "fuzz: --table is required\n");
        return 2;
    }
    if (load_models(table) != 0) return 2;
    for (int k = 0; k < g_nmodels; k++) {
        Model *m = &g_models[k];
        if ((m->fmi == 2 ? fmi2_load(m) : fmi3_load(m)) != 0) return 2;
    }
    install_handlers();
    /* The reference for the fresh-instance check, before any sequence. */
    int verbose = g_opt.verbose;
    g_opt.verbose = 0;
    for (int k = 0; k < g_nmodels; k++) {
        if (g_models[k].fmi == 2) fmi2_fresh(&g_models[k]);
        else fmi3_fresh(&g_models[k]);
    }
    g_opt.verbose = verbose;
    g_stats = (Stats){0};
    double t0 = now_seconds();
    g_start = t0;
    if (scenario) {
        int rc = run_scenario(scenario);
        print_stats(now_seconds() - t0);
        return rc == 2 ? 2 : g_stats.anomalies ? 1 : 0;
    }
    for (uint64_t q = first; q < first + count; q++) {
        if (g_opt.differential) run_differential(q);
        else run_sequence(q);
        if ((q - first + 1) % 250 == 0) {
            printf("PROGRESS %" PRIu64 " %" PRIu64 "\n", q - first + 1, g_stats.calls);
            fflush(stdout);
        }
    }
    print_stats(now_seconds() - t0);
    return g_stats.anomalies ? 1 : 0;
}
