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

constexpr const char* kDeviceVariable = "WINDWORN_CL_DEVICE";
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

namespace {

/// WINDWORN_CL_DEVICE="platform substring[:device index]"; an empty platform matches any.
struct DeviceSelector {
  std::string platform;
  size_t device = 0;
};

DeviceSelector parseDeviceSelector(const std::string& text) {
  DeviceSelector sel{text, 0};
  if (const auto colon = text.rfind(':'); colon != std::string::npos) {
    const std::string index = text.substr(colon + 1);
    if (index.empty() || index.find_first_not_of("0123456789") != std::string::npos ||
        index.size() > 6)
      throw InputError(kDeviceVariable, fmt::format("'{}': the device index '{}' is not a number "
                                                    "(expected PLATFORM[:INDEX])",
                                                    text, index));
    sel.device = std::stoul(index);
    sel.platform.resize(colon);
  }
  return sel;
}

/// The platforms and their device counts, for the message of a selector that matches nothing.
std::string describePlatforms(const std::vector<cl::Platform>& list) {
  std::string out;
  for (const cl::Platform& platform : list) {
    std::vector<cl::Device> devices;
    try {
      platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      devices.clear();
    }
    out += fmt::format("{}'{}' ({} device{})", out.empty() ? "" : ", ",
                       platform.getInfo<CL_PLATFORM_NAME>(), devices.size(),
                       devices.size() == 1 ? "" : "s");
  }
  return out;
}

}  // namespace

OpenClContext::OpenClContext() {
  const std::vector<cl::Platform> list = platforms();
  if (list.empty()) throw Error(kNoPlatform);
  const char* env = std::getenv(kDeviceVariable);
  const std::string selection = env ? env : "";
  const DeviceSelector want = parseDeviceSelector(selection);
  bool found = false;
  for (const cl::Platform& platform : list) {
    if (!want.platform.empty() &&
        platform.getInfo<CL_PLATFORM_NAME>().find(want.platform) == std::string::npos)
      continue;
    std::vector<cl::Device> devices;
    try {
      platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;
    }
    if (devices.size() <= want.device) continue;
    platform_ = platform;
    device_ = devices[want.device];
    found = true;
    break;
  }
  if (!found && selection.empty()) throw Error(kNoPlatform);
  if (!found)
    throw InputError(kDeviceVariable,
                     fmt::format("'{}': no such OpenCL platform or device (there are {})",
                                 selection, describePlatforms(list)));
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
