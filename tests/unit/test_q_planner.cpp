#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <dqp/planners/planning.hpp>
#include <dqp/planners/q_planner.hpp>
#include "test_helpers.hpp"

namespace dqp {

using test::make_map;
using test::occupy;

namespace {

struct Fixture {
  std::unique_ptr<PlannerSet> planners = std::make_unique<PlannerSet>();
  std::unique_ptr<PlanOutput> out = std::make_unique<PlanOutput>();
  Status plan(const GridMap& map, const Vec3& s, const Vec3& g, std::uint64_t seed, const RefineParams& r = {}) {
    return plan_path(planners->q, planners->refiner, map, s, g, seed, r, *out);
  }
};

}  // namespace

TEST(QPlanner, OneStepUpdateMatchesHandComputation) {
  auto map = make_map(3, 1);
  map->update_layers();
  auto q = std::make_unique<QPlanner>();
  q->configure_for(*map);
  for (int s = 0; s < 3; ++s)
    for (int a = 0; a < 4; ++a) q->set_q(s, a, 0.0f);
  q->set_q(0, 0, 0.5f);
  q->set_q(1, 2, 0.8f);  // max over next state's actions is 0.8
  q->set_q(1, 1, 0.3f);
  // Q = 0.5 + 0.9 * (0 + 0.9 * 0.8 - 0.5) = 0.698
  q->update(0, 0, 0.0, 1, false);
  EXPECT_NEAR(q->q(0, 0), 0.698, 1e-6);
  // Collision: r = -1, the agent stays: Q = 0.698 + 0.9 * (-1 + 0.9 * 0.698 - 0.698) = 0.0351...
  q->update(0, 0, -1.0, 0, false);
  EXPECT_NEAR(q->q(0, 0), 0.698 + 0.9 * (-1.0 + 0.9 * 0.698 - 0.698), 1e-6);
  // Terminal (goal reached in 4 steps): no future term, Q = 0.8 + 0.9 * (25 - 0.8).
  q->update(1, 2, 100.0 / 4, 2, true);
  EXPECT_NEAR(q->q(1, 2), 0.8 + 0.9 * (25.0 - 0.8), 1e-5);
}

// The max in the update is over every action of the row, whichever holds it,
// for each action set a plan can have (4 axis moves, 8 with the diagonals, 6
// in 3D): the hot code is compiled per action count (QPlanner::for_actions).
TEST(QPlanner, UpdateTakesTheMaxOverEveryActionOfEachActionSet) {
  struct Case {
    int nz;
    bool diagonal;
    int actions;
  };
  for (const Case c : {Case{1, false, 4}, Case{1, true, 8}, Case{3, false, 6}}) {
    auto map = make_map(3, 3, c.nz);
    map->update_layers();
    auto q = std::make_unique<QPlanner>();
    q->params().diagonal_moves = c.diagonal;
    q->configure_for(*map);
    ASSERT_EQ(q->action_count(), c.actions);
    for (int best = 0; best < c.actions; ++best) {
      for (int a = 0; a < c.actions; ++a) q->set_q(1, a, a == best ? 0.5f : -1.0f);
      q->set_q(0, 0, 0.0f);
      q->update(0, 0, 0.0, 1, false);  // Q = 0 + 0.9 * (0 + 0.9 * 0.5 - 0)
      EXPECT_NEAR(q->q(0, 0), 0.405, 1e-6) << c.actions << " actions, max at " << best;
    }
  }
}

TEST(QPlanner, GoalRewardIsMaxRewardOverSteps) {
  auto map = make_map(5, 1);
  map->update_layers();
  Fixture f;
  QParams& p = f.planners->q.params();
  p = QParams::paper();
  p.epsilon = 0.0;  // greedy from the first step
  p.init = QInit::kPotential;
  p.policy = IterationPolicy::kFixed;
  p.fixed_episodes = 1;
  ASSERT_EQ(f.plan(*map, {0.5, 0.5, 0}, {4.5, 0.5, 0}, 1), Status::kOk);
  ASSERT_EQ(f.out->report.rewards.size(), 1u);
  EXPECT_FLOAT_EQ(f.out->report.rewards[0], 100.0f / 4);
}

TEST(QPlanner, CollisionCostsOneAndTheAgentStays) {
  auto map = make_map(3, 3, 1, 1.0, 0.4, 0.0);
  occupy(*map, 1, 1);
  map->update_layers();
  Fixture f;
  QParams& p = f.planners->q.params();
  p.epsilon = 0.0;
  p.init = QInit::kPotential;  // points straight at the obstacle first
  p.policy = IterationPolicy::kFixed;
  p.fixed_episodes = 1;
  // The path the agent flew (one episode of plain Q-learning need not leave
  // a table whose greedy walk reaches the goal).
  p.best_episode_fallback = true;
  ASSERT_EQ(f.plan(*map, {0.5, 1.5, 0}, {2.5, 1.5, 0}, 3), Status::kOk);
  const float r = f.out->report.rewards[0];
  // k bumps (-1 each, no progress) then the 4-step detour: -k + 100 / (k + 4).
  bool matches = false;
  for (int k = 1; k < 10; ++k) matches = matches || std::fabs(r - (-k + 100.0f / (k + 4))) < 1e-4f;
  EXPECT_TRUE(matches) << r;
  for (const Vec3& v : f.out->raw) {
    CellCoord c;
    ASSERT_TRUE(map->world_to_cell(v, c));
    EXPECT_FALSE(c == (CellCoord{1, 1, 0}));
  }
}

// With sweeping, the potential start knows the map's blocked moves: the
// agent goes round the obstacle at once, and the blocked move keeps the
// collision reward (it is never tried, and never backed up).
TEST(QPlanner, SweepingStartsBlockedMovesAtTheCollisionReward) {
  auto map = make_map(3, 3, 1, 1.0, 0.4, 0.0);
  occupy(*map, 1, 1);
  map->update_layers();
  Fixture f;
  QParams& p = f.planners->q.params();
  p.epsilon = 0.0;
  p.init = QInit::kPotential;
  p.prioritised_sweeping = true;
  p.sweep_backups_per_step = 100;  // one episode: enough backups to settle the optimistic start
  p.policy = IterationPolicy::kFixed;
  p.fixed_episodes = 1;
  ASSERT_EQ(f.plan(*map, {0.5, 1.5, 0}, {2.5, 1.5, 0}, 3), Status::kOk);
  EXPECT_FLOAT_EQ(f.out->report.rewards[0], 100.0f / 4);  // the 4-step detour, no bump
  EXPECT_FLOAT_EQ(f.planners->q.q(map->index({0, 1, 0}), 0), -1.0f);  // +x from (0, 1) is the obstacle
}

// A sweep backs up every move into the states an episode changed, with full
// backups of the map's model, until nothing changes: after one episode the
// whole corridor holds the discounted goal reward, Q(x, +x) = Q(7, +x) *
// gamma^(7 - x), which one episode of Q-learning updates (alpha 0.9) alone does not reach.
TEST(QPlanner, SweepingLeavesTheCorridorAtItsFixedPointAfterOneEpisode) {
  auto map = make_map(9, 1, 1, 1.0, 0.4, 0.0);
  map->update_layers();
  for (const bool sweeping : {true, false}) {
    Fixture f;
    QParams& p = f.planners->q.params();
    p.epsilon = 0.0;
    p.init = QInit::kUniform;
    p.backward_replay = true;
    p.prioritised_sweeping = sweeping;
    p.sweep_backups_per_step = 100;
    p.policy = IterationPolicy::kFixed;
    p.fixed_episodes = 1;
    ASSERT_EQ(f.plan(*map, {4.5, 0.5, 0}, {8.5, 0.5, 0}, 1), Status::kOk);
    const QPlanner& q = f.planners->q;
    const double into_goal = q.q(7, 0);
    ASSERT_GT(into_goal, 1.0);
    double worst = 0.0;
    for (int x = 0; x < 7; ++x) worst = std::max(worst, std::fabs(q.q(x, 0) / (into_goal * std::pow(0.9, 7 - x)) - 1.0));
    if (sweeping) EXPECT_LT(worst, 1e-5);
    else EXPECT_GT(worst, 1e-2);
  }
}

// The potential start is the table the model's backups leave on a map with
// no obstacle: every move's value is its discount times the best value of
// the cell it leads to (the goal reward for a move into the goal), so a
// sweep has nothing to change there. With the diagonals (octile time) and
// with the axis moves (Manhattan).
TEST(QPlanner, ThePotentialIsTheModelsOwnValueOnAnEmptyMap) {
  auto map = make_map(17, 11, 1, 1.0, 0.4, 0.0);
  map->update_layers();
  for (const bool diagonal : {true, false}) {
    Fixture f;
    QParams& p = f.planners->q.params();
    p = QParams::recommended();
    p.diagonal_moves = diagonal;
    p.policy = IterationPolicy::kFixed;
    p.fixed_episodes = 0;  // the table as initialised, and the rollout's own backups on its way
    (void)f.plan(*map, {2.5, 8.5, 0}, {13.5, 3.5, 0}, 1);
    const QPlanner& q = f.planners->q;
    const int goal = map->index({13, 3, 0});
    const double goal_reward = q.q(map->index({12, 3, 0}), 0);  // +x into the goal
    ASSERT_GT(goal_reward, 1.0);
    double worst = 0.0;
    for (int cell = 0; cell < map->cell_count(); ++cell) {
      if (cell == goal) continue;
      const CellCoord c = map->coord(cell);
      for (int a = 0; a < q.action_count(); ++a) {
        const int dx = a == 0 || a == 4 || a == 5 ? 1 : (a == 1 || a == 6 || a == 7 ? -1 : 0);
        const int dy = a == 2 || a == 4 || a == 6 ? 1 : (a == 3 || a == 5 || a == 7 ? -1 : 0);
        const CellCoord n{c.x + dx, c.y + dy, 0};
        if (!map->in_bounds(n)) continue;
        const int next = map->index(n);
        double model = goal_reward;
        if (next != goal) {
          double best = 0.0;
          for (int b = 0; b < q.action_count(); ++b) best = std::max(best, static_cast<double>(q.q(next, b)));
          model = std::pow(0.9, dx != 0 && dy != 0 ? std::sqrt(2.0) : 1.0) * best;
        }
        worst = std::max(worst, std::fabs(q.q(cell, a) / model - 1.0));
      }
    }
    EXPECT_LT(worst, 1e-6) << (diagonal ? "8 moves" : "4 moves");
  }
}

// Repeating an episode that changed nothing by its draws alone decides
// exactly what running it would: the same path, rewards and table, in the
// recommended mode, in the paper's, and with an epsilon that never decays
// (so that repeated episodes meet exploring draws), with fewer values computed.
TEST(QPlanner, RepeatedEpisodesDecideExactlyWhatRunningThemWould) {
  auto map = make_map(24, 24);
  Rng boxes(4);
  test::scatter_boxes(*map, boxes, 30, {1, 1, 0}, {22, 22, 0});
  QParams exploring = QParams::recommended();
  exploring.epsilon = 0.01;
  exploring.epsilon_decay = 1.0;
  for (const QParams& mode : {QParams::recommended(), QParams::paper(), exploring}) {
    const bool paper = !mode.prioritised_sweeping;
    Fixture run, repeat;
    for (Fixture* f : {&run, &repeat}) {
      f->planners->q.params() = mode;
      f->planners->q.params().repeat_unchanging_episodes = f == &repeat;
    }
    ASSERT_EQ(run.plan(*map, {1.5, 1.5, 0}, {22.5, 22.5, 0}, 3), Status::kOk);
    ASSERT_EQ(repeat.plan(*map, {1.5, 1.5, 0}, {22.5, 22.5, 0}, 3), Status::kOk);
    const PlanReport &a = run.out->report, &b = repeat.out->report;
    EXPECT_EQ(a.repeated_steps, 0);
    EXPECT_GT(b.repeated_steps, 0) << (paper ? "paper" : "recommended") << " epsilon " << mode.epsilon;  // exercised
    EXPECT_LT(b.q_updates, a.q_updates);
    EXPECT_EQ(a.training_steps, b.training_steps);
    ASSERT_EQ(a.episodes, b.episodes);
    for (int i = 0; i < a.episodes; ++i) ASSERT_EQ(a.rewards[i], b.rewards[i]) << "episode " << i;
    ASSERT_EQ(run.out->raw.size(), repeat.out->raw.size());
    for (std::size_t i = 0; i < run.out->raw.size(); ++i) EXPECT_EQ(run.out->raw[i], repeat.out->raw[i]);
    int differ = 0;
    for (int cell = 0; cell < map->cell_count(); ++cell)
      for (int act = 0; act < run.planners->q.action_count(); ++act)
        differ += run.planners->q.q(cell, act) != repeat.planners->q.q(cell, act);
    EXPECT_EQ(differ, 0);
  }
}

TEST(QPlanner, SameSeedSamePathOtherSeedOtherTraining) {
  auto map = make_map(15, 15);
  Rng rng(5);
  test::scatter_boxes(*map, rng, 12, {1, 1, 0}, {13, 13, 0});
  Fixture a, b, c;
  for (Fixture* f : {&a, &b, &c}) f->planners->q.params() = QParams::paper();
  ASSERT_EQ(a.plan(*map, {1.5, 1.5, 0}, {13.5, 13.5, 0}, 11), Status::kOk);
  ASSERT_EQ(b.plan(*map, {1.5, 1.5, 0}, {13.5, 13.5, 0}, 11), Status::kOk);
  ASSERT_EQ(c.plan(*map, {1.5, 1.5, 0}, {13.5, 13.5, 0}, 12), Status::kOk);
  ASSERT_EQ(a.out->raw.size(), b.out->raw.size());
  for (std::size_t i = 0; i < a.out->raw.size(); ++i) EXPECT_EQ(a.out->raw[i], b.out->raw[i]);
  EXPECT_EQ(a.out->report.episodes, b.out->report.episodes);
  bool rewards_differ = a.out->report.episodes != c.out->report.episodes;
  for (std::size_t i = 0; i < std::min(a.out->report.rewards.size(), c.out->report.rewards.size()); ++i)
    rewards_differ = rewards_differ || a.out->report.rewards[i] != c.out->report.rewards[i];
  EXPECT_TRUE(rewards_differ);
}

TEST(QPlanner, DynamicStopsAfterWStableEpisodesWithinTheCap) {
  auto map = make_map(20, 20);
  Rng rng(9);
  test::scatter_boxes(*map, rng, 20, {1, 1, 0}, {18, 18, 0});
  Fixture f;
  f.planners->q.params() = QParams::paper();
  ASSERT_EQ(f.plan(*map, {1.5, 1.5, 0}, {18.5, 18.5, 0}, 2), Status::kOk);
  const PlanReport& r = f.out->report;
  const QParams& p = f.planners->q.params();
  EXPECT_GE(r.window, p.window_min);
  EXPECT_LE(r.window, p.window_max);
  EXPECT_LE(r.episodes, p.max_episodes);
  ASSERT_TRUE(r.converged);
  ASSERT_GE(r.episodes, r.window);
  for (int i = r.episodes - r.window; i < r.episodes; ++i) EXPECT_FLOAT_EQ(r.rewards[i], r.rewards[r.episodes - 1]);
  // Stable means the greedy path: the final reward is 100 / steps of a real path.
  const double steps = 100.0 / r.rewards[r.episodes - 1];
  EXPECT_NEAR(steps, std::round(steps), 1e-3);
  EXPECT_GE(steps, 34.0);  // Manhattan distance from (1,1) to (18,18)
}

// Stable rewards are convergence only when the episodes reach the goal:
// episodes cut by the step limit long before it may earn the same reward W
// times in a row, and training must go on to its episode cap.
TEST(QPlanner, StableEpisodesThatNeverReachTheGoalAreNotConvergence) {
  auto map = make_map(30, 30);
  map->update_layers();
  Fixture f;
  QParams& p = f.planners->q.params();
  p = QParams::paper();
  p.abandon_at_step_limit = false;  // the recommended mode's reading: the episode alone ends
  p.max_steps_per_episode = 5;  // the goal is 54 steps away
  p.max_episodes = 60;
  EXPECT_NE(f.plan(*map, {1.5, 1.5, 0}, {28.5, 28.5, 0}, 3), Status::kOk);
  const PlanReport& r = f.out->report;
  ASSERT_LT(r.window, p.max_episodes);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.episodes, p.max_episodes);
  // The premise: the last W rewards were stable (without the goal condition it would have stopped).
  ASSERT_EQ(r.rewards.size(), static_cast<std::size_t>(p.max_episodes));
  for (int i = p.max_episodes - r.window; i < p.max_episodes; ++i) EXPECT_FLOAT_EQ(r.rewards[i], r.rewards[p.max_episodes - 1]);
}

