// Model and state bundle reading and writing (DESIGN.md §3). Every write goes to a temporary
// sibling directory and is renamed onto its final name, so readers see a complete bundle or the
// previous one, never a half-written one. Every read verifies the manifest's checksums.
#include "windworn/bundle.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <unistd.h>

#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

namespace {

constexpr char kSeamMagic[8] = {'W', 'W', 'S', 'E', 'A', 'M', '1', '\0'};

const std::vector<std::string> kXyz = {"X", "Y", "Z"};

std::vector<std::string> derivativeChannels() {
  std::vector<std::string> names;
  for (const char* d : {"Su", "Sv", "Suu", "Suv", "Svv"})
    for (const char* c : {"X", "Y", "Z"}) names.push_back(std::string(d) + "." + c);
  return names;
}

nlohmann::json readJson(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string(), "cannot open (missing file?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string(), std::string("not valid JSON: ") + e.what());
  }
}

void writeText(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw Error(file.string() + ": write failed");
}

void writeSeams(const fs::path& file, const std::vector<SeamEntry>& seams) {
  std::ofstream out(file, std::ios::binary);
  out.write(kSeamMagic, sizeof kSeamMagic);
  const uint64_t count = seams.size();
  out.write(reinterpret_cast<const char*>(&count), sizeof count);
  for (const SeamEntry& s : seams) {
    out.write(reinterpret_cast<const char*>(&s.dst), sizeof s.dst);
    out.write(reinterpret_cast<const char*>(s.src), sizeof s.src);
    out.write(reinterpret_cast<const char*>(s.weight), sizeof s.weight);
  }
  out.close();
  if (!out) throw Error(file.string() + ": write failed");
}

std::vector<SeamEntry> readSeams(const fs::path& file, size_t texels) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open (missing file?)");
  char magic[8];
  uint64_t count = 0;
  in.read(magic, sizeof magic);
  in.read(reinterpret_cast<char*>(&count), sizeof count);
  if (!in || std::memcmp(magic, kSeamMagic, sizeof magic) != 0)
    throw InputError(file.string(), "not a windworn seam table (bad header)");
  if (count > texels) throw InputError(file.string(), "seam table larger than the atlas");
  std::vector<SeamEntry> seams(count);
  for (SeamEntry& s : seams) {
    in.read(reinterpret_cast<char*>(&s.dst), sizeof s.dst);
    in.read(reinterpret_cast<char*>(s.src), sizeof s.src);
    in.read(reinterpret_cast<char*>(s.weight), sizeof s.weight);
  }
  if (!in) throw InputError(file.string(), "truncated seam table");
  for (const SeamEntry& s : seams) {
    bool ok = s.dst < texels;
    for (int k = 0; k < 4; ++k) ok = ok && s.src[k] < texels && std::isfinite(s.weight[k]);
    if (!ok) throw InputError(file.string(), "seam entry out of range");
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
  std::ifstream in(file);
  if (!in) throw InputError(file.string(), "cannot open (missing file?)");
  BaseMesh mesh;
  std::string line;
  size_t line_no = 0;
  auto fail = [&](const char* what) {
    throw InputError(file.string(), fmt::format("line {}: {}", line_no, what));
  };
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v" || tag == "vn") {
      std::array<float, 3> p{};
      if (!(ls >> p[0] >> p[1] >> p[2])) fail("bad vertex");
      (tag == "v" ? mesh.positions : mesh.normals).push_back(p);
    } else if (tag == "vt") {
      std::array<float, 2> t{};
      if (!(ls >> t[0] >> t[1])) fail("bad texture coordinate");
      mesh.uvs.push_back(t);
    } else if (tag == "f") {
      std::array<uint32_t, 3> p{}, t{};
      for (int k = 0; k < 3; ++k) {
        std::string corner;
        if (!(ls >> corner)) fail("face with fewer than 3 corners");
        unsigned long pi = 0, ti = 0;
        if (std::sscanf(corner.c_str(), "%lu/%lu", &pi, &ti) != 2) fail("face corner without uv");
        if (pi == 0 || ti == 0 || pi > mesh.positions.size() || ti > mesh.uvs.size())
          fail("face index out of range");
        p[k] = uint32_t(pi - 1);
        t[k] = uint32_t(ti - 1);
      }
      mesh.position_indices.push_back(p);
      mesh.uv_indices.push_back(t);
    }
  }
  if (mesh.position_indices.empty()) throw InputError(file.string(), "base mesh has no faces");
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size())
    throw InputError(file.string(), "normal count differs from vertex count");
  return mesh;
}

