// Relief mode's height field (no GL): each texel with data belongs to one base triangle (the
// one whose uv triangle covers it; gutters: the nearest along linked texels), and its height
// above that face's plane is H = sag - d * cosb with sag = (B - p0) . n and cosb = N_B . n. Per
// displacement: the heights, and per triangle the depth interval, ring margin and slope bound
// the march reads (shaders/relief_common.glsl: uRanges).
//
// P = B - d N_B lies below B along N_B, not along the face normal n: it projects onto the face
// plane d |N_B - (N_B . n) n| away from the texel's own place, and the march, which looks the
// height up where the ray projects, would find there the height of another part of the surface.
// Where the erosion is deep that offset spans texels (sheets torn into flaps along the base
// triangles). So the height a texel y holds is that of the surface point that projects onto y
// (found by a fixed-point iteration on P's bilinear interpolation), and the normal the shading
// reads at y comes from that point too (Heights::source; the albedo is still read at y).
#pragma once

#include <cstdint>
#include <vector>

#include "atlas_maps.h"
#include "relief_mesh.h"
#include "windworn/bundle.h"

namespace windworn::render_detail {

/// Height of texels without data: no surface (infinitely deep below the shell).
constexpr float kNoSurface = -1e10f;

/// The march's safe step divides the height above the surface by the rate at which the gap can
/// close; the surface's slope comes from texel differences, which bilinear filtering exceeds
/// along diagonals by up to sqrt(2): margin 1.5.
constexpr float kSlopeMargin = 1.5f;

/// What the height field needs of the model, fixed per model.
struct HeightField {
  std::vector<int32_t> owner;                     // owner triangle per texel, -1: none
  std::vector<float> sag, cosb;                   // per texel (see above)
  std::vector<uint32_t> ring_offsets, ring_tris;  // triangles sharing a vertex, CSR
  std::vector<float> ring_margin;                 // lateral distance to leave the ring
  // Per triangle: the rows of the pseudo-inverse of its uv map (model units -> texel steps),
  // which turn an in-plane offset into texel units (updateHeights' lateral correction).
  std::vector<glm::dvec3> to_texel_x, to_texel_y;
  std::vector<glm::dvec2> texel_p0;         // texel coordinates of vertex 0
  std::vector<glm::dvec3> face_p0, face_n;  // vertex 0 and the unit face normal
};

HeightField buildHeightField(const BaseMesh& mesh, const AtlasMaps& atlas,
                             const ReliefMesh& relief);

/// The height field of one displacement.
struct Heights {
  std::vector<float> height;  // H per texel; kNoSurface without an owner or on a tile border
  // Per triangle (RGBA): shallowest and deepest P below the face plane over its ring (padded),
  // the ring margin, the slope bound (kSlopeMargin times the steepest slope over two rings).
  std::vector<float> ranges;
  float max_face_depth = 0;  // max -H over texels with an owner
  float march_depth = 0;     // the march's depth scale: max_face_depth without the deepest faces
  // Per texel: where (texel coordinates x, y) the surface point that projects onto the texel
  // lies, for the normal lookup; (-1, -1) where it is the texel itself.
  std::vector<glm::vec2> source;
};

/// `hole` (optional, per texel): texels without surface (kNoSurface), e.g. parts eroded through.
void updateHeights(const HeightField& field, const AtlasMaps& atlas, const std::vector<float>& d,
                   double diagonal, Heights& out, const std::vector<uint8_t>* hole = nullptr);

/// Resamples a per-texel map at Heights::source (bilinear over texels with data; texels whose
/// source is their own keep their value).
void resampleAtSource(const AtlasMaps& atlas, const Heights& heights, std::vector<glm::vec4>& map);

}  // namespace windworn::render_detail
