// Parameter sweeps (see sweep.h): the sweep file on toml++, the grid, the runs and the gather;
// `windworn sweep SWEEP.toml -o DIR [--shard I/N | --gather | --slurm ...]`.
#include "windworn/sweep.h"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "arguments.h"
#include "subcommands.h"
#include "windworn/atomic_file.h"
#include "windworn/error.h"
#include "windworn/image_output.h"
#include "windworn/run_command.h"
#include "windworn/scene_file.h"
#include "windworn/slurm.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

constexpr int kMaxRuns = 10000;

toml::table parseTomlFile(const fs::path& file, const std::string& what) {
  if (!fs::is_regular_file(file)) throw InputError(file.string(), "no such " + what);
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(file.string(),
                     fmt::format("line {}: {}", e.source().begin.line, e.description()));
  }
}

void checkKeys(const toml::table& table, const std::set<std::string>& allowed,
               const std::string& prefix, const fs::path& file) {
  for (const auto& entry : table)
    if (!allowed.count(std::string(entry.first.str())))
      throw InputError(file.string(), prefix + std::string(entry.first.str()) + ": unknown key");
}

/// A scene's relative model path made absolute against `dir` (built-ins stay as they are), so
/// a resolved scene means the same wherever it is written.
void absolutizeModel(toml::table& scene, const fs::path& dir) {
  const std::optional<std::string> model = scene["model"].value<std::string>();
  if (!model || model->rfind("builtin:", 0) == 0 || fs::path(*model).is_absolute()) return;
  scene.insert_or_assign("model", fs::absolute(dir / *model).lexically_normal().string());
}

/// `value` copied into `table` under `key` (toml++ copies concrete node types only).
void assign(toml::table& table, const std::string& key, const toml::node& value) {
  value.visit([&](const auto& v) { table.insert_or_assign(key, v); });
}

void assign(toml::array& array, size_t index, const toml::node& value) {
  value.visit([&](const auto& v) { array.replace(array.cbegin() + ptrdiff_t(index), v); });
}

/// `overrides` merged into `base`: tables key by key, everything else replaced.
void merge(toml::table& base, const toml::table& overrides) {
  for (const auto& [key, value] : overrides) {
    toml::table* into = base[key].as_table();
    if (into && value.is_table())
      merge(*into, *value.as_table());
    else
      assign(base, std::string(key.str()), value);
  }
}

/// Sets the dotted `path` ("wind.from", "material.0.e_max": a number indexes an array) of
/// `scene` to `value`; missing tables are created.
void setPath(toml::table& scene, const std::string& path, const toml::node& value,
             const fs::path& file) {
  std::vector<std::string> parts;
  std::stringstream in(path);
  for (std::string part; std::getline(in, part, '.');) parts.push_back(part);
  auto fail = [&](const std::string& problem) {
    throw InputError(file.string(), fmt::format("axis {}: {}", path, problem));
  };
  if (path.empty() || path.back() == '.' || parts.empty()) fail("empty key");
  toml::node* at = &scene;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    if (part.empty()) fail("empty part in the dotted key");
    const bool last = i + 1 == parts.size();
    if (toml::table* t = at->as_table()) {
      if (last) return assign(*t, part, value);
      const bool index_next = parts[i + 1].find_first_not_of("0123456789") == std::string::npos;
      if (index_next && !(t->get(part) && t->get(part)->is_array()))
        fail(fmt::format("{} is not an array of the base scene (an index needs its array there)",
                         part));
      if (!t->contains(part)) t->insert(part, toml::table{});
      at = t->get(part);
    } else if (toml::array* a = at->as_array()) {
      if (part.find_first_not_of("0123456789") != std::string::npos ||
          std::stoul(part) >= a->size())
        fail(fmt::format("{}: not an index of the base scene's array (0..{})", part,
                         int(a->size()) - 1));
      if (last) return assign(*a, std::stoul(part), value);
      at = a->get(std::stoul(part));
    } else {
      fail(fmt::format("{} is not a table or an array", parts[i - 1]));
    }
  }
}

std::string tomlText(const toml::node& node) {
  std::ostringstream os;
  node.visit([&](const auto& v) { os << v; });
  return os.str();
}

nlohmann::json jsonValue(const toml::node& node) {
  std::ostringstream os;
  node.visit([&](const auto& v) { os << toml::json_formatter{v}; });
  return nlohmann::json::parse(os.str());
}

