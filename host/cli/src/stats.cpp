// `windworn stats STATE [--json] [--self-intersections]`: the figures a user checks after a run
// (state_stats.h).
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "subcommands.h"
#include "windworn/state_stats.h"

namespace windworn {
namespace fs = std::filesystem;

Subcommand addStatsCommand(CLI::App& app) {
  struct Flags {
    std::string input;
    bool json = false;
    StatsOptions options;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* cmd = app.add_subcommand(
      "stats", "Figures of a state: eroded volume, depth, windward/lee ratio, roughness");
  cmd->add_option("state", f->input, "State bundle")->required();
  cmd->add_flag("--json", f->json, "One JSON object on stdout");
  cmd->add_flag("--self-intersections", f->options.self_intersections,
                "Also count the face pairs of the exported surfaces that intersect (slow)");
  return {cmd, [f] {
            const StateStats stats = readStateStats(fs::path(f->input), f->options);
            if (f->json) {
              nlohmann::json j = {{"state", f->input}};
              j.update(stateStatsJson(stats));
              std::cout << j.dump() << "\n";
            } else {
              std::cout << fmt::format("{:<34} {}\n", "state", f->input) << stateStatsText(stats);
            }
            return 0;
          }};
}

}  // namespace windworn
