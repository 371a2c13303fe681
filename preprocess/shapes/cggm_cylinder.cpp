// The CGGM cylinder: the plain capped cylinder (cylinder.h) whose side carries the letters "CGGM"
// in its material map (material 1 inside a letter, 0 elsewhere), 5x7 glyphs (font5x7.h) spanning
// half the circumference, centred on +z.
#include <memory>
#include <string>

#include "shapes/cylinder.h"
#include "shapes/font5x7.h"

namespace windworn::shapes {
namespace {

class CggmCylinder : public CylinderShape {
 public:
  using CylinderShape::CylinderShape;

  uint8_t material(int chart, int i, int j) const override {
    if (chart != 0) return 0;
    return letterAt(kTwoPi * (i + 0.5) / n_u_, 0.5 * h_ - (j + 0.5) * t_v_) ? 1 : 0;
  }
  nlohmann::json parameters() const override {
    nlohmann::json j = CylinderShape::parameters();
    j["text"] = kText;
    j["text_height"] = kTextHeight * h_;
    j["materials"] = {0, 1};
    return j;
  }

 protected:
  const char* name() const override { return "cggm-cylinder"; }

 private:
  static constexpr const char* kText = "CGGM";
  static constexpr double kTextHeight = 0.6;  // of the cylinder height
  static constexpr double kTextSpan = kPi;    // angle the text spans, centred on +z

  // True when side point (phi, y) is inside a letter of "CGGM" (5x7 glyphs, one blank column
  // between letters), read left to right by a viewer on +z with y up.
  bool letterAt(double phi, double y) const {
    constexpr int kLetters = 4;
    constexpr int kColumns = kLetters * (font5x7::kGlyphWidth + 1) - 1;
    const double left = 0.5 * kPi + 0.5 * kTextSpan;
    const double col = (left - phi) / kTextSpan * kColumns;
    const double row = (0.5 * kTextHeight * h_ - y) / (kTextHeight * h_) * font5x7::kGlyphHeight;
    if (col < 0 || col >= kColumns || row < 0 || row >= font5x7::kGlyphHeight) return false;
    const int c = int(col), letter = c / (font5x7::kGlyphWidth + 1);
    return font5x7::pixel(kText[letter], c % (font5x7::kGlyphWidth + 1), int(row));
  }
};

}  // namespace

std::unique_ptr<Shape> makeCggmCylinder(const ParametricOptions& o, const std::string& source) {
  return std::make_unique<CggmCylinder>(o, source);
}

}  // namespace windworn::shapes
