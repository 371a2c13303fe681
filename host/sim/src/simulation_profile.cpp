// Profiling of the simulation (see simulation.h): the launches' OpenCL profiling events as
// per-kernel totals, profile.json, a Chrome trace, and the bytes a step moves.
#include <algorithm>
#include <limits>
#include <map>

#include "windworn/simulation.h"

namespace windworn {

namespace {

/// Bytes per texel each kernel reads and writes (each buffer element counted once).
struct KernelTraffic {
  const char* name;
  double bytes_per_texel;
};
// Per sub-step.
constexpr KernelTraffic kTraffic[] = {
    // curvature(4) + exposure(4) + material(1) + flags(1) -> height(8)
    {"erosion_height", 18},
    // height(8) + offset(4) + base_normal(12) + S_u,S_v(24) + flags(1) -> erosion(4)
    {"write_erosion", 53},
    // erosion(4) + flags(1) -> filtered(4)
    {"lowpass", 9},
    // filtered(4) + d0(4) + thickness(4) + flags(1) + through(4) + offset(4 rw) + two totals
    // (8 rw) -> 12 written
    {"add_erosion", 41},
    // offset(4) + base_normal(12) + S_u,S_v(24) + flags(1) -> normal(12)
    {"update_normals", 53},
    // offset(4) + base_normal(12) + S derivatives(60) + normal(12) + flags(1) -> H, area ratio(8)
    {"update_curvature", 97},
    // 3 CSR entries per texel: texel index, weight, H, area ratio (16 each)
    {"restrict_to_base", 48},
    // 3 vertex ids + 3 weights (24) + flags(1) + vertex values (cached) -> kappa(4)
    {"prolong_from_base", 29},
};
// Per sheltering pass: splat and exposure each read B(12) + N_B(12) + d0(4) + offset(4) +
// flags(1); exposure also normal(12) and writes exposure(4). The shelter map is small and
// cached.
constexpr double kShelterBytesPerTexel = 33 + 49;

}  // namespace

void Simulation::collectTimings() const {
  cl_.queue().finish();
  for (Launch& l : pending_) {
    timings_.push_back({l.name, l.step, l.event.getProfilingInfo<CL_PROFILING_COMMAND_START>(),
                        l.event.getProfilingInfo<CL_PROFILING_COMMAND_END>()});
  }
  pending_.clear();
}

void Simulation::resetProfile() {
  collectTimings();
  timings_.clear();
}

std::vector<KernelProfile> Simulation::profile() const {
  collectTimings();
  std::vector<KernelProfile> out;
  for (const Timing& t : timings_) {
    auto it = std::find_if(out.begin(), out.end(),
                           [&](const KernelProfile& p) { return p.name == t.name; });
    if (it == out.end()) {
      out.push_back({t.name, 0, 0.0, std::numeric_limits<double>::max(), 0.0});
      it = out.end() - 1;
    }
    const double ms = double(t.end - t.start) * 1e-6;
    ++it->count;
    it->total_ms += ms;
    it->min_ms = std::min(it->min_ms, ms);
    it->max_ms = std::max(it->max_ms, ms);
  }
  return out;
}

double Simulation::bytesPerStep() const {
  double bytes = 0.0;
  for (const KernelTraffic& k : kTraffic) bytes += k.bytes_per_texel * double(texels_);
  // Two refreshes: the entry (36 bytes) + 4 taps read + 1 written.
  bytes += 2.0 * double(seam_count_) * (36.0 + 5.0 * 4.0);
  bytes *= substeps_;
  if (model_ == ErosionModel::Aeolian)
    bytes += kShelterBytesPerTexel * double(texels_) * scene_.simulation.dt / shelter_interval_;
  // The base-mesh smoother works on a few thousand vertices that stay in cache: not counted.
  return bytes;
}

nlohmann::json Simulation::profileJson() const {
  const std::vector<KernelProfile> kernels = profile();
  nlohmann::json j;
  const DeviceInfo info = cl_.info();
  j["device"] = {
      {"platform", info.platform}, {"device", info.device}, {"version", info.device_version}};
  j["atlas"] = {{"width", width_}, {"height", height_}};
  j["bytes_per_step"] = bytesPerStep();
  nlohmann::json list = nlohmann::json::array();
  for (const KernelProfile& k : kernels)
    list.push_back({{"name", k.name},
                    {"count", k.count},
                    {"total_ms", k.total_ms},
                    {"mean_ms", k.mean_ms()},
                    {"min_ms", k.min_ms},
                    {"max_ms", k.max_ms}});
  j["kernels"] = list;
  // Per-step device time: all launches tagged with the same step.
  std::map<int, double> per_step;
  for (const Timing& t : timings_) per_step[t.step] += double(t.end - t.start) * 1e-6;
  double total = 0, lo = std::numeric_limits<double>::max(), hi = 0;
  for (const auto& [s, ms] : per_step) {
    total += ms;
    lo = std::min(lo, ms);
    hi = std::max(hi, ms);
  }
  j["steps"] = per_step.size();
  j["step_ms"] =
      per_step.empty()
          ? nlohmann::json{{"mean", 0}, {"min", 0}, {"max", 0}}
          : nlohmann::json{{"mean", total / double(per_step.size())}, {"min", lo}, {"max", hi}};
  return j;
}

nlohmann::json Simulation::traceJson() const {
  collectTimings();
  nlohmann::json events = nlohmann::json::array();
  cl_ulong origin = std::numeric_limits<cl_ulong>::max();
  for (const Timing& t : timings_) origin = std::min(origin, t.start);
  for (const Timing& t : timings_)
    events.push_back({{"name", t.name},
                      {"cat", "kernel"},
                      {"ph", "X"},
                      {"ts", double(t.start - origin) * 1e-3},
                      {"dur", double(t.end - t.start) * 1e-3},
                      {"pid", 1},
                      {"tid", 1},
                      {"args", {{"step", t.step}}}});
  return {{"traceEvents", events}, {"displayTimeUnit", "ms"}};
}

}  // namespace windworn
