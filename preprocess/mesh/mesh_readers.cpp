// The readers of the mesh file formats (docs/design.md §2 step 1): a file to a polygon soup.
// OpenMesh::IO parses OBJ, PLY (ascii and binary), OFF and STL (ascii and binary) into
// SoupImporter, an OpenMesh importer that keeps every polygon as the file lists it (OpenMesh's
// own mesh importer refuses faces with repeated vertices and splits off faces on complex edges,
// which would hide what cleanMesh reports), its face and vertex colours, and the PLY face
// properties OpenMesh reads as custom properties. A shim around OpenMesh keeps what it drops or
// accepts silently (docs/design.md §2, "Reading mesh files"):
//   - before parsing: the file-level checks (missing, empty, binary data where text is due, OFF
//     comments, which OpenMesh's OFF reader does not skip, header counts larger than the file,
//     NaN/Inf in text and binary STL);
//   - after parsing: the counts the header promised (OpenMesh stops quietly at the end of an
//     ascii file), finite coordinates, vertex indices in range;
//   - materials: OBJ `usemtl` groups (OpenMesh maps them to colours through the .mtl file, when
//     it finds one) from the contract's OBJ parser (windworn/obj_file.h), which also gives OBJ
//     errors their line numbers; a PLY face's integer property (material, label, ...) with
//     values in [0, 255]; face or vertex colours when they look like groups (a few colours,
//     each one connected region). Anything else is ignored with a note.
// Every failure is an InputError "FILE: problem".
#include "mesh/mesh_readers.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/Mesh/BaseKernel.hh>
#include <OpenMesh/Core/Utils/Property.hh>

#include "common/file_names.h"
#include "windworn/error.h"
#include "windworn/obj_file.h"
#include "windworn/text_parse.h"

namespace windworn::detail {
namespace {

namespace fs = std::filesystem;
using Soup = MeshSoup;
using Rgba = std::array<uint8_t, 4>;
using OpenMesh::FaceHandle;
using OpenMesh::HalfedgeHandle;
using OpenMesh::VertexHandle;

constexpr size_t kMaxColourGroups = 16;  // more distinct colours are shading, not materials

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
// The OpenMesh importer.

/// Holds the vertex and face properties OpenMesh's PLY reader creates for properties it does not
/// know (Options::Custom): it sizes new properties by n_vertices() and n_faces().
class CustomPropertyKernel : public OpenMesh::BaseKernel {
 public:
  size_t n_vertices() const override { return vertices_; }
  size_t n_faces() const override { return faces_; }
  void setVertices(size_t n) {
    vertices_ = n;
    vprops_resize(n);
  }
  void setFaces(size_t n) {
    faces_ = n;
    fprops_resize(n);
  }

 private:
  size_t vertices_ = 0, faces_ = 0;
};

/// An OpenMesh importer that records a polygon soup: points, polygons (vertex indices as
/// listed), face and vertex colours. What windworn does not use is accepted and dropped.
class SoupImporter final : public OpenMesh::IO::BaseImporter {
 public:
  std::vector<std::array<double, 3>> points;
  std::vector<std::vector<int64_t>> polygons;
  std::vector<Rgba> face_colour, vertex_colour;  // empty, or one per face / vertex
  CustomPropertyKernel properties;

  OpenMesh::BaseKernel* kernel() override { return &properties; }
  size_t n_vertices() const override { return points.size(); }
  size_t n_faces() const override { return polygons.size(); }
  size_t n_edges() const override { return 0; }
  void reserve(unsigned int nv, unsigned int, unsigned int nf) override {
    // Header counts are checked against the file size before parsing; cap them anyway.
    points.reserve(std::min<size_t>(nv, 1u << 24));
    polygons.reserve(std::min<size_t>(nf, 1u << 24));
  }

  VertexHandle add_vertex(const OpenMesh::Vec3f& p) override {
    return add_vertex(OpenMesh::Vec3d(p[0], p[1], p[2]));
  }
  VertexHandle add_vertex(const OpenMesh::Vec3d& p) override {
    points.push_back({p[0], p[1], p[2]});
    properties.setVertices(points.size());
    return VertexHandle(int(points.size() - 1));
  }
  VertexHandle add_vertex() override { return add_vertex(OpenMesh::Vec3d(0, 0, 0)); }
  void set_point(VertexHandle v, const OpenMesh::Vec3f& p) override {
    if (valid(v)) points[size_t(v.idx())] = {p[0], p[1], p[2]};
  }
  FaceHandle add_face(const VHandles& vs) override {
    std::vector<int64_t>& poly = polygons.emplace_back();
    poly.reserve(vs.size());
    for (const VertexHandle v : vs) poly.push_back(v.idx());
    properties.setFaces(polygons.size());
    return FaceHandle(int(polygons.size() - 1));
  }

