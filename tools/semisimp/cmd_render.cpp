// `semisimp render IN -o OUT.png [--faces N | --ratio R | --error E | --tau P | --compare
// F1,F2,...]`: a picture of a cut, ray-cast by the runtime (semisimp::runtime::render).
// The hierarchy (stored, or built now and handed to the runtime through a temporary flat
// .lodh) is loaded into a runtime Instance; the cut is a position of the automatic order
// list, or a view-dependent selection for --tau; with --clusters S the view-dependent cut is
// a runtime ClusterCut over clusters of at most S leaves (its drawn faces; --patches colours
// each face by the cluster of its first corner's cut node). The default camera frames the
// model from a three-quarter view; the PNG is encoded by stb_image_write.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

#include "cli.h"
#include "semisimp/runtime.h"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace semisimp::cli {

namespace {

namespace rt = semisimp::runtime;

struct Sphere {
  double center[3] = {0, 0, 0};
  double radius = 1;
};

Sphere bounding_sphere(const Mesh& mesh) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], double(mesh.positions[i]));
    hi[i % 3] = std::max(hi[i % 3], double(mesh.positions[i]));
  }
  Sphere s;
  if (mesh.positions.empty()) return s;
  double r2 = 0;
  for (int k = 0; k < 3; ++k) {
    s.center[k] = 0.5 * (lo[k] + hi[k]);
    r2 += 0.25 * (hi[k] - lo[k]) * (hi[k] - lo[k]);
  }
  s.radius = r2 > 0 ? std::sqrt(r2) : 1.0;
  return s;
}

// OpenGL lookAt and perspective, column-major, into a runtime Camera of width × height.
rt::Camera make_camera(const double eye[3], const double at[3], double fovy_deg, double near_plane, double far_plane,
                       uint32_t width, uint32_t height) {
  rt::Camera c;
  double f[3] = {at[0] - eye[0], at[1] - eye[1], at[2] - eye[2]};
  const double fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (double& x : f) x /= fl;
  double up[3] = {0, 1, 0};
  if (std::fabs(f[1]) > 0.99) up[1] = 0, up[2] = 1;
  double s[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
  const double sl = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  for (double& x : s) x /= sl;
  const double u[3] = {s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2], s[0] * f[1] - s[1] * f[0]};
  std::fill(std::begin(c.view), std::end(c.view), 0.0f);
  for (int k = 0; k < 3; ++k) {
    c.view[4 * k + 0] = float(s[k]);
    c.view[4 * k + 1] = float(u[k]);
    c.view[4 * k + 2] = float(-f[k]);
  }
  c.view[12] = float(-(s[0] * eye[0] + s[1] * eye[1] + s[2] * eye[2]));
  c.view[13] = float(-(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]));
  c.view[14] = float(f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2]);
  c.view[15] = 1;
  const double aspect = double(width) / double(height);
  const double t = 1.0 / std::tan(0.5 * fovy_deg * 3.14159265358979323846 / 180.0);
  std::fill(std::begin(c.projection), std::end(c.projection), 0.0f);
  c.projection[0] = float(t / aspect);
  c.projection[5] = float(t);
  c.projection[10] = float((far_plane + near_plane) / (near_plane - far_plane));
  c.projection[11] = -1;
  c.projection[14] = float(2 * far_plane * near_plane / (near_plane - far_plane));
  c.viewport_width = float(width);
  c.viewport_height = float(height);
  return c;
}

// The default view: from the front-right and above (+z front, +y up, as most bundled
// models are authored), looking at the bounding sphere's centre from the smallest distance
// that keeps every vertex inside 92 % of both fields of view (the silhouette's extremes are
// vertices; far tighter than the sphere for long models). Near and far enclose the sphere.
rt::Camera default_camera(const Mesh& mesh, const Sphere& sph, uint32_t width, uint32_t height) {
  const double fovy = 30.0;
  const double tan_v = std::tan(0.5 * fovy * 3.14159265358979323846 / 180.0);
  const double tan_h = tan_v * double(width) / double(height);
  double dir[3] = {0.62, 0.42, 0.66};
  const double l = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  for (double& x : dir) x /= l;
  // The camera's right (s) and up (u) axes for a view along −dir with +y up.
  double s[3] = {dir[2], 0, -dir[0]};  // (0,1,0) × dir
  const double sl = std::sqrt(s[0] * s[0] + s[2] * s[2]);
  for (double& x : s) x /= sl;
  const double u[3] = {dir[1] * s[2] - dir[2] * s[1], dir[2] * s[0] - dir[0] * s[2], dir[0] * s[1] - dir[1] * s[0]};
  double dist = 1e-6 * sph.radius;
  for (size_t i = 0; i + 2 < mesh.positions.size(); i += 3) {
    double o[3];
    for (int k = 0; k < 3; ++k) o[k] = double(mesh.positions[i + k]) - sph.center[k];
    const double x = o[0] * s[0] + o[1] * s[1] + o[2] * s[2], y = o[0] * u[0] + o[1] * u[1] + o[2] * u[2];
    const double z = o[0] * dir[0] + o[1] * dir[1] + o[2] * dir[2];  // towards the eye
    dist = std::max({dist, z + std::fabs(x) / (0.92 * tan_h), z + std::fabs(y) / (0.92 * tan_v)});
  }
  double eye[3];
  for (int k = 0; k < 3; ++k) eye[k] = sph.center[k] + dir[k] * dist;
  return make_camera(eye, sph.center, fovy, std::max(dist - 2 * sph.radius, 1e-3 * dist), dist + 2 * sph.radius,
                     width, height);
}

