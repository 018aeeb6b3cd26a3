// Cache-line round trip between cores 0 and 1 (PERF.md, session 20): two threads, pinned,
// alternately write one atomic word; prints the mean round trip of 2 million, five times.
//
//   gcc -O2 -pthread tools/perf/pingpong.c -o /tmp/pingpong && /tmp/pingpong
#define _GNU_SOURCE
#include "pin.h"
#include <stdatomic.h>
#include <stdio.h>
#include <time.h>

#define ROUND_TRIPS 2000000L

static _Alignas(128) atomic_long word;

static void *answer(void *unused) {
    (void)unused;
    pin(1);
    for (long i = 0; i < ROUND_TRIPS; i++) {
        while (atomic_load_explicit(&word, memory_order_acquire) != 2 * i + 1) {
        }
        atomic_store_explicit(&word, 2 * i + 2, memory_order_release);
    }
    return 0;
}

int main(void) {
    pin(0);
    for (int r = 0; r < 5; r++) {
        atomic_store(&word, 0);
        pthread_t other;
        pthread_create(&other, 0, answer, 0);
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (long i = 0; i < ROUND_TRIPS; i++) {
            atomic_store_explicit(&word, 2 * i + 1, memory_order_release);
            while (atomic_load_explicit(&word, memory_order_acquire) != 2 * i + 2) {
            }
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        pthread_join(other, 0);
        double ns = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / ROUND_TRIPS;
        printf("round trip %.0f ns (one way %.0f ns)\n", ns, ns / 2);
    }
    return 0;
}
