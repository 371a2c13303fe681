// The OBJ parser (see obj_file.h).
#include "windworn/obj_file.h"

#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

#include "windworn/error.h"
#include "windworn/text_parse.h"

namespace windworn {

namespace {

/// Reads `count` finite coordinates from tok[1..count] into `out`.
template <size_t N>
void readCoordinates(const std::vector<std::string_view>& tok, size_t line_no, const char* what,
                     const std::string& src, std::array<double, N>& out) {
  if (tok.size() < N + 1)
    throw InputError(src, fmt::format("line {}: {} with fewer than {} coordinates (truncated "
                                      "file?)",
                                      line_no, what, N));
  for (size_t k = 0; k < N; ++k) {
    if (!detail::parseDouble(tok[k + 1], out[k]))
      throw InputError(src, fmt::format("line {}: bad {} coordinate '{}'", line_no, what,
                                        std::string(tok[k + 1])));
    if (!std::isfinite(out[k]))
      throw InputError(src,
                       fmt::format("line {}: non-finite {} coordinate (NaN/Inf)", line_no, what));
  }
}

/// A one-based (or negative, relative) OBJ index into `count` items read so far; -1 when empty.
int64_t objIndex(std::string_view t, size_t count, size_t line_no, std::string_view corner,
                 const char* what, const std::string& src) {
  if (t.empty()) return -1;
  long long idx = 0;
  if (!detail::parseInt(t, idx) || idx == 0)
    throw InputError(src,
                     fmt::format("line {}: bad face index '{}'", line_no, std::string(corner)));
  const long long n = static_cast<long long>(count);
  const long long zero_based = idx > 0 ? idx - 1 : n + idx;
  if (zero_based < 0 || zero_based >= n)
    throw InputError(src, fmt::format("line {}: face {}index {} out of range (only {} {} so far)",
                                      line_no, what[0] ? std::string(what) + " " : "", idx, n,
                                      what[0] ? std::string(what) + "s" : "vertices"));
  return zero_based;
}

}  // namespace

ObjFile parseObj(std::string_view text, const std::string& src) {
  if (detail::looksBinary(text)) throw InputError(src, "binary data, not a text OBJ file");
  ObjFile obj;
  std::unordered_map<std::string, int> ids;
  int current = -1;
  bool any_usemtl = false;
  std::vector<std::string_view> tok;
  size_t pos = 0, line_no = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    detail::tokenize(line, tok);
    if (tok.empty()) continue;
    const std::string_view kw = tok[0];
    if (kw == "v") {
      readCoordinates(tok, line_no, "vertex", src, obj.positions.emplace_back());
    } else if (kw == "vt") {
      readCoordinates(tok, line_no, "texture", src, obj.uvs.emplace_back());
    } else if (kw == "vn") {
      readCoordinates(tok, line_no, "normal", src, obj.normals.emplace_back());
    } else if (kw == "f") {
      if (tok.size() < 4)
        throw InputError(src, fmt::format("line {}: face with fewer than 3 vertices "
                                          "(truncated file?)",
                                          line_no));
      std::vector<ObjCorner>& face = obj.faces.emplace_back();
      for (size_t k = 1; k < tok.size(); ++k) {
        const std::string_view corner = tok[k];
        const size_t s1 = corner.find('/');
        const size_t s2 = s1 == std::string_view::npos ? s1 : corner.find('/', s1 + 1);
        const std::string_view v = corner.substr(0, s1);
        const std::string_view vt =
            s1 == std::string_view::npos
                ? std::string_view()
                : corner.substr(
                      s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
        const std::string_view vn =
            s2 == std::string_view::npos ? std::string_view() : corner.substr(s2 + 1);
        if (v.empty())
          throw InputError(
              src, fmt::format("line {}: bad face index '{}'", line_no, std::string(corner)));
        ObjCorner c;
        c.v = uint32_t(objIndex(v, obj.positions.size(), line_no, corner, "", src));
        c.vt = objIndex(vt, obj.uvs.size(), line_no, corner, "uv", src);
        c.vn = objIndex(vn, obj.normals.size(), line_no, corner, "normal", src);
        face.push_back(c);
      }
      if (current < 0) {
        auto it = ids.emplace("default", int(obj.groups.size())).first;
        if (it->second == int(obj.groups.size())) obj.groups.push_back("default");
        current = it->second;
      }
      obj.face_group.push_back(current);
    } else if (kw == "usemtl") {
      const std::string name = tok.size() > 1 ? std::string(tok[1]) : std::string("default");
      auto it = ids.emplace(name, int(obj.groups.size())).first;
      if (it->second == int(obj.groups.size())) obj.groups.push_back(name);
      current = it->second;
      any_usemtl = true;
    }
    // vp, o, g, s, mtllib, l, p, ... carry nothing windworn uses.
  }
  if (!any_usemtl) {
    obj.groups.clear();
    obj.face_group.clear();
  }
  return obj;
}

}  // namespace windworn