  void set_color(VertexHandle v, const OpenMesh::Vec3uc& c) override {
    set_color(v, OpenMesh::Vec4uc(c[0], c[1], c[2], 255));
  }
  void set_color(VertexHandle v, const OpenMesh::Vec4uc& c) override {
    if (!valid(v)) return;
    vertex_colour.resize(points.size(), Rgba{0, 0, 0, 0});
    vertex_colour[size_t(v.idx())] = {c[0], c[1], c[2], c[3]};
  }
  void set_color(VertexHandle v, const OpenMesh::Vec3f& c) override {
    set_color(v, toBytes(c[0], c[1], c[2], 1.0f));
  }
  void set_color(VertexHandle v, const OpenMesh::Vec4f& c) override {
    set_color(v, toBytes(c[0], c[1], c[2], c[3]));
  }
  void set_color(FaceHandle f, const OpenMesh::Vec3uc& c) override {
    set_color(f, OpenMesh::Vec4uc(c[0], c[1], c[2], 255));
  }
  void set_color(FaceHandle f, const OpenMesh::Vec4uc& c) override {
    if (!f.is_valid() || size_t(f.idx()) >= polygons.size()) return;
    face_colour.resize(polygons.size(), Rgba{0, 0, 0, 0});
    face_colour[size_t(f.idx())] = {c[0], c[1], c[2], c[3]};
  }
  void set_color(FaceHandle f, const OpenMesh::Vec3f& c) override {
    set_color(f, toBytes(c[0], c[1], c[2], 1.0f));
  }
  void set_color(FaceHandle f, const OpenMesh::Vec4f& c) override {
    set_color(f, toBytes(c[0], c[1], c[2], c[3]));
  }

