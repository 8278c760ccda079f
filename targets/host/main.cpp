// Composition root for the host board (x86_64 workstation, host-in-the-loop).
#include "node.hpp"

int main(int argc, char** argv) {
  return dqp::node::run({"host", "x86_64 workstation"}, argc, argv);
}
