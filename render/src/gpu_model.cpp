// Uploads of a model's maps, meshes and texel buffers (see gpu_model.h).
#include "gpu_model.h"

namespace windworn::render_detail {

GpuModel uploadModel(const gl::Api& gl, const AtlasMaps& atlas, const ReliefMesh& relief,
                     const EntryGrid& grid) {
  GpuModel m;
  const int W = atlas.width, H = atlas.height;
  m.width = W;
  m.height = H;
  m.surface = gl::makeTexture2D(gl, GL_RGBA32F, W, H, GL_NEAREST);
  m.normal = gl::makeTexture2D(gl, GL_RGBA32F, W, H, GL_LINEAR);
  m.albedo = gl::makeTexture2D(gl, GL_SRGB8_ALPHA8, W, H, GL_LINEAR);
  m.height_field = gl::makeTexture2D(gl, GL_R32F, W, H, GL_LINEAR);
  m.base = gl::uploadIndexedMesh(gl, relief.positions, relief.indices);
  m.triangles = gl::makeTexelBuffer(gl, GL_RGBA32UI, relief.records.data(),
                                    relief.records.size() * sizeof(TriangleRecord));
  m.bends =
      gl::makeTexelBuffer(gl, GL_RGBA32F, relief.bends.data(), relief.bends.size() * sizeof(float));
  m.grid_cells = gl::makeTexelBuffer(gl, GL_R32UI, grid.cell_start.data(),
                                     grid.cell_start.size() * sizeof(uint32_t));
  m.grid_tris = gl::makeTexelBuffer(gl, GL_R32UI, grid.triangles.data(),
                                    grid.triangles.size() * sizeof(uint32_t));
  m.grid_origin = grid.origin;
  m.grid_dims = grid.dims;
  m.grid_cell = grid.cell;
  m.ranges = gl::makeTexelBuffer(gl, GL_RGBA32F, nullptr, relief.records.size() * 4 * sizeof(float),
                                 GL_DYNAMIC_STORAGE_BIT);
  gl.check("uploading the model");
  return m;
}

void uploadHeights(const gl::Api& gl, const GpuModel& model, const Heights& heights) {
  gl.NamedBufferSubData(model.ranges.buffer.id(), 0,
                        GLsizeiptr(heights.ranges.size() * sizeof(float)), heights.ranges.data());
  gl::uploadTexture2D(gl, model.height_field, model.width, model.height, GL_RED, GL_FLOAT,
                      heights.height.data());
}

void uploadNormals(const gl::Api& gl, const GpuModel& model,
                   const std::vector<glm::vec4>& normals) {
  gl::uploadTexture2D(gl, model.normal, model.width, model.height, GL_RGBA, GL_FLOAT,
                      normals.data());
}

void uploadAlbedo(const gl::Api& gl, const GpuModel& model, const std::vector<uint8_t>& albedo) {
  gl::uploadTexture2D(gl, model.albedo, model.width, model.height, GL_RGBA, GL_UNSIGNED_BYTE,
                      albedo.data());
}

void uploadSurface(const gl::Api& gl, const GpuModel& model, const AtlasMaps& atlas,
                   const std::vector<glm::vec3>& surface, const std::vector<uint8_t>* hole) {
  std::vector<glm::vec4> rgba(atlas.texels());
  for (size_t i = 0; i < rgba.size(); ++i)
    rgba[i] = glm::vec4(surface[i], atlas.has_data[i] && !(hole && (*hole)[i]) ? 1.0f : 0.0f);
  gl::uploadTexture2D(gl, model.surface, model.width, model.height, GL_RGBA, GL_FLOAT, rgba.data());
}

void ensureTexelMesh(const gl::Api& gl, GpuModel& model, const AtlasMaps& atlas) {
  if (model.texel_index_count >= 0) return;
  const std::vector<uint32_t> idx = texelMeshIndices(atlas);
  model.texel_ibo = gl::createBuffer(gl);
  if (!idx.empty())
    gl.NamedBufferStorage(model.texel_ibo.id(), GLsizeiptr(idx.size() * sizeof(uint32_t)),
                          idx.data(), 0);
  model.texel_index_count = GLsizei(idx.size());
}

}  // namespace windworn::render_detail
