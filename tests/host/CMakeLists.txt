windworn_add_test(test_host
  SOURCES test_scene.cpp test_simulation.cpp test_cli.cpp
  LIBS windworn::host windworn::preprocess fmt::fmt)
target_include_directories(test_host PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
