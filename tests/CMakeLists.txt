find_package(GTest REQUIRED)
include(GoogleTest)

# Test data by path from CMake, never relative paths.
set(WINDWORN_TEST_DEFINITIONS
  WINDWORN_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  WINDWORN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  WINDWORN_BINARY_DIR="${PROJECT_BINARY_DIR}"
  WINDWORN_EXE="$<TARGET_FILE:windworn>")

# windworn_add_test(NAME SOURCES... LIBS ...)
function(windworn_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main windworn::warnings)
  target_compile_definitions(${name} PRIVATE ${WINDWORN_TEST_DEFINITIONS})
  add_dependencies(${name} windworn)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(preprocess)
add_subdirectory(kernels)
add_subdirectory(host)
if(WINDWORN_BUILD_RENDER)
  add_subdirectory(render)
endif()
