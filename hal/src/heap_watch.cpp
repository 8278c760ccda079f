#include <dqp/hal/heap_watch.hpp>

// Defined by the interposer when it is preloaded; weak, so that without it
// they resolve to null and the marks do nothing.
extern "C" {
__attribute__((weak)) void dqp_heap_watch_begin();
__attribute__((weak)) void dqp_heap_watch_end();
}

namespace dqp::hal {

void heap_watch_begin() {
  if (dqp_heap_watch_begin != nullptr) dqp_heap_watch_begin();
}

void heap_watch_end() {
  if (dqp_heap_watch_end != nullptr) dqp_heap_watch_end();
}

}  // namespace dqp::hal
