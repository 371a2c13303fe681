// Thin parts on the atlas (docs/simulation.md, "Thin parts"): which texel lies across a thin part
// from which, so that a wall is eroded through where its two sides meet, wherever that is; and
// which valid texels are connected to which, within a chart and across its seams, so that a piece
// of a model that erosion cuts off falls away instead of floating in the air.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "windworn/bundle.h"

namespace windworn {

/// What `eroded_through` holds per texel: 0 standing, kThroughEroded where erosion took the
/// texel to its limit in a thin part (add_erosion) or opened the wall under it (closeMetWalls),
/// kThroughDetached where the texel's piece or strand lost its hold on the model and fell away
/// (SurfacePieces). Consumers test > 0.5.
inline constexpr float kThroughEroded = 1.0f;
inline constexpr float kThroughDetached = 2.0f;

/// A wall gives way when erosion has thinned it to this fraction of its thickness: its two sides
/// would otherwise come closer than the texels can keep apart (docs/simulation.md, "Thin parts").
inline constexpr double kWallBreak = 0.25;

/// Strips of standing surface narrower than this fraction of the feature size break off where
/// holes leave them (SurfacePieces::openStrips): the curvature, measured at the feature size,
/// resolves nothing that narrow (docs/simulation.md, "Thin parts").
inline constexpr double kStripWidthPerFeature = 0.25;

inline constexpr uint32_t kNoOpposite = 0xffffffffu;

/// Per texel, the texel on the far side of the part: where the ray that measured the texel's
/// thickness (from the rest surface S along -N_B, model.thickness) leaves the solid, the valid
/// texel whose rest point is nearest, if it lies within twice the two texels' spacings and its
/// base normal faces back (facing = -N_B(i) . N_B(j) at least 0.5); else kNoOpposite.
struct OppositeTexels {
  std::vector<uint32_t> texel;
  std::vector<float> facing;
  size_t paired = 0;  // texels with an opposite
  // The other way round (CSR): the texels whose opposite texel is j are
  // from[from_offsets[j] .. from_offsets[j + 1]). The faces' texel grids differ, so the
  // pairing is not one to one.
  std::vector<uint32_t> from_offsets, from;
};
OppositeTexels findOppositeTexels(const ModelBundle& model);
/// Fills `from_offsets` and `from` from `texel` (findOppositeTexels does).
void indexOpposites(OppositeTexels& opposite);

/// Per texel, the depth d along the base's rays B - d N_B at which they cross their neighbours'
/// (docs/simulation.md, "Thin parts"): the smallest positive root of
/// N_B . ((B_u - d N_u) x (B_v - d N_v)), infinity where the rays never cross, NaN for invalid
/// texels. Where the maps are the base mesh's interpolation (B affine and N_B the normalized
/// interpolation of its vertex normals over each triangle, as the bake writes them), from the
/// triangles' own derivatives: each base vertex takes the shallowest crossing of its triangles
/// at it, and a texel the interpolation of their inverses (the rays' focal curvature) over its
/// triangle, never shallower than half the texel's own triangle's crossing: the same at every
/// atlas resolution, continuous across triangles and seams but where that bound holds it, and at
/// the corners never deeper than the triangles' own crossings. Elsewhere (the
/// parametric shapes' analytic maps, texels no triangle covers) from central differences of the
/// maps over the texel's neighbours, gutters included.
std::vector<double> focalDepths(const ModelBundle& model);

/// What add_erosion's clamp is made of (docs/simulation.md, "Thin parts"): the model's thickness
/// limited to grow by at most twice the texel spacing from texel to texel, and the cut where the
/// base's rays cross (twice the depth a texel may erode to there; kUnknownThickness where none).
struct ThinPartLimits {
  std::vector<float> thickness, cut;
};

/// add_erosion's clamp map for the current offsets: a texel stops, eroded through, at half of
/// it. A texel with no opposite texel stops in the middle of its part, min(thickness, cut); one
/// with an opposite texel j goes on until the wall left between it and the far side where that
/// side is now is kWallBreak of the thickness, min(2 ((1 - kWallBreak) thickness -
/// facing max(offset_j, 0)), cut), never below 0.
void thinPartClamp(const ThinPartLimits& limits, const OppositeTexels& opposite,
                   const std::vector<float>& offset, std::vector<float>& clamp);

/// The walls whose two sides met since `before`: the opposite texel of every texel that became
/// eroded through against the far side (clamp below cut), and the texels whose opposite it is,
/// are marked eroded through too, unless they already were. Returns how many were marked. Decided
/// on `before` and the texels' marks as add_erosion left them, so the order of the loop does not
/// matter.
size_t closeMetWalls(const ThinPartLimits& limits, const OppositeTexels& opposite,
                     const std::vector<float>& clamp, const std::vector<float>& before,
                     std::vector<float>& through);

/// The texel graph of a model: a valid texel's neighbours are the valid texels of its 3x3
/// neighbourhood and, for each gutter texel there, the valid texels the seam table samples it
/// from (the chart across the seam). Eight-connected, so that only a closed ring of eroded-through
/// texels cuts a piece off. The model's own pieces (its connected components before erosion:
/// separate objects of one file, say) are labelled once at construction.
class SurfacePieces {
 public:
  explicit SurfacePieces(const ModelBundle& model);

