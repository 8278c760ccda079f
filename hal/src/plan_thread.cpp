#include <dqp/hal/plan_thread.hpp>

#include <linux/futex.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <climits>

namespace dqp::hal {

namespace {

// The futex behind the state word, called directly: std::atomic::wait may
// throw std::system_error on an unexpected futex error, and the planner
// thread must not throw. A spurious or interrupted wake is harmless (every
// caller re-reads the state).
static_assert(sizeof(std::atomic<int>) == sizeof(int), "the state word must be a plain int for the futex");

void wait_while(std::atomic<int>& word, int value) {
  ::syscall(SYS_futex, reinterpret_cast<int*>(&word), FUTEX_WAIT_PRIVATE, value, nullptr, nullptr, 0);
}

void wake_all(std::atomic<int>& word) {
  ::syscall(SYS_futex, reinterpret_cast<int*>(&word), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
}

}  // namespace

bool PlanThread::launch(std::span<std::byte> stack, int& error) {
  pthread_attr_t attr;
  error = ::pthread_attr_init(&attr);
  if (error != 0) return false;
  error = ::pthread_attr_setstack(&attr, stack.data(), stack.size());
  if (error == 0) error = ::pthread_create(&thread_, &attr, &PlanThread::entry, this);
  ::pthread_attr_destroy(&attr);
  launched_ = error == 0;
  return launched_;
}

PlanThread::~PlanThread() {
  if (!launched_) return;
  // A running plan finishes first (it is bounded by its deadline).
  int s = state_.load(std::memory_order_acquire);
  while (s == kRequested || s == kRunning) {
    wait_while(state_, s);
    s = state_.load(std::memory_order_acquire);
  }
  state_.store(kStop, std::memory_order_release);
  wake_all(state_);
  ::pthread_join(thread_, nullptr);
}

void PlanThread::start(PlanJob& job) {
  job_ = &job;
  state_.store(kRequested, std::memory_order_release);
  wake_all(state_);
}

bool PlanThread::finished() {
  const int s = state_.load(std::memory_order_acquire);
  return s == kDone || s == kIdle;
}

void* PlanThread::entry(void* self) {
  static_cast<PlanThread*>(self)->run();
  return nullptr;
}

void PlanThread::run() {
  for (;;) {
    int s = state_.load(std::memory_order_acquire);
    while (s != kRequested && s != kStop) {
      wait_while(state_, s);
      s = state_.load(std::memory_order_acquire);
    }
    if (s == kStop) return;
    state_.store(kRunning, std::memory_order_relaxed);
    run_plan_job(*job_);
    state_.store(kDone, std::memory_order_release);
    wake_all(state_);
  }
}

bool PlanThread::pin_to_cpu(int cpu) {
  if (!launched_ || cpu < 0 || cpu >= CPU_SETSIZE) return false;  // CPU_SET beyond the set is undefined
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return ::pthread_setaffinity_np(thread_, sizeof set, &set) == 0;
}

}  // namespace dqp::hal
