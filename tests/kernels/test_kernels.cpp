// Every kernel builds on the OpenCL device (PoCL in CI) and matches its scalar C++ reference on
// the same inputs within absolute + relative tolerances (CLBlast test/correctness style).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "windworn/kernel_sources.h"
#include "windworn/opencl_context.h"
#include "windworn/reference.h"

namespace windworn {
namespace {

OpenClContext& context() {
  static OpenClContext cl;
  return cl;
}

TEST(Kernels, EveryEmbeddedKernelBuilds) {
  for (const std::string& stage : kernelStageNames()) {
    SCOPED_TRACE(stage);
    try {
      cl::Program program = context().buildProgram(stage);
      cl::Kernel kernel(program, stage.c_str());  // the entry point is named after its file
    } catch (const std::exception& e) {
      FAIL() << e.what();  // carries the build log
    }
  }
}

TEST(Kernels, BuildFailureCarriesTheLog) {
  // A deliberately broken source must surface the compiler's message, not just an error code.
  cl::Program program(context().context(), std::string("__kernel void broken( { }"));
  EXPECT_THROW(program.build({context().device()}), cl::Error);
  const std::string log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(context().device());
  EXPECT_NE(log.find("error"), std::string::npos) << log;
}

/// A small synthetic atlas: valid interior, a 2-texel gutter ring fed by seams from random
/// valid texels, and empty corners; random but well-conditioned maps.
struct Fixture {
  int w = 37, h = 29;  // odd sizes catch row/column mix-ups
  size_t n = size_t(w) * size_t(h);
  reference::State s;

