#include <dqp/mission/plan_job.hpp>

namespace dqp {

void run_plan_job(PlanJob& job) {
  const std::int64_t t0 = job.clock ? job.clock->now_ns() : 0;
  job.status = Status::kStartInvalid;
  job.attempts = 0;
  job.used_start = 0;
  job.deadline_cut = false;
  for (int attempt = 0; attempt < job.max_attempts; ++attempt) {
    ++job.attempts;
    Status st = Status::kStartInvalid;
    for (std::size_t k = 0; k < job.start_count && st == Status::kStartInvalid; ++k) {
      st = plan_path(*job.planner, *job.refiner, *job.map, job.starts[k], job.goal, job.seed + attempt, job.refine,
                     *job.out, &job.deadline);
      job.used_start = k;
    }
    job.status = st;
    job.deadline_cut = job.deadline_cut || job.out->report.deadline_cut;
    // Another seed helps only a search that ran to its caps without a path.
    if (st != Status::kNoPath || job.deadline.expired()) break;
  }
  job.plan_ms = job.clock ? static_cast<double>(job.clock->now_ns() - t0) * 1e-6 : 0.0;
}

}  // namespace dqp
