#pragma once
// The core's PlanExecutor on a planner thread, so the node loop keeps sending
// setpoints while a plan runs. The hand-over is one atomic state word
// (idle -> requested -> running -> done), with release/acquire ordering: the
// job's inputs are written before `requested` is published, its outputs
// before `done`; neither side ever waits on a lock the other holds. The
// thread sleeps in std::atomic::wait (a futex) between jobs. It is started
// once, at start-up, as a normal (not real-time) thread: planning is
// background work that the node loop, at SCHED_FIFO, always preempts.
#include <atomic>
#include <thread>

#include "dqp/plan_job.hpp"

namespace dqp::hal {

class PlanThread final : public PlanExecutor {
 public:
  PlanThread();
  ~PlanThread();
  PlanThread(const PlanThread&) = delete;
  PlanThread& operator=(const PlanThread&) = delete;

  void start(PlanJob& job) override;
  bool finished() override;
  // Pins the planner thread to a CPU; false when the OS refuses.
  bool pin_to_cpu(int cpu);

 private:
  enum : int { kIdle, kRequested, kRunning, kDone, kStop };
  void run();

  std::atomic<int> state_{kIdle};
  PlanJob* job_ = nullptr;
  std::thread thread_;
};

}  // namespace dqp::hal
