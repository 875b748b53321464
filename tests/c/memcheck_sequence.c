/* One FMI call sequence for valgrind: instantiate, initialize, steps (model exchange: time
 * set), the forces' derivatives with respect to the pitch (which compute every output's, the
 * condition number's included; FMI 3 also the adjoint ones), FMU states (one freed, one copied
 * by serialization, both others left for FreeInstance to free), free.
 *   sequence fmi2-cs|fmi2-me|fmi3-cs|fmi3-me LIBRARY TOKEN VR_PITCH VR_PITCH_DOT VR_F1
 * (the six forces' value references are consecutive, one group of the signal table). */
#include <stdbool.h>
#include <string.h>

#include "fmi_master.h"

static unsigned PITCH, PITCH_DOT, F1;

static int fmi2(const char *token, int type) {
    Instance (*instantiate)(const char *, int, const char *, const char *, const Callbacks2 *, int, int) =
        fn("fmi2Instantiate");
    Callbacks2 callbacks = {logger2, calloc, free, NULL, NULL};
    Instance c = instantiate("valgrind", type, token, NULL, &callbacks, 0, 1);
    if (!c) return 3;
    OK(((int (*)(Instance, int, double, double, int, double))fn("fmi2SetupExperiment"))(c, 0, 0, 0, 0, 0));
    OK(((int (*)(Instance))fn("fmi2EnterInitializationMode"))(c));
    OK(((int (*)(Instance))fn("fmi2ExitInitializationMode"))(c));
    int (*set_real)(Instance, const unsigned *, size_t, const double *) = fn("fmi2SetReal");
    int (*get_real)(Instance, const unsigned *, size_t, double *) = fn("fmi2GetReal");
    unsigned refs[2] = {PITCH, PITCH_DOT}, forces[6] = {F1, F1 + 1, F1 + 2, F1 + 3, F1 + 4, F1 + 5};
    double values[2], out[6];
    for (int k = 0; k < 50; k++) {
        values[0] = 0.001 * k, values[1] = 0.1;
        OK(set_real(c, refs, 2, values));
        if (type == 1) {
            OK(((int (*)(Instance, double, double, int))fn("fmi2DoStep"))(c, 1e-3 * k, 1e-3, 1));
        } else {
            OK(((int (*)(Instance, double))fn("fmi2SetTime"))(c, 1e-3 * k));
        }
        OK(get_real(c, forces, 6, out));
    }
    double seed = 1.0;
    OK(((int (*)(Instance, const unsigned *, size_t, const unsigned *, size_t, const double *, double *))fn(
        "fmi2GetDirectionalDerivative"))(c, forces, 6, refs, 1, &seed, out));
    void *kept = NULL, *freed = NULL, *copy = NULL;
    OK(((int (*)(Instance, void **))fn("fmi2GetFMUstate"))(c, &kept));
    OK(((int (*)(Instance, void **))fn("fmi2GetFMUstate"))(c, &freed));
    size_t size = 0;
    OK(((int (*)(Instance, void *, size_t *))fn("fmi2SerializedFMUstateSize"))(c, kept, &size));
    char *bytes = malloc(size);
    OK(((int (*)(Instance, void *, char *, size_t))fn("fmi2SerializeFMUstate"))(c, kept, bytes, size));
    OK(((int (*)(Instance, const char *, size_t, void **))fn("fmi2DeSerializeFMUstate"))(c, bytes, size, &copy));
    OK(((int (*)(Instance, void *))fn("fmi2SetFMUstate"))(c, copy));
    OK(get_real(c, forces, 6, out));
    OK(((int (*)(Instance, void **))fn("fmi2FreeFMUstate"))(c, &freed));
    free(bytes);
    ((void (*)(Instance))fn("fmi2FreeInstance"))(c); /* frees `kept` and `copy` */
    return 0;
}

