// Mesh mode: the same appearance and lighting as relief mode at the interpolated texel data;
// holes where the texels are eroded through (the 0.5 contour of the standing flag).
in vec3 vWorld;
in vec3 vNormal;
in vec2 vUv;
in float vStanding;
layout(location = WINDWORN_OUT_COLOR) out vec4 oColor;
layout(location = WINDWORN_OUT_NORMAL) out vec4 oNormal;
layout(location = WINDWORN_OUT_DEPTH) out float oDepth;

void main() {
  if (vStanding < 0.5) discard;
  vec3 N = normalize(vNormal);
  oColor = vec4(shade(vWorld, N, textureLod(uAlbedo, vUv, 0.0).rgb, 1.0, 0.06), 1.0);
  oNormal = vec4(N, 1.0);
  oDepth = gl_FragCoord.z;
}
