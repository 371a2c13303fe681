// The model's atlas on the CPU, as the renderer keeps it (no GL): which texels hold data, the
// base surface per texel, the seams, and which neighbouring texels belong to the same continuous
// surface (the links: never across a chart's tile border). Also the model's bounding box and
// mesh mode's texel triangles. The first step of the model analysis (renderer.h: setModel).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "windworn/bundle.h"

namespace windworn::render_detail {

/// Link bits of AtlasMaps::links: the neighbour at +x, -x, +y, -y is on the same surface.
constexpr uint8_t kLinkRight = 1, kLinkLeft = 2, kLinkDown = 4, kLinkUp = 8;

struct AtlasMaps {
  int width = 0, height = 0;
  std::vector<uint8_t> has_data;         // valid or a seam destination
  std::vector<uint8_t> valid;            // the model's valid texels
  std::vector<float> d0;                 // the model's displacement
  std::vector<glm::vec3> base_position;  // B
  std::vector<glm::vec3> base_normal;    // N_B, 0 where no data
  std::vector<uint8_t> material;         // material index
  std::vector<SeamEntry> seams;          // gutter refreshes (indices in range)
  // Which neighbouring texels belong to the same continuous surface (kLink* bits). Texels with
  // data can be atlas neighbours across a chart's tile border (gutter next to another chart's
  // gutter); those are not linked, by a jump in B against the local spacing.
  std::vector<uint8_t> links;
  std::vector<uint8_t> tile_border;  // a neighbour has data but is not linked (another chart)

  size_t texels() const { return size_t(width) * size_t(height); }
};

/// InputError("model", ...) when the maps do not match the atlas size or the base mesh has no
/// triangles or an index out of range.
void validateModel(const ModelBundle& model);

/// The atlas maps and links of a validated model.
AtlasMaps analyseAtlas(const ModelBundle& model);

/// The model's bounding box (the bundle's `bbox`; InputError when it has none).
struct ModelBox {
  glm::dvec3 min{0.0}, max{0.0};
  double diagonal = 1.0;  // at least 1e-9
};
ModelBox modelBounds(const ModelBundle& model);

/// Mesh mode's triangles: two per 2x2 block of linked texels (vertex = texel index y * W + x).
std::vector<uint32_t> texelMeshIndices(const AtlasMaps& atlas);

}  // namespace windworn::render_detail
