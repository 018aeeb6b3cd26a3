// A load that keeps one core busy BUSY_MS in every BUSY_MS + IDLE_MS (PERF.md, session 20):
// run pinned beside a two-thread benchmark to give one of its cores a known slowdown.
//
//   gcc -O2 tools/perf/hog.c -o /tmp/hog && taskset -c 1 /tmp/hog BUSY_MS IDLE_MS &
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: hog BUSY_MS IDLE_MS\n");
        return 2;
    }
    double busy = atof(argv[1]) * 1e-3, idle = atof(argv[2]) * 1e-3;
    volatile long spins = 0;
    for (;;) {
        double t = now();
        while (now() - t < busy) {
            spins++;
        }
        usleep((useconds_t)(idle * 1e6));
    }
}
