# windworn::preprocess: everything that turns an input into a model bundle, one folder and one
# library per stage, and this umbrella target that links them all:
#   mesh/    loading and cleaning a mesh file, hole filling, mesh topology   windworn::mesh
#   shell/   outer shell (alpha wrap), constrained simplification to the base windworn::shell
#   atlas/   charts, parameterization, packing, seams, bake, model assembly  windworn::atlas
#   shapes/  the built-in parametric shapes and their bundle assembly        windworn::shapes
#   export/  the displaced surface as a PLY/OBJ triangle mesh                windworn::export
#   driver/  preprocessMesh: the mesh pipeline end to end                    windworn::preprocess
# common/ holds the private helpers the stages share (parallel loop, vector helpers, seam taps).
# Public headers live in include/windworn/ (one folder for all stages). CGAL is included only by
# mesh/fill_holes.cpp, shell/outer_shell.cpp, shell/simplify_base.cpp, atlas/bake.cpp and
# export/self_intersections.cpp; mesh files are read with OpenMesh::IO (mesh/mesh_readers.cpp).

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenMesh REQUIRED CONFIG)  # its own config (CGAL ships a FindOpenMesh module)
include(CGAL_TBB_support)

# The data contract (bundles, surface derivatives, the UV rasterizer): everything else builds on
# it, and the simulation and the renderer link it alone.
add_subdirectory(contract)

# What every stage shares: the public headers, the private ones by folder ("common/...",
# "mesh/mesh_topology.h", "atlas/internal.h"), the contract, GLM and the TBB parallel loop.
add_library(windworn_preprocess_common INTERFACE)
target_include_directories(windworn_preprocess_common
  INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(windworn_preprocess_common
  INTERFACE windworn::contract glm::glm TBB::tbb fmt::fmt)

# windworn_preprocess_stage(NAME SOURCES...): a static library windworn_NAME (windworn::NAME).
function(windworn_preprocess_stage name)
  add_library(windworn_${name} STATIC ${ARGN})
  add_library(windworn::${name} ALIAS windworn_${name})
  target_link_libraries(windworn_${name}
    PUBLIC windworn_preprocess_common
    PRIVATE windworn::warnings)
endfunction()

windworn_preprocess_stage(mesh
  mesh/mesh_readers.cpp
  mesh/mesh_io.cpp
  mesh/fill_holes.cpp
)
target_link_libraries(windworn_mesh
  PRIVATE CGAL::CGAL CGAL::TBB_support Eigen3::Eigen OpenMeshCore)
# Hole fairing solves with Eigen (CGAL's Eigen solver traits).
set_source_files_properties(mesh/fill_holes.cpp PROPERTIES COMPILE_DEFINITIONS CGAL_EIGEN3_ENABLED)

windworn_preprocess_stage(shell
  shell/outer_shell.cpp
  shell/simplify_base.cpp
  shell/build_base.cpp
)
target_link_libraries(windworn_shell
  PUBLIC windworn::mesh PRIVATE CGAL::CGAL CGAL::TBB_support Eigen3::Eigen OpenMeshTools)

windworn_preprocess_stage(atlas
  atlas/charts.cpp
  atlas/parameterize.cpp
  atlas/pack.cpp
  atlas/bake.cpp
  atlas/model.cpp
)
target_link_libraries(windworn_atlas PUBLIC windworn::mesh PRIVATE CGAL::CGAL CGAL::TBB_support Eigen3::Eigen)

windworn_preprocess_stage(shapes
  shapes/shape.cpp
  shapes/torus.cpp
  shapes/sphere.cpp
  shapes/cylinder.cpp
  shapes/cggm_cylinder.cpp
  shapes/relief_cylinder.cpp
  shapes/parametric_model.cpp
)

windworn_preprocess_stage(export
  export/export.cpp
  export/self_intersections.cpp
)
target_link_libraries(windworn_export PRIVATE CGAL::CGAL CGAL::TBB_support)

# The umbrella: the driver, and every stage for the callers (host, tests).
add_library(windworn_preprocess STATIC driver/mesh_preprocess.cpp)
add_library(windworn::preprocess ALIAS windworn_preprocess)
target_link_libraries(windworn_preprocess
  PUBLIC windworn::mesh windworn::shell windworn::atlas windworn::shapes windworn::export
  PRIVATE windworn::warnings)
target_compile_definitions(windworn_preprocess PUBLIC WINDWORN_WITH_MESH_PIPELINE=1)
