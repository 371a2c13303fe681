// The relief ray march (seed §3.5; Policarpo, Oliveira & Comba 2005, "Real-time relief mapping
// on arbitrary polygonal surfaces"), shared by the full-screen march (relief_march.frag) and the
// back-face pass (relief_back.frag).
//
// A ray enters the shell at a point of base triangle T. It is marched through the shell layer in
// the tangent frame of the base triangle under the current ray point: the point is projected
// along the face normal, its barycentric coordinates give the atlas uv (and, when they leave the
// triangle, the adjacent triangle to continue in, so the march crosses seams between charts and
// sharp rims like any other edge), and its height above the face plane is compared with that of
// the displaced surface P(uv) = B(uv) - d(uv) N_B(uv) above the same face, sampled from the
// atlas (uH: the height of P above the plane of the base triangle that owns the texel; faces
// meet at their edges, so heights agree there up to the dihedral angle times a texel). The search
// interval comes from per-triangle depth ranges (a min-max bound over the ring of triangles
// around the entry face); linear search with safe steps (the height above the surface divided by
// the fastest rate at which the gap can close, from a per-triangle bound on the surface's slope:
// never through the surface, and at least the standard depth resolution), then binary refinement
// and a final secant step. A ray that climbs back above the face plane has left the shell without
// a hit: it is discarded, which gives the displaced silhouette (what Chen & Chang 2008 obtain with
// per-vertex curvature). Texels without data (not valid and not a seam destination) count as no
// surface.
//
// llvmpipe runs shaders as SIMD lanes under masks: both sides of every branch execute (so does
// the body of a loop no lane enters, once), only further iterations of a loop that no lane
// continues are skipped, and an iteration of the march loop costs several texture fetches. So
// features are compile-time switches (BACK_PASS, SELF_SHADOWS), triangle records are 64 bytes in
// a texel buffer (storage-buffer loads run lane by lane), the linear search takes safe steps,
// faces are extrapolated across edges inside a chart (by a per-triangle overhang that keeps the
// height error below a quarter pixel: far on flat parts, little on curved ones, never across a
// seam) before the march moves on, and the march is a loop of "rounds": steps inside one face,
// then one edge crossing for the lanes that left it.

// A base triangle (64 bytes, four RGBA32UI texels of a texel buffer: llvmpipe gathers texels as
// vectors but loads storage buffers lane by lane): barycentric planes as affine functions of world
// position (the face normal is their cross product), the face plane's offset, atlas uvs (edge
// vectors as half floats), and packed neighbours (20 bits each: the triangle across the edge
// opposite vertex 0, 1, 2, 0xfffff = none; bits 60-62: that edge is a uv seam). Texel 0: bary1
// (barycentric 1 of X's projection: dot(xyz, X) + w), 1: bary2 (barycentric 2), 2: x: face plane
// offset (height = dot(n, X) + x), yz: uv of vertex 0, w: overhang (barycentric units) across
// edges that are not seams, 3: x: uv1 - uv0, y: uv2 - uv0 (packHalf2x16), z, w: neighbours and
// seam bits. Fetched as integers: packed bits read as floats could form NaN patterns, which float
// moves may canonicalize.
layout(binding = WINDWORN_UNIT_TRIANGLES) uniform usamplerBuffer uTris;
// Per triangle, updated with the displacement: x, y = shallowest and deepest P below the face
// plane over the triangles sharing a vertex with it; z = how far (laterally) a ray entering the
// face travels at least before it can leave that ring; w = a bound on the slope of the height
// field (|dH| per unit of lateral distance) over two rings of triangles around the face.
layout(binding = WINDWORN_UNIT_RANGES) uniform samplerBuffer uRanges;
// Per triangle: xyz = the bend k_e of each edge (opposite vertex e): where the face is
// extrapolated across edge e (barycentric b_e < 0), the texels belong to the neighbour, whose
// heights are over its own plane; the face's plane lies k_e * b_e above it there.
layout(binding = WINDWORN_UNIT_BENDS) uniform samplerBuffer uBend;
// The base triangles in a uniform grid (entry_grid.cpp): per cell (x fastest)
// the start of its list in uGridTris, one more entry at the end.
layout(binding = WINDWORN_UNIT_GRID_CELLS) uniform usamplerBuffer uGridCells;
layout(binding = WINDWORN_UNIT_GRID_TRIS) uniform usamplerBuffer uGridTris;
uniform vec3 uGridMin;   // corner of cell (0, 0, 0)
uniform vec3 uGridDims;  // cells along x, y, z
uniform float uGridCell; // cell size

