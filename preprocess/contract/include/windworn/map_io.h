// Map files: float EXR images (interleaved on disk, planar in memory, channels matched by name)
// and 8-bit PNG masks. Readers throw InputError naming the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "windworn/planar_image.h"

namespace windworn {

/// The channel names windworn gives an image of `channels` channels: Y; X Y Z; the 15
/// surface-derivative names Su.X ... Svv.Z; or C0, C1, ...
std::vector<std::string> channelNames(int channels);

void writeExr(const std::filesystem::path& file, const PlanarImage& image,
              const std::vector<std::string>& channel_names);
PlanarImage readExr(const std::filesystem::path& file, int expected_channels);
void writeMask(const std::filesystem::path& file, const std::vector<uint8_t>& mask, int width,
               int height, bool scale_to_255);
std::vector<uint8_t> readMask(const std::filesystem::path& file, int width, int height,
                              bool scaled_from_255);

}  // namespace windworn
