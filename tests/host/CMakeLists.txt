windworn_add_test(test_host LABEL opencl
  SOURCES test_scene.cpp test_simulation.cpp test_cli.cpp
  LIBS windworn::host windworn::preprocess fmt::fmt)
