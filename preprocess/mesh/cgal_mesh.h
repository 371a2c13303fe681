// CGAL on the mesh pipeline's halfedge mesh (mesh/halfedge_mesh.h, OpenMesh's TriMesh) through
// CGAL's BGL adapter for OpenMesh, for the translation units that run CGAL algorithms on it
// (fill_holes, outer_shell). Include only from those: CGAL is costly to compile.
#pragma once

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h>
#include <CGAL/boost/graph/properties_TriMesh_ArrayKernelT.h>

#include "mesh/halfedge_mesh.h"

namespace windworn::detail {

using CgalKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalMesh = HalfedgeMesh;
using CgalTraits = boost::graph_traits<CgalMesh>;

}  // namespace windworn::detail
