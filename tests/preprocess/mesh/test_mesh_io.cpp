// Tests of mesh loading and cleaning (preprocess/mesh/, OpenMesh::IO and its shim): every format
// (OBJ with usemtl, ascii and binary PLY with a face material property, other integer labels
// and face/vertex colours, OFF, ascii and binary STL) written here,
// the cleaning counts (merged vertices, degenerate and duplicate faces, triangulated polygons,
// boundary and non-manifold edges, orientation), and bad input: every failure is an InputError
// whose one-line message names the file and the problem.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "temp_dir.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {

namespace fs = std::filesystem;

class MeshIo : public ::testing::Test {
 protected:
  fs::path write(const std::string& name, const std::string& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream out(p, std::ios::binary);
    out << bytes;
    return p;
  }

  /// Expects loadMesh to throw an InputError whose message names the file and holds `what`.
  void expectBad(const fs::path& p, const std::string& what) {
    try {
      loadMesh(p);
      ADD_FAILURE() << p << ": no error, expected '" << what << "'";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(p.string() + ": ", 0), 0u) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    } catch (const std::exception& e) {
      ADD_FAILURE() << p << ": wrong exception type: " << e.what();
    }
  }

  test::TempDir dir_{"mesh-io"};
};

// A unit cube: 8 corners, 6 quads, counter-clockwise seen from outside.
const double kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                            {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const int kQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                          {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};

std::string cubeObj(bool materials) {
  std::string s = "# cube\nmtllib cube.mtl\no cube\n";
  for (const auto& v : kCube)
    s += "v " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) +
         "\n";
  s += "vt 0 0\nvn 0 0 1\n";
  for (int f = 0; f < 6; ++f) {
    if (materials && f == 0) s += "usemtl stone\n";
    if (materials && f == 2) s += "usemtl sand\n";
    if (materials && f == 4) s += "usemtl stone\n";
    s += "f";
    for (int k = 0; k < 4; ++k) s += " " + std::to_string(kQuads[f][k] + 1) + "/1/1";
    s += "\n";
  }
  return s;
}

double signedVolume(const TriMesh& m) {
  double v = 0;
  for (const auto& t : m.faces) {
    const auto& a = m.positions[t[0]];
    const auto& b = m.positions[t[1]];
    const auto& c = m.positions[t[2]];
    v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return v / 6.0;
}

// The triangles of the cube (two per quad) as 36 float corners, for STL.
std::vector<std::array<float, 9>> cubeTriangles() {
  std::vector<std::array<float, 9>> t;
  for (const auto& q : kQuads)
    for (const auto& tri :
         {std::array<int, 3>{q[0], q[1], q[2]}, std::array<int, 3>{q[0], q[2], q[3]}}) {
      std::array<float, 9> x{};
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) x[size_t(3 * k + c)] = float(kCube[tri[size_t(k)]][c]);
      t.push_back(x);
    }
  return t;
}

std::string binaryStl(const std::vector<std::array<float, 9>>& tris) {
  std::string s(80, ' ');
  s.replace(0, 12, "solid binary");  // binary STL headers often start with "solid"
  const uint32_t n = uint32_t(tris.size());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : tris) {
    const float normal[3] = {0, 0, 0};
    s.append(reinterpret_cast<const char*>(normal), 12);
    s.append(reinterpret_cast<const char*>(t.data()), 36);
    s.append(2, '\0');
  }
  return s;
}

