// What the lines two threads hand each other per step cost (PERF.md, session 22): two threads,
// pinned to cores 0 and 1, exchange LINES cache lines each way per round, as a two-thread step
// exchanges its seam (core 0 reads LINES records core 1 wrote and adds onto LINES accumulator
// lines core 1 reads; core 1 reads those and rewrites its records), with a little work after
// each access, the lines scattered over a 0.3 MB region (unless `packed`), and one hand-over
// each way per round.
// Prints the microseconds per round with the lines shared and with each thread on private
// copies (the same work, no line crossing), and their difference, five times each.
// One argument picks a variant:
// - `reread`: core 1 also reads its records again after core 0 has read them (as chunk 1
//   reads the seam's records after chunk 0: PERF.md, session 23); if that costs more than on
//   private copies, a line one core reads from the other moves rather than being shared.
// - `packed`: the LINES lines of each array are consecutive, as a mirror of the seam's rows
//   packed in one block would hold them; if that costs less than scattered lines, the
//   hardware prefetcher or the line fill buffers hide part of a crossing (PERF.md, session 24).
// - `stream`: core 1 writes its records with non-temporal stores (then an `sfence`), which
//   take each line out of every cache to memory; core 0 then reads it from memory instead of
//   from core 1's cache (PERF.md, session 24).
//
//   gcc -O2 -pthread tools/perf/seam_lines.c -o /tmp/seam_lines && /tmp/seam_lines [reread|packed|stream]
#define _GNU_SOURCE
#include "pin.h"
#include <emmintrin.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define LINES 75
#define STRIDE 64 /* lines between two seam lines: 4.8 k lines, 0.3 MB per array */
#define ROUNDS 20000
#define WORK 10

typedef struct {
    _Alignas(64) double v[8];
} line;

static line shared_rec[LINES * STRIDE], shared_acc[LINES * STRIDE];
static line own_rec[2][LINES * STRIDE], own_acc[2][LINES * STRIDE];
static int at[LINES];
static _Alignas(128) atomic_long turn_a;
static _Alignas(128) atomic_long turn_b;
static int private_copies;
// The variants of the header, by their argument, and how a result line names each.
enum variant { SCATTERED, REREAD, PACKED, STREAM, VARIANTS };
static const char *const variant_arg[VARIANTS] = {"", "reread", "packed", "stream"};
static const char *const variant_label[VARIANTS] = {"", ", records read again by core 1", ", packed",
                                                     ", records streamed to memory"};
static enum variant variant;
static volatile double sink;

static double work(double x) {
    for (int i = 0; i < WORK; i++) x = x * 1.0000001 + 1e-9;
    return x;
}

static void *core1(void *unused) {
    (void)unused;
    pin(1);
    line *rec = private_copies ? own_rec[1] : shared_rec, *acc = private_copies ? own_acc[1] : shared_acc;
    double x = 1;
    for (long r = 0; r < ROUNDS; r++) {
        while (atomic_load_explicit(&turn_a, memory_order_acquire) != r + 1) {
        }
        for (int k = 0; k < LINES; k++) x = work(x + acc[at[k]].v[0]);
        if (variant == REREAD)
            for (int k = 0; k < LINES; k++) x = work(x + rec[at[k]].v[2]);
        for (int k = 0; k < LINES; k++) {
            double *v = rec[at[k]].v;
            if (variant == STREAM)
                for (int j = 0; j < 8; j += 2) _mm_stream_pd(v + j, _mm_set_pd(x + j + 1, x + j));
            else
                for (int j = 0; j < 8; j++) v[j] = x + j;
            x = work(x);
        }
        if (variant == STREAM) _mm_sfence();
        atomic_store_explicit(&turn_b, r + 1, memory_order_release);
    }
    sink = x;
    return 0;
}

static double round_us(int private) {
    private_copies = private;
    atomic_store(&turn_a, 0);
    atomic_store(&turn_b, 0);
    line *rec = private ? own_rec[0] : shared_rec, *acc = private ? own_acc[0] : shared_acc;
    pthread_t other;
    pthread_create(&other, 0, core1, 0);
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    double x = 1;
    for (long r = 0; r < ROUNDS; r++) {
        for (int k = 0; k < LINES; k++) x = work(x + rec[at[k]].v[1]);
        for (int k = 0; k < LINES; k++) {
            acc[at[k]].v[0] += x;
            x = work(x);
        }
        atomic_store_explicit(&turn_a, r + 1, memory_order_release);
        while (atomic_load_explicit(&turn_b, memory_order_acquire) != r + 1) {
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    pthread_join(other, 0);
    sink = x;
    return ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / ROUNDS / 1e3;
}

int main(int argc, char **argv) {
    const char *arg = argc > 1 ? argv[1] : "";
    while (variant < VARIANTS && strcmp(arg, variant_arg[variant]) != 0) variant++;
    if (variant == VARIANTS) {
        fprintf(stderr, "seam_lines: unknown variant `%s` (reread, packed or stream)\n", arg);
        return 2;
    }
    pin(0);
    srand(7);
    for (int k = 0; k < LINES; k++) at[k] = variant == PACKED ? k : k * STRIDE + rand() % STRIDE;
    for (int rep = 0; rep < 5; rep++) {
        double s = round_us(0), p = round_us(1);
        printf("%d lines each way%s: shared %.2f us, private %.2f us per round: %.2f us for the crossings\n", LINES,
               variant_label[variant], s, p, s - p);
    }
    return 0;
}