// Paper mode does what Plannie does when an episode reaches its step limit:
// the whole training is given up and the plan fails.
TEST(QPlanner, PaperModeGivesUpTheTrainingAtAnEpisodesStepLimit) {
  auto map = make_map(30, 30);
  map->update_layers();
  Fixture f;
  QParams& p = f.planners->q.params();
  p = QParams::paper();
  p.max_steps_per_episode = 5;  // the goal is 54 steps away
  EXPECT_EQ(f.plan(*map, {1.5, 1.5, 0}, {28.5, 28.5, 0}, 3), Status::kNoPath);
  EXPECT_TRUE(f.out->report.abandoned);
  EXPECT_EQ(f.out->report.episodes, 0);  // the first episode was the last
  EXPECT_EQ(f.out->report.training_steps, 5);
}

// Every plan ends at max_total_steps training steps, in the middle of an
// episode if need be, and says so.
TEST(QPlanner, TrainingEndsAtTheStepCapAndSaysSo) {
  auto map = make_map(30, 30);
  map->update_layers();
  Fixture f;
  QParams& p = f.planners->q.params();
  p = QParams::paper();
  p.max_total_steps = 20;  // the goal is 54 steps away: the first episode is cut
  (void)f.plan(*map, {1.5, 1.5, 0}, {28.5, 28.5, 0}, 3);
  const PlanReport& r = f.out->report;
  EXPECT_TRUE(r.step_cap);
  EXPECT_FALSE(r.abandoned);
  EXPECT_EQ(r.training_steps, 20);
  EXPECT_EQ(r.q_updates, 20);  // paper mode: one update a step, no replay or sweeps
  EXPECT_EQ(r.episodes, 1);
}

