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
    fill(s.height, n, 50.0f, 40.0f);
    fill(s.erosion, n, 0.01f, 0.0f);
    fill(s.filtered, n, 0.01f, 0.0f);
    fill(s.eroded_total, n, 0.01f, 0.01f);
    fill(s.deposited_total, n, 0.01f, 0.01f);
    s.mean_curvature.assign(n, 0.0f);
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

TEST(Kernels, ErosionHeightMatchesReference) {
  Fixture f;
  std::vector<float> ref(f.n);
  reference::erosionHeight(f.s.params, f.s.normal.data(), f.s.curvature.data(), f.s.material.data(),
                           f.s.flags.data(), ref.data());
  cl::Buffer p = paramsBuffer(f.s.params), nrm = upload(f.s.normal), k = upload(f.s.curvature),
             mat = upload(f.s.material), flags = upload(f.s.flags), out = upload(f.s.height);
  cl::Kernel kernel = context().kernel("erosion_height");
  kernel.setArg(0, p);
  kernel.setArg(1, nrm);
  kernel.setArg(2, k);
  kernel.setArg(3, mat);
  kernel.setArg(4, flags);
  kernel.setArg(5, out);
  run(kernel, cl::NDRange(f.n));
  expectClose(download<float>(out, f.n), ref, 1e-4, 1e-5, "erosion_height");
  // The fixture must exercise both branches and the backwind rule.
  int deposit = 0, erode = 0, backwind = 0;
  for (size_t i = 0; i < f.n; ++i) {
    if (!(f.s.flags[i] & WW_FLAG_VALID)) continue;
    ++(ref[i] < 0 ? deposit : erode);
    const float facing = f.s.params.wind[0] * f.s.normal[i] +
                         f.s.params.wind[1] * f.s.normal[f.n + i] +
                         f.s.params.wind[2] * f.s.normal[2 * f.n + i];
    backwind += facing < 0;
  }
  EXPECT_GT(deposit, 50);
  EXPECT_GT(erode, 50);
  EXPECT_GT(backwind, 100);
}

TEST(Kernels, WriteErosionMatchesReference) {
  Fixture f;
  std::vector<float> ref(f.n);
  reference::writeErosion(f.s.params, f.s.height.data(), f.s.flags.data(), ref.data());
  cl::Buffer p = paramsBuffer(f.s.params), h = upload(f.s.height), flags = upload(f.s.flags),
             out = upload(f.s.erosion);
  cl::Kernel kernel = context().kernel("write_erosion");
  kernel.setArg(0, p);
  kernel.setArg(1, h);
  kernel.setArg(2, flags);
  kernel.setArg(3, out);
  run(kernel, cl::NDRange(f.n));
  expectClose(download<float>(out, f.n), ref, 1e-9, 1e-6, "write_erosion");
}

TEST(Kernels, LowpassMatchesReference) {
  Fixture f;
  std::vector<float> ref(f.n);
  reference::lowpass(f.s.params, f.s.erosion.data(), f.s.flags.data(), ref.data());
  cl::Buffer p = paramsBuffer(f.s.params), e = upload(f.s.erosion), flags = upload(f.s.flags),
             out = upload(f.s.filtered);
  cl::Kernel kernel = context().kernel("lowpass");
  kernel.setArg(0, p);
  kernel.setArg(1, e);
  kernel.setArg(2, flags);
  kernel.setArg(3, out);
  run(kernel, cl::NDRange(size_t(f.w), size_t(f.h)));
  expectClose(download<float>(out, f.n), ref, 1e-8, 1e-5, "lowpass");
}

TEST(Kernels, AddErosionMatchesReference) {
  Fixture f;
  reference::State r = f.s;
  reference::addErosion(r.params, r.filtered.data(), r.d0.data(), r.flags.data(), r.offset.data(),
                        r.eroded_total.data(), r.deposited_total.data());
  cl::Buffer p = paramsBuffer(f.s.params), filt = upload(f.s.filtered), d0 = upload(f.s.d0),
             flags = upload(f.s.flags), off = upload(f.s.offset), er = upload(f.s.eroded_total),
             dep = upload(f.s.deposited_total);
  cl::Kernel kernel = context().kernel("add_erosion");
  kernel.setArg(0, p);
  kernel.setArg(1, filt);
  kernel.setArg(2, d0);
  kernel.setArg(3, flags);
  kernel.setArg(4, off);
  kernel.setArg(5, er);
  kernel.setArg(6, dep);
  run(kernel, cl::NDRange(f.n));
  expectClose(download<float>(off, f.n), r.offset, 1e-9, 1e-6, "offset");
  expectClose(download<float>(er, f.n), r.eroded_total, 1e-9, 1e-6, "eroded_total");
  expectClose(download<float>(dep, f.n), r.deposited_total, 1e-9, 1e-6, "deposited_total");
}

