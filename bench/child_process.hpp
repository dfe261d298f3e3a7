#pragma once
// Studies whose configurations need a process each: PoCL reads its device
// list (POCL_DEVICES) and thread count (POCL_MAX_PTHREAD_COUNT) once, at
// start-up, so a study that compares "1 device x 2 threads" with "2 devices x
// 1 thread" runs every configuration as a child: this very binary again
// (/proc/self/exe STUDY ...) with the configuration in the environment
// variable SENSORCL_BENCH_CHILD ("STUDY:SPEC"), which turns STUDY into a
// hidden worker that runs one configuration and prints one result line
// (tab-separated key=value fields) on stdout.
//
// PoCL 3.1 facts the studies rely on (measured by the `engine` study):
//  - the pthread driver starts ONE thread pool per process, sized by
//    POCL_MAX_PTHREAD_COUNT; every pthread device of the process queues its
//    kernels there, so POCL_DEVICES="pthread pthread" POCL_MAX_PTHREAD_COUNT=1
//    is two devices sharing one thread;
//  - the basic driver runs a device's kernels on the thread that waits for
//    them - SensorCL's device worker - so POCL_DEVICES="basic basic" is two
//    devices with a thread each, and reports 1 compute unit per device.
//
// Also here: what the studies record about the shared machine around their
// runs (load average, other processes' CPU time) and about a child process
// (its threads and CPU time).
#include <cstdint>
#include <iomanip>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bench/study.hpp"

namespace sensorcl::bench {

// --- Machine and process measurements -----------------------------------------

std::string load_average();        // the 1-minute load average, "?" if unknown
double machine_busy_seconds();     // busy CPU seconds of the whole machine so far (/proc/stat)
double own_cpu_seconds();          // CPU seconds of this process and its reaped children
double process_cpu_seconds();      // CPU seconds of this process's threads
size_t process_threads();          // threads of this process now
unsigned hardware_threads();       // std::thread::hardware_concurrency(), at least 1

// --- Result fields ------------------------------------------------------------

using Fields = std::map<std::string, std::string>;

// A number field; throws sensorcl::Error naming `where` when missing or bad.
double field_number(const Fields& f, const std::string& key, const std::string& where);
// A text field; throws when missing.
const std::string& field_text(const Fields& f, const std::string& key, const std::string& where);

template <class T>
std::string join(const std::vector<T>& v, const char* sep = ",") {
  std::ostringstream s;
  s << std::setprecision(9);
  for (size_t i = 0; i < v.size(); ++i) s << (i ? sep : "") << v[i];
  return s.str();
}

template <class T>
std::vector<T> split_numbers(const std::string& text) {
  std::vector<T> v;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) v.push_back(static_cast<T>(std::stod(item)));
  return v;
}

// "key=value;key=value" <-> Fields (specs: values must not contain ';').
std::string encode_spec(const Fields& spec);
Fields decode_spec(const std::string& text);

// --- Parent and child ---------------------------------------------------------

// In a child of `study`: its spec (SENSORCL_BENCH_CHILD = "study:spec"), else
// nullptr. A spec meant for another study throws.
const char* child_spec(const std::string& study);

// In a child: prints the result line (values may hold any text; newlines and
// tabs are escaped) and flushes.
void print_child_result(const Fields& result);

struct ChildRun {
  std::string study;  // the subcommand the child runs
  std::string label;  // for messages
  Fields spec;        // handed to the child (child_spec)
  // Set in the child's environment. The inherited POCL_DEVICES,
  // POCL_MAX_PTHREAD_COUNT and POCL_CPU_MAX_CU_NUM are always dropped: the
  // child gets exactly these, or PoCL's defaults.
  std::vector<std::pair<std::string, std::string>> env;
  double timeout_seconds = 120;  // then the child is killed and run_child throws
};

// Runs this binary as `run.study` (with --out, --seed and --device-kind of
// `opt`) and returns the fields of its result line. Throws sensorcl::Error
// if the child fails, times out or prints no result (its stderr is passed
// through).
Fields run_child(const ChildRun& run, const StudyOptions& opt);

}  // namespace sensorcl::bench
