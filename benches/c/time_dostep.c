/* A C importer for examples/benchmarks.py: loads an FMI 2.0 co-simulation binary with dlopen,
 * instantiates it with the GUID given, initialises it at its start values and times fmi2DoStep
 * through the C ABI: STEPS steps of H seconds from t = 0, timed as one run with
 * clock_gettime(CLOCK_MONOTONIC) (one clock pair per run, not per call, so that the clock's own
 * cost stays out of a figure of a few nanoseconds), RUNS runs on fresh instances. With READS
 * (value references, comma-separated), every step is followed by one fmi2GetReal of them, as
 * a master that uses the outputs does, and the figure is of the pair. Prints one line: the
 * nanoseconds per step of each run, then their median.
 *
 * Usage: time_dostep LIBRARY GUID STEPS H RUNS [READS] */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category, fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "%s [%d] %s: %s\n", name, (int)status, category, message);
}

static void *need(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "time_dostep: %s not exported\n", name);
        exit(2);
    }
    return f;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc != 6 && argc != 7) {
        fprintf(stderr, "usage: time_dostep LIBRARY GUID STEPS H RUNS [READS]\n");
        return 2;
    }
    fmi2ValueReference reads[64];
    fmi2Real read_values[64];
    size_t n_reads = 0;
    for (char *p = argc == 7 ? argv[6] : NULL; p && *p && n_reads < 64;) {
        char *end;
        reads[n_reads++] = (fmi2ValueReference)strtoul(p, &end, 10);
        if (end == p) return 2;
        p = *end == ',' ? end + 1 : end;
    }
    long steps = atol(argv[3]);
    double h = atof(argv[4]);
    int runs = atoi(argv[5]);
    if (steps <= 0 || h <= 0.0 || runs <= 0 || runs > 100) return 2;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "time_dostep: %s\n", dlerror());
        return 2;
    }
    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)need(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)need(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)need(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *leave = (fmi2ExitInitializationModeTYPE *)need(lib, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)need(lib, "fmi2DoStep");
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)need(lib, "fmi2GetReal");
    fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)need(lib, "fmi2Terminate");
    fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)need(lib, "fmi2FreeInstance");
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    double per_step[100];
    for (int r = 0; r < runs; r++) {
        fmi2Component c = instantiate("timed", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2False);
        if (!c || setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || enter(c) != fmi2OK || leave(c) != fmi2OK) {
            fprintf(stderr, "time_dostep: %s did not instantiate and initialise\n", argv[1]);
            return 1;
        }
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (long k = 0; k < steps; k++) {
            if (do_step(c, (double)k * h, h, fmi2True) != fmi2OK) {
                fprintf(stderr, "time_dostep: fmi2DoStep failed at step %ld\n", k);
                return 1;
            }
            if (n_reads && get_real(c, reads, n_reads, read_values) != fmi2OK) {
                fprintf(stderr, "time_dostep: fmi2GetReal failed at step %ld\n", k);
                return 1;
            }
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        per_step[r] = ((double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec)) / (double)steps;
        terminate(c);
        free_instance(c);
    }
    for (int r = 0; r < runs; r++) printf("%.3f ", per_step[r]);
    qsort(per_step, (size_t)runs, sizeof(double), by_value);
    printf("median %.3f\n", per_step[runs / 2]);
    return 0;
}
