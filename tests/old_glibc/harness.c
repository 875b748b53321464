/* Loads an FMI 2.0 co-simulation binary the way a C master does and prints outputs after one
 * step, for running inside an old root filesystem:
 *   harness LIBRARY GUID VR=VALUE... ?VR...
 * sets each input VR to VALUE, steps 1 ms from 0 and prints each ?VR's value (%.17g). */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *Component;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void (*step_finished)(void *, int);
    void *environment;
} Callbacks;

static void logger(void *env, const char *name, int status, const char *category, const char *message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s %d %s] ", name, status, category);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void *symbol(void *library, const char *name) {
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "missing %s\n", name);
        exit(2);
    }
    return f;
}

#define CHECK(call)                                               \
    if ((call) != 0) {                                            \
        fprintf(stderr, "%s failed\n", #call);                    \
        return 3;                                                 \
    }

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: harness LIBRARY GUID VR=VALUE... ?VR...\n");
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
    Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int) =
        symbol(library, "fmi2Instantiate");
    int (*setup)(Component, int, double, double, int, double) = symbol(library, "fmi2SetupExperiment");
    int (*enter)(Component) = symbol(library, "fmi2EnterInitializationMode");
    int (*exit_init)(Component) = symbol(library, "fmi2ExitInitializationMode");
    int (*set_real)(Component, const unsigned *, size_t, const double *) = symbol(library, "fmi2SetReal");
    int (*get_real)(Component, const unsigned *, size_t, double *) = symbol(library, "fmi2GetReal");
    int (*do_step)(Component, double, double, int) = symbol(library, "fmi2DoStep");
    void (*free_instance)(Component) = symbol(library, "fmi2FreeInstance");

    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    Component c = instantiate("old-glibc", 1 /* co-simulation */, argv[2], NULL, &callbacks, 0, 0);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate returned NULL\n");
        return 3;
    }
    CHECK(setup(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(enter(c));
    CHECK(exit_init(c));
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
        CHECK(set_real(c, &vr, 1, &value));
    }
    CHECK(do_step(c, 0.0, 1e-3, 1));
    for (int i = 3; i < argc; i++) {
        unsigned vr;
        double value;
        if (argv[i][0] == '?' && sscanf(argv[i] + 1, "%u", &vr) == 1) {
            CHECK(get_real(c, &vr, 1, &value));
            printf("%.17g\n", value);
        }
    }
    free_instance(c);
    return 0;
}
