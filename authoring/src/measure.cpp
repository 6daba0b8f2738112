// Surface distance between two triangle meshes, after Metro (Cignoni, Rocchini, Scopigno,
// "Metro: measuring error on simplified surfaces", Computer Graphics Forum 17(2), 1998).
//
// Each mesh is sampled on its surface and every sample is projected onto the other mesh;
// the distance to that closest point is the one-sided error at the sample. As in Metro the
// samples are spread by area (so means and RMS are area-weighted integrals over the
// surface) and every vertex is sampled as well, because the extremes of a simplification's
// error sit at vertices of one mesh or the other far more often than inside faces.
// Symmetric Hausdorff is the larger one-sided maximum; mean and RMS pool both sample sets.
//
// Area sampling is stratified rather than plain Monte Carlo: sample i draws its position in
// the area CDF from the stratum [i, i+1)/n, which keeps the mean's variance far below that
// of independent draws and puts at least floor(n·area/total) samples on every face.
// Closest points come from an Embree 3 BVH through rtcPointQuery: the callback computes the
// exact closest point on each candidate triangle (Ericson, Real-Time Collision Detection
// §5.1.5) and shrinks the query radius to the best distance so far. Consecutive samples are
// close on the surface, so the previous sample's closest point bounds the next search
// radius before traversal starts.
//
// Determinism: samples are produced in fixed-size chunks, each with its own generator
// seeded from (seed, side, chunk), and the per-chunk partial sums are reduced in chunk
// order, so results are bit-identical for a seed whatever the thread count or scheduling.
#include "semisimp/authoring.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace semisimp {
namespace {

// Samples per work unit: large enough to amortise scheduling, small enough to balance two
// cores on a 100k-sample measure. Changing it changes the generator streams (not the
// expected values).
constexpr uint32_t kChunk = 4096;

struct Vec3 {
  float x, y, z;
};
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// SplitMix64 (Steele, Lea, Flood 2014): tiny, fast, and identical on every platform,
/// which std::uniform_real_distribution is not.
struct Rng {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0,1)
};

uint64_t stream_seed(uint32_t seed, uint32_t side, uint32_t chunk) {
  Rng r{(uint64_t(seed) << 32) ^ (uint64_t(side) << 31) ^ chunk};
  r.next();
  return r.next();
}

/// Closest point to p on triangle abc (Ericson §5.1.5, Voronoi regions of the triangle).
/// Degenerate triangles fall into an edge or vertex region and stay correct.
Vec3 closest_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  Vec3 ab = b - a, ac = c - a, ap = p - a;
  float d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  Vec3 bp = p - b;
  float d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  Vec3 cp = p - c;
  float d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  float denom = va + vb + vc;
  if (!(denom > 0)) return a;  // zero-area triangle whose edges all failed the tests above
  float v = vb / denom, w = vc / denom;
  return a + ab * v + ac * w;
}

/// The target of the queries: its triangles in a flat form the callback reads directly.
struct Target {
  const float* positions = nullptr;  // 3 per vertex
  const uint32_t* indices = nullptr;  // 3 per triangle
};

/// Per-query state handed to the Embree callback through userPtr.
struct Closest {
  const Target* target;
  Vec3 point;
  float distance_sq;
};

bool closest_point_callback(RTCPointQueryFunctionArguments* args) {
  Closest& best = *static_cast<Closest*>(args->userPtr);
  const uint32_t* t = best.target->indices + 3 * size_t(args->primID);
  const float* pos = best.target->positions;
  auto vertex = [pos](uint32_t v) { return Vec3{pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]}; };
  Vec3 p{args->query->x, args->query->y, args->query->z};
  Vec3 q = closest_on_triangle(p, vertex(t[0]), vertex(t[1]), vertex(t[2]));
  Vec3 d = p - q;
  float d2 = dot(d, d);
  if (d2 >= best.distance_sq) return false;
  best.distance_sq = d2;
  best.point = q;
  args->query->radius = std::sqrt(d2);
  return true;
}