// Paper mode has no step cap of ours: only Plannie's 3000 x 100,000 steps.
TEST(QPlanner, PaperModeKeepsOnlyPlanniesCaps) {
  const QParams paper = QParams::paper();
  EXPECT_EQ(paper.max_total_steps, 3000LL * 100000);
  EXPECT_EQ(paper.max_episodes, 3000);
  EXPECT_EQ(paper.max_steps_per_episode, 100000);
  EXPECT_DOUBLE_EQ(paper.window_scale, 1.0);
  EXPECT_LT(QParams::recommended().max_total_steps, paper.max_total_steps);
  EXPECT_FALSE(QParams::recommended().abandon_at_step_limit);
}

// The greedy action among equal values is the first of +x, -x, +y, -y
// (Plannie numbers them +y, -y, -x, +x; with its uniform random table equal
// values do not occur, so the order only relabels the moves).
TEST(QPlanner, TiesGoToTheFirstActionOfOurOrder) {
  auto map = make_map(5, 5);
  map->update_layers();
  auto q = std::make_unique<QPlanner>();
  q->configure_for(*map);
  const int state = map->index({2, 2, 0});
  for (int a = 0; a < 4; ++a) q->set_q(state, a, 0.5f);
  EXPECT_EQ(q->greedy_action(state), 0);  // +x
  q->set_q(state, 0, 0.25f);
  EXPECT_EQ(q->greedy_action(state), 1);  // -x
  q->set_q(state, 1, 0.25f);
  EXPECT_EQ(q->greedy_action(state), 2);  // +y
}

