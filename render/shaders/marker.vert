// The wind-source ball: a unit icosphere scaled and moved into place.
layout(location = WINDWORN_ATTRIB_POSITION) in vec3 aPosition;
uniform vec3 uCenter;
uniform float uRadius;
out vec3 vWorld;
out vec3 vNormal;

void main() {
  vNormal = aPosition;
  vWorld = uCenter + uRadius * aPosition;
  gl_Position = uViewProj * vec4(vWorld, 1.0);
}
