#pragma once
// Tabular Q-learning path planner (paper Sec. 3.3 and 4.2; Plannie rl.py):
// state = grid cell, 4 actions in 2D (+x -x +y -y), 6 in 3D (+z -z); optionally
// 8 in 2D (the diagonals too).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include <dqp/capacity.hpp>
#include <dqp/indexed_heap.hpp>
#include <dqp/map/obstacle_objects.hpp>
#include <dqp/planners/best_episode.hpp>
#include <dqp/planners/q_moves.hpp>
#include <dqp/planners/q_warm_start.hpp>
#include <dqp/planners/planner.hpp>

namespace dqp {

enum class IterationPolicy { kFixed, kDynamic };
enum class QInit {
  kUniform,    // paper: uniform noise in [0, 1)
  kPotential,  // beyond the paper: obstacle-blind goal-distance potential
};

struct QParams {
  double alpha = 0.9;            // learning rate
  double gamma = 0.9;            // discount
  double epsilon = 0.9;          // initial exploration probability
  double epsilon_decay = 0.9;    // multiplied in at every action (Plannie), not every episode
  double max_reward = 100.0;     // goal reward = max_reward / steps of the episode
  double collision_reward = -1.0;  // obstacle, inflated zone or map edge; the agent stays
  int max_steps_per_episode = 100000;  // Plannie
  int max_episodes = 3000;       // hard cap: every plan ends (Plannie caps training at 3000)
  int max_rollout_steps = 10000;  // greedy rollout after training (Plannie)
  // Every plan ends after at most this many training steps (all episodes
  // together; backward replay adds at most as many again), whatever the map:
  // max_episodes * max_steps_per_episode is 3e8, a minute of futile search
  // where the agent cannot find a long corridor. A few seconds on the host;
  // the largest plan of the paper's worlds (outdoor at 0.25 m, paper mode)
  // trains 10.0 M steps, the budget forest at 0.5 m 1.4 M (docs/q-learning.md).
  long long max_total_steps = 20'000'000;
  // An episode at max_steps_per_episode gives up the whole training and the
  // plan fails, as Plannie does; otherwise the episode alone is cut short.
  bool abandon_at_step_limit = false;
  IterationPolicy policy = IterationPolicy::kDynamic;
  int fixed_episodes = 300;      // for IterationPolicy::kFixed
  // W = clamp(round(window_scale * complexity), window_min, window_max),
  // docs/dynamic-iterations.md. The paper's W is the complexity itself; the
  // recommended learner settles in about a tenth of the paper's episodes.
  double window_scale = 1.0;
  int window_min = 10;
  int window_max = 500;
  double reward_tolerance = 1e-6;  // rewards within this (relative) count as equal
  QInit init = QInit::kUniform;
  bool warm_start = false;       // replans reuse the table, re-initialising what changed
  // After each episode, apply the same one-step updates once more in reverse
  // order (Lin 1992), so the goal reward reaches the start in one episode
  // instead of creeping back one state per episode.
  bool backward_replay = false;
  // Among actions whose values are equal (within reward_tolerance), take the
  // one whose next cell is nearest the goal in a straight line instead of the
  // first one. With 4 or 6 actions every staircase inside the start-goal box
  // has the same number of steps, so a converged table ties them all; the
  // first-index rule (Plannie's argmax) turns that into an L-shaped route.
  bool tie_break_toward_goal = false;
  // 2D only: also the four diagonal moves, which take sqrt(2) steps of time
  // (goal reward and discount) and may not cut an obstacle's corner. With 4
  // moves every staircase between two cells takes the same number of steps,
  // so learning cannot prefer the one that is shorter in metres.
  bool diagonal_moves = false;
  // When the greedy rollout after training fails (training hit its cap before
  // it converged), return the quickest training episode that reached the goal,
  // with its loops cut out: a path the agent really flew, collision-free.
  bool best_episode_fallback = false;
  // Prioritised sweeping (Moore & Atkeson 1993): after each training step,
  // the agent also backs up the moves *into* the states whose value changed,
  // from its map of the moves (which are allowed, where they lead), highest
  // value first, at most sweep_backups_per_step of them; before the greedy
  // rollout, what is still queued down to the start's value (settle). What
  // a step learns spreads to the states around it at once, above all where
  // an optimistic start overrated them (a dead end is known as one while
  // the agent is still in it), so episodes are short and big maps settle in
  // far fewer of them. With it: the goal reward the table learns, in
  // training too, is one value for the whole table (so a slow episode does
  // not mark its own route worse than unexplored ones), fixed when the table
  // is made and kept by its warm starts, and with the potential start, moves
  // the model shows blocked start at the collision reward (the agent need
  // not find each obstacle by bumping into it).
  bool prioritised_sweeping = false;
  int sweep_backups_per_step = 4;
  // A move into a risk-zone cell discounts the future as if it were
  // 1 + SafetyParams::risk_weight moves long (docs/q-learning.md). Not in the
  // paper, whose risk zone is its framework's security module judging the
  // planned trajectory (here: the refinement's risk-weighted pruning cost).
  bool risk_discount = false;

