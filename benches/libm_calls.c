/* Counts the libm calls of each FMU binary: an LD_PRELOAD shim for docs/benchmarks.md.
 *
 *   gcc -O2 -shared -fPIC -o /tmp/libm_calls.so benches/libm_calls.c -ldl
 *   LD_PRELOAD=/tmp/libm_calls.so target/release/examples/cosim --preset paper --quiet
 *
 * Each wrapped function counts its call under the binary that made it (found with dladdr from
 * the return address) and calls the real one; the totals go to stderr at exit. Calls inside
 * libm (tanh calling expm1) are not seen, nor are calls that the compiler inlined. The counting
 * slows the loop about tenfold: use it for counts, not for times. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

enum { TANH, SIN, COS, SINCOS, EXP, ATAN2, HYPOT, NFUNC };
static const char *func_names[NFUNC] = {"tanh", "sin", "cos", "sincos", "exp", "atan2", "hypot"};
enum { NUNIT = 4 };
static const char *unit_names[NUNIT] = {"MotherSubmarine", "UuvPlant", "UuvController", "other"};
static unsigned long counts[NUNIT][NFUNC];

static int unit_of(void *return_address) {
    Dl_info info;
    if (dladdr(return_address, &info) && info.dli_fname)
        for (int u = 0; u < NUNIT - 1; u++)
            if (strstr(info.dli_fname, unit_names[u]))
                return u;
    return NUNIT - 1;
}

#define COUNT(f) counts[unit_of(__builtin_return_address(0))][f]++
typedef double (*f1)(double);
typedef double (*f2)(double, double);
typedef void (*fsc)(double, double *, double *);
#define REAL(type, name) static type real; if (!real) real = (type)dlsym(RTLD_NEXT, name)

double tanh(double x) { REAL(f1, "tanh"); COUNT(TANH); return real(x); }
double sin(double x) { REAL(f1, "sin"); COUNT(SIN); return real(x); }
double cos(double x) { REAL(f1, "cos"); COUNT(COS); return real(x); }
void sincos(double x, double *s, double *c) { REAL(fsc, "sincos"); COUNT(SINCOS); real(x, s, c); }
double exp(double x) { REAL(f1, "exp"); COUNT(EXP); return real(x); }
double atan2(double y, double x) { REAL(f2, "atan2"); COUNT(ATAN2); return real(y, x); }
double hypot(double x, double y) { REAL(f2, "hypot"); COUNT(HYPOT); return real(x, y); }

__attribute__((destructor)) static void report(void) {
    for (int u = 0; u < NUNIT; u++) {
        fprintf(stderr, "libm calls from %s:", unit_names[u]);
        for (int f = 0; f < NFUNC; f++)
            fprintf(stderr, " %s %lu", func_names[f], counts[u][f]);
        fprintf(stderr, "\n");
    }
}
