# Host tests, one executable per label: scenes and their kernel parameters, the CLI's refusals
# of bad input, the turntable video and `windworn stats` need no device (unit); the simulation
# and the CLI runs that simulate use PoCL (opencl); `windworn render` as a library call renders
# (gl).
windworn_add_test(test_scene LABEL unit
  SOURCES test_scene.cpp
  LIBS windworn::sim)
windworn_add_test(test_cli_input LABEL unit
  SOURCES test_cli_input.cpp
  LIBS windworn::preprocess)
windworn_add_test(test_turntable_video LABEL unit
  SOURCES test_turntable_video.cpp
  LIBS windworn::cli)
# The figures of `windworn stats` on states built in the test, and the command on them.
windworn_add_test(test_state_stats LABEL unit
  SOURCES test_state_stats.cpp
  LIBS windworn::cli windworn::preprocess)
# The surface's pieces, the texels across thin parts and the clamp that follows the far side.
windworn_add_test(test_thin_parts LABEL unit
  SOURCES test_thin_parts.cpp
  LIBS windworn::sim)
windworn_add_test(test_simulation LABEL opencl
  SOURCES test_simulation.cpp
  LIBS windworn::sim windworn::preprocess)

# The resume tests kill a run mid-way: a test-only front end of the CLI raises SIGKILL after the
# step given as its first argument (the shipped `windworn` has no such switch).
add_executable(windworn_abort_after_step abort_after_step.cpp)
target_link_libraries(windworn_abort_after_step PRIVATE windworn::cli windworn::warnings)
windworn_add_test(test_cli LABEL opencl
  SOURCES test_cli.cpp
  LIBS windworn::preprocess
  DEFINITIONS WINDWORN_ABORT_EXE="$<TARGET_FILE:windworn_abort_after_step>")
add_dependencies(test_cli windworn_abort_after_step)

windworn_add_test(test_render_command LABEL gl
  SOURCES test_render_command.cpp
  LIBS windworn::cli windworn::render windworn::preprocess OpenImageIO::OpenImageIO)

# Frame ranges and shards (no device); split work without a scheduler: step frame ranges and
# sweep shards, resume and gather against one run (PoCL); split turntables (llvmpipe).
windworn_add_test(test_frame_range LABEL unit
  SOURCES test_frame_range.cpp
  LIBS windworn::cli)
windworn_add_test(test_split_work LABEL opencl
  SOURCES test_split_work.cpp
  LIBS windworn::preprocess)
windworn_add_test(test_split_render LABEL gl
  SOURCES test_split_render.cpp
  LIBS windworn::preprocess OpenImageIO::OpenImageIO)
# The same on a one-node Slurm cluster started by the test (scripts/slurm-local.sh; skipped
# where it cannot run). One cluster at a time: the tests run in separate processes.
windworn_add_test(test_slurm LABEL opencl
  SOURCES test_slurm.cpp
  LIBS windworn::preprocess
  PROPERTIES RESOURCE_LOCK slurm_cluster)