/// The base scene: `base = "FILE"` (relative to the sweep) and the `[scene]` table over it.
toml::table baseScene(const toml::table& root, const fs::path& file, const fs::path& dir) {
  toml::table scene;
  if (const toml::node* base = root.get("base")) {
    if (!base->is_string()) throw InputError(file.string(), "base: must be a scene file path");
    const fs::path base_file = fs::absolute(dir / *base->value<std::string>());
    scene = parseTomlFile(base_file, "base scene file");
    absolutizeModel(scene, base_file.parent_path());
  }
  if (const toml::node* overrides = root.get("scene")) {
    if (!overrides->is_table()) throw InputError(file.string(), "scene: must be a table");
    merge(scene, *overrides->as_table());
  }
  return scene;
}

struct AxisNodes {
  SweepAxis axis;
  const toml::array* values = nullptr;
};

std::vector<AxisNodes> readAxes(const toml::table& root, const fs::path& file) {
  std::vector<AxisNodes> axes;
  const toml::node* node = root.get("axis");
  if (!node) return axes;
  const toml::array* list = node->as_array();
  if (!list) throw InputError(file.string(), "axis: must be an array of tables ([[axis]])");
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string where = fmt::format("axis[{}]", i);
    const toml::table* t = list->get(i)->as_table();
    if (!t) throw InputError(file.string(), where + ": must be a table");
    checkKeys(*t, {"key", "values", "labels"}, where + ".", file);
    AxisNodes a;
    a.axis.key = t->get("key") ? t->get("key")->value_or(std::string()) : "";
    if (a.axis.key.empty())
      throw InputError(file.string(), where + ".key: must be a dotted scene key");
    a.values = t->get("values") ? t->get("values")->as_array() : nullptr;
    if (!a.values || a.values->empty())
      throw InputError(file.string(), where + ".values: must be a non-empty array");
    for (const toml::node& v : *a.values) {
      a.axis.values.push_back(jsonValue(v));
      a.axis.labels.push_back(v.is_string() ? *v.value<std::string>() : tomlText(v));
    }
    if (const toml::node* labels = t->get("labels")) {
      const toml::array* l = labels->as_array();
      if (!l || l->size() != a.values->size() || !l->is_homogeneous(toml::node_type::string))
        throw InputError(file.string(), where + ".labels: must be one string per value");
      for (size_t k = 0; k < l->size(); ++k) a.axis.labels[k] = *l->get(k)->value<std::string>();
    }
    axes.push_back(std::move(a));
  }
  return axes;
}

void readOutput(const toml::table& root, const fs::path& file, Sweep& sweep) {
  const toml::node* node = root.get("output");
  if (!node) return;
  const toml::table* t = node->as_table();
  if (!t) throw InputError(file.string(), "output: must be a table");
  checkKeys(*t, {"frame_size", "heatmap", "thumb_width"}, "output.", file);
  if (const toml::node* heatmap = t->get("heatmap")) {
    if (!heatmap->is_boolean())
      throw InputError(file.string(), "output.heatmap: must be true or false");
    sweep.heatmap = *heatmap->value<bool>();
  }
  if (const toml::node* size = t->get("frame_size"))
    std::tie(sweep.frame_width, sweep.frame_height) =
        parseFrameSize(size->is_integer() ? std::to_string(*size->value<int64_t>())
                                          : size->value_or(std::string("?")),
                       file.string() + ": output.frame_size");
  if (const toml::node* thumb = t->get("thumb_width")) {
    const int64_t w = thumb->value_or(int64_t(0));
    if (!thumb->is_integer() || w < 16 || w > 2048)
      throw InputError(file.string(), "output.thumb_width: must be an integer in [16, 2048]");
    sweep.thumb_width = int(w);
  }
}

fs::path markerFile(const fs::path& out, const SweepRun& run) {
  return out / run.dir / "complete.json";
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// The run's entry of the index: its folder, values, labels and final frame.
nlohmann::json runEntry(const Sweep& sweep, const SweepRun& run, int step) {
  nlohmann::json values = nlohmann::json::object(), labels = nlohmann::json::object();
  for (size_t i = 0; i < sweep.axes.size(); ++i) {
    const SweepAxis& a = sweep.axes[i];
    values[a.key] = a.values[size_t(run.choice[i])];
    labels[a.key] = a.labels[size_t(run.choice[i])];
  }
  return {{"run", run.index}, {"dir", run.dir},
          {"values", values}, {"labels", labels},
          {"step", step},     {"final_frame", (fs::path(run.dir) / stepFrameName(step)).string()}};
}

}  // namespace