// Height of P above its owner face; no data: -1e10.
layout(binding = WINDWORN_UNIT_HEIGHT) uniform sampler2D uH;

uniform float uMaxSpan;    // longest march along a ray, model units
uniform float uDepthStep;  // depth resolution of the linear search: deepest P / linear steps
uniform float uExitEps;    // height above the face plane that counts as outside the shell
uniform int uLinearSteps;
uniform int uBinarySteps;
const float kMaxSafeSteps = 8.0;  // longest safe step of the linear search, in linear steps
// Most rays need 1-4 rounds (a round: the steps inside one face, then an edge crossing), but a
// ray running along a concave edge (the torus's inner equator seen from the side) crosses it
// back and forth, often without advancing (a gap under the edge: the face is stretched a
// little); at 64 rounds such rays gave up and left holes inside the silhouette. Only the SIMD
// groups with such a ray pay for the extra rounds.
const int kMaxRounds = 192;

// The base triangle the ray is in: the ray's height above the face plane and its atlas uv as
// linear functions of the ray parameter t (ray o + t dir), and the interval [t0, t1] over which
// the march stays with this face (its projection inside the triangle, or at most the triangle's
// overhang beyond an edge that is not a seam).
struct Frame {
  int tri;
  float s0, ds;   // height above the face plane: s0 + t ds
  vec2 b0, db;    // barycentrics 1, 2 of the projection: b0 + t db
  vec2 uv0, duv;  // atlas uv: uv0 + t duv
  float t0, t1;
  ivec3 nb;
  vec3 margin;    // per edge: how far below 0 its barycentric may go
  vec3 bend;      // per edge: uBend
};

// Texels 0 and 1 of triangle t's record (its barycentric planes) and its unit face normal.
void facePlanes(int t, out vec4 q1, out vec4 q2, out vec3 n) {
  q1 = uintBitsToFloat(texelFetch(uTris, 4 * t));
  q2 = uintBitsToFloat(texelFetch(uTris, 4 * t + 1));
  n = normalize(cross(q1.xyz, q2.xyz));
}

Frame enter(int t, vec3 o, vec3 dir) {
  Frame f;
  f.tri = t;
  vec4 q1, q2;
  vec3 n;
  facePlanes(t, q1, q2, n);
  vec4 uv = uintBitsToFloat(texelFetch(uTris, 4 * t + 2));
  uvec4 misc = texelFetch(uTris, 4 * t + 3);
  vec2 e1 = unpackHalf2x16(misc.x), e2 = unpackHalf2x16(misc.y);
  uint lo = misc.z, hi = misc.w;
  uvec3 nb = uvec3(lo & 0xfffffu, (lo >> 20) | ((hi & 0xffu) << 12), (hi >> 8) & 0xfffffu);
  f.nb = ivec3(mix(ivec3(nb), ivec3(-1), equal(nb, uvec3(0xfffffu))));
  uvec3 seam = (uvec3(hi) >> uvec3(28u, 29u, 30u)) & 1u;
  f.margin = mix(vec3(uv.w), vec3(1e-5), equal(seam, uvec3(1u)));
  f.bend = texelFetch(uBend, t).xyz;
  f.s0 = dot(n, o) + uv.x;
  f.ds = dot(n, dir);
  f.b0 = vec2(dot(q1.xyz, o) + q1.w, dot(q2.xyz, o) + q2.w);
  f.db = vec2(dot(q1.xyz, dir), dot(q2.xyz, dir));
  f.uv0 = uv.yz + f.b0.x * e1 + f.b0.y * e2;
  f.duv = f.db.x * e1 + f.db.y * e2;
  // Where each barycentric crosses -margin, rising (entering) or falling (leaving).
  vec3 b = vec3(1.0 - f.b0.x - f.b0.y, f.b0) + f.margin;
  vec3 db = vec3(-f.db.x - f.db.y, f.db);
  vec3 tc = -b / db;
  bvec3 rising = greaterThanEqual(db, vec3(0.0));
  vec3 enter_t = mix(vec3(-1e30), tc, rising);
  vec3 leave_t = mix(tc, vec3(1e30), rising);
  f.t0 = max(enter_t.x, max(enter_t.y, enter_t.z));
  f.t1 = min(leave_t.x, min(leave_t.y, leave_t.z));
  return f;
}