  // An episode that changed nothing is repeated by its draws alone
  // (QPlanner::repeat_episode): the same decisions, bit for bit, in every
  // mode; off only to compare against.
  bool repeat_unchanging_episodes = true;
  // Exactly the paper / Plannie algorithm: no cap of ours on the training's
  // steps (Plannie's own: 3000 episodes of 100,000 steps), and an episode at
  // its step limit ends the training (docs/q-learning.md, paper mode).
  static QParams paper() {
    QParams p;
    p.max_total_steps = static_cast<long long>(p.max_episodes) * p.max_steps_per_episode;
    p.abandon_at_step_limit = true;
    return p;
  }
  // The mode that measures best (docs/results.md): informed potential + warm start.
  static QParams recommended() {
    QParams p;
    p.init = QInit::kPotential;
    p.warm_start = true;
    p.backward_replay = true;
    p.tie_break_toward_goal = true;
    p.diagonal_moves = true;
    p.best_episode_fallback = true;
    p.prioritised_sweeping = true;
    p.risk_discount = true;
    p.window_scale = 0.2;
    p.window_min = 10;
    return p;
  }
};

class QPlanner final : public Planner {
 public:
  static constexpr int kMaxActions = QMoves::kMaxActions;

  QParams& params() { return params_; }
  const QParams& params() const { return params_; }
  const char* name() const override { return params_.policy == IterationPolicy::kDynamic ? "dynamic-q" : "fixed-q"; }
  Status find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) override;
  std::size_t static_bytes() const override { return sizeof(*this); }

  // Forget the table: the next plan starts from scratch even with warm start.
  void reset() { table_.forget(); }
  float q(int state, int action) const { return q_[state][action]; }

  // One standard one-step Q-learning update (exposed for hand-checked tests):
  // Q(s,a) += alpha * (r + g * max_a' Q(s',a') - Q(s,a)); terminal: no future
  // term; g = gamma^(move length in steps * (1 + risk_weight if s' is in the
  // risk zone)), which is plain gamma for an axis move in free space. The risk
  // zone is a penalty by discount, not a negative reward: a negative reward
  // would make an endless loop in open space (value 0) look better than a
  // long route to the goal.
  void update(int state, int action, double reward, int next_state, bool terminal, bool risky_next = false);
  int action_count() const { return moves_.count(); }
  // The action the table prefers in `state` (the first of equal values), for tests.
  int greedy_action(int state) const;
  void set_q(int state, int action, float value) { q_[state][action] = value; }
  void configure_for(const GridMap& map);

