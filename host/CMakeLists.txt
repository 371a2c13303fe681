# windworn::host — OpenCL host code (context, program builds, simulation driver), scene files,
# and the CLI; the `windworn` executable is a thin main() on top.
add_library(windworn_host
  src/opencl_context.cpp
  src/simulation.cpp
  src/base_projection.cpp
  src/scene.cpp
  src/cli.cpp
  src/bench.cpp
  src/run.cpp
)
add_library(windworn::host ALIAS windworn_host)
target_include_directories(windworn_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(windworn_host PUBLIC
  CL_HPP_ENABLE_EXCEPTIONS CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120 WINDWORN_VERSION="${PROJECT_VERSION}")
target_link_libraries(windworn_host
  PUBLIC windworn::preprocess windworn::kernels OpenCL::OpenCL OpenCL::HeadersCpp
  PRIVATE tomlplusplus::tomlplusplus CLI11::CLI11 fmt::fmt Threads::Threads windworn::warnings)

if(TARGET windworn_render)
  target_link_libraries(windworn_host PUBLIC windworn::render)
  target_compile_definitions(windworn_host PUBLIC WINDWORN_WITH_RENDER=1)
endif()

add_executable(windworn src/main.cpp)
target_link_libraries(windworn PRIVATE windworn::host windworn::warnings)
