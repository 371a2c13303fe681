// `windworn bench` (docs/design.md §7), after clpeak's run_kernel: per atlas size, ms per step of
// the six kernels and the refreshes from profiling events after warm-up, per-kernel ms, bytes moved
// per step, the bandwidth of a triad kernel on the same device in the same run, their ratio, and
// the scalar C++ reference's ms per step; the renderer's lines; the mesh pipeline's seconds per
// stage and quality metrics on the bunny at 1024^2. One JSON object per line on stdout. With
// --corpus DIR instead: the corpus sweep (every mesh file under DIR through `windworn preprocess`
// in a child process each: outcome, seconds, peak memory, metrics or the error line).
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "subcommands.h"
#include "windworn/bundle.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"
#include "windworn/opencl_context.h"
#include "windworn/parametric.h"
#include "windworn/reference.h"
#include "windworn/render_bench.h"
#include "windworn/simulation.h"

namespace windworn {
namespace {

struct BenchOptions {
  bool quick = false;            // fewer steps and repetitions
  bool json = true;              // output is JSON lines either way
  bool preprocess_only = false;  // --preprocess-only: the mesh pipeline's lines alone
  // Meshes for the preprocess benchmark (--mesh); empty: the bunny of the libcgal-demo corpus
  // when it is installed.
  std::vector<std::string> meshes;
  // The corpus sweep (--corpus DIR): every mesh file under DIR through `windworn preprocess` in
  // a child process each, instead of the benchmarks.
  std::string corpus;
  int resolution = 512;  // --resolution of the sweep
  double timeout = 600;  // --timeout: seconds per mesh before the child is killed
  int jobs = 1;          // --jobs: meshes preprocessed at once
  std::string resume;    // --resume: an earlier sweep's JSON lines; their meshes are not rerun
};

/// Best-of-N triad bandwidth in GB/s (12 bytes per element: two reads and a write).
double triadBandwidth(OpenClContext& cl, size_t elements, int repetitions) {
  const cl::Context& ctx = cl.context();
  const std::vector<float> ones(elements, 1.0f);
  cl::Buffer a(ctx, CL_MEM_READ_WRITE, elements * sizeof(float));
  cl::Buffer b(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, elements * sizeof(float),
               const_cast<float*>(ones.data()));
  cl::Buffer c(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, elements * sizeof(float),
               const_cast<float*>(ones.data()));
  cl::Kernel k = cl.kernel("triad");
  k.setArg(0, a);
  k.setArg(1, b);
  k.setArg(2, c);
  k.setArg(3, 3.0f);
  double best = 1e30;
  for (int r = 0; r < repetitions + 1; ++r) {  // the first launch is warm-up
    cl::Event e;
    cl.queue().enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(elements), cl::NullRange, nullptr,
                                    &e);
    e.wait();
    const double s = double(e.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                            e.getProfilingInfo<CL_PROFILING_COMMAND_START>()) *
                     1e-9;
    if (r > 0) best = std::min(best, s);
  }
  return 12.0 * double(elements) / best * 1e-9;
}

/// The libcgal-demo corpus archive (Debian's libcgal-demo); the preprocess benchmark's default
/// mesh is its bunny, extracted with tar into a temporary directory.
constexpr const char* kCorpusArchive = "/usr/share/doc/libcgal-dev/data.tar.gz";
constexpr const char* kCorpusBunny = "data/meshes/bunny00.off";

/// One line per mesh: preprocess at 1024^2, seconds per stage and the quality metrics against
/// the preprocess targets (<= 15 s in all for the bunny on 2 cores, the bundle's write included;
/// hausdorff_rel <= 0.005, hits >= 0.995, 0 violations).
void preprocessBench(const BenchOptions& options) {
  namespace fs = std::filesystem;
  std::vector<std::string> meshes = options.meshes;
  fs::path extracted;
  if (meshes.empty()) {
    if (!fs::exists(kCorpusArchive)) {
      std::cout << nlohmann::json{{"bench", "preprocess"},
                                  {"skipped",
                                   std::string(kCorpusArchive) +
                                       " not found (install libcgal-demo) and no --mesh"}}
                       .dump()
                << std::endl;
      return;
    }
    extracted = fs::temp_directory_path() / fmt::format("windworn-bench-{}", ::getpid());
    fs::create_directories(extracted);
    const std::string cmd =
        fmt::format("tar -xzf {} -C {} {}", kCorpusArchive, extracted.string(), kCorpusBunny);
    if (std::system(cmd.c_str()) != 0) {
      fs::remove_all(extracted);
      throw Error("cannot extract " + std::string(kCorpusBunny) + " from " + kCorpusArchive);
    }
    meshes.push_back((extracted / kCorpusBunny).string());
  }
  for (const std::string& mesh : meshes) {
    MeshPreprocessOptions mo;
    mo.resolution = 1024;
    mo.progress = false;
    mo.accept_quality = true;  // the figures either way; quality_targets_met says which
    PreprocessReport r;
    const auto t0 = std::chrono::steady_clock::now();
    const ModelBundle model = preprocessMesh(mesh, mo, &r);
    // The bundle written too, as `windworn preprocess` writes it: the user's wall time.
    const auto t1 = std::chrono::steady_clock::now();
    const fs::path out =
        fs::temp_directory_path() / fmt::format("windworn-bench-{}.model", ::getpid());
    writeModelBundle(out, model);
    const auto t2 = std::chrono::steady_clock::now();
    fs::remove_all(out);
    const double write = std::chrono::duration<double>(t2 - t1).count();
    const double total = std::chrono::duration<double>(t2 - t0).count();
    nlohmann::json stages = nlohmann::json::object();
    for (const auto& [name, sec] : r.seconds) stages[name] = sec;
    const bool quality = model.manifest.value("quality_targets_met", false);
    nlohmann::json line = {{"bench", "preprocess"},
                           {"mesh", fs::path(mesh).filename().string()},
                           {"input_faces", r.input_faces},
                           {"resolution", mo.resolution},
                           {"seconds", stages},
                           {"write_s", write},
                           {"total_s", total},
                           {"hausdorff_rel", r.hausdorff_rel},
                           {"ray_hit_fraction", r.ray_hit_fraction},
                           {"atlas_coverage", r.atlas_coverage},
                           {"heightfield_violations", r.heightfield_violations},
                           {"base_faces", r.base_faces},
                           {"charts", r.charts},
                           {"holes_filled", r.holes.filled},
                           {"quality_targets_met", quality},
                           {"target_total_s", 15.0}};
    std::cout << line.dump() << std::endl;
  }
  if (!extracted.empty()) fs::remove_all(extracted);
}

/// One mesh of a corpus sweep: `windworn preprocess FILE -o TMP --resolution R --quiet` in a child
/// process (its own process group, so a timeout kills all of it), its exit status, wall seconds,
/// CPU seconds and peak resident memory (wait4's rusage: on a shared machine the CPU seconds
/// say more than the wall seconds) and the last line of its stderr.
struct ChildRun {
  int exit_code = -1;  // -1: killed by a signal
  int signal = 0;
  bool timed_out = false;
  double seconds = 0, cpu_seconds = 0, peak_rss_mb = 0;
  std::string last_line;
};

/// A running child of the sweep.
struct Child {
  size_t index = 0;  // into the sweep's file list
  pid_t pid = -1;
  std::filesystem::path out, log;
  std::chrono::steady_clock::time_point start;
  ChildRun run;
};

void startPreprocessChild(Child& c, const std::string& mesh, int resolution, int threads) {
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  std::vector<std::string> args = {self,
                                   "preprocess",
                                   mesh,
                                   "-o",
                                   c.out.string(),
                                   "--resolution",
                                   std::to_string(resolution),
                                   "--quiet"};
  if (threads > 0) args.insert(args.end(), {"--threads", std::to_string(threads)});
  c.start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) throw Error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::setpgid(0, 0);
    const int fd = ::open(c.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(self.c_str(), argv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  c.pid = pid;
}

/// True when the child has ended (its run filled in); kills it past `timeout` seconds.
bool pollPreprocessChild(Child& c, double timeout) {
  int status = 0;
  struct rusage usage {};
  const pid_t done = ::wait4(c.pid, &status, WNOHANG, &usage);
  if (done < 0 && errno != EINTR) throw Error(std::string("wait4: ") + std::strerror(errno));
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - c.start).count();
  if (done != c.pid) {
    if (!c.run.timed_out && s > timeout) {
      c.run.timed_out = true;
      ::kill(-c.pid, SIGKILL);
    }
    return false;
  }
  ChildRun& run = c.run;
  run.seconds = s;
  run.peak_rss_mb = double(usage.ru_maxrss) / 1024.0;  // kilobytes on Linux
  run.cpu_seconds = double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                    1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  if (WIFEXITED(status)) run.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) run.signal = WTERMSIG(status);
  std::ifstream in(c.log);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) run.last_line = line;
  return true;
}

