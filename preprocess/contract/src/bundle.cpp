// Model and state bundle reading and writing (docs/bundles.md). Every write goes to a temporary
// sibling directory and is exchanged onto its final name, so readers see a complete bundle or
// the previous one, never a half-written one. Every read verifies the checksums: of every file,
// and of manifest.json's and state.json's own canonical form.
#include "windworn/bundle.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>
#include <future>
#include <system_error>
#include <vector>

#include <fmt/format.h>

#include "bundle_files.h"
#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;
using detail::writeText;

namespace {

constexpr const char* kSelfChecksumKey = "checksum";

nlohmann::json readJson(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string(), "cannot open (missing file?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string(), std::string("not valid JSON: ") + e.what());
  }
}

/// The checksum of a JSON document's canonical form: compact, keys sorted (nlohmann's object
/// order), without its own `checksum` field. Reformatting the file keeps it; changing a value
/// does not.
std::string canonicalChecksum(nlohmann::json document) {
  document.erase(kSelfChecksumKey);
  return textChecksum(document.dump());
}

/// Writes `document` with its own checksum added.
void writeSealedJson(const fs::path& file, nlohmann::json document) {
  document[kSelfChecksumKey] = canonicalChecksum(document);
  writeText(file, document.dump(2) + "\n");
}

/// The format version of a manifest or state.json, checked against what this build reads.
int readFormatVersion(const nlohmann::json& j, const fs::path& file) {
  const auto it = j.find("format_version");
  if (it == j.end() || !it->is_number_integer())
    throw InputError(file.string(), "missing integer field format_version");
  const int version = it->get<int>();
  if (version < kOldestReadableBundleVersion || version > kBundleFormatVersion)
    throw InputError(file.string(),
                     fmt::format("unsupported format_version {} (this build reads {} to {})",
                                 version, kOldestReadableBundleVersion, kBundleFormatVersion));
  return version;
}

/// Version 2 documents carry their own checksum; version 1 documents have none.
void verifySelfChecksum(const nlohmann::json& j, int version, const fs::path& file) {
  if (version < 2) return;
  const auto it = j.find(kSelfChecksumKey);
  if (it == j.end() || !it->is_string())
    throw InputError(file.string(), "missing its own checksum (field checksum)");
  if (it->get<std::string>() != canonicalChecksum(j))
    throw InputError(file.string(), "checksum mismatch (corrupted or modified bundle)");
}

/// Checks a manifest's or state.json's `format`, reads its version and verifies its seal.
int openDocument(const nlohmann::json& j, const std::string& format, const fs::path& file) {
  const auto it = j.is_object() ? j.find("format") : j.end();
  if (it == j.end() || !it->is_string() || it->get<std::string>() != format)
    throw InputError(file.string(), "not a " + format + " document (format field)");
  const int version = readFormatVersion(j, file);
  verifySelfChecksum(j, version, file);
  return version;
}

uint64_t checksumBasis(int version) {
  return version < 2 ? kLegacyFnvOffsetBasis : kFnv1a64OffsetBasis;
}

int requireInt(const nlohmann::json& j, const char* a, const char* b, const fs::path& file) {
  if (!j.contains(a) || !j[a].is_object() || !j[a].contains(b) || !j[a][b].is_number_integer())
    throw InputError(file.string(), fmt::format("missing integer field {}.{}", a, b));
  return j[a][b].get<int>();
}

/// The model files of a bundle and the channel count of each map.
struct MapFile {
  const char* file;
  int channels;
};
constexpr MapFile kModelMaps[] = {
    {"base_position.exr", 3},   {"base_normal.exr", 3},          {"displacement.exr", 1},
    {"original_normal.exr", 3}, {"surface_derivatives.exr", 15},
};
constexpr const char* kModelOtherFiles[] = {"material.png", "valid.png", "seams.bin", "base.obj"};
constexpr const char* kStateMaps[] = {"state/displacement.exr", "state/offset.exr",
                                      "state/eroded_total.exr", "state/deposited_total.exr"};
// Optional files: bundles written before they existed read as "no thickness known" and
// "nothing eroded through"; a state without an exposure map recomputes it on resume.
constexpr const char* kThicknessFile = "thickness.exr";
constexpr const char* kErodedThroughFile = "state/eroded_through.exr";
constexpr const char* kExposureFile = "state/exposure.exr";

