// The renderer: GL resources for a model (base mesh with per-triangle frames and adjacency, the
// per-texel height field, texel-density index buffer), the per-texel normals and albedo derived
// from the displacement, the relief / mesh / marker passes, read-back, supersample filter and
// background composite. See renderer.h for the method and shaders/relief_common.glsl for the
// march.
//
// Performance notes (llvmpipe, the target): a fragment shader runs as SIMD lanes under masks, so
// both sides of every branch execute and only loops are skipped; a march iteration costs several
// texture fetches, and storage buffers are loaded lane by lane. Hence compile-time feature
// switches, compact 64-byte triangle records in texel buffers, a per-triangle depth interval that
// skips the empty part of the shell layer and a slope bound for safe steps, faces extrapolated
// across edges inside a chart, per-texel albedo and normal textures computed once per
// displacement, and the march run per pixel in a screen pass over the tiles the shell covers
// (base triangles cover ~10 pixels, so a per-triangle fragment pass runs half-empty lanes).
#include "windworn/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <map>
#include <numbers>
#include <thread>

#include <fmt/format.h>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "gl_api.h"
#include "shader_sources.h"
#include "windworn/error.h"

namespace windworn {

namespace {

using render_detail::shaderSource;

/// std430 layout of one base triangle (relief_common.glsl's struct Tri).
struct TriangleRecord {
  float bary1[4];    // barycentric 1 of the projection of X: dot(xyz, X) + w
  float bary2[4];    // barycentric 2 (the face normal is cross(bary1.xyz, bary2.xyz))
  float uv[4];       // face plane offset, uv0, unused
  uint32_t misc[4];  // uv1 - uv0, uv2 - uv0 (packHalf2x16), 3 x 20-bit neighbours (0xfffff:
                     //   none) with bits 60..62 of the word pair: seam edge
};
static_assert(sizeof(TriangleRecord) == 64);

/// GLSL packHalf2x16 (x in the low half).
uint32_t packHalf2x16(float x, float y) {
  auto half = [](float f) -> uint32_t {
    uint32_t b;
    std::memcpy(&b, &f, 4);
    const uint32_t sign = (b >> 16) & 0x8000u;
    const int exp = int((b >> 23) & 0xff) - 127 + 15;
    uint32_t mant = b & 0x7fffffu;
    if (exp <= 0) {  // subnormal half (or zero)
      if (exp < -10) return sign;
      mant |= 0x800000u;
      const int shift = 14 - exp;
      uint32_t h = mant >> shift;
      if ((mant >> (shift - 1)) & 1u) ++h;  // round half up
      return sign | h;
    }
    if (exp >= 31) return sign | 0x7c00u;  // overflow: inf
    uint32_t h = sign | (uint32_t(exp) << 10) | (mant >> 13);
    if (mant & 0x1000u) ++h;  // round half up (may carry into the exponent, which is right)
    return h;
  };
  return half(x) | (half(y) << 16);
}

constexpr uint32_t kNoNeighbour = 0xfffff;
constexpr size_t kMaxReliefTriangles = kNoNeighbour;  // 20-bit indices

/// Height of texels without data: no surface (infinitely deep below the shell).
constexpr float kNoSurface = -1e10f;

/// How far a face may be extrapolated across its edges inside a chart before the march moves on
/// to the neighbour (saves crossings, which cost a triangle record each). The error is the
/// height gap between the face plane and the neighbouring faces (the edge bends correct its
/// first-order part over the first ring, see setModel): the overhang keeps it below
/// kOverhangError * bbox diagonal (a quarter pixel at the default view), is at most
/// kMaxOverhang triangles, and ends half a triangle short of the nearest uv seam.
constexpr double kOverhangError = 3e-4;
constexpr double kMaxOverhang = 4.0;

/// The march's safe step divides the height above the surface by the rate at which the gap can
/// close; the surface's slope comes from texel differences, which bilinear filtering exceeds
/// along diagonals by up to sqrt(2): margin 1.5.
constexpr float kSlopeMargin = 1.5f;

float srgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

/// Material palette (sRGB): 0 soft sandstone, 1 hard grey rock, then other stones.
constexpr float kPaletteSrgb[16][3] = {
    {0.80f, 0.63f, 0.45f}, {0.47f, 0.47f, 0.50f}, {0.70f, 0.45f, 0.33f}, {0.62f, 0.60f, 0.52f},
    {0.85f, 0.78f, 0.62f}, {0.40f, 0.34f, 0.30f}, {0.72f, 0.52f, 0.40f}, {0.55f, 0.58f, 0.60f},
    {0.80f, 0.63f, 0.45f}, {0.47f, 0.47f, 0.50f}, {0.70f, 0.45f, 0.33f}, {0.62f, 0.60f, 0.52f},
    {0.85f, 0.78f, 0.62f}, {0.40f, 0.34f, 0.30f}, {0.72f, 0.52f, 0.40f}, {0.55f, 0.58f, 0.60f}};

/// Unit icosphere (3 subdivisions: 642 vertices, 1280 triangles).
void icosphere(std::vector<float>& positions, std::vector<uint32_t>& indices) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  std::vector<glm::vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                              {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                              {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p = glm::normalize(p);
  std::vector<uint32_t> f = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                             4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                             6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (int level = 0; level < 3; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(glm::normalize(v[a] + v[b]));
      const uint32_t id = uint32_t(v.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<uint32_t> g;
    for (size_t k = 0; k < f.size(); k += 3) {
      const uint32_t a = f[k], b = f[k + 1], c = f[k + 2];
      const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      g.insert(g.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    f = std::move(g);
  }
  positions.clear();
  for (const auto& p : v) positions.insert(positions.end(), {p.x, p.y, p.z});
  indices = std::move(f);
}

}  // namespace

/// WINDWORN_RENDER_PROFILE=1: milliseconds per phase on stderr, each reading after glFinish,
/// measured from the previous reading of the same timer.
class PhaseTimer {
 public:
  explicit PhaseTimer(const char* prefix) : prefix_(prefix) {}
  void operator()(const gl::Api& gl, const char* what) {
    static const bool enabled = std::getenv("WINDWORN_RENDER_PROFILE") != nullptr;
    if (!enabled) return;
    gl.Finish();
    const auto now = std::chrono::steady_clock::now();
    std::fprintf(stderr, "%s%s %.1f ms\n", prefix_, what,
                 std::chrono::duration<double, std::milli>(now - last_).count());
    last_ = now;
  }

 private:
  const char* prefix_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

/// A position-only indexed triangle mesh on the GPU (attribute 0: vec3).
struct IndexedMesh {
  gl::Object vbo, ibo, vao;
  GLsizei index_count = 0;
};

IndexedMesh uploadIndexedMesh(const gl::Api& gl, const std::vector<float>& positions,
                              const std::vector<uint32_t>& indices) {
  IndexedMesh m;
  m.vbo = gl::createBuffer(gl);
  gl.NamedBufferStorage(m.vbo.id(), GLsizeiptr(positions.size() * sizeof(float)), positions.data(),
                        0);
  m.ibo = gl::createBuffer(gl);
  gl.NamedBufferStorage(m.ibo.id(), GLsizeiptr(indices.size() * sizeof(uint32_t)), indices.data(),
                        0);
  m.vao = gl::createVertexArray(gl);
  gl.VertexArrayVertexBuffer(m.vao.id(), 0, m.vbo.id(), 0, 3 * sizeof(float));
  gl.VertexArrayElementBuffer(m.vao.id(), m.ibo.id());
  gl.EnableVertexArrayAttrib(m.vao.id(), 0);
  gl.VertexArrayAttribFormat(m.vao.id(), 0, 3, GL_FLOAT, GL_FALSE, 0);
  gl.VertexArrayAttribBinding(m.vao.id(), 0, 0);
  m.index_count = GLsizei(indices.size());
  return m;
}

struct Renderer::Impl {
  RenderOptions options;
  std::unique_ptr<GlContext> context;
  gl::Api gl;

  std::map<std::string, gl::Object> programs;  // "name|defines" -> program
  gl::Object vao_empty;

  // Model.
  bool has_model = false;
  int aw = 0, ah = 0;
  std::array<double, 3> bmin{}, bmax{};
  double diagonal = 1.0;
  std::vector<uint8_t> has_data;
  std::vector<uint8_t> valid_mask;  // the model's valid texels
  std::vector<float> d0_map;        // the model's d0
  // Which neighbouring texels belong to the same continuous surface: bit 0 +x, 1 -x, 2 +y,
  // 3 -y. Texels with data can be atlas neighbours across a chart's tile border (gutter next to
  // another chart's gutter); those are not linked, by a jump in B against the local spacing.
  std::vector<uint8_t> links;
  std::vector<uint8_t> tile_border;  // a neighbour has data but is not linked (another chart)
  // Relief height field: each texel with data belongs to one base triangle (the one whose uv
  // triangle covers it, gutters: the nearest); its height above that face's plane is
  // H = sag - d * cosb with sag = (B - p0) . n and cosb = N_B . n.
  std::vector<int32_t> owner;
  std::vector<float> sag, cosb;
  std::vector<uint32_t> ring_offsets, ring_tris;  // triangles sharing a vertex, CSR
  std::vector<float> ring_margin;                 // lateral distance to leave the ring
  std::vector<float> height;                      // H of the current displacement
  float max_face_depth = 0;                       // max -H over texels with an owner
  float march_depth = 0;  // the march's depth scale: max_face_depth without the deepest faces
  // The model's maps and the current displacement (CPU copies: the per-texel normals and albedo
  // are derived on the CPU, two threads, once per displacement).
  std::vector<float> base_pos, base_nrm;  // interleaved xyz
  std::vector<uint8_t> material;
  std::vector<SeamEntry> seams;  // gutters are refreshed from these (the cumulative erosion
                                 //   maps of a state may not be)
  std::vector<float> cur_d, cur_eroded, cur_deposited;
  std::vector<float> surface;       // P = B - d N_B, interleaved xyz
  std::vector<float> normal_map;    // RGBA per texel (upload buffer, kept to avoid reallocation)
  std::vector<uint8_t> albedo_map;  // RGBA8 sRGB per texel
  gl::Object tex_p, tex_n, tex_albedo, tex_h;
  bool p_dirty = true;                 // tex_p (mesh mode) lags the displacement
  gl::Object range_buffer, range_tex;  // per-triangle depth ranges (RGBA32F texel buffer)
  bool shading_dirty = true;           // albedo depends on options (tint, heat map)
  IndexedMesh base_gl;                 // the base mesh (entry-face pass)
  gl::Object tri_buffer, tri_tex;      // triangle records (RGBA32UI texel buffer, 4 texels each)
  gl::Object bend_buffer, bend_tex;    // per-triangle edge bends (RGBA32F texel buffer)
  // Uniform grid over the base triangles (where a ray that left the shell enters it again):
  // per cell the start of its list (R32UI, cells + 1), and the lists (R32UI triangle indices).
  gl::Object grid_cell_buffer, grid_cell_tex, grid_tri_buffer, grid_tri_tex;
  glm::vec3 grid_min{0.0f}, grid_dims{1.0f};
  float grid_cell = 1.0f;
  std::vector<float> base_positions;  // CPU copies for the march's screen tiles
  std::vector<uint32_t> base_indices;
  gl::Object tile_vbo, tile_vao;  // the march's screen rectangles (NDC xy, 6 per run)
  size_t tile_vbo_floats = 0;
  bool relief_ok = true;  // false: too many base triangles for the 20-bit records
  gl::Object texel_ibo;
  GLsizei texel_index_count = -1;  // -1: not built yet
  DisplacementStats stats;
  float exposure_lo = 0, exposure_hi = 1;  // erosion depths of no / full exposure tint
  float heat_cold = -1, heat_neutral = 0, heat_hot = 1;  // heat-map ramp (net erosion)

  IndexedMesh marker;  // the wind-source ball

  // Frame buffers.
  int fw = 0, fh = 0;
  bool f_linear = false;
  gl::Object tex_color, tex_normal, tex_hit_depth, tex_mask;  // frame targets
  gl::Object tex_ds, tex_faces;  // depth-stencil; packed nearest / farthest entry faces
  gl::Object layers_query;       // did any pixel with three or more entry faces get marched?
  gl::Object fbo_id, fbo_frame;

  void buildMarker() {
    vao_empty = gl::createVertexArray(gl);
    std::vector<float> positions;
    std::vector<uint32_t> indices;
    icosphere(positions, indices);
    marker = uploadIndexedMesh(gl, positions, indices);
    gl.check("building the marker");
  }

  /// A program with compile-time switches (llvmpipe executes both sides of every branch, so a
  /// disabled feature must not be in the code), compiled on first use. `vertex` and `fragment`
  /// name files of render/shaders; `with_common` prepends common.glsl to both.
  const gl::Object& program(const std::string& vertex, const std::string& fragment,
                            const std::string& defines, bool with_common) {
    const std::string key = vertex + "|" + fragment + "|" + defines;
    auto it = programs.find(key);
    if (it != programs.end()) return it->second;
    std::string prefix = "#version 450 core\n" + defines;
    if (with_common) prefix += shaderSource("common.glsl") + "\n";
    prefix += "#line 1\n";
    gl::Object p = gl::buildProgram(gl, fragment, prefix + shaderSource(vertex),
                                    prefix + shaderSource(fragment));
    return programs.emplace(key, std::move(p)).first->second;
  }
  /// Relief programs: "id" (entry faces), "march" (full screen), "back" (back faces).
  const gl::Object& reliefProgram(const std::string& which) {
    if (which == "id") return program("relief.vert", "relief_id.frag", "", true);
    // The march shader in three forms (relief_march.frag): "march" for pixels with one or two
    // entry faces, "march3" for pixels with more, "layers" for those "march3" left unresolved.
    const int layers = which == "march3" ? 1 : which == "layers" ? 2 : 0;
    const std::string defines =
        fmt::format("#define BACK_PASS {}\n#define SELF_SHADOWS {}\n#define LAYERS {}\n",
                    which == "back" ? 1 : 0, options.self_shadows ? 1 : 0, layers);
    const std::string common =
        shaderSource("common.glsl") + "\n" + shaderSource("relief_common.glsl");
    const std::string key = which + "|" + defines;
    auto it = programs.find(key);
    if (it != programs.end()) return it->second;
    const std::string prefix = "#version 450 core\n" + defines + common + "\n#line 1\n";
    const std::string vs =
        which == "back" ? shaderSource("relief.vert") : shaderSource("fullscreen.vert");
    const std::string vs_prefix =
        "#version 450 core\n" + defines + shaderSource("common.glsl") + "\n#line 1\n";
    const std::string fs = layers > 0 ? "march" : which;
    gl::Object p = gl::buildProgram(gl, "relief_" + which, vs_prefix + vs,
                                    prefix + shaderSource("relief_" + fs + ".frag"));
    return programs.emplace(key, std::move(p)).first->second;
  }

  bool backPassNeeded(const glm::dvec3& eye) const {
    if (options.backfaces == BackfacePass::kAlways) return true;
    if (options.backfaces == BackfacePass::kNever) return false;
    const double grow = double(max_face_depth) + 0.05 * diagonal;
    for (int k = 0; k < 3; ++k)
      if (eye[k] < bmin[size_t(k)] - grow || eye[k] > bmax[size_t(k)] + grow) return false;
    return true;
  }

  // Uniform helpers (locations looked up per call: a handful per frame).
  GLint loc(const gl::Object& p, const char* name) const {
    return gl.GetUniformLocation(p.id(), name);
  }
  void set1i(const gl::Object& p, const char* n, int v) const {
    gl.ProgramUniform1i(p.id(), loc(p, n), v);
  }
  void set1f(const gl::Object& p, const char* n, float v) const {
    gl.ProgramUniform1f(p.id(), loc(p, n), v);
  }
  void set2f(const gl::Object& p, const char* n, float a, float b) const {
    gl.ProgramUniform2f(p.id(), loc(p, n), a, b);
  }
  void set3f(const gl::Object& p, const char* n, const glm::vec3& v) const {
    gl.ProgramUniform3f(p.id(), loc(p, n), v.x, v.y, v.z);
  }
  void setMat4(const gl::Object& p, const char* n, const glm::mat4& m) const {
    gl.ProgramUniformMatrix4fv(p.id(), loc(p, n), 1, GL_FALSE, glm::value_ptr(m));
  }

  /// A texel buffer over `bytes` of `data` (immutable storage): the buffer and its texture.
  void makeTexelBuffer(gl::Object& buffer, gl::Object& texture, GLenum format, const void* data,
                       size_t bytes) {
    buffer = gl::createBuffer(gl);
    gl.NamedBufferStorage(buffer.id(), GLsizeiptr(bytes), data, 0);
    texture = gl::createTexture(gl, GL_TEXTURE_BUFFER);
    gl.TextureBuffer(texture.id(), format, buffer.id());
  }

  gl::Object makeTexture(GLenum internal_format, int w, int h, GLenum filter) {
    gl::Object t = gl::createTexture(gl, GL_TEXTURE_2D);
    gl.TextureStorage2D(t.id(), 1, internal_format, w, h);
    gl.TextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GLint(filter));
    gl.TextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GLint(filter));
    gl.TextureParameteri(t.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TextureParameteri(t.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return t;
  }

  void upload(const gl::Object& t, int w, int h, GLenum format, GLenum type, const void* data) {
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TextureSubImage2D(t.id(), 0, 0, 0, w, h, format, type, data);
  }

  gl::Object framebuffer(std::initializer_list<const gl::Object*> colors) {
    gl::Object f = gl::createFramebuffer(gl);
    std::vector<GLenum> bufs;
    for (const gl::Object* c : colors) {
      const GLenum attachment = GLenum(GL_COLOR_ATTACHMENT0 + bufs.size());
      gl.NamedFramebufferTexture(f.id(), attachment, c->id(), 0);
      bufs.push_back(attachment);
    }
    gl.NamedFramebufferDrawBuffers(f.id(), GLsizei(bufs.size()), bufs.data());
    if (gl.CheckNamedFramebufferStatus(f.id(), GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("OpenGL: atlas framebuffer incomplete");
    return f;
  }

  std::vector<float> marchTiles(const glm::dmat4& view_proj, int w, int h) const;
  GLsizei uploadMarchTiles(const std::vector<float>& quads, int w, int h);
  void setModel(const ModelBundle& m);
  void buildHeightField(const ModelBundle& m, const std::vector<glm::dvec3>& tri_p0,
                        const std::vector<glm::dvec3>& tri_n);
  void updateHeights(const std::vector<float>& d);
  void buildTexelMesh();
  void buildEntryGrid(const BaseMesh& mesh);
  void buildLinks(const ModelBundle& m);
  void setDisplacement(const PlanarImage& d, const PlanarImage* eroded,
                       const PlanarImage* deposited);
  void shadeAtlas(bool geometry = false);
  void uploadSurface();
  void ensureFrame(int w, int h, bool linear);
  RenderResult render(const Camera& camera, const std::optional<std::array<double, 3>>& wind,
                      const RenderOutputs& outputs);
};

// ---------------------------------------------------------------------------------------------
// Model upload.

void Renderer::Impl::setModel(const ModelBundle& m) {
  context->makeCurrent();
  const int W = m.width, H = m.height;
  const size_t n = size_t(W) * size_t(H);
  auto need = [&](const PlanarImage& img, int channels, const char* name) {
    if (img.width != W || img.height != H || img.channels != channels ||
        img.data.size() != n * size_t(channels))
      throw InputError("model", fmt::format("{} map is {}x{}x{}, expected {}x{}x{}", name,
                                            img.width, img.height, img.channels, W, H, channels));
  };
  if (W < 2 || H < 2) throw InputError("model", "atlas smaller than 2x2");
  need(m.base_position, 3, "base_position");
  need(m.base_normal, 3, "base_normal");
  need(m.displacement, 1, "displacement");
  if (m.material.size() != n || m.valid.size() != n)
    throw InputError("model", "material or valid mask does not match the atlas size");
  const BaseMesh& mesh = m.base_mesh;
  if (mesh.position_indices.empty() || mesh.uv_indices.size() != mesh.position_indices.size())
    throw InputError("model", "base mesh has no triangles or mismatched uv indices");
  for (size_t t = 0; t < mesh.position_indices.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (mesh.position_indices[t][size_t(k)] >= mesh.positions.size() ||
          mesh.uv_indices[t][size_t(k)] >= mesh.uvs.size())
        throw InputError("model",
                         fmt::format("base mesh triangle {} has an index out of range", t));

  has_model = false;
  aw = W;
  ah = H;
  has_data.assign(m.valid.begin(), m.valid.end());
  valid_mask.assign(m.valid.begin(), m.valid.end());
  d0_map.assign(m.displacement.data.begin(), m.displacement.data.end());
  for (const SeamEntry& e : m.seams)
    if (e.dst < n) has_data[e.dst] = 1;

  buildLinks(m);

  // Bounding box: the manifest's, else the base mesh's.
  bool have_bbox = false;
  if (m.manifest.is_object() && m.manifest.contains("bbox")) {
    try {
      const auto& b = m.manifest["bbox"];
      for (int k = 0; k < 3; ++k) {
        bmin[size_t(k)] = b["min"][size_t(k)].get<double>();
        bmax[size_t(k)] = b["max"][size_t(k)].get<double>();
      }
      have_bbox = true;
    } catch (const std::exception&) {
      have_bbox = false;
    }
  }
  if (!have_bbox) {
    bmin = {1e300, 1e300, 1e300};
    bmax = {-1e300, -1e300, -1e300};
    for (const auto& p : mesh.positions)
      for (int k = 0; k < 3; ++k) {
        bmin[size_t(k)] = std::min(bmin[size_t(k)], double(p[size_t(k)]));
        bmax[size_t(k)] = std::max(bmax[size_t(k)], double(p[size_t(k)]));
      }
  }
  diagonal = std::max(std::hypot(bmax[0] - bmin[0], bmax[1] - bmin[1], bmax[2] - bmin[2]), 1e-9);

  // Atlas maps and textures.
  base_pos.resize(3 * n);
  base_nrm.resize(3 * n);
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      base_pos[3 * i + size_t(c)] = m.base_position.plane(c)[i];
      base_nrm[3 * i + size_t(c)] = has_data[i] ? m.base_normal.plane(c)[i] : 0.0f;
    }
  material = m.material;
  seams.clear();
  for (const SeamEntry& e : m.seams) {
    bool ok = e.dst < n;
    for (int k = 0; k < 4; ++k) ok = ok && e.src[k] < n;
    if (ok) seams.push_back(e);
  }
  cur_eroded.assign(n, 0.0f);
  cur_deposited.assign(n, 0.0f);
  tex_p = makeTexture(GL_RGBA32F, W, H, GL_NEAREST);
  tex_n = makeTexture(GL_RGBA32F, W, H, GL_LINEAR);
  tex_albedo = makeTexture(GL_SRGB8_ALPHA8, W, H, GL_LINEAR);
  tex_h = makeTexture(GL_R32F, W, H, GL_LINEAR);

  // Base mesh: positions, indices, per-triangle records with adjacency and seam flags.
  std::vector<float> positions;
  positions.reserve(mesh.positions.size() * 3);
  for (const auto& p : mesh.positions) positions.insert(positions.end(), {p[0], p[1], p[2]});
  std::vector<uint32_t> indices;
  indices.reserve(mesh.position_indices.size() * 3);
  for (const auto& t : mesh.position_indices) indices.insert(indices.end(), {t[0], t[1], t[2]});

  const size_t nt = mesh.position_indices.size();
  relief_ok = nt < kMaxReliefTriangles;
  std::vector<TriangleRecord> tris(nt);
  std::vector<std::array<uint32_t, 3>> nb(nt, {kNoNeighbour, kNoNeighbour, kNoNeighbour});
  std::vector<std::array<bool, 3>> seam(nt, {false, false, false});
  std::map<std::pair<uint32_t, uint32_t>, std::vector<std::pair<uint32_t, int>>> edges;
  std::vector<glm::dvec3> tri_p0(nt), tri_n(nt);
  for (size_t t = 0; t < nt; ++t) {
    const auto& pi = mesh.position_indices[t];
    const auto& ti = mesh.uv_indices[t];
    glm::dvec3 p[3];
    for (int k = 0; k < 3; ++k) {
      const auto& q = mesh.positions[pi[size_t(k)]];
      p[k] = {q[0], q[1], q[2]};
    }
    const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
    glm::dvec3 nrm = glm::cross(e1, e2);
    const double area2 = glm::length(nrm);
    nrm = area2 > 0 ? nrm / area2 : glm::dvec3(0, 0, 1);
    const double g11 = glm::dot(e1, e1), g12 = glm::dot(e1, e2), g22 = glm::dot(e2, e2);
    const double det = g11 * g22 - g12 * g12;
    glm::dvec3 r1(0), r2(0);
    if (det > 1e-30 * std::max(g11 * g22, 1e-300)) {
      r1 = (g22 * e1 - g12 * e2) / det;
      r2 = (g11 * e2 - g12 * e1) / det;
    }
    TriangleRecord& r = tris[t];
    for (int k = 0; k < 3; ++k) {
      r.bary1[k] = float(r1[k]);
      r.bary2[k] = float(r2[k]);
    }
    r.bary1[3] = float(-glm::dot(r1, p[0]));
    r.bary2[3] = float(-glm::dot(r2, p[0]));
    // The shader's normal is normalize(cross(r1, r2)) in float: use the same for the offset.
    glm::vec3 nf = glm::cross(glm::vec3(r1), glm::vec3(r2));
    nf = glm::length(nf) > 0 ? glm::normalize(nf) : glm::vec3(nrm);
    const auto& uv0 = mesh.uvs[ti[0]];
    const auto& uv1 = mesh.uvs[ti[1]];
    const auto& uv2 = mesh.uvs[ti[2]];
    r.uv[0] = float(-glm::dot(glm::dvec3(nf), p[0]));
    r.uv[1] = uv0[0];
    r.uv[2] = uv0[1];
    r.uv[3] = 0.0f;
    r.misc[0] = packHalf2x16(uv1[0] - uv0[0], uv1[1] - uv0[1]);
    r.misc[1] = packHalf2x16(uv2[0] - uv0[0], uv2[1] - uv0[1]);
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = pi[size_t((k + 1) % 3)], b = pi[size_t((k + 2) % 3)];
      edges[std::minmax(a, b)].push_back({uint32_t(t), k});
    }
    tri_p0[t] = p[0];
    tri_n[t] = nrm;
  }
  // Adjacency across shared positions; an edge is a seam when the two faces give its ends
  // different uvs (the march must move to the neighbour there: the atlas jumps).
  auto uv_of = [&](size_t t, uint32_t position) {
    for (int k = 0; k < 3; ++k)
      if (mesh.position_indices[t][size_t(k)] == position)
        return mesh.uvs[mesh.uv_indices[t][size_t(k)]];
    return std::array<float, 2>{0, 0};
  };
  for (const auto& [edge, uses] : edges) {
    if (uses.size() != 2) continue;  // boundary or non-manifold: the march stops there
    const auto [t0, k0] = uses[0];
    const auto [t1, k1] = uses[1];
    nb[t0][size_t(k0)] = t1;
    nb[t1][size_t(k1)] = t0;
    bool is_seam = false;
    for (const uint32_t v : {edge.first, edge.second}) {
      const auto a = uv_of(t0, v), b = uv_of(t1, v);
      if (std::abs(a[0] - b[0]) > 1e-7f || std::abs(a[1] - b[1]) > 1e-7f) is_seam = true;
    }
    seam[t0][size_t(k0)] = seam[t1][size_t(k1)] = is_seam;
  }
  for (size_t t = 0; t < nt; ++t) {
    const uint64_t bits = uint64_t(nb[t][0] & kNoNeighbour) |
                          (uint64_t(nb[t][1] & kNoNeighbour) << 20) |
                          (uint64_t(nb[t][2] & kNoNeighbour) << 40) | (uint64_t(seam[t][0]) << 60) |
                          (uint64_t(seam[t][1]) << 61) | (uint64_t(seam[t][2]) << 62);
    tris[t].misc[2] = uint32_t(bits & 0xffffffffu);
    tris[t].misc[3] = uint32_t(bits >> 32);
  }

  // Per-triangle edge bends (the shader's `bend`): where the march extrapolates face A across
  // its edge e (opposite vertex e) into neighbour B, the texels there hold heights above B's
  // plane. Both planes contain the edge, so on A's plane height_A - height_B is affine and zero
  // on the edge: k_e * b_e, with b_e A's barycentric of e and k_e = -height_B(V_e). Adding it
  // turns the first ring's height error (distance beyond the edge times the dihedral angle)
  // into a second-order one. Zero across seams and borders (no overhang there).
  std::vector<float> bends(4 * nt, 0.0f);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t o = nb[t][size_t(k)];
      if (o == kNoNeighbour || seam[t][size_t(k)]) continue;
      const auto& q = mesh.positions[mesh.position_indices[t][size_t(k)]];
      const glm::dvec3 v(q[0], q[1], q[2]);
      bends[4 * t + size_t(k)] = float(-glm::dot(tri_n[o], v - tri_p0[o]));
    }

  // Per-triangle overhang (uv.w, barycentric units): from the largest dihedral angle in the
  // triangle's vertex ring and the distance (in triangles, across non-seam edges) to a seam.
  {
    std::vector<double> bend(nt, 0.0);  // largest dihedral angle at the triangle's edges
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t o = nb[t][size_t(k)];
        if (o == kNoNeighbour) continue;
        const double c = std::clamp(glm::dot(tri_n[t], tri_n[o]), -1.0, 1.0);
        bend[t] = std::max(bend[t], std::acos(c));
      }
    // Distance (texels) from every valid texel to the nearest texel without a valid flag: how
    // far a chart's interior is from its border (chamfer distance transform, 2 passes).
    const size_t texels = size_t(W) * size_t(H);
    std::vector<float> border_dist(texels, 0.0f);
    constexpr float kFar = 1e9f, kDiag = 1.41421356f;
    for (size_t i = 0; i < texels; ++i) border_dist[i] = m.valid[i] ? kFar : 0.0f;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        float& d = border_dist[size_t(y) * W + x];
        if (d == 0.0f) continue;
        if (x > 0) d = std::min(d, border_dist[size_t(y) * W + x - 1] + 1.0f);
        if (y > 0) {
          d = std::min(d, border_dist[size_t(y - 1) * W + x] + 1.0f);
          if (x > 0) d = std::min(d, border_dist[size_t(y - 1) * W + x - 1] + kDiag);
          if (x + 1 < W) d = std::min(d, border_dist[size_t(y - 1) * W + x + 1] + kDiag);
        }
      }
    for (int y = H - 1; y >= 0; --y)
      for (int x = W - 1; x >= 0; --x) {
        float& d = border_dist[size_t(y) * W + x];
        if (d == 0.0f) continue;
        if (x + 1 < W) d = std::min(d, border_dist[size_t(y) * W + x + 1] + 1.0f);
        if (y + 1 < H) {
          d = std::min(d, border_dist[size_t(y + 1) * W + x] + 1.0f);
          if (x + 1 < W) d = std::min(d, border_dist[size_t(y + 1) * W + x + 1] + kDiag);
          if (x > 0) d = std::min(d, border_dist[size_t(y + 1) * W + x - 1] + kDiag);
        }
      }
    for (size_t t = 0; t < nt; ++t) {
      glm::dvec3 p[3];
      for (int k = 0; k < 3; ++k) {
        const auto& q = mesh.positions[mesh.position_indices[t][size_t(k)]];
        p[k] = {q[0], q[1], q[2]};
      }
      const double area2 = glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
      const double longest =
          std::max({glm::length(p[1] - p[0]), glm::length(p[2] - p[1]), glm::length(p[0] - p[2])});
      const double altitude = longest > 0 ? area2 / longest : 0.0;
      double worst = bend[t];
      for (int k = 0; k < 3; ++k)
        if (nb[t][size_t(k)] != kNoNeighbour) worst = std::max(worst, bend[nb[t][size_t(k)]]);
      const double allowed = kOverhangError * diagonal / std::max(std::sin(worst), 1e-9);
      double overhang = altitude > 0 ? allowed / altitude : 0.0;
      // The extrapolated uvs must stay inside the chart's gutter: a margin b on all three
      // barycentrics scales the triangle by 1 + 3b about its centroid, so its reach beyond the
      // triangle is 2b times the longest median (texels); allow the triangle's distance to the
      // chart border plus 1.5 texels of gutter.
      glm::dvec2 q[3];
      double inside = 1e30;
      for (int k = 0; k < 3; ++k) {
        const auto& uv = mesh.uvs[mesh.uv_indices[t][size_t(k)]];
        q[k] = {double(uv[0]) * W, double(uv[1]) * H};
        const int x = std::clamp(int(std::floor(q[k].x)), 0, W - 1);
        const int y = std::clamp(int(std::floor(q[k].y)), 0, H - 1);
        inside = std::min(inside, double(border_dist[size_t(y) * W + x]) - 1.0);
      }
      const glm::dvec2 centroid = (q[0] + q[1] + q[2]) / 3.0;
      const double median =
          1.5 * std::max({glm::length(q[0] - centroid), glm::length(q[1] - centroid),
                          glm::length(q[2] - centroid)});
      const double gutter_room = std::max(0.0, std::min(1.5, double(m.gutter) - 2.0));
      overhang = std::min({overhang, kMaxOverhang,
                           (std::max(inside, 0.0) + gutter_room) / std::max(2.0 * median, 1e-6)});
      tris[t].uv[3] = float(overhang);
    }
  }

  buildHeightField(m, tri_p0, tri_n);

  base_gl = uploadIndexedMesh(gl, positions, indices);
  base_positions = positions;
  base_indices = indices;
  // Texel buffers rather than storage buffers: llvmpipe fetches texels with vector gathers, but
  // loads a storage buffer lane by lane (a loop with a branch per lane and component).
  makeTexelBuffer(tri_buffer, tri_tex, GL_RGBA32UI, tris.data(),
                  tris.size() * sizeof(TriangleRecord));
  makeTexelBuffer(bend_buffer, bend_tex, GL_RGBA32F, bends.data(), bends.size() * sizeof(float));
  buildEntryGrid(mesh);
  range_buffer = gl::createBuffer(gl);
  gl.NamedBufferStorage(range_buffer.id(), GLsizeiptr(nt * 4 * sizeof(float)), nullptr,
                        GL_DYNAMIC_STORAGE_BIT);
  range_tex = gl::createTexture(gl, GL_TEXTURE_BUFFER);
  gl.TextureBuffer(range_tex.id(), GL_RGBA32F, range_buffer.id());

  texel_ibo.reset();
  texel_index_count = -1;
  has_model = true;
  gl.check("uploading the model");
  setDisplacement(m.displacement, nullptr, nullptr);
}

void Renderer::Impl::buildHeightField(const ModelBundle& m, const std::vector<glm::dvec3>& tri_p0,
                                      const std::vector<glm::dvec3>& tri_n) {
  const BaseMesh& mesh = m.base_mesh;
  const int W = aw, H = ah;
  const size_t n = size_t(W) * size_t(H);
  const size_t nt = mesh.position_indices.size();
  owner.assign(n, -1);
  // Rasterize every uv triangle at texel centres (texel (x, y) at uv ((x + .5)/W, (y + .5)/H)).
  for (size_t t = 0; t < nt; ++t) {
    double X[3], Y[3];
    for (int k = 0; k < 3; ++k) {
      const auto& uv = mesh.uvs[mesh.uv_indices[t][size_t(k)]];
      X[k] = double(uv[0]) * W - 0.5;
      Y[k] = double(uv[1]) * H - 0.5;
    }
    const double area = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, int(std::floor(std::min({X[0], X[1], X[2]}))));
    const int x1 = std::min(W - 1, int(std::ceil(std::max({X[0], X[1], X[2]}))));
    const int y0 = std::max(0, int(std::floor(std::min({Y[0], Y[1], Y[2]}))));
    const int y1 = std::min(H - 1, int(std::ceil(std::max({Y[0], Y[1], Y[2]}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double w0 = ((X[1] - x) * (Y[2] - y) - (X[2] - x) * (Y[1] - y)) / area;
        const double w1 = ((X[2] - x) * (Y[0] - y) - (X[0] - x) * (Y[2] - y)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
        const size_t i = size_t(y) * W + x;
        if (owner[i] < 0 && has_data[i]) owner[i] = int32_t(t);
      }
  }
  // Texels with data outside every uv triangle (gutters): the owner of a linked neighbour (same
  // surface, never across a tile border into another chart), grown ring by ring.
  std::vector<size_t> frontier;
  for (size_t i = 0; i < n; ++i)
    if (owner[i] >= 0) frontier.push_back(i);
  for (int ring = 0; ring < 64 && !frontier.empty(); ++ring) {
    std::vector<size_t> next;
    std::vector<std::pair<size_t, int32_t>> claims;
    for (const size_t i : frontier) {
      const uint8_t l = links[i];
      const size_t nbrs[4] = {i + 1, i - 1, i + size_t(W), i - size_t(W)};
      for (int k = 0; k < 4; ++k)
        if ((l >> k) & 1) {
          const size_t j = nbrs[k];
          if (owner[j] < 0) claims.push_back({j, owner[i]});
        }
    }
    for (const auto& [j, t] : claims)
      if (owner[j] < 0) {
        owner[j] = t;
        next.push_back(j);
      }
    frontier = std::move(next);
  }
  sag.assign(n, 0.0f);
  cosb.assign(n, 1.0f);
  for (size_t i = 0; i < n; ++i) {
    if (owner[i] < 0) continue;
    const glm::dvec3 b(m.base_position.plane(0)[i], m.base_position.plane(1)[i],
                       m.base_position.plane(2)[i]);
    const glm::dvec3 nb(m.base_normal.plane(0)[i], m.base_normal.plane(1)[i],
                        m.base_normal.plane(2)[i]);
    sag[i] = float(glm::dot(b - tri_p0[size_t(owner[i])], tri_n[size_t(owner[i])]));
    cosb[i] = float(glm::dot(nb, tri_n[size_t(owner[i])]));
  }
  // Vertex rings and the lateral margin: a ray entering the face can travel at least the
  // smallest altitude of the ring's triangles before it leaves the ring.
  std::vector<std::vector<uint32_t>> by_vertex(mesh.positions.size());
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      by_vertex[mesh.position_indices[t][size_t(k)]].push_back(uint32_t(t));
  std::vector<float> altitude(nt, 0.0f);
  for (size_t t = 0; t < nt; ++t) {
    glm::dvec3 p[3];
    for (int k = 0; k < 3; ++k) {
      const auto& q = mesh.positions[mesh.position_indices[t][size_t(k)]];
      p[k] = {q[0], q[1], q[2]};
    }
    const double area2 = glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
    const double longest =
        std::max({glm::length(p[1] - p[0]), glm::length(p[2] - p[1]), glm::length(p[0] - p[2])});
    altitude[t] = longest > 0 ? float(area2 / longest) : 0.0f;
  }
  ring_offsets.assign(nt + 1, 0);
  ring_tris.clear();
  ring_margin.assign(nt, 0.0f);
  std::vector<uint32_t> list;
  for (size_t t = 0; t < nt; ++t) {
    list.clear();
    for (int k = 0; k < 3; ++k)
      for (const uint32_t u : by_vertex[mesh.position_indices[t][size_t(k)]]) list.push_back(u);
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    float margin = std::numeric_limits<float>::max();
    for (const uint32_t u : list) margin = std::min(margin, altitude[u]);
    ring_margin[t] = 0.9f * margin;
    ring_tris.insert(ring_tris.end(), list.begin(), list.end());
    ring_offsets[t + 1] = uint32_t(ring_tris.size());
  }
}

void Renderer::Impl::updateHeights(const std::vector<float>& d) {
  const size_t n = size_t(aw) * size_t(ah);
  const size_t nt = ring_margin.size();
  height.resize(n);
  std::vector<float> lo(nt, std::numeric_limits<float>::max());
  std::vector<float> hi(nt, -std::numeric_limits<float>::max());
  for (size_t i = 0; i < n; ++i) {
    const int32_t t = owner[i];
    if (t < 0 || tile_border[i]) {
      height[i] = kNoSurface;
      continue;
    }
    const float h = sag[i] - d[i] * cosb[i];
    height[i] = h;
    lo[size_t(t)] = std::min(lo[size_t(t)], -h);
    hi[size_t(t)] = std::max(hi[size_t(t)], -h);
  }
  max_face_depth = 0;
  for (size_t t = 0; t < nt; ++t) max_face_depth = std::max(max_face_depth, hi[t]);
  // The march's depth scale (its shortest linear step, its span) must not follow a handful of
  // texels far below the shell (a bake that ran through a thin part leaves spikes of up to the
  // whole model's depth: 17 texels of the corpus armadillo reach 2-75% of its diagonal, against
  // 0.27% for the 99th percentile), or every ray takes steps as long as the spikes are deep and
  // jumps over the surface everywhere. So: the deepest face after dropping the deepest 0.5% of
  // the faces; the march takes its shortest step from the entry face's own ring (relief_common),
  // capped by this scale.
  {
    std::vector<float> deepest;
    deepest.reserve(nt);
    for (size_t t = 0; t < nt; ++t)
      if (hi[t] > -std::numeric_limits<float>::max()) deepest.push_back(std::max(hi[t], 0.0f));
    march_depth = max_face_depth;
    if (!deepest.empty()) {
      const size_t k =
          std::min(deepest.size() - 1, size_t(std::ceil(0.995 * double(deepest.size()))));
      std::nth_element(deepest.begin(), deepest.begin() + long(k), deepest.end());
      march_depth = std::min(max_face_depth, deepest[k]);
    }
  }
  // Steepest slope of the height field per triangle (|dH| over the world distance between
  // linked texels, along u and v; a texel pair counts for both owners), then its maximum over
  // the ring and over the ring's rings: the march's safe step (relief_common.glsl) uses it.
  std::vector<float> slope(nt, 0.0f);
  for (int y = 0; y < ah; ++y)
    for (int x = 0; x < aw; ++x) {
      const size_t i = size_t(y) * aw + x;
      if (height[i] == kNoSurface) continue;
      for (int a = 0; a < 2; ++a) {
        if (!(links[i] & (a == 0 ? 1u : 4u))) continue;
        const size_t j = i + (a == 0 ? size_t(1) : size_t(aw));
        if (height[j] == kNoSurface) continue;
        const float dx = base_pos[3 * i] - base_pos[3 * j],
                    dy = base_pos[3 * i + 1] - base_pos[3 * j + 1],
                    dz = base_pos[3 * i + 2] - base_pos[3 * j + 2];
        const float g = std::abs(height[i] - height[j]) /
                        std::max(std::sqrt(dx * dx + dy * dy + dz * dz), 1e-12f);
        slope[size_t(owner[i])] = std::max(slope[size_t(owner[i])], g);
        slope[size_t(owner[j])] = std::max(slope[size_t(owner[j])], g);
      }
    }
  auto ringMax = [&](const std::vector<float>& v) {
    std::vector<float> r(nt, 0.0f);
    for (size_t t = 0; t < nt; ++t)
      for (uint32_t k = ring_offsets[t]; k < ring_offsets[t + 1]; ++k)
        r[t] = std::max(r[t], v[ring_tris[k]]);
    return r;
  };
  const std::vector<float> slope2 = ringMax(ringMax(slope));
  std::vector<float> ranges(4 * nt);
  for (size_t t = 0; t < nt; ++t) {
    float a = std::numeric_limits<float>::max(), b = -std::numeric_limits<float>::max();
    for (uint32_t k = ring_offsets[t]; k < ring_offsets[t + 1]; ++k) {
      a = std::min(a, lo[ring_tris[k]]);
      b = std::max(b, hi[ring_tris[k]]);
    }
    if (a > b) a = b = 0.0f;  // no texels anywhere near: an empty interval at the shell
    const float pad = 0.02f * (b - a) + float(1e-6 * diagonal);
    ranges[4 * t] = a - pad;
    ranges[4 * t + 1] = b + pad;
    ranges[4 * t + 2] = ring_margin[t];
    ranges[4 * t + 3] = kSlopeMargin * slope2[t];
  }
  gl.NamedBufferSubData(range_buffer.id(), 0, GLsizeiptr(ranges.size() * sizeof(float)),
                        ranges.data());
  upload(tex_h, aw, ah, GL_RED, GL_FLOAT, height.data());
}

void Renderer::Impl::buildLinks(const ModelBundle& m) {
  const int W = aw, H = ah;
  const size_t n = size_t(W) * size_t(H);
  links.assign(n, 0);
  auto pos = [&](size_t i) {
    return glm::dvec3(m.base_position.plane(0)[i], m.base_position.plane(1)[i],
                      m.base_position.plane(2)[i]);
  };
  auto dist = [&](size_t i, size_t j) { return glm::length(pos(i) - pos(j)); };
  // Global spacing (median over valid neighbour pairs), the fallback where a pair has no
  // neighbours of its own to compare with.
  std::vector<double> sample;
  for (size_t i = 0; i + 1 < n; i += 7)
    if (m.valid[i] && m.valid[i + 1] && (i + 1) % size_t(W) != 0) sample.push_back(dist(i, i + 1));
  double median = 0;
  if (!sample.empty()) {
    std::nth_element(sample.begin(), sample.begin() + long(sample.size() / 2), sample.end());
    median = sample[sample.size() / 2];
  }
  // a and b = a + step are linked when both have data and their distance is not a jump against
  // the spacing on either side (a - step, b + step).
  auto linked = [&](int x, int y, int dx, int dy) {
    const int bx = x + dx, by = y + dy;
    if (bx >= W || by >= H) return false;
    const size_t a = size_t(y) * W + x, b = size_t(by) * W + bx;
    if (!has_data[a] || !has_data[b]) return false;
    const double d = dist(a, b);
    double local = 0;
    int count = 0;
    if (x - dx >= 0 && y - dy >= 0 && has_data[a - (b - a)]) {
      local = std::max(local, dist(a, a - (b - a)));
      ++count;
    }
    if (bx + dx < W && by + dy < H && has_data[b + (b - a)]) {
      local = std::max(local, dist(b, b + (b - a)));
      ++count;
    }
    const double reference = count ? local : median;
    return d <= 2.5 * reference + 1e-12;
  };
  tile_border.assign(n, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t a = size_t(y) * W + x;
      const bool right = x + 1 < W && has_data[a] && has_data[a + 1];
      const bool down = y + 1 < H && has_data[a] && has_data[a + size_t(W)];
      if (right && !linked(x, y, 1, 0)) tile_border[a] = tile_border[a + 1] = 1;
      if (down && !linked(x, y, 0, 1)) tile_border[a] = tile_border[a + size_t(W)] = 1;
      if (linked(x, y, 1, 0)) {
        links[a] |= 1;
        links[a + 1] |= 2;
      }
      if (linked(x, y, 0, 1)) {
        links[a] |= 4;
        links[a + size_t(W)] |= 8;
      }
    }
}

/// The base triangles in a uniform grid (cells about twice the mean edge, at most 160 along an
/// axis and 4M in all; each triangle listed in the cells its bounding box touches): the march
/// looks up where a ray that left the shell enters it again, which the entry-face pass cannot
/// say beyond its nearest and farthest face.
void Renderer::Impl::buildEntryGrid(const BaseMesh& mesh) {
  const size_t nt = mesh.position_indices.size();
  glm::dvec3 lo(1e300), hi(-1e300);
  double edges = 0;
  for (const auto& p : mesh.positions) {
    lo = glm::min(lo, glm::dvec3(p[0], p[1], p[2]));
    hi = glm::max(hi, glm::dvec3(p[0], p[1], p[2]));
  }
  auto vertex = [&](size_t t, int k) {
    const auto& q = mesh.positions[mesh.position_indices[t][size_t(k)]];
    return glm::dvec3(q[0], q[1], q[2]);
  };
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) edges += glm::length(vertex(t, (k + 1) % 3) - vertex(t, k));
  const glm::dvec3 extent = glm::max(hi - lo, glm::dvec3(1e-9 * diagonal));
  double cell = std::max(2.0 * edges / std::max<double>(3.0 * double(nt), 1.0), 1e-9 * diagonal);
  const double longest = std::max({extent.x, extent.y, extent.z});
  cell = std::max(cell, longest / 160.0);
  while ((std::ceil(extent.x / cell) + 1) * (std::ceil(extent.y / cell) + 1) *
             (std::ceil(extent.z / cell) + 1) >
         4e6)
    cell *= 1.25;
  const glm::ivec3 dims(int(std::ceil(extent.x / cell)) + 1, int(std::ceil(extent.y / cell)) + 1,
                        int(std::ceil(extent.z / cell)) + 1);
  const glm::dvec3 origin = lo - 0.5 * cell;
  const size_t cells = size_t(dims.x) * size_t(dims.y) * size_t(dims.z);
  auto cellOf = [&](const glm::dvec3& p) {
    return glm::clamp(glm::ivec3(glm::floor((p - origin) / cell)), glm::ivec3(0), dims - 1);
  };
  std::vector<uint32_t> count(cells + 1, 0);
  auto forCells = [&](size_t t, const auto& body) {
    const glm::dvec3 a = vertex(t, 0), b = vertex(t, 1), c = vertex(t, 2);
    const glm::ivec3 c0 = cellOf(glm::min(a, glm::min(b, c))),
                     c1 = cellOf(glm::max(a, glm::max(b, c)));
    for (int z = c0.z; z <= c1.z; ++z)
      for (int y = c0.y; y <= c1.y; ++y)
        for (int x = c0.x; x <= c1.x; ++x)
          body((size_t(z) * size_t(dims.y) + size_t(y)) * size_t(dims.x) + size_t(x));
  };
  for (size_t t = 0; t < nt; ++t) forCells(t, [&](size_t i) { ++count[i + 1]; });
  for (size_t i = 0; i < cells; ++i) count[i + 1] += count[i];
  std::vector<uint32_t> list(count[cells]);
  std::vector<uint32_t> fill(count.begin(), count.end() - 1);
  for (size_t t = 0; t < nt; ++t) forCells(t, [&](size_t i) { list[fill[i]++] = uint32_t(t); });
  if (list.empty()) list.push_back(0);
  makeTexelBuffer(grid_cell_buffer, grid_cell_tex, GL_R32UI, count.data(),
                  count.size() * sizeof(uint32_t));
  makeTexelBuffer(grid_tri_buffer, grid_tri_tex, GL_R32UI, list.data(),
                  list.size() * sizeof(uint32_t));
  grid_min = glm::vec3(origin);
  grid_dims = glm::vec3(dims);
  grid_cell = float(cell);
}

void Renderer::Impl::buildTexelMesh() {
  std::vector<uint32_t> idx;
  for (int y = 0; y + 1 < ah; ++y)
    for (int x = 0; x + 1 < aw; ++x) {
      const uint32_t a = uint32_t(y * aw + x), b = a + 1, c = a + uint32_t(aw), d = c + 1;
      if (!(links[a] & 1) || !(links[a] & 4) || !(links[b] & 4) || !(links[c] & 1)) continue;
      idx.insert(idx.end(), {a, b, d, a, d, c});
    }
  texel_ibo = gl::createBuffer(gl);
  if (!idx.empty())
    gl.NamedBufferStorage(texel_ibo.id(), GLsizeiptr(idx.size() * sizeof(uint32_t)), idx.data(), 0);
  texel_index_count = GLsizei(idx.size());
}

void Renderer::Impl::setDisplacement(const PlanarImage& d, const PlanarImage* eroded,
                                     const PlanarImage* deposited) {
  if (!has_model) throw Error("Renderer::setDisplacement before setModel");
  context->makeCurrent();
  auto need = [&](const PlanarImage& img, const char* name) {
    if (img.width != aw || img.height != ah || img.channels != 1 ||
        img.data.size() != size_t(aw) * size_t(ah))
      throw InputError(name, fmt::format("map is {}x{}x{}, the model's atlas is {}x{}x1", img.width,
                                         img.height, img.channels, aw, ah));
  };
  need(d, "displacement");
  if (eroded) need(*eroded, "eroded_total");
  if (deposited) need(*deposited, "deposited_total");
  const size_t n = size_t(aw) * size_t(ah);
  PhaseTimer phase("  setDisplacement ");
  stats = {};
  for (size_t i = 0; i < n; ++i)
    if (has_data[i] && std::isfinite(d.data[i]))
      stats.max_depth = std::max(stats.max_depth, d.data[i]);
  auto refresh = [&](std::vector<float>& map) {
    for (const SeamEntry& e : seams)
      map[e.dst] = e.weight[0] * map[e.src[0]] + e.weight[1] * map[e.src[1]] +
                   e.weight[2] * map[e.src[2]] + e.weight[3] * map[e.src[3]];
  };
  cur_d = d.data;
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(cur_d[i])) cur_d[i] = d0_map[i];  // never let a NaN into the maps
  refresh(cur_d);
  phase(gl, "copy d");
  updateHeights(cur_d);
  phase(gl, "heights");
  // Exposure tint range: the 5th and 95th percentile of the erosion depth d - d0 over valid
  // texels (sampled), at least 0.2% of the diagonal apart, starting at no erosion.
  auto percentiles = [&](auto value, float& lo, float& hi) {
    std::vector<float> v;
    v.reserve(n / 16 + 1);
    for (size_t i = 0; i < n; i += 16)
      if (valid_mask[i]) v.push_back(value(i));
    lo = hi = 0;
    if (v.empty()) return;
    const auto lo_it = v.begin() + long(v.size() / 20);
    const auto hi_it = v.begin() + long(v.size() - 1 - v.size() / 20);
    std::nth_element(v.begin(), lo_it, v.end());
    lo = *lo_it;
    std::nth_element(lo_it, hi_it, v.end());
    hi = *hi_it;
  };
  {
    float lo = 0, hi = 0;
    percentiles([&](size_t i) { return std::max(d.data[i] - d0_map[i], 0.0f); }, lo, hi);
    exposure_lo = lo;
    exposure_hi = std::max(hi, lo + float(0.002 * diagonal));
  }
  // Erosion / deposition maps for the heat map.
  if (eroded) {
    cur_eroded = eroded->data;
    refresh(cur_eroded);
  } else {
    std::fill(cur_eroded.begin(), cur_eroded.end(), 0.0f);
  }
  if (deposited) {
    cur_deposited = deposited->data;
    refresh(cur_deposited);
  } else {
    std::fill(cur_deposited.begin(), cur_deposited.end(), 0.0f);
  }
  for (size_t i = 0; i < n; ++i)
    if (has_data[i]) {
      stats.max_eroded = std::max(stats.max_eroded, cur_eroded[i]);
      stats.max_deposited = std::max(stats.max_deposited, cur_deposited[i]);
    }
  {
    // Heat-map ramp: 5th and 95th percentile of the net erosion; neutral at the low end, or at
    // 0 when some texels gained material (they turn blue).
    float lo = 0, hi = 0;
    percentiles([&](size_t i) { return cur_eroded[i] - cur_deposited[i]; }, lo, hi);
    heat_neutral = std::max(lo, 0.0f);
    heat_cold = std::min(lo, 0.0f) - 1e-12f;
    heat_hot = std::max(hi, heat_neutral + 1e-9f);
  }
  phase(gl, "percentiles, heat");
  shading_dirty = true;
  shadeAtlas(true);
  phase(gl, "normals, albedo");
}

namespace {

/// Runs body(y0, y1) over [0, rows) split across the hardware threads (rows are independent).
template <class Body>
void parallelRows(int rows, const Body& body) {
  const int workers = std::clamp(int(std::thread::hardware_concurrency()), 1, 16);
  if (workers == 1 || rows < 64) {
    body(0, rows);
    return;
  }
  std::vector<std::thread> pool;
  const int chunk = (rows + workers - 1) / workers;
  for (int w = 1; w < workers; ++w) {
    const int y0 = w * chunk, y1 = std::min(rows, y0 + chunk);
    if (y0 < y1) pool.emplace_back([&body, y0, y1] { body(y0, y1); });
  }
  body(0, std::min(rows, chunk));
  for (auto& t : pool) t.join();
}

/// Linear [0, 1] -> 8-bit sRGB, through a table.
uint8_t linearToSrgb8(float v) {
  static const std::array<uint8_t, 4097> table = [] {
    std::array<uint8_t, 4097> t{};
    for (int i = 0; i <= 4096; ++i) {
      const double c = i / 4096.0;
      const double e = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
      t[size_t(i)] = uint8_t(std::lround(std::clamp(e, 0.0, 1.0) * 255.0));
    }
    return t;
  }();
  return table[size_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 4096.0f))];
}

float smoothstep01(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x * x * (3.0f - 2.0f * x);
}

}  // namespace

/// The per-texel appearance of the current displacement (DESIGN.md §5): P = B - d N_B, its unit
/// normal from central differences along (u, v) over linked neighbours (one-sided where one is
/// missing; gutters hold continuous data across seams), oriented along N_B; and the linear
/// albedo: the material's palette colour, lightened where erosion exposed more rock than
/// elsewhere (EXPOSURE_TINT), paled by dust where material was deposited, or the heat map.
/// `geometry` false: only the albedo (options changed).
void Renderer::Impl::shadeAtlas(bool geometry) {
  if (!shading_dirty && !geometry) return;
  const int W = aw, H = ah;
  const size_t n = size_t(W) * size_t(H);
  PhaseTimer phase("    shadeAtlas ");
  if (geometry) {
    if (surface.size() != 3 * n) surface.assign(3 * n, 0.0f);
    parallelRows(H, [&](int y0, int y1) {
      for (size_t i = size_t(y0) * W; i < size_t(y1) * W; ++i)
        for (int c = 0; c < 3; ++c)
          surface[3 * i + size_t(c)] =
              has_data[i] ? base_pos[3 * i + size_t(c)] - cur_d[i] * base_nrm[3 * i + size_t(c)]
                          : 0.0f;
    });
    phase(gl, "P");
    if (normal_map.size() != 4 * n) normal_map.assign(4 * n, 0.0f);
    std::vector<float>& normals = normal_map;
    parallelRows(H, [&](int y0, int y1) {
      const float* P = surface.data();
      for (int y = y0; y < y1; ++y)
        for (int x = 0; x < W; ++x) {
          const size_t i = size_t(y) * W + x;
          if (!has_data[i]) continue;
          const uint8_t l = links[i];
          // Central differences along u and v (one-sided where a neighbour is not linked).
          float du[3], dv[3];
          const size_t steps[2] = {1, size_t(W)};
          float* out[2] = {du, dv};
          for (int a = 0; a < 2; ++a) {
            const bool fwd = l & (1u << (2 * a)), bwd = l & (2u << (2 * a));
            const float* hi = P + 3 * (fwd ? i + steps[a] : i);
            const float* lo = P + 3 * (bwd ? i - steps[a] : i);
            const float scale = fwd && bwd ? 0.5f : 1.0f;
            for (int c = 0; c < 3; ++c) out[a][c] = (hi[c] - lo[c]) * scale;
          }
          float nx = du[1] * dv[2] - du[2] * dv[1], ny = du[2] * dv[0] - du[0] * dv[2],
                nz = du[0] * dv[1] - du[1] * dv[0];
          const float* nb = &base_nrm[3 * i];
          const float len2 = nx * nx + ny * ny + nz * nz;
          if (len2 > 1e-40f) {
            float inv = 1.0f / std::sqrt(len2);
            if (nx * nb[0] + ny * nb[1] + nz * nb[2] < 0) inv = -inv;
            nx *= inv;
            ny *= inv;
            nz *= inv;
          } else {
            nx = nb[0];
            ny = nb[1];
            nz = nb[2];
          }
          float* o = &normals[4 * i];
          o[0] = nx;
          o[1] = ny;
          o[2] = nz;
          o[3] = 1.0f;
        }
    });
    phase(gl, "N");
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TextureSubImage2D(tex_n.id(), 0, 0, 0, W, H, GL_RGBA, GL_FLOAT, normals.data());
    phase(gl, "N upload");
    p_dirty = true;
  }

  // Albedo through a table per material over one signed parameter (heat map: the net-erosion
  // ramp position; tint: erosion exposure in (0, 1], dust in [-1, 0)), 1024 entries.
  constexpr int kLut = 1024;
  std::vector<uint8_t> lut(16 * kLut * 4);
  const bool tint = options.exposure_tint, heat = options.heatmap;
  for (int k = 0; k < 16; ++k) {
    const glm::vec3 base(srgbToLinear(kPaletteSrgb[k][0]), srgbToLinear(kPaletteSrgb[k][1]),
                         srgbToLinear(kPaletteSrgb[k][2]));
    for (int j = 0; j < kLut; ++j) {
      const float v = -1.0f + 2.0f * float(j) / float(kLut - 1);
      glm::vec3 a = base;
      if (heat) {
        // Diverging ramp: deposition blue, the least-eroded (or uneroded) neutral grey, the
        // most-eroded red.
        const glm::vec3 grey(0.45f * glm::dot(base, glm::vec3(0.30f, 0.59f, 0.11f)) + 0.12f);
        const glm::vec3 hot = v < 0.5f ? glm::mix(glm::vec3(0.85f, 0.65f, 0.05f),
                                                  glm::vec3(0.90f, 0.25f, 0.02f), 2.0f * v)
                                       : glm::mix(glm::vec3(0.90f, 0.25f, 0.02f),
                                                  glm::vec3(0.55f, 0.01f, 0.01f), 2.0f * v - 1.0f);
        a = v >= 0 ? glm::mix(grey, hot, smoothstep01(v / 0.35f))
                   : glm::mix(grey, glm::vec3(0.02f, 0.10f, 0.75f), std::sqrt(-v));
      } else if (tint) {
        // Fresh rock lighter and warmer; dust paler.
        const glm::vec3 fresh = glm::min(base * glm::vec3(1.32f, 1.22f, 1.08f), glm::vec3(1.0f));
        a = v >= 0 ? glm::mix(base, fresh, smoothstep01(v))
                   : glm::mix(base, glm::vec3(0.60f, 0.52f, 0.38f), 0.6f * smoothstep01(-v));
      }
      uint8_t* e = &lut[4 * (size_t(k) * kLut + size_t(j))];
      for (int c = 0; c < 3; ++c) e[c] = linearToSrgb8(a[c]);
      e[3] = 255;
    }
  }
  const float spread = std::max(exposure_hi - exposure_lo, 1e-12f);
  const float hot_span = std::max(heat_hot - heat_neutral, 1e-12f);
  const float cold_span = std::max(-heat_cold, 1e-12f);
  if (albedo_map.size() != 4 * n) albedo_map.assign(4 * n, 0);
  std::vector<uint8_t>& albedo = albedo_map;
  parallelRows(H, [&](int y0, int y1) {
    for (size_t i = size_t(y0) * W; i < size_t(y1) * W; ++i) {
      if (!has_data[i]) continue;
      float v = 0.0f;
      if (heat) {
        const float net = cur_eroded[i] - cur_deposited[i];
        // Blue only where material was deposited (net < 0); below the neutral level otherwise
        // (less eroded than most) stays grey.
        v = net >= heat_neutral ? (net - heat_neutral) / hot_span
                                : (net < 0.0f ? net / cold_span : 0.0f);
      } else if (tint) {
        const float erosion = cur_d[i] - d0_map[i];
        v = erosion >= 0 ? std::max(erosion - exposure_lo, 0.0f) / spread : erosion / spread;
      }
      const int j = int((std::clamp(v, -1.0f, 1.0f) + 1.0f) * (0.5f * float(kLut - 1)) + 0.5f);
      std::memcpy(&albedo[4 * i], &lut[4 * (size_t(material[i] & 15) * kLut + size_t(j))], 4);
    }
  });
  phase(gl, "albedo");
  upload(tex_albedo, W, H, GL_RGBA, GL_UNSIGNED_BYTE, albedo.data());
  phase(gl, "albedo upload");
  gl.check("atlas maps");
  shading_dirty = false;
}

/// Mesh mode's vertex positions (P and the has-data flag), uploaded when first needed.
void Renderer::Impl::uploadSurface() {
  if (!p_dirty) return;
  const size_t n = size_t(aw) * size_t(ah);
  std::vector<float> rgba(4 * n);
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) rgba[4 * i + size_t(c)] = surface[3 * i + size_t(c)];
    rgba[4 * i + 3] = has_data[i] ? 1.0f : 0.0f;
  }
  upload(tex_p, aw, ah, GL_RGBA, GL_FLOAT, rgba.data());
  p_dirty = false;
}

// ---------------------------------------------------------------------------------------------
// Frames.

void Renderer::Impl::ensureFrame(int w, int h, bool linear) {
  if (tex_color && fw == w && fh == h && f_linear == linear) return;
  // PNG frames: sRGB8 (the encoding happens in the frame buffer); EXR frames: linear float.
  const GLenum color_format = linear ? GL_RGBA32F : GL_SRGB8_ALPHA8;
  tex_color = makeTexture(color_format, w, h, GL_NEAREST);
  tex_mask = makeTexture(color_format, w, h, GL_NEAREST);
  tex_normal = makeTexture(GL_RGBA32F, w, h, GL_NEAREST);
  tex_hit_depth = makeTexture(GL_R32F, w, h, GL_NEAREST);
  tex_ds = makeTexture(GL_DEPTH32F_STENCIL8, w, h, GL_NEAREST);
  tex_faces = makeTexture(GL_RG32F, w, h, GL_NEAREST);
  fbo_id = gl::createFramebuffer(gl);
  gl.NamedFramebufferTexture(fbo_id.id(), GL_COLOR_ATTACHMENT0, tex_faces.id(), 0);
  gl.NamedFramebufferTexture(fbo_id.id(), GL_DEPTH_STENCIL_ATTACHMENT, tex_ds.id(), 0);
  const GLenum id_bufs[] = {GL_COLOR_ATTACHMENT0};
  gl.NamedFramebufferDrawBuffers(fbo_id.id(), 1, id_bufs);
  fbo_frame = gl::createFramebuffer(gl);
  gl.NamedFramebufferTexture(fbo_frame.id(), GL_COLOR_ATTACHMENT0, tex_color.id(), 0);
  gl.NamedFramebufferTexture(fbo_frame.id(), GL_COLOR_ATTACHMENT1, tex_normal.id(), 0);
  gl.NamedFramebufferTexture(fbo_frame.id(), GL_COLOR_ATTACHMENT2, tex_hit_depth.id(), 0);
  gl.NamedFramebufferTexture(fbo_frame.id(), GL_DEPTH_STENCIL_ATTACHMENT, tex_ds.id(), 0);
  for (const gl::Object* f : {&fbo_id, &fbo_frame})
    if (gl.CheckNamedFramebufferStatus(f->id(), GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error(fmt::format("OpenGL: {}x{} frame buffer incomplete", w, h));
  fw = w;
  fh = h;
  f_linear = linear;
  gl.check("frame buffers");
}

/// The screen rectangles the relief march covers (two NDC triangles each, xy pairs): the
/// 16x16-pixel tiles that the pixel bounding box (plus a pixel) of some base triangle touches,
/// merged into runs along each tile row (the displaced surface lies inside the shell, so its
/// pixels are among the shell's); only front faces count (they alone set the stencil). The whole
/// viewport where a vertex is not in front of the eye. Saves the shader's prologue on background
/// blocks (the stencil test runs in the shader). CPU only (render runs it on a helper thread while
/// the entry-face draw bins its triangles).
std::vector<float> Renderer::Impl::marchTiles(const glm::dmat4& view_proj, int w, int h) const {
  constexpr int kTile = 16;
  const int tx = (w + kTile - 1) / kTile, ty = (h + kTile - 1) / kTile;
  const size_t nv = base_positions.size() / 3;
  std::vector<float> px(2 * nv);
  bool in_front = true;
  for (size_t v = 0; v < nv && in_front; ++v) {
    const glm::dvec4 q = view_proj * glm::dvec4(base_positions[3 * v], base_positions[3 * v + 1],
                                                base_positions[3 * v + 2], 1.0);
    in_front = q.w > 1e-9 * diagonal;
    px[2 * v] = float((0.5 * q.x / q.w + 0.5) * w);
    px[2 * v + 1] = float((0.5 * q.y / q.w + 0.5) * h);
  }
  std::vector<uint8_t> covered(size_t(tx) * size_t(ty), in_front ? 0 : 1);
  if (in_front)
    for (size_t k = 0; k + 2 < base_indices.size(); k += 3) {
      // Back faces (clockwise on screen) are culled in the entry-face pass, so only front faces
      // put pixels in the stencil: theirs are the tiles to march (a tolerance far above the
      // rounding of the edge products keeps every triangle the rasterizer may count as front).
      const float* a = &px[2 * base_indices[k]];
      const float* b = &px[2 * base_indices[k + 1]];
      const float* c2 = &px[2 * base_indices[k + 2]];
      if ((b[0] - a[0]) * (c2[1] - a[1]) - (c2[0] - a[0]) * (b[1] - a[1]) < -0.01f) continue;
      float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
      for (size_t c = 0; c < 3; ++c) {
        const uint32_t v = base_indices[k + c];
        x0 = std::min(x0, px[2 * v]);
        x1 = std::max(x1, px[2 * v]);
        y0 = std::min(y0, px[2 * v + 1]);
        y1 = std::max(y1, px[2 * v + 1]);
      }
      if (!(x1 >= -1.0f && y1 >= -1.0f && x0 <= float(w) + 1.0f && y0 <= float(h) + 1.0f))
        continue;                           // off screen (or not a number)
      auto tile = [](float p, int tiles) {  // clamped before the conversion (p may be huge)
        return int(std::clamp(std::floor(p / float(kTile)), 0.0f, float(tiles - 1)));
      };
      const int i0 = tile(x0 - 1.0f, tx), i1 = tile(x1 + 1.0f, tx);
      const int j0 = tile(y0 - 1.0f, ty), j1 = tile(y1 + 1.0f, ty);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) covered[size_t(j) * tx + i] = 1;
    }
  std::vector<float> quads;
  auto ndc = [](int p, int size) { return float(std::min(p, size)) / float(size) * 2.0f - 1.0f; };
  for (int j = 0; j < ty; ++j)
    for (int i = 0; i < tx;) {
      if (!covered[size_t(j) * tx + i]) {
        ++i;
        continue;
      }
      int e = i;
      while (e < tx && covered[size_t(j) * tx + e]) ++e;
      const float a = ndc(i * kTile, w), b = ndc(e * kTile, w);
      const float c = ndc(j * kTile, h), d = ndc((j + 1) * kTile, h);
      quads.insert(quads.end(), {a, c, b, c, b, d, a, c, b, d, a, d});
      i = e;
    }
  return quads;
}

/// Uploads marchTiles' rectangles and returns their vertex count.
GLsizei Renderer::Impl::uploadMarchTiles(const std::vector<float>& quads, int w, int h) {
  constexpr int kTile = 16;
  const int tx = (w + kTile - 1) / kTile, ty = (h + kTile - 1) / kTile;
  if (quads.size() > tile_vbo_floats || !tile_vbo) {
    tile_vbo_floats = std::max(quads.size(), size_t(12) * size_t(tx) * size_t(ty));
    tile_vbo = gl::createBuffer(gl);
    gl.NamedBufferStorage(tile_vbo.id(), GLsizeiptr(tile_vbo_floats * sizeof(float)), nullptr,
                          GL_DYNAMIC_STORAGE_BIT);
    tile_vao = gl::createVertexArray(gl);
    gl.VertexArrayVertexBuffer(tile_vao.id(), 0, tile_vbo.id(), 0, 2 * sizeof(float));
    gl.EnableVertexArrayAttrib(tile_vao.id(), 0);
    gl.VertexArrayAttribFormat(tile_vao.id(), 0, 2, GL_FLOAT, GL_FALSE, 0);
    gl.VertexArrayAttribBinding(tile_vao.id(), 0, 0);
  }
  if (!quads.empty())
    gl.NamedBufferSubData(tile_vbo.id(), 0, GLsizeiptr(quads.size() * sizeof(float)), quads.data());
  return GLsizei(quads.size() / 2);
}

RenderResult Renderer::Impl::render(const Camera& camera,
                                    const std::optional<std::array<double, 3>>& wind,
                                    const RenderOutputs& outputs) {
  if (!has_model) throw Error("Renderer::render before setModel");
  if (options.mode == RenderMode::kRelief && !relief_ok)
    throw InputError("--mode", fmt::format("relief mode handles at most {} base triangles; use "
                                           "--mode mesh",
                                           kMaxReliefTriangles - 1));
  const auto start = std::chrono::steady_clock::now();
  context->makeCurrent();
  // Across frames: "start" is the time since the previous frame's last phase.
  static PhaseTimer phase("  ");
  phase(gl, "start");
  shadeAtlas();
  const int ss = options.supersample;
  const int W = options.width * ss, H = options.height * ss;
  ensureFrame(W, H, outputs.linear);

  // Camera.
  const glm::dvec3 lo(bmin[0], bmin[1], bmin[2]), hi(bmax[0], bmax[1], bmax[2]);
  const glm::dvec3 target =
      camera.target ? glm::dvec3((*camera.target)[0], (*camera.target)[1], (*camera.target)[2])
                    : 0.5 * (lo + hi);
  const double az = glm::radians(camera.azimuth), el = glm::radians(camera.elevation);
  const double dist = camera.distance * diagonal;
  const glm::dvec3 eye = target + dist * glm::dvec3(std::cos(el) * std::sin(az), std::sin(el),
                                                    std::cos(el) * std::cos(az));
  const glm::dvec3 world_up(0, 1, 0);
  const glm::dvec3 fwd = glm::normalize(target - eye);
  const glm::dvec3 right = glm::normalize(glm::cross(fwd, world_up));
  const glm::dvec3 cam_up = glm::cross(right, fwd);
  const double aspect = double(W) / double(H);
  const double fov = glm::radians(camera.fov);
  const double radius = 0.5 * diagonal;
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const glm::dmat4 view = glm::lookAt(eye, target, world_up);

  // The wind-source ball: centre + unit(wind) * 0.75 diagonal, pulled in until it is in frame.
  std::optional<glm::dvec3> ball;
  const double ball_radius = 0.035 * diagonal;
  double reach = radius;
  if (wind && options.wind_marker) {
    glm::dvec3 w((*wind)[0], (*wind)[1], (*wind)[2]);
    if (glm::length(w) > 1e-12) {
      w = glm::normalize(w);
      const double tan_y = std::tan(0.5 * fov), tan_x = tan_y * aspect;
      double k = 0.75 * diagonal;
      for (int iter = 0; iter < 40; ++iter, k *= 0.96) {
        const glm::dvec4 e = view * glm::dvec4(centre + k * w, 1.0);
        const double depth = -e.z;
        if (depth <= ball_radius * 2) continue;
        const double m = 0.90 - ball_radius / (depth * tan_y);
        if (std::abs(e.x) / (depth * tan_x) <= m && std::abs(e.y) / (depth * tan_y) <= m) break;
        if (k < 0.45 * diagonal) break;
      }
      ball = centre + k * w;
      reach = std::max(reach, glm::length(*ball - centre) + ball_radius);
    }
  }
  const double centre_dist = glm::length(eye - centre);
  const double near = std::max(centre_dist - 1.5 * reach, 1e-3 * diagonal);
  const double far = centre_dist + 1.5 * reach + diagonal;
  const glm::dmat4 proj = glm::perspective(fov, aspect, near, far);
  const glm::mat4 view_proj = glm::mat4(proj * view);

  auto cam = [&](double x, double y, double z) {
    return glm::vec3(glm::normalize(x * right + y * cam_up - z * fwd));
  };
  const glm::vec3 key = cam(-0.55, 0.70, 0.55), fill = cam(0.85, 0.05, 0.45),
                  rim = cam(0.35, 0.45, -0.85);

  const GLenum frame_bufs[] = {GL_COLOR_ATTACHMENT0,
                               outputs.normal ? GLenum(GL_COLOR_ATTACHMENT1) : GLenum(GL_NONE),
                               GL_COLOR_ATTACHMENT2};
  gl.NamedFramebufferDrawBuffers(fbo_frame.id(), 3, frame_bufs);
  const float clear0[4] = {0, 0, 0, 0};
  const float clear1[4] = {1, 1, 1, 1};
  gl.ClearNamedFramebufferfv(fbo_frame.id(), GL_COLOR, 0, clear0);
  if (outputs.normal) gl.ClearNamedFramebufferfv(fbo_frame.id(), GL_COLOR, 1, clear0);
  gl.ClearNamedFramebufferfv(fbo_frame.id(), GL_COLOR, 2, clear1);
  gl.ClearNamedFramebufferfi(fbo_frame.id(), GL_DEPTH_STENCIL, 0, 1.0f, 0);
  gl.Viewport(0, 0, W, H);
  gl.FrontFace(GL_CCW);
  gl.DepthMask(GL_TRUE);
  gl.StencilMask(0xff);
  gl.Disable(GL_STENCIL_TEST);
  if (outputs.linear)
    gl.Disable(GL_FRAMEBUFFER_SRGB);
  else
    gl.Enable(GL_FRAMEBUFFER_SRGB);

  auto common = [&](const gl::Object& p) {
    set3f(p, "uEye", glm::vec3(eye));
    setMat4(p, "uViewProj", view_proj);
    set3f(p, "uKeyDir", key);
    set3f(p, "uFillDir", fill);
    set3f(p, "uRimDir", rim);
    set3f(p, "uUp", glm::vec3(0, 1, 0));
  };
  gl.BindTextureUnit(0, tex_p.id());
  gl.BindTextureUnit(1, tex_n.id());
  gl.BindTextureUnit(2, tex_albedo.id());

  if (options.mode == RenderMode::kRelief) {
    const double max_depth = double(march_depth) * 1.02 + 1e-6 * diagonal;
    const float span =
        float(std::max(4.0 * max_depth, 2.0 * std::sqrt(2.0 * 0.25 * diagonal * max_depth)));
    const bool back_pass = backPassNeeded(eye);
    const gl::Object& id_prog = reliefProgram("id");
    const gl::Object& march_prog = reliefProgram("march");
    const gl::Object& march3_prog = reliefProgram("march3");
    const gl::Object& layers_prog = reliefProgram("layers");
    const gl::Object* back_prog = back_pass ? &reliefProgram("back") : nullptr;
    for (const gl::Object* pp : {&id_prog, &march_prog, &march3_prog, &layers_prog, back_prog}) {
      if (!pp) continue;
      const gl::Object& p = *pp;
      common(p);
      set1f(p, "uMaxSpan", span);
      set1f(p, "uDepthStep", float(max_depth / options.linear_steps));
      set1f(p, "uExitEps", float(1e-5 * diagonal));
      set1i(p, "uLinearSteps", options.linear_steps);
      set1i(p, "uBinarySteps", options.binary_steps);
      set1f(p, "uNear", float(near));
      setMat4(p, "uInvViewProj", glm::mat4(glm::inverse(proj * view)));
      set2f(p, "uViewport", float(W), float(H));
      set3f(p, "uGridMin", grid_min);
      set3f(p, "uGridDims", grid_dims);
      set1f(p, "uGridCell", grid_cell);
    }
    // Eye depth range of the model (bbox corners) for the entry-face depth codes.
    double zlo = 1e300, zhi = -1e300;
    for (int c = 0; c < 8; ++c) {
      const glm::dvec3 corner((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
      const double z = glm::dot(corner - eye, fwd);
      zlo = std::min(zlo, z);
      zhi = std::max(zhi, z);
    }
    const double pad = 0.05 * diagonal;
    set3f(id_prog, "uViewDir", glm::vec3(fwd));
    set2f(id_prog, "uDepthMap", float(zlo - pad), float(1.0 / (zhi - zlo + 2 * pad)));

    // The march's screen tiles, on a helper thread while this one bins the entry faces (the
    // rasterizer threads wait for that scene meanwhile).
    std::vector<float> tile_quads;
    std::exception_ptr tiles_error;
    std::thread tiles_thread([&, view_proj_d = proj * view] {
      try {
        tile_quads = marchTiles(view_proj_d, W, H);
      } catch (...) {
        tiles_error = std::current_exception();
      }
    });
    struct Joiner {
      std::thread& t;
      ~Joiner() {
        if (t.joinable()) t.join();
      }
    } tiles_joiner{tiles_thread};
    gl.BindTextureUnit(5, tri_tex.id());
    gl.BindTextureUnit(7, range_tex.id());
    gl.BindTextureUnit(8, bend_tex.id());
    gl.BindTextureUnit(9, grid_cell_tex.id());
    gl.BindTextureUnit(10, grid_tri_tex.id());
    gl.BindTextureUnit(0, tex_h.id());
    // Entry faces: MAX-blended packed codes (no depth test); the stencil counts them per pixel.
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_id.id());
    gl.ClearNamedFramebufferfv(fbo_id.id(), GL_COLOR, 0, clear0);
    gl.Disable(GL_FRAMEBUFFER_SRGB);
    gl.Disable(GL_DEPTH_TEST);
    gl.Enable(GL_STENCIL_TEST);
    gl.StencilFunc(GL_ALWAYS, 0, 0xff);
    gl.StencilOp(GL_KEEP, GL_KEEP, GL_INCR);
    gl.Enablei(GL_BLEND, 0);
    gl.BlendEquation(GL_MAX);
    gl.Enable(GL_CULL_FACE);
    gl.CullFace(GL_BACK);
    gl.UseProgram(id_prog.id());
    gl.BindVertexArray(base_gl.vao.id());
    gl.DrawElements(GL_TRIANGLES, base_gl.index_count, GL_UNSIGNED_INT, nullptr);
    gl.Disablei(GL_BLEND, 0);
    gl.Disable(GL_CULL_FACE);
    phase(gl, "id pass");
    // The march, over the tiles, where the stencil says the shell is.
    if (!outputs.linear) gl.Enable(GL_FRAMEBUFFER_SRGB);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_frame.id());
    gl.StencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
    gl.BindTextureUnit(3, tex_faces.id());
    tiles_thread.join();
    if (tiles_error) std::rethrow_exception(tiles_error);
    const GLsizei tile_vertices = uploadMarchTiles(tile_quads, W, H);
    gl.BindVertexArray(tile_vao.id());
    if (tile_vertices > 0) {
      // Pixels with one entry face, with two (the nearest, then the farthest), then with three
      // or more: those mark a ray that misses at the nearest face with -(where it ended) - 1
      // as its depth, and the layers pass (the same pixels; the rest discard at once, and only
      // SIMD groups holding such a pixel run it) walks on to the entries in between. Separate
      // draws by the stencil count, as an llvmpipe shader runs both sides of its branches.
      gl.UseProgram(march_prog.id());
      gl.StencilFunc(GL_EQUAL, 1, 0xff);
      gl.DrawArrays(GL_TRIANGLES, 0, tile_vertices);
      gl.StencilFunc(GL_EQUAL, 2, 0xff);
      gl.DrawArrays(GL_TRIANGLES, 0, tile_vertices);
      gl.StencilFunc(GL_LEQUAL, 3, 0xff);  // 3 <= count
      gl.UseProgram(march3_prog.id());
      if (!layers_query) layers_query = gl::createQuery(gl, GL_ANY_SAMPLES_PASSED);
      gl.BeginQuery(GL_ANY_SAMPLES_PASSED, layers_query.id());
      gl.DrawArrays(GL_TRIANGLES, 0, tile_vertices);
      gl.EndQuery(GL_ANY_SAMPLES_PASSED);
      phase(gl, "march");
      // Only where some pixel has three or more entry faces (most views of most models have
      // none): the barrier would end the frame's scene early for nothing.
      gl.BeginConditionalRender(layers_query.id(), GL_QUERY_WAIT);
      gl.TextureBarrier();
      gl.BindTextureUnit(6, tex_hit_depth.id());
      gl.UseProgram(layers_prog.id());
      gl.DrawArrays(GL_TRIANGLES, 0, tile_vertices);
      gl.EndConditionalRender();
    }
    gl.Disable(GL_STENCIL_TEST);
    phase(gl, "layers");
    if (back_prog) {
      gl.CopyImageSubData(tex_color.id(), GL_TEXTURE_2D, 0, 0, 0, 0, tex_mask.id(), GL_TEXTURE_2D,
                          0, 0, 0, 0, W, H, 1);
      gl.BindTextureUnit(4, tex_mask.id());
      gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_frame.id());
      gl.ClearNamedFramebufferfi(fbo_frame.id(), GL_DEPTH_STENCIL, 0, 1.0f, 0);
      gl.Enable(GL_DEPTH_TEST);
      gl.DepthFunc(GL_LESS);
      gl.Enable(GL_CULL_FACE);
      gl.CullFace(GL_FRONT);
      gl.UseProgram(back_prog->id());
      gl.BindVertexArray(base_gl.vao.id());
      gl.DrawElements(GL_TRIANGLES, base_gl.index_count, GL_UNSIGNED_INT, nullptr);
      gl.Disable(GL_CULL_FACE);
    }
    gl.Disable(GL_DEPTH_TEST);
  } else {
    if (texel_index_count < 0) buildTexelMesh();
    uploadSurface();
    const gl::Object& p = program("mesh.vert", "mesh.frag", "", true);
    common(p);
    set1i(p, "uAtlasWidth", aw);
    set2f(p, "uAtlasSize", float(aw), float(ah));
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_frame.id());
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);
    gl.UseProgram(p.id());
    gl.BindVertexArray(vao_empty.id());
    gl.VertexArrayElementBuffer(vao_empty.id(), texel_ibo.id());
    gl.Disable(GL_CULL_FACE);
    if (texel_index_count > 0)
      gl.DrawElements(GL_TRIANGLES, texel_index_count, GL_UNSIGNED_INT, nullptr);
    gl.VertexArrayElementBuffer(vao_empty.id(), 0);
    gl.Disable(GL_DEPTH_TEST);
  }

  if (ball) {
    const gl::Object& p = program("marker.vert", "marker.frag", "", true);
    common(p);
    set3f(p, "uCenter", glm::vec3(*ball));
    set1f(p, "uRadius", float(ball_radius));
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo_frame.id());
    gl.TextureBarrier();
    gl.BindTextureUnit(6, tex_hit_depth.id());
    gl.UseProgram(p.id());
    gl.BindVertexArray(marker.vao.id());
    gl.Enable(GL_CULL_FACE);
    gl.CullFace(GL_BACK);
    gl.DrawElements(GL_TRIANGLES, marker.index_count, GL_UNSIGNED_INT, nullptr);
    gl.Disable(GL_CULL_FACE);
  }
  gl.Disable(GL_FRAMEBUFFER_SRGB);
  gl.check("drawing the frame");
  phase(gl, "marker");

  // Read back (bottom-up), flip, filter, composite.
  RenderResult r;
  const int w = options.width, h = options.height;
  r.width = w;
  r.height = h;
  const size_t big = size_t(W) * size_t(H);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  const GLuint read_fbo = fbo_frame.id();
  gl.NamedFramebufferReadBuffer(read_fbo, GL_COLOR_ATTACHMENT0);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, read_fbo);
  std::vector<uint8_t> color8;
  std::vector<float> colorf;
  if (outputs.linear) {
    colorf.resize(4 * big);
    gl.ReadPixels(0, 0, W, H, GL_RGBA, GL_FLOAT, colorf.data());
  } else {
    color8.resize(4 * big);
    gl.ReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, color8.data());
  }
  std::vector<float> normal_big, depth_big;
  if (outputs.normal) {
    normal_big.resize(4 * big);
    gl.NamedFramebufferReadBuffer(read_fbo, GL_COLOR_ATTACHMENT1);
    gl.ReadPixels(0, 0, W, H, GL_RGBA, GL_FLOAT, normal_big.data());
  }
  if (outputs.depth) {
    depth_big.resize(big);
    gl.NamedFramebufferReadBuffer(read_fbo, GL_COLOR_ATTACHMENT2);
    gl.ReadPixels(0, 0, W, H, GL_RED, GL_FLOAT, depth_big.data());
  }
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  gl.check("reading the frame back");
  phase(gl, "readback");

  const Background& bg = options.background;
  auto background = [&](int y, int c) {  // sRGB
    const float t = h > 1 ? float(y) / float(h - 1) : 0.0f;
    return bg.top[size_t(c)] + (bg.bottom[size_t(c)] - bg.top[size_t(c)]) * t;
  };
  const bool transparent = bg.kind == Background::Kind::kTransparent;
  r.coverage.resize(size_t(w) * h);
  if (!outputs.linear) {
    // 8-bit path (PNG frames): integer box filter and composite; colours are premultiplied
    // (background texels read (0, 0, 0, 0)).
    r.rgba.resize(4 * size_t(w) * h);
    const int n = ss * ss;
    for (int y = 0; y < h; ++y) {
      uint32_t back[3];
      for (int c = 0; c < 3; ++c)
        back[c] = uint32_t(std::lround(std::clamp(background(y, c), 0.0f, 1.0f) * 255.0f));
      uint8_t* out = &r.rgba[4 * size_t(y) * w];
      uint8_t* cov = &r.coverage[size_t(y) * w];
      if (ss == 1) {  // no filter: every texel is background (alpha 0) or object (alpha 1)
        const uint8_t* src = &color8[4 * size_t(H - 1 - y) * W];
        const uint8_t bg_px[4] = {uint8_t(back[0]), uint8_t(back[1]), uint8_t(back[2]),
                                  uint8_t(transparent ? 0 : 255)};
        for (int x = 0; x < w; ++x, out += 4, src += 4) {
          const bool object = src[3] >= 128;
          cov[x] = src[3];
          std::memcpy(out, object ? src : bg_px, 4);
          if (object) out[3] = 255;
        }
        continue;
      }
      for (int x = 0; x < w; ++x, out += 4) {
        uint32_t acc[4] = {0, 0, 0, 0};
        for (int sy = 0; sy < ss; ++sy) {
          const uint8_t* src = &color8[4 * (size_t(H - 1 - (y * ss + sy)) * W + size_t(x * ss))];
          for (int sx = 0; sx < ss; ++sx, src += 4)
            for (int c = 0; c < 4; ++c) acc[c] += src[c];
        }
        const uint32_t alpha = (acc[3] + uint32_t(n / 2)) / uint32_t(n);
        cov[x] = uint8_t(alpha);
        for (int c = 0; c < 3; ++c) {
          uint32_t v;
          if (transparent)
            v = acc[3] ? (acc[c] * 255u + acc[3] / 2) / acc[3] : 0u;
          else
            v = (acc[c] * 255u + back[c] * (255u * uint32_t(n) - acc[3]) + 255u * uint32_t(n) / 2) /
                (255u * uint32_t(n));
          out[c] = uint8_t(std::min(v, 255u));
        }
        out[3] = transparent ? uint8_t(alpha) : uint8_t(255);
      }
    }
  } else {
    const float inv = 1.0f / float(ss * ss);
    r.rgba_linear.resize(4 * size_t(w) * h);
    for (int y = 0; y < h; ++y) {
      float back[3];
      for (int c = 0; c < 3; ++c) back[c] = srgbToLinear(background(y, c));
      for (int x = 0; x < w; ++x) {
        float acc[4] = {0, 0, 0, 0};
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const size_t src = size_t(H - 1 - (y * ss + sy)) * W + size_t(x * ss + sx);
            for (int c = 0; c < 4; ++c) acc[c] += colorf[4 * src + size_t(c)];
          }
        for (float& a : acc) a *= inv;
        const size_t dst = size_t(y) * w + x;
        const float alpha = std::clamp(acc[3], 0.0f, 1.0f);
        r.coverage[dst] = uint8_t(std::lround(alpha * 255.0f));
        for (int c = 0; c < 3; ++c)
          r.rgba_linear[4 * dst + size_t(c)] =
              transparent ? (alpha > 0 ? acc[c] / alpha : 0.0f) : acc[c] + back[c] * (1.0f - alpha);
        r.rgba_linear[4 * dst + 3] = transparent ? alpha : 1.0f;
      }
    }
  }
  // Depth and normals: the nearest sample of each pixel's block (no averaging across edges).
  if (outputs.depth || outputs.normal) {
    if (outputs.depth) r.depth.assign(size_t(w) * h, std::numeric_limits<float>::infinity());
    if (outputs.normal) r.normal.assign(3 * size_t(w) * h, 0.0f);
    const glm::dmat4 inv_proj = glm::inverse(proj);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        size_t best = 0;
        float best_z = 2.0f;
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const size_t src = size_t(H - 1 - (y * ss + sy)) * W + size_t(x * ss + sx);
            const float z =
                outputs.depth ? depth_big[src] : (normal_big[4 * src + 3] > 0 ? 0.5f : 1.0f);
            if (z < best_z) {
              best_z = z;
              best = src;
            }
          }
        const size_t dst = size_t(y) * w + x;
        if (best_z >= 1.0f) continue;
        if (outputs.depth) {
          const glm::dvec4 e = inv_proj * glm::dvec4(0.0, 0.0, 2.0 * best_z - 1.0, 1.0);
          r.depth[dst] = float(-e.z / e.w);
        }
        if (outputs.normal)
          for (int c = 0; c < 3; ++c)
            r.normal[3 * dst + size_t(c)] = normal_big[4 * best + size_t(c)];
      }
  }
  phase(gl, "cpu");
  r.render_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return r;
}

