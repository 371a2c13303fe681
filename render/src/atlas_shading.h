// The per-texel appearance of the current displacement (no GL; docs/design.md §5): the displacement
// and erosion maps with their gutters refreshed, their statistics and tint ranges, the
// displaced surface P = B - d N_B, its unit normals, and the albedo (material palette, exposure
// tint or heat map). Both render modes shade with these maps, so their images differ only by
// the geometry method.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "atlas_maps.h"
#include "windworn/bundle.h"
#include "windworn/renderer.h"

namespace windworn::render_detail {

/// The current displacement, as the appearance maps use it.
struct DisplacementMaps {
  std::vector<float> d;                  // NaN replaced by d0, gutters refreshed
  std::vector<float> eroded, deposited;  // cumulative maps (0 when not given), gutters refreshed
  std::vector<uint8_t> hole;             // 1: no surface (eroded through); empty when not given
  DisplacementStats stats;
  float exposure_lo = 0, exposure_hi = 1;                // erosion depths of no / full tint
  float heat_cold = -1, heat_neutral = 0, heat_hot = 1;  // heat-map ramp (net erosion)
};

/// Copies and refreshes the maps and derives the statistics and ranges; `holes` (optional):
/// texels > 0.5 have no surface, gutters where the seam partner has none. InputError when a map
/// is not of the atlas size.
void prepareDisplacement(const AtlasMaps& atlas, const PlanarImage& d, const PlanarImage* eroded,
                         const PlanarImage* deposited, const PlanarImage* holes, double diagonal,
                         DisplacementMaps& out);

/// P = B - d N_B per texel (0 without data).
void computeSurface(const AtlasMaps& atlas, const std::vector<float>& d,
                    std::vector<glm::vec3>& surface);

/// Unit normal of P per texel (w = 1; texels without data keep what `normals` held, 0 at
/// first): central differences along (u, v) over linked neighbours, one-sided where one is
/// missing, oriented along N_B (N_B itself where P is degenerate).
void computeNormals(const AtlasMaps& atlas, const std::vector<glm::vec3>& surface,
                    std::vector<glm::vec4>& normals);

/// RGBA8 sRGB albedo per texel (texels without data keep what `albedo` held): the material's
/// palette colour, lightened where erosion exposed more rock than elsewhere (`exposure_tint`),
/// paled by dust where material was deposited; or the heat map (`heatmap`).
void computeAlbedo(const AtlasMaps& atlas, const DisplacementMaps& maps, bool exposure_tint,
                   bool heatmap, std::vector<uint8_t>& albedo);

}  // namespace windworn::render_detail
