# windworn::kernels — the OpenCL C sources (valid standalone .cl files), embedded at build time
# into a registry name -> source, and their scalar C++ references used by the tests and the
# benchmark. A development switch (WINDWORN_KERNEL_DIR) makes the host load them from disk.
set(WINDWORN_KERNEL_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/windworn_shared.h
  ${CMAKE_CURRENT_SOURCE_DIR}/common.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/erosion_height.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/write_erosion.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/lowpass.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/add_erosion.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/update_normals.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/update_curvature.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/restrict_to_base.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/smooth_base.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/prolong_from_base.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/refresh_gutters.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/shelter_clear.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/shelter_splat.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/shelter_exposure.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/triad.cl
)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp)
include(${PROJECT_SOURCE_DIR}/cmake/embed_sources.cmake)
windworn_embed_sources(
  OUTPUT ${embedded}
  HEADER windworn/kernel_sources.h
  NAMESPACE windworn
  FUNCTION embeddedKernelSources
  TYPE EmbeddedSource
  COMMENT "Embedding OpenCL kernels"
  FILES ${WINDWORN_KERNEL_FILES})

add_library(windworn_kernels ${embedded} src/kernel_sources.cpp src/reference.cpp)
add_library(windworn::kernels ALIAS windworn_kernels)
target_include_directories(windworn_kernels PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(windworn_kernels PUBLIC
  WINDWORN_KERNEL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(windworn_kernels PUBLIC windworn::contract PRIVATE glm::glm windworn::warnings)