// The table holds floats (half the memory of Python's float64): a thousand
// updates agree with the same updates in double to 1e-6, the tolerance the
// reward comparison of the window uses.
TEST(QPlanner, FloatTableFollowsADoubleReference) {
  auto map = make_map(3, 1);
  map->update_layers();
  auto q = std::make_unique<QPlanner>();
  q->configure_for(*map);
  double ref[3][4] = {};
  Rng rng(5);
  for (int s = 0; s < 3; ++s)
    for (int a = 0; a < 4; ++a) {
      ref[s][a] = static_cast<float>(rng.uniform());
      q->set_q(s, a, static_cast<float>(ref[s][a]));
    }
  for (int k = 0; k < 1000; ++k) {
    const int s = static_cast<int>(rng.below(3)), a = static_cast<int>(rng.below(4)), next = static_cast<int>(rng.below(3));
    const bool terminal = rng.below(10) == 0;
    const double reward = terminal ? 100.0 / (1 + rng.below(60)) : (rng.below(4) == 0 ? -1.0 : 0.0);
    const double best = std::max({ref[next][0], ref[next][1], ref[next][2], ref[next][3]});
    ref[s][a] += 0.9 * (reward + (terminal ? 0.0 : 0.9 * best) - ref[s][a]);
    q->update(s, a, reward, next, terminal);
    ASSERT_NEAR(q->q(s, a), ref[s][a], 1e-6 * std::max(1.0, std::fabs(ref[s][a]))) << "update " << k;
  }
}

