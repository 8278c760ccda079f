// Proves the heap budget's check of a linked program can fail: a program that
// allocates two calls down from its loop, as a careless change to dqp-node
// would. Its dynamic imports (operator new@GLIBCXX...) must be reported.
#include <memory>

namespace {

[[gnu::noinline]] int* make_buffer(int n) { return new int[static_cast<unsigned>(n)](); }

[[gnu::noinline]] int loop(int n) {
  std::unique_ptr<int[]> buffer(make_buffer(n));
  return buffer[0];
}

}  // namespace

int main(int argc, char**) { return loop(argc); }
