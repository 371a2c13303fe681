// The base mesh as relief mode's march reads it (no GL): per triangle a 64-byte record
// (barycentric planes, face plane offset, uvs, neighbours across its edges with seam flags, the
// overhang across non-seam edges) and the edge bends. See shaders/relief_common.glsl (struct
// Frame, enter()) for how the march uses them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "atlas_maps.h"
#include "windworn/bundle.h"

namespace windworn::render_detail {

/// Neighbour index of an edge without a neighbour (20 bits).
constexpr uint32_t kNoNeighbour = 0xfffff;
/// Relief mode's limit on the base triangles (20-bit indices).
constexpr size_t kMaxReliefTriangles = kNoNeighbour;

/// How far a face may be extrapolated across its edges inside a chart before the march moves on
/// to the neighbour (saves crossings, which cost a triangle record each). The error is the
/// height gap between the face plane and the neighbouring faces (the edge bends correct its
/// first-order part over the first ring): the overhang keeps it below kOverhangError * bbox
/// diagonal (a quarter pixel at the default view), is at most kMaxOverhang triangles, and ends
/// half a triangle short of the nearest uv seam.
constexpr double kOverhangError = 3e-4;
constexpr double kMaxOverhang = 4.0;

/// std430 layout of one base triangle (relief_common.glsl's triangle texels 0-3).
struct TriangleRecord {
  glm::vec4 bary1;  // barycentric 1 of the projection of X: dot(xyz, X) + w
  glm::vec4 bary2;  // barycentric 2 (the face normal is cross(bary1.xyz, bary2.xyz))
  glm::vec4 uv;     // face plane offset, uv0, overhang (barycentric units)
  glm::uvec4 misc;  // uv1 - uv0, uv2 - uv0 (packHalf2x16), 3 x 20-bit neighbours (kNoNeighbour:
                    //   none) with bits 60..62 of the word pair: seam edge
};
static_assert(sizeof(TriangleRecord) == 64);

struct ReliefMesh {
  std::vector<float> positions;   // xyz per vertex (the entry-face pass, the march's tiles)
  std::vector<uint32_t> indices;  // 3 per triangle
  std::vector<TriangleRecord> records;
  // Per triangle and edge (opposite vertex k; w unused): the shader's `bend`, k_e = -height of
  // the vertex opposite edge e above the neighbour's plane; 0 across seams and borders.
  std::vector<float> bends;
  std::vector<glm::dvec3> p0, normal;  // per triangle: vertex 0 and the unit face normal
};

/// The records of a validated model's base mesh (`gutter`: the atlas gutter in texels, the
/// room the overhang may use beyond a chart's border).
ReliefMesh analyseBaseMesh(const BaseMesh& mesh, const AtlasMaps& atlas, int gutter,
                           double diagonal);

/// Unpacks the neighbour of edge k (opposite vertex k) from a record (kNoNeighbour: none).
uint32_t recordNeighbour(const TriangleRecord& r, int k);
/// Whether edge k of a record is a uv seam.
bool recordSeam(const TriangleRecord& r, int k);

}  // namespace windworn::render_detail