  Fixture() {
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    s.params.width = w;
    s.params.height = h;
    s.params.texel_count = int(n);
    s.params.material_count = 3;
    const float wind[3] = {-0.6f, 0.8f, 0.0f};  // about half the texels are backwind
    for (int k = 0; k < 3; ++k) s.params.wind[k] = wind[k];
    s.params.basic_wind = 3.95f;
    s.params.erosion_scale = 1e-3f;
    s.params.deposition_rate = 0.5f;
    s.params.inv_curvature_scale = 0.7f;
    s.params.max_displacement = 0.05f;
    s.params.smoothing = 0.8f;
    s.params.transition = 0.25f;
    s.params.weathering = 0.25f;
    s.params.wind_gain = 4.95f / 1.25f;
    s.params.wind_strength = 1.0f;
    for (int m = 0; m < 3; ++m) {
      const float y0 = 3.95f / (42.0f + 10.0f * float(m)), y2 = 4.95f / (100.0f + 5.0f * float(m));
      const float y1 = 0.5f * (y0 + y2);
      const float c = 2.0f * (y0 - 2.0f * y1 + y2);
      s.params.materials[m] = {{y0, y2 - y0 - c, c, 1.0f / y0}};
    }
    s.flags.assign(n, 0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool inner = x >= 2 && y >= 2 && x < w - 2 && y < h - 2;
        const bool corner = (x < 2 || x >= w - 2) && (y < 2 || y >= h - 2);
        s.flags[size_t(y) * w + x] = inner ? WW_FLAG_VALID : corner ? 0 : WW_FLAG_GUTTER;
      }
    std::vector<uint32_t> valid;
    for (size_t i = 0; i < n; ++i)
      if (s.flags[i] & WW_FLAG_VALID) valid.push_back(uint32_t(i));
    std::uniform_int_distribution<size_t> pick(0, valid.size() - 1);
    for (size_t i = 0; i < n; ++i) {
      if (!(s.flags[i] & WW_FLAG_GUTTER)) continue;
      SeamEntry e{};
      e.dst = uint32_t(i);
      float sum = 0;
      for (int k = 0; k < 4; ++k) {
        e.src[k] = valid[pick(rng)];
        e.weight[k] = 0.5f + 0.5f * u(rng);
        sum += e.weight[k];
      }
      for (float& wgt : e.weight) wgt /= sum;
      s.seams.push_back(e);
    }
    auto fill = [&](std::vector<float>& v, size_t count, float scale, float bias) {
      v.resize(count);
      for (float& x : v) x = bias + scale * u(rng);
    };
    fill(s.offset, n, 0.004f, 0.0f);
    fill(s.d0, n, 0.01f, 0.02f);
    fill(s.curvature, n, 1.0f, 0.0f);
    fill(s.height, 2 * n, 50.0f, 40.0f);
    for (size_t i = 0; i < n; ++i)  // both coefficients share the sign of C(kappa)
      s.height[n + i] = std::copysign(0.3f * std::abs(s.height[n + i]), s.height[i]);
    fill(s.exposure, n, 0.5f, 0.5f);
    fill(s.thickness, n, 0.02f, 0.03f);  // some texels thinner than twice their erosion
    for (size_t i = 0; i < n; i += 7) s.thickness[i] = kUnknownThickness;
    s.through.assign(n, 0.0f);
    for (size_t i = 0; i < n; i += 11) s.through[i] = 1.0f;
    fill(s.erosion, n, 0.01f, 0.0f);
    fill(s.filtered, n, 0.01f, 0.0f);
    fill(s.eroded_total, n, 0.01f, 0.01f);
    fill(s.deposited_total, n, 0.01f, 0.01f);
    s.mean_curvature.assign(n, 0.0f);
    s.area_ratio.assign(n, 0.0f);
    // Normals and base normals: unit vectors around +z.
    auto unit_field = [&](std::vector<float>& v) {
      v.resize(3 * n);
      for (size_t i = 0; i < n; ++i) {
        float a = 0.6f * u(rng), b = 0.6f * u(rng), c = 1.0f;
        const float len = std::sqrt(a * a + b * b + c * c);
        v[i] = a / len;
        v[n + i] = b / len;
        v[2 * n + i] = c / len;
      }
    };
    unit_field(s.normal);
    unit_field(s.base_normal);
    // Surface derivatives of a gently curved patch: S_u ~ x, S_v ~ y, small second terms.
    s.surface_derivatives.resize(15 * n);
    for (size_t i = 0; i < n; ++i) {
      const float base[15] = {0.01f,  0.0f, 0.001f, 0.0f,  0.012f, -0.001f, 0.0f,    0.0f,
                              -1e-4f, 0.0f, 0.0f,   1e-5f, 0.0f,   0.0f,    -1.2e-4f};
      for (int c = 0; c < 15; ++c)
        s.surface_derivatives[size_t(c) * n + i] = base[c] + (c < 6 ? 1e-3f : 1e-5f) * u(rng);
    }
    // Base positions: the patch the derivatives describe, spaced as its texels.
    s.base_position.resize(3 * n);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = size_t(y) * w + x;
        s.base_position[i] = 0.01f * float(x);
        s.base_position[n + i] = 0.012f * float(y);
        s.base_position[2 * n + i] = 0.004f * std::sin(0.3f * float(x + y));
      }
    s.material.resize(n);
    for (size_t i = 0; i < n; ++i) s.material[i] = uint8_t(i % 5);  // ids 3, 4 fall back to 2
  }
};

template <typename T>
cl::Buffer upload(const std::vector<T>& v) {
  return cl::Buffer(context().context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                    v.size() * sizeof(T), const_cast<T*>(v.data()));
}

template <typename T>
std::vector<T> download(const cl::Buffer& b, size_t count) {
  std::vector<T> v(count);
  context().queue().enqueueReadBuffer(b, CL_TRUE, 0, count * sizeof(T), v.data());
  return v;
}

cl::Buffer paramsBuffer(const WwSimParams& p) {
  return cl::Buffer(context().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof p,
                    const_cast<WwSimParams*>(&p));
}

void run(cl::Kernel& k, const cl::NDRange& global) {
  context().queue().enqueueNDRangeKernel(k, cl::NullRange, global);
  context().queue().finish();
}

/// |device - reference| <= abs_tol + rel_tol * |reference| for every element.
void expectClose(const std::vector<float>& device, const std::vector<float>& ref, double abs_tol,
                 double rel_tol, const char* what) {
  ASSERT_EQ(device.size(), ref.size());
  size_t bad = 0, first = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const double tol = abs_tol + rel_tol * std::abs(double(ref[i]));
    if (!(std::abs(double(device[i]) - double(ref[i])) <= tol) && bad++ == 0) first = i;
  }
  EXPECT_EQ(bad, 0u) << what << ": first mismatch at " << first << ": device " << device[first]
                     << " reference " << ref[first];
}

/// Sets the kernel's arguments in order.
template <typename... Args>
void setArgs(cl::Kernel& k, const Args&... args) {
  cl_uint index = 0;
  (k.setArg(index++, args), ...);
}

