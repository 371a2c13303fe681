// The wind-source ball, lit like the model, a glossy blue; depth-tested by hand against the
// frame's hit depth (the relief passes write depth to a colour target).
layout(binding = WINDWORN_UNIT_HIT_DEPTH) uniform sampler2D uHitDepth;
in vec3 vWorld;
in vec3 vNormal;
layout(location = WINDWORN_OUT_COLOR) out vec4 oColor;
layout(location = WINDWORN_OUT_NORMAL) out vec4 oNormal;
layout(location = WINDWORN_OUT_DEPTH) out float oDepth;

void main() {
  if (gl_FragCoord.z >= texelFetch(uHitDepth, ivec2(gl_FragCoord.xy), 0).r) discard;
  vec3 N = normalize(vNormal);
  oColor = vec4(shade(vWorld, N, vec3(0.06, 0.20, 0.62), 1.0, 0.5), 1.0);
  oNormal = vec4(N, 1.0);
  oDepth = gl_FragCoord.z;
}