  /// Marks kThroughDetached every standing texel (through[i] == 0) of a piece that is no longer
  /// the largest, by rest area |S_u x S_v|, of the standing pieces within its model piece; returns
  /// how many. `through` holds width * height texels. Ties go to the piece whose first texel
  /// comes first, so the result depends on `through` alone.
  size_t dropDetached(std::vector<float>& through) const;

  /// Strands and spurs break off: a standing texel next to texels marked in `through` that is
  /// held by at most kStrandHold standing neighbours of its eight (a gutter position counts as
  /// the texel across the seam it mostly samples) is marked kThroughDetached, and so on until
  /// none is (the rest is the unique fixpoint, whatever the order). Looks only around the texels
  /// listed in `changed` (those marked since the last call). Returns how many it marked.
  size_t peelStrands(std::vector<float>& through, const std::vector<uint32_t>& changed) const;
  static constexpr int kStrandHold = 3;

  /// Strips narrower than `width` (model units) break off wherever holes leave them: a
  /// morphological opening of the standing texels by a disc of diameter `width`, in rest-surface
  /// distances over the texel graph (across seams too). A standing texel stays if it lies within
  /// width / 2 plus its spacing of a texel at least width / 2 plus half its spacing from every
  /// texel marked in `through` (a disc of that diameter around it lies on standing surface);
  /// the others are marked kThroughDetached. A physical width, so that the same strips go at
  /// every atlas resolution, where peelStrands's rule is one texel wide. Idempotent, and the
  /// result depends on `through` alone. Returns how many it marked.
  size_t openStrips(std::vector<float>& through, double width) const;

  /// The model's own pieces (connected components of its valid texels).
  size_t modelPieces() const { return model_pieces_; }

 private:
  /// Component labels (the smallest texel index of each component, kNone off it) of the valid
  /// texels standing in `through` (all of them when it is null).
  std::vector<uint32_t> label(const float* through) const;

  int width_ = 0, height_ = 0;
  std::vector<uint8_t> valid_;
  // Across seams: (valid texel, a valid texel that a gutter texel in its 3x3 neighbourhood is
  // sampled from).
  std::vector<std::pair<uint32_t, uint32_t>> seam_edges_;
  // Per gutter texel, the valid texel it takes most of its value from (kNoOpposite elsewhere):
  // a gutter position counts as that one neighbour when a texel's hold is counted.
  std::vector<uint32_t> gutter_tap_;
  std::vector<float> area_;      // rest area |S_u x S_v| per valid texel
  std::vector<glm::vec3> rest_;  // rest point S = B - d0 N_B per valid texel
  std::vector<float> spacing_;   // (|S_u| + |S_v|) / 2 per valid texel
  bool has_rest_ = false;        // the maps rest_ and spacing_ come from are there

  /// Whether a texel of i's 3x3 neighbourhood (i left out, a gutter position read as the texel
  /// across the seam that it mostly samples) satisfies `pred`; visits them in raster order and
  /// stops at the first that does.
  template <class Pred>
  bool anyNeighbour(size_t i, Pred&& pred) const {
    const size_t w = size_t(width_), h = size_t(height_);
    const size_t x = i % w, y = i / w;
    for (size_t ny = y > 0 ? y - 1 : 0; ny <= std::min(y + 1, h - 1); ++ny)
      for (size_t nx = x > 0 ? x - 1 : 0; nx <= std::min(x + 1, w - 1); ++nx) {
        const size_t j = ny * w + nx;
        if (j == i) continue;
        if (valid_[j]
                ? pred(uint32_t(j))
                : gutter_tap_[j] != kNoOpposite && gutter_tap_[j] != i && pred(gutter_tap_[j]))
          return true;
      }
    return false;
  }
  /// The distinct texels anyNeighbour visits, ascending, into `out`.
  void neighbours(size_t i, std::vector<uint32_t>& out) const;
  std::vector<uint32_t> model_label_;
  size_t model_pieces_ = 0;
};

}  // namespace windworn