/// True for the mesh files the pipeline reads (by extension, case-insensitive).
bool isMeshFile(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".off" || ext == ".obj" || ext == ".ply" || ext == ".stl";
}

/// `windworn bench --corpus DIR`: every mesh file under DIR (recursively, sorted), one JSON line
/// each with its outcome: "meets_bars" (exit 0 and the manifest's metrics meet the bars),
/// "clear_error" (exit 2 with its one line), or "other" (a crash, a kill, a timeout, exit 1, or
/// exit 0 with a missed bar); then a summary line with the counts.
int corpusSweep(const BenchOptions& options) {
  namespace fs = std::filesystem;
  const fs::path dir = options.corpus;
  if (!fs::is_directory(dir)) throw InputError(options.corpus, "not a directory");
  if (options.resolution < 64 || options.resolution > 8192)
    throw InputError("--resolution", fmt::format("{} outside [64, 8192]", options.resolution));
  if (!(options.timeout > 0)) throw InputError("--timeout", "must be positive");
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && isMeshFile(e.path())) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  // --resume: the lines of an earlier sweep (same resolution) stand for their meshes.
  std::map<std::string, nlohmann::json> earlier;
  if (!options.resume.empty()) {
    std::ifstream in(options.resume);
    if (!in) throw InputError(options.resume, "cannot open the earlier sweep's output");
    for (std::string text; std::getline(in, text);) {
      nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
      if (j.is_object() && j.value("bench", "") == "corpus" &&
          j.value("resolution", 0) == options.resolution && j.contains("file"))
        earlier[j["file"].get<std::string>()] = j;
    }
  }
  const fs::path work = fs::temp_directory_path() / fmt::format("windworn-corpus-{}", ::getpid());
  fs::create_directories(work);
  const MeshPreprocessOptions bars;  // the default quality bars
  std::map<std::string, int> counts = {{"meets_bars", 0}, {"clear_error", 0}, {"other", 0}};
  const auto t0 = std::chrono::steady_clock::now();
  const int jobs = std::max(1, options.jobs);
  // Each child's threads: the cores shared out (the wrap is serial, so jobs > 1 fills the cores
  // a single run leaves idle).
  const int threads = jobs > 1 ? std::max(1, int(std::thread::hardware_concurrency()) / jobs) : 0;
  auto report = [&](const nlohmann::json& line) {
    ++counts[line.value("outcome", "other")];
    std::cout << line.dump() << std::endl;
    std::cerr << fmt::format("windworn: {:<44} {:<11} {:7.1f} s {:7.0f} MB  {}\n",
                             line.value("file", ""), line.value("outcome", "other"),
                             line.value("seconds", 0.0), line.value("peak_rss_mb", 0.0),
                             line.value("error", ""));
  };
  auto finish = [&](const Child& c) {
    const fs::path& file = files[c.index];
    const ChildRun& run = c.run;
    nlohmann::json line = {{"bench", "corpus"},
                           {"file", file.lexically_relative(dir).string()},
                           {"resolution", options.resolution},
                           {"seconds", run.seconds},
                           {"cpu_seconds", run.cpu_seconds},
                           {"peak_rss_mb", run.peak_rss_mb},
                           {"exit", run.exit_code}};
    std::string outcome = "other";
    if (run.timed_out) {
      line["error"] = fmt::format("timeout after {} s", options.timeout);
    } else if (run.signal) {
      line["error"] = fmt::format("killed by signal {} ({})", run.signal, strsignal(run.signal));
    } else if (run.exit_code == 2) {
      outcome = "clear_error";
      line["error"] = run.last_line;
    } else if (run.exit_code == 0) {
      nlohmann::json manifest;
      std::ifstream in(c.out / "manifest.json");
      try {
        in >> manifest;
      } catch (const std::exception&) {
        manifest = nlohmann::json::object();
      }
      const nlohmann::json q = manifest.value("quality", nlohmann::json::object());
      line["metrics"] = {
          {"hausdorff_rel", q.value("hausdorff_rel", -1.0)},
          {"ray_hit_fraction", q.value("ray_hit_fraction", -1.0)},
          {"heightfield_violations", q.value("heightfield_violations", -1)},
          {"atlas_coverage", q.value("atlas_coverage", -1.0)},
          {"base_faces", manifest.value("base_faces", -1)},
          {"charts", manifest.value("charts", -1)},
          // What the bake repaired (docs/design.md, bake): rim texels counted as hits, faces
          // read from behind, rounds of bake directions turned off grazing walls.
          {"rim_texels", q.value("rim_texels", 0)},
          {"turned_over_faces", q.value("turned_over_faces", 0)},
          {"direction_repair_rounds",
           q.value("direction_repair", nlohmann::json::object()).value("rounds", 0)},
          {"attempts",
           manifest.contains("preprocess")
               ? manifest["preprocess"].value("attempts", nlohmann::json::array()).size()
               : 0}};
      const double h = q.value("hausdorff_rel", 1e30), hit = q.value("ray_hit_fraction", -1.0);
      const long v = q.value("heightfield_violations", long(1) << 40);
      if (h <= bars.max_hausdorff && hit >= bars.min_hit_fraction && v <= bars.max_violations)
        outcome = "meets_bars";
      else
        line["error"] = "exit 0 with a missed bar";
    } else {
      line["error"] = fmt::format("exit {}: {}", run.exit_code, run.last_line);
    }
    line["outcome"] = outcome;
    report(line);
    fs::remove_all(c.out.parent_path());
  };
  std::vector<Child> running;
  size_t next = 0;
  while (next < files.size() || !running.empty()) {
    while (next < files.size() && int(running.size()) < jobs) {
      const size_t i = next++;
      const auto it = earlier.find(files[i].lexically_relative(dir).string());
      if (it != earlier.end()) {
        report(it->second);
        continue;
      }
      Child c;
      c.index = i;
      const fs::path slot = work / std::to_string(i);
      fs::create_directories(slot);
      c.out = slot / "model";
      c.log = slot / "log.txt";
      startPreprocessChild(c, files[i].string(), options.resolution, threads);
      running.push_back(std::move(c));
    }
    bool ended = false;
    for (size_t k = 0; k < running.size();) {
      if (pollPreprocessChild(running[k], options.timeout)) {
        finish(running[k]);
        running.erase(running.begin() + long(k));
        ended = true;
      } else {
        ++k;
      }
    }
    if (!ended) ::usleep(20000);
  }
  fs::remove_all(work);
  nlohmann::json summary = {
      {"bench", "corpus_summary"},
      {"dir", dir.string()},
      {"resolution", options.resolution},
      {"meshes", files.size()},
      {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
  for (const auto& [k, n] : counts) summary[k] = n;
  std::cout << summary.dump() << std::endl;
  return 0;
}

int runBench(const BenchOptions& options) {
  if (!options.corpus.empty()) return corpusSweep(options);
  if (options.preprocess_only) {
    preprocessBench(options);
    return 0;
  }
  OpenClContext cl;
  const DeviceInfo info = cl.info();
  const std::vector<int> sizes = {512, 1024, 2048};
  const int steps = options.quick ? 3 : 10;
  // Triad arrays: 3 x 128 MiB, far beyond any cache, measured once per size next to the steps.
  const size_t triad_elements = options.quick ? (size_t(1) << 24) : (size_t(1) << 25);
  for (int size : sizes) {
    ParametricOptions popt;
    popt.shape = "torus";
    popt.resolution = size;
    const ModelBundle model = makeParametricModel(popt);
    // Both physics on the same model and device: the aeolian step includes its sheltering pass.
    for (ErosionModel physics : {ErosionModel::Seed, ErosionModel::Aeolian}) {
      Scene scene;
      scene.simulation.model = physics;
      Simulation sim(cl, model, scene);
      sim.step();  // warm-up: first launches build and JIT the work-group functions
      sim.step();
      sim.resetProfile();
      for (int s = 0; s < steps; ++s) sim.step();
      const nlohmann::json profile = sim.profileJson();
      const double step_ms = profile["step_ms"]["mean"].get<double>();
      const double triad_gbps = triadBandwidth(cl, triad_elements, options.quick ? 3 : 5);
      const double bytes = sim.bytesPerStep();
      const double limit_ms = bytes / (triad_gbps * 1e9) * 1e3;

      // The scalar reference for the same step (single thread, double where the kernels use
      // float); fewer repetitions at the large sizes.
      reference::State ref = sim.referenceState(model);
      const int ref_steps = size >= 2048 || options.quick ? 1 : 2;
      const auto t0 = std::chrono::steady_clock::now();
      for (int s = 0; s < ref_steps; ++s) reference::step(ref);
      const double ref_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
          ref_steps;

      nlohmann::json line;
      line["bench"] = "simulation";
      line["model"] = modelName(physics);
      line["substeps"] = sim.substeps();
      line["device"] = info.device;
      line["atlas"] = size;
      line["texels"] = size_t(size) * size;
      line["steps_timed"] = steps;
      line["step_ms"] = step_ms;
      line["step_ms_min"] = profile["step_ms"]["min"];
      nlohmann::json kernels;
      for (const auto& k : profile["kernels"]) kernels[k["name"].get<std::string>()] = k["mean_ms"];
      line["kernel_ms"] = kernels;
      line["bytes_per_step"] = bytes;
      line["smoothing_iterations"] = sim.smoothingIterations();
      line["achieved_gbps"] = bytes / (step_ms * 1e-3) * 1e-9;
      line["triad_gbps"] = triad_gbps;
      line["bandwidth_limit_ms"] = limit_ms;
      line["ratio_to_bandwidth_limit"] = step_ms / limit_ms;
      line["reference_ms_per_step"] = ref_ms;
      line["speedup_vs_reference"] = ref_ms / step_ms;
      std::cout << line.dump() << std::endl;
    }
  }
  // Rendering: relief vs the tessellated reference on the torus after 10 real erosion steps,
  // at two atlas resolutions, and a 36-frame turntable with PNG encoding.
  for (int size : {512, 1024}) {
    ParametricOptions popt;
    popt.shape = "torus";
    popt.resolution = size;
    const ModelBundle model = makeParametricModel(popt);
    Simulation sim(cl, model, Scene{});
    for (int s = 0; s < 10; ++s) sim.step();
    RenderBenchOptions ro;
    ro.repetitions = options.quick ? 2 : 5;
    ro.turntable_frames = size == 1024 ? 36 : 0;
    for (const nlohmann::json& line : renderBenchmark(model, sim.state().displacement, ro))
      std::cout << line.dump() << std::endl;
  }
  preprocessBench(options);
  return 0;
}

}  // namespace

