// Proves the run-time heap budget can fail: an allocation inside a watched
// span, which the malloc interposer must count. (Any arguments, such as the
// gtest filter the budget passes to a mission, are ignored.)
#include <cstdio>
#include <vector>

#include <dqp/hal/heap_watch.hpp>

int main() {
  const dqp::hal::HeapWatchScope watched;
  std::vector<int> planted(16, 1);
  std::printf("allocated %zu ints inside a watched span\n", planted.size());
  return 0;
}
