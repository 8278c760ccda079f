#pragma once
// Marks the spans in which a process must not touch the heap (the node's
// flight loop, an in-process mission's node-loop steps), for the malloc
// interposer of the heap budget (tests/budget/heap_counter.c, LD_PRELOADed).
// Without the interposer these are a test of a null pointer: free to call
// anywhere, even in a loop. Nothing here allocates.
namespace dqp::hal {

void heap_watch_begin();
void heap_watch_end();

// Opens the span for a scope.
struct HeapWatchScope {
  HeapWatchScope() { heap_watch_begin(); }
  ~HeapWatchScope() { heap_watch_end(); }
  HeapWatchScope(const HeapWatchScope&) = delete;
  HeapWatchScope& operator=(const HeapWatchScope&) = delete;
};

}  // namespace dqp::hal