TEST(Kernels, ErosionHeightMatchesReference) {
  for (int model : {WW_MODEL_SEED, WW_MODEL_AEOLIAN}) {
    Fixture f;
    f.s.params.model = model;
    std::vector<float> ref(2 * f.n);
    reference::erosionHeight(f.s.params, f.s.curvature.data(), f.s.exposure.data(),
                             f.s.material.data(), f.s.flags.data(), ref.data());
    cl::Buffer p = paramsBuffer(f.s.params), k = upload(f.s.curvature), x = upload(f.s.exposure),
               mat = upload(f.s.material), flags = upload(f.s.flags), out = upload(f.s.height);
    cl::Kernel kernel = context().kernel("erosion_height");
    setArgs(kernel, p, k, x, mat, flags, out);
    run(kernel, cl::NDRange(f.n));
    expectClose(download<float>(out, 2 * f.n), ref, 1e-4, 1e-5, "erosion_height");
    // The fixture must exercise erosion, the blend band and deposition.
    int deposit = 0, blend = 0, erode = 0;
    for (size_t i = 0; i < f.n; ++i) {
      if (!(f.s.flags[i] & WW_FLAG_VALID)) continue;
      const float kappa = f.s.curvature[i];
      ++(kappa >= 0 ? erode : kappa > -f.s.params.transition ? blend : deposit);
    }
    EXPECT_GT(deposit, 50);
    EXPECT_GT(blend, 20);
    EXPECT_GT(erode, 50);
  }
}

TEST(Kernels, CurvatureResponseIsContinuousAcrossZero) {
  Fixture f;
  const WwMaterial& m = f.s.params.materials[0];
  const double t = f.s.params.transition;
  EXPECT_NEAR(reference::curvatureResponse(f.s.params, m, -1e-7), double(m.r[3]), 1e-4);
  EXPECT_NEAR(reference::curvatureResponse(f.s.params, m, -t + 1e-7),
              reference::curvatureResponse(f.s.params, m, -t - 1e-7), 1e-4);
  // Monotone: more convex never erodes less.
  double last = -1e30;
  for (int i = -100; i <= 100; ++i) {
    const double c = reference::curvatureResponse(f.s.params, m, i / 100.0);
    EXPECT_GE(c, last - 1e-9) << i;
    last = c;
  }
}

/// write_erosion's and update_curvature's global size: a work-item per WW_ROW_SPAN texels of a
/// row.
cl::NDRange rowSpanGrid(const Fixture& f) {
  return cl::NDRange(size_t((f.w + WW_ROW_SPAN - 1) / WW_ROW_SPAN), size_t(f.h));
}

TEST(Kernels, WriteErosionMatchesReference) {
  // The fixture's 37 columns give each row a span next to the west border (texel by texel),
  // three float8 spans, and a partial span at the east border.
  Fixture f;
  std::vector<float> ref(f.n);
  reference::writeErosion(f.s.params, f.s.height.data(), f.s.offset.data(), f.s.base_normal.data(),
                          f.s.surface_derivatives.data(), f.s.flags.data(), ref.data());
  cl::Buffer p = paramsBuffer(f.s.params), h = upload(f.s.height), off = upload(f.s.offset),
             nb = upload(f.s.base_normal), sd = upload(f.s.surface_derivatives),
             flags = upload(f.s.flags), out = upload(f.s.erosion);
  cl::Kernel kernel = context().kernel("write_erosion");
  setArgs(kernel, p, h, off, nb, sd, flags, out);
  run(kernel, rowSpanGrid(f));
  expectClose(download<float>(out, f.n), ref, 1e-7, 1e-4, "write_erosion");
}

/// write_erosion's output at the centre texel of a fixture whose maps the caller has set.
float writeErosionAtCentre(Fixture& f, const std::vector<float>& height) {
  cl::Buffer p = paramsBuffer(f.s.params), h = upload(height), off = upload(f.s.offset),
             nb = upload(f.s.base_normal), sd = upload(f.s.surface_derivatives),
             flags = upload(f.s.flags), out = upload(f.s.erosion);
  cl::Kernel kernel = context().kernel("write_erosion");
  setArgs(kernel, p, h, off, nb, sd, flags, out);
  run(kernel, rowSpanGrid(f));
  return download<float>(out, f.n)[size_t(f.h / 2) * f.w + size_t(f.w / 2)];
}

TEST(Kernels, WriteErosionOnAFlatSurfaceIsTheSpeedTimesTheTilt) {
  // A flat rest surface tilted against N_B by slope s per texel, no offset: the motion along
  // the normal changes d by V * sqrt(1 + s^2 / h^2) (h: texel spacing), and the wind facing the
  // tilted surface is W . (N_B + grad d).
  Fixture f;
  const float slope = 0.004f, spacing = 0.01f;
  for (size_t i = 0; i < f.n; ++i) {
    f.s.base_normal[i] = 0.0f;
    f.s.base_normal[f.n + i] = 0.0f;
    f.s.base_normal[2 * f.n + i] = 1.0f;
    f.s.offset[i] = 0.0f;
    const float sd[6] = {spacing, 0.0f, -slope, 0.0f, spacing, 0.0f};
    for (int c = 0; c < 6; ++c) f.s.surface_derivatives[size_t(c) * f.n + i] = sd[c];
  }
  for (float wind_x : {1.0f, -1.0f}) {
    f.s.params.wind[0] = wind_x;
    f.s.params.wind[1] = 0.0f;
    f.s.params.wind[2] = 0.0f;
    std::vector<float> height(2 * f.n);
    for (size_t i = 0; i < f.n; ++i) {
      height[i] = 10.0f;
      height[f.n + i] = 2.0f;
    }
    const double g = std::sqrt(1.0 + double(slope * slope) / (spacing * spacing));
    // d = d0 grows along +u (S_u has -slope along N_B): the surface faces +x.
    const double facing = std::max(0.0, double(wind_x) * slope / spacing);
    const double expected = 1e-3 * (10.0 * g + 2.0 * facing);
    EXPECT_NEAR(writeErosionAtCentre(f, height), expected, 1e-6 * expected) << wind_x;
  }
}

