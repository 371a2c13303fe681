// Shared by the relief, mesh and marker programs: camera and light uniforms, the atlas's
// appearance textures (normal, albedo: atlas_shading.cpp) and the lighting model. Lights
// are fixed relative to the camera (a studio rig: key upper left, fill right, rim behind), so a
// turntable shows the object turning under constant lighting. Colours are linear; the frame
// buffer (sRGB8 for PNG frames, float for EXR) does the encoding.

uniform vec3 uEye;
uniform mat4 uViewProj;
uniform vec3 uKeyDir;   // unit, towards the key light
uniform vec3 uFillDir;  // unit, towards the fill light
uniform vec3 uRimDir;   // unit, towards the rim light (behind the object)
uniform vec3 uUp;       // world up (sky direction of the ambient term)

// xyz: unit normal of P; rgb: linear albedo (material, tints).
layout(binding = WINDWORN_UNIT_NORMAL) uniform sampler2D uN;
layout(binding = WINDWORN_UNIT_ALBEDO) uniform sampler2D uAlbedo;

// Hemisphere ambient + Lambert key (times its visibility) and fill + a rim term + a soft
// Blinn-Phong lobe (powers by repeated squaring: llvmpipe's pow is costly).
vec3 shade(vec3 X, vec3 N, vec3 albedo, float key_visibility, float gloss) {
  vec3 V = normalize(uEye - X);
  float nv = dot(N, V);
  if (nv < 0.0) {  // seen from behind (a silhouette texel): bend towards the viewer
    N = normalize(N - 1.01 * nv * V);
    nv = dot(N, V);
  }
  float up = 0.5 + 0.5 * dot(N, uUp);
  vec3 ambient = mix(vec3(0.20, 0.19, 0.18), vec3(0.34, 0.36, 0.40), up);
  float key = max(dot(N, uKeyDir), 0.0) * key_visibility;
  float fill = max(dot(N, uFillDir), 0.0);
  float edge = 1.0 - max(nv, 0.0);
  float rim = edge * edge * edge * max(dot(N, uRimDir), 0.0);
  float h = max(dot(N, normalize(uKeyDir + V)), 0.0);
  h *= h;
  h *= h;
  h *= h;
  h *= h;
  h *= h;  // h^32
  vec3 c = albedo * (ambient + vec3(1.00, 0.96, 0.90) * 1.05 * key +
                     vec3(0.55, 0.62, 0.75) * 0.30 * fill) +
           vec3(0.85, 0.90, 1.00) * 0.35 * rim + vec3(gloss * h * key_visibility);
  // Gentle shoulder so highlights do not clip.
  return 1.15 * c / (1.0 + 0.15 * c);
}
