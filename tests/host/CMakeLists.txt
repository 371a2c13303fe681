# Host tests, one executable per label: scenes and their kernel parameters, the CLI's refusals
# of bad input and the turntable video need no device (unit); the simulation and the CLI runs
# that simulate use PoCL (opencl); `windworn render` as a library call renders (gl).
windworn_add_test(test_scene LABEL unit
  SOURCES test_scene.cpp
  LIBS windworn::sim)
windworn_add_test(test_cli_input LABEL unit
  SOURCES test_cli_input.cpp
  LIBS windworn::preprocess)
windworn_add_test(test_simulation LABEL opencl
  SOURCES test_simulation.cpp
  LIBS windworn::sim windworn::preprocess)

windworn_add_test(test_cli LABEL opencl
  SOURCES test_cli.cpp
  LIBS windworn::preprocess)

windworn_add_test(test_render_command LABEL gl
  SOURCES test_render_command.cpp
  LIBS windworn::cli windworn::render windworn::preprocess OpenImageIO::OpenImageIO)
