#include <dqp/planners/best_episode.hpp>

namespace dqp {

void BestEpisode::clear() {
  for (const std::int32_t cell : cells_) place_[cell] = 0;
  cells_.clear();
}

// Back on a cell already kept: the loop since is cut. False when the cells
// no longer fit.
bool BestEpisode::visit(int cell) {
  if (place_[cell] != 0) {
    while (static_cast<int>(cells_.size()) > place_[cell]) {
      place_[cells_.back()] = 0;
      cells_.pop_back();
    }
    return true;
  }
  if (!cells_.push_back(cell)) return false;
  place_[cell] = static_cast<std::int32_t>(cells_.size());
  return true;
}

void BestEpisode::keep(const std::uint32_t* trace, std::size_t trace_capacity, int steps, int goal) {
  clear();
  if (steps > static_cast<int>(trace_capacity)) return;  // its beginning is gone from the ring
  bool ok = true;
  for (int k = 0; k < steps && ok; ++k) ok = visit(static_cast<int>(trace[static_cast<std::size_t>(k)] >> 3));
  if (ok) ok = visit(goal);
  if (!ok) clear();  // longer than a path can be: forget it
}

Status BestEpisode::path(const GridMap& map, const Vec3& start, const Vec3& goal, Vector<Vec3>& raw) const {
  raw.clear();
  if (cells_.empty()) return Status::kNoPath;
  if (!raw.push_back(start)) return Status::kCapacityExceeded;
  for (const std::int32_t cell : cells_)
    if (!raw.push_back(map.cell_center(cell))) return Status::kCapacityExceeded;
  if (!raw.push_back(goal)) return Status::kCapacityExceeded;
  return Status::kOk;
}

}  // namespace dqp
