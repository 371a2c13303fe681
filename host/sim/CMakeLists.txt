# windworn::sim — the simulation without the command line: OpenCL device selection and program
# builds, the simulation driver and its profiling, the base-mesh projection of the curvature,
# scenes (structs, validation, TOML files, the JSON copy in states) and their kernel parameters.
add_library(windworn_sim
  src/opencl_context.cpp
  src/simulation.cpp
  src/simulation_profile.cpp
  src/simulation_inputs.cpp
  src/base_projection.cpp
  src/thin_parts.cpp
  src/scene.cpp
  src/scene_file.cpp
  src/kernel_params.cpp
)
add_library(windworn::sim ALIAS windworn_sim)
target_include_directories(windworn_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(windworn_sim PUBLIC
  CL_HPP_ENABLE_EXCEPTIONS CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(windworn_sim
  PUBLIC windworn::contract windworn::preprocess windworn::kernels OpenCL::OpenCL OpenCL::HeadersCpp
         nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus fmt::fmt glm::glm windworn::warnings)
