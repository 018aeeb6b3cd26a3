// Pins the calling thread to one core (the measuring programs of tools/perf; define
// _GNU_SOURCE before any include).
#ifndef GRANRESP_PIN_H
#define GRANRESP_PIN_H
#include <pthread.h>
#include <sched.h>

static void pin(int core) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(core, &set);
    pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}
#endif