int requireInt(const nlohmann::json& j, const char* a, const char* b, const fs::path& file) {
  if (!j.contains(a) || !j[a].contains(b) || !j[a][b].is_number_integer())
    throw InputError(file.string(), fmt::format("missing integer field {}.{}", a, b));
  return j[a][b].get<int>();
}

/// The model files of a bundle, the channel count of each map and its channel names.
struct MapFile {
  const char* file;
  int channels;
};
constexpr MapFile kModelMaps[] = {
    {"base_position.exr", 3},   {"base_normal.exr", 3},          {"displacement.exr", 1},
    {"original_normal.exr", 3}, {"surface_derivatives.exr", 15},
};

std::vector<std::string> channelNames(int channels) {
  if (channels == 1) return {"Y"};
  if (channels == 3) return kXyz;
  if (channels == 15) return derivativeChannels();
  std::vector<std::string> names;
  for (int c = 0; c < channels; ++c) names.push_back(fmt::format("C{}", c));
  return names;
}

void writeModelFiles(const fs::path& dir, const ModelBundle& model, nlohmann::json& manifest) {
  const PlanarImage* maps[] = {&model.base_position, &model.base_normal, &model.displacement,
                               &model.original_normal, &model.surface_derivatives};
  nlohmann::json checksums = nlohmann::json::object();
  for (size_t i = 0; i < std::size(kModelMaps); ++i) {
    const PlanarImage& image = *maps[i];
    if (image.width != model.width || image.height != model.height ||
        image.channels != kModelMaps[i].channels)
      throw Error(fmt::format("model map {} has the wrong size", kModelMaps[i].file));
    writeExr(dir / kModelMaps[i].file, image, channelNames(image.channels));
  }
  writeMask(dir / "material.png", model.material, model.width, model.height, false);
  writeMask(dir / "valid.png", model.valid, model.width, model.height, true);
  writeSeams(dir / "seams.bin", model.seams);
  writeObj(dir / "base.obj", model.base_mesh);
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file())
      checksums[entry.path().filename().string()] = fileChecksum(entry.path());
  manifest["format"] = "windworn-model";
  manifest["format_version"] = kBundleFormatVersion;
  manifest["atlas"]["width"] = model.width;
  manifest["atlas"]["height"] = model.height;
  manifest["atlas"]["gutter"] = model.gutter;
  manifest["max_displacement"] = model.max_displacement;
  manifest["seam_entries"] = model.seams.size();
  manifest["checksums"] = checksums;
  writeText(dir / "manifest.json", manifest.dump(2) + "\n");
}

void verifyChecksum(const fs::path& dir, const nlohmann::json& checksums, const std::string& name) {
  const fs::path file = dir / name;
  if (!fs::exists(file)) throw InputError(file.string(), "missing from the bundle");
  if (!checksums.contains(name))
    throw InputError((dir / "manifest.json").string(), "no checksum for " + name);
  if (checksums[name].get<std::string>() != fileChecksum(file))
    throw InputError(file.string(), "checksum mismatch (corrupted or modified bundle)");
}

}  // namespace

std::string fileChecksum(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open");
  uint64_t hash = 1469598103934665603ull;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    const std::streamsize n = in.gcount();
    for (std::streamsize i = 0; i < n; ++i) {
      hash ^= uint8_t(buffer[size_t(i)]);
      hash *= 1099511628211ull;
    }
  }
  return fmt::format("fnv1a64:{:016x}", hash);
}

