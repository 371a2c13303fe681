// Relief mode, pass 2 (screen tiles the shell covers): the ray march for every pixel the stencil
// marks as covered by the shell, from the nearest entry face and, where that ray leaves the shell
// without a hit, from the farthest one. Running per pixel rather than per base-triangle fragment
// keeps llvmpipe's SIMD lanes full (base triangles cover ~10 pixels each, so a forward pass runs
// half-empty 8-lane groups); the early stencil test skips the background inside the tiles.
layout(early_fragment_tests) in;
layout(binding = 3) uniform sampler2D uFaces;  // packed nearest / farthest entry faces
                                               // (relief_id.frag: always normal floats)
uniform mat4 uInvViewProj;
uniform vec2 uViewport;
layout(location = 0) out vec4 oColor;
layout(location = 1) out vec4 oNormal;
layout(location = 2) out float oDepth;  // window-space depth of the hit

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  uvec2 faces = floatBitsToUint(texelFetch(uFaces, p, 0).rg) & 0xfffffu;
  uint near_id = faces.x, far_id = faces.y;
  vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
  vec4 a = uInvViewProj * vec4(ndc, -1.0, 1.0), b = uInvViewProj * vec4(ndc, 1.0, 1.0);
  vec3 dir = normalize(b.xyz / b.w - a.xyz / a.w);
  bool hit = false;
  Frame f;
  float t = 0.0;
  vec3 o = uEye;
  for (int layer = 0; layer < 2 && !hit; ++layer) {
    uint id = layer == 0 ? near_id : far_id;
    if (id == 0u || (layer == 1 && far_id == near_id)) break;
    // Entry point: the view ray meets the entry face's plane.
    Frame fe = enter(int(id) - 1, uEye, dir);
    float te = -fe.s0 / min(fe.ds, -1e-6);
    o = uEye + te * dir;
    hit = march(rebase(fe, te), o, dir, 1e30, f, t);
  }
  if (!hit) discard;
  vec3 X = o + t * dir;
  vec3 N;
  oColor = vec4(shadeHit(f, X, t, N), 1.0);
  oNormal = vec4(N, 1.0);
  vec4 clip = uViewProj * vec4(X, 1.0);
  oDepth = clamp(0.5 + 0.5 * clip.z / clip.w, 0.0, 1.0);
}