/// Owns an Embree device and a committed single-geometry triangle scene.
class Bvh {
 public:
  Bvh(const Mesh& mesh, const char* name) {
    device_ = rtcNewDevice("verbose=0");
    if (!device_) throw Error(ErrorCode::kInvalidArgument, std::string(name) + ": cannot create Embree device");
    const uint32_t nv = mesh.vertex_count(), nf = mesh.face_count();
    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree's own buffers carry the tail padding its SIMD loads need; the callback reads
    // the same arrays, so there is one copy of the target, not two.
    positions_ = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                             3 * sizeof(float), std::max(nv, 1u)));
    indices_ = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(uint32_t), nf));
    if (!positions_ || !indices_) {
      rtcReleaseGeometry(geom);
      release();
      throw Error(ErrorCode::kInvalidArgument, std::string(name) + ": cannot allocate Embree buffers");
    }
    std::copy(mesh.positions.begin(), mesh.positions.end(), positions_);
    for (uint32_t f = 0; f < nf; ++f)
      for (uint32_t k = 0; k < 3; ++k) {
        uint32_t w = mesh.corners[3 * f + k].value;
        uint32_t v = w < mesh.wedge_count() ? mesh.wedge_vertex[w].value : ~0u;
        if (v >= nv) {
          rtcReleaseGeometry(geom);
          release();
          throw Error(ErrorCode::kInvalidData, std::string(name) + ": face " + std::to_string(f) +
                                                   " corner " + std::to_string(k) + " has no valid vertex");
        }
        indices_[3 * size_t(f) + k] = v;
      }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE) {
      release();
      throw Error(ErrorCode::kInvalidArgument, std::string(name) + ": Embree failed to build the BVH");
    }
    target_.positions = positions_;
    target_.indices = indices_;
  }
  Bvh(const Bvh&) = delete;
  Bvh& operator=(const Bvh&) = delete;
  ~Bvh() { release(); }

  /// Closest point of the surface to p. `hint` is a point known to be on the surface (or
  /// null): its distance bounds the search before traversal starts.
  Closest closest(Vec3 p, const Vec3* hint) const {
    Closest best{&target_, p, std::numeric_limits<float>::infinity()};
    RTCPointQuery q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.time = 0;
    q.radius = std::numeric_limits<float>::infinity();
    if (hint) {
      Vec3 d = p - *hint;
      // Slightly enlarged so rounding cannot exclude the triangle the hint lies on.
      q.radius = std::sqrt(dot(d, d)) * 1.0001f + 1e-30f;
    }
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(scene_, &q, &context, closest_point_callback, &best);
    if (hint && !(best.distance_sq < std::numeric_limits<float>::infinity())) return closest(p, nullptr);
    return best;
  }

 private:
  void release() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
    scene_ = nullptr;
    device_ = nullptr;
  }
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  float* positions_ = nullptr;
  uint32_t* indices_ = nullptr;
  Target target_;
};

/// What one chunk of samples contributes; reduced in chunk order for determinism.
struct Partial {
  double max = 0, sum = 0, sum_sq = 0;
};

/// The samples of one mesh: `area_samples` stratified by area, then its referenced vertices.
struct SampleSet {
  const Mesh* mesh = nullptr;
  std::vector<double> area_cdf;       // running face area, 1 per face
  std::vector<uint32_t> vertices;     // vertices referenced by faces, ascending
  uint32_t area_samples = 0;
  uint32_t side = 0;                  // 0 for A, 1 for B: separates the generator streams
  uint32_t count() const { return area_samples + uint32_t(vertices.size()); }
  uint32_t chunks() const { return (count() + kChunk - 1) / kChunk; }
};

Vec3 position(const Mesh& m, uint32_t v) {
  return {m.positions[3 * size_t(v)], m.positions[3 * size_t(v) + 1], m.positions[3 * size_t(v) + 2]};
}

SampleSet make_samples(const Mesh& m, uint32_t requested, uint32_t side) {
  SampleSet s;
  s.mesh = &m;
  s.side = side;
  const uint32_t nf = m.face_count();
  s.area_cdf.resize(nf);
  std::vector<uint8_t> used(m.vertex_count(), 0);
  double total = 0;
  for (uint32_t f = 0; f < nf; ++f) {
    Vec3 p[3];
    for (uint32_t k = 0; k < 3; ++k) {
      uint32_t v = m.corner_vertex(FaceId(f), k).value;
      used[v] = 1;
      p[k] = position(m, v);
    }
    Vec3 n = cross(p[1] - p[0], p[2] - p[0]);
    total += 0.5 * std::sqrt(double(dot(n, n)));
    s.area_cdf[f] = total;
  }
  for (uint32_t v = 0; v < m.vertex_count(); ++v)
    if (used[v]) s.vertices.push_back(v);
  uint64_t automatic = std::clamp<uint64_t>(10ull * nf, 100000ull, 2000000ull);
  // A surface of zero area has nowhere to put area samples; its vertices still count.
  s.area_samples = total > 0 ? (requested ? requested : uint32_t(automatic)) : 0;
  return s;
}

