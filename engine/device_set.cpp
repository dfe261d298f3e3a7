#include "sensorcl/engine/device_set.hpp"

#include <cstdlib>
#include <functional>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/kernel_sources.hpp"

namespace sensorcl {
namespace {

DeviceKind kind_of(cl_device_type type) {
  if (type & CL_DEVICE_TYPE_GPU) return DeviceKind::Gpu;
  if (type & CL_DEVICE_TYPE_CPU) return DeviceKind::Cpu;
  if (type & CL_DEVICE_TYPE_ACCELERATOR) return DeviceKind::Accelerator;
  return DeviceKind::Any;
}

struct Found {
  cl::Platform platform;
  cl::Device device;
  DeviceInfo info;
};

// An ICD loader without any platform reports an error instead of an empty list.
std::vector<cl::Platform> platforms() {
  std::vector<cl::Platform> list;
  try {
    cl::Platform::get(&list);
  } catch (const cl::Error&) {
    list.clear();
  }
  return list;
}

std::vector<Found> find_all() {
  std::vector<Found> found;
  const auto plats = platforms();
  for (size_t p = 0; p < plats.size(); ++p) {
    std::vector<cl::Device> devs;
    try {
      plats[p].getDevices(CL_DEVICE_TYPE_ALL, &devs);
    } catch (const cl::Error&) {
      continue;  // a platform with no devices
    }
    for (size_t d = 0; d < devs.size(); ++d) {
      DeviceInfo info;
      info.platform_index = static_cast<int>(p);
      info.device_index = static_cast<int>(d);
      info.platform = plats[p].getInfo<CL_PLATFORM_NAME>();
      info.name = devs[d].getInfo<CL_DEVICE_NAME>();
      info.version = devs[d].getInfo<CL_DEVICE_VERSION>();
      info.kind = kind_of(devs[d].getInfo<CL_DEVICE_TYPE>());
      info.compute_units = devs[d].getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
      info.global_memory = devs[d].getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
      info.native_float_width = devs[d].getInfo<CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT>();
      found.push_back({plats[p], devs[d], info});
    }
  }
  return found;
}

// The selector's packet width, else SENSORCL_PACKET_WIDTH, else 0 (each device's own).
int forced_packet_width(const DeviceSelector& selector) {
  if (selector.packet_width) return selector.packet_width;
  const char* env = std::getenv("SENSORCL_PACKET_WIDTH");
  if (!env || !*env) return 0;
  char* end = nullptr;
  const long w = std::strtol(env, &end, 10);
  if (*end != '\0' || !valid_packet_width(int(w)))
    throw Error(std::string("SENSORCL_PACKET_WIDTH='") + env + "' is not 1, 2, 4, 8 or 16", "DeviceSet::open");
  return int(w);
}

std::string no_device_message(const std::vector<Found>& all, DeviceKind kind) {
  std::string msg = "no OpenCL device";
  if (kind != DeviceKind::Any) msg += std::string(" of kind '") + to_string(kind) + "'";
  msg += " found. Platforms seen: ";
  const auto plats = platforms();
  if (plats.empty()) msg += "none";
  for (size_t p = 0; p < plats.size(); ++p) {
    if (p) msg += ", ";
    msg += "'" + plats[p].getInfo<CL_PLATFORM_NAME>() + "'";
  }
  msg += "; devices seen: " + std::to_string(all.size()) +
         ". For the CPU, install PoCL: apt-get install pocl-opencl-icd ocl-icd-libopencl1";
  return msg;
}

std::string hash_hex(std::string_view text) {
  return std::to_string(std::hash<std::string_view>{}(text));
}

}  // namespace

const char* to_string(DeviceKind kind) {
  switch (kind) {
    case DeviceKind::Cpu: return "cpu";
    case DeviceKind::Gpu: return "gpu";
    case DeviceKind::Accelerator: return "accelerator";
    case DeviceKind::Any: break;
  }
  return "any";
}

DeviceKind parse_device_kind(const std::string& text) {
  for (auto k : {DeviceKind::Any, DeviceKind::Cpu, DeviceKind::Gpu, DeviceKind::Accelerator})
    if (text == to_string(k)) return k;
  throw Error("unknown device kind '" + text + "' (any, cpu, gpu, accelerator)", "device selection");
}

std::vector<DeviceInfo> DeviceSet::enumerate() {
  std::vector<DeviceInfo> infos;
  for (auto& f : find_all()) infos.push_back(f.info);
  return infos;
}

DeviceSet DeviceSet::open(const DeviceSelector& selector) {
  const auto all = find_all();
  std::vector<const Found*> matching;
  for (const auto& f : all)
    if (selector.kind == DeviceKind::Any || f.info.kind == selector.kind) matching.push_back(&f);
  if (matching.empty()) throw Error(no_device_message(all, selector.kind), "DeviceSet::open");

  std::vector<const Found*> chosen;
  if (selector.indices.empty()) {
    chosen = matching;
  } else {
    for (int i : selector.indices) {
      if (i < 0 || static_cast<size_t>(i) >= matching.size())
        throw Error("device index " + std::to_string(i) + " requested but only " +
                        std::to_string(matching.size()) + " matching device(s) exist",
                    "DeviceSet::open");
      chosen.push_back(matching[static_cast<size_t>(i)]);
    }
  }
  if (selector.max_devices && chosen.size() > selector.max_devices) chosen.resize(selector.max_devices);

  const int forced = forced_packet_width(selector);
  DeviceSet set;
  for (const Found* f : chosen)
    set.devices_.push_back(std::make_unique<Device>(f->platform, f->device, f->info,
                                                    static_cast<int>(set.devices_.size()),
                                                    forced ? forced : choose_packet_width(f->info)));
  return set;
}

bool valid_packet_width(int w) { return w == 1 || w == 2 || w == 4 || w == 8 || w == 16; }

int choose_packet_width(const DeviceInfo& info) {
  if (info.kind != DeviceKind::Cpu) return 1;
  return info.native_float_width >= 16 ? 16 : info.native_float_width >= 8 ? 8 : 4;
}

Device::Device(cl::Platform platform, cl::Device device, DeviceInfo info, int index, int packet_width)
    : index_(index), packet_width_(packet_width), info_(std::move(info)), device_(std::move(device)) {
  if (!valid_packet_width(packet_width))
    throw Error("packet width " + std::to_string(packet_width) + " is not 1, 2, 4, 8 or 16", label());
  try {
    cl_context_properties props[] = {CL_CONTEXT_PLATFORM,
                                     reinterpret_cast<cl_context_properties>(platform()), 0};
    context_ = cl::Context(device_, props);
    queue_ = cl::CommandQueue(context_, device_, CL_QUEUE_PROFILING_ENABLE);
  } catch (const cl::Error& e) {
    throw opencl_error("cannot create context/queue", e, label());
  }
}

std::string Device::label() const {
  return "device " + std::to_string(index_) + " (" + info_.name + ")";
}


std::string Device::base_options() const { return "-cl-std=CL1.2"; }

cl::Program& Device::program(std::string_view name, const std::string& source, const std::string& options) {
  const std::string key = std::string(name) + '\n' + hash_hex(source) + '\n' + options;
  std::lock_guard lock(mutex_);
  if (auto it = programs_.find(key); it != programs_.end()) return it->second;
  cl::Program prog(context_, source);
  try {
    // Builds of different devices are serialised: PoCL's LLVM compiler raced
    // under ThreadSanitizer when two device workers built at once. Builds
    // happen once per program and device, so this costs nothing later.
    static std::mutex build_mutex;
    std::lock_guard build_lock(build_mutex);
    prog.build(std::vector<cl::Device>{device_}, options.c_str());
  } catch (const cl::Error&) {
    std::string log;
    try {
      log = prog.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
    } catch (const cl::Error&) {
      log = "(no build log)";
    }
    throw Error("building kernel program '" + std::string(name) + "' with options '" + options +
                    "' failed. Build log:\n" + log,
                label());
  }
  return programs_.emplace(key, std::move(prog)).first->second;
}

cl::Kernel Device::kernel(std::string_view program_name, std::string_view kernel_name,
                          const std::string& extra_options) {
  std::string options = base_options();
  if (!extra_options.empty()) options += " " + extra_options;
  return make_kernel(program(program_name, kernel_source(program_name), options), program_name, kernel_name);
}

cl::Kernel Device::kernel_from_source(std::string_view program_name, const std::string& source,
                                      std::string_view kernel_name, const std::string& extra_options) {
  std::string options = base_options();
  if (!extra_options.empty()) options += " " + extra_options;
  const std::string text = expand_kernel_text(program_name, source);
  return make_kernel(program(program_name, text, options), program_name, kernel_name);
}

cl::Kernel Device::make_kernel(cl::Program& prog, std::string_view program_name, std::string_view kernel_name) {
  try {
    return cl::Kernel(prog, std::string(kernel_name).c_str());
  } catch (const cl::Error& e) {
    throw opencl_error("no kernel '" + std::string(kernel_name) + "' in program '" + std::string(program_name) + "'",
                       e, label());
  }
}

cl::Event Device::launch(std::string_view name, const cl::Kernel& kernel, const cl::NDRange& global,
                         const cl::NDRange& local) {
  cl::Event event;
  try {
    queue_.enqueueNDRangeKernel(kernel, cl::NullRange, global, local, nullptr, &event);
  } catch (const cl::Error& e) {
    throw opencl_error("launch of '" + std::string(name) + "'", e, label());
  }
  std::lock_guard lock(mutex_);
  pending_.emplace_back(std::string(name), event);
  if (pending_.size() > 512) collect_finished(false);
  return event;
}

// Moves finished launches' device times into stats_ (mutex held by caller).
void Device::collect_finished(bool wait) {
  std::vector<std::pair<std::string, cl::Event>> still;
  for (auto& [name, ev] : pending_) {
    if (wait) ev.wait();
    if (ev.getInfo<CL_EVENT_COMMAND_EXECUTION_STATUS>() != CL_COMPLETE) {
      still.emplace_back(std::move(name), std::move(ev));
      continue;
    }
    const auto start = ev.getProfilingInfo<CL_PROFILING_COMMAND_START>();
    const auto end = ev.getProfilingInfo<CL_PROFILING_COMMAND_END>();
    auto& s = stats_[name];
    s.launches++;
    s.seconds += static_cast<double>(end - start) * 1e-9;
  }
  pending_ = std::move(still);
}

std::map<std::string, KernelStat> Device::stats() {
  std::lock_guard lock(mutex_);
  collect_finished(true);
  return stats_;
}

}  // namespace sensorcl