// A tetrahedron as PLY with a face "material" property; `format` ascii / binary_little_endian /
// binary_big_endian.
std::string tetraPly(const std::string& format) {
  const float v[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const int f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const uint8_t mat[4] = {0, 2, 2, 1};
  std::string s = "ply\nformat " + format +
                  " 1.0\ncomment test\nelement vertex 4\nproperty float x\nproperty float y\n"
                  "property float z\nproperty uchar red\nelement face 4\n"
                  "property list uchar int vertex_indices\nproperty uchar material\n"
                  "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  auto put = [&](const void* p, size_t n) {
    std::string bytes(static_cast<const char*>(p), n);
    if (format == "binary_big_endian") std::reverse(bytes.begin(), bytes.end());
    s += bytes;
  };
  if (format == "ascii") {
    for (const auto& p : v)
      s +=
          std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + " 255\n";
    for (int i = 0; i < 4; ++i)
      s += "3 " + std::to_string(f[i][0]) + " " + std::to_string(f[i][1]) + " " +
           std::to_string(f[i][2]) + " " + std::to_string(mat[i]) + "\n";
    s += "0 1\n";
    return s;
  }
  for (const auto& p : v) {
    for (float c : p) put(&c, 4);
    const uint8_t red = 255;
    put(&red, 1);
  }
  for (int i = 0; i < 4; ++i) {
    const uint8_t three = 3;
    put(&three, 1);
    for (int k = 0; k < 3; ++k) {
      const int32_t idx = f[i][k];
      put(&idx, 4);
    }
    put(&mat[i], 1);
  }
  const int32_t e[2] = {0, 1};
  put(&e[0], 4);
  put(&e[1], 4);
  return s;
}

TEST_F(MeshIo, ObjQuadsAndMaterials) {
  PreprocessReport r;
  const TriMesh m = loadMesh(write("cube.obj", cubeObj(true)), &r);
  EXPECT_EQ(m.positions.size(), 8u);
  ASSERT_EQ(m.faces.size(), 12u);
  EXPECT_EQ(r.input_faces, 6u);
  EXPECT_EQ(r.triangulated_polygons, 6u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.flipped_faces, 0u);
  EXPECT_NEAR(signedVolume(m), 1.0, 1e-12);
  ASSERT_EQ(r.material_names, (std::vector<std::string>{"stone", "sand"}));
  ASSERT_EQ(m.face_material.size(), 12u);
  // Faces 0-1 stone, 2-3 sand, 4-5 stone again: two triangles each.
  const std::vector<uint8_t> expected = {0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0};
  EXPECT_EQ(m.face_material, expected);
}

TEST_F(MeshIo, ObjWithoutMaterialsHasNone) {
  PreprocessReport r;
  const TriMesh m = loadMesh(write("plain.OBJ", cubeObj(false)), &r);
  EXPECT_EQ(m.faces.size(), 12u);
  EXPECT_TRUE(m.face_material.empty());
  EXPECT_TRUE(r.material_names.empty());
}

TEST_F(MeshIo, ObjNegativeIndicesAndFacesBeforeUsemtl) {
  const std::string s =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf -4 -2 -3\nusemtl rock\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  PreprocessReport r;
  const TriMesh m = loadMesh(write("neg.obj", s), &r);
  ASSERT_EQ(m.faces.size(), 4u);
  EXPECT_EQ(r.material_names, (std::vector<std::string>{"default", "rock"}));
  EXPECT_EQ(m.face_material, (std::vector<uint8_t>{0, 1, 1, 1}));
  EXPECT_GT(signedVolume(m), 0);
}

TEST_F(MeshIo, PlyAsciiAndBinaryWithMaterialProperty) {
  for (const std::string format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    SCOPED_TRACE(format);
    PreprocessReport r;
    const TriMesh m = loadMesh(write("tetra_" + format + ".ply", tetraPly(format)), &r);
    ASSERT_EQ(m.positions.size(), 4u);
    ASSERT_EQ(m.faces.size(), 4u);
    EXPECT_EQ(m.face_material, (std::vector<uint8_t>{0, 2, 2, 1}));
    EXPECT_EQ(r.material_names.size(), 3u);
    EXPECT_NEAR(signedVolume(m), 1.0 / 6.0, 1e-7);
    EXPECT_DOUBLE_EQ(m.positions[3][2], 1.0);
  }
}

