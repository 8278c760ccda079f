// Composition root for the host board (x86_64 workstation, host-in-the-loop).
#include <dqp/board.hpp>
#include <dqp/target/node.hpp>

int main(int argc, char** argv) {
  return dqp::node::run({dqp::board::kName, dqp::board::kDESCRIPTION}, argc, argv);
}
