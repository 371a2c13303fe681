// Wavefront OBJ, the one parser: the base mesh of a bundle (base.obj, with per-corner atlas uvs
// and normals) and mesh files given to the pipeline (polygons with usemtl groups) both read it.
// Statements: v, vt, vn, f (v, v/vt, v//vn, v/vt/vn, negative indices), usemtl; the others are
// ignored. Errors are InputError "FILE: line N: problem".
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace windworn {

/// One face corner: zero-based indices into positions, uvs and normals (-1: not given).
struct ObjCorner {
  uint32_t v = 0;
  int64_t vt = -1;
  int64_t vn = -1;
};

struct ObjFile {
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<double, 2>> uvs;
  std::vector<std::array<double, 3>> normals;
  std::vector<std::vector<ObjCorner>> faces;  // three or more corners each
  /// usemtl groups in order of first use; faces before the first usemtl are in a group
  /// "default" (added when such a face comes). Empty when the file has no usemtl at all.
  std::vector<std::string> groups;
  std::vector<int> face_group;  // per face, index into groups (empty when groups is)
};

/// Parses OBJ text; `src` names the file in errors. Coordinates must be finite and indices in
/// range of what was read before them.
ObjFile parseObj(std::string_view text, const std::string& src);

}  // namespace windworn