// ---------------------------------------------------------------------------------------------
// Public surface.

Renderer::Renderer(const RenderOptions& options) : impl_(std::make_unique<Impl>()) {
  validateRenderOptions(options, "render options");
  impl_->options = options;
  impl_->context = GlContext::create(options.width, options.height, options.backend);
  impl_->gl.load(*impl_->context);
  impl_->buildMarker();
  // Compile the default programs now, so that a shader problem shows at construction.
  impl_->reliefProgram("id");
  impl_->reliefProgram("march");
  impl_->reliefProgram("march3");
  impl_->reliefProgram("layers");
  impl_->program("mesh.vert", "mesh.frag", "", true);
  impl_->program("marker.vert", "marker.frag", "", true);
}

Renderer::~Renderer() {
  if (impl_ && impl_->context) {
    try {
      impl_->context->makeCurrent();  // GL objects are deleted in this context
    } catch (...) {
    }
  }
}

void Renderer::setModel(const ModelBundle& model) {
  impl_->setModel(model);
}

void Renderer::setDisplacement(const PlanarImage& d, const PlanarImage* eroded_total,
                               const PlanarImage* deposited_total) {
  impl_->setDisplacement(d, eroded_total, deposited_total);
}

RenderResult Renderer::render(const Camera& camera,
                              const std::optional<std::array<double, 3>>& wind_from,
                              const RenderOutputs& outputs) {
  return impl_->render(camera, wind_from, outputs);
}

const RenderOptions& Renderer::options() const {
  return impl_->options;
}

void Renderer::setOptions(const RenderOptions& options) {
  validateRenderOptions(options, "render options");
  const std::optional<GlBackend> backend = impl_->options.backend;
  if (options.heatmap != impl_->options.heatmap ||
      options.exposure_tint != impl_->options.exposure_tint)
    impl_->shading_dirty = true;
  impl_->options = options;
  impl_->options.backend = backend;
}

DisplacementStats Renderer::displacementStats() const {
  return impl_->stats;
}
std::string Renderer::glDescription() const {
  return impl_->context->description();
}
std::array<double, 3> Renderer::bboxMin() const {
  return impl_->bmin;
}
std::array<double, 3> Renderer::bboxMax() const {
  return impl_->bmax;
}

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