void writeExr(const fs::path& file, const PlanarImage& image,
              const std::vector<std::string>& channel_names) {
  WINDWORN_CHECK(int(channel_names.size()) == image.channels);
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(file.string());
  if (!out) throw Error(file.string() + ": cannot create EXR writer: " + OIIO::geterror());
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT);
  spec.channelnames = channel_names;
  spec.attribute("compression", "zips");
  if (!out->open(file.string(), spec))
    throw Error(file.string() + ": cannot open for writing: " + out->geterror());
  // Planar -> interleaved, one scanline at a time.
  std::vector<float> row(size_t(image.width) * image.channels);
  for (int y = 0; y < image.height; ++y) {
    for (int c = 0; c < image.channels; ++c)
      for (int x = 0; x < image.width; ++x) row[size_t(x) * image.channels + c] = image.at(c, x, y);
    if (!out->write_scanline(y, 0, OIIO::TypeDesc::FLOAT, row.data()))
      throw Error(file.string() + ": write failed: " + out->geterror());
  }
  if (!out->close()) throw Error(file.string() + ": close failed: " + out->geterror());
}

PlanarImage readExr(const fs::path& file, int expected_channels) {
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(file.string());
  if (!in) {
    std::string why = OIIO::geterror();
    if (why.empty()) why = "cannot open";
    throw InputError(file.string(), "cannot read image (" + why + ")");
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.nchannels != expected_channels)
    throw InputError(file.string(), fmt::format("expected {} channels, found {}", expected_channels,
                                                spec.nchannels));
  // OpenEXR stores channels sorted by name: map them back to our order by name.
  const std::vector<std::string> names = channelNames(expected_channels);
  std::vector<int> source(static_cast<size_t>(expected_channels));
  for (int c = 0; c < expected_channels; ++c) {
    const auto it = std::find(spec.channelnames.begin(), spec.channelnames.end(), names[size_t(c)]);
    if (it == spec.channelnames.end())
      throw InputError(file.string(), "missing channel " + names[size_t(c)]);
    source[size_t(c)] = int(it - spec.channelnames.begin());
  }
  std::vector<float> pixels(size_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()))
    throw InputError(file.string(), "corrupted image data (" + in->geterror() + ")");
  PlanarImage image(spec.width, spec.height, spec.nchannels);
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x)
      for (int c = 0; c < spec.nchannels; ++c) {
        const float v = pixels[(size_t(y) * spec.width + x) * spec.nchannels + source[size_t(c)]];
        if (!std::isfinite(v))
          throw InputError(file.string(), fmt::format("non-finite value at texel ({}, {})", x, y));
        image.at(c, x, y) = v;
      }
  return image;
}

void writeMask(const fs::path& file, const std::vector<uint8_t>& mask, int width, int height,
               bool scale_to_255) {
  WINDWORN_CHECK(mask.size() == size_t(width) * size_t(height));
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(file.string());
  if (!out) throw Error(file.string() + ": cannot create PNG writer: " + OIIO::geterror());
  OIIO::ImageSpec spec(width, height, 1, OIIO::TypeDesc::UINT8);
  if (!out->open(file.string(), spec))
    throw Error(file.string() + ": cannot open for writing: " + out->geterror());
  std::vector<uint8_t> data(mask);
  if (scale_to_255)
    for (uint8_t& v : data) v = v ? 255 : 0;
  if (!out->write_image(OIIO::TypeDesc::UINT8, data.data()) || !out->close())
    throw Error(file.string() + ": write failed: " + out->geterror());
}

std::vector<uint8_t> readMask(const fs::path& file, int width, int height, bool scaled_from_255) {
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(file.string());
  if (!in) throw InputError(file.string(), "cannot read image (" + OIIO::geterror() + ")");
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width != width || spec.height != height || spec.nchannels != 1)
    throw InputError(file.string(),
                     fmt::format("expected a {}x{} single-channel mask, found "
                                 "{}x{}x{}",
                                 width, height, spec.width, spec.height, spec.nchannels));
  std::vector<uint8_t> mask(size_t(width) * height);
  if (!in->read_image(0, 0, 0, 1, OIIO::TypeDesc::UINT8, mask.data()))
    throw InputError(file.string(), "corrupted image data (" + in->geterror() + ")");
  if (scaled_from_255)
    for (uint8_t& v : mask) v = v >= 128 ? 1 : 0;
  return mask;
}

fs::path temporarySibling(const fs::path& final_path) {
  static std::atomic<unsigned> counter{0};
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  fs::path name = final_path.filename();
  if (name.empty()) name = final_path.parent_path().filename();
  return final_path.parent_path() /
         fmt::format(".{}.tmp-{}-{}-{}", name.string(), getpid(), counter++, now % 1000000);
}