// The same frame for the ray's origin moved to o + dt dir.
Frame rebase(Frame f, float dt) {
  f.s0 += dt * f.ds;
  f.b0 += dt * f.db;
  f.uv0 += dt * f.duv;
  f.t0 -= dt;
  f.t1 -= dt;
  return f;
}

// One edge crossing towards the triangle under the ray point at t. Where the projections of two
// faces leave a gap (under a concave edge) or at a border, the current face is extrapolated a
// little further instead. `strict`: cross the edge the point is beyond (ignoring the overhang);
// returns false when there is no neighbour to go to.
bool crossEdge(inout Frame f, vec3 o, vec3 dir, float t, inout int from, bool strict) {
  vec2 b2 = f.b0 + t * f.db;
  vec3 b = vec3(1.0 - b2.x - b2.y, b2) + (strict ? vec3(0.0) : f.margin);
  float m = min(b.x, min(b.y, b.z));
  int next = b.x == m ? f.nb.x : (b.y == m ? f.nb.y : f.nb.z);
  if (next < 0 || next == from) {
    f.t0 = min(f.t0, t - 0.01 * uMaxSpan);
    f.t1 = max(f.t1, t + 0.01 * uMaxSpan);
    return false;
  }
  from = f.tri;
  f = enter(next, o, dir);
  return true;
}

// True when the ray point at t projects inside the face itself (not in its overhang).
bool onFace(Frame f, float t) {
  vec2 b2 = f.b0 + t * f.db;
  return min(1.0 - b2.x - b2.y, min(b2.x, b2.y)) >= -1e-4;
}

// Height of the ray point above the displaced surface: > 0 in the shell layer, <= 0 inside the
// object; where the atlas has no data the surface is infinitely deep.
float field(Frame f, float t) {
  vec2 b2 = f.b0 + t * f.db;
  vec3 beyond = min(vec3(1.0 - b2.x - b2.y, b2), vec3(0.0));  // < 0 past an edge
  return f.s0 + t * f.ds - textureLod(uH, f.uv0 + t * f.duv, 0.0).r - dot(f.bend, beyond);
}

// Bisection of [t_out (outside, f_out), t_in (inside, f_in)] in frame f (the bracket is one step
// long, so the face is extrapolated across an edge), then a secant step.
float refine(Frame f, float t_out, float f_out, float t_in, float f_in) {
  for (int i = 0; i < uBinarySteps; ++i) {
    float t = 0.5 * (t_out + t_in);
    float v = field(f, t);
    bool inside = v <= 0.0;
    t_in = inside ? t : t_in;
    f_in = inside ? v : f_in;
    t_out = inside ? t_out : t;
    f_out = inside ? f_out : v;
  }
  if (f_out > 1e6 || f_out - f_in <= 0.0) return t_in;
  return t_out + (t_in - t_out) * (f_out / (f_out - f_in));
}

#if SELF_SHADOWS
// Key-light visibility of a surface point: a second march towards the light through the shell
// layer; 0 when it runs into the surface before it leaves the shell.
float keyVisibility(int tri, vec3 X, vec3 N) {
  vec3 o = X + N * (2.0 * uDepthStep);
  Frame f = enter(tri, o, uKeyDir);
  // Up to where the ray rises above this face (a light nearly parallel to the face is taken at
  // a grazing 3 degrees, so the span and steps vary continuously over the surface).
  float span = min(max(-f.s0, 0.0) / max(f.ds, 0.05) + uExitEps, uMaxSpan);
  int steps = max(uLinearSteps / 2, 4);
  float dt = span / float(steps);
  float visible = 1.0;
  bool done = false;
  bool strict = false;
  int from = -1;
  int i = 1;
  for (int round = 0; round < 24 && !done; ++round) {
    for (; i <= steps; ++i) {
      float t = float(i) * dt;
      if (t < f.t0 || t > f.t1) break;
      if (f.s0 + t * f.ds > uExitEps) {  // left the shell (unless in a concave overhang)
        done = onFace(f, t);
        strict = !done;
        break;
      }
      if (field(f, t) <= 0.0) {
        visible = 0.0;
        done = true;
        break;
      }
    }
    if (i > steps) done = true;
    if (!done) {
      const bool moved = crossEdge(f, o, uKeyDir, float(i) * dt, from, strict);
      if (strict && !moved) done = true;
      strict = false;
    }
  }
  return visible;
}
#endif


