# windworn::render — offscreen OpenGL 4.5 core (OSMesa or EGL surfaceless, opened at run time),
# GLSL relief mapping of the displacement atlas and the tessellated reference mode, frames and
# turntables through OpenImageIO, and the render benchmark (docs/design.md §5).
find_path(WINDWORN_OSMESA_INCLUDE_DIR GL/osmesa.h)
find_path(WINDWORN_EGL_INCLUDE_DIR EGL/egl.h)
find_path(WINDWORN_GLCOREARB_INCLUDE_DIR GL/glcorearb.h)
if(NOT WINDWORN_OSMESA_INCLUDE_DIR OR NOT WINDWORN_EGL_INCLUDE_DIR OR NOT WINDWORN_GLCOREARB_INCLUDE_DIR)
  message(FATAL_ERROR "windworn render: GL headers missing (install libosmesa6-dev libegl-dev "
                      "mesa-common-dev)")
endif()

set(WINDWORN_SHADER_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/bindings.h
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/common.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/fullscreen.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/relief.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/relief_common.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/relief_id.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/relief_march.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/relief_back.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/mesh.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/mesh.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/marker.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/marker.frag
)
include(${PROJECT_SOURCE_DIR}/cmake/embed_sources.cmake)
windworn_embed_sources(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp
  HEADER shader_sources.h
  NAMESPACE windworn::render_detail
  FUNCTION embeddedShaders
  TYPE "std::pair<std::string_view, std::string_view>"
  COMMENT "Embedding GLSL shaders"
  FILES ${WINDWORN_SHADER_FILES})

# The renderer's CPU side: the model analysis, the per-texel appearance maps, a frame's view,
# screen tiles and resolve. No GL calls (the unit tests in tests/render use it without a
# context).
add_library(windworn_render_cpu STATIC
  src/atlas_maps.cpp
  src/relief_mesh.cpp
  src/height_field.cpp
  src/entry_grid.cpp
  src/atlas_shading.cpp
  src/frame_view.cpp
  src/march_tiles.cpp
  src/frame_resolve.cpp
)
add_library(windworn::render_cpu ALIAS windworn_render_cpu)
target_include_directories(windworn_render_cpu
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(windworn_render_cpu
  PUBLIC windworn::contract glm::glm
  PRIVATE fmt::fmt Threads::Threads windworn::warnings)

# The renderer: context, GL resources, programs, passes, the Renderer itself, frames on disk
# and the benchmark.
add_library(windworn_render
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp
  src/gl_context.cpp
  src/gl_api.cpp
  src/gl_resources.cpp
  src/shader_sources.cpp
  src/programs.cpp
  src/gpu_model.cpp
  src/frame_targets.cpp
  src/pass_common.cpp
  src/pass_entry_faces.cpp
  src/pass_march.cpp
  src/pass_back_faces.cpp
  src/pass_mesh.cpp
  src/pass_marker.cpp
  src/renderer.cpp
  src/camera.cpp
  src/image_metrics.cpp
  src/image_output.cpp
  src/render_bench.cpp
)
add_library(windworn::render ALIAS windworn_render)
target_include_directories(windworn_render
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/src
          ${WINDWORN_OSMESA_INCLUDE_DIR} ${WINDWORN_EGL_INCLUDE_DIR})
target_compile_definitions(windworn_render PRIVATE
  WINDWORN_SHADER_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/shaders")
target_link_libraries(windworn_render
  PUBLIC windworn::contract nlohmann_json::nlohmann_json
  PRIVATE windworn::render_cpu OpenImageIO::OpenImageIO fmt::fmt glm::glm Threads::Threads
          ${CMAKE_DL_LIBS} windworn::warnings)