// The cube as PLY with one int face property `name` (values `ids`, one per quad) or, when
// `colours` is given, per-face (or per-vertex, `vertex_colours`) red/green/blue. `format`: ascii
// or binary_little_endian.
std::string cubePly(const std::string& format, const std::string& name,
                    const std::vector<int32_t>& ids,
                    const std::vector<std::array<uint8_t, 3>>& colours = {},
                    bool vertex_colours = false) {
  const bool face_colours = !colours.empty() && !vertex_colours;
  std::string s = "ply\nformat " + format +
                  " 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n";
  if (vertex_colours) s += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  s += "element face 6\nproperty list uchar int vertex_indices\n";
  if (!ids.empty()) s += "property int " + name + "\n";
  if (face_colours) s += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  s += "end_header\n";
  const bool ascii = format == "ascii";
  auto put = [&](const auto& value) {
    if (ascii)
      s += std::to_string(+value) + " ";
    else
      s.append(reinterpret_cast<const char*>(&value), sizeof value);
  };
  auto endLine = [&] {
    if (ascii) s += "\n";
  };
  for (size_t v = 0; v < 8; ++v) {
    for (double c : kCube[v]) put(float(c));
    if (vertex_colours)
      for (uint8_t c : colours[v]) put(c);
    endLine();
  }
  for (size_t f = 0; f < 6; ++f) {
    put(uint8_t(4));
    for (int v : kQuads[f]) put(int32_t(v));
    if (!ids.empty()) put(ids[f]);
    if (face_colours)
      for (uint8_t c : colours[f]) put(c);
    endLine();
  }
  return s;
}

TEST_F(MeshIo, PlyIntegerFacePropertyAsMaterials) {
  for (const std::string format : {"ascii", "binary_little_endian"}) {
    SCOPED_TRACE(format);
    PreprocessReport r;
    const TriMesh m = loadMesh(
        write("labels_" + format + ".ply", cubePly(format, "label", {0, 0, 1, 1, 2, 0})), &r);
    ASSERT_EQ(m.faces.size(), 12u);
    EXPECT_EQ(m.face_material, (std::vector<uint8_t>{0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 0, 0}));
    EXPECT_EQ(r.material_names, (std::vector<std::string>{"0", "1", "2"}));
    EXPECT_TRUE(r.input_notes.empty());
    // Any integer property name works (segment ids, part numbers).
    const TriMesh p =
        loadMesh(write("parts_" + format + ".ply", cubePly(format, "part", {3, 3, 3, 3, 3, 4})));
    EXPECT_EQ(p.face_material, (std::vector<uint8_t>{3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 4, 4}));
  }
}

TEST_F(MeshIo, AsciiPlyByteLabelsOfSeveralDigits) {
  // A uchar face property followed by another property, values of two and three digits (OpenMesh
  // alone reads an ascii char property one character at a time).
  std::string s =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\n"
      "property uchar material\nproperty float quality\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
  s += "3 0 2 1 12 0.5\n3 0 1 3 200 0.25\n3 0 3 2 12 1\n3 1 2 3 7 0\n";
  PreprocessReport r;
  const TriMesh m = loadMesh(write("bytes.ply", s), &r);
  ASSERT_EQ(m.faces.size(), 4u);
  EXPECT_EQ(m.face_material, (std::vector<uint8_t>{12, 200, 12, 7}));
  EXPECT_EQ(r.material_names.size(), 201u);
  EXPECT_GT(signedVolume(m), 0);
}

TEST_F(MeshIo, PlyLabelsOutsideMaterialRangeAreIgnoredNotRefused) {
  // Scanned meshes label unclassified faces -1; the mesh is still a mesh.
  for (const std::string format : {"ascii", "binary_little_endian"}) {
    SCOPED_TRACE(format);
    PreprocessReport r;
    const TriMesh m = loadMesh(
        write("unlabelled_" + format + ".ply", cubePly(format, "label", {-1, 0, 7, 7, 300, 0})),
        &r);
    EXPECT_EQ(m.faces.size(), 12u);
    EXPECT_TRUE(m.face_material.empty());
    EXPECT_TRUE(r.material_names.empty());
    ASSERT_EQ(r.input_notes.size(), 1u);
    EXPECT_NE(r.input_notes[0].find("'label'"), std::string::npos) << r.input_notes[0];
    EXPECT_NE(r.input_notes[0].find("[-1, 300]"), std::string::npos) << r.input_notes[0];
  }
}

