// Relief mode: the base mesh (outer shell) as it is; the fragment shaders do the rest.
layout(location = WINDWORN_ATTRIB_POSITION) in vec3 aPosition;
out vec3 vWorld;

void main() {
  vWorld = aPosition;
  gl_Position = uViewProj * vec4(aPosition, 1.0);
}
