# The data contract (bundles) first: everything else builds on it.
add_subdirectory(contract)

# windworn::preprocess — the producers of model bundles: the parametric producer for the
# built-in shapes and the mesh pipeline. CGAL stays in few TUs in here.
add_library(windworn_preprocess
  src/parametric.cpp
  # Atlas and bake (issue 4): charts, parameterization, packing/seams, bake (CGAL AABB tree).
  src/atlas_charts.cpp
  src/atlas_parameterize.cpp
  src/atlas_pack.cpp
  src/atlas_bake.cpp
  src/atlas_model.cpp
)
add_library(windworn::preprocess ALIAS windworn_preprocess)
target_include_directories(windworn_preprocess PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(windworn_preprocess
  PUBLIC windworn::contract nlohmann_json::nlohmann_json
  PRIVATE OpenImageIO::OpenImageIO fmt::fmt windworn::warnings)

# Atlas stages: Eigen (sparse solvers) for the parameterization, CGAL for the bake, threads.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
target_link_libraries(windworn_preprocess PRIVATE Eigen3::Eigen CGAL::CGAL Threads::Threads)

# Mesh pipeline (issue 4): loading and cleaning, outer shell (alpha wrap), constrained QEM
# simplification and validation, the preprocessMesh driver, surface export. TBB for the parallel
# loops and CGAL's Parallel_tag algorithms.
target_sources(windworn_preprocess PRIVATE
  src/mesh_io.cpp
  src/outer_shell.cpp
  src/fill_holes.cpp
  src/simplify_base.cpp
  src/mesh_preprocess.cpp
  src/export.cpp
)
find_package(TBB REQUIRED)
include(CGAL_TBB_support)
target_link_libraries(windworn_preprocess PRIVATE TBB::tbb CGAL::TBB_support)
target_compile_definitions(windworn_preprocess PUBLIC WINDWORN_WITH_MESH_PIPELINE=1)
# Hole fairing solves with Eigen (CGAL's Eigen solver traits).
set_source_files_properties(src/fill_holes.cpp PROPERTIES COMPILE_DEFINITIONS CGAL_EIGEN3_ENABLED)
