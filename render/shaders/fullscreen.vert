// Screen-space rectangles (NDC xy) over the tiles the shell may cover: the relief march runs
// there only (Renderer::Impl::marchTiles).
layout(location = 0) in vec2 aNdc;

void main() {
  gl_Position = vec4(aNdc, 0.0, 1.0);
}
