// The wind-source ball, lit like the model, a glossy blue; depth-tested by hand against the
// frame's hit depth (the relief passes write depth to a colour target).
layout(binding = 6) uniform sampler2D uHitDepth;
in vec3 vWorld;
in vec3 vNormal;
layout(location = 0) out vec4 oColor;
layout(location = 1) out vec4 oNormal;
layout(location = 2) out float oDepth;

void main() {
  if (gl_FragCoord.z >= texelFetch(uHitDepth, ivec2(gl_FragCoord.xy), 0).r) discard;
  vec3 N = normalize(vNormal);
  oColor = vec4(shade(vWorld, N, vec3(0.06, 0.20, 0.62), 1.0, 0.5), 1.0);
  oNormal = vec4(N, 1.0);
  oDepth = gl_FragCoord.z;
}
