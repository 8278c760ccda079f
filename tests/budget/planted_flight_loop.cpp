// Proves the heap budget's reachability check can fail: a program whose
// "flight loop" reaches an allocation two calls down, as a careless change to
// the node would. The check, run on this ELF with the flight loop as its
// root, must report the chain.
#include <cstdio>
#include <memory>

namespace dqp::node {

[[gnu::noinline]] int* make_buffer(int n) { return new int[static_cast<unsigned>(n)](); }

[[gnu::noinline]] int run_flight_loop(int n) {
  std::unique_ptr<int[]> buffer(make_buffer(n));
  return buffer[0];
}

}  // namespace dqp::node

int main(int argc, char**) { return dqp::node::run_flight_loop(argc); }