Sweep readSweep(const fs::path& file) {
  Sweep sweep;
  sweep.file = fs::absolute(file);
  const fs::path dir = sweep.file.parent_path();
  const toml::table root = parseTomlFile(file, "sweep file");
  checkKeys(root, {"base", "scene", "axis", "output"}, "", file);
  const toml::table base = baseScene(root, file, dir);
  const std::vector<AxisNodes> axes = readAxes(root, file);
  readOutput(root, file, sweep);

  int64_t count = 1;
  for (const AxisNodes& a : axes) {
    count *= int64_t(a.values->size());
    if (count > kMaxRuns)
      throw InputError(file.string(), fmt::format("more than {} runs in the grid", kMaxRuns));
    sweep.axes.push_back(a.axis);
  }
  for (int k = 0; k < int(count); ++k) {
    SweepRun run;
    run.index = k;
    run.dir = fmt::format("runs/{:04d}", k);
    run.choice.resize(axes.size());
    toml::table scene = base;
    for (int i = int(axes.size()) - 1, rest = k; i >= 0; --i) {  // the last axis fastest
      const int n = int(axes[size_t(i)].values->size());
      run.choice[size_t(i)] = rest % n;
      rest /= n;
    }
    for (size_t i = 0; i < axes.size(); ++i)
      setPath(scene, axes[i].axis.key, *axes[i].values->get(size_t(run.choice[i])), file);
    absolutizeModel(scene, dir);
    run.scene_toml = tomlText(scene) + "\n";
    // Every run's scene is checked now, so that a bad key fails before any run starts.
    const Scene parsed =
        parseScene(run.scene_toml, fmt::format("{} (run {:04d})", file.string(), k), dir);
    if (parsed.simulation.steps < 1)
      throw InputError(file.string(), fmt::format("run {:04d}: simulation.steps must be >= 1 in "
                                                  "a sweep (its final frame is a step frame)",
                                                  k));
    sweep.runs.push_back(std::move(run));
  }
  return sweep;
}

bool sweepRunComplete(const fs::path& out, const SweepRun& run) {
  return fs::is_regular_file(markerFile(out, run));
}

SweepCounts runSweep(const Sweep& sweep, const fs::path& out, const Shard& shard, bool quiet) {
  prepareOutputDirectory(out);
  SweepCounts counts;
  for (const SweepRun& run : sweep.runs) {
    if (!shard.owns(run.index)) continue;
    if (sweepRunComplete(out, run)) {
      ++counts.skipped;
      continue;
    }
    // A run without its marker was interrupted: start it again from nothing.
    const fs::path dir = out / run.dir;
    fs::remove_all(dir);
    prepareOutputDirectory(dir);
    writeFileAtomic(dir / "scene.toml", run.scene_toml);
    if (!quiet) std::fprintf(stderr, "windworn: sweep run %s\n", run.dir.c_str());
    RunOptions o;
    o.scene_file = (dir / "scene.toml").string();
    o.output = dir;
    o.frame_width = sweep.frame_width;
    o.frame_height = sweep.frame_height;
    o.heatmap = sweep.heatmap;
    o.turntable = 0;
    o.final_frame_only = true;
    o.profile = false;  // timings would make two runs of the same sweep differ
    o.contact_sheet = false;
    o.quiet = true;
    const nlohmann::json summary = runScene(o);
    writeFileAtomic(markerFile(out, run),
                    runEntry(sweep, run, summary["step"].get<int>()).dump(2) + "\n");
    ++counts.ran;
  }
  return counts;
}

