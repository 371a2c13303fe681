cmake_minimum_required(VERSION 3.25)
project(windworn VERSION 0.1.0 LANGUAGES C CXX)

# windworn: wind erosion on meshes. One library target per top-level folder, a thin executable
# on top. See README.md for the set-up and docs/ for the design notes.

option(WINDWORN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(WINDWORN_USE_CCACHE "Use ccache when it is on the PATH" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(WINDWORN_USE_CCACHE)
  find_program(WINDWORN_CCACHE ccache)
  if(WINDWORN_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${WINDWORN_CCACHE})
    set(CMAKE_C_COMPILER_LAUNCHER ${WINDWORN_CCACHE})
  endif()
endif()

# Warnings live on an INTERFACE target that every windworn target links privately.
add_library(windworn_warnings INTERFACE)
add_library(windworn::warnings ALIAS windworn_warnings)
target_compile_options(windworn_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>)

find_package(OpenCLHeaders REQUIRED)
find_package(OpenCLHeadersCpp REQUIRED)
find_package(OpenCL REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO config lists /usr/include/opencv4 even when OpenCV's headers are not
# installed; keep only the include directories that exist.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
set(_oiio_existing "")
foreach(_dir IN LISTS _oiio_includes)
  if(EXISTS "${_dir}" OR _dir MATCHES "^\\$<")
    list(APPEND _oiio_existing "${_dir}")
  endif()
endforeach()
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_existing}")
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(glm REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(kernels)
add_subdirectory(preprocess)
add_subdirectory(render)  # before host: the command line links it
add_subdirectory(host)

if(WINDWORN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # The format check: every C++ and OpenCL source must match .clang-format.
  find_program(WINDWORN_CLANG_FORMAT NAMES clang-format clang-format-14)
  if(WINDWORN_CLANG_FORMAT)
    file(GLOB_RECURSE _format_sources CONFIGURE_DEPENDS
      ${PROJECT_SOURCE_DIR}/host/*.cpp ${PROJECT_SOURCE_DIR}/host/*.h
      ${PROJECT_SOURCE_DIR}/kernels/*.cl ${PROJECT_SOURCE_DIR}/kernels/*.h
      ${PROJECT_SOURCE_DIR}/kernels/*.cpp ${PROJECT_SOURCE_DIR}/preprocess/*.cpp
      ${PROJECT_SOURCE_DIR}/preprocess/*.h ${PROJECT_SOURCE_DIR}/render/*.cpp
      ${PROJECT_SOURCE_DIR}/render/*.h ${PROJECT_SOURCE_DIR}/tests/*.cpp
      ${PROJECT_SOURCE_DIR}/tests/*.h)
    add_test(NAME format_check
      COMMAND ${WINDWORN_CLANG_FORMAT} --dry-run --Werror ${_format_sources})
  endif()
endif()
