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

# The checks of `windworn preprocess` around the pipeline (quality bars and their flags and
# retries, --accept-quality, the output path before the work, float32 range) on small meshes.
# The corpus sweep (`windworn bench --corpus`) on a folder of small meshes.
windworn_add_test(test_quality_gate LABEL unit
  SOURCES driver/test_quality_gate.cpp driver/test_corpus_bench.cpp
  LIBS windworn::preprocess)
target_include_directories(test_quality_gate PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)

# The pipeline (shell and base stages, preprocessMesh, `windworn run`, the corpus sweep) on the
# libcgal-demo corpus, every surface mesh of it extracted here at configure time. Skipped when
# the archive is not installed.
set(WINDWORN_CORPUS_ARCHIVE /usr/share/doc/libcgal-dev/data.tar.gz)
set(WINDWORN_CORPUS_DIR ${CMAKE_BINARY_DIR}/corpus)
if(EXISTS ${WINDWORN_CORPUS_ARCHIVE} AND NOT EXISTS ${WINDWORN_CORPUS_DIR}/meshes.extracted)
  file(ARCHIVE_EXTRACT INPUT ${WINDWORN_CORPUS_ARCHIVE} DESTINATION ${WINDWORN_CORPUS_DIR}
    PATTERNS "data/meshes/*")
  file(TOUCH ${WINDWORN_CORPUS_DIR}/meshes.extracted)
endif()
# ~3 min on 2 cores: the whole pipeline at 1024^2 per mesh.
windworn_add_test(test_mesh_corpus LABEL corpus TIMEOUT 900
  SOURCES driver/test_mesh_pipeline.cpp
  LIBS windworn::preprocess windworn::render OpenImageIO::OpenImageIO
  DEFINITIONS WINDWORN_CORPUS_DIR="${WINDWORN_CORPUS_DIR}")

# A fast sample of the corpus in the default run: small meshes of every kind (multi-component,
# open, self-intersecting, coloured, holed, planar) through `windworn preprocess` at 256^2, each
# meeting the bars or giving its clear error.
windworn_add_test(test_corpus_sample LABEL sample TIMEOUT 300
  SOURCES driver/test_corpus_sample.cpp
  LIBS windworn::preprocess
  DEFINITIONS WINDWORN_CORPUS_DIR="${WINDWORN_CORPUS_DIR}")
target_include_directories(test_corpus_sample PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)

# The whole corpus through `windworn bench --corpus` at 512^2: hours on 2 cores, so under its own
# label, which the release test preset leaves out (`ctest --preset corpus` runs it).
windworn_add_test(test_corpus_sweep LABEL corpus_full TIMEOUT 36000
  SOURCES driver/test_corpus_sweep.cpp
  LIBS windworn::preprocess
  DEFINITIONS WINDWORN_CORPUS_DIR="${WINDWORN_CORPUS_DIR}")