/// Isotropic erosion only (h0 = 10 soil units, no wind term).
std::vector<float> isotropicHeight(const Fixture& f) {
  std::vector<float> height(2 * f.n, 0.0f);
  std::fill(height.begin(), height.begin() + ptrdiff_t(f.n), 10.0f);
  return height;
}

TEST(Kernels, WriteErosionFollowsTheFrameOfTheCurrentSurface) {
  // A cylinder of radius 1 as the base (N_B turning by k per texel along u), the rest surface on
  // it (d0 = 0) and an offset ramp e = c + s u: the surface at depth c is a cylinder of radius
  // 1 - c, whose tangent along u is (1 - c) times the base's, so the ramp is steeper there:
  // g = sqrt(1 + s^2 / ((1 - c) k)^2). Deeper than WW_FRAME_SHRINK_MAX of the radius the frame
  // stops shrinking (the focal depth's singular metric), at g = sqrt(1 + s^2 / ((1 - cap) k)^2).
  const double k = 0.01, s = 0.005;
  for (double c : {0.0, 0.05, 0.3}) {
    Fixture f;
    const int xc = f.w / 2;
    for (int y = 0; y < f.h; ++y)
      for (int x = 0; x < f.w; ++x) {
        const size_t i = size_t(y) * f.w + size_t(x);
        const double theta = k * (x - xc);
        const double nb[3] = {std::sin(theta), 0.0, std::cos(theta)};
        const double su[3] = {k * std::cos(theta), 0.0, -k * std::sin(theta)};
        for (int a = 0; a < 3; ++a) {
          f.s.base_normal[size_t(a) * f.n + i] = float(nb[a]);
          f.s.surface_derivatives[size_t(a) * f.n + i] = float(su[a]);
          f.s.surface_derivatives[size_t(3 + a) * f.n + i] = a == 1 ? float(k) : 0.0f;
        }
        f.s.offset[i] = float(c + s * (x - xc));
      }
    // The depths straddle the cap: 0.05 is followed exactly, 0.3 is capped. The central
    // difference of N_B has length sin k.
    static_assert(WW_FRAME_SHRINK_MAX >= 0.05f && WW_FRAME_SHRINK_MAX < 0.3f);
    const double shrink = std::min(c * std::sin(k) / k, double(WW_FRAME_SHRINK_MAX));
    const double g = std::sqrt(1.0 + s * s / ((1.0 - shrink) * k * (1.0 - shrink) * k));
    const double expected = double(f.s.params.erosion_scale) * 10.0 * g;
    EXPECT_NEAR(writeErosionAtCentre(f, isotropicHeight(f)), expected, 2e-5 * expected) << c;
  }
}

TEST(Kernels, WriteErosionOpensTheMetricOfShearedTexels) {
  // A flat base whose texel axes are 5 degrees apart (a strongly sheared chart) and slopes of
  // opposite sign along them: the gradient they imply across the axes is ill-conditioned
  // (sin^2 = 0.0076: q = 4.0 / 0.0076 (s/h)^2). The kernel takes the metric of axes opened to
  // asin(sqrt(WW_MIN_AXIS_SIN2)), so the speed stays within that bound.
  Fixture f;
  const double h = 0.01, s = 0.002, alpha = 5.0 * 3.14159265358979 / 180.0;
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x) {
      const size_t i = size_t(y) * f.w + size_t(x);
      const double sd[6] = {h, 0.0, 0.0, h * std::cos(alpha), h * std::sin(alpha), 0.0};
      for (int a = 0; a < 3; ++a) f.s.base_normal[size_t(a) * f.n + i] = a == 2 ? 1.0f : 0.0f;
      for (int c = 0; c < 6; ++c) f.s.surface_derivatives[size_t(c) * f.n + i] = float(sd[c]);
      f.s.offset[i] = float(s * (x - f.w / 2) - s * (y - f.h / 2));
    }
  const double sin2 = double(WW_MIN_AXIS_SIN2), cos_open = std::sqrt(1.0 - sin2);
  // p = (s, -s) over G = h^2 [[1, cos], [cos, 1]]: p^T G^-1 p = 2 (1 + cos) s^2 / (h^2 sin^2).
  const double q_open = 2.0 * (1.0 + cos_open) * s * s / (h * h * sin2);
  const double q_sheared =
      2.0 * (1.0 + std::cos(alpha)) * s * s / (h * h * std::sin(alpha) * std::sin(alpha));
  const double expected = double(f.s.params.erosion_scale) * 10.0 * std::sqrt(1.0 + q_open);
  const float e = writeErosionAtCentre(f, isotropicHeight(f));
  EXPECT_NEAR(e, expected, 1e-4 * expected);
  EXPECT_LT(e, 0.4 * double(f.s.params.erosion_scale) * 10.0 * std::sqrt(1.0 + q_sheared));
}

