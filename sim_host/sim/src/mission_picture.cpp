#include <dqp/sim/mission_picture.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include <dqp/sim/svg.hpp>

namespace dqp::sim {

namespace {

std::string colour(std::size_t i) {
  static const char* palette[] = {"#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#46a0b0", "#f032e6", "#9a6324", "#808000", "#000075"};
  return palette[i % 10];
}

void draw_rewards(Svg& svg, double left, double top, double w, double h, const std::vector<PlanRecord>& plans) {
  svg.rect(left, top, w, h, "#fafafa", "stroke=\"#999\"");
  std::size_t max_ep = 1;
  double hi = 0.1, lo = 0.0;
  for (const auto& p : plans) {
    max_ep = std::max(max_ep, p.rewards.size());
    for (float r : p.rewards) hi = std::max(hi, static_cast<double>(r));
  }
  lo = -0.25 * hi;  // collisions (-1 each) go off the bottom: the stable tail is what matters
  if (max_ep < 2) {
    svg.text(left + 20, top + h / 2, "no Q-learning plans in this mission (the planner has no episodes)", 13);
    return;
  }
  auto px = [&](double e) { return left + e / static_cast<double>(max_ep) * w; };
  auto py = [&](double r) { return top + h - (std::clamp(r, lo, hi) - lo) / (hi - lo) * h; };
  for (std::size_t i = 0; i < plans.size(); ++i) {
    const auto& rw = plans[i].rewards;
    if (rw.size() < 2) continue;
    std::ostringstream pts;
    const std::size_t stride = std::max<std::size_t>(1, rw.size() / 600);
    for (std::size_t e = 0; e < rw.size(); e += stride) pts << px(e) << "," << py(rw[e]) << " ";
    svg.raw("<polyline fill=\"none\" stroke=\"" + colour(i) + "\" stroke-width=\"1\" points=\"" + pts.str() + "\"/>");
  }
  svg.raw("<line x1=\"" + std::to_string(left) + "\" y1=\"" + std::to_string(py(0)) + "\" x2=\"" + std::to_string(left + w) +
          "\" y2=\"" + std::to_string(py(0)) + "\" stroke=\"#bbb\"/>");
  svg.text(left, top - 8, "episode reward of each Q plan (colour = trajectory on the left)", 13);
  svg.text(left, top + h + 16, "0", 11);
  svg.text(left + w - 40, top + h + 16, std::to_string(max_ep) + " ep.", 11);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f", hi);
  svg.text(left - 2, top + 10, buf, 11, "text-anchor=\"end\"");
}

// W of each plan, as a bar in the plan's colour: how the window followed what
// the mission had identified (docs/dynamic-iterations.md).
void draw_windows(Svg& svg, double left, double top, double w, double h, const std::vector<PlanRecord>& plans) {
  svg.rect(left, top, w, h, "#fafafa", "stroke=\"#999\"");
  int hi = 1;
  for (const auto& p : plans) hi = std::max(hi, p.window);
  const double slot = w / static_cast<double>(std::max<std::size_t>(plans.size(), 1));
  for (std::size_t i = 0; i < plans.size(); ++i) {
    const double bar = static_cast<double>(plans[i].window) / hi * h;
    svg.rect(left + i * slot + 0.15 * slot, top + h - bar, 0.7 * slot, bar, colour(i));
  }
  svg.text(left, top - 8, "W of each plan (episodes the reward must be stable over)", 13);
  svg.text(left, top + h + 16, "plan 1", 11);
  svg.text(left + w - 50, top + h + 16, "plan " + std::to_string(plans.size()), 11);
  svg.text(left - 2, top + 10, std::to_string(hi), 11, "text-anchor=\"end\"");
}

// Over the bus the plans themselves stay in the node: what PLANNER_STATUS
// told of each (its time, when it was seen) as bars over the mission. A
// status tells of the newest plan only.
void draw_plan_times(Svg& svg, double left, double top, double w, double h, const std::vector<PlanRecord>& plans,
                     double mission_s) {
  svg.rect(left, top, w, h, "#fafafa", "stroke=\"#999\"");
  double hi = 1.0;
  for (const auto& p : plans) hi = std::max(hi, p.event.plan_ms);
  for (const auto& p : plans) {
    if (p.event.plan_ms <= 0.0) continue;  // made between two status messages: only counted
    const double x = left + p.event.t_s / std::max(mission_s, 1e-3) * w;
    const double bar = p.event.plan_ms / hi * h;
    svg.rect(x - 1.5, top + h - bar, 3, bar, p.event.ok ? "#4363d8" : "#d01010");
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "plan time of each (re)plan, from PLANNER_STATUS (max %.1f ms)", hi);
  svg.text(left, top - 8, buf, 13);
  svg.text(left, top + h + 16, "0 s", 11);
  std::snprintf(buf, sizeof buf, "%.0f s", mission_s);
  svg.text(left + w - 30, top + h + 16, buf, 11);
  svg.text(left, top + h + 34, "The trajectories and reward curves stay in the node: fly in-process to see them.", 12);
}

constexpr const char* kMoverColour = "#b000b0";

// Each mover's track over the mission, a dot with its time every 5 s, and
// its outline where it was at the end.
void draw_movers(Svg& svg, const Svg::Frame& f, const std::vector<Mover>& movers, double mission_s) {
  constexpr double kStep = 0.1, kMarkEvery = 5.0;
  for (const Mover& m : movers) {
    std::vector<Vec3> track;
    for (double t = 0.0; t <= mission_s + 1e-9; t += kStep) {
      const Vec2 c = m.pose_at(t).centre;
      track.emplace_back(c.x(), c.y(), 0.0);
    }
    svg.polyline(f, track, kMoverColour, 1.0, "stroke-opacity=\"0.45\"");
    for (double t = kMarkEvery; t <= mission_s; t += kMarkEvery) {
      const Vec2 c = m.pose_at(t).centre;
      svg.circle(f, Vec3(c.x(), c.y(), 0.0), 2.0, kMoverColour);
      svg.text(f.px(c.x()) + 3, f.py(c.y()) - 3, std::to_string(static_cast<int>(t)) + " s", 8, "fill=\"#b000b0\"");
    }
    const Vec2 end = m.pose_at(mission_s).centre;
    if (m.shape == MoverShape::kDisc) {
      svg.circle(f, Vec3(end.x(), end.y(), 0.0), m.radius * f.scale, "none", "stroke=\"#b000b0\" stroke-width=\"1.5\"");
    } else {
      char box[200];
      std::snprintf(box, sizeof box, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\"/>",
                    f.px(end.x() - m.half_size.x()), f.py(end.y() + m.half_size.y()), 2 * m.half_size.x() * f.scale,
                    2 * m.half_size.y() * f.scale, kMoverColour);
      svg.raw(box);
    }
  }
}

}  // namespace

void draw_mission(const MissionPicture& p, const std::string& svg_path) {
  const double scale = std::clamp(700.0 / std::max(p.width, p.height), 1.0, 40.0);
  const double map_w = p.width * scale, map_h = p.height * scale;
  Svg svg(map_w + 605, map_h + 125);
  const Svg::Frame f{55, 30, scale, p.x0, p.y0, p.height};
  const GridMap& map = *p.map;
  const GridGeometry& g = map.geometry();
  auto cells = [&](CellState state, const char* fill) {
    for (int i = 0; i < map.cell_count(); ++i) {
      if (map.state(i) != state) continue;
      const CellCoord c = map.coord(i);
      svg.world_rect(f, g.origin.x() + c.x * g.resolution, g.origin.y() + c.y * g.resolution, g.resolution, g.resolution, fill);
    }
  };
  cells(CellState::kUnknown, "#e2e2f2");  // space no scan has seen, under the truth the UAV does not know
  if (p.truth != nullptr) svg.truth_layer(f, *p.truth, "#c8c8c8");
  cells(CellState::kOccupied, "#000");
  svg.axes(f, p.width, p.height);
  const std::vector<PlanRecord>& plans = *p.plans;
  for (std::size_t i = 0; i < plans.size(); ++i) svg.polyline(f, plans[i].trajectory, colour(i), 1.2, "stroke-opacity=\"0.8\"");
  if (p.over_bus && p.setpoint_trail != nullptr) svg.polyline(f, *p.setpoint_trail, "#ff9900", 1.0, "stroke-dasharray=\"3,2\"");
  const bool movers = p.movers != nullptr && !p.movers->empty();
  if (movers) draw_movers(svg, f, *p.movers, p.mission_s);
  svg.polyline(f, *p.flown_path, "#1040ff", 2.5);
  for (const auto& r : plans) svg.circle(f, r.event.from, 4, "#ff9900", "stroke=\"#000\" stroke-width=\"0.5\"");
  const bool reflex = p.reflex_points != nullptr && !p.reflex_points->empty();
  if (reflex)
    for (const Vec3& at : *p.reflex_points) svg.cross(f, at, 5, "#e00070");
  svg.circle(f, p.start, 6, "#119944");
  svg.cross(f, p.goal, 7, "#d01010");
  if (p.collision && !p.flown_path->empty()) {
    const Vec3& crash = p.flown_path->back();
    svg.circle(f, crash, 9, "none", "stroke=\"#d01010\" stroke-width=\"2.5\"");
    svg.text(f.px(crash.x()) + 12, f.py(crash.y()) + 4, "collision", 13, "fill=\"#d01010\"");
  }
  svg.text(10, 20, p.caption, 13);
  svg.legend(10, map_h + 80,
             {{"#c8c8c8", p.truth ? "truth (unknown to the UAV)" : "truth: not known"}, {"#000000", "obstacles the LIDAR found"},
              {"#e2e2f2", "space no scan has seen"}});
  svg.legend(250, map_h + 80,
             {{"#1040ff", "flown path"}, {"#ff9900", p.over_bus ? p.setpoint_label : "(re)plan points, coloured lines: each plan"}});
  std::vector<std::pair<std::string, std::string>> extra;
  if (movers) extra.push_back({kMoverColour, "movers: tracks, a dot every 5 s, outline at the end"});
  if (reflex) extra.push_back({"#e00070", "x: the reflex began to brake"});
  if (!extra.empty()) svg.legend(560, map_h + 80, extra);
  if (p.over_bus) draw_plan_times(svg, map_w + 105, 50, 470, std::min(260.0, map_h - 80), plans, p.mission_s);
  else {
    const double rewards_h = 0.62 * (map_h - 40);
    draw_rewards(svg, map_w + 105, 50, 470, rewards_h, plans);
    draw_windows(svg, map_w + 105, 50 + rewards_h + 60, 470, map_h - 40 - rewards_h - 60, plans);
  }
  svg.write(svg_path);
}

void add_plans_from_status(const protocol::PlannerStatus& status, double t, const Vec3& where, int& seen,
                           std::vector<PlanRecord>& plans) {
  while (seen < status.plans) {
    PlanRecord rec;
    ++seen;
    rec.event.t_s = t;
    rec.event.from = where;
    if (seen == status.plans) {
      rec.event.plan_ms = status.last_plan_ms;
      rec.episodes = status.last_episodes;
      rec.event.ok = (status.faults & protocol::kFaultPlanFailed) == 0;
    }
    plans.push_back(std::move(rec));
  }
}

}  // namespace dqp::sim
