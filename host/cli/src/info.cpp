// `windworn info`: versions, the build, OpenCL platforms and devices, and the GL renderer.
#include <cstdlib>
#include <iostream>
#include <memory>

#include <OpenImageIO/oiioversion.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "subcommands.h"
#include "windworn/opencl_context.h"
#include "windworn/renderer.h"

namespace windworn {

namespace {

int infoCommand(bool json) {
  nlohmann::json j;
  j["windworn"] = WINDWORN_VERSION;
  j["build"] = {
      {"compiler", fmt::format("GCC {}.{}.{}", __GNUC__, __GNUC_MINOR__, __GNUC_PATCHLEVEL__)},
#ifdef NDEBUG
      {"assertions", false},
#else
      {"assertions", true},
#endif
      {"opencl_target", CL_HPP_TARGET_OPENCL_VERSION},
      {"kernel_dir_override", std::getenv("WINDWORN_KERNEL_DIR") != nullptr}};
  j["openimageio"] = OIIO_VERSION_STRING;
  nlohmann::json devices = nlohmann::json::array();
  for (const DeviceInfo& d : listOpenClDevices())
    devices.push_back({{"platform", d.platform},
                       {"platform_version", d.platform_version},
                       {"device", d.device},
                       {"device_version", d.device_version},
                       {"driver_version", d.driver_version},
                       {"global_memory_mib", d.global_memory >> 20},
                       {"compute_units", d.compute_units}});
  j["opencl"] = devices;
  try {
    RenderOptions ro;
    ro.width = ro.height = 8;
    Renderer probe(ro);
    j["gl"] = probe.glDescription();
  } catch (const std::exception& e) {
    j["gl"] = std::string("unavailable: ") + e.what();
  }
  if (json) {
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::cout << "windworn " << WINDWORN_VERSION << " (" << j["build"]["compiler"].get<std::string>()
            << ", OpenCL target " << CL_HPP_TARGET_OPENCL_VERSION << ")\n";
  std::cout << "OpenImageIO " << OIIO_VERSION_STRING << "\n";
  std::cout << "GL: " << j["gl"].get<std::string>() << "\n";
  if (devices.empty()) std::cout << "OpenCL: no platform (install pocl-opencl-icd)\n";
  for (const auto& d : devices)
    std::cout << "OpenCL: " << d["platform"].get<std::string>() << " / "
              << d["device"].get<std::string>() << " (" << d["device_version"].get<std::string>()
              << ", " << d["compute_units"] << " compute units)\n";
  return 0;
}

}  // namespace

Subcommand addInfoCommand(CLI::App& app) {
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("info", "Versions, OpenCL platforms and devices");
  cmd->add_flag("--json", *json, "JSON output");
  return {cmd, [json] { return infoCommand(*json); }};
}

}  // namespace windworn