// Marches from o (on or inside the face of frame f, entered for this ray) along dir up to
// t_limit. Front semantics: the first crossing into the object. BACK_PASS: the ray runs from the
// shell's exit point back towards the eye, and the last crossing out of the object on that way
// is the first one seen from the eye. Returns true on a hit; f_hit is the face frame there and
// t_hit the ray parameter.
bool march(Frame f, vec3 o, vec3 dir, float t_limit, out Frame f_hit, out float t_hit,
           out float t_end) {
  int tri = f.tri;
  // Start where the ray reaches the shallowest surface around this face (unless it could leave
  // the ring of faces before); the shortest step is the standard relief-mapping depth resolution
  // (deepest P / linear steps), or a span fraction for grazing rays. Safe steps use the slope
  // bound of the entry face's two rings of triangles; beyond them (grazing rays) the longest step
  // (kMaxSafeSteps) bounds what a step could skip.
  vec4 range = texelFetch(uRanges, tri);
  float c = max(-f.ds, 1e-4);
  float sine = sqrt(max(1.0 - c * c, 1e-8));
#if BACK_PASS
  float t_start = 0.0;
#else
  float t_start = max(min(range.x / c, range.z / sine), 0.0);
#endif
  // The shortest step: the depth resolution of the entry face's ring (its deepest P / linear
  // steps), between an eighth of and the model's depth scale (uDepthStep), so a shallow ring is
  // searched finely and a few deep spikes elsewhere do not coarsen every ray.
  float ring_step = clamp(range.y / float(uLinearSteps), 0.125 * uDepthStep, uDepthStep);
  float dt = max(min(ring_step / c, uMaxSpan / float(uLinearSteps)), 1e-5 * uMaxSpan);
  t_limit = min(t_limit, t_start + 4.0 * uMaxSpan);
  int iterations = 2 * uLinearSteps;
#if BACK_PASS
  float slope = -1.0;  // uniform steps (the ray starts inside the object)
#else
  float slope = range.w;
#endif
  float t = t_start;

  bool found = false;
  bool done = false;
  float t_out = 0.0, f_out = 1e30, t_in = 0.0, f_in = 0.0;
  f_hit = f;
#if BACK_PASS
  bool was_inside = false;
  float t_prev = 0.0, f_prev = 1e30;
#endif
  int from = -1;
  int i = 0;
  int extensions = 0;
  bool strict = false;
  for (int round = 0; round < kMaxRounds && !done; ++round) {
    // Safe step: moving dt' along the ray closes the gap v above the surface by at most
    // (descent + slope * lateral) dt'; at least dt, at most kMaxSafeSteps dt, and dt where
    // texels without data reach into the sample (v huge).
    float rate = -f.ds + slope * sqrt(max(1.0 - f.ds * f.ds, 0.0));
    float inv_rate = slope >= 0.0 && rate > 0.0 ? 1.0 / rate : 0.0;
    bool above = false;
    for (; i <= iterations; ++i) {
      if (t < f.t0 || t > f.t1) break;  // left the face: cross an edge below
      if (t > t_limit) {  // too far
        done = true;
        break;
      }
      if (f.s0 + t * f.ds > uExitEps) {  // above the face plane: left the shell (see below)
        above = true;
        break;
      }
      float v = field(f, t);
      bool inside = v <= 0.0;
#if BACK_PASS
      if (!inside && was_inside) {  // leaving the object towards the eye: a candidate
        t_in = t_prev;
        f_in = f_prev;
        t_out = t;
        f_out = v;
        found = true;
        f_hit = f;
      }
      was_inside = inside;
      t_prev = t;
      f_prev = v;
#else
      if (inside) {
        if (i == 0 && extensions == 0) {  // inside at the start: bracket back to the shell
          t_out = 0.0;
          f_out = 1e30;
        }
        t_in = t;
        f_in = v;
        found = true;
        done = true;  // f stays the hit's frame (no crossing follows)
        break;
      }
      t_out = t;
      f_out = v;
#endif
      t += v < uMaxSpan ? clamp(v * inv_rate, dt, kMaxSafeSteps * dt) : dt;
    }
    if (above) {
      // Above the face plane: the ray left the shell, unless this is the face's overhang over
      // a concave edge, where the next face rises above the extended plane: move there and
      // look again.
      done = onFace(f, t);
      strict = !done;
    }
    if (i > iterations) {
      // Still inside the shell layer after the step budget (a grazing ray along a concave part,
      // where the layer bends towards the ray): go on with steps twice as long, twice.
      if (extensions < 2 && !found) {
        dt *= 2.0;
        i = 0;
        ++extensions;
        continue;
      }
      done = true;
    }
    if (!done) {
      const bool moved = crossEdge(f, o, dir, t, from, strict);
      if (strict && !moved) done = true;  // no face to go to: the ray did leave the shell
      strict = false;
    }
  }
#if !BACK_PASS
  f_hit = f;
#endif
  t_hit = found ? refine(f_hit, t_out, f_out, t_in, f_in) : 0.0;
  t_end = t;
  return found;
}