TEST(QPlanner, FixedRunsExactlyNEpisodes) {
  auto map = make_map(10, 10);
  map->update_layers();
  Fixture f;
  PlannerSpec spec;
  ASSERT_TRUE(parse_planner("fixed-q:37", spec));
  Planner& planner = f.planners->select(spec);
  ASSERT_EQ(plan_path(planner, f.planners->refiner, *map, {1.5, 1.5, 0}, {8.5, 8.5, 0}, 4, {}, *f.out), Status::kOk);
  EXPECT_EQ(f.out->report.episodes, 37);
  EXPECT_EQ(f.out->report.rewards.size(), 37u);
}

TEST(QPlanner, WalledOffGoalIsReportedAsNoPath) {
  auto map = make_map(12, 12);
  test::wall_box(*map, 6, 10);
  Fixture f;
  f.planners->q.params().max_episodes = 50;
  f.planners->q.params().max_steps_per_episode = 2000;
  EXPECT_EQ(f.plan(*map, {1.5, 1.5, 0}, {8.5, 8.5, 0}, 1), Status::kNoPath);
  EXPECT_EQ(f.out->trajectory.size(), 0u);
}

TEST(QPlanner, ThreeDimensionsFliesOverAWall) {
  // 12 x 6 x 6 m; a wall across the whole width at x = 6, 4 m high.
  auto map = make_map(12, 6, 6);
  for (int y = 0; y < 6; ++y)
    for (int z = 0; z < 4; ++z) occupy(*map, 6, y, z);
  map->update_layers();
  Fixture f;
  f.planners->q.params() = QParams::recommended();
  ASSERT_EQ(f.plan(*map, {1.5, 2.5, 1.5}, {10.5, 2.5, 1.5}, 7), Status::kOk);
  double top = 0.0;
  for (const TrajectorySample& s : f.out->trajectory) top = std::max(top, s.position.z());
  EXPECT_GE(top, 4.4);  // over the wall with the robot radius
  for (std::size_t k = 1; k < f.out->trajectory.size(); ++k)
    ASSERT_TRUE(map->segment_clear(f.out->trajectory[k - 1].position, f.out->trajectory[k].position, 0.4));
}