TEST(Kernels, MotionAlongTheNormalIsMonotone) {
  // A monotone scheme: raising any offset of the stencil never lowers the updated offset
  // e_i + E_i, for erosion and deposition, with and without wind, on rough random offsets,
  // when the sub-step's speed respects the bound (CFL 0.8 over both axes). Central differences
  // fail this. Exactly so where the texel axes are orthogonal on the base (flat base normals);
  // where they are oblique (a tilting base) the metric's cross term breaks it in a few
  // percent of the cases, by a fraction of the raise (printed).
  for (bool oblique : {false, true}) {
    Fixture f;
    // Base normals: constant, or tilting smoothly across the patch (a curved base).
    for (int y = 0; y < f.h; ++y)
      for (int x = 0; x < f.w; ++x) {
        const size_t i = size_t(y) * f.w + x;
        const float a = oblique ? 0.3f * std::sin(0.2f * float(x)) : 0.0f;
        const float b = oblique ? 0.3f * std::cos(0.15f * float(y)) : 0.0f;
        const float len = std::sqrt(a * a + b * b + 1.0f);
        f.s.base_normal[i] = a / len;
        f.s.base_normal[f.n + i] = b / len;
        f.s.base_normal[2 * f.n + i] = 1.0f / len;
      }
    for (size_t i = 0; i < f.n; ++i) {
      const float sd[6] = {0.01f, 0.0f, 0.0f, 0.0f, 0.01f, 0.0f};
      for (int c = 0; c < 6; ++c) f.s.surface_derivatives[size_t(c) * f.n + i] = sd[c];
    }
    const double speed_bound = 0.8 * 0.01 / 2.0;  // per sub-step, model units
    for (float sign : {1.0f, -1.0f})
      for (float wind_part : {0.0f, 1.0f}) {
        std::vector<float> height(2 * f.n);
        for (size_t i = 0; i < f.n; ++i) {
          height[i] = sign * 0.3f;
          height[f.n + i] = sign * wind_part * 0.5f;
        }
        f.s.params.erosion_scale = float(speed_bound / 0.8);  // (0.3 + 0.5) * scale = bound
        auto next = [&](const std::vector<float>& offset, size_t i) {
          std::vector<float> e(f.n);
          reference::writeErosion(f.s.params, height.data(), offset.data(), f.s.base_normal.data(),
                                  f.s.surface_derivatives.data(), f.s.flags.data(), e.data());
          return double(offset[i]) + e[i];
        };
        size_t checked = 0, violations = 0;
        double worst = 0;
        for (int y = 4; y < f.h - 4; y += 3)
          for (int x = 4; x < f.w - 4; x += 3) {
            const size_t i = size_t(y) * f.w + x;
            const double before = next(f.s.offset, i);
            for (ptrdiff_t d :
                 {ptrdiff_t(0), ptrdiff_t(-1), ptrdiff_t(1), -ptrdiff_t(f.w), ptrdiff_t(f.w)}) {
              std::vector<float> raised = f.s.offset;
              raised[size_t(ptrdiff_t(i) + d)] += 1e-4f;
              const double drop = before - next(raised, i);
              if (!oblique) EXPECT_LE(drop, 1e-9) << i << " " << d << " " << sign;
              violations += drop > 1e-9;
              worst = std::max(worst, drop / 1e-4);
              ++checked;
            }
          }
        EXPECT_GT(checked, 100u);
        if (oblique) {
          std::printf(
              "oblique axes (sign %+.0f, wind %.0f): %zu of %zu checks lower the update, "
              "by at most %.2f of the raise\n",
              sign, wind_part, violations, checked, worst);
          EXPECT_LE(violations, checked / 50);
          EXPECT_LT(worst, 0.5);
        }
      }
  }
}

