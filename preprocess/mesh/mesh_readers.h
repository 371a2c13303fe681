// The mesh file readers (OBJ, PLY, OFF, STL through OpenMesh::IO and a shim; mesh_readers.cpp): a
// file to the polygon soup that cleanMesh (mesh_io.cpp) turns into a TriMesh.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace windworn::detail {

/// A mesh file's content as read: points, polygons as index lists, per-polygon material ids.
struct MeshSoup {
  std::vector<std::array<double, 3>> points;
  std::vector<std::vector<uint32_t>> polygons;
  std::vector<uint8_t> material;  // per polygon, empty = none
  std::vector<std::string> material_names;
  std::vector<std::string> notes;  // what the reader ignored (labels, colours), one line each
};

/// Reads OBJ, PLY (ascii/binary), OFF (ascii/binary) or STL (ascii/binary) by extension
/// (case-insensitive). Material ids: OBJ usemtl groups, a PLY face property of integers in
/// [0, 255], or face/vertex colours that look like groups (see mesh_readers.cpp). Throws
/// InputError("FILE: problem") for unknown extensions and missing, empty, truncated or garbage
/// files, and for NaN/Inf coordinates and out-of-range indices.
MeshSoup readMeshFile(const std::filesystem::path& file);

}  // namespace windworn::detail
