find_package(GTest REQUIRED)
include(GoogleTest)

# Test data by path from CMake, never relative paths.
set(WINDWORN_TEST_DEFINITIONS
  WINDWORN_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  WINDWORN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  WINDWORN_BINARY_DIR="${PROJECT_BINARY_DIR}"
  WINDWORN_EXE="$<TARGET_FILE:windworn>")

# The support library every test links: temporary directories, CLI runs, test meshes and models,
# vector helpers, silhouette checks (tests/support/).
add_library(windworn_test_support INTERFACE)
add_library(windworn::test_support ALIAS windworn_test_support)
target_include_directories(windworn_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)

# windworn_add_test(NAME LABEL unit|opencl|gl|sample|corpus|corpus_full SOURCES... LIBS ...
#                   [TIMEOUT s] [PROPERTIES CTEST_PROPERTY VALUE ...])
# Labels: `unit` needs no device and runs in seconds (`ctest -L unit` is the fast loop);
# `opencl` runs kernels on PoCL; `gl` renders through OSMesa/llvmpipe; `sample` runs the mesh
# pipeline on a fast sample of the libcgal-demo corpus (about a minute); `corpus` on six meshes
# of it in depth (minutes); `corpus_full` sweeps all of it (hours: the release test preset
# leaves it out, the `corpus` test preset runs it).
function(windworn_add_test name)
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "SOURCES;LIBS;DEFINITIONS;PROPERTIES" ${ARGN})
  if(NOT ARG_LABEL MATCHES "^(unit|opencl|gl|sample|corpus|corpus_full)$")
    message(FATAL_ERROR "windworn_add_test(${name}): LABEL must be unit, opencl, gl, sample, "
      "corpus or corpus_full")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
    math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * 6")  # sanitized Debug builds run several times slower
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} windworn::test_support GTest::gtest
                                        GTest::gtest_main windworn::warnings)
  target_compile_definitions(${name} PRIVATE ${WINDWORN_TEST_DEFINITIONS} ${ARG_DEFINITIONS})
  add_dependencies(${name} windworn)
  if(ARG_LABEL STREQUAL "unit")
    # One CTest test per executable: its tests share their fixtures' models in one process, so
    # `ctest -L unit` stays a fast loop (the gtest output names every test).
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS ${ARG_LABEL}
                                            ${ARG_PROPERTIES})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS ${ARG_LABEL} ${ARG_PROPERTIES})
  endif()
endfunction()

add_subdirectory(contract)
add_subdirectory(preprocess)
add_subdirectory(kernels)
add_subdirectory(host)
add_subdirectory(render)
