#include <dqp/planners/q_planner.hpp>

#include <algorithm>
#include <cmath>

#include <dqp/planners/complexity.hpp>
#include <dqp/detmath.hpp>

namespace dqp {

namespace {


}  // namespace

template <int N>
int QPlanner::break_tie(const GridMap& map, int state, int best) const {
  const double top = q_[state][best];
  const double tol = params_.reward_tolerance * std::fabs(top);
  const unsigned tied = within_of<N>(q_[state], top, tol);
  if ((tied & (tied - 1)) == 0) return best;  // `best` alone (mostly): no coordinates needed
  const CellCoord c = map.coord(state);
  int chosen = -1;
  double chosen_d2 = 0.0;
  for (unsigned left = tied; left != 0; left &= left - 1) {  // the tied actions, lowest first
    const int a = std::countr_zero(left);
    const double dx = c.x + moves_.step(a)[0] - goal_.x, dy = c.y + moves_.step(a)[1] - goal_.y, dz = c.z + moves_.step(a)[2] - goal_.z;
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (chosen < 0 || d2 < chosen_d2) {
      chosen = a;
      chosen_d2 = d2;
    }
  }
  return chosen;
}

bool QPlanner::value_changed(double before, double after) const {
  return std::fabs(after - before) > params_.reward_tolerance * std::fabs(after);
}

void QPlanner::configure_for(const GridMap& map) {
  moves_.configure(map, params_.diagonal_moves, params_.gamma, params_.risk_discount ? map.safety().risk_weight : 0.0);
}

int QPlanner::greedy_action(int state) const {
  return for_actions([&](auto n) { return best_action<n>(state); });
}

void QPlanner::update(int state, int action, double reward, int next_state, bool terminal, bool risky_next) {
  for_actions([&](auto n) { td_update<n>(state, action, reward, next_state, terminal, risky_next); });
}

template <int N>
bool QPlanner::td_update(int state, int action, double reward, int next_state, bool terminal, bool risky_next) {
  const double discount = moves_.discount(action, risky_next);
  const double future = terminal ? 0.0 : discount * max_q<N>(next_state);
  const float old = q_[state][action];
  const float written = static_cast<float>(old + params_.alpha * (reward + future - old));
  q_[state][action] = written;
  return std::bit_cast<std::uint32_t>(written) != std::bit_cast<std::uint32_t>(old);
}

void QPlanner::initialise(const GridMap& map, const PlanInput& in, Rng& rng, const std::uint8_t* only) {
  const int goal = map.index(in.goal_cell);
  // Potential: each cell's value on an empty grid, R0 * gamma^(free-space
  // time before the move into the goal), and a move's value its discount
  // times the potential of the cell it leads to: the table the model's
  // backups leave on a map with no obstacle. Optimistic (an obstacle only
  // lowers a value), so greedy training still explores, but towards the goal;
  // never aware of obstacles (that would be a graph search in disguise).
  // Being the model's own free-space value, a sweep changes only the values
  // an obstacle or the risk zone lowers, not every cell of a big map.
  // R0: the table's goal reward when it has one (with sweeping, fixed when
  // the table is made: find_path), else what an episode as long as the
  // start's Manhattan distance earns.
  const CellCoord g = in.goal_cell;
  const bool table_scale = params_.prioritised_sweeping && table_.goal_time() > 0.0;
  const double r0 = params_.max_reward / (table_scale ? table_.goal_time() : cold_goal_time(in));
  const double log_gamma = detmath::log(params_.gamma);
  auto potential = [&](const CellCoord& c) { return r0 * detmath::exp(moves_.free_time_before_goal(c, g) * log_gamma); };
  const GridGeometry& geo = map.geometry();
  // A cold start needs every cell's potential, each up to once per move into
  // it: computed once per cell (an exp each) into the plan's scratch, free
  // until the complexity's flood fill. A warm start re-initialises few cells
  // and computes them per move.
  const bool every_cell = only == nullptr && params_.init == QInit::kPotential;
  if (every_cell)
    for (int z = 0; z < geo.nz; ++z)
      for (int y = 0; y < geo.ny; ++y)
        for (int x = 0; x < geo.nx; ++x)
          scratch_.potential[map.index({x, y, z})] = static_cast<float>(potential({x, y, z}));
  for (int z = 0; z < geo.nz; ++z) {
    for (int y = 0; y < geo.ny; ++y) {
      for (int x = 0; x < geo.nx; ++x) {
        const int cell = map.index({x, y, z});
        if (only != nullptr && only[cell] == 0) continue;
        for (int a = 0; a < moves_.count(); ++a) {
          if (params_.init == QInit::kUniform) {
            q_[cell][a] = static_cast<float>(rng.uniform());
            continue;
          }
          // Sweeping's model of the moves also tells which are blocked: they
          // start at what bumping earns, so training need not find every
          // obstacle by collision.
          if (params_.prioritised_sweeping && !moves_.allowed(cell, a)) {
            q_[cell][a] = static_cast<float>(params_.collision_reward);
            continue;
          }
          const CellCoord next{x + moves_.step(a)[0], y + moves_.step(a)[1], z + moves_.step(a)[2]};
          if (!map.in_bounds(next)) q_[cell][a] = 0.0f;
          else if (moves_.next_of(cell, a) == goal) q_[cell][a] = static_cast<float>(r0);
          else
            q_[cell][a] = static_cast<float>(
                moves_.discount(a, false) * (every_cell ? scratch_.potential[moves_.next_of(cell, a)] : potential(next)));
        }
      }
    }
  }
}

// A collision pays collision_reward (the paper's -1), the goal max_reward / time
// (time in steps: diagonals count sqrt 2), any other move 0.
double QPlanner::reward_of(bool collided, bool terminal, double elapsed) const {
  if (collided) return params_.collision_reward;
  return terminal ? params_.max_reward / elapsed : 0.0;
}

template <int N>
void QPlanner::replay_backward(const GridMap& map, int goal, int steps, double elapsed) {
  const int kept = std::min(steps, static_cast<int>(kMaxEpisodeTrace));
  long long changed = 0;  // added to changed_writes_ once, as in run_episode
  for (int k = steps - 1; k >= steps - kept; --k) {
    const std::uint32_t packed = trace_[static_cast<std::size_t>(k) % kMaxEpisodeTrace];
    const int s = static_cast<int>(packed >> 3);
    const int a = static_cast<int>(packed & 7u);
    // The reward depends on the episode's length only at the goal, which is
    // always the last step: replayed with the length the episode had.
    const Transition t = step(s, a, goal);
    changed += td_update<N>(s, a, reward_of(t.collided, t.terminal, elapsed), t.next, t.terminal, map.risky(t.next));
  }
  changed_writes_ += changed;
  replayed_and_swept_ += kept;
}

void QPlanner::sweep_push(int state, float priority) {
  if (!sweep_.contains(state)) {
    sweep_.push({priority, state});
    return;
  }
  QueuedState& queued = sweep_.entry_of(state);
  if (priority <= queued.priority) return;  // queued already, as high or higher
  queued.priority = priority;
  sweep_.raise(state);
}

int QPlanner::sweep_pop() { return sweep_.pop().state; }

template <int N>
long long QPlanner::sweep_drain(const GridMap& map, int goal, double goal_time, long long budget) {
  // The model's goal reward is the table's, fixed when the table was made,
  // so sweeps settle instead of chasing each episode's.
  const double goal_reward = params_.max_reward / goal_time;
  const auto cells = static_cast<unsigned>(map.cell_count());
  const long long given = budget;
  long long changed = 0;  // added to changed_writes_ once, as in run_episode
  while (!sweep_.empty() && budget > 0) {
    const int s = sweep_pop();
    const double value = max_q<N>(s);
    const double* discounts = moves_.discounts_into(map, s);
    // Every move that leads into s, from the cell it starts in (all of them,
    // so a popped state is never half passed on: the budget may end up to
    // N - 1 below zero). An allowed move from p = s - offset leads into s;
    // p outside the grid's index range has none.
    for (int a = 0; a < N; ++a) {
      const int p = s - moves_.offset(a);
      if (static_cast<unsigned>(p) >= cells || p == goal || !moves_.allowed(p, a)) continue;
      const double target = model_value(discounts, a, s == goal, goal_reward, value);
      const double before = max_q<N>(p);
      const float replaced = q_[p][a];
      const float written = static_cast<float>(target);
      q_[p][a] = written;  // a full backup: the model is deterministic
      changed += std::bit_cast<std::uint32_t>(written) != std::bit_cast<std::uint32_t>(replaced);
      --budget;
      // The new max without a second pass unless the max itself was lowered.
      const double after = written >= before ? written : (replaced < before ? before : max_q<N>(p));
      // Queued by the higher of its old and new value: one that fell from
      // above the start's value may still be drawing the walk (settle stops
      // below it), so what it held up must be lowered too.
      if (value_changed(before, after)) sweep_push(p, static_cast<float>(std::max(before, after)));
    }
  }
  changed_writes_ += changed;
  replayed_and_swept_ += given - budget;  // one backup per unit of the budget
  // What the budget left stays queued for the next sweep: a value that fell
  // and was not yet passed on to the moves into it would leave those moves
  // overrated, and a greedy walk could circle between them.
  return budget;
}

template <int N>
void QPlanner::settle(const GridMap& map, const PlanInput& in, int goal, double goal_time, PlanReport& report) {
  // Until no queued value the greedy walk could meet is left to pass on: a
  // value left stale can keep the walk on a route that is no longer the
  // quickest (docs/q-learning.md).
  // Bounded by the deadline and by max_total_steps backups, training's bound on work.
  constexpr long long kChunk = 64;  // backups between checks of the deadline and the queue's top
  long long left = params_.max_total_steps;
  const int start = map.index(in.start_cell);
  while (!sweep_.empty() && left > 0) {
    if (in.deadline_expired()) {
      report.deadline_cut = true;
      break;
    }
    // The greedy walk climbs from the start's value: what is queued below it
    // cannot draw the walk (in a mission most of it is unknown space).
    if (sweep_.top().priority < max_q<N>(start)) break;
    const long long chunk = std::min(left, kChunk);
    left -= chunk - sweep_drain<N>(map, goal, goal_time, chunk);
  }
  sweep_clear();
}

// One full backup of every allowed move out of `state`, from the model: what
// the rollout does before each greedy step when sweeping is on, so a move the
// sweeps have not reached yet (still at its optimistic start) cannot send
// the walk in circles.
template <int N>
void QPlanner::back_up_moves(const GridMap& map, int state, int goal, double goal_time) {
  for (int a = 0; a < N; ++a) {
    if (!moves_.allowed(state, a)) continue;
    const int next = moves_.next_of(state, a);
    q_[state][a] = static_cast<float>(
        model_value(moves_.discounts_into(map, next), a, next == goal, params_.max_reward / goal_time, max_q<N>(next)));
  }
}

void QPlanner::sweep_clear() {
  sweep_.clear();
}


int QPlanner::goal_distance(const GridMap& map, int start, int goal) {
  std::fill(visited_, visited_ + map.cell_count(), std::uint8_t{0});
  int head = 0, tail = 0;
  std::int32_t* queue = scratch_.queue;
  queue[tail++] = start;
  visited_[start] = 1;
  // Layer by layer: every cell in queue[head, layer_end) is `distance` moves away.
  for (int distance = 0, layer_end = tail; head < tail; ++distance, layer_end = tail) {
    for (; head < layer_end; ++head) {
      const int s = queue[head];
      if (s == goal) return distance;
      for (int a = 0; a < moves_.count(); ++a) {
        if (!moves_.allowed(s, a)) continue;
        const int next = moves_.next_of(s, a);
        if (visited_[next]) continue;
        visited_[next] = 1;
        queue[tail++] = next;
      }
    }
  }
  return -1;
}

template <int N, bool Sweeping>
QPlanner::Episode QPlanner::run_episode(const GridMap& map, const PlanInput& in, Rng& rng, int start, int goal,
                                        Training& tr, PlanReport& report) {
  Episode e;
  int s = start;
  // What the loop carries in locals (registers), written back at its end.
  long long total_steps = tr.total_steps;
  double epsilon = tr.epsilon;
  double elapsed = 0.0, total = 0.0;
  int steps = 0;  // taken
  bool reached = false, explored = false;
  long long changed = 0;  // values whose bits changed, added to changed_writes_ at the end
  while (steps < params_.max_steps_per_episode) {
    if (((steps + 1) & 4095) == 0 && in.deadline_expired()) {
      report.deadline_cut = true;  // this episode is cut short and not counted as stable
      break;
    }
    if (++total_steps > params_.max_total_steps) {
      report.step_cap = true;  // likewise
      break;
    }
    Move move;
    if (rng.uniform() < epsilon) {
      explored = true;
      const int explored_action = static_cast<int>(rng.below(static_cast<std::uint32_t>(N)));
      move = {explored_action, moves_.next_of(s, explored_action)};
    } else {
      move = greedy_move<N>(map, s);
    }
    const int a = move.action;
    // Once epsilon is below the draw's resolution only a draw of exactly 0
    // explores, whatever epsilon is; decaying further only makes it a
    // subnormal number (0.9 times the least one rounds back to it, so it
    // never reaches 0), which x86 multiplies many times slower. So it stops
    // there: the same draws explore as if it went on (for any decay above
    // 0.5; below, it would reach 0).
    if (epsilon > Rng::kUniformResolution) epsilon *= params_.epsilon_decay;
    // The move's outcome (step()) in plain locals: as a Transition, GCC keeps
    // the three packed in one register and unpacks them by masks at every use.
    const bool collided = !moves_.allowed(s, a);
    const int next = collided ? s : move.to;
    const bool terminal = !collided && move.to == goal;
    elapsed += moves_.length(a);
    // The episode's reward (its total is what the dynamic window compares;
    // without sweeping also what the table learns). With sweeping the goal
    // pays what the quickest episode earned (this one if it is quicker), and
    // the table learns its own fixed goal reward (model_goal_time).
    const double reward =
        reward_of(collided, terminal, Sweeping && tr.quickest > 0.0 ? std::min(tr.quickest, elapsed) : elapsed);
    total += reward;
    if constexpr (Sweeping) {
      // Pass a change on at once, so an episode that runs into a dead end
      // learns it is one while it is still in it.
      const double value_before = max_q<N>(s);
      changed += td_update<N>(s, a, reward_of(collided, terminal, model_goal_time()), next, terminal, map.risky(next));
      const double value_after = max_q<N>(s);
      if (value_changed(value_before, value_after)) sweep_push(s, static_cast<float>(std::max(value_before, value_after)));
      sweep_drain<N>(map, goal, model_goal_time(), params_.sweep_backups_per_step);
    } else {
      changed += td_update<N>(s, a, reward, next, terminal, map.risky(next));
    }
    trace_[static_cast<std::size_t>(steps) % kMaxEpisodeTrace] = static_cast<std::uint32_t>(s) * 8u + static_cast<std::uint32_t>(a);
    ++steps;
    s = next;
    reached = terminal;
    if (reached) break;
  }
  e.total = total;
  e.reached = reached;
  e.explored = explored;
  e.steps = steps;
  e.elapsed = elapsed;
  tr.total_steps = total_steps;
  tr.epsilon = epsilon;
  changed_writes_ += changed;
  return e;
}

template <int N>
void QPlanner::learn_from_episode(const GridMap& map, int goal, const Episode& e, Training& tr) {
  if (e.reached && (tr.quickest == 0.0 || e.elapsed < tr.quickest)) tr.quickest = e.elapsed;
  if (params_.backward_replay)
    replay_backward<N>(map, goal, e.steps, params_.prioritised_sweeping && e.reached ? model_goal_time() : e.elapsed);
  if (params_.prioritised_sweeping) sweep_push(goal, static_cast<float>(params_.max_reward));  // its reward may be new
  if (params_.best_episode_fallback && e.reached && (tr.best_elapsed == 0.0 || e.elapsed < tr.best_elapsed)) {
    best_.keep(trace_, kMaxEpisodeTrace, e.steps, goal);
    if (!best_.empty()) tr.best_elapsed = e.elapsed;
  }
}

template <int N>
void QPlanner::train(const GridMap& map, const PlanInput& in, Rng& rng, int start, int goal, int episode_budget,
                     PlanReport& report) {
  best_.clear();
  sweep_clear();
  replayed_and_swept_ = 0;
  repeated_steps_ = 0;
  report.rewards.clear();
  report.converged = false;
  report.deadline_cut = false;
  report.step_cap = false;
  Training tr;
  tr.epsilon = params_.epsilon;
  // Dynamic iterations: W episodes in a row whose rewards agree within the
  // tolerance, the last of them reaching the goal.
  int stable_run = 0;
  double stable_value = 0.0;
  Episode last;
  bool last_left_all_as_it_was = false;
  for (int episode = 0; episode < episode_budget && !report.deadline_cut && !report.step_cap; ++episode) {
    if (in.deadline_expired()) {
      report.deadline_cut = true;
      break;
    }
    if (!(last_left_all_as_it_was && repeat_episode(last, rng, tr))) {
      const LearningState before = learning_state(tr);
      last = params_.prioritised_sweeping ? run_episode<N, true>(map, in, rng, start, goal, tr, report)
                                          : run_episode<N, false>(map, in, rng, start, goal, tr, report);
      if (!last.reached && last.steps == params_.max_steps_per_episode && params_.abandon_at_step_limit) {
        report.abandoned = true;
        break;
      }
      learn_from_episode<N>(map, goal, last, tr);
      // More than one state queued: the sweeps are at work, whatever they wrote.
      last_left_all_as_it_was = params_.repeat_unchanging_episodes && !last.explored && !report.deadline_cut &&
                                !report.step_cap && before.queued <= 1 && learning_state(tr) == before;
    }
    const Episode& e = last;
    (void)report.rewards.push_back(static_cast<float>(e.total));  // episodes <= kMaxEpisodes (the budget's clamp)
    report.episodes = episode + 1;
    if (params_.policy != IterationPolicy::kDynamic) continue;
    const double tol = params_.reward_tolerance * std::max(1.0, std::fabs(stable_value));
    if (stable_run > 0 && std::fabs(e.total - stable_value) <= tol) {
      ++stable_run;
    } else {
      stable_run = 1;
      stable_value = e.total;
    }
    if (e.reached && stable_run >= report.window) {
      report.converged = true;
      break;
    }
  }

  if (params_.prioritised_sweeping) settle<N>(map, in, goal, model_goal_time(), report);
  report.training_steps = std::min(tr.total_steps, params_.max_total_steps);
  report.repeated_steps = repeated_steps_;
  report.q_updates = report.training_steps - repeated_steps_ + replayed_and_swept_;
}

QPlanner::LearningState QPlanner::learning_state(const Training& tr) const {
  LearningState st{tr.epsilon, tr.quickest, tr.best_elapsed, changed_writes_, 0, -1, 0.0f};
  st.queued = sweep_.size();
  if (sweep_.size() == 1) {
    st.queue_top = sweep_.top().state;
    st.top_priority = sweep_.top().priority;
  }
  return st;
}

bool QPlanner::repeat_episode(const Episode& last, Rng& rng, Training& tr) {
  if (last.steps <= 0 || tr.total_steps + last.steps > params_.max_total_steps) return false;
  Rng draws = rng;
  for (int k = 0; k < last.steps; ++k)
    if (draws.uniform() < tr.epsilon) return false;
  rng = draws;
  tr.total_steps += last.steps;
  repeated_steps_ += last.steps;
  return true;
}

Status QPlanner::find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) {
  const GridMap& map = in.map;
  configure_for(map);
  for_actions([&](auto n) { moves_.tabulate<n>(map); });
  goal_ = in.goal_cell;
  const int start = map.index(in.start_cell);
  const int goal = map.index(in.goal_cell);
  const int distance = goal_distance(map, start, goal);
  if (distance < 0) return Status::kNoPath;
  // start, every cell, goal: no path of this many moves fits `raw`.
  if (distance + 3 > static_cast<int>(raw.capacity())) return Status::kCapacityExceeded;

  // With sweeping a table is reused only with its goal time (one a plan
  // without sweeping left has none).
  if (params_.warm_start && table_.possible(map, goal) && (!params_.prioritised_sweeping || table_.goal_time() > 0.0)) {
    // Re-initialise only the cells whose safety flags changed, and the cells
    // next to them (their actions lead into the changed cells), each once.
    table_.mark_changed(map, visited_);
    initialise(map, in, rng, visited_);
  } else {
    // A new table. With sweeping its goal reward is one value, fixed now and
    // kept while the table lives (model_goal_time).
    table_.set_goal_time(params_.prioritised_sweeping ? cold_goal_time(in) : 0.0);
    initialise(map, in, rng, nullptr);
  }

  int episode_budget;
  if (params_.policy == IterationPolicy::kDynamic) {
    const auto cells = static_cast<std::size_t>(map.cell_count());
    report.complexity = compute_complexity(map, in.start, in.goal, obstacles_, {visited_, cells}, {scratch_.queue, cells});
    report.complexity.window_scale = params_.window_scale;
    report.complexity.window_min = params_.window_min;
    report.complexity.window_max = params_.window_max;
    report.window = stability_window(report.complexity.complexity, params_.window_scale, params_.window_min, params_.window_max);
    episode_budget = params_.max_episodes;
  } else {
    report.window = 0;
    episode_budget = params_.fixed_episodes;
  }
  episode_budget = std::clamp(episode_budget, 0, static_cast<int>(kMaxEpisodes));

  for_actions([&](auto n) { train<n>(map, in, rng, start, goal, episode_budget, report); });
  if (report.abandoned) return Status::kNoPath;
  table_.remember(map, goal);
  const Status greedy = for_actions([&](auto n) { return rollout<n>(map, in, raw); });
  if (greedy == Status::kOk || !params_.best_episode_fallback) return greedy;
  report.from_best_episode = true;
  return best_.path(map, in.start, in.goal, raw);
}

template <int N>
Status QPlanner::rollout(const GridMap& map, const PlanInput& in, Vector<Vec3>& raw) {
  raw.clear();
  const int goal = map.index(in.goal_cell);
  std::fill(visited_, visited_ + map.cell_count(), std::uint8_t{0});
  int s = map.index(in.start_cell);
  if (!raw.push_back(in.start) || !raw.push_back(map.cell_center(s))) return Status::kCapacityExceeded;
  visited_[s] = 1;
  const int limit = std::min(params_.max_rollout_steps, map.cell_count());
  for (int step = 0; step < limit && s != goal; ++step) {
    if (params_.prioritised_sweeping) back_up_moves<N>(map, s, goal, table_.goal_time());
    const Move move = greedy_move<N>(map, s);
    // A greedy step into an obstacle or back onto the path would repeat forever.
    if (!moves_.allowed(s, move.action) || visited_[move.to]) return Status::kNoPath;
    visited_[move.to] = 1;
    s = move.to;
    if (!raw.push_back(map.cell_center(s))) return Status::kCapacityExceeded;
  }
  if (s != goal) return Status::kNoPath;
  if (!raw.push_back(in.goal)) return Status::kCapacityExceeded;
  return Status::kOk;
}

}  // namespace dqp
