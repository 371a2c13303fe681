// Frame files through OpenImageIO (PNG, EXR with Z and N channels), atomically written; contact
// sheets (see image_output.h).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include "windworn/error.h"
#include "windworn/image_output.h"

namespace windworn {
namespace fs = std::filesystem;
using namespace OIIO;

FrameFormat parseFrameFormat(const std::string& name, const std::string& origin) {
  if (name == "png") return FrameFormat::kPng;
  if (name == "exr") return FrameFormat::kExr;
  throw InputError(origin, fmt::format("unknown frame format '{}' (valid: png, exr)", name));
}

std::string frameExtension(FrameFormat format) {
  return format == FrameFormat::kExr ? ".exr" : ".png";
}

std::pair<int, int> parseFrameSize(const std::string& text, const std::string& origin) {
  long w = 0, h = 0;
  char x = 0, tail = 0;
  const int n = std::sscanf(text.c_str(), "%ld%c%ld%c", &w, &x, &h, &tail);
  if (n == 1) {
    h = w;
  } else if (!(n == 3 && (x == 'x' || x == 'X'))) {
    throw InputError(origin, fmt::format("bad size '{}' (expected WxH, e.g. 800x800)", text));
  }
  if (w < 1 || h < 1) throw InputError(origin, fmt::format("size '{}' must be at least 1x1", text));
  if (w > 8192 || h > 8192)
    throw InputError(origin, fmt::format("size '{}' exceeds 8192 pixels per side", text));
  return {int(w), int(h)};
}

std::string stepFrameName(int step, FrameFormat format) {
  return fmt::format("step.{:04d}{}", step, frameExtension(format));
}

std::string turntableFrameName(int index, FrameFormat format) {
  return fmt::format("turntable.{:04d}{}", index, frameExtension(format));
}

void prepareOutputDirectory(const fs::path& dir) {
  if (dir.empty()) throw InputError("-o", "output directory is empty");
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(dir.string(), "exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError(dir.string(), "cannot create output directory" +
                                       (ec ? " (" + ec.message() + ")" : std::string()));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw InputError(dir.string(), "output directory is not writable");
  const fs::path probe = temporarySibling(dir / ".write-probe");
  {
    std::ofstream out(probe);
    if (!out) throw InputError(dir.string(), "output directory is not writable");
  }
  fs::remove(probe, ec);
}

namespace {

/// Writes an image through OIIO to a temporary sibling, then renames it onto `file`.
void writeAtomic(const fs::path& file, const char* format_name, const ImageSpec& spec,
                 TypeDesc buffer_type, const void* pixels) {
  const fs::path tmp = temporarySibling(file);
  auto out = ImageOutput::create(format_name);
  if (!out)
    throw Error(fmt::format("OpenImageIO: no {} writer ({})", format_name, OIIO::geterror()));
  if (!out->open(tmp.string(), spec)) {
    const std::string message = out->geterror();
    throw InputError(file.string(), "cannot write: " + message);
  }
  const bool ok = out->write_image(buffer_type, pixels);
  const std::string message = ok ? std::string() : out->geterror();
  const bool closed = out->close();
  std::error_code ec;
  if (!ok || !closed) {
    fs::remove(tmp, ec);
    throw InputError(file.string(),
                     "write failed: " + (message.empty() ? out->geterror() : message));
  }
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(file.string(), "cannot rename into place: " + ec.message());
  }
}

float srgbDecode(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

}  // namespace

void writeFrame(const fs::path& file, const RenderResult& frame, FrameFormat format) {
  const int w = frame.width, h = frame.height;
  const size_t n = size_t(w) * size_t(h);
  if (format == FrameFormat::kPng) {
    // Opaque frames (every alpha 255: an opaque background) are written as RGB, frames with
    // coverage (a transparent background) as RGBA: a quarter less data to filter and deflate,
    // ~40% faster encoding and ~15% smaller files.
    std::vector<uint8_t> linear8;
    const uint8_t* rgba = frame.rgba.data();
    if (frame.rgba.empty()) {  // a linear frame: encode
      linear8.resize(4 * n);
      for (size_t i = 0; i < 4 * n; ++i) {
        float v = std::clamp(frame.rgba_linear[i], 0.0f, 1.0f);
        if (i % 4 != 3)
          v = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
        linear8[i] = uint8_t(std::lround(v * 255.0f));
      }
      rgba = linear8.data();
    }
    bool opaque = true;
    for (size_t i = 0; i < n && opaque; ++i) opaque = rgba[4 * i + 3] == 255;
    std::vector<uint8_t> rgb;
    if (opaque) {
      rgb.resize(3 * n);
      for (size_t i = 0; i < n; ++i) std::memcpy(&rgb[3 * i], &rgba[4 * i], 3);
    }
    ImageSpec spec(w, h, opaque ? 3 : 4, TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    // RenderResult::rgba holds straight (unassociated) alpha, as PNG does: without this OIIO
    // would divide the colours of partly covered pixels by their alpha once more.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    // Fast settings (zlib level 1, the SUB row filter): 2x quicker than the defaults for
    // ~15% larger files; turntables are encoding-bound otherwise.
    spec.attribute("png:compressionLevel", 1);
    spec.attribute("png:filter", 16);
    spec.attribute("Software", "windworn");
    writeAtomic(file, "png", spec, TypeDesc::UINT8, opaque ? rgb.data() : rgba);
    return;
  }
  const bool with_z = frame.depth.size() == n;
  const bool with_n = frame.normal.size() == 3 * n;
  const int channels = 4 + (with_z ? 1 : 0) + (with_n ? 3 : 0);
  std::vector<float> px(size_t(channels) * n);
  for (size_t i = 0; i < n; ++i) {
    float* p = &px[size_t(channels) * i];
    for (int c = 0; c < 4; ++c) {
      if (!frame.rgba_linear.empty()) {
        p[c] = frame.rgba_linear[4 * i + size_t(c)];
      } else {
        const float v = float(frame.rgba[4 * i + size_t(c)]) / 255.0f;
        p[c] = c == 3 ? v : srgbDecode(v);
      }
    }
    // Frames hold straight alpha; OpenEXR's colours are premultiplied (associated).
    for (int c = 0; c < 3; ++c) p[c] *= p[3];
    int k = 4;
    if (with_z) p[k++] = frame.depth[i];
    if (with_n)
      for (int c = 0; c < 3; ++c) p[k++] = frame.normal[3 * i + size_t(c)];
  }
  ImageSpec spec(w, h, channels, TypeDesc::HALF);
  spec.channelnames = {"R", "G", "B", "A"};
  spec.channelformats = {TypeDesc::HALF, TypeDesc::HALF, TypeDesc::HALF, TypeDesc::HALF};
  spec.alpha_channel = 3;
  if (with_z) {
    spec.channelnames.push_back("Z");
    spec.channelformats.push_back(TypeDesc::FLOAT);
    spec.z_channel = 4;
  }
  if (with_n)
    for (const char* name : {"N.X", "N.Y", "N.Z"}) {
      spec.channelnames.push_back(name);
      spec.channelformats.push_back(TypeDesc::HALF);
    }
  spec.attribute("oiio:ColorSpace", "Linear");
  spec.attribute("compression", "zip");
  spec.attribute("Software", "windworn");
  spec.attribute("DateTime", "");  // no write time: the same frame makes the same bytes
  writeAtomic(file, "openexr", spec, TypeDesc::FLOAT, px.data());
}

// ---------------------------------------------------------------------------------------------
// Background writer.

struct AsyncFrameWriter::State {
  struct Job {
    fs::path file;
    RenderResult frame;
    FrameFormat format;
    std::function<void(const RenderResult&)> then;
  };
  size_t max_pending;
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Job> queue;
  bool busy = false, stop = false;
  std::exception_ptr error;
  std::thread worker;

  void run() {
    for (;;) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(mutex);
        changed.wait(lock, [&] { return stop || !queue.empty(); });
        if (queue.empty()) return;
        job = std::move(queue.front());
        queue.pop_front();
        busy = true;
      }
      try {
        writeFrame(job.file, job.frame, job.format);
        if (job.then) job.then(job.frame);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        busy = false;
      }
      changed.notify_all();
    }
  }
};

