// Relief mode, back-face pass (BACK_PASS = 1; only when the eye is inside or next to the shell):
// for pixels the front layers left empty, e.g. where the near plane cuts the shell, the march
// starts where the view ray leaves the shell and goes back towards the eye.
// Alpha of the front passes.
layout(binding = WINDWORN_UNIT_FRONT_MASK) uniform sampler2D uFrontMask;
uniform float uNear;
in vec3 vWorld;
layout(location = WINDWORN_OUT_COLOR) out vec4 oColor;
layout(location = WINDWORN_OUT_NORMAL) out vec4 oNormal;
layout(location = WINDWORN_OUT_DEPTH) out float oDepth;

void main() {
  if (texelFetch(uFrontMask, ivec2(gl_FragCoord.xy), 0).a > 0.0) discard;
  vec3 dir = normalize(uEye - vWorld);
  Frame f;
  float t;
  float t_end;
  if (!march(enter(gl_PrimitiveID, vWorld, dir), vWorld, dir, distance(vWorld, uEye) - uNear, f, t,
             t_end))
    discard;
  vec3 X = vWorld + t * dir;
  vec3 N;
  oColor = vec4(shadeHit(f, X, t, N), 1.0);
  oNormal = vec4(N, 1.0);
  vec4 clip = uViewProj * vec4(X, 1.0);
  gl_FragDepth = clamp(0.5 + 0.5 * clip.z / clip.w, 0.0, 1.0);
  oDepth = gl_FragDepth;
}
