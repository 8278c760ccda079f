#pragma once
// The core's PlanExecutor on a planner thread, so the node loop keeps sending
// setpoints while a plan runs. The hand-over is one atomic state word
// (idle -> requested -> running -> done), with release/acquire ordering: the
// job's inputs are written before `requested` is published, its outputs
// before `done`; neither side ever waits on a lock the other holds. The
// thread sleeps on the state word's futex between jobs. It is started
// once, at start-up, as a normal (not real-time) thread: planning is
// background work that the node loop, at SCHED_FIFO, always preempts.
//
// Memory: the thread runs on the stack it is given (the board's
// planner_stack_kb, static in the composition root, so it is counted in the
// node's static RAM); a POSIX thread, not std::thread, whose start-up takes
// the heap. Nothing here allocates.
#include <atomic>
#include <cstddef>
#include <span>

#include <pthread.h>

#include <dqp/mission/plan_job.hpp>

namespace dqp::hal {

class PlanThread final : public PlanExecutor {
 public:
  PlanThread() = default;
  ~PlanThread();
  PlanThread(const PlanThread&) = delete;
  PlanThread& operator=(const PlanThread&) = delete;

  // Starts the thread on `stack` (at least PTHREAD_STACK_MIN bytes, 16-byte
  // aligned). False, with the OS's reason in errno terms, when it cannot.
  [[nodiscard]] bool launch(std::span<std::byte> stack, int& error);
  void start(PlanJob& job) override;
  bool finished() override;
  // Pins the planner thread to a CPU; false when the OS refuses.
  [[nodiscard]] bool pin_to_cpu(int cpu);

 private:
  enum : int { kIdle, kRequested, kRunning, kDone, kStop };
  static void* entry(void* self);
  void run();

  std::atomic<int> state_{kIdle};
  PlanJob* job_ = nullptr;
  pthread_t thread_{};
  bool launched_ = false;
};

}  // namespace dqp::hal