// A cup open towards the start, across the straight line to the goal: the
// obstacle-blind start values lead the first episode into it. With sweeps
// after every step the values inside fall while the agent is still there, so
// it reaches the goal in fewer steps than two visits of every cell (with
// sweeps only after each episode it took 3531).
TEST(QPlanner, SweepingAfterEveryStepGetsTheFirstEpisodeOutOfADeadEndQuickly) {
  auto map = make_map(30, 20);
  for (int y = 4; y <= 16; ++y) occupy(*map, 16, y);
  for (int x = 8; x <= 16; ++x) {
    occupy(*map, x, 4);
    occupy(*map, x, 16);
  }
  map->update_layers();
  Fixture f;
  f.planners->q.params() = QParams::recommended();
  f.planners->q.params().policy = IterationPolicy::kFixed;
  f.planners->q.params().fixed_episodes = 1;
  f.planners->q.params().epsilon = 0.0;  // greedy from the first step: the trap, not chance
  ASSERT_EQ(f.plan(*map, {2.5, 10.5, 0}, {27.5, 10.5, 0}, 1), Status::kOk);
  EXPECT_LE(f.out->report.training_steps, 2LL * map->cell_count());
}

// A table a plan without sweeping left has no goal time (its goal reward
// followed each episode's length); a plan with sweeping starts afresh from
// it rather than sweeping with no goal reward, and leaves a table of finite
// values with the scale it fixed.
TEST(QPlanner, ASweepingPlanDoesNotWarmStartFromATableWithoutAGoalTime) {
  auto map = make_map(20, 12);
  map->update_layers();
  Fixture f;
  QParams& p = f.planners->q.params();
  p = QParams::recommended();
  p.prioritised_sweeping = false;
  const Vec3 s{1.5, 5.5, 0}, g{18.5, 5.5, 0};
  ASSERT_EQ(f.plan(*map, s, g, 3), Status::kOk);
  for (int y = 0; y < 9; ++y) occupy(*map, 10, y);
  map->update_layers();
  p.prioritised_sweeping = true;
  ASSERT_EQ(f.plan(*map, s, g, 3), Status::kOk);
  const QPlanner& q = f.planners->q;
  for (int cell = 0; cell < map->cell_count(); ++cell)
    for (int a = 0; a < q.action_count(); ++a) ASSERT_TRUE(std::isfinite(q.q(cell, a))) << cell << " " << a;
  EXPECT_FLOAT_EQ(q.q(map->index({17, 5, 0}), 0), 100.0f / 17);  // +x into the goal: 100 / Manhattan(start, goal)
}

