/* Runs an FMI 2.0 co-simulation DLL on Windows (here: under Wine, from tests/test_windows_dll.py):
 *   fmi2_run.exe DLL GUID STEPS H VR...
 * loads DLL with LoadLibrary, instantiates it, takes STEPS steps of H from t = 0 and prints
 * "vr value" for each Real VR (%.17g), then one refused call: fmi2DoStep at a wrong
 * communication point, which must be fmi2Error with a message through the logger. Every log
 * message is printed as "log STATUS CATEGORY: MESSAGE". Exit code 0 only if all went as FMI says. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <windows.h>

#include "fmi2FunctionTypes.h"

static int logged = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env;
    (void)name;
    printf("log %d %s: ", (int)status, category);
    va_start(args, message);
    vprintf(message, args);
    va_end(args);
    printf("\n");
    logged++;
}

#define LOAD(name)                                                            \
    name##TYPE *name = (name##TYPE *)(void *)GetProcAddress(dll, #name);      \
    if (!name) {                                                              \
        printf("GetProcAddress(%s) failed\n", #name);                         \
        return 3;                                                             \
    }

#define CHECK(call)                                                           \
    do {                                                                      \
        fmi2Status s_ = (call);                                               \
        if (s_ != fmi2OK) {                                                   \
            printf("%s returned %d\n", #call, (int)s_);                       \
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
    LOAD(fmi2GetVersion)
    LOAD(fmi2Instantiate)
    LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode)
    LOAD(fmi2DoStep)
    LOAD(fmi2GetReal)
    LOAD(fmi2FreeInstance)
    long steps = strtol(argv[3], NULL, 10);
    double h = strtod(argv[4], NULL);
    int nvr = argc - 5;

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
    for (long i = 0; i < steps; i++) {
        CHECK(fmi2DoStep(c, (double)i * h, h, fmi2True));
    }
    for (int i = 0; i < nvr; i++) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[5 + i], NULL, 10);
        fmi2Real value;
        CHECK(fmi2GetReal(c, &vr, 1, &value));
        printf("%u %.17g\n", vr, value);
    }
    int before = logged;
    fmi2Status refused = fmi2DoStep(c, 1.0e6, h, fmi2True);
    if (refused != fmi2Error || logged == before) {
        printf("fmi2DoStep at a wrong time: status %d, %d messages\n", (int)refused, logged - before);
        return 5;
    }
    fmi2FreeInstance(c);
    FreeLibrary(dll);
    printf("done\n");
    return 0;
}