void writeFileAtomic(const fs::path& file, const std::string& text) {
  const fs::path parent = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  if (!fs::is_directory(parent)) throw InputError(file.string(), "directory does not exist");
  const fs::path tmp = temporarySibling(file);
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(file.string(), "cannot write (permission denied?)");
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(file.string(), "write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(file.string(), "cannot write: " + ec.message());
  }
}

void commitDirectory(const fs::path& tmp, const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir)) {
    // Move the old bundle aside first so the final name always holds a complete bundle, then
    // remove the old one.
    const fs::path old = temporarySibling(dir);
    fs::rename(dir, old, ec);
    if (ec) throw InputError(dir.string(), "cannot replace existing output: " + ec.message());
    fs::rename(tmp, dir, ec);
    if (ec) {
      fs::rename(old, dir);
      throw InputError(dir.string(), "cannot write output: " + ec.message());
    }
    fs::remove_all(old, ec);
    return;
  }
  fs::rename(tmp, dir, ec);
  if (ec) throw InputError(dir.string(), "cannot write output: " + ec.message());
}

namespace {

/// Creates the temporary directory for an atomic bundle write, with a clear error when the
/// parent is missing or not writable. Removed again by the guard unless committed.
struct TemporaryDirectory {
  fs::path path;
  bool committed = false;
  explicit TemporaryDirectory(const fs::path& final_path) : path(temporarySibling(final_path)) {
    const fs::path parent =
        final_path.parent_path().empty() ? fs::path(".") : final_path.parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec))
      throw InputError(final_path.string(), "output directory's parent does not exist");
    if (fs::exists(final_path) && !fs::is_directory(final_path))
      throw InputError(final_path.string(), "exists and is not a bundle directory");
    fs::create_directory(path, ec);
    if (ec) throw InputError(final_path.string(), "cannot create output: " + ec.message());
  }
  ~TemporaryDirectory() {
    if (!committed) {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  }
  void commit(const fs::path& final_path) {
    commitDirectory(path, final_path);
    committed = true;
  }
};

}  // namespace

bool isStateBundle(const fs::path& dir) {
  return fs::exists(dir / "state.json");
}

void writeModelBundle(const fs::path& dir, const ModelBundle& model) {
  TemporaryDirectory tmp(dir);
  nlohmann::json manifest = model.manifest;
  writeModelFiles(tmp.path, model, manifest);
  tmp.commit(dir);
}

ModelBundle readModelBundle(const fs::path& dir) {
  if (!fs::is_directory(dir))
    throw InputError(dir.string(), fs::exists(dir) ? "not a bundle directory"
                                                   : "no such bundle (run windworn preprocess)");
  const fs::path manifest_file = dir / "manifest.json";
  ModelBundle model;
  model.manifest = readJson(manifest_file);
  const nlohmann::json& m = model.manifest;
  if (!m.is_object() || m.value("format", "") != "windworn-model")
    throw InputError(manifest_file.string(), "not a windworn model manifest (format field)");
  if (m.value("format_version", 0) != kBundleFormatVersion)
    throw InputError(
        manifest_file.string(),
        fmt::format("unsupported format_version (this build reads {})", kBundleFormatVersion));
  model.width = requireInt(m, "atlas", "width", manifest_file);
  model.height = requireInt(m, "atlas", "height", manifest_file);
  model.gutter = requireInt(m, "atlas", "gutter", manifest_file);
  if (model.width < 8 || model.height < 8 || model.width > 16384 || model.height > 16384 ||
      model.gutter < 2)
    throw InputError(manifest_file.string(), "atlas size or gutter out of range");
  if (!m.contains("max_displacement") || !m["max_displacement"].is_number() ||
      !(m["max_displacement"].get<double>() > 0))
    throw InputError(manifest_file.string(), "max_displacement missing or not positive");
  model.max_displacement = m["max_displacement"].get<float>();
  if (!m.contains("checksums") || !m["checksums"].is_object())
    throw InputError(manifest_file.string(), "missing checksums");
  const nlohmann::json& checksums = m["checksums"];

  PlanarImage* maps[] = {&model.base_position, &model.base_normal, &model.displacement,
                         &model.original_normal, &model.surface_derivatives};
  for (size_t i = 0; i < std::size(kModelMaps); ++i) {
    verifyChecksum(dir, checksums, kModelMaps[i].file);
    *maps[i] = readExr(dir / kModelMaps[i].file, kModelMaps[i].channels);
    if (maps[i]->width != model.width || maps[i]->height != model.height)
      throw InputError((dir / kModelMaps[i].file).string(), "size differs from the manifest atlas");
  }
  for (const char* name : {"material.png", "valid.png", "seams.bin", "base.obj"})
    verifyChecksum(dir, checksums, name);
  model.material = readMask(dir / "material.png", model.width, model.height, false);
  model.valid = readMask(dir / "valid.png", model.width, model.height, true);
  model.seams = readSeams(dir / "seams.bin", size_t(model.width) * model.height);
  model.base_mesh = readObj(dir / "base.obj");
  model.source_dir = dir;
  return model;
}