TEST(Kernels, AddErosionMatchesReference) {
  Fixture f;
  reference::State r = f.s;
  reference::addErosion(r.params, r.filtered.data(), r.d0.data(), r.thickness.data(),
                        r.flags.data(), r.offset.data(), r.eroded_total.data(),
                        r.deposited_total.data(), r.through.data());
  cl::Buffer p = paramsBuffer(f.s.params), filt = upload(f.s.filtered), d0 = upload(f.s.d0),
             th = upload(f.s.thickness), flags = upload(f.s.flags), off = upload(f.s.offset),
             er = upload(f.s.eroded_total), dep = upload(f.s.deposited_total),
             through = upload(f.s.through);
  cl::Kernel kernel = context().kernel("add_erosion");
  setArgs(kernel, p, filt, d0, th, flags, off, er, dep, through);
  run(kernel, cl::NDRange(f.n));
  expectClose(download<float>(off, f.n), r.offset, 1e-9, 1e-6, "offset");
  expectClose(download<float>(er, f.n), r.eroded_total, 1e-9, 1e-6, "eroded_total");
  expectClose(download<float>(dep, f.n), r.deposited_total, 1e-9, 1e-6, "deposited_total");
  expectClose(download<float>(through, f.n), r.through, 0, 0, "through");
  // Texels already through stay; thin ones stop at half their thickness and are marked.
  size_t newly = 0;
  for (size_t i = 0; i < f.n; ++i) {
    if (!(f.s.flags[i] & WW_FLAG_VALID)) continue;
    if (f.s.through[i] != 0.0f) {
      EXPECT_EQ(r.offset[i], f.s.offset[i]);
    } else if (r.through[i] != 0.0f) {
      EXPECT_EQ(r.offset[i], 0.5f * f.s.thickness[i]);
      ++newly;
    }
    EXPECT_LE(r.offset[i], std::max(f.s.offset[i], 0.5f * f.s.thickness[i]));
  }
  EXPECT_GT(newly, 0u);
}

TEST(Kernels, ShelterMatchesReference) {
  Fixture f;
  WwSimParams& p = f.s.params;
  p.model = WW_MODEL_AEOLIAN;
  const float wind[3] = {0.6f, 0.0f, 0.8f};
  for (int k = 0; k < 3; ++k) p.wind[k] = wind[k];
  // Wind frame t1 = y, t2 = W x t1; pixels of two texels.
  const float t1[3] = {0, 1, 0}, t2[3] = {-0.8f, 0.0f, 0.6f};
  for (int k = 0; k < 3; ++k) {
    p.shelter_u[k] = t1[k];
    p.shelter_v[k] = t2[k];
  }
  p.shelter_u[3] = 0.05f;
  p.shelter_v[3] = 0.4f;
  p.shelter_inv_pixel = 1.0f / 0.02f;
  p.shelter_depth_offset = 1.0f;
  p.shelter_distance = 0.01f;
  p.shelter_size = 48;
  std::vector<float> ref(f.n);
  reference::shelter(p, f.s.base_position.data(), f.s.base_normal.data(), f.s.d0.data(),
                     f.s.offset.data(), f.s.normal.data(), f.s.flags.data(), ref.data());
  const cl_int pixels = p.shelter_size * p.shelter_size;
  cl::Buffer pb = paramsBuffer(p), bp = upload(f.s.base_position), nb = upload(f.s.base_normal),
             d0 = upload(f.s.d0), off = upload(f.s.offset), nrm = upload(f.s.normal),
             flags = upload(f.s.flags), out = upload(f.s.exposure);
  cl::Buffer depth(context().context(), CL_MEM_READ_WRITE, size_t(pixels) * sizeof(cl_uint));
  cl::Kernel clear = context().kernel("shelter_clear"), splat = context().kernel("shelter_splat"),
             exposure = context().kernel("shelter_exposure");
  setArgs(clear, depth, pixels);
  run(clear, cl::NDRange(size_t(pixels)));
  setArgs(splat, pb, bp, nb, d0, off, flags, depth);
  run(splat, cl::NDRange(f.n));
  setArgs(exposure, pb, bp, nb, d0, off, nrm, flags, depth, out);
  run(exposure, cl::NDRange(f.n));
  expectClose(download<float>(out, f.n), ref, 1e-4, 1e-3, "shelter_exposure");
  size_t sheltered = 0, open = 0;
  for (size_t i = 0; i < f.n; ++i) {
    if (!(f.s.flags[i] & WW_FLAG_VALID)) continue;
    sheltered += ref[i] < 0.5f;
    open += ref[i] > 0.99f;
  }
  EXPECT_GT(sheltered, 20u);  // the wavy patch shelters its own troughs
  EXPECT_GT(open, 20u);
}

