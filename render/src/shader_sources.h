// GLSL sources of render/shaders/, embedded at build time (cmake/embed_sources.cmake).
// Development switch: WINDWORN_SHADER_DIR=<dir> loads them from that directory instead.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace windworn::render_detail {

/// name ("relief_march.frag") -> source, generated.
const std::vector<std::pair<std::string_view, std::string_view>>& embeddedShaders();

/// The source of one shader file: from WINDWORN_SHADER_DIR when set, else embedded.
/// windworn::Error when unknown or unreadable.
std::string shaderSource(const std::string& name);

}  // namespace windworn::render_detail
