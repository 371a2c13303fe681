// Relief mode, between the march and the layers pass: keeps (for the stencil increment) only the
// pixels the march left to later shell layers, which it marked with a negative depth.
layout(binding = 6) uniform sampler2D uHitDepth;

void main() {
  if (texelFetch(uHitDepth, ivec2(gl_FragCoord.xy), 0).r >= 0.0) discard;
}
