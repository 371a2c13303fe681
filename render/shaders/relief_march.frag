// Relief mode, pass 2 (screen tiles the shell covers): the ray march for every pixel the stencil
// marks as covered by the shell, from the nearest entry face and, where that ray leaves the shell
// without a hit, from the farthest one (LAYERS 0: pixels with one or two entry faces); with
// three or more (LAYERS 1) a miss at the nearest is marked, and LAYERS 2 (the same pixels) walks
// on to the entries in between. Running per pixel rather than per base-triangle fragment
// keeps llvmpipe's SIMD lanes full (base triangles cover ~10 pixels each, so a forward pass runs
// half-empty 8-lane groups); the early stencil test skips the background inside the tiles.
layout(early_fragment_tests) in;
#if LAYERS == 2
// The march's depth: < 0 marks this pass's pixels.
layout(binding = WINDWORN_UNIT_HIT_DEPTH) uniform sampler2D uHitDepth;
#endif
// Packed nearest / farthest entry faces (relief_id.frag: always normal floats).
layout(binding = WINDWORN_UNIT_FACES) uniform sampler2D uFaces;
uniform mat4 uInvViewProj;
uniform vec2 uViewport;
layout(location = WINDWORN_OUT_COLOR) out vec4 oColor;
layout(location = WINDWORN_OUT_NORMAL) out vec4 oNormal;
layout(location = WINDWORN_OUT_DEPTH) out float oDepth;  // window-space depth of the hit

// The march from where the view ray meets the plane of entry face `tri`; `o` that point,
// `end` the eye distance where the march stopped.
bool marchFromFace(int tri, vec3 dir, out vec3 o, out Frame f, out float t, out float end) {
  Frame fe = enter(tri, uEye, dir);
  float te = -fe.s0 / min(fe.ds, -1e-6);
  o = uEye + te * dir;
  float t_end;
  bool hit = march(rebase(fe, te), o, dir, 1e30, f, t, t_end);
  end = te + t_end;
  return hit;
}

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
#if LAYERS == 2
  float mark = texelFetch(uHitDepth, p, 0).r;
  if (mark >= 0.0) discard;  // settled by the march
#endif
  uvec2 faces = floatBitsToUint(texelFetch(uFaces, p, 0).rg) & 0xfffffu;
  const bool more_layers = LAYERS == 1;  // entry faces besides the nearest and the farthest
  uint near_id = faces.x, far_id = faces.y;
  vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
  vec4 a = uInvViewProj * vec4(ndc, -1.0, 1.0), b = uInvViewProj * vec4(ndc, 1.0, 1.0);
  vec3 dir = normalize(b.xyz / b.w - a.xyz / a.w);
  bool hit = false;
  Frame f;
  float t = 0.0;
  vec3 o = uEye;
#if LAYERS < 2
  // The nearest entry face, then (a ray that left the shell without a hit) the farthest, where
  // the pixel has only these two; with more, the rest is the layers pass's (below).
  float pos = 0.0;  // eye distance where the first march ended
  for (int layer = 0; layer < 2 && !hit; ++layer) {
    uint id = layer == 0 ? near_id : far_id;
    if (id == 0u || (layer == 1 && (far_id == near_id || more_layers))) break;
    hit = marchFromFace(int(id) - 1, dir, o, f, t, pos);
  }
  if (!hit && more_layers) {  // for the layers pass: where to go on from
    oColor = vec4(0.0);
    oNormal = vec4(0.0);
    oDepth = -1.0 - pos;
    return;
  }
#else
  // The layers pass: only pixels the march marked (negative depth). From where that march ended,
  // the grid walk finds the next entry face up to the farthest one, twice; then the farthest.
  float pos = -1.0 - mark;
  Frame ff = enter(int(far_id) - 1, uEye, dir);
  float far_s = -ff.s0 / min(ff.ds, -1e-6);
  bool far_done = false;
  for (int layer = 0; layer < 3 && !hit && !far_done; ++layer) {
    int tri;
    float s;
    if (layer == 2 || far_s - pos <= 0.0 ||
        !nextEntry(uEye + pos * dir, dir, far_s - pos + 1e-4 * uMaxSpan, tri, s) ||
        tri == int(far_id) - 1) {
      tri = int(far_id) - 1;
      far_done = true;
    }
    float end;
    hit = marchFromFace(tri, dir, o, f, t, end);
    pos = max(pos, end);
  }
  if (!hit) {  // background after all
    oColor = vec4(0.0);
    oNormal = vec4(0.0);
    oDepth = 1.0;
    return;
  }
#endif
  if (!hit) discard;
  vec3 X = o + t * dir;
  vec3 N;
  oColor = vec4(shadeHit(f, X, t, N), 1.0);
  oNormal = vec4(N, 1.0);
  vec4 clip = uViewProj * vec4(X, 1.0);
  oDepth = clamp(0.5 + 0.5 * clip.z / clip.w, 0.0, 1.0);
}