TEST(QPlanner, WarmStartReplansAfterANewObstacle) {
  auto map = make_map(20, 12);
  map->update_layers();
  Fixture f;
  f.planners->q.params() = QParams::recommended();
  const Vec3 s{1.5, 5.5, 0}, g{18.5, 5.5, 0};
  ASSERT_EQ(f.plan(*map, s, g, 3), Status::kOk);
  // A wall across the straight line, open at the top.
  for (int y = 0; y < 9; ++y) occupy(*map, 10, y);
  map->update_layers();
  ASSERT_EQ(f.plan(*map, s, g, 3), Status::kOk);
  for (std::size_t k = 1; k < f.out->trajectory.size(); ++k)
    ASSERT_TRUE(map->segment_clear(f.out->trajectory[k - 1].position, f.out->trajectory[k].position, 0.4));
  double top = 0.0;
  for (const TrajectorySample& t : f.out->trajectory) top = std::max(top, t.position.y());
  EXPECT_GT(top, 9.0);
}

// A replan from nearer the goal on an unchanged map: its episodes are
// quicker, but the table keeps the goal reward it was built with, so the
// replan has no new reward scale to sweep into every cell.
TEST(QPlanner, AWarmReplanFromNearerTheGoalKeepsTheTablesGoalReward) {
  auto map = make_map(40, 24, 1, 0.5);
  Rng rng(5);
  test::scatter_boxes(*map, rng, 25, {1, 1, 0}, {38, 22, 0});
  Fixture f;
  f.planners->q.params() = QParams::recommended();
  const Vec3 g{19.25, 11.25, 0};
  ASSERT_EQ(f.plan(*map, {0.75, 0.75, 0}, g, 4), Status::kOk);
  const long long cold = f.out->report.q_updates;
  // From a point a third of the way along the path it found.
  const Vec3 nearer = f.out->trajectory[f.out->trajectory.size() / 3].position;
  ASSERT_EQ(f.plan(*map, nearer, g, 4), Status::kOk);
  // Here 908 of the cold plan's 56 k updates; re-deriving the goal reward from
  // the replan's own episodes (before df62914) swept 3.2 k.
  EXPECT_LT(f.out->report.q_updates, cold / 30) << cold;
  for (std::size_t k = 1; k < f.out->trajectory.size(); ++k)
    ASSERT_TRUE(map->segment_clear(f.out->trajectory[k - 1].position, f.out->trajectory[k].position, 0.4));
}

}  // namespace dqp

namespace dqp {

namespace {

// Every reading is 1 ms after the one before: a deadline N ms away passes
// after N readings, whatever the machine's speed.
class TickClock final : public Clock {
 public:
  std::int64_t now_ns() const override { return t_ += 1000000; }

