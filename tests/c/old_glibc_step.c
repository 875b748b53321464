/* Loads an FMI 2.0 co-simulation binary the way a C master does and prints outputs after one
 * step, for running inside an old root filesystem:
 *   harness LIBRARY GUID VR=VALUE... ?VR...
 * sets each input VR to VALUE, steps 1 ms from 0 and prints each ?VR's value (%.17g). */
#include "fmi_master.h"

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: harness LIBRARY GUID VR=VALUE... ?VR...\n");
        return 2;
    }
    verbose = 1;
    load(argv[1]);
    Instance (*instantiate)(const char *, int, const char *, const char *, const Callbacks2 *, int, int) =
        fn("fmi2Instantiate");
    int (*setup)(Instance, int, double, double, int, double) = fn("fmi2SetupExperiment");
    int (*enter)(Instance) = fn("fmi2EnterInitializationMode");
    int (*exit_init)(Instance) = fn("fmi2ExitInitializationMode");
    int (*set_real)(Instance, const unsigned *, size_t, const double *) = fn("fmi2SetReal");
    int (*get_real)(Instance, const unsigned *, size_t, double *) = fn("fmi2GetReal");
    int (*do_step)(Instance, double, double, int) = fn("fmi2DoStep");
    void (*free_instance)(Instance) = fn("fmi2FreeInstance");

    Callbacks2 callbacks = {logger2, calloc, free, NULL, NULL};
    Instance c = instantiate("old-glibc", 1 /* co-simulation */, argv[2], NULL, &callbacks, 0, 0);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate returned NULL\n");
        return 3;
    }
    OK(setup(c, 0, 0.0, 0.0, 0, 0.0));
    OK(enter(c));
    OK(exit_init(c));
    for (int i = 3; i < argc; i++) {
        unsigned vr;
        double value;
        if (argv[i][0] == '?') {
            continue;
        }
        if (sscanf(argv[i], "%u=%lf", &vr, &value) != 2) {
            fprintf(stderr, "not VR=VALUE: %s\n", argv[i]);
            return 2;
        }
        OK(set_real(c, &vr, 1, &value));
    }
    OK(do_step(c, 0.0, 1e-3, 1));
    for (int i = 3; i < argc; i++) {
        unsigned vr;
        double value;
        if (argv[i][0] == '?' && sscanf(argv[i] + 1, "%u", &vr) == 1) {
            OK(get_real(c, &vr, 1, &value));
            printf("%.17g\n", value);
        }
    }
    free_instance(c);
    return 0;
}