nlohmann::json boundsJson(const Bounds& b) {
  return {{"min", b.min}, {"max", b.max}};
}

void writeModelFiles(const fs::path& dir, const ModelBundle& model, nlohmann::json& manifest) {
  const PlanarImage* maps[] = {&model.base_position, &model.base_normal, &model.displacement,
                               &model.original_normal, &model.surface_derivatives};
  for (size_t i = 0; i < std::size(kModelMaps); ++i) {
    const PlanarImage& image = *maps[i];
    if (image.width != model.width || image.height != model.height ||
        image.channels != kModelMaps[i].channels)
      throw Error(fmt::format("model map {} has the wrong size", kModelMaps[i].file));
  }
  const bool thickness = !model.thickness.data.empty();
  if (thickness && (model.thickness.width != model.width ||
                    model.thickness.height != model.height || model.thickness.channels != 1))
    throw Error("model map thickness.exr has the wrong size");
  // The files are independent: written side by side (the EXR compression dominates; a 1024^2
  // bundle's 76 MB took 2.2 s one after the other). Every task is waited for before an error
  // is rethrown, so none writes into a directory that is being removed.
  std::vector<std::future<void>> tasks;
  auto run = [&](auto&& write) { tasks.push_back(std::async(std::launch::async, write)); };
  for (size_t i = 0; i < std::size(kModelMaps); ++i)
    run([&, i] { writeExr(dir / kModelMaps[i].file, *maps[i], channelNames(maps[i]->channels)); });
  if (thickness) run([&] { writeExr(dir / kThicknessFile, model.thickness, {"Y"}); });
  run([&] {
    writeMask(dir / "material.png", model.material, model.width, model.height, false);
    writeMask(dir / "valid.png", model.valid, model.width, model.height, true);
    detail::writeSeams(dir / "seams.bin", model.seams);
    detail::writeObj(dir / "base.obj", model.base_mesh);
  });
  std::exception_ptr failure;
  for (auto& t : tasks) {
    try {
      t.get();
    } catch (...) {
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
  nlohmann::json checksums = nlohmann::json::object();
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file())
      checksums[entry.path().filename().string()] = fileChecksum(entry.path());
  if (!model.bbox.empty())
    manifest["bbox"] = boundsJson(model.bbox);
  else
    parseBounds(manifest, "model manifest");  // an Error below if it has none
  manifest["format"] = "windworn-model";
  manifest["format_version"] = kBundleFormatVersion;
  manifest["atlas"]["width"] = model.width;
  manifest["atlas"]["height"] = model.height;
  manifest["atlas"]["gutter"] = model.gutter;
  manifest["max_displacement"] = model.max_displacement;
  manifest["seam_entries"] = model.seams.size();
  manifest["checksums"] = checksums;
  writeSealedJson(dir / "manifest.json", manifest);
}

void verifyChecksum(const fs::path& dir, const nlohmann::json& checksums, const std::string& name,
                    const fs::path& listed_in, int version) {
  const fs::path file = dir / name;
  if (!fs::exists(file)) throw InputError(file.string(), "missing from the bundle");
  const auto it = checksums.find(name);
  if (it == checksums.end() || !it->is_string())
    throw InputError(listed_in.string(), "no checksum for " + name);
  if (it->get<std::string>() != fileChecksum(file, checksumBasis(version)))
    throw InputError(file.string(), "checksum mismatch (corrupted or modified bundle)");
}

/// A map file of a bundle: its checksum verified, then read and checked against the atlas size.
PlanarImage readCheckedMap(const fs::path& dir, const nlohmann::json& checksums, const char* name,
                           int channels, const fs::path& listed_in, int version, int width,
                           int height, const char* atlas) {
  verifyChecksum(dir, checksums, name, listed_in, version);
  PlanarImage image = readExr(dir / name, channels);
  if (image.width != width || image.height != height)
    throw InputError((dir / name).string(), std::string("size differs from the ") + atlas);
  return image;
}

/// Creates the temporary directory for an atomic bundle write, with a clear error when the
/// parent is missing or not writable, after removing what killed runs left. Removed again by
/// the guard unless committed.
struct TemporaryDirectory {
  fs::path path;
  bool committed = false;
  explicit TemporaryDirectory(const fs::path& final_path) {
    const fs::path parent =
        final_path.parent_path().empty() ? fs::path(".") : final_path.parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec))
      throw InputError(final_path.string(), "output directory's parent does not exist");
    if (fs::exists(final_path) && !fs::is_directory(final_path))
      throw InputError(final_path.string(), "exists and is not a bundle directory");
    removeStaleTemporaries(final_path);
    path = temporarySibling(final_path);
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

bool samePath(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

}  // namespace

double Bounds::diagonal() const {
  return std::hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
}

double ModelBundle::diagonal() const {
  if (!bbox.empty()) return bbox.diagonal();
  const std::string where =
      source_dir.empty() ? std::string("model") : (source_dir / "manifest.json").string();
  return parseBounds(manifest, where).diagonal();
}

Bounds parseBounds(const nlohmann::json& manifest, const std::string& file) {
  Bounds b;
  const auto bad = [&](const char* why) { return InputError(file, std::string("bbox ") + why); };
  if (!manifest.is_object() || !manifest.contains("bbox")) throw bad("missing (field bbox)");
  const nlohmann::json& j = manifest["bbox"];
  for (const char* key : {"min", "max"}) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_array() || j[key].size() != 3)
      throw bad("malformed (needs min and max, three numbers each)");
    std::array<double, 3>& out = key[1] == 'i' ? b.min : b.max;
    for (int k = 0; k < 3; ++k) {
      if (!j[key][size_t(k)].is_number()) throw bad("malformed (a coordinate is not a number)");
      out[size_t(k)] = j[key][size_t(k)].get<double>();
      if (!std::isfinite(out[size_t(k)])) throw bad("has a non-finite coordinate");
    }
  }
  for (int k = 0; k < 3; ++k)
    if (b.min[size_t(k)] > b.max[size_t(k)]) throw bad("has min > max");
  if (b.empty()) throw bad("is empty (the model has no extent)");
  return b;
}