TEST_F(MeshIo, PlyFaceColoursAsGroupsWhenTheyLookLikeGroups) {
  const std::array<uint8_t, 3> red{200, 10, 10}, grey{128, 128, 128};
  for (const std::string format : {"ascii", "binary_little_endian"}) {
    SCOPED_TRACE(format);
    // Bottom and top red, the four sides grey: the sides are one connected band, but red is
    // two separate regions: not groups.
    PreprocessReport split;
    const TriMesh a = loadMesh(write("split_" + format + ".ply",
                                     cubePly(format, "", {}, {red, red, grey, grey, grey, grey})),
                               &split);
    EXPECT_TRUE(a.face_material.empty());
    ASSERT_EQ(split.input_notes.size(), 1u);
    EXPECT_NE(split.input_notes[0].find("connected"), std::string::npos) << split.input_notes[0];
    // Bottom red, the rest grey: two connected regions, two materials in order of first use.
    PreprocessReport r;
    const TriMesh m = loadMesh(write("colours_" + format + ".ply",
                                     cubePly(format, "", {}, {red, grey, grey, grey, grey, grey})),
                               &r);
    EXPECT_EQ(m.face_material, (std::vector<uint8_t>{0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1}));
    EXPECT_EQ(r.material_names, (std::vector<std::string>{"#c80a0a", "#808080"}));
    EXPECT_TRUE(r.input_notes.empty());
    // One colour everywhere: nothing to group.
    const TriMesh one =
        loadMesh(write("grey_" + format + ".ply", cubePly(format, "", {}, std::vector(6, grey))));
    EXPECT_TRUE(one.face_material.empty());
  }
}

TEST_F(MeshIo, PlyVertexColoursShadingIsIgnored) {
  // Eight different vertex colours (a gradient): no face has one colour, nothing is grouped.
  std::vector<std::array<uint8_t, 3>> gradient;
  for (uint8_t v = 0; v < 8; ++v) gradient.push_back({uint8_t(30 * v), 0, 0});
  PreprocessReport r;
  const TriMesh m =
      loadMesh(write("gradient.ply", cubePly("binary_little_endian", "", {}, gradient, true)), &r);
  EXPECT_EQ(m.faces.size(), 12u);
  EXPECT_TRUE(m.face_material.empty());
  ASSERT_EQ(r.input_notes.size(), 1u);
  EXPECT_NE(r.input_notes[0].find("vary within faces"), std::string::npos) << r.input_notes[0];
  // Vertex colours constant per region (the bottom corners red, the top corners grey) colour
  // the faces whose corners agree; the sides mix both: ignored as well.
  std::vector<std::array<uint8_t, 3>> halves(8, {128, 128, 128});
  for (int v = 0; v < 4; ++v) halves[size_t(v)] = {200, 10, 10};
  EXPECT_TRUE(
      loadMesh(write("halves.ply", cubePly("ascii", "", {}, halves, true))).face_material.empty());
}