TEST(Kernels, UpdateNormalsAndCurvatureMatchReference) {
  Fixture f;
  reference::State r = f.s;
  reference::updateNormals(r.params, r.offset.data(), r.base_normal.data(),
                           r.surface_derivatives.data(), r.flags.data(), r.normal.data());
  reference::updateCurvature(r.params, r.offset.data(), r.base_normal.data(),
                             r.surface_derivatives.data(), r.normal.data(), r.flags.data(),
                             r.mean_curvature.data());
  cl::Buffer p = paramsBuffer(f.s.params), off = upload(f.s.offset), bn = upload(f.s.base_normal),
             sd = upload(f.s.surface_derivatives), flags = upload(f.s.flags),
             nrm = upload(f.s.normal), h = upload(f.s.mean_curvature);
  cl::Kernel normals = context().kernel("update_normals");
  normals.setArg(0, p);
  normals.setArg(1, off);
  normals.setArg(2, bn);
  normals.setArg(3, sd);
  normals.setArg(4, flags);
  normals.setArg(5, nrm);
  run(normals, cl::NDRange(size_t(f.w), size_t(f.h)));
  expectClose(download<float>(nrm, 3 * f.n), r.normal, 1e-5, 1e-4, "normal");
  cl::Kernel curvature = context().kernel("update_curvature");
  curvature.setArg(0, p);
  curvature.setArg(1, off);
  curvature.setArg(2, bn);
  curvature.setArg(3, sd);
  curvature.setArg(4, nrm);
  curvature.setArg(5, flags);
  curvature.setArg(6, h);
  run(curvature, cl::NDRange(size_t(f.w), size_t(f.h)));
  // Curvature divides by the first form and differences offsets: looser, still tight.
  expectClose(download<float>(h, f.n), r.mean_curvature, 1e-3, 2e-3, "mean_curvature");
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
  std::vector<float> h(f.n);
  for (float& x : h) x = 3.0f * u(rng) - 1.0f;
  std::vector<float> ref_v(vertices), ref_s(vertices), ref_k(f.n);
  reference::restrictToBase(offsets.data(), texels.data(), weights.data(), h.data(), vertices,
                            ref_v.data());
  reference::smoothBase(adj_offsets.data(), adj.data(), adj_weights.data(), ref_v.data(), vertices,
                        0.5f, ref_s.data());
  reference::prolongFromBase(f.s.params, tv.data(), tw.data(), ref_s.data(), f.s.flags.data(),
                             ref_k.data());

  cl::Buffer bo = upload(offsets), bt = upload(texels), bw = upload(weights), bh = upload(h),
             bv = upload(ref_v), bs = upload(ref_s), bao = upload(adj_offsets), ba = upload(adj),
             baw = upload(adj_weights), btv = upload(tv), btw = upload(tw),
             flags = upload(f.s.flags), bk = upload(f.s.curvature), p = paramsBuffer(f.s.params);
  cl::Kernel restrict_k = context().kernel("restrict_to_base");
  restrict_k.setArg(0, bo);
  restrict_k.setArg(1, bt);
  restrict_k.setArg(2, bw);
  restrict_k.setArg(3, bh);
  restrict_k.setArg(4, vertices);
  restrict_k.setArg(5, bv);
  run(restrict_k, cl::NDRange(vertices));
  expectClose(download<float>(bv, vertices), ref_v, 1e-6, 1e-5, "restrict_to_base");
  cl::Kernel smooth = context().kernel("smooth_base");
  smooth.setArg(0, bao);
  smooth.setArg(1, ba);
  smooth.setArg(2, baw);
  smooth.setArg(3, bv);
  smooth.setArg(4, vertices);
  smooth.setArg(5, 0.5f);
  smooth.setArg(6, bs);
  run(smooth, cl::NDRange(vertices));
  expectClose(download<float>(bs, vertices), ref_s, 1e-6, 1e-5, "smooth_base");
  cl::Kernel prolong = context().kernel("prolong_from_base");
  prolong.setArg(0, p);
  prolong.setArg(1, btv);
  prolong.setArg(2, btw);
  prolong.setArg(3, bs);
  prolong.setArg(4, flags);
  prolong.setArg(5, bk);
  run(prolong, cl::NDRange(f.n));
  expectClose(download<float>(bk, f.n), ref_k, 1e-6, 1e-5, "prolong_from_base");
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
