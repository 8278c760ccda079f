// Composition root for NVIDIA Jetson boards (aarch64: Nano Cortex-A57, Orin Cortex-A78AE).
#include "node.hpp"

int main(int argc, char** argv) {
  return dqp::node::run({"jetson", "NVIDIA Jetson, aarch64"}, argc, argv);
}
