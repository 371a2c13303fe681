// The seam table and the base mesh of a bundle (docs/bundles.md).
#include "bundle_files.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "windworn/error.h"
#include "windworn/obj_file.h"

namespace windworn::detail {
namespace fs = std::filesystem;

namespace {

constexpr char kSeamMagic[8] = {'W', 'W', 'S', 'E', 'A', 'M', '1', '\0'};
constexpr size_t kSeamEntryBytes = 4 + 4 * 4 + 4 * 4;

void putLE(std::string& out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(char(uint8_t(v >> (8 * i))));
}

uint64_t getLE(const unsigned char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= uint64_t(p[i]) << (8 * i);
  return v;
}

}  // namespace

void writeText(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw Error(file.string() + ": write failed");
}

void writeSeams(const fs::path& file, const std::vector<SeamEntry>& seams) {
  std::string bytes(kSeamMagic, sizeof kSeamMagic);
  bytes.reserve(sizeof kSeamMagic + 8 + seams.size() * kSeamEntryBytes);
  putLE(bytes, seams.size(), 8);
  for (const SeamEntry& s : seams) {
    putLE(bytes, s.dst, 4);
    for (const uint32_t src : s.src) putLE(bytes, src, 4);
    for (const float w : s.weight) putLE(bytes, std::bit_cast<uint32_t>(w), 4);
  }
  writeText(file, bytes);
}

std::vector<SeamEntry> readSeams(const fs::path& file, size_t texels) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open (missing file?)");
  unsigned char header[16];
  in.read(reinterpret_cast<char*>(header), sizeof header);
  if (!in || std::memcmp(header, kSeamMagic, sizeof kSeamMagic) != 0)
    throw InputError(file.string(), "not a windworn seam table (bad header)");
  const uint64_t count = getLE(header + 8, 8);
  if (count > texels) throw InputError(file.string(), "seam table larger than the atlas");
  std::vector<unsigned char> bytes(size_t(count) * kSeamEntryBytes);
  in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!in) throw InputError(file.string(), "truncated seam table");
  std::vector<SeamEntry> seams(static_cast<size_t>(count));
  for (size_t i = 0; i < seams.size(); ++i) {
    const unsigned char* p = bytes.data() + i * kSeamEntryBytes;
    SeamEntry& s = seams[i];
    s.dst = uint32_t(getLE(p, 4));
    for (int k = 0; k < 4; ++k) s.src[k] = uint32_t(getLE(p + 4 + 4 * k, 4));
    for (int k = 0; k < 4; ++k)
      s.weight[k] = std::bit_cast<float>(uint32_t(getLE(p + 20 + 4 * k, 4)));
    bool ok = s.dst < texels;
    for (int k = 0; k < 4; ++k) ok = ok && s.src[k] < texels && std::isfinite(s.weight[k]);
    if (!ok) throw InputError(file.string(), fmt::format("seam entry {} out of range", i));
  }
  return seams;
}

void writeObj(const fs::path& file, const BaseMesh& mesh) {
  std::string text = "# windworn base mesh: outer shell with atlas UVs\n";
  text.reserve(mesh.positions.size() * 80 + mesh.position_indices.size() * 40);
  for (const auto& p : mesh.positions)
    text += fmt::format("v {:.9g} {:.9g} {:.9g}\n", p[0], p[1], p[2]);
  for (const auto& t : mesh.uvs) text += fmt::format("vt {:.9g} {:.9g}\n", t[0], t[1]);
  for (const auto& n : mesh.normals)
    text += fmt::format("vn {:.9g} {:.9g} {:.9g}\n", n[0], n[1], n[2]);
  const bool has_normals = mesh.normals.size() == mesh.positions.size();
  for (size_t f = 0; f < mesh.position_indices.size(); ++f) {
    const auto& p = mesh.position_indices[f];
    const auto& t = mesh.uv_indices[f];
    if (has_normals)
      text += fmt::format("f {0}/{1}/{0} {2}/{3}/{2} {4}/{5}/{4}\n", p[0] + 1, t[0] + 1, p[1] + 1,
                          t[1] + 1, p[2] + 1, t[2] + 1);
    else
      text += fmt::format("f {}/{} {}/{} {}/{}\n", p[0] + 1, t[0] + 1, p[1] + 1, t[1] + 1, p[2] + 1,
                          t[2] + 1);
  }
  writeText(file, text);
}

BaseMesh readObj(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open (missing file?)");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const ObjFile obj = parseObj(text, file.string());
  BaseMesh mesh;
  for (const auto& p : obj.positions)
    mesh.positions.push_back({float(p[0]), float(p[1]), float(p[2])});
  for (const auto& t : obj.uvs) mesh.uvs.push_back({float(t[0]), float(t[1])});
  for (const auto& n : obj.normals) mesh.normals.push_back({float(n[0]), float(n[1]), float(n[2])});
  for (size_t f = 0; f < obj.faces.size(); ++f) {
    const auto& face = obj.faces[f];
    if (face.size() != 3)
      throw InputError(file.string(),
                       fmt::format("face {}: a base mesh face is a triangle", f + 1));
    std::array<uint32_t, 3> p{}, t{};
    for (size_t k = 0; k < 3; ++k) {
      if (face[k].vt < 0)
        throw InputError(file.string(), fmt::format("face {}: a corner without uv", f + 1));
      p[k] = face[k].v;
      t[k] = uint32_t(face[k].vt);
    }
    mesh.position_indices.push_back(p);
    mesh.uv_indices.push_back(t);
  }
  if (mesh.position_indices.empty()) throw InputError(file.string(), "base mesh has no faces");
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size())
    throw InputError(file.string(), "normal count differs from vertex count");
  return mesh;
}

}  // namespace windworn::detail
