// DBSCAN over a radar frame's detections (sensors/radar_clusters.hpp).
#include "sensorcl/sensors/radar_clusters.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/kernels/radar_types.h"

namespace sensorcl {

namespace {

constexpr int kUnvisited = -2, kNoise = -1;

struct Detection {
  uint32_t element;
  float x, y, z, v, rcs_dbsm;
};

void replace_or_add(Frame& frame, Channel channel) {
  for (Channel& c : frame.channels)
    if (c.name == channel.name) {
      c = std::move(channel);
      return;
    }
  frame.channels.push_back(std::move(channel));
}

// Labels per detection: a cluster index, or kNoise.
std::vector<int> dbscan(const std::vector<Detection>& d, const RadarClusterParams& p) {
  const double eps2 = p.eps * p.eps, w = p.velocity_weight;
  const auto region = [&](size_t i) {
    std::vector<size_t> out;
    for (size_t j = 0; j < d.size(); ++j) {
      const double dx = d[i].x - d[j].x, dy = d[i].y - d[j].y, dz = d[i].z - d[j].z, dv = w * (d[i].v - d[j].v);
      if (dx * dx + dy * dy + dz * dz + dv * dv <= eps2) out.push_back(j);
    }
    return out;
  };
  std::vector<int> label(d.size(), kUnvisited);
  int clusters = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    if (label[i] != kUnvisited) continue;
    std::vector<size_t> queue = region(i);
    if (queue.size() < p.min_points) {
      label[i] = kNoise;  // may become a border point of a later cluster
      continue;
    }
    const int c = clusters++;
    label[i] = c;
    for (size_t q = 0; q < queue.size(); ++q) {
      const size_t j = queue[q];
      if (label[j] == kNoise) label[j] = c;  // a border point
      if (label[j] != kUnvisited) continue;
      label[j] = c;
      std::vector<size_t> more = region(j);
      if (more.size() >= p.min_points) queue.insert(queue.end(), more.begin(), more.end());
    }
  }
  return label;
}

}  // namespace

RadarClusters::RadarClusters(RadarClusterParams params) : params_(params) {
  if (!(params_.eps > 0) || !std::isfinite(params_.eps)) throw Error("eps must be > 0 m", name());
  if (params_.min_points == 0) throw Error("min_points must be at least 1", name());
  if (!(params_.velocity_weight >= 0) || !std::isfinite(params_.velocity_weight))
    throw Error("velocity weight must be >= 0 s", name());
}

void RadarClusters::apply(Frame& frame, const FilterContext&) {
  const Channel* det = frame.find("detections");
  if (!det || det->components != SCL_RADAR_DETECTION_FLOATS || !det->holds<float>() || det->height != 1)
    throw Error("the frame has no radar 'detections' channel of " + std::to_string(SCL_RADAR_DETECTION_FLOATS) +
                    " floats per element",
                name());
  const Channel* instance = frame.find("instance");
  if (instance && (instance->type() != ElementType::UInt32 || instance->size() != det->width)) instance = nullptr;
  const uint32_t n = det->width;
  std::vector<Detection> valid;
  for (uint32_t i = 0; i < n; ++i) {
    const float* v = &det->floats()[size_t(i) * SCL_RADAR_DETECTION_FLOATS];
    if (v[SCL_RADAR_DET_VALID] == 1.0f)
      valid.push_back({i, v[SCL_RADAR_DET_X], v[SCL_RADAR_DET_Y], v[SCL_RADAR_DET_Z], v[SCL_RADAR_DET_VELOCITY],
                       v[SCL_RADAR_DET_RCS]});
  }
  const std::vector<int> label = dbscan(valid, params_);
  const int clusters = label.empty() ? 0 : std::max(0, *std::max_element(label.begin(), label.end()) + 1);

  Channel objects("objects", ElementType::Float32, n, 1, kRadarObjectFloats, "m,m,m,m,rad,m/s,dBsm,m,1,1");
  Channel cluster("cluster", ElementType::UInt32, n, 1, 1, "1");
  Channel object_instance("object_instance", ElementType::UInt32, n, 1, 1, "1");
  std::fill(cluster.values<uint32_t>().begin(), cluster.values<uint32_t>().end(), kNoId);
  std::fill(object_instance.values<uint32_t>().begin(), object_instance.values<uint32_t>().end(), kNoId);
  for (int c = 0; c < clusters; ++c) {
    double sx = 0, sy = 0, sz = 0, sv = 0, rcs = 0;
    uint32_t members = 0;
    std::map<uint32_t, uint32_t> votes;
    for (size_t i = 0; i < valid.size(); ++i)
      if (label[i] == c) {
        sx += valid[i].x, sy += valid[i].y, sz += valid[i].z, sv += valid[i].v;
        rcs += std::pow(10.0, valid[i].rcs_dbsm / 10.0);
        ++members;
        cluster.values<uint32_t>()[valid[i].element] = uint32_t(c);
        if (instance) {
          const uint32_t id = instance->values<uint32_t>()[valid[i].element];
          if (id != kNoId) ++votes[id];
        }
      }
    const double mx = sx / members, my = sy / members, mz = sz / members;
    double extent = 0;
    for (size_t i = 0; i < valid.size(); ++i)
      if (label[i] == c) extent = std::max(extent, std::hypot(valid[i].x - mx, valid[i].y - my, valid[i].z - mz));
    float* o = &objects.floats()[size_t(c) * kRadarObjectFloats];
    o[kObjectX] = float(mx), o[kObjectY] = float(my), o[kObjectZ] = float(mz);
    o[kObjectRange] = float(std::hypot(mx, my, mz));
    o[kObjectAzimuth] = float(std::atan2(my, mx));
    o[kObjectVelocity] = float(sv / members);
    o[kObjectRcs] = float(10 * std::log10(rcs));
    o[kObjectExtent] = float(extent);
    o[kObjectMembers] = float(members);
    o[kObjectValid] = 1.0f;
    uint32_t best = kNoId, best_votes = 0;
    for (auto [id, count] : votes)  // ascending ids: a tie keeps the lowest
      if (count > best_votes) best = id, best_votes = count;
    object_instance.values<uint32_t>()[c] = best;
  }
  replace_or_add(frame, std::move(objects));
  replace_or_add(frame, std::move(cluster));
  replace_or_add(frame, std::move(object_instance));
}

std::vector<RadarObject> radar_objects(const Frame& frame) {
  const std::string where = "radar_objects (frame " + std::to_string(frame.sequence) + ")";
  const Channel* o = frame.find("objects");
  if (!o || o->components != kRadarObjectFloats || !o->holds<float>() || o->height != 1)
    throw Error("the frame has no 'objects' channel of 10 floats per element (add a radar_clusters filter)", where);
  const Channel* instance = frame.find("object_instance");
  if (instance && (instance->type() != ElementType::UInt32 || instance->size() != o->width))
    throw Error("the 'object_instance' channel is not one uint32 per object", where);
  std::vector<RadarObject> out;
  for (uint32_t i = 0; i < o->width; ++i) {
    const float* v = &o->floats()[size_t(i) * kRadarObjectFloats];
    if (v[kObjectValid] != 1.0f) break;  // valid objects come first
    out.push_back({v[kObjectX], v[kObjectY], v[kObjectZ], v[kObjectRange], v[kObjectAzimuth], v[kObjectVelocity],
                   v[kObjectRcs], v[kObjectExtent], uint32_t(v[kObjectMembers]),
                   instance ? instance->values<uint32_t>()[i] : kNoId});
  }
  return out;
}

}  // namespace sensorcl
