/* C test of the SliceKit ABI: every entry point, bad input, cancellation,
 * and agreement with the CLI.
 * Usage: test_ffi MESH CLI_MSP.csv [CLI.seg [CLI_SKELETON.json [CLI_500_FACES.off
 *        [CLI_SEGMENT_OPTIONS_DIR]]]]
 * Prints "N passed, M failed" and exits nonzero on any failure. */
#define _POSIX_C_SOURCE 199309L
#include "slicekit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static int passed = 0, failed = 0;
#define CHECK(cond, ...)                                              \
  do {                                                                \
    if (cond) {                                                       \
      passed++;                                                       \
    } else {                                                          \
      failed++;                                                       \
      fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);            \
      fprintf(stderr, __VA_ARGS__);                                   \
      fprintf(stderr, " (last error: %s)\n", sk_last_error());        \
    }                                                                 \
  } while (0)

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* A torus with nu*nv*2 triangles. */
static SkMesh* torus(int nu, int nv) {
  size_t n = (size_t)nu * nv;
  double* p = malloc(3 * n * sizeof *p);
  uint32_t* t = malloc(6 * n * sizeof *t);
  for (int i = 0; i < nu; i++)
    for (int j = 0; j < nv; j++) {
      double u = 6.283185307179586 * i / nu, v = 6.283185307179586 * j / nv, r = 3 + cos(v);
      double* q = p + 3 * ((size_t)i * nv + j);
      q[0] = r * cos(u), q[1] = r * sin(u), q[2] = sin(v);
      uint32_t a = i * nv + j, b = ((i + 1) % nu) * nv + j, c = ((i + 1) % nu) * nv + (j + 1) % nv,
               d = i * nv + (j + 1) % nv;
      uint32_t* f = t + 6 * ((size_t)i * nv + j);
      f[0] = a, f[1] = b, f[2] = c, f[3] = a, f[4] = c, f[5] = d;
    }
  SkMesh* m = NULL;
  int rc = sk_mesh_from_arrays(p, n, t, 2 * n, &m);
  free(p);
  free(t);
  return rc == SK_OK ? m : NULL;
}

struct cancel_state {
  double cancelled_at;
  int calls;
};

static int cancel_after_first(void* user, float fraction) {
  struct cancel_state* s = user;
  s->calls++;
  if (fraction > 0.05f && s->cancelled_at == 0) {
    s->cancelled_at = now();
    return 0;
  }
  return s->cancelled_at == 0;
}

static int count_progress(void* user, float fraction) {
  float* last = user;
  if (fraction < *last) return 0;
  *last = fraction;
  return 1;
}