AsyncFrameWriter::AsyncFrameWriter(size_t max_pending) : state_(std::make_unique<State>()) {
  state_->max_pending = std::max<size_t>(max_pending, 1);
  state_->worker = std::thread([s = state_.get()] { s->run(); });
}

AsyncFrameWriter::~AsyncFrameWriter() {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->stop = true;
  }
  state_->changed.notify_all();
  state_->worker.join();
}

void AsyncFrameWriter::write(const fs::path& file, RenderResult frame, FrameFormat format,
                             std::function<void(const RenderResult&)> then) {
  std::unique_lock<std::mutex> lock(state_->mutex);
  state_->changed.wait(lock, [&] { return state_->queue.size() < state_->max_pending; });
  if (state_->error) std::rethrow_exception(std::exchange(state_->error, nullptr));
  state_->queue.push_back({file, std::move(frame), format, std::move(then)});
  lock.unlock();
  state_->changed.notify_all();
}

void AsyncFrameWriter::finish() {
  std::unique_lock<std::mutex> lock(state_->mutex);
  state_->changed.wait(lock, [&] { return state_->queue.empty() && !state_->busy; });
  if (state_->error) std::rethrow_exception(std::exchange(state_->error, nullptr));
}

// ---------------------------------------------------------------------------------------------
// Contact sheets.