void gatherSweep(const Sweep& sweep, const fs::path& out) {
  std::vector<std::string> missing;
  for (const SweepRun& run : sweep.runs)
    if (!sweepRunComplete(out, run)) missing.push_back(run.dir);
  if (!missing.empty()) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 8; ++i) list += (i ? ", " : "") + missing[i];
    if (missing.size() > 8) list += fmt::format(" and {} more", missing.size() - 8);
    throw InputError(out.string(), fmt::format("sweep incomplete: {} of {} runs not done ({})",
                                               missing.size(), sweep.runs.size(), list));
  }
  nlohmann::json runs = nlohmann::json::array(), axes = nlohmann::json::array();
  for (const SweepAxis& a : sweep.axes)
    axes.push_back({{"key", a.key}, {"values", a.values}, {"labels", a.labels}});
  std::string csv = "run,dir";
  for (const SweepAxis& a : sweep.axes) csv += "," + csvField(a.key);
  csv += ",step,final_frame\n";
  std::vector<fs::path> frames;
  std::vector<std::string> labels;
  for (const SweepRun& run : sweep.runs) {
    std::ifstream in(markerFile(out, run));
    const nlohmann::json entry = nlohmann::json::parse(in, nullptr, false);
    if (entry.is_discarded() || !entry.contains("final_frame"))
      throw InputError(markerFile(out, run).string(), "not a sweep run marker");
    runs.push_back(entry);
    csv += fmt::format("{},{}", run.index, run.dir);
    std::string label = fmt::format("{}", run.index);
    for (const SweepAxis& a : sweep.axes) {
      const std::string l = entry["labels"][a.key].get<std::string>();
      csv += "," + csvField(l);
      label += (label.find(':') == std::string::npos ? ": " : ", ") + l;
    }
    csv +=
        fmt::format(",{},{}\n", entry["step"].get<int>(), entry["final_frame"].get<std::string>());
    frames.push_back(out / entry["final_frame"].get<std::string>());
    labels.push_back(label);
  }
  writeFileAtomic(
      out / "index.json",
      nlohmann::json{{"sweep", sweep.file.string()}, {"axes", axes}, {"runs", runs}}.dump(2) +
          "\n");
  writeFileAtomic(out / "index.csv", csv);
  writeContactSheet(frames, out / "contact_sheet.png", sweep.thumb_width, labels);
}

namespace {

/// `--slurm`: one array task per shard, then the gather step.
int writeSweepJob(const Sweep& sweep, const fs::path& out, SlurmOptions slurm, bool json) {
  prepareOutputDirectory(out);
  slurm.tasks = std::min(slurm.tasks, int(sweep.runs.size()));  // no task without a run
  const std::string command =
      fmt::format("{} sweep {} -o {}", shellQuote(currentExecutable().string()),
                  shellQuote(sweep.file.string()), shellQuote(fs::absolute(out).string()));
  SlurmJob job;
  job.name = "windworn-sweep";
  job.directory = out / "slurm";
  job.task_body = fmt::format("exec {} --shard \"$SLURM_ARRAY_TASK_ID/{}\"", command, slurm.tasks);
  job.gather_body = fmt::format("exec {} --gather", command);
  return finishSlurmJob(job, slurm, json);
}

}  // namespace

Subcommand addSweepCommand(CLI::App& app) {
  struct Flags {
    std::string sweep, output, shard;
    bool gather = false, quiet = false, json = false;
    SlurmOptions slurm;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run a grid of scenes (a base scene and axes of values), or one shard of it");
  cmd->add_option("sweep", f->sweep, "Sweep file (TOML, docs/cluster.md)")->required();
  cmd->add_option("-o,--output", f->output, "Output directory")->required();
  cmd->add_option("--shard", f->shard,
                  "Only shard I of N (0-based: run k belongs to shard k mod N); no gather");
  cmd->add_flag("--gather", f->gather,
                "Only the index and contact sheet of the finished runs (after the shards)");
  cmd->add_flag("--json", f->json, "Print a JSON summary on stdout");
  cmd->add_flag("-q,--quiet", f->quiet, "No progress on stderr");
  addSlurmFlags(*cmd, f->slurm);
  return {cmd, [f] {
            validateSlurmOptions(f->slurm);
            if (f->gather && !f->shard.empty())
              throw InputError("--gather", "cannot be combined with --shard");
            if (f->slurm.enabled && (f->gather || !f->shard.empty()))
              throw InputError("--slurm", "makes the shards itself; drop --shard and --gather");
            const Shard shard = f->shard.empty() ? Shard{} : parseShard(f->shard, "--shard");
            const Sweep sweep = readSweep(f->sweep);
            const fs::path out(f->output);
            if (f->slurm.enabled) return writeSweepJob(sweep, out, f->slurm, f->json);
            SweepCounts counts;
            if (!f->gather) counts = runSweep(sweep, out, shard, f->quiet);
            // One process that ran every shard gathers too; a shard leaves it to --gather.
            const bool gathered = f->gather || f->shard.empty();
            if (gathered) gatherSweep(sweep, out);
            progress(f->quiet, fmt::format("windworn: sweep {}: {} runs, {} run now, {} already "
                                           "complete{}",
                                           out.string(), sweep.runs.size(), counts.ran,
                                           counts.skipped, gathered ? "; index written" : ""));
            if (f->json)
              std::cout << nlohmann::json{{"runs", sweep.runs.size()},
                                          {"ran", counts.ran},
                                          {"skipped", counts.skipped},
                                          {"gathered", gathered}}
                               .dump()
                        << std::endl;
            return 0;
          }};
}

}  // namespace windworn