Subcommand addBenchCommand(CLI::App& app) {
  auto options = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "Benchmarks: one JSON object per line");
  cmd->add_flag("--quick", options->quick, "Fewer repetitions, smaller sizes");
  cmd->add_flag("--json", options->json, "JSON lines only (the default output is JSON too)");
  cmd->add_option("--mesh", options->meshes,
                  "Mesh to preprocess at 1024^2 (repeatable; default: the libcgal-demo bunny)");
  cmd->add_flag("--preprocess-only", options->preprocess_only,
                "Only the mesh pipeline's benchmark (the bunny, or --mesh FILE) at 1024^2");
  cmd->add_option("--corpus", options->corpus,
                  "Sweep: preprocess every mesh file under DIR (recursively) in a child process "
                  "each, one JSON line per mesh and a summary (instead of the benchmarks)");
  cmd->add_option("--resolution", options->resolution, "Sweep: atlas size in texels")
      ->capture_default_str();
  cmd->add_option("--timeout", options->timeout, "Sweep: seconds per mesh before it is killed")
      ->capture_default_str();
  cmd->add_option("--jobs", options->jobs,
                  "Sweep: meshes preprocessed at once (each with its share of the cores)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--resume", options->resume,
                  "Sweep: an earlier sweep's output (JSON lines); its meshes at the same "
                  "resolution are reported from it, not rerun");
  return {cmd, [options, cmd] {
            for (const char* flag : {"--resolution", "--timeout", "--jobs", "--resume"})
              if (cmd->count(flag) && options->corpus.empty())
                throw InputError(flag, "applies to --corpus only");
            return runBench(*options);
          }};
}

}  // namespace windworn