 private:
  // f(std::integral_constant<int, N>) for the plan's action count N: the hot
  // code (training, sweeps, rollout) is written for a count known at compile
  // time, so its loops over a row unroll and its offsets and discounts stay in
  // registers. The branch is the same for a whole plan.
  template <class F>
  decltype(auto) for_actions(F&& f) const {
    switch (moves_.count()) {
      case 8: return f(std::integral_constant<int, 8>{});
      case 6: return f(std::integral_constant<int, 6>{});
      default: return f(std::integral_constant<int, 4>{});
    }
  }
  // A row's max and the first action that has it (Plannie's argmax: the first
  // index wins ties). They run at every training step and sweep backup, most
  // of a plan's instructions, and comparisons of learnt values are what a
  // branch predictor guesses worst. So a fixed tree with no branch: maxss for
  // the value, the action picked by a mask (a `?:` on it, or a scan, GCC
  // makes branches or a serial chain: paper mode 90 -> 68 M steps/s). On ties
  // the earlier half wins, so the value is the first maximum's bits (+0 and
  // -0 included) and the action the first maximum's, as a left-to-right scan
  // with `>` gives.
  // The tree carries each action's `tag` with it: the action itself, or for a
  // training step the action and its move packed (QMoves::tag), so the next
  // cell is known as soon as the action, with no load after the compares.
  struct RowBest {
    float top;
    int tag;
  };
  template <int N, int First = 0, class Tag>
  static RowBest row_best(const float* q, const Tag& tag) {
    if constexpr (N == 1) {
      return {q[First], tag(First)};
    } else {
      const RowBest early = row_best<N / 2, First>(q, tag), late = row_best<N - N / 2, First + N / 2>(q, tag);
      const bool late_wins = late.top > early.top;
      const int pick = -static_cast<int>(late_wins);  // all ones when the later half wins
      return {late_wins ? late.top : early.top, early.tag ^ ((early.tag ^ late.tag) & pick)};
    }
  }
  static constexpr auto kActionTag = [](int a) { return a; };
  template <int N>
  int best_action(int state) const { return row_best<N>(q_[state], kActionTag).tag; }
  template <int N>
  double max_q(int state) const { return row_best<N>(q_[state], kActionTag).top; }
  // The move the agent makes greedily (best_action, or the tie-break rule):
  // the action and the cell it leads to (when it is allowed).
  struct Move {
    int action;
    int to;
  };
  template <int N>
  Move greedy_move(const GridMap& map, int state) const {
    if (params_.tie_break_toward_goal) {
      const int a = break_tie<N>(map, state, best_action<N>(state));
      return {a, moves_.next_of(state, a)};
    }
    const int tag = row_best<N>(q_[state], [this](int a) { return moves_.tag(a); }).tag;
    return {tag & 7, state + (tag >> 3)};
  }
  // Bit a set: |q[a] - top| <= tol.
  template <int N>
  static unsigned within_of(const float* q, double top, double tol) {
    unsigned within = 0;
    for (int a = 0; a < N; ++a) within |= static_cast<unsigned>(std::fabs(q[a] - top) <= tol) << a;
    return within;
  }
  // Among the actions whose values equal the best's (within
  // reward_tolerance), the one whose next cell is nearest the goal.
  template <int N>
  int break_tie(const GridMap& map, int state, int best) const;
  // A full backup of `action` into a cell from the model (the sweeps and the
  // rollout's look-ahead): the goal reward, or the cell's value (`next_value`,
  // its max) discounted for the move (`discounts`: QMoves::discounts_into the cell).
  double model_value(const double* discounts, int action, bool next_is_goal, double goal_reward,
                     double next_value) const {
    return next_is_goal ? goal_reward : discounts[action] * next_value;
  }
  // Whether a state's value moved from `before` to `after` by more than
  // reward_tolerance (relative): then the moves into it are queued for a sweep.
  bool value_changed(double before, double after) const;
  // update for the plan's action count N.
  template <int N>
  // Returns whether the value's bits changed (counted in changed_writes_ by the caller).
  bool td_update(int state, int action, double reward, int next_state, bool terminal, bool risky_next);
  // Sets the Q-values of every cell, or of the cells marked in `only` (one
  // byte per cell), to their initial values (params_.init).
  void initialise(const GridMap& map, const PlanInput& in, Rng& rng, const std::uint8_t* only);
  // The episodes (until the budget, convergence, the deadline or the step
  // cap), then the sweeps' settle: the table the greedy rollout follows.
  template <int N>
  void train(const GridMap& map, const PlanInput& in, Rng& rng, int start, int goal, int episode_budget,
             PlanReport& report);
  // What training carries from one episode to the next.
  struct Training {
    double epsilon = 0.0;
    long long total_steps = 0;
    double quickest = 0.0;     // the shortest time of an episode that reached the goal, 0: none yet
    double best_elapsed = 0.0;  // of the kept best episode
  };
  struct Episode {
    double total = 0.0;    // reward
    bool reached = false;
    bool explored = false;  // some step took the exploring draw
    int steps = 0;
    double elapsed = 0.0;  // episode time in steps (equals the step count without diagonals)
  };
  // All that decides how the next episode runs, but for the random draws:
  // when an episode and what it learnt leave it as it found it (no Q-value
  // changed a bit, epsilon at its floor, at most the goal queued), the next
  // episode walks the same steps and changes nothing either, unless one of
  // its draws explores.
  struct LearningState {
    double epsilon, quickest, best_elapsed;
    long long changed_writes;
    int queued, queue_top;  // the sweep queue's size, and its one state
    float top_priority;
    friend bool operator==(const LearningState&, const LearningState&) = default;
  };
  LearningState learning_state(const Training& tr) const;
  // With sweeping, the time the model's goal reward (max_reward / it) pays
  // for, in the sweeps, the replay and training's own updates: the table's,
  // fixed when the table was made (find_path) and kept by its warm starts.
  // The greedy walk does not depend on that scale, but every value does: a
  // goal reward taken from a plan's episodes (quicker from nearer the goal)
  // would have to be swept into every cell while the agent walks in a
  // half-rescaled table.
  double model_goal_time() const { return table_.goal_time(); }
  // A new table's goal time: the start's Manhattan distance in cells, at least 1.
  static double cold_goal_time(const PlanInput& in) { return std::max(1, manhattan_distance(in.start_cell, in.goal_cell)); }
  // The episode `last` once more, when learning_state was the same before and
  // after it: only its draws are made, and if none of them explores, the
  // steps are counted (report.repeated_steps) and true returned; otherwise
  // the draws are taken back, nothing has changed, and false returned. The
  // converged episodes a dynamic window asks for cost a draw a step.
  bool repeat_episode(const Episode& last, Rng& rng, Training& tr);
  // One episode from `start`, learning as it goes; it stops at the goal, at
  // max_steps_per_episode, or with report.deadline_cut or report.step_cap.
  // Sweeping: params_.prioritised_sweeping, fixed for the plan (paper mode's
  // loop carries none of the sweeps' work).
  template <int N, bool Sweeping>
  Episode run_episode(const GridMap& map, const PlanInput& in, Rng& rng, int start, int goal, Training& tr,
                      PlanReport& report);
  // After an episode: the replay backwards, the goal's sweep, the best episode.
  template <int N>
  void learn_from_episode(const GridMap& map, int goal, const Episode& e, Training& tr);
  template <int N>
  Status rollout(const GridMap& map, const PlanInput& in, Vector<Vec3>& raw);
  // Breadth-first flood over the cells the agent may enter: the fewest moves
  // from start to goal, or -1 when the goal is cut off. Used only to refuse
  // early (no path at all, or none that fits kMaxPath); it never guides the
  // learning.
  int goal_distance(const GridMap& map, int start, int goal);
  // The move the agent makes from `state` with `action`: the next state (the
  // same one after a collision) and the reward, exactly as in training.
  struct Transition {
    int next;
    bool collided;
    bool terminal;
  };
  Transition step(int state, int action, int goal) const { return step(state, {action, moves_.next_of(state, action)}, goal); }
  Transition step(int state, Move move, int goal) const {
    if (!moves_.allowed(state, move.action)) return {state, true, false};
    return {move.to, false, move.to == goal};
  }
  double reward_of(bool collided, bool terminal, double elapsed) const;
  template <int N>
  void replay_backward(const GridMap& map, int goal, int steps, double elapsed);
  // Prioritised sweeping: backs up the moves into what is queued, highest
  // value first, at most `budget` backups; `goal_time`: the table's (the
  // goal reward is max_reward / goal_time); returns the budget left, which
  // may be below zero by less than one state's moves (what it could not
  // reach stays queued).
  template <int N>
  long long sweep_drain(const GridMap& map, int goal, double goal_time, long long budget);
  // Before the greedy rollout: drains the queue down to the start's value
  // (or to the end), unless the deadline expires first (then
  // report.deadline_cut) or max_total_steps backups are spent.
  template <int N>
  void settle(const GridMap& map, const PlanInput& in, int goal, double goal_time, PlanReport& report);
  void sweep_clear();
  template <int N>
  void back_up_moves(const GridMap& map, int state, int goal, double goal_time);
  void sweep_push(int state, float priority);
  int sweep_pop();