  // Normals, texture coordinates, edges, status: not used by the pipeline.
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_normal(VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(VertexHandle, const OpenMesh::Vec3d&) override {}
  void set_texcoord(VertexHandle, const OpenMesh::Vec2f&) override {}
  void set_status(VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HalfedgeHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_texcoord(HalfedgeHandle, const OpenMesh::Vec3f&) override {}
  void set_status(HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4f&) override {}
  void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(FaceHandle, const OpenMesh::Vec3d&) override {}
  void set_status(FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}

 private:
  bool valid(VertexHandle v) const { return v.is_valid() && size_t(v.idx()) < points.size(); }
  static OpenMesh::Vec4uc toBytes(float r, float g, float b, float a) {
    auto byte = [](float x) { return uint8_t(std::clamp(x, 0.0f, 1.0f) * 255.0f + 0.5f); };
    return OpenMesh::Vec4uc(byte(r), byte(g), byte(b), byte(a));
  }
};

/// Silences OpenMesh's log streams while it parses (its warnings are not one-line errors).
class QuietOpenMesh {
 public:
  QuietOpenMesh() : err_(omerr().is_enabled()), log_(omlog().is_enabled()) {
    omerr().disable();
    omlog().disable();
  }
  ~QuietOpenMesh() {
    if (err_) omerr().enable();
    if (log_) omlog().enable();
  }
  QuietOpenMesh(const QuietOpenMesh&) = delete;
  QuietOpenMesh& operator=(const QuietOpenMesh&) = delete;

 private:
  bool err_, log_;
};

/// Parses `text` as format `ext` ("obj", "ply", "off", "stl") with OpenMesh::IO. False when
/// OpenMesh reports a failure (or throws on sizes read from corrupt data).
bool readWithOpenMesh(const std::string& text, const char* ext, bool binary, SoupImporter& soup) {
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::Custom | OpenMesh::IO::Options::FaceColor |
                              OpenMesh::IO::Options::VertexColor;
  if (binary) opt += OpenMesh::IO::Options::Binary;
  std::istringstream in(text);
  const QuietOpenMesh quiet;
  try {
    return OpenMesh::IO::IOManager().read(in, ext, soup, opt);
  } catch (const std::bad_alloc&) {
    return false;
  } catch (const std::length_error&) {
    return false;
  }
}

/// The soup as MeshSoup, with the checks OpenMesh leaves out: finite coordinates, polygons of 3
/// or more vertices, indices in range (`format` names the reader in the message).
Soup toSoup(SoupImporter& in, const std::string& src, const char* format) {
  Soup s;
  for (size_t i = 0; i < in.points.size(); ++i)
    for (double c : in.points[i])
      if (!std::isfinite(c))
        throw InputError(src, fmt::format("vertex {}: non-finite coordinate (NaN/Inf)", i));
  s.polygons.reserve(in.polygons.size());
  for (size_t f = 0; f < in.polygons.size(); ++f) {
    const auto& p = in.polygons[f];
    if (p.size() < 3)
      throw InputError(src, fmt::format("face {} has {} vertices (need at least 3)", f, p.size()));
    std::vector<uint32_t>& poly = s.polygons.emplace_back();
    poly.reserve(p.size());
    for (const int64_t v : p) {
      if (v < 0 || size_t(v) >= in.points.size())
        throw InputError(src, fmt::format("not a valid {} file: face {} references vertex {} "
                                          "(only {} vertices)",
                                          format, f, v, in.points.size()));
      poly.push_back(uint32_t(v));
    }
  }
  s.points = std::move(in.points);
  return s;
}

std::string parseFailure(std::string_view text, const char* format) {
  if (!looksBinary(text) && hasNonFiniteToken(text)) return "non-finite coordinate (NaN/Inf)";
  return fmt::format("not a valid {} file (parse error or truncated data)", format);
}

// ---------------------------------------------------------------------------------------------
// Coordinates in double precision. OpenMesh 9's OBJ, OFF and PLY readers parse coordinates as
// float (24-bit mantissa: a model 1000 units from the origin keeps ~6e-5 units); the shim parses
// them again as the file spells them and puts them back, when it finds as many as OpenMesh read
// and each within one float step of OpenMesh's value. Otherwise OpenMesh's stay: with a note when
// the two parses disagree, silently where the shim does not follow the layout (a list property in
// a PLY vertex element). Binary STL and binary OFF store float32: nothing to restore.

using Positions = std::vector<std::array<double, 3>>;

/// True when `exact` replaced the importer's float-parsed points.
bool restoreDoublePositions(SoupImporter& in, const Positions& exact) {
  if (exact.empty() || exact.size() != in.points.size()) return false;
  for (size_t i = 0; i < exact.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double d = exact[i][size_t(k)], f = in.points[i][size_t(k)];
      const float ff = float(f);
      const double step = std::abs(double(std::nextafter(ff, ff < 0 ? -INFINITY : INFINITY)) - f);
      if (!(std::abs(d - f) <= step)) return false;
    }
  in.points = exact;
  return true;
}

void restoreOrNote(SoupImporter& in, const Positions& exact, std::vector<std::string>& notes) {
  if (!exact.empty() && !restoreDoublePositions(in, exact))
    notes.push_back(
        "coordinates kept at float precision (the double parse disagreed with "
        "OpenMesh's)");
}

/// The first three numbers of each of `lines` (OFF vertex lines); empty if one is not a number.
Positions positionsOfLines(const std::vector<std::string_view>& lines, size_t first, size_t n) {
  Positions out;
  out.reserve(n);
  std::vector<std::string_view> tok;
  for (size_t i = first; i < first + n && i < lines.size(); ++i) {
    tokenize(lines[i], tok);
    std::array<double, 3> p{};
    if (tok.size() < 3) return {};
    for (size_t k = 0; k < 3; ++k)
      if (!parseDouble(tok[k], p[k])) return {};
    out.push_back(p);
  }
  return out.size() == n ? out : Positions{};
}

/// A PLY header's elements and their properties, in file order.
struct PlyProperty {
  std::string type, name;
  std::string count_type;  // list properties: the type of the count (empty: scalar)
};
struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> properties;
};

size_t plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

/// A binary PLY value of type `t` at `p` (little or big endian), as double.
double plyBinaryValue(const char* p, const std::string& t, bool big_endian) {
  const size_t n = plyTypeSize(t);
  unsigned char b[8] = {};
  std::memcpy(b, p, n);
  if (big_endian) std::reverse(b, b + n);
  auto as = [&](auto v) {
    std::memcpy(&v, b, sizeof v);
    return double(v);
  };
  if (t == "char" || t == "int8") return as(int8_t{});
  if (t == "uchar" || t == "uint8") return as(uint8_t{});
  if (t == "short" || t == "int16") return as(int16_t{});
  if (t == "ushort" || t == "uint16") return as(uint16_t{});
  if (t == "int" || t == "int32") return as(int32_t{});
  if (t == "uint" || t == "uint32") return as(uint32_t{});
  if (t == "float" || t == "float32") return as(float{});
  return as(double{});
}

/// The vertex positions of a PLY file in double: ascii files always, binary files when x, y and
/// z are stored as double. Empty when the layout is one the shim does not follow (then
/// OpenMesh's values stay).
Positions plyDoublePositions(std::string_view text) {
  const size_t header_end = text.find("end_header");
  if (header_end == std::string_view::npos) return {};
  std::vector<PlyElement> elements;
  bool binary = false, big_endian = false;
  std::vector<std::string_view> tok;
  for (size_t pos = 0; pos < header_end;) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos || end > header_end) end = header_end;
    tokenize(text.substr(pos, end - pos), tok);
    pos = end + 1;
    long long n = 0;
    if (tok.size() >= 2 && tok[0] == "format") {
      binary = tok[1] != "ascii";
      big_endian = tok[1] == "binary_big_endian";
    } else if (tok.size() >= 3 && tok[0] == "element" && parseInt(tok[2], n) && n >= 0) {
      elements.push_back({std::string(tok[1]), size_t(n), {}});
    } else if (tok.size() >= 3 && tok[0] == "property" && !elements.empty()) {
      if (tok[1] == "list" && tok.size() >= 5)
        elements.back().properties.push_back(
            {std::string(tok[3]), std::string(tok[4]), std::string(tok[2])});
      else
        elements.back().properties.push_back({std::string(tok[1]), std::string(tok[2]), ""});
    }
  }
  size_t body = text.find('\n', header_end);
  if (body == std::string_view::npos) return {};
  ++body;
  const auto vertex = std::find_if(elements.begin(), elements.end(),
                                   [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex == elements.end()) return {};
  int axis[3] = {-1, -1, -1};
  for (size_t k = 0; k < vertex->properties.size(); ++k) {
    const PlyProperty& pr = vertex->properties[k];
    if (!pr.count_type.empty()) return {};  // a list in the vertex element
    for (int a = 0; a < 3; ++a)
      if (pr.name == std::string(1, char('x' + a))) axis[a] = int(k);
  }
  if (axis[0] < 0 || axis[1] < 0 || axis[2] < 0) return {};
  Positions out(vertex->count);
  if (!binary) {
    // Tokens in order: the elements before the vertex element are skipped token by token.
    size_t at = body;
    auto next = [&](std::string_view& t) {
      while (at < text.size() && isSpace(text[at])) ++at;
      const size_t from = at;
      while (at < text.size() && !isSpace(text[at])) ++at;
      t = text.substr(from, at - from);
      return !t.empty();
    };
    std::string_view t;
    for (auto e = elements.begin(); e != vertex; ++e)
      for (size_t i = 0; i < e->count; ++i)
        for (const PlyProperty& pr : e->properties) {
          long long n = 1;
          if (!pr.count_type.empty() && !(next(t) && parseInt(t, n) && n >= 0)) return {};
          for (long long k = 0; k < n; ++k)
            if (!next(t)) return {};
        }
    for (size_t i = 0; i < vertex->count; ++i)
      for (size_t k = 0; k < vertex->properties.size(); ++k) {
        double v = 0;
        if (!next(t) || !parseDouble(t, v)) return {};
        for (int a = 0; a < 3; ++a)
          if (axis[a] == int(k)) out[i][size_t(a)] = v;
      }
    return out;
  }
  for (const int a : axis)
    if (vertex->properties[size_t(a)].type != "double" &&
        vertex->properties[size_t(a)].type != "float64")
      return {};  // float32 on disk: OpenMesh's values are the file's
  size_t at = body;
  for (auto e = elements.begin(); e != vertex; ++e)
    for (size_t i = 0; i < e->count; ++i)
      for (const PlyProperty& pr : e->properties) {
        const size_t size = plyTypeSize(pr.type);
        if (size == 0) return {};
        size_t n = 1;
        if (!pr.count_type.empty()) {
          const size_t cs = plyTypeSize(pr.count_type);
          if (cs == 0 || at + cs > text.size()) return {};
          const double c = plyBinaryValue(text.data() + at, pr.count_type, big_endian);
          if (!(c >= 0 && c < 1e9)) return {};
          at += cs;
          n = size_t(c);
        }
        at += n * size;
        if (at > text.size()) return {};
      }
  std::vector<size_t> offset(vertex->properties.size() + 1, 0);
  for (size_t k = 0; k < vertex->properties.size(); ++k) {
    const size_t size = plyTypeSize(vertex->properties[k].type);
    if (size == 0) return {};
    offset[k + 1] = offset[k] + size;
  }
  const size_t stride = offset.back();
  if (at + stride * vertex->count > text.size()) return {};
  for (size_t i = 0; i < vertex->count; ++i)
    for (int a = 0; a < 3; ++a)
      out[i][size_t(a)] = plyBinaryValue(text.data() + at + i * stride + offset[size_t(axis[a])],
                                         vertex->properties[size_t(axis[a])].type, big_endian);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Materials from labels and colours.

/// Material ids from a face property of integers (`values`, one per polygon): kept when every
/// value lies in [0, 255], else ignored with a note.
void labelsAsMaterials(const std::string& name, const std::vector<long long>& values, Soup& s) {
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  if (values.empty()) return;
  if (*lo < 0 || *hi > 255) {
    s.notes.push_back(
        fmt::format("face property '{}' has values in [{}, {}], outside [0, 255] "
                    "for material ids: ignored",
                    name, *lo, *hi));
    return;
  }
  s.material.assign(values.begin(), values.end());
  for (long long m = 0; m <= *hi; ++m) s.material_names.push_back(std::to_string(m));
}

bool isMaterialName(const std::string& n) {
  return n == "material" || n == "material_index" || n == "material_id" || n == "mat" ||
         n == "label" || n == "face_material";
}

/// The values of an integer face property (one per face), when `p` is one.
template <class T>
bool integerValues(OpenMesh::BaseProperty* p, std::vector<long long>& out) {
  const auto* typed = dynamic_cast<OpenMesh::PropertyT<T>*>(p);
  if (!typed) return false;
  out.assign(typed->data_vector().begin(), typed->data_vector().end());
  return true;
}

/// PLY face properties OpenMesh read as custom properties: the first integer one (a material
/// name first) becomes the material ids.
void faceLabels(const SoupImporter& in, Soup& s) {
  std::optional<std::pair<std::string, std::vector<long long>>> best;
  for (auto it = in.properties.fprops_begin(); it != in.properties.fprops_end(); ++it) {
    OpenMesh::BaseProperty* p = *it;
    if (!p) continue;
    std::vector<long long> v;
    if (!(integerValues<int>(p, v) || integerValues<unsigned int>(p, v) ||
          integerValues<short>(p, v) || integerValues<unsigned short>(p, v) ||
          integerValues<signed char>(p, v) || integerValues<unsigned char>(p, v) ||
          integerValues<char>(p, v)))
      continue;
    if (v.size() != s.polygons.size()) continue;
    if (!best || (isMaterialName(p->name()) && !isMaterialName(best->first)))
      best.emplace(p->name(), std::move(v));
  }
  if (best) labelsAsMaterials(best->first, best->second, s);
}

/// One colour per polygon: its face colour, else its corners' common vertex colour. Empty when
/// the file has no colours or a polygon's corners differ (a gradient, not a group).
std::vector<Rgba> polygonColours(const SoupImporter& in, const Soup& s, bool& mixed) {
  mixed = false;
  if (!in.face_colour.empty()) {
    std::vector<Rgba> c = in.face_colour;
    c.resize(s.polygons.size(), Rgba{0, 0, 0, 0});
    return c;
  }
  if (in.vertex_colour.size() != s.points.size()) return {};
  std::vector<Rgba> c(s.polygons.size());
  for (size_t f = 0; f < s.polygons.size(); ++f) {
    c[f] = in.vertex_colour[s.polygons[f][0]];
    for (uint32_t v : s.polygons[f])
      if (in.vertex_colour[v] != c[f]) {
        mixed = true;
        return {};
      }
  }
  return c;
}

/// True when the polygons of each colour form one region connected through shared vertices.
bool eachColourConnected(const Soup& s, const std::vector<uint8_t>& id, size_t colours) {
  std::vector<uint32_t> parent(s.points.size());
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (size_t c = 0; c < colours; ++c) {
    std::iota(parent.begin(), parent.end(), 0u);
    for (size_t f = 0; f < s.polygons.size(); ++f)
      if (id[f] == c)
        for (uint32_t v : s.polygons[f]) parent[find(v)] = find(s.polygons[f][0]);
    std::optional<uint32_t> root;
    for (size_t f = 0; f < s.polygons.size(); ++f) {
      if (id[f] != c) continue;
      const uint32_t r = find(s.polygons[f][0]);
      if (root && *root != r) return false;
      root = r;
    }
  }
  return true;
}

/// Face or vertex colours as material groups (named "#rrggbb") when they look like groups: 2 to
/// kMaxColourGroups distinct colours, each one connected region. Otherwise ignored (a note).
void coloursAsMaterials(const SoupImporter& in, Soup& s) {
  bool mixed = false;
  const std::vector<Rgba> colour = polygonColours(in, s, mixed);
  if (mixed) s.notes.push_back("vertex colours vary within faces (shading, not groups): ignored");
  if (colour.empty()) return;
  std::map<Rgba, uint8_t> ids;
  std::vector<Rgba> order;
  std::vector<uint8_t> id(colour.size());
  for (size_t f = 0; f < colour.size(); ++f) {
    auto [it, fresh] = ids.emplace(colour[f], uint8_t(std::min(order.size(), size_t(255))));
    if (fresh) order.push_back(colour[f]);
    id[f] = it->second;
    if (order.size() > kMaxColourGroups) break;
  }
  if (order.size() < 2) return;  // one colour: no groups to keep
  if (order.size() > kMaxColourGroups) {
    s.notes.push_back(fmt::format("more than {} distinct colours (shading, not groups): ignored",
                                  kMaxColourGroups));
    return;
  }
  if (!eachColourConnected(s, id, order.size())) {
    s.notes.push_back(
        fmt::format("{} colours, not each one connected region: ignored", order.size()));
    return;
  }
  s.material = std::move(id);
  for (const Rgba& c : order)
    s.material_names.push_back(fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]));
}

// ---------------------------------------------------------------------------------------------
// OBJ: the contract's parser checks the file (line-numbered errors) and gives the usemtl groups
// (faces before the first usemtl in a group "default", when there are groups); OpenMesh parses
// the geometry.

Soup readObj(const std::string& text, const std::string& src) {
  const ObjFile obj = parseObj(text, src);
  SoupImporter in;
  if (!readWithOpenMesh(text, "obj", false, in)) throw InputError(src, parseFailure(text, "OBJ"));
  std::vector<std::string> notes;
  restoreOrNote(in, obj.positions, notes);
  Soup s = toSoup(in, src, "OBJ");
  s.notes = std::move(notes);
  if (obj.groups.empty()) return s;
  if (obj.groups.size() > 256) throw InputError(src, "more than 256 materials");
  if (obj.face_group.size() != s.polygons.size()) {
    s.notes.push_back(
        fmt::format("usemtl groups of {} faces do not match the {} faces read: "
                    "ignored",
                    obj.face_group.size(), s.polygons.size()));
    return s;
  }
  s.material_names = obj.groups;
  s.material.assign(obj.face_group.begin(), obj.face_group.end());
  return s;
}

// ---------------------------------------------------------------------------------------------
// PLY: ascii, binary_little_endian, binary_big_endian.

/// The element counts of a PLY header ("vertex", "face"), to tell a complete file from one that
/// OpenMesh read up to its end, and to rule out counts larger than the file.
struct PlyCounts {
  size_t vertices = 0, faces = 0;
  bool binary = false;
};

PlyCounts plyHeader(std::string_view text, const std::string& src) {
  if (text.substr(0, 3) != "ply") throw InputError(src, "not a PLY file (no 'ply' signature)");
  const size_t header_end = text.find("end_header");
  if (header_end == std::string_view::npos || header_end > (1u << 20))
    throw InputError(src, "PLY header without end_header (truncated or not a PLY file)");
  PlyCounts c;
  bool format = false;
  std::vector<std::string_view> tok;
  size_t pos = 0;
  while (pos < header_end) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos || end > header_end) end = header_end;
    tokenize(text.substr(pos, end - pos), tok);
    pos = end + 1;
    if (tok.size() >= 2 && tok[0] == "format") {
      format = true;
      c.binary = tok[1] != "ascii";
      if (tok[1] != "ascii" && tok[1] != "binary_little_endian" && tok[1] != "binary_big_endian")
        throw InputError(src, fmt::format("unknown PLY format '{}'", std::string(tok[1])));
    }
    long long n = 0;
    if (tok.size() >= 3 && tok[0] == "element") {
      if (!parseInt(tok[2], n) || n < 0) throw InputError(src, "PLY header: bad element line");
      if (tok[1] == "vertex") c.vertices = size_t(n);
      if (tok[1] == "face") c.faces = size_t(n);
    }
  }
  if (!format) throw InputError(src, "PLY header without a format line");
  // At least one byte per vertex coordinate and per face list (two characters in ascii).
  const size_t data = text.size() - header_end;
  if (double(c.vertices) * 3 + double(c.faces) > double(data))
    throw InputError(src, fmt::format("PLY header claims {} vertices and {} faces but the file is "
                                      "too short (truncated file?)",
                                      c.vertices, c.faces));
  return c;
}