// Coordinates that float32 cannot hold (1000 + a millionth: float spacing there is 6e-5) come
// back exactly as the file spells them, in every format that stores text or doubles.
TEST_F(MeshIo, CoordinatesAreReadInDoublePrecision) {
  std::array<std::array<double, 3>, 8> corner{};
  for (size_t v = 0; v < 8; ++v)
    for (size_t k = 0; k < 3; ++k)
      corner[v][k] = 1000.0 + kCube[v][k] + 1e-6 * double(v * 3 + k + 1);
  ASSERT_NE(double(float(corner[0][0])), corner[0][0]);
  auto text = [](double x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return std::string(buf);
  };
  std::string off = "OFF\n# a comment\n8 6 0\n", obj;
  for (const auto& c : corner) {
    off += text(c[0]) + " " + text(c[1]) + " " + text(c[2]) + "\n";
    obj += "v " + text(c[0]) + " " + text(c[1]) + " " + text(c[2]) + "\n";
  }
  for (const auto& q : kQuads) {
    off += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) +
           " " + std::to_string(q[3]) + "\n";
    obj += "f " + std::to_string(q[0] + 1) + " " + std::to_string(q[1] + 1) + " " +
           std::to_string(q[2] + 1) + " " + std::to_string(q[3] + 1) + "\n";
  }
  // PLY: a float property before x, y, z (doubles), faces after the vertices.
  auto ply = [&](const std::string& format) {
    std::string s = "ply\nformat " + format +
                    " 1.0\nelement vertex 8\nproperty float quality\nproperty double x\n"
                    "property double y\nproperty double z\nelement face 6\n"
                    "property list uchar int vertex_indices\nend_header\n";
    const bool big = format == "binary_big_endian";
    auto put = [&](auto value) {
      char b[sizeof value];
      std::memcpy(b, &value, sizeof value);
      if (big) std::reverse(b, b + sizeof value);
      s.append(b, sizeof value);
    };
    for (const auto& c : corner) {
      if (format == "ascii") {
        s += "0.5 " + text(c[0]) + " " + text(c[1]) + " " + text(c[2]) + "\n";
      } else {
        put(0.5f);
        for (double x : c) put(x);
      }
    }
    for (const auto& q : kQuads) {
      if (format == "ascii") {
        s.push_back('4');
        for (int v : q) s += " " + std::to_string(v);
        s += "\n";
      } else {
        put(uint8_t(4));
        for (int v : q) put(int32_t(v));
      }
    }
    return s;
  };
  const std::pair<std::string, std::string> files[] = {
      {"exact.off", off},
      {"exact.obj", obj},
      {"exact_ascii.ply", ply("ascii")},
      {"exact_le.ply", ply("binary_little_endian")},
      {"exact_be.ply", ply("binary_big_endian")}};
  for (const auto& [name, bytes] : files) {
    SCOPED_TRACE(name);
    PreprocessReport r;
    const TriMesh m = loadMesh(write(name, bytes), &r);
    ASSERT_EQ(m.positions.size(), 8u);
    for (const auto& c : corner)
      EXPECT_NE(std::find(m.positions.begin(), m.positions.end(), c), m.positions.end())
          << text(c[0]) << " " << text(c[1]) << " " << text(c[2]) << " not read exactly";
    EXPECT_TRUE(r.input_notes.empty()) << r.input_notes.front();
  }
}

TEST_F(MeshIo, OffWithDuplicatesDegenerateAndDuplicateFaces) {
  // The cube with corner 0 given twice (index 8), a degenerate face (repeated vertex), a
  // zero-area collinear face, and one face listed twice.
  std::string s = "OFF\n# comment\n9 10 0\n";
  for (const auto& v : kCube)
    s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  s += "0 0 0\n";
  s += "4 8 3 2 1\n";  // uses the duplicate of corner 0
  for (int f = 1; f < 6; ++f)
    s += "4 " + std::to_string(kQuads[f][0]) + " " + std::to_string(kQuads[f][1]) + " " +
         std::to_string(kQuads[f][2]) + " " + std::to_string(kQuads[f][3]) + "\n";
  s += "3 1 1 2\n";    // repeated vertex
  s += "3 0 8 1\n";    // 0 and 8 coincide: degenerate after merging
  s += "4 4 5 6 7\n";  // duplicate of face 1
  s += "3 5 4 7\n";    // half of face 1 again, other orientation: duplicate
  PreprocessReport r;
  const TriMesh m = loadMesh(write("cube.off", s), &r);
  EXPECT_EQ(r.input_vertices, 9u);
  EXPECT_EQ(r.input_faces, 10u);
  EXPECT_EQ(r.merged_vertices, 1u);
  EXPECT_EQ(r.degenerate_faces, 2u);
  EXPECT_EQ(r.duplicate_faces, 3u);
  EXPECT_EQ(m.positions.size(), 8u);
  EXPECT_EQ(m.faces.size(), 12u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_NEAR(signedVolume(m), 1.0, 1e-12);
}

TEST_F(MeshIo, StlAsciiAndBinary) {
  const auto tris = cubeTriangles();
  std::string ascii = "solid cube\n";
  for (const auto& t : tris) {
    ascii += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k)
      ascii += "   vertex " + std::to_string(t[size_t(3 * k)]) + " " +
               std::to_string(t[size_t(3 * k + 1)]) + " " + std::to_string(t[size_t(3 * k + 2)]) +
               "\n";
    ascii += "  endloop\n endfacet\n";
  }
  ascii += "endsolid cube\n";
  for (const auto& [name, bytes] :
       {std::pair<std::string, std::string>{"ascii.stl", ascii}, {"binary.STL", binaryStl(tris)}}) {
    SCOPED_TRACE(name);
    PreprocessReport r;
    const TriMesh m = loadMesh(write(name, bytes), &r);
    EXPECT_EQ(m.positions.size(), 8u);  // STL repeats corners per triangle: merged on load
    EXPECT_EQ(m.faces.size(), 12u);
    EXPECT_EQ(r.boundary_edges, 0u);
    EXPECT_NEAR(signedVolume(m), 1.0, 1e-6);
  }
}

