// Composition root for NVIDIA Jetson boards (aarch64: Nano Cortex-A57, Orin Cortex-A78AE).
#include <dqp/board.hpp>
#include <dqp/target/node.hpp>

int main(int argc, char** argv) {
  return dqp::node::run({dqp::board::kName, dqp::board::kDESCRIPTION}, argc, argv);
}