namespace {

std::vector<uint8_t> resizeRgba(const std::vector<uint8_t>& rgba, int w, int h, int tw, int th) {
  ImageBuf src(ImageSpec(w, h, 4, TypeDesc::UINT8), const_cast<uint8_t*>(rgba.data()));
  ImageBuf dst(ImageSpec(tw, th, 4, TypeDesc::UINT8));
  // A box filter: thumbnails are 4x-or-more reductions, and the default (windowed sinc) filter
  // costs ~15x more (200 ms per 800x800 frame on llvmpipe's machines).
  if (!ImageBufAlgo::resize(dst, src, "box", 0.0f, ROI(0, tw, 0, th, 0, 1, 0, 4)))
    throw Error("OpenImageIO: resize failed: " + dst.geterror());
  std::vector<uint8_t> out(size_t(tw) * size_t(th) * 4);
  dst.get_pixels(ROI(0, tw, 0, th, 0, 1, 0, 4), TypeDesc::UINT8, out.data());
  return out;
}

/// `label` on the tile at (x, y) of size tw x th: white text on a dark band at its bottom.
/// Labels are a convenience: without a usable font the tile stays as it is.
void labelTile(ImageBuf& sheet, int x, int y, int tw, int th, const std::string& label) {
  const int size = std::clamp(th / 16, 9, 24), height = std::min(th, size * 3 / 2);
  const float white[4] = {1.0f, 1.0f, 1.0f, 1.0f}, dark[4] = {0.1f, 0.1f, 0.11f, 1.0f};
  ImageBuf band(ImageSpec(tw, height, 4, TypeDesc::UINT8));
  ImageBufAlgo::fill(band, dark);
  for (const char* font : {"DejaVuSans", ""})
    if (ImageBufAlgo::render_text(band, size / 2, height - size * 2 / 5, label, size, font,
                                  white)) {
      ImageBufAlgo::paste(sheet, x, y + th - height, 0, 0, band);
      return;
    }
  (void)band.geterror();  // clear the font error: an unlabelled sheet is still a sheet
}

void writeSheet(const std::vector<std::vector<uint8_t>>& thumbs, int tw, int th,
                const fs::path& file, const std::vector<std::string>& labels) {
  if (thumbs.empty()) return;
  const int count = int(thumbs.size());
  const int cols = int(std::ceil(std::sqrt(double(count))));
  const int rows = (count + cols - 1) / cols;
  constexpr int kGap = 4;
  const int W = cols * tw + (cols + 1) * kGap, H = rows * th + (rows + 1) * kGap;
  ImageBuf sheet(ImageSpec(W, H, 4, TypeDesc::UINT8));
  const float grey[4] = {0.18f, 0.18f, 0.19f, 1.0f};
  ImageBufAlgo::fill(sheet, grey);
  for (int i = 0; i < count; ++i) {
    ImageBuf thumb(ImageSpec(tw, th, 4, TypeDesc::UINT8),
                   const_cast<uint8_t*>(thumbs[size_t(i)].data()));
    // Composite over the sheet's grey where the frame is transparent.
    ImageBuf over;
    ImageBuf back(ImageSpec(tw, th, 4, TypeDesc::UINT8));
    ImageBufAlgo::fill(back, grey);
    ImageBuf premultiplied = ImageBufAlgo::premult(thumb);  // PNG alpha is straight
    if (!ImageBufAlgo::over(over, premultiplied, back)) over.copy(thumb);
    const int x = kGap + (i % cols) * (tw + kGap), y = kGap + (i / cols) * (th + kGap);
    if (!ImageBufAlgo::paste(sheet, x, y, 0, 0, over))
      throw Error("OpenImageIO: paste failed: " + sheet.geterror());
    if (size_t(i) < labels.size()) labelTile(sheet, x, y, tw, th, labels[size_t(i)]);
  }
  std::vector<uint8_t> px(size_t(W) * size_t(H) * 4);
  sheet.get_pixels(ROI(0, W, 0, H, 0, 1, 0, 4), TypeDesc::UINT8, px.data());
  ImageSpec spec(W, H, 4, TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  writeAtomic(file, "png", spec, TypeDesc::UINT8, px.data());
}

}  // namespace

void ContactSheet::add(const RenderResult& frame) {
  std::vector<uint8_t> rgba = frame.rgba;
  if (rgba.empty()) {
    rgba.resize(frame.rgba_linear.size());
    for (size_t i = 0; i < rgba.size(); ++i) {
      float v = std::clamp(frame.rgba_linear[i], 0.0f, 1.0f);
      if (i % 4 != 3) v = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
      rgba[i] = uint8_t(std::lround(v * 255.0f));
    }
  }
  if (thumbs_.empty()) {
    thumb_width_ = std::max(1, std::min(thumb_width_, frame.width));
    thumb_height_ =
        std::max(1, int(std::lround(double(frame.height) * thumb_width_ / frame.width)));
  }
  thumbs_.push_back(resizeRgba(rgba, frame.width, frame.height, thumb_width_, thumb_height_));
}

void ContactSheet::write(const fs::path& file, const std::vector<std::string>& labels) const {
  writeSheet(thumbs_, thumb_width_, thumb_height_, file, labels);
}

namespace {

/// A frame file as the renderer made it: 8-bit sRGB (PNG), or linear floats with straight alpha
/// (EXR, whose colours are premultiplied), so a sheet of files is the sheet of the frames.
RenderResult readFrameFile(const fs::path& f) {
  ImageBuf in(f.string());
  const bool linear = in.spec().format.is_floating_point();
  if (!in.read(0, 0, true, linear ? TypeDesc::FLOAT : TypeDesc::UINT8))
    throw InputError(f.string(), "cannot read frame: " + in.geterror());
  const ImageSpec& s = in.spec();
  const int last = s.nchannels - 1;
  const int alpha = s.alpha_channel >= 0 ? s.alpha_channel : (s.nchannels == 4 ? 3 : -1);
  ImageBuf rgba = ImageBufAlgo::channels(in, 4, {0, std::min(1, last), std::min(2, last), alpha},
                                         {0.0f, 0.0f, 0.0f, 1.0f});
  RenderResult r;
  r.width = s.width;
  r.height = s.height;
  const ROI all(0, s.width, 0, s.height, 0, 1, 0, 4);
  if (linear) {
    r.rgba_linear.resize(size_t(s.width) * size_t(s.height) * 4);
    ImageBufAlgo::unpremult(rgba).get_pixels(all, TypeDesc::FLOAT, r.rgba_linear.data());
  } else {
    r.rgba.resize(size_t(s.width) * size_t(s.height) * 4);
    rgba.get_pixels(all, TypeDesc::UINT8, r.rgba.data());
  }
  return r;
}

}  // namespace

void writeContactSheet(const std::vector<fs::path>& frames, const fs::path& file, int thumb_width,
                       const std::vector<std::string>& labels) {
  ContactSheet sheet(thumb_width);
  for (const fs::path& f : frames) sheet.add(readFrameFile(f));
  sheet.write(file, labels);
}

}  // namespace windworn
