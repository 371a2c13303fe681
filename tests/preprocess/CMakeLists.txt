windworn_add_test(test_preprocess
  SOURCES test_bundle.cpp test_parametric.cpp
  LIBS windworn::preprocess OpenImageIO::OpenImageIO)
target_include_directories(test_preprocess PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
