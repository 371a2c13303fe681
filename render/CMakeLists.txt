# windworn::render — offscreen OpenGL 4.5 core (OSMesa or EGL surfaceless, opened at run time),
# GLSL relief mapping of the displacement atlas and the tessellated reference mode, frames and
# turntables through OpenImageIO, and the render benchmark (issue 3, DESIGN.md §5).
find_path(WINDWORN_OSMESA_INCLUDE_DIR GL/osmesa.h)
find_path(WINDWORN_EGL_INCLUDE_DIR EGL/egl.h)
find_path(WINDWORN_GLCOREARB_INCLUDE_DIR GL/glcorearb.h)
if(NOT WINDWORN_OSMESA_INCLUDE_DIR OR NOT WINDWORN_EGL_INCLUDE_DIR OR NOT WINDWORN_GLCOREARB_INCLUDE_DIR)
  message(FATAL_ERROR "windworn render: GL headers missing (install libosmesa6-dev libegl-dev "
                      "mesa-common-dev, or configure with -DWINDWORN_BUILD_RENDER=OFF)")
endif()

set(WINDWORN_SHADER_FILES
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
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded} "-DINPUTS=${WINDWORN_SHADER_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${WINDWORN_SHADER_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders"
  VERBATIM)

add_library(windworn_render
  ${embedded}
  src/gl_context.cpp
  src/gl_api.cpp
  src/shader_sources.cpp
  src/camera.cpp
  src/renderer.cpp
  src/image_output.cpp
  src/render_bench.cpp
)
add_library(windworn::render ALIAS windworn_render)
target_include_directories(windworn_render
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${WINDWORN_OSMESA_INCLUDE_DIR} ${WINDWORN_EGL_INCLUDE_DIR})
target_compile_definitions(windworn_render PRIVATE
  WINDWORN_SHADER_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/shaders")
target_link_libraries(windworn_render
  PUBLIC windworn::preprocess nlohmann_json::nlohmann_json
  PRIVATE OpenImageIO::OpenImageIO fmt::fmt glm::glm Threads::Threads ${CMAKE_DL_LIBS}
          windworn::warnings)
