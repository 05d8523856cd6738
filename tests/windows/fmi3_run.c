/* Runs an FMI 3.0 co-simulation DLL on Windows (here: under Wine, from tests/test_windows_dll.py):
 *   fmi3_run.exe DLL INSTANTIATION_TOKEN STEPS H VR...
 * the FMI 3.0 twin of fmi2_run.c: LoadLibrary, fmi3InstantiateCoSimulation, STEPS steps of H from
 * t = 0, "vr value" for each Float64 VR (%.17g), then fmi3DoStep at a wrong communication point,
 * which must be fmi3Error with a message through the logger ("log STATUS CATEGORY: MESSAGE").
 * Exit code 0 only if all went as FMI says. */
#include <stdio.h>
#include <stdlib.h>
#include <windows.h>

#include "fmi3FunctionTypes.h"

static int logged = 0;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    printf("log %d %s: %s\n", (int)status, category, message);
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
        fmi3Status s_ = (call);                                               \
        if (s_ != fmi3OK) {                                                   \
            printf("%s returned %d\n", #call, (int)s_);                       \
            return 4;                                                         \
        }                                                                     \
    } while (0)

int main(int argc, char **argv) {
    if (argc < 5) {
        printf("usage: %s DLL INSTANTIATION_TOKEN STEPS H VR...\n", argv[0]);
        return 2;
    }
    HMODULE dll = LoadLibraryA(argv[1]);
    if (!dll) {
        printf("LoadLibrary(%s) failed: error %lu\n", argv[1], GetLastError());
        return 3;
    }
    LOAD(fmi3GetVersion)
    LOAD(fmi3InstantiateCoSimulation)
    LOAD(fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationMode)
    LOAD(fmi3DoStep)
    LOAD(fmi3GetFloat64)
    LOAD(fmi3FreeInstance)
    long steps = strtol(argv[3], NULL, 10);
    double h = strtod(argv[4], NULL);
    int nvr = argc - 5;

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
    for (long i = 0; i < steps; i++) {
        CHECK(fmi3DoStep(c, (double)i * h, h, fmi3True, &event, &terminate, &early, &last));
    }
    for (int i = 0; i < nvr; i++) {
        fmi3ValueReference vr = (fmi3ValueReference)strtoul(argv[5 + i], NULL, 10);
        fmi3Float64 value;
        CHECK(fmi3GetFloat64(c, &vr, 1, &value, 1));
        printf("%u %.17g\n", vr, value);
    }
    int before = logged;
    fmi3Status refused = fmi3DoStep(c, 1.0e6, h, fmi3True, &event, &terminate, &early, &last);
    if (refused != fmi3Error || logged == before) {
        printf("fmi3DoStep at a wrong time: status %d, %d messages\n", (int)refused, logged - before);
        return 5;
    }
    fmi3FreeInstance(c);
    FreeLibrary(dll);
    printf("done\n");
    return 0;
}