/// An ascii PLY's header with its 8-bit scalar properties declared `int`: OpenMesh's ascii reader
/// reads a char-typed custom property as one character ("12" as '1', leaving "2" for the next
/// property). In ascii the values are decimal tokens either way.
std::string widenAsciiCharProperties(const std::string& text) {
  const size_t header_end = text.find("end_header");
  std::string out;
  out.reserve(text.size() + 64);
  std::vector<std::string_view> tok;
  size_t pos = 0;
  while (pos < header_end) {
    const size_t end = std::min(text.find('\n', pos), header_end);
    const std::string_view line = std::string_view(text).substr(pos, end - pos);
    tokenize(line, tok);
    const bool narrow =
        tok.size() == 3 && tok[0] == "property" &&
        (tok[1] == "char" || tok[1] == "uchar" || tok[1] == "int8" || tok[1] == "uint8");
    if (narrow)
      out += "property int " + std::string(tok[2]);
    else
      out += line;
    if (end < header_end) out += '\n';
    pos = end + 1;
  }
  out.append(text, header_end, std::string::npos);
  return out;
}

Soup readPly(const std::string& text, const std::string& src) {
  const PlyCounts counts = plyHeader(text, src);
  if (!counts.binary && hasNonFiniteToken(std::string_view(text).substr(text.find("end_header"))))
    throw InputError(src, "non-finite coordinate (NaN/Inf)");
  SoupImporter in;
  if (!readWithOpenMesh(counts.binary ? text : widenAsciiCharProperties(text), "ply", counts.binary,
                        in))
    throw InputError(src, "not a valid PLY file (truncated or corrupt data)");
  if (in.points.size() < counts.vertices || in.polygons.size() < counts.faces) {
    throw InputError(
        src, fmt::format("PLY file holds {} of {} vertices and {} of {} faces "
                         "(truncated file?)",
                         in.points.size(), counts.vertices, in.polygons.size(), counts.faces));
  }
  std::vector<std::string> notes;
  restoreOrNote(in, plyDoublePositions(text), notes);
  Soup s = toSoup(in, src, "PLY");
  s.notes = std::move(notes);
  faceLabels(in, s);
  if (s.material.empty()) coloursAsMaterials(in, s);
  return s;
}