TEST_F(MeshIo, BoundaryNonManifoldAndOrientation) {
  // An open box (cube without its top) plus a fin: a triangle on a bottom edge, making that
  // edge non-manifold. One side face given with the opposite orientation.
  std::string s;
  for (const auto& v : kCube)
    s += "v " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) +
         "\n";
  s += "v 0.5 -1 0\n";
  for (int f = 0; f < 6; ++f) {
    if (f == 1) continue;  // no top
    const int* q = kQuads[f];
    if (f == 3)
      s += "f " + std::to_string(q[3] + 1) + " " + std::to_string(q[2] + 1) + " " +
           std::to_string(q[1] + 1) + " " + std::to_string(q[0] + 1) + "\n";
    else
      s += "f " + std::to_string(q[0] + 1) + " " + std::to_string(q[1] + 1) + " " +
           std::to_string(q[2] + 1) + " " + std::to_string(q[3] + 1) + "\n";
  }
  s += "f 1 2 9\n";
  PreprocessReport r;
  const TriMesh m = loadMesh(write("open.obj", s), &r);
  EXPECT_EQ(m.faces.size(), 11u);
  EXPECT_EQ(r.non_manifold_edges, 1u);   // edge 0-1: bottom, front, fin
  EXPECT_EQ(r.boundary_edges, 4u + 2u);  // the top rim and the fin's two free edges
  EXPECT_EQ(r.flipped_faces, 2u);        // the reversed side quad (two triangles)
}

TEST_F(MeshIo, InsideOutClosedMeshIsTurnedOutward) {
  std::string s = "OFF\n8 6 0\n";
  for (const auto& v : kCube)
    s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const auto& q : kQuads)
    s += "4 " + std::to_string(q[3]) + " " + std::to_string(q[2]) + " " + std::to_string(q[1]) +
         " " + std::to_string(q[0]) + "\n";
  PreprocessReport r;
  const TriMesh m = loadMesh(write("inside_out.off", s), &r);
  EXPECT_NEAR(signedVolume(m), 1.0, 1e-12);
  EXPECT_EQ(r.flipped_faces, 12u);
}

TEST_F(MeshIo, CleanMeshInMemory) {
  const std::vector<std::array<double, 3>> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<std::vector<uint32_t>> polys = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const TriMesh m = cleanMesh(pts, polys, {3, 3, 4, 4}, "memory");
  EXPECT_EQ(m.faces.size(), 4u);
  EXPECT_EQ(m.face_material, (std::vector<uint8_t>{3, 3, 4, 4}));
  EXPECT_THROW(cleanMesh(pts, {{0, 1, 7}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}, {}, "memory"),
               InputError);
}

// ---------------------------------------------------------------------------------------------
// Bad input.

TEST_F(MeshIo, EmptyFiles) {
  for (const char* name : {"empty.obj", "empty.off", "empty.ply", "empty.stl"})
    expectBad(write(name, ""), "empty file");
  expectBad(write("blank.obj", "  \n\t\n"), "empty file");
}

TEST_F(MeshIo, MissingFileAndUnknownExtension) {
  expectBad(dir_ / "missing.obj", "no such file");
  expectBad(write("mesh.xyz", cubeObj(false)), "unknown mesh format '.xyz'");
  expectBad(write("mesh", cubeObj(false)), "unknown mesh format");
  expectBad(dir_, "unknown mesh format");
}