ModelBundle allocateModel(int width, int height, int gutter) {
  ModelBundle m;
  m.width = width;
  m.height = height;
  m.gutter = gutter;
  m.base_position = PlanarImage(width, height, 3);
  m.base_normal = PlanarImage(width, height, 3);
  m.displacement = PlanarImage(width, height, 1);
  m.original_normal = PlanarImage(width, height, 3);
  m.surface_derivatives = PlanarImage(width, height, 15);
  m.thickness = PlanarImage(width, height, 1);
  std::fill(m.thickness.data.begin(), m.thickness.data.end(), kUnknownThickness);
  const size_t texels = size_t(width) * size_t(height);
  m.material.assign(texels, 0);
  m.valid.assign(texels, 0);
  return m;
}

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
  const int version = openDocument(m, "windworn-model", manifest_file);
  model.bbox = parseBounds(m, manifest_file.string());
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

  auto read = [&](const char* name, int channels) {
    return readCheckedMap(dir, checksums, name, channels, manifest_file, version, model.width,
                          model.height, "manifest atlas");
  };
  PlanarImage* maps[] = {&model.base_position, &model.base_normal, &model.displacement,
                         &model.original_normal, &model.surface_derivatives};
  for (size_t i = 0; i < std::size(kModelMaps); ++i)
    *maps[i] = read(kModelMaps[i].file, kModelMaps[i].channels);
  for (const char* name : kModelOtherFiles)
    verifyChecksum(dir, checksums, name, manifest_file, version);
  if (checksums.contains(kThicknessFile)) {
    model.thickness = read(kThicknessFile, 1);
  } else {
    model.thickness = PlanarImage(model.width, model.height, 1);
    std::fill(model.thickness.data.begin(), model.thickness.data.end(), kUnknownThickness);
  }
  model.material = readMask(dir / "material.png", model.width, model.height, false);
  model.valid = readMask(dir / "valid.png", model.width, model.height, true);
  model.seams = detail::readSeams(dir / "seams.bin", size_t(model.width) * model.height);
  model.base_mesh = detail::readObj(dir / "base.obj");
  model.source_dir = dir;
  return model;
}