static void bad_input(void) {
  SkMesh* m = (SkMesh*)0x1;
  double pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  uint32_t tri[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  CHECK(sk_mesh_from_arrays(pos, 4, tri, 4, NULL) == SK_ERR_NULL_POINTER, "NULL out_mesh");
  CHECK(sk_mesh_from_arrays(NULL, 4, tri, 4, &m) == SK_ERR_NULL_POINTER && m == NULL, "NULL positions");
  CHECK(strstr(sk_last_error(), "positions") != NULL, "message names the argument");
  CHECK(sk_mesh_from_arrays(pos, 4, NULL, 4, &m) == SK_ERR_NULL_POINTER, "NULL triangles");
  CHECK(sk_mesh_from_arrays(pos, 0, tri, 4, &m) == SK_ERR_INVALID_MESH, "n_vertices = 0");
  CHECK(sk_mesh_from_arrays(pos, 4, tri, 0, &m) == SK_ERR_INVALID_MESH, "n_triangles = 0");
  CHECK(strstr(sk_last_error(), "empty") != NULL, "empty message");
  uint32_t oob[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 4};
  CHECK(sk_mesh_from_arrays(pos, 4, oob, 4, &m) == SK_ERR_INVALID_MESH, "index >= n_vertices");
  CHECK(strstr(sk_last_error(), "face 3 references vertex 4") != NULL, "oob message: %s", sk_last_error());
  double nanpos[12] = {0, 0, 0, 1, 0, 0, 0, NAN, 0, 0, 0, 1};
  CHECK(sk_mesh_from_arrays(nanpos, 4, tri, 4, &m) == SK_ERR_INVALID_MESH, "NaN position");
  CHECK(strstr(sk_last_error(), "vertex 2 has a non-finite") != NULL, "NaN message");
  double infpos[12] = {0, 0, 0, INFINITY, 0, 0, 0, 1, 0, 0, 0, 1};
  CHECK(sk_mesh_from_arrays(infpos, 4, tri, 4, &m) == SK_ERR_INVALID_MESH, "inf position");
  uint32_t dup[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 0, 2};
  CHECK(sk_mesh_from_arrays(pos, 4, dup, 4, &m) == SK_ERR_INVALID_MESH, "duplicate face");
  uint32_t rep[12] = {0, 2, 2, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  CHECK(sk_mesh_from_arrays(pos, 4, rep, 4, &m) == SK_ERR_INVALID_MESH, "repeated index");
  CHECK(sk_mesh_from_arrays(pos, (size_t)1 << 40, tri, 4, &m) == SK_ERR_INVALID_MESH, "absurd count");
  CHECK(sk_mesh_load(NULL, &m) == SK_ERR_NULL_POINTER, "NULL path");
  CHECK(sk_mesh_load("/nonexistent/x.off", &m) == SK_ERR_IO && m == NULL, "missing file");
  CHECK(sk_mesh_load("/etc/hostname.off", &m) != SK_OK, "not a mesh");
  sk_mesh_free(NULL); /* no-op */
  passed++;
  {
    /* A zero-area face (a repeated corner position) is dropped; face_origin maps the rest back. */
    double zpos[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.5, 0, 0};
    uint32_t ztri[15] = {0, 4, 1, 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    SkMesh* z = NULL;
    uint32_t origin[4] = {9, 9, 9, 9};
    CHECK(sk_mesh_from_arrays(zpos, 5, ztri, 5, &z) == SK_OK && sk_mesh_face_count(z) == 4, "zero-area face dropped");
    CHECK(sk_mesh_dropped_faces(z) == 1, "one dropped face");
    CHECK(sk_mesh_face_origin(z, origin, 3) == SK_ERR_INVALID_ARGUMENT, "face_origin wrong length");
    CHECK(sk_mesh_face_origin(z, NULL, 4) == SK_ERR_NULL_POINTER, "face_origin NULL");
    CHECK(sk_mesh_face_origin(z, origin, 4) == SK_OK && origin[0] == 1 && origin[3] == 4, "face_origin skips the dropped face");
    sk_mesh_free(z);
  }

  /* a valid tetrahedron for the algorithm checks */
  CHECK(sk_mesh_from_arrays(pos, 4, tri, 4, &m) == SK_OK && m != NULL, "tetra");
  CHECK(*sk_last_error() == '\0', "last error cleared on success");
  double out[4];
  CHECK(sk_msp(NULL, NULL, out, 4) == SK_ERR_NULL_POINTER, "msp NULL mesh");
  CHECK(sk_msp(m, NULL, NULL, 4) == SK_ERR_NULL_POINTER, "msp NULL out");
  CHECK(sk_msp(m, NULL, out, 3) == SK_ERR_INVALID_ARGUMENT, "msp wrong length");
  CHECK(strstr(sk_last_error(), "out_len is 3, but the mesh has 4 vertices") != NULL, "length message");
  SkMspParams p = sk_msp_params_default();
  p.slices = 0;
  CHECK(sk_msp(m, &p, out, 4) == SK_ERR_INVALID_ARGUMENT, "slices = 0");
  p.slices = 1000;
  CHECK(sk_msp(m, &p, out, 4) == SK_ERR_INVALID_ARGUMENT, "slices = 1000");
  p = sk_msp_params_default();
  CHECK(p.refine_search == SK_REFINE_BACKTRACK, "backtracking arc search by default");
  p.refine_search = 7;
  CHECK(sk_msp(m, &p, out, 4) == SK_ERR_INVALID_ARGUMENT, "refine_search = 7");
  CHECK(strstr(sk_last_error(), "refine_search is 7") != NULL, "refine_search message: %s", sk_last_error());
  p = sk_msp_params_default();
  p.struct_size = 4;
  CHECK(sk_msp(m, &p, out, 4) == SK_ERR_INVALID_ARGUMENT, "struct_size too small");
  CHECK(sk_msp(m, NULL, out, 4) == SK_OK, "tetra msp: %s", sk_last_error());
  CHECK(sk_msp_full(m, NULL, 5, out, NULL, NULL, NULL, NULL) == SK_ERR_INVALID_ARGUMENT, "full wrong n");
  SkSdfParams sp = sk_sdf_params_default();
  sp.rays = 0;
  CHECK(sk_sdf(m, &sp, out, 4) == SK_ERR_INVALID_ARGUMENT, "sdf rays = 0");
  sp = sk_sdf_params_default();
  sp.cone_degrees = NAN;
  CHECK(sk_sdf(m, &sp, out, 4) == SK_ERR_INVALID_ARGUMENT, "sdf cone NaN");
  double nrm[3] = {0, 0, 0};
  size_t cnt = 0;
  CHECK(sk_slice_polyline(m, 0, nrm, NULL, 0, &cnt, NULL) == SK_ERR_INVALID_ARGUMENT, "zero normal");
  nrm[0] = 1;
  CHECK(sk_slice_polyline(m, 9, nrm, NULL, 0, &cnt, NULL) == SK_ERR_INVALID_ARGUMENT, "vertex out of range");
  size_t comps, bnd, nme;
  int64_t genus;
  CHECK(sk_mesh_topology(m, &comps, &bnd, &nme, &genus) == SK_OK && comps == 1 && bnd == 0 && genus == 0, "tetra topology");
  sk_mesh_free(m);

  /* non-manifold: three triangles on one edge */
  double nmp[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  uint32_t nmt[9] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  CHECK(sk_mesh_from_arrays(nmp, 5, nmt, 3, &m) == SK_OK, "non-manifold mesh builds");
  double o5[5];
  CHECK(sk_msp(m, NULL, o5, 5) == SK_ERR_NON_MANIFOLD, "msp refuses non-manifold");
  CHECK(strstr(sk_last_error(), "non-manifold edge") != NULL, "nm message: %s", sk_last_error());
  CHECK(sk_mesh_topology(m, NULL, NULL, &nme, &genus) == SK_OK && nme == 1 && genus == -1, "nm topology");
  sk_mesh_free(m);
}

static void cancel_test(void) {
  SkMesh* m = torus(250, 200); /* 100 000 faces */
  CHECK(m != NULL && sk_mesh_face_count(m) == 100000, "100k torus");
  size_t n = sk_mesh_vertex_count(m);
  double* out = malloc(n * sizeof *out);
  struct cancel_state s = {0, 0};
  SkMspParams p = sk_msp_params_default();
  p.progress = cancel_after_first;
  p.progress_user = &s;
  int rc = sk_msp(m, &p, out, n);
  double latency = now() - s.cancelled_at;
  CHECK(rc == SK_ERR_CANCELLED, "cancel returns SK_ERR_CANCELLED (%d)", rc);
  CHECK(latency < 0.1, "cancel latency %.1f ms < 100 ms", 1000 * latency);
  printf("cancel latency on a 100k-face MSP: %.2f ms after %d progress calls\n", 1000 * latency, s.calls);
  float last = 0;
  p.progress = count_progress;
  p.progress_user = &last;
  CHECK(sk_msp(m, &p, out, n) == SK_OK && last == 1.0f, "progress reaches 1, monotone");
  free(out);
  sk_mesh_free(m);
}

static void against_cli(const char* mesh_path, const char* csv_path) {
  SkMesh* m = NULL;
  CHECK(sk_mesh_load(mesh_path, &m) == SK_OK, "load %s", mesh_path);
  if (!m) return;
  size_t n = sk_mesh_vertex_count(m);
  CHECK(n > 0 && sk_mesh_face_count(m) > 0, "counts");
  double* msp = malloc(n * sizeof *msp);
  double* msp2 = malloc(n * sizeof *msp2);
  double* dev = malloc(n * sizeof *dev);
  double* nrm = malloc(3 * n * sizeof *nrm);
  double* cen = malloc(3 * n * sizeof *cen);
  double* sdf = malloc(n * sizeof *sdf);
  uint8_t* open = malloc(n);
  CHECK(sk_msp(m, NULL, msp, n) == SK_OK, "msp");
  CHECK(sk_msp_full(m, NULL, n, msp2, dev, nrm, cen, open) == SK_OK, "msp_full");
  CHECK(memcmp(msp, msp2, n * sizeof *msp) == 0, "msp and msp_full agree bit for bit");
  FILE* f = fopen(csv_path, "r");
  CHECK(f != NULL, "open %s", csv_path);
  if (f) {
    char line[1024];
    size_t rows = 0, bad = 0;
    if (!fgets(line, sizeof line, f)) line[0] = 0;
    CHECK(strncmp(line, "vertex,msp,dev,nx,ny,nz,cx,cy,cz,open", 37) == 0, "csv header");
    while (fgets(line, sizeof line, f)) {
      size_t i;
      double v, d, nx, ny, nz, cx, cy, cz;
      int o;
      if (sscanf(line, "%zu,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%d", &i, &v, &d, &nx, &ny, &nz, &cx, &cy, &cz, &o) != 10 || i >= n) {
        bad++;
        continue;
      }
      rows++;
      if (v != msp[i] || d != dev[i] || nx != nrm[3 * i] || cz != cen[3 * i + 2] || o != open[i]) bad++;
    }
    fclose(f);
    CHECK(rows == n && bad == 0, "CLI csv equals the C ABI exactly (%zu rows, %zu differ)", rows, bad);
  }
  /* The refinement's two arc searches reach the core: both refine, and they
   * differ on some vertices. */
  SkMspParams rp = sk_msp_params_default();
  rp.refine = 1;
  double* rb = malloc(n * sizeof *rb);
  double* rs = malloc(n * sizeof *rs);
  CHECK(sk_msp(m, &rp, rb, n) == SK_OK, "refined msp (backtracking)");
  rp.refine_search = SK_REFINE_SCAN;
  CHECK(sk_msp(m, &rp, rs, n) == SK_OK, "refined msp (scan)");
  size_t moved = 0, differ = 0;
  for (size_t i = 0; i < n; i++) {
    moved += rb[i] != msp[i];
    differ += rb[i] != rs[i];
  }
  CHECK(moved > 0 && differ > 0, "refinement changes MSP (%zu of %zu), the searches differ (%zu)", moved, n, differ);
  free(rb), free(rs);
  CHECK(sk_sdf(m, NULL, sdf, n) == SK_OK, "sdf");
  size_t finite = 0;
  for (size_t i = 0; i < n; i++) finite += isfinite(sdf[i]) && sdf[i] > 0;
  CHECK(finite > n * 9 / 10, "sdf mostly finite (%zu of %zu)", finite, n);
  size_t cnt = 0;
  uint8_t is_open = 9;
  int rc = sk_slice_polyline(m, 0, nrm, NULL, 0, &cnt, &is_open);
  CHECK(rc == SK_ERR_BUFFER_TOO_SMALL && cnt > 3, "polyline size query (%d, %zu)", rc, cnt);
  double* pts = malloc(3 * cnt * sizeof *pts);
  CHECK(sk_slice_polyline(m, 0, nrm, pts, cnt, &cnt, &is_open) == SK_OK, "polyline");
  double len = 0;
  for (size_t i = 1; i < cnt; i++) {
    double dx = pts[3 * i] - pts[3 * i - 3], dy = pts[3 * i + 1] - pts[3 * i - 2], dz = pts[3 * i + 2] - pts[3 * i - 1];
    len += sqrt(dx * dx + dy * dy + dz * dz);
  }
  CHECK(fabs(len - msp[0]) < 1e-9 * msp[0] && is_open == 0, "polyline length %.12g = msp %.12g", len, msp[0]);
  CHECK(memcmp(pts, pts + 3 * (cnt - 1), 3 * sizeof *pts) == 0, "polyline closes at the vertex");
  free(pts);
  free(msp), free(msp2), free(dev), free(nrm), free(cen), free(sdf), free(open);
  sk_mesh_free(m);
}

static int cancel_now(void* user, float fraction) {
  (void)fraction;
  ++*(int*)user;
  return 0;
}

/* Faces whose label in the .seg file at `path` differs from `lab`; (size_t)-1
 * when the file cannot be read or has another length. */
static size_t seg_differences(const char* path, const uint32_t* lab, size_t nf) {
  FILE* f = fopen(path, "r");
  if (!f) return (size_t)-1;
  size_t i = 0, bad = 0;
  unsigned v;
  while (fscanf(f, "%u", &v) == 1) {
    if (i >= nf || v != lab[i]) bad++;
    i++;
  }
  fclose(f);
  return i == nf ? bad : (size_t)-1;
}

static void segment_test(const char* mesh_path, const char* seg_path) {
  SkMesh* m = NULL;
  CHECK(sk_mesh_load(mesh_path, &m) == SK_OK, "load for segment");
  if (!m) return;
  size_t nf = sk_mesh_face_count(m);
  SkSegmentation* s = (SkSegmentation*)0x1;
  CHECK(sk_segment(m, NULL, NULL) == SK_ERR_NULL_POINTER, "segment NULL out");
  SkSegmentParams p = sk_segment_params_default();
  p.levels = 0;
  CHECK(sk_segment(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "levels = 0");
  int calls = 0;
  p = sk_segment_params_default();
  p.progress = cancel_now;
  p.progress_user = &calls;
  CHECK(sk_segment(m, &p, &s) == SK_ERR_CANCELLED && calls == 1, "segment cancel (%d calls)", calls);
  CHECK(sk_segment(m, NULL, &s) == SK_OK && s != NULL, "segment");
  size_t levels = sk_segmentation_level_count(s);
  CHECK(levels == 3, "3 levels (%zu)", levels);
  uint32_t* lab = malloc(nf * sizeof *lab);
  CHECK(sk_segmentation_labels(s, levels, lab, nf) == SK_ERR_INVALID_ARGUMENT, "level out of range");
  CHECK(sk_segmentation_labels(s, 0, lab, nf - 1) == SK_ERR_INVALID_ARGUMENT, "labels wrong length");
  CHECK(sk_segmentation_labels(s, levels - 1, lab, nf) == SK_OK, "finest labels");
  size_t parts = sk_segmentation_part_count(s, levels - 1), bad = 0, maxl = 0;
  for (size_t i = 0; i < nf; i++) maxl = lab[i] > maxl ? lab[i] : maxl;
  CHECK(parts >= 2 && maxl + 1 == parts, "parts %zu, max label %zu", parts, maxl);
  bad = seg_differences(seg_path, lab, nf);
  CHECK(bad == 0, "labels equal the CLI's .seg (%zu of %zu differ)", bad, nf);
  const char* tree = sk_segmentation_tree_json(s);
  CHECK(tree && tree[0] == '[' && strstr(tree, "\"parent\"") != NULL, "tree json");
  free(lab);
  sk_segmentation_free(s);
  sk_segmentation_free(NULL);
  sk_mesh_free(m);
}

/* Every switch of SkSegmentParams away from its default, against the CLI run
 * with the same switches (tests/c/run.sh writes its --all-levels folder). */
static void segment_options_test(const char* mesh_path, const char* dir) {
  SkMesh* m = NULL;
  CHECK(sk_mesh_load(mesh_path, &m) == SK_OK, "load for segment options");
  if (!m) return;
  size_t nf = sk_mesh_face_count(m);
  SkSegmentParams p = sk_segment_params_default();
  CHECK(p.slices == 8 && p.core_and_limbs == 1 && p.slice_closing == 1 && p.coarse_step == 0.25 &&
            p.retry_area_fraction == 0.30 && p.keep_thickness_step == 0.5,
        "segment defaults");
  SkSegmentation* s = NULL;
  p.coarse_step = NAN;
  CHECK(sk_segment(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "NaN coarse step");
  p = sk_segment_params_default();
  p.slices = 65;
  CHECK(sk_segment(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "65 slices");
  p = sk_segment_params_default();
  p.core_and_limbs = 0;
  p.coarse_step = 0.3;
  p.slice_closing = 0;
  p.keep_thickness_step = 0.4;
  p.min_thickness_step = 0;
  p.min_part_width = 1.5;
  p.min_boundary_concavity_deg = 2;
  p.retry_area_fraction = 0.35;
  CHECK(sk_segment(m, &p, &s) == SK_OK && s != NULL, "segment with every switch set");
  SkSegmentation* d = NULL;
  CHECK(sk_segment(m, NULL, &d) == SK_OK && d != NULL, "segment with the defaults");
  if (s && d) {
    uint32_t* lab = malloc(nf * sizeof *lab);
    uint32_t* def = malloc(nf * sizeof *def);
    char path[4096];
    CHECK(sk_segmentation_level_count(s) == 3, "3 levels with the switches");
    for (size_t l = 0; l < 3 && l < sk_segmentation_level_count(s); l++) {
      snprintf(path, sizeof path, "%s/level%zu.seg", dir, l + 1);
      CHECK(sk_segmentation_labels(s, l, lab, nf) == SK_OK, "labels of level %zu", l + 1);
      size_t bad = seg_differences(path, lab, nf);
      CHECK(bad == 0, "level %zu equals the CLI's with the same switches (%zu of %zu differ)", l + 1, bad, nf);
      /* The switches change every level of this mesh: they reach the core. */
      size_t changed = 0;
      CHECK(sk_segmentation_labels(d, l, def, nf) == SK_OK, "default labels of level %zu", l + 1);
      for (size_t i = 0; i < nf; i++) changed += lab[i] != def[i];
      CHECK(changed > 0, "level %zu differs from the default's", l + 1);
    }
    free(lab);
    free(def);
  }
  sk_segmentation_free(s);
  sk_segmentation_free(d);
  sk_mesh_free(m);
}

/* Reads the first integer after `key` in a text file (the CLI's JSON or OFF header). */
static long read_number_after(const char* path, const char* key) {
  FILE* f = fopen(path, "r");
  if (!f) return -1;
  static char buf[1 << 16];
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = 0;
  char* at = strstr(buf, key);
  return at ? strtol(at + strlen(key), NULL, 10) : -1;
}

// The nodes of degree 1 of a skeleton (SIZE_MAX if its edges cannot be read).
static size_t tip_count(const SkSkeleton* s) {
  size_t n = sk_skeleton_node_count(s), e = sk_skeleton_edge_count(s), tips = 0;
  uint32_t* ends = malloc((2 * e + 1) * sizeof *ends);
  unsigned* degree = calloc(n + 1, sizeof *degree);
  if (ends && degree && sk_skeleton_edges(s, ends, 2 * e) == SK_OK) {
    for (size_t i = 0; i < 2 * e; i++) degree[ends[i]]++;
    for (size_t i = 0; i < n; i++) tips += degree[i] == 1;
  } else {
    tips = SIZE_MAX;
  }
  free(ends);
  free(degree);
  return tips;
}

static void skeleton_test(const char* mesh_path, const char* cli_json) {
  SkMesh* m = NULL;
  CHECK(sk_mesh_load(mesh_path, &m) == SK_OK, "load for skeleton");
  if (!m) return;
  size_t nv = sk_mesh_vertex_count(m);
  SkSkeleton* s = (SkSkeleton*)0x1;
  CHECK(sk_skeleton(m, NULL, NULL) == SK_ERR_NULL_POINTER, "skeleton NULL out");
  CHECK(sk_skeleton(NULL, NULL, &s) == SK_ERR_NULL_POINTER && s == NULL, "skeleton NULL mesh");
  SkSkeletonParams p = sk_skeleton_params_default();
  p.salience = NAN;
  CHECK(sk_skeleton(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "NaN salience");
  p = sk_skeleton_params_default();
  CHECK(p.chord == 1.0, "chord deferral on by default");
  p.chord = -1;
  CHECK(sk_skeleton(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "negative chord ratio");
  p = sk_skeleton_params_default();
  CHECK(p.node_fraction == 0.25, "a dense node per four candidates by default");
  p.node_fraction = 0;
  CHECK(sk_skeleton(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "zero node fraction");
  p.node_fraction = NAN;
  CHECK(sk_skeleton(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "NaN node fraction");
  p = sk_skeleton_params_default();
  CHECK(p.merge_junctions == 0.2, "junctions within 0.2 ball radii merge by default");
  p.merge_junctions = -1;
  CHECK(sk_skeleton(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "negative junction merge ratio");
  p.merge_junctions = INFINITY;
  CHECK(sk_skeleton(m, &p, &s) == SK_ERR_INVALID_ARGUMENT && s == NULL, "infinite junction merge ratio");
  int calls = 0;
  p = sk_skeleton_params_default();
  p.progress = cancel_now;
  p.progress_user = &calls;
  CHECK(sk_skeleton(m, &p, &s) == SK_ERR_CANCELLED && calls == 1, "skeleton cancel (%d calls)", calls);
  CHECK(sk_skeleton(m, NULL, &s) == SK_OK && s != NULL, "skeleton");
  size_t nn = sk_skeleton_node_count(s), ne = sk_skeleton_edge_count(s);
  CHECK(nn > 1 && ne == nn - 1, "a tree on a genus-0 mesh: %zu nodes, %zu edges", nn, ne);
  CHECK((long)nn == read_number_after(cli_json, "\"nodes\": "), "node count equals the CLI's");
  double* pos = malloc(3 * nn * sizeof *pos);
  double* r = malloc(nn * sizeof *r);
  CHECK(sk_skeleton_nodes(s, pos, r, NULL, nn + 1) == SK_ERR_INVALID_ARGUMENT, "nodes wrong length");
  CHECK(sk_skeleton_nodes(s, NULL, r, NULL, nn) == SK_ERR_NULL_POINTER, "nodes NULL");
  CHECK(sk_skeleton_nodes(s, pos, r, NULL, nn) == SK_OK, "nodes");
  int finite = 1;
  for (size_t i = 0; i < nn; i++) finite &= isfinite(pos[3 * i]) && r[i] > 0;
  CHECK(finite, "finite positions, positive radii");
  uint32_t* e = malloc(2 * ne * sizeof *e);
  CHECK(sk_skeleton_edges(s, e, 2 * ne) == SK_OK, "edges");
  int in_range = 1;
  for (size_t i = 0; i < 2 * ne; i++) in_range &= e[i] < nn;
  CHECK(in_range, "edge ids in range");
  uint32_t* map = malloc(nv * sizeof *map);
  CHECK(sk_skeleton_vertex_to_node(s, map, nv - 1) == SK_ERR_INVALID_ARGUMENT, "map wrong length");
  CHECK(sk_skeleton_vertex_to_node(s, map, nv) == SK_OK, "vertex to node");
  in_range = 1;
  for (size_t i = 0; i < nv; i++) in_range &= map[i] < nn;
  CHECK(in_range, "every vertex maps to a node");
  const char* b = sk_skeleton_branches_json(s);
  CHECK(b && b[0] == '[', "branches json");
  // Each node's branch: -1 exactly at the junctions (degree 3 or more).
  int32_t* nb = malloc(nn * sizeof *nb);
  CHECK(sk_skeleton_node_branches(s, nb, nn + 1) == SK_ERR_INVALID_ARGUMENT, "node branches wrong length");
  CHECK(sk_skeleton_node_branches(s, NULL, nn) == SK_ERR_NULL_POINTER, "node branches NULL");
  CHECK(sk_skeleton_node_branches(NULL, nb, nn) != SK_OK, "node branches of no skeleton");
  CHECK(sk_skeleton_node_branches(s, nb, nn) == SK_OK, "node branches");
  size_t* degree = calloc(nn, sizeof *degree);
  for (size_t i = 0; i < 2 * ne; i++) degree[e[i]]++;
  size_t n_branches = 0;
  for (const char* c = b + 1; *c; c++) n_branches += *c == '[';
  int junction_rule = 1;
  for (size_t i = 0; i < nn; i++)
    junction_rule &= (nb[i] == -1) == (degree[i] >= 3) && nb[i] < (int32_t)n_branches;
  CHECK(junction_rule, "node branches: -1 exactly at the junctions, else one of the %zu branches", n_branches);
  free(degree);
  free(nb);
  // Carried to its own mesh, a skeleton comes back where it was.
  SkSkeleton* st = (SkSkeleton*)0x1;
  SkTransferReport rep = {0, 0, 0};
  CHECK(sk_skeleton_transfer(NULL, m, m, NULL, &st) == SK_ERR_NULL_POINTER && st == NULL,
        "transfer of no skeleton");
  CHECK(sk_skeleton_transfer(s, m, NULL, NULL, &st) == SK_ERR_NULL_POINTER, "transfer to no mesh");
  CHECK(sk_skeleton_transfer(s, m, m, NULL, NULL) == SK_ERR_NULL_POINTER, "transfer NULL out");
  CHECK(sk_skeleton_transfer(s, m, m, &rep, &st) == SK_OK && st != NULL, "transfer to itself");
  if (st) {
    CHECK(rep.sliced + rep.fitted + rep.translated == nn && rep.sliced > nn / 2,
          "transfer report: %zu sliced, %zu fitted, %zu translated", rep.sliced, rep.fitted,
          rep.translated);
    double* pt = malloc(3 * nn * sizeof *pt);
    CHECK(sk_skeleton_node_count(st) == nn && sk_skeleton_nodes(st, pt, NULL, NULL, nn) == SK_OK,
          "transferred nodes");
    double moved = 0;
    for (size_t i = 0; i < 3 * nn; i++) moved = fmax(moved, fabs(pt[i] - pos[i]));
    CHECK(moved < 1e-9, "carried to itself, the nodes stay (moved %g)", moved);
    free(pt);
    sk_skeleton_free(st);
  }
  // A skeleton from JSON: one node for every vertex, checked against the mesh.
  size_t cap = 128 + 16 * nv;
  char* js = malloc(cap);
  size_t len = (size_t)snprintf(js, cap,
                                "{\"nodes\":[{\"p\":[0,0,0],\"r\":1,\"msp\":6.28}],"
                                "\"edges\":[],\"branches\":[],\"vertex_to_node\":[");
  for (size_t i = 0; i < nv; i++) len += (size_t)snprintf(js + len, cap - len, i ? ",0" : "0");
  snprintf(js + len, cap - len, "]}");
  SkSkeleton* sj = (SkSkeleton*)0x1;
  CHECK(sk_skeleton_from_json(NULL, nv, &sj) == SK_ERR_NULL_POINTER && sj == NULL, "from_json NULL");
  CHECK(sk_skeleton_from_json("{\"nodes\": 3}", nv, &sj) == SK_ERR_INVALID_ARGUMENT && sj == NULL,
        "from_json of no skeleton");
  CHECK(sk_skeleton_from_json(js, nv + 1, &sj) == SK_ERR_INVALID_ARGUMENT && sj == NULL,
        "from_json for another vertex count");
  CHECK(sk_skeleton_from_json(js, nv, &sj) == SK_OK && sj != NULL, "from_json");
  if (sj) {
    CHECK(sk_skeleton_node_count(sj) == 1 && sk_skeleton_edge_count(sj) == 0, "from_json: one node");
    sk_skeleton_free(sj);
  }
  free(js);
  p = sk_skeleton_params_default();
  CHECK(p.tips == 0, "tips by salience by default");
  p.tips = 4;
  SkSkeleton* s4 = NULL;
  CHECK(sk_skeleton(m, &p, &s4) == SK_OK && s4 != NULL, "skeleton with 4 tips");
  if (s4) {
    size_t tips = tip_count(s4);
    CHECK(tips == 4, "4 tips kept (%zu)", tips);
    sk_skeleton_free(s4);
  }
  // One branch per limb: the triceratops' segmentation has four legs, a
  // head and a tail beside the body (7 level-1 parts), so six tips.
  p = sk_skeleton_params_default();
  CHECK(p.parts == 0, "branches by salience by default");
  p.parts = 1;
  SkSkeleton* sp = NULL;
  CHECK(sk_skeleton(m, &p, &sp) == SK_OK && sp != NULL, "skeleton by parts");
  if (sp) {
    size_t tips = tip_count(sp);
    CHECK(tips == 6, "one tip per limb (%zu)", tips);
    sk_skeleton_free(sp);
  }
  free(pos);
  free(r);
  free(e);
  free(map);
  sk_skeleton_free(s);
  sk_skeleton_free(NULL);
  sk_mesh_free(m);
}

static void pm_test(const char* mesh_path, const char* cli_off) {
  SkMesh* m = NULL;
  CHECK(sk_mesh_load(mesh_path, &m) == SK_OK, "load for pm");
  if (!m) return;
  size_t nv = sk_mesh_vertex_count(m), nf = sk_mesh_face_count(m);
  SkPm* pm = (SkPm*)0x1;
  CHECK(sk_pm_build(m, NULL, NULL, 0, NULL) == SK_ERR_NULL_POINTER, "pm NULL out");
  SkPmParams bp = sk_pm_params_default();
  bp.metric = 1;
  CHECK(sk_pm_build(m, &bp, NULL, 0, &pm) == SK_ERR_INVALID_ARGUMENT && pm == NULL, "attr metric without UVs");
  double uv[2] = {0, 0};
  CHECK(sk_pm_build(m, NULL, uv, 2, &pm) == SK_ERR_INVALID_ARGUMENT, "uvs of the wrong length");
  CHECK(sk_pm_build(m, NULL, NULL, 0, &pm) == SK_OK && pm != NULL, "pm build");
  CHECK(sk_pm_collapse_count(pm) > nv / 2, "complete sequence (%zu collapses)", sk_pm_collapse_count(pm));
  SkPmExtractParams ep = sk_pm_extract_params_default();
  SkPmMesh* out = (SkPmMesh*)0x1;
  CHECK(sk_pm_extract(pm, &ep, &out) == SK_ERR_INVALID_ARGUMENT && out == NULL, "target 0");
  CHECK(sk_pm_extract(pm, NULL, &out) == SK_ERR_NULL_POINTER, "extract NULL params");
  ep.target_faces = 500;
  CHECK(sk_pm_extract(pm, &ep, &out) == SK_OK, "extract 500");
  size_t ov = sk_pm_mesh_vertex_count(out), of = sk_pm_mesh_face_count(out);
  CHECK(of == 500, "500 faces (%zu)", of);
  CHECK((long)ov == read_number_after(cli_off, "OFF\n") && (long)of == 500, "same counts as the CLI (%zu)", ov);
  double* pos = malloc(3 * ov * sizeof *pos);
  uint32_t* tri = malloc(3 * of * sizeof *tri);
  uint32_t* ids = malloc(ov * sizeof *ids);
  CHECK(sk_pm_mesh_positions(out, pos, 3 * ov) == SK_OK, "positions");
  CHECK(sk_pm_mesh_triangles(out, tri, 3 * of - 1) == SK_ERR_INVALID_ARGUMENT, "triangles wrong length");
  CHECK(sk_pm_mesh_triangles(out, tri, 3 * of) == SK_OK, "triangles");
  CHECK(sk_pm_mesh_orig_ids(out, ids, ov) == SK_OK, "orig ids");
  int ok = 1;
  for (size_t i = 0; i < 3 * of; i++) ok &= tri[i] < ov;
  for (size_t i = 0; i < ov; i++) ok &= ids[i] < nv;
  CHECK(ok, "indices in range");
  double* ouv = malloc(2 * ov * sizeof *ouv);
  CHECK(sk_pm_mesh_uvs(out, ouv, 2 * ov) == SK_ERR_INVALID_ARGUMENT, "no uvs without uvs");
  free(pos);
  free(tri);
  free(ids);
  free(ouv);
  sk_pm_mesh_free(out);
  {
    /* Attribute metric: UVs (here u = x, v = y of the input) travel with the collapses. */
    double* vin = malloc(3 * nv * sizeof *vin);
    double* uvin = malloc(2 * nv * sizeof *uvin);
    SkPm* apm = NULL;
    SkPmMesh* aout = NULL;
    CHECK(sk_pm_build(m, NULL, NULL, 0, &apm) == SK_OK, "pm for positions");
    ep.target_faces = nf;
    CHECK(sk_pm_extract(apm, &ep, &aout) == SK_OK && sk_pm_mesh_vertex_count(aout) == nv, "full mesh");
    CHECK(sk_pm_mesh_positions(aout, vin, 3 * nv) == SK_OK, "positions of the full mesh");
    sk_pm_mesh_free(aout);
    sk_pm_free(apm);
    uint32_t* oid = malloc(nv * sizeof *oid);
    for (size_t i = 0; i < nv; i++) {
      uvin[2 * i] = vin[3 * i];
      uvin[2 * i + 1] = vin[3 * i + 1];
    }
    CHECK(sk_pm_build(m, &bp, uvin, 2 * nv, &apm) == SK_OK, "attr pm build");
    ep.target_faces = 500;
    CHECK(sk_pm_extract(apm, &ep, &aout) == SK_OK, "attr extract");
    size_t av = sk_pm_mesh_vertex_count(aout);
    double* apos = malloc(3 * av * sizeof *apos);
    double* auv = malloc(2 * av * sizeof *auv);
    CHECK(sk_pm_mesh_uvs(aout, auv, 2 * av - 1) == SK_ERR_INVALID_ARGUMENT, "uvs wrong length");
    CHECK(sk_pm_mesh_uvs(aout, auv, 2 * av) == SK_OK, "uvs");
    CHECK(sk_pm_mesh_positions(aout, apos, 3 * av) == SK_OK, "attr positions");
    double worst = 0, diag = 0;
    for (size_t i = 0; i < av; i++) {
      double du = fabs(auv[2 * i] - apos[3 * i]), dv = fabs(auv[2 * i + 1] - apos[3 * i + 1]);
      worst = fmax(worst, fmax(du, dv));
      diag = fmax(diag, fabs(apos[3 * i]));
    }
    CHECK(worst <= 0.05 * diag, "uv follows the linear field u=x, v=y (worst %g of %g)", worst, diag);
    free(vin);
    free(uvin);
    free(oid);
    free(apos);
    free(auv);
    sk_pm_mesh_free(aout);
    sk_pm_free(apm);
  }
  ep.target_faces = 500;
  /* Uniform weighting of the first 200 vertices. */
  uint32_t region[200];
  for (uint32_t i = 0; i < 200; i++) region[i] = i;
  ep.scheme = SK_SCHEME_UNIFORM;
  ep.region = region;
  ep.region_len = 200;
  ep.omega = 0.5;
  CHECK(sk_pm_extract(pm, &ep, &out) == SK_ERR_INVALID_ARGUMENT, "omega < 1");
  ep.omega = 2;
  region[7] = (uint32_t)nv;
  CHECK(sk_pm_extract(pm, &ep, &out) == SK_ERR_INVALID_ARGUMENT, "region index out of range");
  region[7] = 7;
  CHECK(sk_pm_extract(pm, &ep, &out) == SK_OK && sk_pm_mesh_face_count(out) == 500, "uniform");
  sk_pm_mesh_free(out);
  double* w = malloc(nv * sizeof *w);
  for (size_t i = 0; i < nv; i++) w[i] = 1 + (i % 3);
  ep.scheme = SK_SCHEME_NONUNIFORM;
  ep.weights = w;
  ep.weights_len = nv;
  CHECK(sk_pm_extract(pm, &ep, &out) == SK_OK, "nonuniform");
  sk_pm_mesh_free(out);
  w[3] = NAN;
  CHECK(sk_pm_extract(pm, &ep, &out) == SK_ERR_INVALID_ARGUMENT, "NaN weight");
  ep.weights_len = nv - 1;
  CHECK(sk_pm_extract(pm, &ep, &out) == SK_ERR_INVALID_ARGUMENT, "weights of the wrong length");
  free(w);
  CHECK(sk_pm_refine(pm, 500, region, 200, 10, &out) == SK_OK && sk_pm_mesh_face_count(out) == 500, "refine keeps the face count");
  sk_pm_mesh_free(out);
  /* Save / load. */
  const char* path = "target/c-tests/seq.skpm";
  CHECK(sk_pm_save(pm, path) == SK_OK, "save");
  SkPm* back = NULL;
  CHECK(sk_pm_load("target/c-tests/missing.skpm", NULL, &back) == SK_ERR_IO && back == NULL, "load missing");
  CHECK(sk_pm_load(path, m, &back) == SK_OK, "load");
  CHECK(sk_pm_collapse_count(back) == sk_pm_collapse_count(pm), "same sequence");
  ep = sk_pm_extract_params_default();
  ep.target_faces = nf / 4;
  CHECK(sk_pm_extract(back, &ep, &out) == SK_OK && sk_pm_mesh_face_count(out) <= nf / 4 + 1, "extract from loaded");
  sk_pm_mesh_free(out);
  sk_pm_free(back);
  sk_pm_free(pm);
  sk_pm_free(NULL);
  sk_pm_mesh_free(NULL);
  sk_mesh_free(m);
}

/* Orientation: a tetrahedron with one face flipped, then one inside out. */
static void orient_test(void) {
  double pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  uint32_t good[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  uint32_t one[12] = {0, 2, 1, 0, 3, 1, 0, 3, 2, 1, 2, 3};
  uint32_t inside_out[12] = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
  SkMesh *m = NULL, *o = (SkMesh*)0x1;
  size_t n = 99;
  CHECK(sk_mesh_from_arrays(pos, 4, one, 4, &m) == SK_OK, "flipped tetra");
  CHECK(sk_mesh_inconsistent_edges(m) == 3, "3 inconsistent edges");
  CHECK(sk_mesh_orient(m, 0, NULL, &n) == SK_ERR_NULL_POINTER, "orient NULL out_mesh");
  CHECK(sk_mesh_orient(NULL, 0, &o, &n) == SK_ERR_NULL_POINTER && o == NULL, "orient NULL mesh");
  CHECK(sk_mesh_orient(m, 0, &o, &n) == SK_OK && o != NULL && n == 1, "one face turned (%zu)", n);
  CHECK(sk_mesh_inconsistent_edges(o) == 0, "oriented: no inconsistent edge");
  uint32_t t[12];
  double p[12];
  CHECK(sk_mesh_triangles(o, t, 11) == SK_ERR_INVALID_ARGUMENT, "triangles wrong length");
  CHECK(sk_mesh_triangles(o, NULL, 12) == SK_ERR_NULL_POINTER, "triangles NULL");
  CHECK(sk_mesh_triangles(o, t, 12) == SK_OK && memcmp(t, one, 3 * sizeof t[0]) == 0 && t[3] == 0 && t[4] == 1 &&
            t[5] == 3 && memcmp(t + 6, one + 6, 6 * sizeof t[0]) == 0,
        "only face 1 turned: %u %u %u", t[3], t[4], t[5]);
  CHECK(sk_mesh_positions(o, p, 12) == SK_OK && memcmp(p, pos, sizeof p) == 0, "positions unchanged");
  CHECK(sk_mesh_positions(o, p, 3) == SK_ERR_INVALID_ARGUMENT, "positions wrong length");
  sk_mesh_free(o);
  sk_mesh_free(m);
  /* Inside out as a whole: consistent, so majority keeps it; outward turns all four. */
  CHECK(sk_mesh_from_arrays(pos, 4, inside_out, 4, &m) == SK_OK && sk_mesh_inconsistent_edges(m) == 0, "inside-out tetra");
  CHECK(sk_mesh_orient(m, 0, &o, &n) == SK_OK && n == 0, "majority keeps it (%zu)", n);
  sk_mesh_free(o);
  CHECK(sk_mesh_orient(m, 1, &o, NULL) == SK_OK, "outward, NULL count");
  CHECK(sk_mesh_triangles(o, t, 12) == SK_OK, "outward triangles");
  SkMesh* g = NULL;
  uint32_t gt[12];
  CHECK(sk_mesh_from_arrays(pos, 4, good, 4, &g) == SK_OK && sk_mesh_triangles(g, gt, 12) == SK_OK, "good tetra");
  int same = 1;
  for (int f = 0; f < 4; f++) {
    /* equal up to rotation of the corners */
    int r = 0;
    for (int k = 0; k < 3; k++)
      r |= t[3 * f] == gt[3 * f + k] && t[3 * f + 1] == gt[3 * f + (k + 1) % 3] && t[3 * f + 2] == gt[3 * f + (k + 2) % 3];
    same &= r;
  }
  CHECK(same, "outward = the good tetra");
  sk_mesh_free(g);
  sk_mesh_free(o);
  sk_mesh_free(m);
  /* Non-manifold: three faces on one edge. */
  double npos[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  uint32_t ntri[9] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  CHECK(sk_mesh_from_arrays(npos, 5, ntri, 3, &m) == SK_OK, "non-manifold fan");
  o = (SkMesh*)0x1;
  CHECK(sk_mesh_orient(m, 0, &o, &n) == SK_ERR_NON_MANIFOLD && o == NULL, "orient refuses non-manifold");
  CHECK(strstr(sk_last_error(), "manifold") != NULL, "message: %s", sk_last_error());
  SkFilled amb;
  CHECK(sk_mesh_fill_holes_with(m, NULL, &o, &amb) == SK_OK && amb.ambiguous && amb.holes == 0 && sk_mesh_face_count(o) == 3,
        "fill on a non-manifold boundary: nothing, flagged");
  sk_mesh_free(o);
  sk_mesh_free(m);
  /* Split: two tetrahedra sharing vertex 0 (a bow tie) get a copy of it. */
  double bpos[21] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1};
  uint32_t btri[24] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3, 0, 4, 5, 0, 6, 4, 0, 5, 6, 4, 6, 5};
  CHECK(sk_mesh_from_arrays(bpos, 7, btri, 8, &m) == SK_OK && sk_mesh_non_manifold_vertices(m) == 1, "bow tie");
  size_t comps = 0, nm = 9;
  CHECK(sk_mesh_split_non_manifold(m, NULL) == SK_ERR_NULL_POINTER, "split NULL out");
  CHECK(sk_mesh_split_non_manifold(m, &o) == SK_OK && sk_mesh_vertex_count(o) == 8, "split adds one vertex");
  CHECK(sk_mesh_copied_count(o) == 1 && sk_mesh_copied_count(m) == 0, "one copy");
  uint32_t from = 99;
  CHECK(sk_mesh_copied_from(o, &from, 1) == SK_OK && from == 0, "copy of vertex 0");
  CHECK(sk_mesh_copied_from(o, &from, 2) == SK_ERR_INVALID_ARGUMENT, "copied_from wrong length");
  CHECK(sk_mesh_copied_from(m, NULL, 0) == SK_OK, "no copies, NULL is fine");
  CHECK(sk_mesh_topology(o, &comps, NULL, &nm, NULL) == SK_OK && comps == 2 && nm == 0, "two manifold tetrahedra");
  sk_mesh_free(o);
  sk_mesh_free(m);
  /* Fill holes: a tetrahedron without one face is closed by one face. */
  CHECK(sk_mesh_from_arrays(pos, 4, good, 3, &m) == SK_OK, "open tetra");
  size_t holes = 99, boundary = 0;
  CHECK(sk_mesh_fill_holes(m, 3, NULL, &holes) == SK_ERR_NULL_POINTER, "fill NULL out");
  CHECK(sk_mesh_fill_holes(m, 2, &o, &holes) == SK_OK && holes == 0 && sk_mesh_face_count(o) == 3, "max 2: left open");
  sk_mesh_free(o);
  CHECK(sk_mesh_fill_holes(m, 3, &o, &holes) == SK_OK && holes == 1 && sk_mesh_face_count(o) == 4, "one hole, one face");
  CHECK(sk_mesh_topology(o, NULL, &boundary, NULL, NULL) == SK_OK && boundary == 0, "closed");
  uint32_t origin[4];
  CHECK(sk_mesh_face_origin(o, origin, 4) == SK_OK && origin[3] == 0xFFFFFFFFu, "new face has no origin");
  sk_mesh_free(o);
  /* With parameters: the missing face is 37 % of the tetrahedron, over the default quarter. */
  SkFilled rep;
  memset(&rep, 0x7f, sizeof rep);
  CHECK(sk_mesh_fill_holes_with(m, NULL, NULL, &rep) == SK_ERR_NULL_POINTER, "fill_with NULL out");
  CHECK(sk_mesh_fill_holes_with(m, NULL, &o, &rep) == SK_OK && sk_mesh_face_count(o) == 3, "defaults: left open");
  CHECK(rep.too_large && rep.holes == 0 && rep.left == 1 && rep.patch_area_fraction > 0.36 && rep.patch_area_fraction < 0.37,
        "too large: %d %zu %zu %g", rep.too_large, rep.holes, rep.left, rep.patch_area_fraction);
  sk_mesh_free(o);
  SkFillParams fp = sk_fill_params_default();
  CHECK(fp.struct_size == sizeof(SkFillParams) && fp.patch == SK_PATCH_REFINED && fp.max_edges == 64 && fp.max_area_fraction == 0.25,
        "fill defaults");
  fp.max_area_fraction = 1.0;
  CHECK(sk_mesh_fill_holes_with(m, &fp, &o, &rep) == SK_OK && rep.holes == 1 && !rep.too_large, "no limit: filled");
  CHECK(sk_mesh_topology(o, NULL, &boundary, NULL, NULL) == SK_OK && boundary == 0, "refined: closed");
  CHECK(sk_mesh_face_count(o) == 3 + rep.faces_added && sk_mesh_vertex_count(o) == 4 + rep.vertices_added, "counts add up");
  sk_mesh_free(o);
  fp.patch = SK_PATCH_FAN;
  CHECK(sk_mesh_fill_holes_with(m, &fp, &o, NULL) == SK_OK && sk_mesh_face_count(o) == 4, "fan: one face, NULL report");
  sk_mesh_free(o);
  fp.patch = 7;
  o = (SkMesh*)0x1;
  CHECK(sk_mesh_fill_holes_with(m, &fp, &o, &rep) == SK_ERR_INVALID_ARGUMENT && o == NULL, "bad patch kind");
  CHECK(strstr(sk_last_error(), "SK_PATCH_FAN") != NULL, "message: %s", sk_last_error());
  fp.patch = SK_PATCH_REFINED;
  fp.max_area_fraction = NAN;
  CHECK(sk_mesh_fill_holes_with(m, &fp, &o, &rep) == SK_ERR_INVALID_ARGUMENT, "NaN fraction");
  fp = sk_fill_params_default();
  fp.struct_size = 4;
  CHECK(sk_mesh_fill_holes_with(m, &fp, &o, &rep) == SK_ERR_INVALID_ARGUMENT, "short struct");
  sk_mesh_free(m);
  /* Weld: the tetrahedron as a soup (every face its own corners) welds back into four vertices. */
  double spos[36];
  uint32_t stri[12];
  for (int f = 0; f < 4; f++)
    for (int k = 0; k < 3; k++) {
      uint32_t v = good[3 * f + k];
      for (int c = 0; c < 3; c++) spos[3 * (3 * f + k) + c] = pos[3 * v + c];
      stri[3 * f + k] = (uint32_t)(3 * f + k);
    }
  CHECK(sk_mesh_from_arrays(spos, 12, stri, 4, &m) == SK_OK, "tetra soup");
  CHECK(sk_mesh_topology(m, NULL, &boundary, NULL, NULL) == SK_OK && boundary == 12, "soup: every edge open");
  uint32_t to[12];
  CHECK(sk_mesh_weld(m, 0.0, NULL, NULL, 0) == SK_ERR_NULL_POINTER, "weld NULL out");
  o = (SkMesh*)0x1;
  CHECK(sk_mesh_weld(m, -1.0, &o, NULL, 0) == SK_ERR_INVALID_ARGUMENT && o == NULL, "negative tolerance");
  CHECK(sk_mesh_weld(m, NAN, &o, NULL, 0) == SK_ERR_INVALID_ARGUMENT, "NaN tolerance");
  CHECK(sk_mesh_weld(m, 0.0, &o, to, 11) == SK_ERR_INVALID_ARGUMENT, "welded_to of the wrong length");
  CHECK(sk_mesh_weld(m, 0.0, &o, to, 12) == SK_OK && sk_mesh_vertex_count(o) == 4 && sk_mesh_face_count(o) == 4, "welded");
  CHECK(to[0] == 0 && to[11] < 4, "welded_to maps into the result");
  CHECK(sk_mesh_topology(o, NULL, &boundary, NULL, NULL) == SK_OK && boundary == 0, "welded: closed");
  sk_mesh_free(o);
  /* A tolerance above the edge lengths puts every corner in one place: no edge to zip. */
  CHECK(sk_mesh_weld(m, 10.0, &o, NULL, 0) == SK_OK && sk_mesh_vertex_count(o) == 12, "absurd tolerance: unchanged");
  sk_mesh_free(o);
  sk_mesh_free(m);
}

int main(int argc, char** argv) {
  CHECK(sk_abi_version() == SK_ABI_VERSION, "abi version");
  CHECK(strlen(sk_version()) > 0, "version string");
  bad_input();
  orient_test();
  if (argc > 2) against_cli(argv[1], argv[2]);
  if (argc > 3) segment_test(argv[1], argv[3]);
  if (argc > 4) skeleton_test(argv[1], argv[4]);
  if (argc > 5) pm_test(argv[1], argv[5]);
  if (argc > 6) segment_options_test(argv[1], argv[6]);
  if (!getenv("SK_SKIP_CANCEL")) cancel_test();
  printf("c-abi: %d passed, %d failed\n", passed, failed);
  return failed != 0;
}
