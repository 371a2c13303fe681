// The readers of the mesh file formats (docs/design.md §2 step 1): a file to a polygon soup. OFF
// and STL go through CGAL's readers (CGAL/IO/OFF.h, CGAL/IO/STL.h) behind guards against their
// failure modes (header counts larger than the file, NaN floats in binary STL). OBJ and PLY have
// small readers of their own: CGAL's OBJ reader drops `usemtl` groups and its PLY reader has no
// generic face properties (and sizes lists from uninitialized bytes on truncated binary files),
// and both are needed for material ids. Every failure is an InputError "FILE: problem".
#include "mesh/mesh_readers.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/OFF.h>
#include <CGAL/IO/STL.h>
#include <fmt/format.h>

#include "common/file_names.h"
#include "windworn/error.h"
#include "windworn/obj_file.h"
#include "windworn/text_parse.h"

namespace windworn::detail {
namespace {

namespace fs = std::filesystem;
using Soup = MeshSoup;
using Xyz = std::array<double, 3>;  // coordinates as read (TriMesh storage)

std::string readWholeFile(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw InputError(file.string(), "no such file");
  if (fs::is_directory(file, ec)) throw InputError(file.string(), "is a directory, not a mesh");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(file.string(), "read error");
  return ss.str();
}

// ---------------------------------------------------------------------------------------------
// OBJ: the contract's parser (windworn/obj_file.h); faces by position, usemtl groups as
// material ids (faces before the first usemtl in a group "default", when there are groups).

Soup readObj(std::string_view text, const std::string& src) {
  ObjFile obj = parseObj(text, src);
  Soup s;
  s.points = std::move(obj.positions);
  s.polygons.reserve(obj.faces.size());
  for (const auto& face : obj.faces) {
    std::vector<uint32_t> poly;
    poly.reserve(face.size());
    for (const ObjCorner& c : face) poly.push_back(c.v);
    s.polygons.push_back(std::move(poly));
  }
  if (!obj.groups.empty()) {
    if (obj.groups.size() > 256) throw InputError(src, "more than 256 materials");
    s.material_names = std::move(obj.groups);
    s.material.reserve(obj.face_group.size());
    for (const int g : obj.face_group) s.material.push_back(uint8_t(g));
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// PLY: ascii, binary_little_endian, binary_big_endian; any element layout.

enum class PlyType { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

bool plyType(std::string_view name, PlyType& t) {
  static const std::pair<const char*, PlyType> kTypes[] = {
      {"char", PlyType::kI8},    {"int8", PlyType::kI8},     {"uchar", PlyType::kU8},
      {"uint8", PlyType::kU8},   {"short", PlyType::kI16},   {"int16", PlyType::kI16},
      {"ushort", PlyType::kU16}, {"uint16", PlyType::kU16},  {"int", PlyType::kI32},
      {"int32", PlyType::kI32},  {"uint", PlyType::kU32},    {"uint32", PlyType::kU32},
      {"float", PlyType::kF32},  {"float32", PlyType::kF32}, {"double", PlyType::kF64},
      {"float64", PlyType::kF64}};
  for (const auto& [n, v] : kTypes)
    if (name == n) {
      t = v;
      return true;
    }
  return false;
}

size_t plySize(PlyType t) {
  switch (t) {
    case PlyType::kI8:
    case PlyType::kU8:
      return 1;
    case PlyType::kI16:
    case PlyType::kU16:
      return 2;
    case PlyType::kI32:
    case PlyType::kU32:
    case PlyType::kF32:
      return 4;
    case PlyType::kF64:
      return 8;
  }
  return 1;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::kU8, type = PlyType::kF32;
};

struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> properties;
};

/// Reads PLY values from the data section, ascii or binary.
class PlyData {
 public:
  PlyData(std::string_view data, int format, const std::string& src)
      : data_(data), format_(format), src_(src) {}
  size_t remaining() const { return data_.size() - pos_; }
  bool ascii() const { return format_ == 0; }

  double read(PlyType t) {
    if (format_ == 0) {
      while (pos_ < data_.size() && isSpace(data_[pos_])) ++pos_;
      size_t end = pos_;
      while (end < data_.size() && !isSpace(data_[end])) ++end;
      if (end == pos_) throw InputError(src_, "unexpected end of data (truncated file?)");
      const std::string_view tok = data_.substr(pos_, end - pos_);
      pos_ = end;
      double v = 0;
      if (!parseDouble(tok, v)) {
        throw InputError(src_, fmt::format("bad value '{}' in the data section", std::string(tok)));
      }
      if (t != PlyType::kF32 && t != PlyType::kF64 && v != std::floor(v))
        throw InputError(
            src_, fmt::format("non-integer value '{}' for an integer property", std::string(tok)));
      return v;
    }
    const size_t n = plySize(t);
    if (pos_ + n > data_.size()) throw InputError(src_, "unexpected end of data (truncated file?)");
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (format_ == 2) std::reverse(b, b + n);
    switch (t) {
      case PlyType::kI8:
        return double(int8_t(b[0]));
      case PlyType::kU8:
        return double(b[0]);
      case PlyType::kI16:
        return double(get<int16_t>(b));
      case PlyType::kU16:
        return double(get<uint16_t>(b));
      case PlyType::kI32:
        return double(get<int32_t>(b));
      case PlyType::kU32:
        return double(get<uint32_t>(b));
      case PlyType::kF32:
        return double(get<float>(b));
      case PlyType::kF64:
        return get<double>(b);
    }
    return 0;
  }

 private:
  template <class T>
  static T get(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
  }
  std::string_view data_;
  int format_;
  const std::string& src_;
  size_t pos_ = 0;
};

bool isMaterialProperty(const std::string& n) {
  return n == "material" || n == "material_index" || n == "material_id" || n == "mat" ||
         n == "label" || n == "face_material";
}

Soup readPly(std::string_view text, const std::string& src) {
  if (text.substr(0, 3) != "ply") throw InputError(src, "not a PLY file (no 'ply' signature)");
  const size_t header_end = text.find("end_header");
  if (header_end == std::string_view::npos || header_end > (1u << 20))
    throw InputError(src, "PLY header without end_header (truncated or not a PLY file)");
  size_t data_start = text.find('\n', header_end);
  if (data_start == std::string_view::npos)
    data_start = text.size();
  else
    ++data_start;
  const std::string_view header = text.substr(0, header_end);

  int format = -1;
  std::vector<PlyElement> elements;
  std::vector<std::string_view> tok;
  size_t pos = 0, line_no = 0;
  while (pos < header.size()) {
    size_t end = header.find('\n', pos);
    if (end == std::string_view::npos) end = header.size();
    tokenize(header.substr(pos, end - pos), tok);
    pos = end + 1;
    ++line_no;
    if (tok.empty() || line_no == 1) continue;
    if (tok[0] == "format") {
      if (tok.size() < 2) throw InputError(src, "PLY header: bad format line");
      if (tok[1] == "ascii")
        format = 0;
      else if (tok[1] == "binary_little_endian")
        format = 1;
      else if (tok[1] == "binary_big_endian")
        format = 2;
      else
        throw InputError(src, fmt::format("unknown PLY format '{}'", std::string(tok[1])));
    } else if (tok[0] == "element") {
      long long n = 0;
      if (tok.size() < 3 || !parseInt(tok[2], n) || n < 0)
        throw InputError(src, fmt::format("PLY header line {}: bad element line", line_no));
      elements.push_back({std::string(tok[1]), size_t(n), {}});
    } else if (tok[0] == "property") {
      if (elements.empty())
        throw InputError(src,
                         fmt::format("PLY header line {}: property before any element", line_no));
      PlyProperty p;
      bool ok = false;
      if (tok.size() >= 5 && tok[1] == "list") {
        p.is_list = true;
        ok = plyType(tok[2], p.count_type) && plyType(tok[3], p.type);
        p.name = std::string(tok[4]);
      } else if (tok.size() >= 3) {
        ok = plyType(tok[1], p.type);
        p.name = std::string(tok[2]);
      }
      if (!ok) throw InputError(src, fmt::format("PLY header line {}: bad property", line_no));
      elements.back().properties.push_back(p);
    }
    // comment, obj_info: ignored
  }
  if (format < 0) throw InputError(src, "PLY header without a format line");

  Soup s;
  PlyData data(text.substr(data_start), format, src);
  int material_max = -1;
  for (const PlyElement& e : elements) {
    // Minimal bytes per item: rules out absurd counts (truncated or corrupt files) before
    // allocating anything.
    size_t min_bytes = 0;
    for (const auto& p : e.properties)
      min_bytes += format == 0 ? 2 : (p.is_list ? plySize(p.count_type) : plySize(p.type));
    if (min_bytes > 0 && e.count > data.remaining() / min_bytes)
      throw InputError(src, fmt::format("element '{}' claims {} items but the file is too short "
                                        "(truncated file?)",
                                        e.name, e.count));
    const bool is_vertex = e.name == "vertex" || e.name == "vertices";
    const bool is_face = e.name == "face" || e.name == "faces";
    int ix = -1, iy = -1, iz = -1, ilist = -1, imat = -1;
    for (size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      if (is_vertex && !p.is_list) {
        if (p.name == "x") ix = int(k);
        if (p.name == "y") iy = int(k);
        if (p.name == "z") iz = int(k);
      }
      if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
        ilist = int(k);
      if (is_face && !p.is_list && isMaterialProperty(p.name) && p.type != PlyType::kF32 &&
          p.type != PlyType::kF64 && imat < 0)
        imat = int(k);
    }
    if (is_vertex && (ix < 0 || iy < 0 || iz < 0))
      throw InputError(src, "PLY vertex element without x, y, z");
    if (is_face && ilist < 0) throw InputError(src, "PLY face element without vertex_indices");
    if (is_vertex) s.points.reserve(e.count);
    if (is_face) s.polygons.reserve(e.count);
    std::vector<double> scalar(e.properties.size(), 0.0);
    std::vector<uint32_t> list;
    for (size_t item = 0; item < e.count; ++item) {
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const auto& p = e.properties[k];
        if (!p.is_list) {
          scalar[k] = data.read(p.type);
          continue;
        }
        const double n = data.read(p.count_type);
        if (n < 0 || n > 4096)
          throw InputError(
              src, fmt::format("{} {}: list of {} entries (corrupt file?)", e.name, item, n));
        const bool keep = int(k) == ilist;
        if (keep) list.clear();
        for (int j = 0; j < int(n); ++j) {
          const double v = data.read(p.type);
          if (keep) {
            if (v < 0 || v >= double(std::numeric_limits<uint32_t>::max()))
              throw InputError(src, fmt::format("face {}: bad vertex index {}", item, v));
            list.push_back(uint32_t(v));
          }
        }
      }
      if (is_vertex) {
        const Xyz p{scalar[size_t(ix)], scalar[size_t(iy)], scalar[size_t(iz)]};
        for (double c : p)
          if (!std::isfinite(c))
            throw InputError(src, fmt::format("vertex {}: non-finite coordinate (NaN/Inf)", item));
        s.points.push_back(p);
      }
      if (is_face) {
        if (list.size() < 3)
          throw InputError(
              src, fmt::format("face {} has {} vertices (need at least 3)", item, list.size()));
        s.polygons.push_back(list);
        if (imat >= 0) {
          const double m = scalar[size_t(imat)];
          if (m < 0 || m > 255)
            throw InputError(src, fmt::format("face {}: material id {} outside [0, 255]", item, m));
          s.material.push_back(uint8_t(m));
          material_max = std::max(material_max, int(m));
        }
      }
    }
  }
  if (format != 0 && data.remaining() > 0 && s.polygons.empty() && s.points.empty())
    throw InputError(src, "PLY file without vertex or face data");
  for (int m = 0; m <= material_max; ++m) s.material_names.push_back(std::to_string(m));
  return s;
}

// ---------------------------------------------------------------------------------------------
// OFF and STL through CGAL.

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;

/// The OFF header's counts, when they can be read (ascii headers), to rule out counts larger
/// than the file before CGAL allocates them.
void checkOffHeader(std::string_view text, const std::string& src) {
  std::vector<std::string_view> tok;
  std::vector<std::string_view> all;
  size_t pos = 0;
  while (pos < text.size() && all.size() < 5) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    tokenize(line, tok);
    for (auto t : tok) all.push_back(t);
  }
  if (all.empty()) throw InputError(src, "empty OFF file");
  size_t first = 0;
  const std::string_view kw = all[0];
  if (kw.size() >= 3 && kw.substr(kw.size() - 3) == "OFF") {
    first = 1;
    if (all.size() > 1 && all[1] == "BINARY") return;  // CGAL checks binary OFF itself
  } else if (!(kw[0] >= '0' && kw[0] <= '9')) {
    throw InputError(src, "not an OFF file (no OFF header)");
  }
  long long nv = 0, nf = 0;
  if (all.size() < first + 2 || !parseInt(all[first], nv) || !parseInt(all[first + 1], nf) ||
      nv < 0 || nf < 0)
    throw InputError(src, "bad OFF header (vertex and face counts)");
  const double need = 6.0 * double(nv) + 8.0 * double(nf);
  if (need > double(text.size()))
    throw InputError(src, fmt::format("OFF header claims {} vertices and {} faces but the file is "
                                      "too short (truncated file?)",
                                      nv, nf));
}

void convertPoints(const std::vector<Point>& in, Soup& s, const std::string& src) {
  s.points.reserve(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    const Xyz p{in[i].x(), in[i].y(), in[i].z()};
    for (double c : p)
      if (!std::isfinite(c))
        throw InputError(src, fmt::format("vertex {}: non-finite coordinate (NaN/Inf)", i));
    s.points.push_back(p);
  }
}

std::string parseFailure(std::string_view text, const char* format) {
  if (!looksBinary(text) && hasNonFiniteToken(text)) return "non-finite coordinate (NaN/Inf)";
  return fmt::format("not a valid {} file (parse error or truncated data)", format);
}

Soup readOff(const std::string& text, const std::string& src) {
  if (text.substr(0, 3) == "OFF" || text.substr(0, 4) == "COFF" || text.substr(0, 4) == "NOFF" ||
      !looksBinary(text))
    checkOffHeader(text, src);
  else
    throw InputError(src, "binary data, not an OFF file");
  std::istringstream in(text);
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  bool ok = false;
  try {
    ok = CGAL::IO::read_OFF(in, points, polygons, CGAL::parameters::verbose(false));
  } catch (const std::bad_alloc&) {
    ok = false;
  } catch (const std::length_error&) {
    ok = false;
  }
  if (!ok) throw InputError(src, parseFailure(text, "OFF"));
  Soup s;
  convertPoints(points, s, src);
  s.polygons.reserve(polygons.size());
  for (const auto& p : polygons) {
    if (p.size() < 3)
      throw InputError(src, fmt::format("face {} has {} vertices (need at least 3)",
                                        s.polygons.size(), p.size()));
    s.polygons.emplace_back(p.begin(), p.end());
  }
  return s;
}

Soup readStl(const std::string& text, const std::string& src) {
  // Binary STL: 80-byte header, uint32 count, 50 bytes per facet. CGAL's reader keys vertices
  // in a std::map, where NaN breaks the ordering: rule NaN/Inf out here first.
  const bool ascii_start = text.compare(0, 5, "solid") == 0 && !looksBinary(text);
  if (!ascii_start) {
    if (text.size() < 84) throw InputError(src, "too short for a binary STL file (truncated?)");
    uint32_t n = 0;
    std::memcpy(&n, text.data() + 80, 4);
    if (text.size() < 84 + 50 * size_t(n))
      throw InputError(src, fmt::format("binary STL claims {} triangles but the file is too short "
                                        "(truncated file?)",
                                        n));
    for (size_t f = 0; f < n; ++f)
      for (int k = 0; k < 12; ++k) {
        float v;
        std::memcpy(&v, text.data() + 84 + 50 * f + 4 * size_t(k), 4);
        if (!std::isfinite(v))
          throw InputError(src, fmt::format("triangle {}: non-finite value (NaN/Inf)", f));
      }
  }
  std::istringstream in(text);
  std::vector<Point> points;
  std::vector<std::array<std::size_t, 3>> facets;
  bool ok = false;
  try {
    ok = CGAL::IO::read_STL(in, points, facets, CGAL::parameters::verbose(false));
  } catch (const std::bad_alloc&) {
    ok = false;
  }
  if (!ok) throw InputError(src, parseFailure(text, "STL"));
  Soup s;
  convertPoints(points, s, src);
  for (const auto& f : facets)
    s.polygons.push_back({uint32_t(f[0]), uint32_t(f[1]), uint32_t(f[2])});
  return s;
}

}  // namespace

MeshSoup readMeshFile(const fs::path& file) {
  const std::string src = file.string();
  const std::string ext = lowerExtension(file);
  if (ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".stl")
    throw InputError(src, fmt::format("unknown mesh format '{}' (use .obj, .ply, .off or .stl)",
                                      ext.empty() ? std::string("no extension") : ext));
  const std::string text = readWholeFile(file);
  if (text.empty()) throw InputError(src, "empty file");
  bool only_space = true;
  for (char c : text)
    if (!isSpace(c)) {
      only_space = false;
      break;
    }
  if (only_space) throw InputError(src, "empty file (whitespace only)");
  Soup s;
  if (ext == ".obj")
    s = readObj(text, src);
  else if (ext == ".ply")
    s = readPly(text, src);
  else if (ext == ".off")
    s = readOff(text, src);
  else
    s = readStl(text, src);
  return s;
}

}  // namespace windworn::detail
