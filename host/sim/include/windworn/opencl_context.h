// The OpenCL side of windworn: device selection, the one place that builds programs (a generated
// #define prelude, the shared header, common.cl, then the stage; after CLBlast's compile.cpp),
// and a profiling queue. PoCL keeps its own kernel cache, so nothing is cached on disk here.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <CL/opencl.hpp>

namespace windworn {

/// Formats an OpenCL error as "clCall failed: CL_NAME (code)".
std::string describeClError(const cl::Error& e);
const char* clErrorName(cl_int code);

struct DeviceInfo {
  std::string platform, platform_version, device, device_version, driver_version;
  cl_ulong global_memory = 0;
  cl_uint compute_units = 0;
};

/// An OpenCL device with a profiling in-order queue and the windworn programs built for it.
class OpenClContext {
 public:
  /// Picks the device: WINDWORN_CL_DEVICE="platform substring[:device index]" or the first
  /// device of the first platform that has one. Throws windworn::Error with the package to
  /// install when no platform exists, InputError naming WINDWORN_CL_DEVICE when the variable is
  /// malformed or matches no device.
  OpenClContext();

  const cl::Context& context() const { return context_; }
  const cl::Device& device() const { return device_; }
  cl::CommandQueue& queue() { return queue_; }
  DeviceInfo info() const;

  /// The kernel named after its stage file (e.g. "lowpass" from lowpass.cl), built on first use
  /// with the resolved source; a build failure throws windworn::Error carrying the build log.
  cl::Kernel kernel(const std::string& stage);

  /// Builds a stage's program without caching it (used by the "every kernel builds" test).
  cl::Program buildProgram(const std::string& stage);

 private:
  cl::Platform platform_;
  cl::Device device_;
  cl::Context context_;
  cl::CommandQueue queue_;
  std::map<std::string, cl::Program> programs_;
};

/// Lists every platform and device (for `windworn info`); empty when no ICD is installed.
std::vector<DeviceInfo> listOpenClDevices();

}  // namespace windworn
