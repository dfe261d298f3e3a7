#include "sensorcl/engine/scheduler.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {

std::vector<PlanGroup> group_by_rate(const std::vector<SensorLoad>& sensors) {
  std::map<std::pair<double, double>, PlanGroup> groups;
  for (const auto& s : sensors) {
    PlanGroup& g = groups[{s.rate, s.offset}];
    g.rate = s.rate;
    g.offset = s.offset;
    g.sensors.push_back(s.id);
    g.cost += s.cost();
  }
  std::vector<PlanGroup> out;
  for (auto& [key, g] : groups) out.push_back(std::move(g));
  return out;
}

size_t cheapest(const std::vector<double>& load) {
  return static_cast<size_t>(std::min_element(load.begin(), load.end()) - load.begin());
}

// Deals a group's sensors, largest first, to the least loaded devices;
// returns one part per device that received any.
std::vector<PlanGroup> deal(const PlanGroup& g, std::vector<double>& load, const std::map<SensorId, double>& cost) {
  std::vector<SensorId> order = g.sensors;
  std::stable_sort(order.begin(), order.end(), [&](SensorId a, SensorId b) { return cost.at(a) > cost.at(b); });
  std::map<size_t, PlanGroup> parts;
  for (SensorId id : order) {
    const size_t d = cheapest(load);
    PlanGroup& p = parts[d];
    p.sensors.push_back(id);
    p.cost += cost.at(id);
    load[d] += cost.at(id);
  }
  std::vector<PlanGroup> out;
  for (auto& [d, p] : parts) {
    p.rate = g.rate;
    p.offset = g.offset;
    p.device = d;
    p.split = parts.size() > 1;
    std::sort(p.sensors.begin(), p.sensors.end());
    out.push_back(std::move(p));
  }
  return out;
}

// Distinct frame-start moments per second of one device's groups, counted
// over a 10 s horizon (coinciding starts of 10 and 30 Hz groups count once).
double distinct_starts_per_second(const std::vector<const PlanGroup*>& groups) {
  constexpr double horizon = 10.0;
  std::vector<double> starts;
  for (const PlanGroup* g : groups)
    for (double k = std::ceil(-g->offset * g->rate); g->offset + k / g->rate < horizon; k += 1)
      starts.push_back(g->offset + k / g->rate);
  std::sort(starts.begin(), starts.end());
  size_t distinct = 0;
  for (size_t i = 0; i < starts.size(); ++i)
    if (i == 0 || starts[i] - starts[i - 1] > 1e-9) ++distinct;
  return distinct / horizon;
}

}  // namespace

Plan make_plan(const std::vector<SensorLoad>& sensors, size_t device_count) {
  if (device_count == 0) throw Error("no devices to schedule on", "make_plan");
  Plan plan;
  plan.device_count = device_count;
  std::map<SensorId, double> cost;
  double total = 0;
  for (const auto& s : sensors) {
    cost[s.id] = s.cost();
    total += s.cost();
  }
  const double fair = total / static_cast<double>(device_count);

  std::vector<PlanGroup> groups = group_by_rate(sensors);
  std::stable_sort(groups.begin(), groups.end(), [](const PlanGroup& a, const PlanGroup& b) { return a.cost > b.cost; });
  plan.device_cost.assign(device_count, 0.0);
  std::vector<PlanGroup> parts;
  for (const PlanGroup& g : groups) {
    const size_t d = cheapest(plan.device_cost);
    if (g.sensors.size() == 1 || plan.device_cost[d] + g.cost <= fair * (1 + 1e-9)) {
      PlanGroup whole = g;
      whole.device = d;
      plan.device_cost[d] += g.cost;
      parts.push_back(std::move(whole));
    } else {
      for (auto& p : deal(g, plan.device_cost, cost)) parts.push_back(std::move(p));
    }
  }
  plan.device_updates_per_second.assign(device_count, 0.0);
  for (size_t d = 0; d < device_count; ++d) {
    std::vector<const PlanGroup*> mine;
    for (const auto& p : parts)
      if (p.device == d) mine.push_back(&p);
    plan.device_updates_per_second[d] = distinct_starts_per_second(mine);
  }
  plan.groups = std::move(parts);
  return plan;
}

size_t Plan::device_of(SensorId id) const {
  for (const auto& g : groups)
    if (std::find(g.sensors.begin(), g.sensors.end(), id) != g.sensors.end()) return g.device;
  throw Error("sensor " + std::to_string(id) + " is not in the plan", "Plan::device_of");
}

std::string Plan::describe() const {
  std::ostringstream s;
  for (size_t d = 0; d < device_count; ++d) {
    s << "device " << d << ": " << device_cost[d] * 1e-6 << " Mrays/s simulated, "
      << device_updates_per_second[d] << " scene updates/s; groups:";
    for (const auto& g : groups) {
      if (g.device != d) continue;
      s << " [" << g.rate << " Hz" << (g.split ? " part" : "") << ": sensors";
      for (SensorId id : g.sensors) s << ' ' << id;
      s << ']';
    }
    s << '\n';
  }
  return s.str();
}

}  // namespace sensorcl