static int fmi3(const char *token, int co_simulation) {
    Instance c;
    if (co_simulation) {
        Instance (*instantiate)(const char *, const char *, const char *, bool, bool, bool, bool, const unsigned *,
                                size_t, void *, void (*)(void *, int, const char *, const char *), void *) =
            fn("fmi3InstantiateCoSimulation");
        c = instantiate("valgrind", token, NULL, false, true, false, false, NULL, 0, NULL, logger3, NULL);
    } else {
        Instance (*instantiate)(const char *, const char *, const char *, bool, bool, void *,
                                void (*)(void *, int, const char *, const char *)) =
            fn("fmi3InstantiateModelExchange");
        c = instantiate("valgrind", token, NULL, false, true, NULL, logger3);
    }
    if (!c) return 3;
    OK(((int (*)(Instance, bool, double, double, bool, double))fn("fmi3EnterInitializationMode"))(c, false, 0, 0, false, 0));
    OK(((int (*)(Instance))fn("fmi3ExitInitializationMode"))(c));
    if (!co_simulation) {
        bool flags[5];
        double next_event;
        OK(((int (*)(Instance, bool *, bool *, bool *, bool *, bool *, double *))fn("fmi3UpdateDiscreteStates"))(
            c, &flags[0], &flags[1], &flags[2], &flags[3], &flags[4], &next_event));
        OK(((int (*)(Instance))fn("fmi3EnterContinuousTimeMode"))(c));
    }
    int (*set)(Instance, const unsigned *, size_t, const double *, size_t) = fn("fmi3SetFloat64");
    int (*get)(Instance, const unsigned *, size_t, double *, size_t) = fn("fmi3GetFloat64");
    int (*step)(Instance, double, double, bool, bool *, bool *, bool *, double *) = fn("fmi3DoStep");
    unsigned refs[2] = {PITCH, PITCH_DOT}, forces[6] = {F1, F1 + 1, F1 + 2, F1 + 3, F1 + 4, F1 + 5};
    double values[2], out[6], last;
    bool event, terminate, early;
    for (int k = 0; k < 50; k++) {
        values[0] = 0.001 * k, values[1] = 0.1;
        OK(set(c, refs, 2, values, 2));
        if (co_simulation) {
            OK(step(c, 1e-3 * k, 1e-3, true, &event, &terminate, &early, &last));
        } else {
            OK(((int (*)(Instance, double))fn("fmi3SetTime"))(c, 1e-3 * k));
        }
        OK(get(c, forces, 6, out, 6));
    }
    typedef int (*Derivative3)(Instance, const unsigned *, size_t, const unsigned *, size_t, const double *, size_t,
                               double *, size_t);
    double seed = 1.0, seeds[6] = {1, 2, 3, 4, 5, 6}, sensitivities[2];
    OK(((Derivative3)fn("fmi3GetDirectionalDerivative"))(c, forces, 6, refs, 1, &seed, 1, out, 6));
    OK(((Derivative3)fn("fmi3GetAdjointDerivative"))(c, forces, 6, refs, 2, seeds, 6, sensitivities, 2));
    void *kept = NULL, *copy = NULL;
    OK(((int (*)(Instance, void **))fn("fmi3GetFMUState"))(c, &kept));
    size_t size = 0;
    OK(((int (*)(Instance, void *, size_t *))fn("fmi3SerializedFMUStateSize"))(c, kept, &size));
    unsigned char *bytes = malloc(size);
    OK(((int (*)(Instance, void *, unsigned char *, size_t))fn("fmi3SerializeFMUState"))(c, kept, bytes, size));
    OK(((int (*)(Instance, const unsigned char *, size_t, void **))fn("fmi3DeserializeFMUState"))(c, bytes, size, &copy));
    OK(((int (*)(Instance, void *))fn("fmi3SetFMUState"))(c, copy));
    free(bytes);
    ((void (*)(Instance))fn("fmi3FreeInstance"))(c);
    return 0;
}

int main(int argc, char **argv) {
    if (argc != 7) {
        fprintf(stderr, "usage: sequence fmi2-cs|fmi2-me|fmi3-cs|fmi3-me LIBRARY TOKEN VR_PITCH VR_PITCH_DOT VR_F1\n");
        return 2;
    }
    PITCH = (unsigned)atoi(argv[4]), PITCH_DOT = (unsigned)atoi(argv[5]), F1 = (unsigned)atoi(argv[6]);
    load(argv[2]);
    int fmi3_mode = !strncmp(argv[1], "fmi3", 4), co_simulation = !strcmp(argv[1] + 4, "-cs");
    int result = fmi3_mode ? fmi3(argv[3], co_simulation) : fmi2(argv[3], co_simulation);
    dlclose(library);
    return result;
}