// ---------------------------------------------------------------------------------------------
// OFF (with COFF colours) and STL.

/// The OFF text as OpenMesh's OFF reader reads it correctly, after checking its header counts
/// (ascii headers) against the file size; `counts` receives them. OpenMesh takes '#' comments for
/// numbers, fails on blank lines before the keyword and misreads faces that carry a colour after
/// their indices; so the text is rebuilt without comments and blank lines, and each face line
/// keeps its count and indices only (OFF face colours are dropped; vertex colours stay).
std::string offWithoutComments(const std::string& text, const std::string& src,
                               std::array<long long, 2>& counts, Positions& positions) {
  counts = {-1, -1};
  std::vector<std::string_view> lines;  // non-blank, comments cut
  for (size_t pos = 0; pos < text.size();) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    line = line.substr(0, line.find('#'));  // within the line: a search to the file's end is O(n²)
    if (line.find_first_not_of(" \t\r\f\v") != std::string_view::npos) lines.push_back(line);
    pos = end + 1;
  }
  if (lines.empty()) throw InputError(src, "empty OFF file");
  // The keyword and the counts on one line, or the keyword alone with the counts on the next.
  std::vector<std::string_view> tok, header;
  size_t body = 0;  // the first line after the counts
  tokenize(lines[body++], header);
  const auto isKeyword = [](std::string_view w) {
    return w.size() >= 3 && w.substr(w.size() - 3) == "OFF";
  };
  if (header.size() == 1 && isKeyword(header[0]) && body < lines.size()) {
    tokenize(lines[body++], tok);
    header.insert(header.end(), tok.begin(), tok.end());
  }
  const std::string_view kw = header[0];
  size_t first = 0;
  if (isKeyword(kw))
    first = 1;
  else if (!(kw[0] >= '0' && kw[0] <= '9'))
    throw InputError(src, "not an OFF file (no OFF header)");
  long long nv = 0, nf = 0;
  if (header.size() < first + 2 || !parseInt(header[first], nv) ||
      !parseInt(header[first + 1], nf) || nv < 0 || nf < 0)
    throw InputError(src, "bad OFF header (vertex and face counts)");
  if (6.0 * double(nv) + 8.0 * double(nf) > double(text.size()))
    throw InputError(src, fmt::format("OFF header claims {} vertices and {} faces but the file is "
                                      "too short (truncated file?)",
                                      nv, nf));
  counts = {nv, nf};
  positions = positionsOfLines(lines, body, size_t(nv));
  // The header as the keyword and the counts on lines of their own.
  std::string out = first ? std::string(kw) + "\n" : std::string();
  for (size_t k = first; k < header.size(); ++k)
    out += std::string(header[k]) + (k + 1 < header.size() ? " " : "\n");
  for (size_t i = body; i < lines.size(); ++i) {
    if (i >= body + size_t(nv)) {  // a face line: its count and that many indices
      tokenize(lines[i], tok);
      long long n = 0;
      if (!tok.empty() && parseInt(tok[0], n) && n >= 0 && size_t(n) + 1 < tok.size()) {
        for (size_t k = 0; k <= size_t(n); ++k)
          out += std::string(tok[k]) + (k < size_t(n) ? " " : "\n");
        continue;
      }
    }
    out.append(lines[i]);
    out.push_back('\n');
  }
  return out;
}

