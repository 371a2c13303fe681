// A frame's camera, planes, lights and marker position (see frame_view.h).
#include "frame_view.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace windworn::render_detail {

FrameView frameView(const Camera& camera, const ModelBox& bounds,
                    const std::optional<std::array<double, 3>>& wind, bool wind_marker, int W,
                    int H) {
  FrameView v;
  v.width = W;
  v.height = H;
  const double diagonal = bounds.diagonal;
  const glm::dvec3 lo = bounds.min, hi = bounds.max;
  const glm::dvec3 target =
      camera.target ? glm::dvec3((*camera.target)[0], (*camera.target)[1], (*camera.target)[2])
                    : 0.5 * (lo + hi);
  const double az = glm::radians(camera.azimuth), el = glm::radians(camera.elevation);
  const double dist = camera.distance * diagonal;
  const glm::dvec3 eye = target + dist * glm::dvec3(std::cos(el) * std::sin(az), std::sin(el),
                                                    std::cos(el) * std::cos(az));
  const glm::dvec3 world_up(0, 1, 0);
  const glm::dvec3 fwd = glm::normalize(target - eye);
  const glm::dvec3 right = glm::normalize(glm::cross(fwd, world_up));
  const glm::dvec3 cam_up = glm::cross(right, fwd);
  const double aspect = double(W) / double(H);
  const double fov = glm::radians(camera.fov);
  const double radius = 0.5 * diagonal;
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const glm::dmat4 view = glm::lookAt(eye, target, world_up);

  // The wind-source ball: centre + unit(wind) * 0.75 diagonal, pulled in until it is in frame.
  const double ball_radius = 0.035 * diagonal;
  double reach = radius;
  if (wind && wind_marker) {
    glm::dvec3 w((*wind)[0], (*wind)[1], (*wind)[2]);
    if (glm::length(w) > 1e-12) {
      w = glm::normalize(w);
      const double tan_y = std::tan(0.5 * fov), tan_x = tan_y * aspect;
      double k = 0.75 * diagonal;
      for (int iter = 0; iter < 40; ++iter, k *= 0.96) {
        const glm::dvec4 e = view * glm::dvec4(centre + k * w, 1.0);
        const double depth = -e.z;
        if (depth <= ball_radius * 2) continue;
        const double m = 0.90 - ball_radius / (depth * tan_y);
        if (std::abs(e.x) / (depth * tan_x) <= m && std::abs(e.y) / (depth * tan_y) <= m) break;
        if (k < 0.45 * diagonal) break;
      }
      v.ball = centre + k * w;
      reach = std::max(reach, glm::length(*v.ball - centre) + ball_radius);
    }
  }
  const double centre_dist = glm::length(eye - centre);
  v.near = std::max(centre_dist - 1.5 * reach, 1e-3 * diagonal);
  v.far = centre_dist + 1.5 * reach + diagonal;
  v.proj = glm::perspective(fov, aspect, v.near, v.far);
  v.view = view;
  v.view_proj = glm::mat4(v.proj * view);

  auto cam = [&](double x, double y, double z) {
    return glm::vec3(glm::normalize(x * right + y * cam_up - z * fwd));
  };
  v.key = cam(-0.55, 0.70, 0.55);
  v.fill = cam(0.85, 0.05, 0.45);
  v.rim = cam(0.35, 0.45, -0.85);
  v.eye = eye;
  v.target = target;
  v.centre = centre;
  v.forward = fwd;
  v.right = right;
  v.up = cam_up;
  v.ball_radius = ball_radius;
  return v;
}

}  // namespace windworn::render_detail
