#include "sensorcl/engine/raycaster.hpp"

#include <algorithm>
#include <cmath>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {

// Spreads the low 10 bits of v to every third bit.
uint32_t spread3(uint32_t v) {
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000ff;
  v = (v | (v << 8)) & 0x0300f00f;
  v = (v | (v << 4)) & 0x030c30c3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

uint32_t morton3(float x, float y, float z) {
  auto q = [](float f) { return static_cast<uint32_t>(std::clamp(f, 0.0f, 1.0f) * 1023.0f); };
  return spread3(q(x)) | (spread3(q(y)) << 1) | (spread3(q(z)) << 2);
}

}  // namespace

PacketTile packet_tile(int packet_width) {
  switch (packet_width) {
    case 16: return {4, 4};
    case 8: return {4, 2};
    case 4: return {2, 2};
    default: return {packet_width, 1};
  }
}

static size_t local_size(int packet_width) { return packet_width > 1 ? 4 : 64; }

cl::NDRange packet_local_range(int packet_width) { return cl::NDRange(local_size(packet_width)); }

cl::NDRange packet_global_range(size_t work_items, int packet_width) {
  const size_t local = local_size(packet_width);
  return cl::NDRange((std::max<size_t>(work_items, 1) + local - 1) / local * local);
}

std::vector<uint32_t> coherent_order(const std::vector<Ray>& rays) {
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (const Ray& r : rays)
    for (int k = 0; k < 3; ++k)
      if (std::isfinite(r.org[k])) {
        lo[k] = std::min(lo[k], r.org[k]);
        hi[k] = std::max(hi[k], r.org[k]);
      }
  std::vector<uint64_t> keys(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    const Ray& r = rays[i];
    float o[3], d[3];
    const float len = std::sqrt(r.dir[0] * r.dir[0] + r.dir[1] * r.dir[1] + r.dir[2] * r.dir[2]);
    uint32_t octant = 0;
    for (int k = 0; k < 3; ++k) {
      o[k] = hi[k] > lo[k] ? (r.org[k] - lo[k]) / (hi[k] - lo[k]) : 0.0f;
      d[k] = len > 0 ? 0.5f * (r.dir[k] / len + 1.0f) : 0.5f;
      octant |= (r.dir[k] < 0 ? 1u : 0u) << k;
    }
    keys[i] = (uint64_t(octant) << 60) | (uint64_t(morton3(d[0], d[1], d[2]) >> 4) << 30) |
              morton3(o[0], o[1], o[2]);
  }
  std::vector<uint32_t> order(rays.size());
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });
  return order;
}

RayCaster::RayCaster(Device& device, int packet_width)
    : device_(&device), packet_(packet_width ? packet_width : device.packet_width()) {
  if (!valid_packet_width(packet_))
    throw Error("packet width " + std::to_string(packet_) + " is not 1, 2, 4, 8 or 16", "RayCaster");
  const std::string options = "-DSCL_PACKET=" + std::to_string(packet_);
  closest_ = device.kernel("raycast.cl", "cast_rays", options);
  any_ = device.kernel("raycast.cl", "occluded_rays", options);
}

cl::Event RayCaster::launch(cl::Kernel& kernel, const char* name, const DeviceScene& scene,
                            const cl::Buffer& rays, uint32_t count, const cl::Buffer& out) {
  if (&scene.device() != device_)
    throw Error("scene copy belongs to " + scene.device().label(), device_->label());
  set_kernel_args(kernel, 0, rays, count, out);
  scene.set_args(kernel, 3);
  const size_t packets = (count + packet_ - 1) / packet_;
  return device_->launch(name, kernel, packet_global_range(packets, packet_), packet_local_range(packet_));
}

cl::Event RayCaster::cast(const DeviceScene& scene, const cl::Buffer& rays, uint32_t count,
                          const cl::Buffer& hits) {
  return launch(closest_, "raycast closest hit", scene, rays, count, hits);
}

cl::Event RayCaster::occluded(const DeviceScene& scene, const cl::Buffer& rays, uint32_t count,
                              const cl::Buffer& flags) {
  return launch(any_, "raycast any hit", scene, rays, count, flags);
}

template <class Out>
std::vector<Out> RayCaster::run(const DeviceScene& scene, const std::vector<Ray>& rays, bool any_hit,
                                const CastOptions& options) {
  std::vector<Out> out(rays.size());
  if (rays.empty()) return out;
  std::vector<uint32_t> order;
  const std::vector<Ray>* input = &rays;
  std::vector<Ray> sorted;
  if (options.sort_for_coherence) {
    order = coherent_order(rays);
    sorted.reserve(rays.size());
    for (uint32_t i : order) sorted.push_back(rays[i]);
    input = &sorted;
  }
  const auto count = static_cast<uint32_t>(rays.size());
  try {
    cl::Buffer ray_buf(device_->context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                       input->size() * sizeof(Ray), const_cast<Ray*>(input->data()));
    cl::Buffer out_buf(device_->context(), CL_MEM_WRITE_ONLY, out.size() * sizeof(Out));
    if (any_hit) occluded(scene, ray_buf, count, out_buf);
    else cast(scene, ray_buf, count, out_buf);
    device_->queue().enqueueReadBuffer(out_buf, CL_TRUE, 0, out.size() * sizeof(Out), out.data());
  } catch (const cl::Error& e) {
    throw opencl_error("ray cast", e, device_->label());
  }
  if (!order.empty()) {
    std::vector<Out> back(out.size());
    for (size_t i = 0; i < order.size(); ++i) back[order[i]] = out[i];
    out.swap(back);
  }
  return out;
}

std::vector<Hit> RayCaster::cast(const DeviceScene& scene, const std::vector<Ray>& rays,
                                 const CastOptions& options) {
  return run<Hit>(scene, rays, false, options);
}

std::vector<int> RayCaster::occluded(const DeviceScene& scene, const std::vector<Ray>& rays,
                                     const CastOptions& options) {
  return run<int>(scene, rays, true, options);
}

}  // namespace sensorcl
