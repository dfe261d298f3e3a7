#include "engine/scheduler.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "engine/error.hpp"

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

// Deals a group's sensors, largest first, into `parts` balanced parts.
std::vector<PlanGroup> split(const PlanGroup& g, size_t parts, const std::map<SensorId, double>& cost) {
  std::vector<SensorId> order = g.sensors;
  std::stable_sort(order.begin(), order.end(), [&](SensorId a, SensorId b) { return cost.at(a) > cost.at(b); });
  std::vector<PlanGroup> out(parts);
  std::vector<double> load(parts, 0.0);
  for (SensorId id : order) {
    const size_t p = cheapest(load);
    out[p].sensors.push_back(id);
    load[p] += cost.at(id);
  }
  for (size_t p = 0; p < parts; ++p) {
    out[p].rate = g.rate;
    out[p].offset = g.offset;
    out[p].cost = load[p];
    out[p].split = true;
    std::sort(out[p].sensors.begin(), out[p].sensors.end());
  }
  return out;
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

  std::vector<PlanGroup> parts;
  for (const PlanGroup& g : group_by_rate(sensors)) {
    const size_t want = fair > 0 ? static_cast<size_t>(std::ceil(g.cost / fair - 1e-9)) : 1;
    const size_t n = std::min({g.sensors.size(), device_count, std::max<size_t>(want, 1)});
    if (n > 1) {
      for (auto& p : split(g, n, cost)) parts.push_back(std::move(p));
    } else {
      parts.push_back(g);
    }
  }
  std::stable_sort(parts.begin(), parts.end(), [](const PlanGroup& a, const PlanGroup& b) { return a.cost > b.cost; });
  plan.device_cost.assign(device_count, 0.0);
  for (PlanGroup& p : parts) {
    p.device = cheapest(plan.device_cost);
    plan.device_cost[p.device] += p.cost;
  }
  // A device updates its scene once per distinct frame-start moment.
  plan.device_updates_per_second.assign(device_count, 0.0);
  std::set<std::tuple<size_t, double, double>> seen;
  for (const PlanGroup& p : parts)
    if (seen.insert({p.device, p.rate, p.offset}).second) plan.device_updates_per_second[p.device] += p.rate;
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