// "WxH" → width, height in [1, 16384].
bool parse_size(const std::string& s, uint32_t* w, uint32_t* h) {
  unsigned a = 0, b = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%u%c%u%c", &a, &x, &b, &extra) != 3 || (x != 'x' && x != 'X')) return false;
  if (a < 1 || b < 1 || a > 16384 || b > 16384) return false;
  *w = a, *h = b;
  return true;
}

// Hands an authoring hierarchy to the runtime: a flat (exact) .lodh in the temp directory,
// loaded and removed at once.
std::shared_ptr<const rt::Hierarchy> to_runtime(const Input& input, const rt::LoadOptions& options) {
  std::shared_ptr<const rt::Hierarchy> out;
  if (is_lodh_path(input.path)) {
    rt::Status s = rt::load_file(input.path, &out, options);
    if (!s.ok()) throw Error(ErrorCode::kInvalidData, s.message());
    return out;
  }
  std::string tmpl = (std::filesystem::temp_directory_path() / "semisimp-render-XXXXXX.lodh").string();
  const int fd = ::mkstemps(tmpl.data(), 5);
  if (fd < 0) throw Error(ErrorCode::kIo, "render: cannot create a temporary file in " + tmpl);
  ::close(fd);
  struct Remove {
    std::string path;
    ~Remove() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  } guard{tmpl};
  LodhWriteOptions wo;
  wo.flat = true;
  write_lodh(tmpl, input.mesh, *input.hierarchy, wo);
  rt::Status s = rt::load_file(tmpl, &out, options);
  if (!s.ok()) throw Error(ErrorCode::kInvalidData, s.message());
  return out;
}

void write_png(const rt::Image& image, const std::string& path) {
  std::vector<uint8_t> bytes;
  auto append = [](void* context, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(context);
    const uint8_t* p = static_cast<const uint8_t*>(data);
    v->insert(v->end(), p, p + size);
  };
  if (!stbi_write_png_to_func(append, &bytes, int(image.width), int(image.height), 3, image.rgb.data(),
                              int(3 * image.width)))
    throw Error(ErrorCode::kIo, path + ": PNG encoding failed");
  write_file_atomic(path, bytes.data(), bytes.size());
}

void check(const rt::Status& s) {
  if (!s.ok()) throw Error(ErrorCode::kInvalidData, s.message());
}

// The drawn faces of a ClusterCut as a RenderMesh. Plain: its own vertex buffer and the
// dense list of drawn indices. With patches, render colours a sample by the vertex_nodes
// entry of the hit face's nearest corner; to colour whole faces by the cluster of their
// first corner's cut node (ClusterCut::vertex_nodes, then node_clusters; kNone above the
// clusters), each face gets three vertices of its own (the positions only) whose entries
// are that cluster.
struct ClusterPicture {
  std::vector<float> vertices;
  std::vector<uint32_t> indices, vertex_nodes;
  rt::RenderMesh mesh;
};

void cluster_picture(const rt::ClusterCut& cut, bool patches, ClusterPicture* out) {
  cut.drawn_indices(&out->indices);
  const uint32_t stride = cut.hierarchy().vertex_stride();
  if (!patches) {
    out->mesh.vertices = cut.vertices();
    out->mesh.stride = stride;
    out->mesh.indices = out->indices;
    return;
  }
  const auto slot_nodes = cut.vertex_nodes();
  const auto clusters = cut.node_clusters();
  const auto v = cut.vertices();
  std::vector<uint32_t>& idx = out->indices;
  out->vertices.resize(3 * idx.size());
  out->vertex_nodes.resize(idx.size());
  for (size_t e = 0; e < idx.size(); ++e) {
    std::copy_n(&v[size_t(idx[e]) * stride], 3, &out->vertices[3 * e]);
    out->vertex_nodes[e] = clusters[slot_nodes[idx[e - e % 3]]];
  }
  for (size_t e = 0; e < idx.size(); ++e) idx[e] = uint32_t(e);  // each face its own vertices
  out->mesh.vertices = out->vertices;
  out->mesh.stride = 3;
  out->mesh.indices = out->indices;
  out->mesh.vertex_nodes = out->vertex_nodes;
}

}  // namespace