TEST_F(MeshIo, TruncatedFiles) {
  // OFF whose header promises more than the file holds.
  std::string off = "OFF\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n";
  expectBad(write("short.off", off), "truncated");
  // OFF cut inside the face list.
  std::string off2 = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1";
  expectBad(write("cut.off", off2 + std::string(40, ' ')), "not a valid OFF file");
  // Binary PLY cut in the face data.
  const std::string ply = tetraPly("binary_little_endian");
  expectBad(write("cut.ply", ply.substr(0, ply.size() - 20)), "truncated");
  // Ascii PLY cut.
  const std::string aply = tetraPly("ascii");
  expectBad(write("cut_ascii.ply", aply.substr(0, aply.size() - 16)), "truncated");
  // Binary STL cut.
  const std::string stl = binaryStl(cubeTriangles());
  expectBad(write("cut.stl", stl.substr(0, stl.size() - 30)), "truncated");
  // OBJ cut inside a face line.
  expectBad(write("cut.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2"), "truncated");
  // PLY header without end_header.
  expectBad(write("header.ply", "ply\nformat ascii 1.0\nelement vertex 3\n"), "end_header");
}

TEST_F(MeshIo, BinaryGarbage) {
  std::mt19937 rng(7);
  std::string junk(4096, '\0');
  for (auto& c : junk) c = char(rng() & 0xff);
  expectBad(write("junk.obj", junk), "binary data");
  expectBad(write("junk.off", junk), "OFF");
  expectBad(write("junk.ply", junk), "not a PLY file");
  expectBad(write("junk.stl", junk), "truncated");
  // PLY signature followed by garbage.
  expectBad(write("junk2.ply", "ply\n" + junk), "PLY");
}

TEST_F(MeshIo, NonFiniteCoordinates) {
  const std::string faces = "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
  expectBad(write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\n" + faces), "NaN/Inf");
  expectBad(write("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 -inf 0\nv 0 0 1\n" + faces), "NaN/Inf");
  expectBad(write("inf.off",
                  "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 inf\n3 0 2 1\n3 0 1 3\n"
                  "3 0 3 2\n3 1 2 3\n"),
            "NaN/Inf");
  std::string ply = tetraPly("ascii");
  ply.replace(ply.find("1.000000 0.000000 0.000000"), 8, "nan     ");
  expectBad(write("nan_ascii.ply", ply), "NaN/Inf");
  std::string bply = tetraPly("binary_little_endian");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&bply[bply.find("end_header\n") + 11 + 13], &nan, 4);  // vertex 1, x
  expectBad(write("nan.ply", bply), "NaN/Inf");
  auto tris = cubeTriangles();
  tris[5][4] = std::numeric_limits<float>::infinity();
  expectBad(write("inf.stl", binaryStl(tris)), "NaN/Inf");
}

TEST_F(MeshIo, InputsWithoutVolume) {
  expectBad(write("triangle.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "cannot enclose");
  expectBad(write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"), "point cloud");
  expectBad(write("points.ply",
                  "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                  "property float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n"
                  "0 1 0\n"),
            "point cloud");
  // A flat grid (open, planar) and a box squashed to zero height (closed, planar).
  std::string grid;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) grid += "v " + std::to_string(x) + " " + std::to_string(y) + " 0\n";
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 3; ++x) {
      const int a = y * 4 + x + 1;
      grid += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + 5) +
              " " + std::to_string(a + 4) + "\n";
    }
  expectBad(write("grid.obj", grid), "one plane");
  std::string flat = "OFF\n8 6 0\n";
  for (const auto& v : kCube) flat += std::to_string(v[0]) + " " + std::to_string(v[1]) + " 0\n";
  for (const auto& q : kQuads)
    flat += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) +
            " " + std::to_string(q[3]) + "\n";
  expectBad(write("flat_box.off", flat), "cannot enclose");  // coincident faces collapse
  // A closed "tetrahedron" whose apex lies in the base plane.
  expectBad(write("flat_tetra.off",
                  "OFF\n4 4 0\n0 0 0\n3 0 0\n0 3 0\n1 1 0\n3 0 2 1\n"
                  "3 0 1 3\n3 0 3 2\n3 1 2 3\n"),
            "one plane");
  // All faces degenerate.
  expectBad(write("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 3 2\n"), "degenerate");
  // Out-of-range indices.
  expectBad(write("index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), "out of range");
  expectBad(write("index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
            "not a valid OFF file");
}

}  // namespace
}  // namespace windworn
