// Binding points shared by the renderer's C++ and its GLSL: texture units (the samplers'
// layout(binding = ...)), vertex attribute locations and fragment outputs (= colour attachments
// of the frame buffers). Written in the common subset of C and GLSL (#define of integer
// literals, // comments): the passes #include it, and the shader loader (programs.cpp) puts it
// in front of every shader, after #version and the feature switches.
#ifndef WINDWORN_RENDER_BINDINGS_H
#define WINDWORN_RENDER_BINDINGS_H

// Texture units.
#define WINDWORN_UNIT_SURFACE 0     // uP: mesh mode's P and has-data flag, per texel
#define WINDWORN_UNIT_NORMAL 1      // uN: unit normal of P, per texel
#define WINDWORN_UNIT_ALBEDO 2      // uAlbedo: albedo, per texel
#define WINDWORN_UNIT_FACES 3       // uFaces: packed nearest / farthest entry faces, per pixel
#define WINDWORN_UNIT_FRONT_MASK 4  // uFrontMask: the front passes' colour, per pixel
#define WINDWORN_UNIT_TRIANGLES 5   // uTris: triangle records (texel buffer)
#define WINDWORN_UNIT_HIT_DEPTH 6   // uHitDepth: the frame's hit depth, per pixel
#define WINDWORN_UNIT_RANGES 7      // uRanges: per-triangle depth ranges (texel buffer)
#define WINDWORN_UNIT_BENDS 8       // uBend: per-triangle edge bends (texel buffer)
#define WINDWORN_UNIT_GRID_CELLS 9  // uGridCells: entry grid, list start per cell
#define WINDWORN_UNIT_GRID_TRIS 10  // uGridTris: entry grid, triangle lists
#define WINDWORN_UNIT_HEIGHT 11     // uH: relief height field, per texel

// Vertex attributes (and the vertex buffer binding that feeds them).
#define WINDWORN_ATTRIB_POSITION 0  // aPosition (vec3, meshes) / aNdc (vec2, screen tiles)

// Fragment outputs: colour attachments of the frame buffer (frame_targets.cpp).
#define WINDWORN_OUT_COLOR 0   // oColor: linear colour, alpha = coverage
#define WINDWORN_OUT_NORMAL 1  // oNormal: world normal, w = 1 on the object
#define WINDWORN_OUT_DEPTH 2   // oDepth: window-space depth of the hit
// The entry-face pass's only output (its own frame buffer).
#define WINDWORN_OUT_FACES 0  // oFaces: packed entry faces

#endif