 private:
  mutable std::int64_t t_ = 0;
};

}  // namespace

TEST(QPlanner, ADeadlineEndsTrainingWithTheBestPathSoFar) {
  auto map = test::make_map(20, 20);
  Rng rng(9);
  test::scatter_boxes(*map, rng, 20, {1, 1, 0}, {18, 18, 0});
  auto planners = std::make_unique<PlannerSet>();
  auto out = std::make_unique<PlanOutput>();
  planners->q.params() = QParams::recommended();
  planners->q.params().warm_start = false;
  // Without a deadline: the episodes it needs to converge.
  ASSERT_EQ(plan_path(planners->q, planners->refiner, *map, {1.5, 1.5, 0}, {18.5, 18.5, 0}, 2, {}, *out), Status::kOk);
  const int full = out->report.episodes;
  ASSERT_TRUE(out->report.converged);
  ASSERT_FALSE(out->report.deadline_cut);
  // With one that passes after half as many clock readings (one per episode).
  ASSERT_GE(full, 4);
  const int readings = full / 2;
  TickClock clock;
  const Deadline deadline{&clock, readings * std::int64_t{1000000}};
  const Status st = plan_path(planners->q, planners->refiner, *map, {1.5, 1.5, 0}, {18.5, 18.5, 0}, 2, {}, *out, &deadline);
  EXPECT_TRUE(out->report.deadline_cut);
  EXPECT_FALSE(out->report.converged);
  EXPECT_LT(out->report.episodes, full);
  EXPECT_LE(out->report.episodes, readings);
  // What it had by then: a collision-free path, or an honest "no path".
  if (st == Status::kOk) {
    for (std::size_t k = 1; k < out->trajectory.size(); ++k)
      EXPECT_TRUE(map->segment_clear(out->trajectory[k - 1].position, out->trajectory[k].position, 0.4)) << k;
  } else {
    EXPECT_EQ(st, Status::kNoPath);
  }
}

// The fallback's record on its own: loops cut, nothing kept that cannot be whole.
TEST(BestEpisode, KeepsTheEpisodeWithItsLoopsCut) {
  auto map = test::make_map(10, 1);
  auto best = std::make_unique<BestEpisode>();
  auto packed = [](int cell, int action) { return static_cast<std::uint32_t>(cell) * 8u + static_cast<std::uint32_t>(action); };
  // 0 1 2 3 2 1 2 3 4 (a detour back to 1), then the goal 5; a bump repeats 4.
  const std::uint32_t trace[] = {packed(0, 0), packed(1, 0), packed(2, 0), packed(3, 1), packed(2, 1),
                                 packed(1, 0), packed(2, 0), packed(3, 0), packed(4, 0), packed(4, 0)};
  best->keep(trace, 16, 10, 5);
  ASSERT_EQ(best->cells().size(), 6u);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(best->cells()[k], k);
  StaticVector<Vec3, 16> raw;
  const Vec3 start(0.1, 0.2, 0), goal(5.4, 0.5, 0);
  ASSERT_EQ(best->path(*map, start, goal, raw), Status::kOk);
  ASSERT_EQ(raw.size(), 8u);
  EXPECT_EQ(raw.front(), start);
  EXPECT_EQ(raw[3], map->cell_center(2));
  EXPECT_EQ(raw.back(), goal);
  StaticVector<Vec3, 4> small;
  EXPECT_EQ(best->path(*map, start, goal, small), Status::kCapacityExceeded);
  // An episode longer than its trace lost its beginning: nothing is kept.
  best->keep(trace, 4, 10, 5);
  EXPECT_TRUE(best->empty());
  EXPECT_EQ(best->path(*map, start, goal, raw), Status::kNoPath);
}

// The warm start's record on its own: which plans may start from the table,
// and which cells a changed map re-initialises.
TEST(QWarmStart, MarksTheChangedCellsAndTheirNeighboursOnly) {
  auto map = test::make_map(12, 12, 1, 1.0, 0.3, 0.5);
  map->update_layers();
  auto table = std::make_unique<QWarmStart>();
  EXPECT_FALSE(table->possible(*map, 5));
  table->remember(*map, 5);
  EXPECT_TRUE(table->possible(*map, 5));
  EXPECT_FALSE(table->possible(*map, 6));  // another goal
  auto other = test::make_map(12, 11);
  EXPECT_FALSE(table->possible(*other, 5));  // another geometry
  std::vector<std::uint8_t> before(static_cast<std::size_t>(map->cell_count()));
  for (int cell = 0; cell < map->cell_count(); ++cell) before[cell] = map->flags(cell);
  test::occupy(*map, 6, 6);
  map->update_layers();
  auto mark = std::make_unique<std::uint8_t[]>(static_cast<std::size_t>(map->cell_count()));
  table->mark_changed(*map, mark.get());
  // Marked: exactly the cells with a changed cell in their 3 x 3 neighbourhood.
  int marked = 0;
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 12; ++x) {
      bool near_change = false;
      for (int ny = std::max(0, y - 1); ny <= std::min(11, y + 1); ++ny)
        for (int nx = std::max(0, x - 1); nx <= std::min(11, x + 1); ++nx) {
          const int n = map->index({nx, ny, 0});
          near_change |= map->flags(n) != before[n];
        }
      const int cell = map->index({x, y, 0});
      EXPECT_EQ(mark[cell] != 0, near_change) << x << "," << y;
      marked += mark[cell];
    }
  }
  EXPECT_GE(marked, 9);  // the occupied cell and its ring at least
  EXPECT_LT(marked, 144);
  EXPECT_EQ(mark[map->index({0, 0, 0})], 0);
  table->forget();
  EXPECT_FALSE(table->possible(*map, 5));
}

}  // namespace dqp
