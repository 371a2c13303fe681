// Option parsing for the renderer: modes, backgrounds, option ranges and --camera strings.
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "windworn/error.h"
#include "windworn/renderer.h"

namespace windworn {

namespace {

std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}

bool parseDouble(const std::string& text, double& value) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  const char* end = t.data() + t.size();
  auto [ptr, ec] = std::from_chars(t.data(), end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

}  // namespace

RenderMode parseRenderMode(const std::string& name, const std::string& origin) {
  if (name == "relief") return RenderMode::kRelief;
  if (name == "mesh") return RenderMode::kMesh;
  throw InputError(origin, fmt::format("unknown render mode '{}' (valid: relief, mesh)", name));
}

std::string renderModeName(RenderMode mode) {
  return mode == RenderMode::kMesh ? "mesh" : "relief";
}

Background parseBackground(const std::string& text, const std::string& origin) {
  Background b;
  const std::string t = trim(text);
  if (t == "gradient") return b;
  if (t == "transparent") {
    b.kind = Background::Kind::kTransparent;
    return b;
  }
  std::array<float, 3> c{};
  if (t.size() == 7 && t[0] == '#') {
    for (int k = 0; k < 3; ++k) {
      unsigned v = 0;
      auto [ptr, ec] = std::from_chars(t.data() + 1 + 2 * k, t.data() + 3 + 2 * k, v, 16);
      if (ec != std::errc() || ptr != t.data() + 3 + 2 * k)
        throw InputError(origin, fmt::format("bad colour '{}' (expected #rrggbb)", t));
      c[size_t(k)] = float(v) / 255.0f;
    }
  } else {
    size_t start = 0;
    for (int k = 0; k < 3; ++k) {
      const size_t comma = t.find(',', start);
      if ((k < 2) != (comma != std::string::npos))
        throw InputError(origin, fmt::format("bad background '{}' (valid: gradient, transparent, "
                                             "R,G,B in [0,1], #rrggbb)",
                                             t));
      double v = 0;
      if (!parseDouble(
              t.substr(start, comma == std::string::npos ? std::string::npos : comma - start), v) ||
          v < 0 || v > 1)
        throw InputError(origin, fmt::format("bad background '{}' (colour components must be "
                                             "numbers in [0, 1])",
                                             t));
      c[size_t(k)] = float(v);
      start = comma + 1;
    }
  }
  b.kind = Background::Kind::kSolid;
  b.top = b.bottom = c;
  return b;
}

void validateRenderOptions(const RenderOptions& o, const std::string& origin) {
  if (o.width < 1 || o.height < 1 || o.width > 8192 || o.height > 8192)
    throw InputError(origin,
                     fmt::format("frame size {}x{} outside [1, 8192] per side", o.width, o.height));
  if (o.linear_steps < 2 || o.linear_steps > 512)
    throw InputError(origin, fmt::format("linear_steps {} outside [2, 512]", o.linear_steps));
  if (o.binary_steps < 0 || o.binary_steps > 32)
    throw InputError(origin, fmt::format("binary_steps {} outside [0, 32]", o.binary_steps));
  if (o.supersample < 1 || o.supersample > 4)
    throw InputError(origin, fmt::format("supersample {} outside [1, 4]", o.supersample));
  if (int64_t(o.width) * o.supersample > 16384 || int64_t(o.height) * o.supersample > 16384)
    throw InputError(origin, fmt::format("frame size {}x{} with supersample {} exceeds 16384 "
                                         "pixels per side",
                                         o.width, o.height, o.supersample));
}

Camera parseCamera(const std::string& text, const std::string& origin, Camera camera) {
  const std::string t = trim(text);
  if (t.empty()) return camera;
  size_t start = 0;
  while (start <= t.size()) {
    size_t comma = t.find(',', start);
    if (comma == std::string::npos) comma = t.size();
    const std::string item = trim(std::string_view(t).substr(start, comma - start));
    start = comma + 1;
    if (item.empty()) {
      if (comma == t.size()) break;
      throw InputError(origin, fmt::format("empty entry in camera '{}'", t));
    }
    const size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw InputError(origin, fmt::format("camera entry '{}' is not key=value", item));
    const std::string key = trim(item.substr(0, eq));
    const std::string value = trim(item.substr(eq + 1));
    if (key == "target") {
      std::array<double, 3> v{};
      size_t s = 0;
      for (int k = 0; k < 3; ++k) {
        const size_t colon = value.find(':', s);
        if ((k < 2) != (colon != std::string::npos) ||
            !parseDouble(
                value.substr(s, colon == std::string::npos ? std::string::npos : colon - s),
                v[size_t(k)]))
          throw InputError(origin, fmt::format("camera target '{}': expected X:Y:Z", value));
        s = colon + 1;
      }
      camera.target = v;
      continue;
    }
    double v = 0;
    if (!parseDouble(value, v))
      throw InputError(origin, fmt::format("camera {}: '{}' is not a finite number", key, value));
    if (key == "azimuth" || key == "az") {
      camera.azimuth = v;
    } else if (key == "elevation" || key == "el") {
      if (!(v > -90 && v < 90))
        throw InputError(origin, fmt::format("camera elevation {} outside (-90, 90)", v));
      camera.elevation = v;
    } else if (key == "distance" || key == "dist") {
      if (!(v > 0 && v <= 100))
        throw InputError(origin, fmt::format("camera distance {} outside (0, 100] (multiples of "
                                             "the bbox diagonal)",
                                             v));
      camera.distance = v;
    } else if (key == "fov") {
      if (!(v > 1 && v < 170))
        throw InputError(origin, fmt::format("camera fov {} outside (1, 170) degrees", v));
      camera.fov = v;
    } else {
      throw InputError(origin, fmt::format("unknown camera key '{}' (valid: azimuth, elevation, "
                                           "distance, fov, target)",
                                           key));
    }
  }
  return camera;
}

std::string cameraToString(const Camera& c) {
  std::string s = fmt::format("azimuth={},elevation={},distance={},fov={}", c.azimuth, c.elevation,
                              c.distance, c.fov);
  if (c.target)
    s += fmt::format(",target={}:{}:{}", (*c.target)[0], (*c.target)[1], (*c.target)[2]);
  return s;
}

}  // namespace windworn
