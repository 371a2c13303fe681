# windworn::cli — the command line on CLI11: one source file per subcommand (run, preprocess,
# export, stats, simulate, render, sweep, info, bench), frame ranges and shards, the Slurm
# scripts, the argument helpers they share, and the pieces
# `windworn run` reuses (model sources, per-step frames, the turntable video), and the figures
# `windworn stats` prints (state_stats, callable without the CLI); the `windworn` executable is a
# thin main() on top.
add_library(windworn_cli
  src/cli.cpp
  src/arguments.cpp
  src/run.cpp
  src/preprocess.cpp
  src/export.cpp
  src/stats.cpp
  src/state_stats.cpp
  src/simulate.cpp
  src/render.cpp
  src/info.cpp
  src/bench.cpp
  src/model_source.cpp
  src/step_frames.cpp
  src/turntable_video.cpp
  src/frame_range.cpp
  src/sweep.cpp
  src/slurm.cpp
)
add_library(windworn::cli ALIAS windworn_cli)
target_include_directories(windworn_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(windworn_cli PRIVATE WINDWORN_VERSION="${PROJECT_VERSION}")
target_link_libraries(windworn_cli
  PUBLIC windworn::sim windworn::render
  PRIVATE CLI11::CLI11 fmt::fmt tomlplusplus::tomlplusplus OpenImageIO::OpenImageIO Threads::Threads windworn::warnings)

add_executable(windworn src/main.cpp)
target_link_libraries(windworn PRIVATE windworn::cli windworn::warnings)