TEST(Kernels, UpdateNormalsAndCurvatureMatchReference) {
  Fixture f;
  reference::State r = f.s;
  reference::updateNormals(r.params, r.offset.data(), r.base_normal.data(),
                           r.surface_derivatives.data(), r.flags.data(), r.normal.data());
  reference::updateCurvature(r.params, r.offset.data(), r.base_normal.data(),
                             r.surface_derivatives.data(), r.normal.data(), r.flags.data(),
                             r.mean_curvature.data(), r.area_ratio.data());
  cl::Buffer p = paramsBuffer(f.s.params), off = upload(f.s.offset), bn = upload(f.s.base_normal),
             sd = upload(f.s.surface_derivatives), flags = upload(f.s.flags),
             nrm = upload(f.s.normal), h = upload(f.s.mean_curvature),
             area = upload(f.s.area_ratio);
  cl::Kernel normals = context().kernel("update_normals");
  setArgs(normals, p, off, bn, sd, flags, nrm);
  run(normals, cl::NDRange(size_t(f.w), size_t(f.h)));
  expectClose(download<float>(nrm, 3 * f.n), r.normal, 1e-5, 1e-4, "normal");
  cl::Kernel curvature = context().kernel("update_curvature");
  setArgs(curvature, p, off, bn, sd, nrm, flags, h, area);
  run(curvature, rowSpanGrid(f));
  // Curvature divides by the first form and differences offsets: looser, still tight.
  expectClose(download<float>(h, f.n), r.mean_curvature, 1e-3, 2e-3, "mean_curvature");
  expectClose(download<float>(area, f.n), r.area_ratio, 1e-5, 1e-4, "area_ratio");
}

TEST(Kernels, BaseScaleCurvatureMatchesReference) {
  // A random "mesh": each vertex touches random texels; a ring adjacency; random barycentrics.
  Fixture f;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const uint32_t vertices = 97;
  std::vector<uint32_t> offsets = {0}, texels, adj_offsets = {0}, adj;
  std::vector<float> weights, adj_weights;
  for (uint32_t v = 0; v < vertices; ++v) {
    for (int k = 0; k < 11; ++k) {
      texels.push_back(uint32_t(rng() % f.n));
      weights.push_back(u(rng));
    }
    offsets.push_back(uint32_t(texels.size()));
    for (uint32_t d : {1u, 2u, vertices - 1}) {
      adj.push_back((v + d) % vertices);
      adj_weights.push_back(0.5f + u(rng));
    }
    adj_offsets.push_back(uint32_t(adj.size()));
  }
  std::vector<uint32_t> tv(3 * f.n);
  std::vector<float> tw(3 * f.n);
  for (size_t i = 0; i < f.n; ++i) {
    float a = u(rng), b = u(rng) * (1 - a);
    const float w3[3] = {a, b, 1 - a - b};
    for (int k = 0; k < 3; ++k) {
      tv[3 * i + k] = uint32_t(rng() % vertices);
      tw[3 * i + k] = w3[k];
    }
  }
  std::vector<float> h(f.n), area(f.n);
  for (float& x : h) x = 3.0f * u(rng) - 1.0f;
  for (float& x : area) x = 0.5f + u(rng);
  std::vector<float> ref_v(vertices), ref_s(vertices), ref_k(f.n);
  reference::restrictToBase(offsets.data(), texels.data(), weights.data(), h.data(), area.data(),
                            vertices, ref_v.data());
  reference::smoothBase(adj_offsets.data(), adj.data(), adj_weights.data(), ref_v.data(), vertices,
                        0.5f, ref_s.data());
  reference::prolongFromBase(f.s.params, tv.data(), tw.data(), ref_s.data(), f.s.flags.data(),
                             ref_k.data());

  cl::Buffer bo = upload(offsets), bt = upload(texels), bw = upload(weights), bh = upload(h),
             barea = upload(area), bv = upload(ref_v), bs = upload(ref_s),
             bao = upload(adj_offsets), ba = upload(adj), baw = upload(adj_weights),
             btv = upload(tv), btw = upload(tw), flags = upload(f.s.flags),
             bk = upload(f.s.curvature), p = paramsBuffer(f.s.params);
  cl::Kernel restrict_k = context().kernel("restrict_to_base");
  setArgs(restrict_k, bo, bt, bw, bh, barea, vertices, bv);
  run(restrict_k, cl::NDRange(vertices));
  expectClose(download<float>(bv, vertices), ref_v, 1e-6, 1e-5, "restrict_to_base");
  cl::Kernel smooth = context().kernel("smooth_base");
  setArgs(smooth, bao, ba, baw, bv, vertices, 0.5f, bs);
  run(smooth, cl::NDRange(vertices));
  expectClose(download<float>(bs, vertices), ref_s, 1e-6, 1e-5, "smooth_base");
  cl::Kernel prolong = context().kernel("prolong_from_base");
  setArgs(prolong, p, btv, btw, bs, flags, bk);
  run(prolong, cl::NDRange(f.n));
  expectClose(download<float>(bk, f.n), ref_k, 1e-6, 1e-5, "prolong_from_base");
}

