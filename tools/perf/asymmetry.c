// How evenly the host runs our two cores (PERF.md, session 22): two threads, pinned to cores
// 0 and 1, each repeat the same fixed item of work at once (a pass over its own 0.8 MB, the
// size of one part of paper-6400's step state; about 60 us, one two-thread step), and time
// every item with the TSC. Prints, for 40,000 items per core:
// - each core's median item and the ratio of the two medians (1 on an even host);
// - the lockstep efficiency, the two cores' mean busy time over the time of a run in which
//   every item waits for the slower core's item of the same index (a world stepping in
//   lockstep, two threads at once), so 2 x efficiency bounds a lockstep two-thread speed-up;
// - the same with the work of each item split between the cores in the ratio of their speeds
//   over the last 64 items (a lockstep world that balances its two parts as it goes);
// - the same with no wait at all (each core alone: only the uneven speeds count).
//
//   gcc -O2 -pthread tools/perf/asymmetry.c -o /tmp/asymmetry && /tmp/asymmetry
#define _GNU_SOURCE
#include "pin.h"
#include <stdio.h>
#include <stdlib.h>
#include <x86intrin.h>

#define ITEMS 40000
#define DOUBLES 100000
#define WINDOW 64

static unsigned long long start[2][ITEMS + 1];
static volatile double sink;

static void *work(void *arg) {
    int core = (int)(long)arg;
    pin(core);
    double *b = malloc(DOUBLES * sizeof *b);
    for (int i = 0; i < DOUBLES; i++) b[i] = i * 1e-6;
    double x = 0, y = 0;
    for (int it = 0; it < ITEMS; it++) {
        start[core][it] = __rdtsc();
        for (int i = 0; i < DOUBLES; i += 2) {
            x += b[i] * 1.0000001;
            y += b[i + 1] * 0.9999999;
            b[i] = x * 1e-12 + b[i];
        }
    }
    start[core][ITEMS] = __rdtsc();
    sink = x + y;
    free(b);
    return 0;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(const double *v) {
    static double s[ITEMS];
    for (int i = 0; i < ITEMS; i++) s[i] = v[i];
    qsort(s, ITEMS, sizeof *s, cmp);
    return 0.5 * (s[ITEMS / 2 - 1] + s[ITEMS / 2]);
}

int main(void) {
    pthread_t t[2];
    for (long c = 0; c < 2; c++) pthread_create(&t[c], 0, work, (void *)c);
    for (int c = 0; c < 2; c++) pthread_join(t[c], 0);
    static double d[2][ITEMS];
    double sum[2] = {0, 0}, lockstep = 0;
    for (int i = 0; i < ITEMS; i++) {
        for (int c = 0; c < 2; c++) {
            d[c][i] = (double)(start[c][i + 1] - start[c][i]);
            sum[c] += d[c][i];
        }
        lockstep += d[0][i] > d[1][i] ? d[0][i] : d[1][i];
    }
    // Balanced: core 0 takes the share f of an item, f = t1 / (t0 + t1) over the last WINDOW
    // items' times t0, t1 (the faster core more), so the item takes max(2 f d0, 2 (1 - f) d1).
    double balanced = 0, w0 = 0, w1 = 0, f = 0.5;
    for (int i = 0; i < ITEMS; i++) {
        double a = 2 * f * d[0][i], b = 2 * (1 - f) * d[1][i];
        balanced += a > b ? a : b;
        w0 += d[0][i];
        w1 += d[1][i];
        if (i >= WINDOW) {
            w0 -= d[0][i - WINDOW];
            w1 -= d[1][i - WINDOW];
            f = w1 / (w0 + w1);
        }
    }
    double m0 = median(d[0]), m1 = median(d[1]);
    double mean = 0.5 * (sum[0] + sum[1]), slower = sum[0] > sum[1] ? sum[0] : sum[1];
    printf("median item: core 0 %.0f, core 1 %.0f TSC ticks (core 1 / core 0 %.3f); "
           "lockstep efficiency %.3f (two threads at most %.2fx), balanced %.3f, unsynchronised %.3f\n",
           m0, m1, m1 / m0, mean / lockstep, 2 * mean / lockstep, mean / balanced, mean / slower);
    return 0;
}
