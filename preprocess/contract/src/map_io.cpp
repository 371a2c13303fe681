// EXR maps and PNG masks through OpenImageIO (docs/bundles.md).
#include "windworn/map_io.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

std::vector<std::string> channelNames(int channels) {
  if (channels == 1) return {"Y"};
  if (channels == 3) return {"X", "Y", "Z"};
  std::vector<std::string> names;
  if (channels == 15) {
    for (const char* d : {"Su", "Sv", "Suu", "Suv", "Svv"})
      for (const char* c : {"X", "Y", "Z"}) names.push_back(std::string(d) + "." + c);
    return names;
  }
  for (int c = 0; c < channels; ++c) names.push_back(fmt::format("C{}", c));
  return names;
}

void writeExr(const fs::path& file, const PlanarImage& image,
              const std::vector<std::string>& channel_names) {
  WINDWORN_CHECK(int(channel_names.size()) == image.channels);
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(file.string());
  if (!out) throw Error(file.string() + ": cannot create EXR writer: " + OIIO::geterror());
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT);
  spec.channelnames = channel_names;
  spec.attribute("compression", "zips");
  // No write time (OpenImageIO stamps one into EXR headers unless DateTime is set, and "" is
  // left out): the same maps make the same bytes, so split work is checked against one run.
  spec.attribute("DateTime", "");
  if (!out->open(file.string(), spec))
    throw Error(file.string() + ": cannot open for writing: " + out->geterror());
  // Planar -> interleaved, then the whole image in one call: OpenEXR compresses its scanline
  // blocks on its thread pool only when it is given more than one (one write_scanline per row
  // kept the compression on one core: 2.5 s of a 1024^2 bundle's 3.2 s write).
  std::vector<float> pixels(size_t(image.width) * image.height * image.channels);
  for (int y = 0; y < image.height; ++y)
    for (int c = 0; c < image.channels; ++c)
      for (int x = 0; x < image.width; ++x)
        pixels[(size_t(y) * image.width + x) * image.channels + c] = image.at(c, x, y);
  if (!out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()))
    throw Error(file.string() + ": write failed: " + out->geterror());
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

}  // namespace windworn
