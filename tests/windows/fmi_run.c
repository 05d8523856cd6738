/* Runs an FMI co-simulation DLL on Windows (here: under Wine, from tests/test_windows_dll.py).
 * Compiled once per FMI version, with -DFMI_VERSION=2 or 3:
 *   fmi_run.exe DLL GUID STEPS H VR...     (GUID: the FMI 3.0 instantiationToken)
 * loads DLL with LoadLibrary, instantiates it, takes STEPS steps of H from t = 0 and prints
 * "vr value" for each Real/Float64 VR (%.17g), then one refused call: DoStep at a wrong
 * communication point, which must be Error with a message through the logger. Every log message
 * is printed as "log STATUS CATEGORY: MESSAGE". Exit code 0 only if all went as FMI says. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <windows.h>

#if FMI_VERSION == 2
#include "fmi2FunctionTypes.h"
#define FMI_OK fmi2OK
#define FMI_ERROR fmi2Error
typedef fmi2ValueReference ValueReference;
#elif FMI_VERSION == 3
#include "fmi3FunctionTypes.h"
#define FMI_OK fmi3OK
#define FMI_ERROR fmi3Error
typedef fmi3ValueReference ValueReference;
#else
#error "compile with -DFMI_VERSION=2 or -DFMI_VERSION=3"
#endif

static int logged = 0;

static void print_log(int status, const char *category, const char *format, va_list args) {
    printf("log %d %s: ", status, category);
    vprintf(format, args);
    printf("\n");
    logged++;
}

#if FMI_VERSION == 2
/* FMI 2.0's logger is variadic: the message is a printf format. */
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env;
    (void)name;
    va_start(args, message);
    print_log((int)status, category, message, args);
    va_end(args);
}
#else
static void print_formatted(int status, const char *category, const char *format, ...) {
    va_list args;
    va_start(args, format);
    print_log(status, category, format, args);
    va_end(args);
}

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    print_formatted((int)status, category, "%s", message);
}
#endif

#define LOAD(name)                                                            \
    name##TYPE *name = (name##TYPE *)(void *)GetProcAddress(dll, #name);      \
    if (!name) {                                                              \
        printf("GetProcAddress(%s) failed\n", #name);                         \
        return 3;                                                             \
    }

#define CHECK(call)                                                           \
    do {                                                                      \
        int s_ = (int)(call);                                                 \
        if (s_ != FMI_OK) {                                                   \
            printf("%s returned %d\n", #call, s_);                            \
            return 4;                                                         \
        }                                                                     \
    } while (0)

int main(int argc, char **argv) {
    if (argc < 5) {
        printf("usage: %s DLL GUID STEPS H VR...\n", argv[0]);
        return 2;
    }
    HMODULE dll = LoadLibraryA(argv[1]);
    if (!dll) {
        printf("LoadLibrary(%s) failed: error %lu\n", argv[1], GetLastError());
        return 3;
    }
    long steps = strtol(argv[3], NULL, 10);
    double h = strtod(argv[4], NULL);
    int nvr = argc - 5;

#if FMI_VERSION == 2
    LOAD(fmi2GetVersion)
    LOAD(fmi2Instantiate)
    LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode)
    LOAD(fmi2DoStep)
    LOAD(fmi2GetReal)
    LOAD(fmi2FreeInstance)
    printf("version %s\n", fmi2GetVersion());
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("harness", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False, fmi2False);
    if (!c) {
        printf("fmi2Instantiate returned NULL\n");
        return 4;
    }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));
#define DO_STEP(t) fmi2DoStep(c, (t), h, fmi2True)
#define GET_REAL(vr, value) fmi2GetReal(c, (vr), 1, (value))
#define FREE_INSTANCE() fmi2FreeInstance(c)
#else
    LOAD(fmi3GetVersion)
    LOAD(fmi3InstantiateCoSimulation)
    LOAD(fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationMode)
    LOAD(fmi3DoStep)
    LOAD(fmi3GetFloat64)
    LOAD(fmi3FreeInstance)
    printf("version %s\n", fmi3GetVersion());
    fmi3Instance c = fmi3InstantiateCoSimulation("harness", argv[2], NULL, fmi3False, fmi3False, fmi3False, fmi3False,
                                                 NULL, 0, NULL, logger, NULL);
    if (!c) {
        printf("fmi3InstantiateCoSimulation returned NULL\n");
        return 4;
    }
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0));
    CHECK(fmi3ExitInitializationMode(c));
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
#define DO_STEP(t) fmi3DoStep(c, (t), h, fmi3True, &event, &terminate, &early, &last)
#define GET_REAL(vr, value) fmi3GetFloat64(c, (vr), 1, (value), 1)
#define FREE_INSTANCE() fmi3FreeInstance(c)
#endif

    for (long i = 0; i < steps; i++) {
        CHECK(DO_STEP((double)i * h));
    }
    for (int i = 0; i < nvr; i++) {
        ValueReference vr = (ValueReference)strtoul(argv[5 + i], NULL, 10);
        double value;
        CHECK(GET_REAL(&vr, &value));
        printf("%u %.17g\n", vr, value);
    }
    int before = logged;
    int refused = (int)DO_STEP(1.0e6);
    if (refused != FMI_ERROR || logged == before) {
        printf("DoStep at a wrong time: status %d, %d messages\n", refused, logged - before);
        return 5;
    }
    FREE_INSTANCE();
    FreeLibrary(dll);
    printf("done\n");
    return 0;
}
