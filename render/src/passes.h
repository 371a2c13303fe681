// The passes of a frame, one file each: relief mode's entry faces (pass_entry_faces.cpp), march
// and layers (pass_march.cpp) and back faces (pass_back_faces.cpp); mesh mode
// (pass_mesh.cpp); the wind-source marker (pass_marker.cpp). renderer.cpp runs them in that
// order into the frame targets; pass_common.cpp sets the uniforms they share.
#pragma once

#include <vector>

#include "frame_targets.h"
#include "frame_view.h"
#include "gpu_model.h"
#include "phase_timer.h"
#include "programs.h"
#include "windworn/renderer.h"

namespace windworn::render_detail {

/// What every pass of a frame reads.
struct FrameContext {
  const gl::Api& gl;
  Programs& programs;
  const RenderOptions& options;
  const FrameView& view;
  const GpuModel& model;
  const FrameTargets& targets;
  const ModelBox& bounds;  // the model's
};

/// The camera and light uniforms of common.glsl.
void setViewUniforms(const FrameContext& frame, const gl::Object& program);
/// The march uniforms of relief_common.glsl (and relief_march.frag / relief_back.frag), with
/// the depth scale `march_depth` (Heights::march_depth).
void setReliefUniforms(const FrameContext& frame, const gl::Object& program, float march_depth);
/// Binds relief mode's texel buffers and height field to their units.
void bindReliefTextures(const FrameContext& frame);

/// Relief pass 1: the nearest and farthest entry face per pixel (targets.faces) and their count
/// (stencil).
void drawEntryFaces(const FrameContext& frame);

/// Relief pass 2: the march over the screen tiles (march_tiles.h), by the stencil's entry-face
/// count, then the layers pass where some pixel has three or more. Keeps the tile buffer and the
/// occlusion query between frames.
class MarchPass {
 public:
  void draw(const FrameContext& frame, float march_depth, const std::vector<float>& tiles,
            PhaseTimer& phase);

 private:
  gl::Object tile_vbo_, tile_vao_;  // the march's screen rectangles (NDC xy, 6 per run)
  size_t tile_vbo_floats_ = 0;
  gl::Object layers_query_;  // did any pixel with three or more entry faces get marched?
};

/// Relief pass 3: with the eye inside or next to the shell, the back faces for the pixels the
/// front passes left empty.
bool backFacesNeeded(const RenderOptions& options, const glm::dvec3& eye, const ModelBox& bounds,
                     float max_face_depth);
void drawBackFaces(const FrameContext& frame, float march_depth);

/// Mesh mode: the texel triangles, rasterized (GpuModel::texel_ibo; mesh.vert fetches the
/// vertices by gl_VertexID).
class MeshPass {
 public:
  explicit MeshPass(const gl::Api& gl);
  void draw(const FrameContext& frame);

 private:
  gl::Object vao_;  // no attributes: the texel triangles' index buffer only
};

/// The wind-source ball (a unit icosphere), depth-tested by hand against the hit depth.
class MarkerPass {
 public:
  explicit MarkerPass(const gl::Api& gl);
  void draw(const FrameContext& frame);

 private:
  gl::IndexedMesh sphere_;
};

}  // namespace windworn::render_detail
