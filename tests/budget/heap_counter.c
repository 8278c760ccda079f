/* Heap budget: a malloc interposer (LD_PRELOAD) that counts the calls into
 * the allocator made while a process has its heap watch open
 * (dqp::hal::heap_watch_begin/end: dqp-node's flight loop, an in-process
 * mission's node-loop steps), in any thread. Start-up and shutdown may
 * allocate; the watched spans must not.
 *
 * At exit it writes one JSON line to $DQP_HEAP_REPORT (or stderr):
 *   {"watched_spans": S, "allocations_in_spans": A, "bytes_in_spans": B,
 *    "allocations_outside": O, "first_caller": "0x..."}
 * first_caller is the return address of the first allocation in a span, for
 * addr2line. The real allocator is found with dlsym(RTLD_NEXT); what dlsym
 * itself allocates meanwhile comes from a small static arena. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void* (*real_malloc)(size_t);
static void* (*real_calloc)(size_t, size_t);
static void* (*real_realloc)(void*, size_t);
static int (*real_posix_memalign)(void**, size_t, size_t);
static void* (*real_aligned_alloc)(size_t, size_t);
static void* (*real_memalign)(size_t, size_t);

static atomic_int open_spans;
static atomic_long spans, in_span, bytes_in_span, outside;
static _Atomic(uintptr_t) first_caller;

static _Alignas(16) unsigned char bootstrap[4096];
static size_t bootstrap_used;

void dqp_heap_watch_begin(void) {
  atomic_fetch_add(&open_spans, 1);
  atomic_fetch_add(&spans, 1);
}
void dqp_heap_watch_end(void) { atomic_fetch_sub(&open_spans, 1); }

static void count(size_t bytes, void* caller) {
  if (atomic_load(&open_spans) > 0) {
    atomic_fetch_add(&in_span, 1);
    atomic_fetch_add(&bytes_in_span, (long)bytes);
    uintptr_t none = 0;
    atomic_compare_exchange_strong(&first_caller, &none, (uintptr_t)caller);
  } else {
    atomic_fetch_add(&outside, 1);
  }
}

static void (*real_free)(void*);
static int resolving;

/* The real allocator, found once. dlsym may itself allocate: what it asks
 * for meanwhile comes from the static arena. */
static void resolve(void) {
  if (real_malloc || resolving) return;
  resolving = 1;
  real_calloc = dlsym(RTLD_NEXT, "calloc");
  real_realloc = dlsym(RTLD_NEXT, "realloc");
  real_posix_memalign = dlsym(RTLD_NEXT, "posix_memalign");
  real_aligned_alloc = dlsym(RTLD_NEXT, "aligned_alloc");
  real_memalign = dlsym(RTLD_NEXT, "memalign");
  real_free = dlsym(RTLD_NEXT, "free");
  real_malloc = dlsym(RTLD_NEXT, "malloc");
  resolving = 0;
}

static int from_bootstrap(const void* p) {
  return (const unsigned char*)p >= bootstrap && (const unsigned char*)p < bootstrap + sizeof bootstrap;
}

static void* bootstrap_alloc(size_t n) {
  size_t need = (n + 15) & ~(size_t)15;
  if (bootstrap_used + need > sizeof bootstrap) return NULL;
  void* p = bootstrap + bootstrap_used;
  bootstrap_used += need;
  return p; /* static storage, never reused: already zero */
}

void* malloc(size_t n) {
  resolve();
  if (!real_malloc) return bootstrap_alloc(n);
  count(n, __builtin_return_address(0));
  return real_malloc(n);
}

void* calloc(size_t k, size_t n) {
  resolve();
  if (!real_calloc) return k != 0 && n > (size_t)-1 / k ? NULL : bootstrap_alloc(k * n);
  count(k * n, __builtin_return_address(0));
  return real_calloc(k, n);
}

void* realloc(void* p, size_t n) {
  resolve();
  if (!real_realloc) return NULL;
  count(n, __builtin_return_address(0));
  if (from_bootstrap(p)) {
    void* q = real_malloc(n);
    size_t room = (size_t)(bootstrap + sizeof bootstrap - (unsigned char*)p);
    if (q) memcpy(q, p, n < room ? n : room);
    return q;
  }
  return real_realloc(p, n);
}

int posix_memalign(void** out, size_t align, size_t n) {
  resolve();
  if (!real_posix_memalign) return 12; /* ENOMEM */
  count(n, __builtin_return_address(0));
  return real_posix_memalign(out, align, n);
}

void* aligned_alloc(size_t align, size_t n) {
  resolve();
  if (!real_aligned_alloc) return NULL;
  count(n, __builtin_return_address(0));
  return real_aligned_alloc(align, n);
}

void* memalign(size_t align, size_t n) {
  resolve();
  if (!real_memalign) return NULL;
  count(n, __builtin_return_address(0));
  return real_memalign(align, n);
}

void free(void* p) {
  if (p == NULL || from_bootstrap(p)) return;
  resolve();
  if (real_free) real_free(p); /* else: freed while resolving, kept */
}

__attribute__((destructor)) static void report(void) {
  char line[256];
  int len = snprintf(line, sizeof line,
                     "{\"watched_spans\": %ld, \"allocations_in_spans\": %ld, \"bytes_in_spans\": %ld, "
                     "\"allocations_outside\": %ld, \"first_caller\": \"0x%lx\"}\n",
                     atomic_load(&spans), atomic_load(&in_span), atomic_load(&bytes_in_span), atomic_load(&outside),
                     (unsigned long)atomic_load(&first_caller));
  const char* path = getenv("DQP_HEAP_REPORT");
  int fd = path ? open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644) : 2;
  if (fd >= 0 && len > 0) {
    ssize_t ignored = write(fd, line, (size_t)len);
    (void)ignored;
    if (fd != 2) close(fd);
  }
}
