#include "dqp/hal/plan_thread.hpp"

#include <pthread.h>
#include <sched.h>

namespace dqp::hal {

PlanThread::PlanThread() : thread_([this] { run(); }) {}

PlanThread::~PlanThread() {
  // A running plan finishes first (it is bounded by its deadline).
  int s = state_.load(std::memory_order_acquire);
  while (s == kRequested || s == kRunning) {
    state_.wait(s, std::memory_order_acquire);
    s = state_.load(std::memory_order_acquire);
  }
  state_.store(kStop, std::memory_order_release);
  state_.notify_all();
  thread_.join();
}

void PlanThread::start(PlanJob& job) {
  job_ = &job;
  state_.store(kRequested, std::memory_order_release);
  state_.notify_all();
}

bool PlanThread::finished() {
  const int s = state_.load(std::memory_order_acquire);
  return s == kDone || s == kIdle;
}

void PlanThread::run() {
  for (;;) {
    int s = state_.load(std::memory_order_acquire);
    while (s != kRequested && s != kStop) {
      state_.wait(s, std::memory_order_acquire);
      s = state_.load(std::memory_order_acquire);
    }
    if (s == kStop) return;
    state_.store(kRunning, std::memory_order_relaxed);
    run_plan_job(*job_);
    state_.store(kDone, std::memory_order_release);
    state_.notify_all();
  }
}

bool PlanThread::pin_to_cpu(int cpu) {
  if (cpu < 0 || cpu >= CPU_SETSIZE) return false;  // CPU_SET beyond the set is undefined
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(thread_.native_handle(), sizeof set, &set) == 0;
}

}  // namespace dqp::hal
