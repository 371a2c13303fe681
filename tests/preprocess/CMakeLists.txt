# Tests of preprocess/, one folder per stage folder (mesh/, shapes/, atlas/, export/, driver/).

# Loading and cleaning, hole filling.
windworn_add_test(test_mesh LABEL unit
  SOURCES mesh/test_mesh_io.cpp mesh/test_fill_holes.cpp
  LIBS windworn::preprocess)

# The built-in parametric shapes and their bundles.
windworn_add_test(test_shapes LABEL unit
  SOURCES shapes/test_parametric.cpp
  LIBS windworn::preprocess)

# Charts, parameterization, packing, seams and bake on generated spheres and tori.
windworn_add_test(test_atlas LABEL unit
  SOURCES atlas/test_atlas.cpp
  LIBS windworn::preprocess)
# ... and end to end through the simulation (OpenCL host): erosion steps across atlas seams.
windworn_add_test(test_atlas_erosion LABEL opencl
  SOURCES atlas/test_atlas_erosion.cpp
  LIBS windworn::preprocess windworn::sim)

# The export of built-in shapes.
windworn_add_test(test_export LABEL unit
  SOURCES export/test_export.cpp
  LIBS windworn::preprocess)

# Slow: the pipeline (shell and base stages, preprocessMesh, `windworn run`) on the libcgal-demo
# corpus, extracted here at configure time (only the meshes the tests use). Skipped when the
# archive is not installed.
set(WINDWORN_CORPUS_ARCHIVE /usr/share/doc/libcgal-dev/data.tar.gz)
set(WINDWORN_CORPUS_DIR ${CMAKE_BINARY_DIR}/corpus)
set(_corpus_meshes bunny00.off armadillo.off knot1.off eight.off fandisk.off
  elephant-with-holes.off)
if(EXISTS ${WINDWORN_CORPUS_ARCHIVE})
  set(_corpus_missing FALSE)
  foreach(_m IN LISTS _corpus_meshes)
    if(NOT EXISTS ${WINDWORN_CORPUS_DIR}/data/meshes/${_m})
      set(_corpus_missing TRUE)
    endif()
  endforeach()
  if(_corpus_missing)
    list(TRANSFORM _corpus_meshes PREPEND data/meshes/ OUTPUT_VARIABLE _corpus_patterns)
    file(ARCHIVE_EXTRACT INPUT ${WINDWORN_CORPUS_ARCHIVE} DESTINATION ${WINDWORN_CORPUS_DIR}
      PATTERNS ${_corpus_patterns})
  endif()
endif()
# ~3 min on 2 cores: the whole pipeline at 1024^2 per mesh.
windworn_add_test(test_mesh_corpus LABEL corpus TIMEOUT 900
  SOURCES driver/test_mesh_pipeline.cpp
  LIBS windworn::preprocess windworn::render OpenImageIO::OpenImageIO
  DEFINITIONS WINDWORN_CORPUS_DIR="${WINDWORN_CORPUS_DIR}")
