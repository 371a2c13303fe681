# Renderer tests, by label. `gl` (test_render): relief vs the tessellated reference, golden
# images, frame sanity, erosion visible where the wind hits, bad input, file outputs; golden
# images live in golden/, WINDWORN_GEN_REFERENCE=1 regenerates them, failures write diff images
# under the build tree. `unit` (test_render_cpu): the renderer's CPU side (model analysis,
# appearance maps, frame resolve) without a GL context.
windworn_add_test(test_render LABEL gl
  SOURCES test_renderer.cpp test_golden.cpp
  LIBS windworn::render windworn::preprocess OpenImageIO::OpenImageIO fmt::fmt)
target_compile_definitions(test_render PRIVATE
  WINDWORN_RENDER_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
  WINDWORN_RENDER_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")

windworn_add_test(test_render_cpu LABEL unit
  SOURCES test_relief_geometry.cpp
  LIBS windworn::render_cpu windworn::preprocess glm::glm)
