// Mesh mode (the reference): one vertex per atlas texel, gl_VertexID = texel index y * W + x;
// position and normal straight from the per-texel maps; P.w is 1 where the texel has surface,
// 0 where it is eroded through.
layout(binding = WINDWORN_UNIT_SURFACE) uniform sampler2D uP;
uniform int uAtlasWidth;
uniform vec2 uAtlasSize;
out vec3 vWorld;
out vec3 vNormal;
out vec2 vUv;
out float vStanding;

void main() {
  ivec2 tc = ivec2(gl_VertexID % uAtlasWidth, gl_VertexID / uAtlasWidth);
  vec4 pw = texelFetch(uP, tc, 0);
  vec3 p = pw.xyz;
  vWorld = p;
  vStanding = pw.w;
  vNormal = texelFetch(uN, tc, 0).xyz;
  vUv = (vec2(tc) + 0.5) / uAtlasSize;
  gl_Position = uViewProj * vec4(p, 1.0);
}
