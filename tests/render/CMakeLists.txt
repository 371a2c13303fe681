# Renderer tests (issue 3): relief vs the tessellated reference, golden images, frame sanity,
# erosion visible where the wind hits, bad input, file outputs. Golden images live in golden/;
# WINDWORN_GEN_REFERENCE=1 regenerates them, failures write diff images under the build tree.
windworn_add_test(test_render LABEL gl
  SOURCES test_renderer.cpp test_golden.cpp
  LIBS windworn::render windworn::preprocess OpenImageIO::OpenImageIO fmt::fmt)
target_compile_definitions(test_render PRIVATE
  WINDWORN_RENDER_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
  WINDWORN_RENDER_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
