// The one OBJ parser: corners with uvs and normals, negative indices, usemtl groups, and errors
// that name the file and the line.
#include <gtest/gtest.h>

#include "windworn/error.h"
#include "windworn/obj_file.h"

namespace windworn {
namespace {

std::string errorOf(const std::string& text) {
  try {
    parseObj(text, "m.obj");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ObjFile, CornersUvsNormalsAndNegativeIndices) {
  const ObjFile obj = parseObj(
      "# a quad and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
      "vn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4//1\nf -4 -3/-2 -2/-1/-1\n",
      "m.obj");
  ASSERT_EQ(obj.positions.size(), 4u);
  ASSERT_EQ(obj.uvs.size(), 3u);
  ASSERT_EQ(obj.normals.size(), 1u);
  ASSERT_EQ(obj.faces.size(), 2u);
  EXPECT_EQ(obj.faces[0].size(), 4u);
  EXPECT_EQ(obj.faces[0][3].v, 3u);
  EXPECT_EQ(obj.faces[0][3].vt, -1);
  EXPECT_EQ(obj.faces[0][3].vn, 0);
  EXPECT_EQ(obj.faces[1][0].v, 0u);
  EXPECT_EQ(obj.faces[1][1].vt, 1);
  EXPECT_EQ(obj.faces[1][2].v, 2u);
  EXPECT_EQ(obj.faces[1][2].vt, 2);
  EXPECT_TRUE(obj.groups.empty());
  EXPECT_TRUE(obj.face_group.empty());
}

TEST(ObjFile, UsemtlGroupsInOrderOfFirstUse) {
  const ObjFile obj = parseObj(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nusemtl rock\nf 1 2 3\nusemtl sand\nf 1 2 3\n"
      "usemtl rock\nf 1 2 3\nusemtl default\nf 1 2 3\n",
      "m.obj");
  EXPECT_EQ(obj.groups, (std::vector<std::string>{"default", "rock", "sand"}));
  EXPECT_EQ(obj.face_group, (std::vector<int>{0, 1, 2, 1, 0}));
}

TEST(ObjFile, ErrorsNameTheFileAndLine) {
  EXPECT_EQ(errorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
            "m.obj: line 4: face index 9 out of range (only 3 vertices so far)");
  EXPECT_EQ(errorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n"),
            "m.obj: line 5: face uv index 2 out of range (only 1 uvs so far)");
  EXPECT_EQ(errorOf("v 0 0\n"),
            "m.obj: line 1: vertex with fewer than 3 coordinates (truncated file?)");
  EXPECT_EQ(errorOf("v 0 nan 0\n"), "m.obj: line 1: non-finite vertex coordinate (NaN/Inf)");
  EXPECT_EQ(errorOf("v 0 x 0\n"), "m.obj: line 1: bad vertex coordinate 'x'");
  EXPECT_EQ(errorOf("v 0 0 0\nf 1 1\n"),
            "m.obj: line 2: face with fewer than 3 vertices (truncated file?)");
  EXPECT_EQ(errorOf("v 0 0 0\nf 1 0 1\n"), "m.obj: line 2: bad face index '0'");
  EXPECT_EQ(errorOf(std::string("v 0 0 0\n\0\0\0", 11)), "m.obj: binary data, not a text OBJ file");
}

}  // namespace
}  // namespace windworn