StateData readState(const fs::path& dir, const ModelBundle& model) {
  const fs::path file = dir / "state.json";
  StateData state;
  state.info = readJson(file);
  if (!state.info.is_object() || state.info.value("format", "") != "windworn-state")
    throw InputError(file.string(), "not a windworn state (format field)");
  if (!state.info.contains("step") || !state.info["step"].is_number_integer() ||
      state.info["step"].get<int>() < 0)
    throw InputError(file.string(), "missing or negative step");
  state.step = state.info["step"].get<int>();
  const nlohmann::json& checksums = state.info.value("checksums", nlohmann::json::object());
  auto load = [&](const char* name, PlanarImage& image) {
    verifyChecksum(dir, checksums, name);
    image = readExr(dir / name, 1);
    if (image.width != model.width || image.height != model.height)
      throw InputError((dir / name).string(), "size differs from the model atlas");
  };
  load("state/displacement.exr", state.displacement);
  load("state/offset.exr", state.offset);
  load("state/eroded_total.exr", state.eroded_total);
  load("state/deposited_total.exr", state.deposited_total);
  return state;
}

void writeStateBundle(const fs::path& dir, const ModelBundle& model, const StateData& state,
                      const std::vector<NamedMap>& extra_maps) {
  TemporaryDirectory tmp(dir);
  if (!model.source_dir.empty() && fs::exists(model.source_dir / "manifest.json")) {
    // The model part is unchanged: copy its verified files (checksums stay valid).
    for (const char* name : {"manifest.json", "base.obj", "material.png", "valid.png", "seams.bin"})
      fs::copy_file(model.source_dir / name, tmp.path / name);
    for (const MapFile& m : kModelMaps) fs::copy_file(model.source_dir / m.file, tmp.path / m.file);
  } else {
    nlohmann::json manifest = model.manifest;
    writeModelFiles(tmp.path, model, manifest);
  }
  fs::create_directory(tmp.path / "state");
  writeExr(tmp.path / "state/displacement.exr", state.displacement, {"Y"});
  writeExr(tmp.path / "state/offset.exr", state.offset, {"Y"});
  writeExr(tmp.path / "state/eroded_total.exr", state.eroded_total, {"Y"});
  writeExr(tmp.path / "state/deposited_total.exr", state.deposited_total, {"Y"});
  nlohmann::json info = state.info;
  info["format"] = "windworn-state";
  info["format_version"] = kBundleFormatVersion;
  info["step"] = state.step;
  nlohmann::json checksums = nlohmann::json::object();
  for (const char* name : {"state/displacement.exr", "state/offset.exr", "state/eroded_total.exr",
                           "state/deposited_total.exr"})
    checksums[name] = fileChecksum(tmp.path / name);
  if (!extra_maps.empty()) {
    fs::create_directory(tmp.path / "maps");
    for (const NamedMap& m : extra_maps) {
      const std::string name = "maps/" + m.name + ".exr";
      writeExr(tmp.path / name, m.image, channelNames(m.image.channels));
      checksums[name] = fileChecksum(tmp.path / name);
    }
  }
  info["checksums"] = checksums;
  writeText(tmp.path / "state.json", info.dump(2) + "\n");
  tmp.commit(dir);
}

}  // namespace windworn