/// Measures one chunk of `from`'s samples against `to`.
Partial measure_chunk(const SampleSet& from, const Bvh& to, uint32_t chunk, uint32_t seed) {
  const Mesh& m = *from.mesh;
  Rng rng{stream_seed(seed, from.side, chunk)};
  const uint32_t begin = chunk * kChunk, end = std::min(from.count(), begin + kChunk);
  const double total = from.area_cdf.empty() ? 0.0 : from.area_cdf.back();
  Partial out;
  Vec3 hint{};
  bool have_hint = false;
  uint32_t face = 0;
  for (uint32_t i = begin; i < end; ++i) {
    Vec3 p;
    if (i < from.area_samples) {
      double u = (double(i) + rng.uniform()) / double(from.area_samples) * total;
      // Stratum positions increase with i, so after one binary search the face only walks.
      if (i == begin)
        face = uint32_t(std::upper_bound(from.area_cdf.begin(), from.area_cdf.end(), u) - from.area_cdf.begin());
      while (face + 1 < from.area_cdf.size() && from.area_cdf[face] <= u) ++face;
      face = std::min<uint32_t>(face, uint32_t(from.area_cdf.size()) - 1);
      // Uniform point in the triangle: the square-root warp of two uniforms.
      float r1 = std::sqrt(float(rng.uniform())), r2 = float(rng.uniform());
      Vec3 a = position(m, m.corner_vertex(FaceId(face), 0).value);
      Vec3 b = position(m, m.corner_vertex(FaceId(face), 1).value);
      Vec3 c = position(m, m.corner_vertex(FaceId(face), 2).value);
      p = a * (1 - r1) + b * (r1 * (1 - r2)) + c * (r1 * r2);
    } else {
      p = position(m, from.vertices[i - from.area_samples]);
    }
    Closest hit = to.closest(p, have_hint ? &hint : nullptr);
    hint = hit.point;
    have_hint = true;
    double d = std::sqrt(double(hit.distance_sq));
    out.max = std::max(out.max, d);
    out.sum += d;
    out.sum_sq += d * d;
  }
  return out;
}

}  // namespace

SurfaceDistance measure_distance(const Mesh& a, const Mesh& b, const MeasureOptions& options) {
  if (a.face_count() == 0) throw Error(ErrorCode::kInvalidArgument, "measure_distance: mesh A has no faces");
  if (b.face_count() == 0) throw Error(ErrorCode::kInvalidArgument, "measure_distance: mesh B has no faces");

  Bvh bvh_a(a, "measure_distance: mesh A"), bvh_b(b, "measure_distance: mesh B");
  SampleSet sa = make_samples(a, options.samples, 0), sb = make_samples(b, options.samples, 1);

  const uint32_t chunks_a = sa.chunks(), chunks_total = chunks_a + sb.chunks();
  std::vector<Partial> partial(chunks_total);
  // With an observer, work proceeds in batches so that progress is reported (and abort
  // honoured) from the calling thread, as the header promises, about a hundred times per
  // measure; without one, a single parallel loop balances the cores best.
  const uint32_t batch = options.progress ? std::max(1u, chunks_total / 100) : chunks_total;
  for (uint32_t first = 0; first < chunks_total; first += batch) {
    const uint32_t last = std::min(chunks_total, first + batch);
    tbb::parallel_for(tbb::blocked_range<uint32_t>(first, last, 1), [&](const tbb::blocked_range<uint32_t>& r) {
      for (uint32_t c = r.begin(); c != r.end(); ++c)
        partial[c] = c < chunks_a ? measure_chunk(sa, bvh_b, c, options.seed)
                                  : measure_chunk(sb, bvh_a, c - chunks_a, options.seed);
    });
    if (options.progress && !options.progress(float(last) / float(chunks_total)))
      throw Error(ErrorCode::kAborted, "measure_distance: aborted");
  }

  Partial pa, pb;
  for (uint32_t c = 0; c < chunks_total; ++c) {
    Partial& into = c < chunks_a ? pa : pb;
    into.max = std::max(into.max, partial[c].max);
    into.sum += partial[c].sum;
    into.sum_sq += partial[c].sum_sq;
  }

  SurfaceDistance r;
  r.samples_a = sa.count();
  r.samples_b = sb.count();
  r.a_to_b_max = pa.max;
  r.b_to_a_max = pb.max;
  r.a_to_b_mean = r.samples_a ? pa.sum / r.samples_a : 0.0;
  r.b_to_a_mean = r.samples_b ? pb.sum / r.samples_b : 0.0;
  r.hausdorff = std::max(pa.max, pb.max);
  const double n = double(r.samples_a) + double(r.samples_b);
  r.mean = n > 0 ? (pa.sum + pb.sum) / n : 0.0;
  r.rms = n > 0 ? std::sqrt((pa.sum_sq + pb.sum_sq) / n) : 0.0;

  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  // Only vertices the faces use: an extracted LOD may keep every original position.
  for (uint32_t v : sa.vertices)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], a.positions[3 * size_t(v) + k]);
      hi[k] = std::max(hi[k], a.positions[3 * size_t(v) + k]);
    }
  double dx = double(hi[0]) - lo[0], dy = double(hi[1]) - lo[1], dz = double(hi[2]) - lo[2];
  r.diagonal = std::sqrt(dx * dx + dy * dy + dz * dz);
  return r;
}

}  // namespace semisimp
