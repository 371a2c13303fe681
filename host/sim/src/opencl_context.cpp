// OpenCL device selection and program builds (see opencl_context.h).
#include "windworn/opencl_context.h"

#include <cstdlib>

#include <fmt/format.h>

#include "windworn/error.h"
#include "windworn/kernel_sources.h"

namespace windworn {

const char* clErrorName(cl_int code) {
  switch (code) {
#define WW_CASE(x) \
  case x:          \
    return #x;
    WW_CASE(CL_SUCCESS)
    WW_CASE(CL_DEVICE_NOT_FOUND)
    WW_CASE(CL_DEVICE_NOT_AVAILABLE)
    WW_CASE(CL_COMPILER_NOT_AVAILABLE)
    WW_CASE(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    WW_CASE(CL_OUT_OF_RESOURCES)
    WW_CASE(CL_OUT_OF_HOST_MEMORY)
    WW_CASE(CL_PROFILING_INFO_NOT_AVAILABLE)
    WW_CASE(CL_BUILD_PROGRAM_FAILURE)
    WW_CASE(CL_INVALID_VALUE)
    WW_CASE(CL_INVALID_DEVICE)
    WW_CASE(CL_INVALID_CONTEXT)
    WW_CASE(CL_INVALID_COMMAND_QUEUE)
    WW_CASE(CL_INVALID_MEM_OBJECT)
    WW_CASE(CL_INVALID_PROGRAM)
    WW_CASE(CL_INVALID_PROGRAM_EXECUTABLE)
    WW_CASE(CL_INVALID_KERNEL_NAME)
    WW_CASE(CL_INVALID_KERNEL)
    WW_CASE(CL_INVALID_ARG_INDEX)
    WW_CASE(CL_INVALID_ARG_VALUE)
    WW_CASE(CL_INVALID_ARG_SIZE)
    WW_CASE(CL_INVALID_KERNEL_ARGS)
    WW_CASE(CL_INVALID_WORK_DIMENSION)
    WW_CASE(CL_INVALID_WORK_GROUP_SIZE)
    WW_CASE(CL_INVALID_GLOBAL_OFFSET)
    WW_CASE(CL_INVALID_EVENT)
    WW_CASE(CL_INVALID_BUFFER_SIZE)
    WW_CASE(CL_INVALID_GLOBAL_WORK_SIZE)
    WW_CASE(CL_PLATFORM_NOT_FOUND_KHR)
#undef WW_CASE
    default:
      return "CL_UNKNOWN_ERROR";
  }
}

std::string describeClError(const cl::Error& e) {
  return fmt::format("{} failed: {} ({})", e.what(), clErrorName(e.err()), e.err());
}

namespace {

constexpr const char* kNoPlatform =
    "no OpenCL platform found: install PoCL (Debian: apt-get install pocl-opencl-icd) or set "
    "OCL_ICD_VENDORS to a directory with an ICD";

std::vector<cl::Platform> platforms() {
  std::vector<cl::Platform> list;
  try {
    cl::Platform::get(&list);
  } catch (const cl::Error&) {
    list.clear();  // ocl-icd reports CL_PLATFORM_NOT_FOUND_KHR when no ICD is installed
  }
  return list;
}

DeviceInfo describe(const cl::Platform& platform, const cl::Device& device) {
  DeviceInfo info;
  info.platform = platform.getInfo<CL_PLATFORM_NAME>();
  info.platform_version = platform.getInfo<CL_PLATFORM_VERSION>();
  info.device = device.getInfo<CL_DEVICE_NAME>();
  info.device_version = device.getInfo<CL_DEVICE_VERSION>();
  info.driver_version = device.getInfo<CL_DRIVER_VERSION>();
  info.global_memory = device.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
  info.compute_units = device.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
  return info;
}

}  // namespace

std::vector<DeviceInfo> listOpenClDevices() {
  std::vector<DeviceInfo> out;
  for (const cl::Platform& platform : platforms()) {
    std::vector<cl::Device> devices;
    try {
      platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;
    }
    for (const cl::Device& d : devices) out.push_back(describe(platform, d));
  }
  return out;
}

OpenClContext::OpenClContext() {
  const std::vector<cl::Platform> list = platforms();
  if (list.empty()) throw Error(kNoPlatform);
  std::string want_platform;
  size_t want_device = 0;
  if (const char* sel = std::getenv("WINDWORN_CL_DEVICE"); sel && *sel) {
    want_platform = sel;
    if (const auto colon = want_platform.rfind(':'); colon != std::string::npos) {
      want_device = std::stoul(want_platform.substr(colon + 1));
      want_platform.resize(colon);
    }
  }
  bool found = false;
  for (const cl::Platform& platform : list) {
    if (!want_platform.empty() &&
        platform.getInfo<CL_PLATFORM_NAME>().find(want_platform) == std::string::npos)
      continue;
    std::vector<cl::Device> devices;
    try {
      platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;
    }
    if (devices.size() <= want_device) continue;
    platform_ = platform;
    device_ = devices[want_device];
    found = true;
    break;
  }
  if (!found)
    throw Error(want_platform.empty() ? std::string(kNoPlatform)
                                      : "WINDWORN_CL_DEVICE: no device matches '" +
                                            std::string(std::getenv("WINDWORN_CL_DEVICE")) + "'");
  try {
    context_ = cl::Context(device_);
    queue_ = cl::CommandQueue(context_, device_, CL_QUEUE_PROFILING_ENABLE);
  } catch (const cl::Error& e) {
    throw Error("creating the OpenCL context: " + describeClError(e));
  }
}

DeviceInfo OpenClContext::info() const {
  return describe(platform_, device_);
}

cl::Program OpenClContext::buildProgram(const std::string& stage) {
  // Generated prelude, then the stage with its includes (windworn_shared.h, common.cl) resolved.
  const std::string source = "#define WINDWORN_OPENCL 1\n" + resolvedKernelSource(stage + ".cl");
  cl::Program program(context_, source);
  try {
    program.build({device_}, "-cl-std=CL1.2");
  } catch (const cl::Error&) {
    std::string log;
    try {
      log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
    } catch (const cl::Error&) {
      log = "(no build log)";
    }
    throw Error(fmt::format("building kernel {}.cl failed:\n{}", stage, log));
  }
  return program;
}

cl::Kernel OpenClContext::kernel(const std::string& stage) {
  auto it = programs_.find(stage);
  if (it == programs_.end()) it = programs_.emplace(stage, buildProgram(stage)).first;
  try {
    return cl::Kernel(it->second, stage.c_str());
  } catch (const cl::Error& e) {
    throw Error(fmt::format("kernel {}: {}", stage, describeClError(e)));
  }
}

}  // namespace windworn
