// Screen-space rectangles (NDC xy) over the tiles the shell may cover: the relief march runs
// there only (march_tiles.cpp).
layout(location = WINDWORN_ATTRIB_POSITION) in vec2 aNdc;

void main() {
  gl_Position = vec4(aNdc, 0.0, 1.0);
}
