// Relief mode, pass 1: through which base triangles the view ray enters the shell. Every front
// face fragment packs its quantized eye depth (11 bits, over the model's depth range) above its
// triangle index + 1 (20 bits) into a positive float, and MAX blending keeps, per pixel, the
// nearest entry face (depth code inverted) and the farthest one: two shell layers from one
// raster pass, where a torus has at most two. The stencil counts the entry faces (a ray with more
// than two enters the shell between them: relief_march.frag).
in vec3 vWorld;
uniform vec3 uViewDir;   // unit camera forward
uniform vec2 uDepthMap;  // eye depth -> [0, 1]: (depth - x) * y
layout(location = WINDWORN_OUT_FACES) out vec2 oFaces;

void main() {
  uint id = (uint(gl_PrimitiveID) + 1u) & 0xfffffu;
  float z = clamp((dot(vWorld - uEye, uViewDir) - uDepthMap.x) * uDepthMap.y, 0.0, 1.0);
  uint q = 8u + uint(z * 2030.0);  // 8..2038: normal positive floats, never inf or nan
  oFaces = vec2(uintBitsToFloat(((2046u - q) << 20) | id), uintBitsToFloat((q << 20) | id));
}
