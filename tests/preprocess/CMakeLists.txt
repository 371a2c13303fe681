windworn_add_test(test_preprocess LABEL unit
  SOURCES test_parametric.cpp
  LIBS windworn::preprocess OpenImageIO::OpenImageIO)

# Mesh pipeline (issue 4). Fast: loading/cleaning and the export of built-in shapes.
windworn_add_test(test_mesh LABEL unit
  SOURCES test_mesh_io.cpp test_export.cpp test_fill_holes.cpp
  LIBS windworn::preprocess)

# Slow: the pipeline on the libcgal-demo corpus, extracted here at configure time (only the
# meshes the tests use). Skipped when the archive is not installed.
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
# The corpus acceptance tests of issue 4 (~3 min on 2 cores): shell and base stages, the whole
# pipeline at 1024^2 per mesh, and `windworn run` on a scene naming a corpus mesh.
windworn_add_test(test_mesh_corpus LABEL corpus TIMEOUT 900
  SOURCES test_mesh_pipeline.cpp
  LIBS windworn::preprocess OpenImageIO::OpenImageIO
       $<$<BOOL:${WINDWORN_BUILD_RENDER}>:windworn::render>
  DEFINITIONS WINDWORN_CORPUS_DIR="${WINDWORN_CORPUS_DIR}"
              $<$<BOOL:${WINDWORN_BUILD_RENDER}>:WINDWORN_TEST_HAVE_RENDER=1>)

# Atlas and bake stages (issue 4): charts, parameterization, packing, seams and bake on
# generated spheres and tori (no corpus needed).
windworn_add_test(test_atlas LABEL unit
  SOURCES test_atlas.cpp
  LIBS windworn::preprocess)
# ... and end to end through the simulation (OpenCL host): erosion steps across atlas seams.
windworn_add_test(test_atlas_erosion LABEL opencl
  SOURCES test_atlas_erosion.cpp
  LIBS windworn::preprocess windworn::host)
