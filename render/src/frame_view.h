// A frame's view (no GL): the orbit camera's eye and matrices, the near and far planes (which
// take in the wind-source ball), the camera-fixed lights, and where the ball goes.
#pragma once

#include <array>
#include <optional>

#include <glm/glm.hpp>

#include "atlas_maps.h"
#include "windworn/renderer.h"

namespace windworn::render_detail {

struct FrameView {
  int width = 0, height = 0;                      // render size (supersampled)
  glm::dvec3 eye{0.0}, target{0.0}, centre{0.0};  // centre: the bbox centre
  glm::dvec3 forward{0.0}, right{0.0}, up{0.0};   // camera axes, unit
  double near = 0, far = 0;
  glm::dmat4 view{1.0}, proj{1.0};
  glm::mat4 view_proj{1.0f};
  // Unit directions towards the key (upper left), fill (right) and rim (behind) lights.
  glm::vec3 key{0.0f}, fill{0.0f}, rim{0.0f};
  std::optional<glm::dvec3> ball;  // the wind-source ball's centre, when drawn
  double ball_radius = 0;
};

/// The view of `camera` on a model with `bounds` at width x height pixels. The ball (when
/// `wind_from` is given and `wind_marker`): centre + unit(wind_from) * 0.75 diagonal, pulled in
/// (x0.96 steps, down to 0.45 diagonal) until it is inside 90% of the frame.
FrameView frameView(const Camera& camera, const ModelBox& bounds,
                    const std::optional<std::array<double, 3>>& wind_from, bool wind_marker,
                    int width, int height);

}  // namespace windworn::render_detail
