#pragma once
// OpenCL devices: enumeration, selection, and per device one context, one
// in-order profiling queue, a program cache and named, timed launches.
//
// Every device is independent (own context, own buffers): the manager above
// never assumes devices share memory or even a platform, so a device set can
// mix PoCL, GPUs and, later, remote ranks.
//
// Several PoCL CPU devices on one machine (for device-count sweeps):
//   POCL_DEVICES="pthread pthread pthread" POCL_MAX_PTHREAD_COUNT=1
// gives three independent devices (own contexts, queues, buffers). PoCL 3.1
// runs all pthread devices of a process on one shared pool of
// POCL_MAX_PTHREAD_COUNT threads, so they test determinism, not scaling; for
// one thread per device use POCL_DEVICES="basic basic ...", whose kernels run
// on the thread that drives each device (SensorCL's device worker).
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "sensorcl/engine/opencl.hpp"

namespace sensorcl {

enum class DeviceKind { Any, Cpu, Gpu, Accelerator };

struct DeviceInfo {
  int platform_index = 0;
  int device_index = 0;  // within its platform
  std::string platform;
  std::string name;
  std::string version;
  DeviceKind kind = DeviceKind::Any;
  unsigned compute_units = 0;
  uint64_t global_memory = 0;
  unsigned native_float_width = 1;  // CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT: 8 on AVX2, 16 on AVX-512
};

struct DeviceSelector {
  DeviceKind kind = DeviceKind::Any;
  std::vector<int> indices;  // into the list of devices of `kind`, in enumeration order; empty: all
  unsigned max_devices = 0;  // 0: no limit
  // Rays per work-item on every opened device (1, 2, 4, 8 or 16); 0: the
  // environment's SENSORCL_PACKET_WIDTH if set, else each device's own
  // (choose_packet_width).
  int packet_width = 0;
};

// The packet width of a device when nothing overrides it: one ray per
// work-item on GPUs and accelerators; on CPUs the native float vector width
// (PoCL does not vectorise divergent work-items, so the kernels' SIMD is
// explicit), clamped to 4..16. Wider than native splits every vector op and
// changes the vector ABI (clang's -Wpsabi: float16 without AVX-512).
int choose_packet_width(const DeviceInfo& info);
bool valid_packet_width(int width);  // 1, 2, 4, 8 or 16

// Per named launch: how many and how long (device time, from profiling events).
struct KernelStat {
  uint64_t launches = 0;
  double seconds = 0.0;
};

class Device {
public:
  Device(cl::Platform platform, cl::Device device, DeviceInfo info, int index, int packet_width);
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  int index() const { return index_; }  // position in its DeviceSet
  const DeviceInfo& info() const { return info_; }
  std::string label() const;  // "device 1 (pthread-skylake...)" for messages
  cl::Context& context() { return context_; }
  cl::CommandQueue& queue() { return queue_; }
  const cl::Device& device() const { return device_; }

  // Rays per work-item of the packet kernels here (DeviceSelector::packet_width).
  int packet_width() const { return packet_width_; }
  // Options every program gets on this device.
  std::string base_options() const;

  // Builds (once per program, options) and returns a new kernel object.
  // A failed build throws sensorcl::Error with the full build log.
  cl::Kernel kernel(std::string_view program, std::string_view kernel_name,
                    const std::string& extra_options = "");

  // The same for a user's own kernel source (a custom filter or sensor);
  // its quoted includes may name SensorCL's embedded headers.
  cl::Kernel kernel_from_source(std::string_view program, const std::string& source,
                                std::string_view kernel_name, const std::string& extra_options = "");

  // Enqueues a named launch; its device time is added to stats() once done.
  cl::Event launch(std::string_view name, const cl::Kernel& kernel, const cl::NDRange& global,
                   const cl::NDRange& local = cl::NullRange);
  std::map<std::string, KernelStat> stats();

private:
  cl::Program& program(std::string_view name, const std::string& source, const std::string& options);
  cl::Kernel make_kernel(cl::Program& program, std::string_view program_name, std::string_view kernel_name);
  void collect_finished(bool wait);

  int index_;
  int packet_width_;
  DeviceInfo info_;
  cl::Device device_;
  cl::Context context_;
  cl::CommandQueue queue_;
  std::mutex mutex_;
  std::map<std::string, cl::Program> programs_;  // key: name + '\n' + source hash + '\n' + options
  std::vector<std::pair<std::string, cl::Event>> pending_;
  std::map<std::string, KernelStat> stats_;
};

class DeviceSet {
public:
  // All devices of all platforms, in a stable order (platform, then device).
  static std::vector<DeviceInfo> enumerate();
  // Opens the selected devices; throws sensorcl::Error when none matches,
  // naming the platforms seen and how to get PoCL.
  static DeviceSet open(const DeviceSelector& selector = {});

  size_t size() const { return devices_.size(); }
  Device& operator[](size_t i) { return *devices_.at(i); }
  const Device& operator[](size_t i) const { return *devices_.at(i); }
  auto begin() { return devices_.begin(); }
  auto end() { return devices_.end(); }

private:
  std::vector<std::unique_ptr<Device>> devices_;
};

const char* to_string(DeviceKind kind);
DeviceKind parse_device_kind(const std::string& text);  // "any", "cpu", "gpu", "accelerator"

}  // namespace sensorcl