#if !BACK_PASS
// Where the ray p + s dir (0 < s < s_max) next enters the shell: the nearest base triangle it
// crosses against its normal, by a walk through the grid's cells (3D DDA), a bounded number of
// cells and of triangles per cell. For a ray that left the shell between the nearest and the
// farthest entry face of its pixel, which the entry-face pass does not record.
bool nextEntry(vec3 p, vec3 dir, float s_max, out int tri_hit, out float s_hit) {
  const int kMaxCells = 96, kMaxPerCell = 48;
  ivec3 dims = ivec3(uGridDims + 0.5);
  vec3 g = (p - uGridMin) / uGridCell;
  ivec3 cell = clamp(ivec3(floor(g)), ivec3(0), dims - 1);
  ivec3 stepv = ivec3(greaterThanEqual(dir, vec3(0.0))) * 2 - 1;
  vec3 inv = 1.0 / mix(vec3(1e-30), dir, greaterThan(abs(dir), vec3(1e-30)));
  vec3 boundary = uGridMin + (vec3(cell) + vec3(greaterThan(stepv, ivec3(0)))) * uGridCell;
  vec3 t_max = (boundary - p) * inv;
  vec3 t_delta = abs(inv) * uGridCell;
  float eps = 1e-6 * uMaxSpan;
  s_hit = s_max;
  tri_hit = -1;
  for (int i = 0; i < kMaxCells; ++i) {
    int c = (cell.z * dims.y + cell.y) * dims.x + cell.x;
    uint a = texelFetch(uGridCells, c).r, b = texelFetch(uGridCells, c + 1).r;
    b = min(b, a + uint(kMaxPerCell));
    for (uint k = a; k < b; ++k) {
      int t = int(texelFetch(uGridTris, int(k)).r);
      vec4 q1, q2;
      vec3 n;
      facePlanes(t, q1, q2, n);
      float w = uintBitsToFloat(texelFetch(uTris, 4 * t + 2).x);
      float ds = dot(n, dir);
      if (ds >= -1e-6) continue;  // parallel or leaving: not an entry
      float s = -(dot(n, p) + w) / ds;
      if (s <= eps || s >= s_hit) continue;
      vec3 x = p + s * dir;
      float b1 = dot(q1.xyz, x) + q1.w, b2 = dot(q2.xyz, x) + q2.w;
      if (min(1.0 - b1 - b2, min(b1, b2)) < -1e-5) continue;
      s_hit = s;
      tri_hit = t;
    }
    float cell_exit = min(t_max.x, min(t_max.y, t_max.z));
    if (tri_hit >= 0 && s_hit <= cell_exit) break;  // nothing nearer in later cells
    if (cell_exit >= s_max) break;
    if (t_max.x <= t_max.y && t_max.x <= t_max.z) {
      cell.x += stepv.x;
      t_max.x += t_delta.x;
    } else if (t_max.y <= t_max.z) {
      cell.y += stepv.y;
      t_max.y += t_delta.y;
    } else {
      cell.z += stepv.z;
      t_max.z += t_delta.z;
    }
    if (any(lessThan(cell, ivec3(0))) || any(greaterThanEqual(cell, dims))) break;
  }
  return tri_hit >= 0;
}
#endif

// Colour (linear), world normal of a hit.
vec3 shadeHit(Frame f, vec3 X, float t, out vec3 N) {
  vec2 uv = f.uv0 + t * f.duv;
  N = normalize(textureLod(uN, uv, 0.0).xyz);
#if SELF_SHADOWS
  float visibility = keyVisibility(f.tri, X, N);
#else
  float visibility = 1.0;
#endif
  return shade(X, N, textureLod(uAlbedo, uv, 0.0).rgb, visibility, 0.06);
}
