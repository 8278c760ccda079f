// Deliberately allocates and throws: the no-heap check must flag this object.
#include <cstdlib>
#include <stdexcept>
#include <vector>

int planted_allocation(int n) {
  std::vector<int> v(static_cast<std::size_t>(n));
  void* raw = std::malloc(16);
  std::free(raw);
  if (n < 0) throw std::runtime_error("negative");
  return static_cast<int>(v.size());
}
