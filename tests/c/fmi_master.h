/* What the C masters of the tests share: the FMI 2 callback struct, a quiet FMI 3 logger,
 * looking functions up in the loaded library, and a status check. */
#ifndef PSU6_FMI_MASTER_H
#define PSU6_FMI_MASTER_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *Instance;

typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void (*step_finished)(void *, int);
    void *environment;
} Callbacks2;

/* FMI 2 logger: to stderr when `verbose`, else dropped. */
static int verbose;
static inline void logger2(void *env, const char *name, int status, const char *category, const char *message, ...) {
    (void)env;
    if (!verbose) return;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s %d %s] ", name, status, category);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static inline void logger3(void *env, int status, const char *category, const char *message) {
    (void)env, (void)status, (void)category, (void)message;
}

static void *library;

/* The function `name` of the loaded library; exits with 2 if it is missing. */
static inline void *fn(const char *name) {
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "missing %s\n", name);
        exit(2);
    }
    return f;
}

/* Loads `path` into `library`; exits with 2 if it cannot. */
static inline void load(const char *path) {
    library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        exit(2);
    }
}

/* Returns 3 from the calling function when `call` gives Discard, Error or Fatal. */
#define OK(call)                               \
    if ((call) > 1) {                          \
        fprintf(stderr, "%s failed\n", #call); \
        return 3;                              \
    }

#endif