void add_render_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string in, out, size = "800x800";
    uint32_t faces = 0, supersample = 2, clusters = 0;
    double ratio = 0, error = -1, tau = 1;
    std::vector<double> camera;
    std::vector<uint32_t> compare;
    bool wireframe = false, patches = false;
    uint32_t width = 800, height = 800;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "render", "Ray-cast a picture (PNG) of a cut: at a face count, ratio or error bound, a view-dependent "
                "cut for a screen-space tolerance, or several LODs side by side; default: the original");
  sub->add_option("IN", args->in, "Input mesh, or a .lodh hierarchy (used as stored)")->required();
  sub->add_option("-o,--output", args->out, "Output image (.png)")->required();
  auto* f = sub->add_option("--faces", args->faces, "Cut of the order list with at most this many faces");
  auto* r = sub->add_option("--ratio", args->ratio, "Cut at a fraction of the input's faces, in (0,1]");
  auto* e = sub->add_option("--error", args->error,
                            "Cut at an error bound, as a fraction of the bounding-box diagonal (0.01 = 1%)");
  auto* t = sub->add_option("--tau", args->tau, "View-dependent cut: screen-space error tolerance in pixels (> 0)");
  auto* c = sub->add_option("--compare", args->compare,
                            "Face counts: the original and each of these cuts side by side")
                ->delimiter(',');
  sub->add_option("--camera", args->camera,
                  "ex,ey,ez,tx,ty,tz[,fovy_deg]: eye, target and vertical field of view (default 30); "
                  "default: a three-quarter view framing the model")
      ->delimiter(',');
  sub->add_option("--size", args->size, "Image size WxH in pixels (per panel with --compare)");
  sub->add_option("--supersample", args->supersample, "Rays per pixel along each axis, 1..4");
  sub->add_flag("--wireframe", args->wireframe, "Draw the cut's edges");
  sub->add_flag("--patches", args->patches,
                "Colour each cut node's patch (around its vertex); with --clusters each face by its cluster");
  auto* cl = sub->add_option("--clusters", args->clusters,
                             "With --tau: a cluster-granular cut (runtime ClusterCut) over clusters of at most "
                             "this many leaves (>= 1; 256 is the runtime's measured choice)");
  sub->callback([&g, &action, args, f, r, e, t, c, cl] {
    if (f->count() + r->count() + e->count() + t->count() + (c->count() > 0) > 1)
      throw CLI::ValidationError("render", "give at most one of --faces, --ratio, --error, --tau, --compare");
    if (!parse_size(args->size, &args->width, &args->height))
      throw CLI::ValidationError("--size", "expected WxH with each side in 1..16384, got '" + args->size + "'");
    if (!args->camera.empty() && args->camera.size() != 6 && args->camera.size() != 7)
      throw CLI::ValidationError("--camera", "expected 6 or 7 numbers: ex,ey,ez,tx,ty,tz[,fovy_deg]");
    for (double v : args->camera)
      if (!std::isfinite(v)) throw CLI::ValidationError("--camera", "numbers must be finite");
    if (args->camera.size() == 7 && !(args->camera[6] > 0 && args->camera[6] < 180))
      throw CLI::ValidationError("--camera", "fovy_deg must be in (0, 180)");
    if (args->camera.size() >= 6 && args->camera[0] == args->camera[3] && args->camera[1] == args->camera[4] &&
        args->camera[2] == args->camera[5])
      throw CLI::ValidationError("--camera", "the eye and the target must differ");
    if (t->count() && !(args->tau > 0 && std::isfinite(args->tau)))
      throw CLI::ValidationError("--tau", "must be a finite number > 0");
    if (cl->count() && !t->count())
      throw CLI::ValidationError("--clusters", "needs --tau (it selects a view-dependent cut)");
    if (cl->count() && args->clusters < 1)
      throw CLI::ValidationError("--clusters", "must be at least 1 (leaves per cluster), got 0");
    if (r->count() && !(args->ratio > 0 && args->ratio <= 1))
      throw CLI::ValidationError("--ratio", "must be in (0, 1]");
    if (e->count() && !(args->error >= 0 && std::isfinite(args->error)))
      throw CLI::ValidationError("--error", "must be a finite number >= 0");
    if (args->supersample < 1 || args->supersample > 4)
      throw CLI::ValidationError("--supersample", "must be in 1..4");
    if (c->count() && uint64_t(args->width) * (args->compare.size() + 1) > 16384)
      throw CLI::ValidationError("--compare", "the side-by-side image would be wider than 16384 pixels");
    action = [&g, args, f, r, e, t] {
      Input input = load_input(g, args->in);
      const Mesh& mesh = input.mesh;
      const Hierarchy& h = hierarchy_of(g, input);
      rt::LoadOptions load;
      load.cluster_max_leaves = args->clusters;
      std::shared_ptr<const rt::Hierarchy> rh = to_runtime(input, load);
      std::unique_ptr<rt::Instance> inst;
      check(rt::Instance::create(rh, &inst));
      std::unique_ptr<rt::ClusterCut> cluster_cut;
      if (args->clusters > 0) {
        const rt::Status s = rt::ClusterCut::create(rh, &cluster_cut);
        if (!s.ok()) throw Error(ErrorCode::kInvalidData, args->in + ": render --clusters: " + s.message());
      }

      const Sphere sph = bounding_sphere(mesh);
      const uint32_t W = args->width, H = args->height;
      rt::Camera camera;
      if (args->camera.empty()) {
        camera = default_camera(mesh, sph, W, H);
      } else {
        const double eye[3] = {args->camera[0], args->camera[1], args->camera[2]};
        const double at[3] = {args->camera[3], args->camera[4], args->camera[5]};
        const double d = std::sqrt((eye[0] - sph.center[0]) * (eye[0] - sph.center[0]) +
                                   (eye[1] - sph.center[1]) * (eye[1] - sph.center[1]) +
                                   (eye[2] - sph.center[2]) * (eye[2] - sph.center[2]));
        const double far_plane = d + 2 * sph.radius;
        camera = make_camera(eye, at, args->camera.size() == 7 ? args->camera[6] : 30.0, 1e-4 * far_plane, far_plane,
                             W, H);
      }
      rt::RenderOptions ro;
      ro.wireframe = args->wireframe;
      ro.patches = args->patches;
      ro.supersample = args->supersample;

      // The cuts to draw, as LOD positions (kNone: view-dependent selection).
      std::vector<uint32_t> positions;
      if (f->count()) {
        positions.push_back(position_for_face_count(h, args->faces));
      } else if (r->count()) {
        positions.push_back(position_for_face_count(h, uint32_t(std::llround(double(mesh.face_count()) * args->ratio))));
      } else if (e->count()) {
        positions.push_back(position_for_error(h, float(args->error * double(compute_stats(mesh).diagonal()))));
      } else if (t->count()) {
        positions.push_back(rt::kNone);
      } else {
        positions.push_back(0);
        for (uint32_t faces : args->compare) positions.push_back(position_for_face_count(h, faces));
      }

      rt::Image sheet;
      sheet.width = W * uint32_t(positions.size());
      sheet.height = H;
      sheet.rgb.assign(size_t(3) * sheet.width * H, 0);
      std::string summary;
      uint32_t last_faces = 0;
      for (size_t i = 0; i < positions.size(); ++i) {
        rt::Image panel;
        if (cluster_cut) {
          rt::SelectOptions so;
          so.tau_pixels = float(args->tau);
          for (int pass = 0; pass < 16; ++pass) {  // until no prefix moves
            const rt::ClusterSelectStats st = cluster_cut->select(camera, so);
            if (st.refined_steps + st.coarsened_steps == 0) break;
          }
          ClusterPicture pic;
          cluster_picture(*cluster_cut, args->patches, &pic);
          check(rt::render(pic.mesh, camera, ro, &panel));
          last_faces = cluster_cut->face_count();
        } else if (positions[i] == rt::kNone) {
          rt::SelectOptions so;
          so.tau_pixels = float(args->tau);
          for (int pass = 0; pass < 16; ++pass) {  // until nothing changes (a refused collapse may lift a pass later)
            rt::SelectStats st = inst->select(camera, so);
            if (st.splits + st.collapses == 0) break;
          }
        } else {
          (void)inst->set_lod_position(positions[i]);
        }
        if (!cluster_cut) {
          check(rt::render(*inst, camera, ro, &panel));
          last_faces = inst->face_count();
        }
        for (uint32_t y = 0; y < H; ++y)
          std::copy_n(&panel.rgb[size_t(3) * y * W], size_t(3) * W, &sheet.rgb[3 * (size_t(y) * sheet.width + i * W)]);
        summary += (i ? ", " : "") + std::to_string(last_faces);
      }
      write_png(sheet, args->out);
      std::string clusters;
      if (cluster_cut)
        clusters = "; " + std::to_string(cluster_cut->cluster_count()) + " clusters of at most " +
                   std::to_string(args->clusters) + " leaves";
      std::printf("wrote %s: %ux%u, %s face%s (from %u faces%s)\n", args->out.c_str(), sheet.width, sheet.height,
                  summary.c_str(), positions.size() == 1 && last_faces == 1 ? "" : "s", mesh.face_count(),
                  clusters.c_str());
      return int(kExitOk);
    };
  });
}

}  // namespace semisimp::cli