/// True when the OFF text has at least the tokens its content needs (the header's keyword and
/// two counts, three coordinates per vertex, a count and the indices per face): OpenMesh reads a
/// face cut short at the end of the file as if its indices were there.
bool offTokensSuffice(const std::string& text, const SoupImporter& in) {
  size_t need = 3 + 3 * in.points.size();
  for (const auto& p : in.polygons) need += 1 + p.size();
  size_t tokens = 0;
  for (size_t i = 0; i < text.size();) {
    while (i < text.size() && isSpace(text[i])) ++i;
    if (i < text.size()) ++tokens;
    while (i < text.size() && !isSpace(text[i])) ++i;
  }
  return tokens >= need;
}

Soup readOff(const std::string& text, const std::string& src) {
  // "OFF BINARY" (and COFF, NOFF... BINARY): OpenMesh reads it; it has no comments to strip.
  const bool binary =
      text.substr(0, std::min(text.find('\n'), size_t(64))).find("BINARY") != std::string::npos;
  if (!binary && looksBinary(text)) throw InputError(src, "binary data, not an OFF file");
  std::array<long long, 2> counts{-1, -1};
  Positions exact;
  const std::string clean = binary ? text : offWithoutComments(text, src, counts, exact);
  if (!binary && hasNonFiniteToken(clean)) throw InputError(src, "non-finite coordinate (NaN/Inf)");
  SoupImporter in;
  const bool ok = readWithOpenMesh(clean, "off", binary, in);
  if (!ok || (!binary && (in.points.size() != size_t(counts[0]) ||
                          in.polygons.size() != size_t(counts[1]) || !offTokensSuffice(clean, in))))
    throw InputError(src, parseFailure(text, "OFF"));
  std::vector<std::string> notes;
  restoreOrNote(in, exact, notes);
  Soup s = toSoup(in, src, "OFF");
  s.notes = std::move(notes);
  coloursAsMaterials(in, s);
  return s;
}

Soup readStl(const std::string& text, const std::string& src) {
  // Binary STL: 80-byte header, uint32 count, 50 bytes per facet; many start with "solid" too.
  const bool ascii = text.compare(0, 5, "solid") == 0 && !looksBinary(text);
  if (!ascii) {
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
  } else if (hasNonFiniteToken(
                 std::string_view(text).substr(std::min(text.find('\n'), text.size())))) {
    throw InputError(src, "non-finite coordinate (NaN/Inf)");
  }
  SoupImporter in;
  if (!readWithOpenMesh(text, "stl", !ascii, in)) throw InputError(src, parseFailure(text, "STL"));
  return toSoup(in, src, "STL");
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
  if (ext == ".obj") return readObj(text, src);
  if (ext == ".ply") return readPly(text, src);
  if (ext == ".off") return readOff(text, src);
  return readStl(text, src);
}

}  // namespace windworn::detail