TEST(Kernels, RestrictionAveragesTheCurvatureIntegral) {
  // restrict_to_base averages H dA of the current surface over the rest area: a cell that shrank
  // (area ratio a) adds H a. Vertex 0: a patch whose cells halved in area while their curvature
  // doubled (an offset cylinder: the turning is unchanged) reads as the unshrunk patch. Vertex 1:
  // five collapsed cells with the clamp-sized |H| of a fold add their bounded turning, not their H.
  std::vector<uint32_t> offsets = {0, 100, 200}, texels(200);
  std::vector<float> weights(200, 0.01f), h(200), ratio(200);
  for (uint32_t k = 0; k < 200; ++k) texels[k] = k;
  for (int k = 0; k < 100; ++k) {
    h[size_t(k)] = k < 50 ? 2.0f * 3.0f : 3.0f;
    ratio[size_t(k)] = k < 50 ? 0.5f : 1.0f;
  }
  for (int k = 100; k < 200; ++k) {
    const bool collapsed = k >= 195;
    h[size_t(k)] = collapsed ? (k % 2 ? 5000.0f : -5000.0f) : 2.0f;
    ratio[size_t(k)] = collapsed ? 1e-4f : 1.0f;
  }
  std::vector<float> ref(2);
  reference::restrictToBase(offsets.data(), texels.data(), weights.data(), h.data(), ratio.data(),
                            2, ref.data());
  cl::Buffer bo = upload(offsets), bt = upload(texels), bw = upload(weights), bh = upload(h),
             br = upload(ratio), bv = upload(ref);
  cl::Kernel k = context().kernel("restrict_to_base");
  setArgs(k, bo, bt, bw, bh, br, cl_uint(2), bv);
  run(k, cl::NDRange(2));
  const std::vector<float> got = download<float>(bv, 2);
  EXPECT_NEAR(got[0], 3.0f, 1e-5f);
  // 95 cells of H = 2, and the collapsed five's H a = +0.5, -0.5, +0.5, -0.5, +0.5.
  EXPECT_NEAR(got[1], (95 * 2.0f + 0.5f) / 100.0f, 1e-5f);
  EXPECT_NEAR(ref[0], got[0], 1e-6f);
  EXPECT_NEAR(ref[1], got[1], 1e-6f);
}

TEST(Kernels, RefreshGuttersMatchesReference) {
  Fixture f;
  std::vector<float> map = f.s.base_normal;  // three planes
  std::vector<float> ref = map;
  reference::refreshGutters(f.s.seams.data(), f.s.seams.size(), f.n, 3, ref.data());
  cl::Buffer seams = upload(f.s.seams), m = upload(map);
  cl::Kernel kernel = context().kernel("refresh_gutters");
  kernel.setArg(0, seams);
  kernel.setArg(1, cl_uint(f.s.seams.size()));
  kernel.setArg(2, cl_uint(f.n));
  kernel.setArg(3, cl_uint(3));
  kernel.setArg(4, m);
  run(kernel, cl::NDRange(f.s.seams.size()));
  expectClose(download<float>(m, 3 * f.n), ref, 1e-7, 1e-6, "refresh_gutters");
  // Gutter texels changed, valid texels did not.
  size_t changed = 0;
  for (const SeamEntry& e : f.s.seams) changed += ref[e.dst] != map[e.dst];
  EXPECT_GT(changed, f.s.seams.size() / 2);
}

TEST(Kernels, TriadComputesBPlusSC) {
  const size_t n = 1000;
  std::vector<float> a(n, 0.0f), b(n), c(n);
  for (size_t i = 0; i < n; ++i) {
    b[i] = float(i);
    c[i] = 0.5f * float(i);
  }
  cl::Buffer ba = upload(a), bb = upload(b), bc = upload(c);
  cl::Kernel kernel = context().kernel("triad");
  kernel.setArg(0, ba);
  kernel.setArg(1, bb);
  kernel.setArg(2, bc);
  kernel.setArg(3, 2.0f);
  run(kernel, cl::NDRange(n));
  const std::vector<float> out = download<float>(ba, n);
  for (size_t i = 0; i < n; ++i) ASSERT_FLOAT_EQ(out[i], 2.0f * float(i));
}

}  // namespace
}  // namespace windworn