StateData readState(const fs::path& dir, const ModelBundle& model) {
  const fs::path file = dir / "state.json";
  StateData state;
  state.info = readJson(file);
  const nlohmann::json& j = state.info;
  const int version = openDocument(j, "windworn-state", file);
  if (!j.contains("step") || !j["step"].is_number_integer() || j["step"].get<int>() < 0)
    throw InputError(file.string(), "missing or negative step");
  state.step = j["step"].get<int>();
  if (!j.contains("checksums") || !j["checksums"].is_object())
    throw InputError(file.string(), "missing checksums");
  const nlohmann::json& checksums = j["checksums"];
  auto read = [&](const char* name) {
    return readCheckedMap(dir, checksums, name, 1, file, version, model.width, model.height,
                          "model atlas");
  };
  PlanarImage* images[] = {&state.displacement, &state.offset, &state.eroded_total,
                           &state.deposited_total};
  for (size_t i = 0; i < std::size(kStateMaps); ++i) *images[i] = read(kStateMaps[i]);
  if (checksums.contains(kErodedThroughFile)) {
    state.eroded_through = read(kErodedThroughFile);
  } else {
    state.eroded_through = PlanarImage(model.width, model.height, 1);
  }
  if (checksums.contains(kExposureFile)) state.exposure = read(kExposureFile);
  return state;
}

void writeStateBundle(const fs::path& dir, const ModelBundle& model, const StateData& state,
                      const std::vector<NamedMap>& extra_maps) {
  if (!model.source_dir.empty() && samePath(dir, model.source_dir) && !isStateBundle(dir))
    throw InputError(dir.string(),
                     "is the model bundle being simulated: write the state to another directory");
  TemporaryDirectory tmp(dir);
  const fs::path source_manifest = model.source_dir / "manifest.json";
  bool copied = false;
  if (!model.source_dir.empty() && fs::exists(source_manifest)) {
    // The model part is unchanged: copy its verified files (checksums stay valid), unless it is
    // an older format, which is written anew in the current one.
    const nlohmann::json source = readJson(source_manifest);
    if (source.value("format_version", 0) == kBundleFormatVersion) {
      fs::copy_file(source_manifest, tmp.path / "manifest.json");
      for (const char* name : kModelOtherFiles)
        fs::copy_file(model.source_dir / name, tmp.path / name);
      for (const MapFile& m : kModelMaps)
        fs::copy_file(model.source_dir / m.file, tmp.path / m.file);
      if (fs::exists(model.source_dir / kThicknessFile))
        fs::copy_file(model.source_dir / kThicknessFile, tmp.path / kThicknessFile);
      copied = true;
    }
  }
  if (!copied) {
    nlohmann::json manifest = model.manifest;
    manifest.erase(kSelfChecksumKey);
    writeModelFiles(tmp.path, model, manifest);
  }
  fs::create_directory(tmp.path / "state");
  const PlanarImage* images[] = {&state.displacement, &state.offset, &state.eroded_total,
                                 &state.deposited_total};
  nlohmann::json checksums = nlohmann::json::object();
  for (size_t i = 0; i < std::size(kStateMaps); ++i) {
    writeExr(tmp.path / kStateMaps[i], *images[i], {"Y"});
    checksums[kStateMaps[i]] = fileChecksum(tmp.path / kStateMaps[i]);
  }
  if (!state.eroded_through.data.empty()) {
    writeExr(tmp.path / kErodedThroughFile, state.eroded_through, {"Y"});
    checksums[kErodedThroughFile] = fileChecksum(tmp.path / kErodedThroughFile);
  }
  if (!state.exposure.data.empty()) {
    writeExr(tmp.path / kExposureFile, state.exposure, {"Y"});
    checksums[kExposureFile] = fileChecksum(tmp.path / kExposureFile);
  }
  if (!extra_maps.empty()) {
    fs::create_directory(tmp.path / "maps");
    for (const NamedMap& m : extra_maps) {
      const std::string name = "maps/" + m.name + ".exr";
      writeExr(tmp.path / name, m.image, channelNames(m.image.channels));
      checksums[name] = fileChecksum(tmp.path / name);
    }
  }
  nlohmann::json info = state.info;
  info["format"] = "windworn-state";
  info["format_version"] = kBundleFormatVersion;
  info["step"] = state.step;
  info["checksums"] = checksums;
  writeSealedJson(tmp.path / "state.json", info);
  tmp.commit(dir);
}

}  // namespace windworn
