// Image metrics of renderer.h used by the tests and the benchmark: PSNR over RGB, mask IoU.
#include <cmath>
#include <limits>

#include "windworn/error.h"
#include "windworn/renderer.h"

namespace windworn {

double psnrRgb(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size() || a.empty()) throw Error("psnrRgb: images differ in size");
  double se = 0;
  size_t count = 0;
  for (size_t i = 0; i < a.size(); i += 4)
    for (size_t c = 0; c < 3; ++c) {
      const double d = double(a[i + c]) - double(b[i + c]);
      se += d * d;
      ++count;
    }
  if (se == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / (se / double(count)));
}

double maskIoU(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size()) throw Error("maskIoU: masks differ in size");
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const bool x = a[i] > 127, y = b[i] > 127;
    inter += (x && y);
    uni += (x || y);
  }
  return uni ? double(inter) / double(uni) : 1.0;
}

}  // namespace windworn