  QParams params_{};
  QMoves moves_;  // the plan's action set and which moves each cell allows
  CellCoord goal_{};           // of the current plan, for the tie-break
  float q_[kMaxCells][kMaxActions]{};
  // Warm start: the map the table was trained on.
  QWarmStart table_;  // what the table was trained on (warm starts)
  // Scratch of the flood fills: the goal's reachability, the rollout's loop
  // check and the obstacle objects of the complexity (one after the other).
  std::uint8_t visited_[kMaxCells]{};
  // One plan's cell-sized scratch, used in turn and never by two at once: the
  // flood fills' queue (goal_distance, then compute_complexity), and between
  // them a cold start's potential of every cell (initialise). Each writes what
  // it reads.
  union CellScratch {
    std::int32_t queue[kMaxCells]{};
    float potential[kMaxCells];
  } scratch_;
  ObstacleObjects obstacles_;  // the dynamic window's obstacles (compute_complexity)
  // The last kMaxEpisodeTrace (state, action) pairs of the current episode,
  // packed as state * 8 + action, in a ring.
  std::uint32_t trace_[kMaxEpisodeTrace]{};
  BestEpisode best_;  // of the current plan (best_episode_fallback)
  // Prioritised sweeping's queue: states by priority (their value), the
  // highest first; the priority is kept beside the state, so sifting reads
  // one array.
  struct QueuedState {
    float priority;
    std::int32_t state;
  };
  struct StateKey {
    int operator()(const QueuedState& q) const { return q.state; }
  };
  struct HigherPriority {
    static constexpr bool kPickWithoutBranch = true;  // one float compare (IndexedHeap)
    bool operator()(const QueuedState& a, const QueuedState& b) const { return a.priority > b.priority; }
  };
  IndexedHeap<QueuedState, kMaxCells, StateKey, HigherPriority> sweep_;
  long long replayed_and_swept_ = 0;  // this plan's Q-values written besides the training steps
  long long repeated_steps_ = 0;      // this plan's training steps in repeated episodes
  long long changed_writes_ = 0;      // Q-value writes that changed the value's bits (training, replay, sweeps)
};

}  // namespace dqp
