// `semisimp simplify IN -o OUT (--faces N | --ratio R | --error E)` and
// `semisimp lods IN -o OUT.glb (--faces N1,N2,... | --ratios R1,R2,...)`: build the full
// hierarchy once, then extract cuts: by default, for a mesh input, the cut the hierarchy's
// own errors choose (cut_for_face_budget / cut_for_error), and for a .lodh input the LOD
// position of its order list (which an author may have edited); --cut picks either.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "cli.h"

namespace semisimp::cli {

namespace {

/// The largest error bound among the nodes of a cut: how far, at most, any point of the
/// original surface moved.
float cut_error(const Hierarchy& h, const CutMapping& mapping) {
  float e = 0.0f;
  for (NodeId n : mapping.vertex_node) e = std::max(e, h.error_bound[n.value]);
  return e;
}

/// How a face count or an error bound becomes a cut (--cut).
enum class CutRule { kAuto, kOrder, kBest };

/// --cut auto: the order list of a .lodh (the author's LODs), the best cut of a hierarchy
/// built here from a mesh (its order list is only the builder's greedy sequence).
bool use_order(CutRule rule, const Input& input) {
  return rule == CutRule::kOrder || (rule == CutRule::kAuto && is_lodh_path(input.path));
}

void add_cut_option(CLI::App* sub, CutRule* rule) {
  static const std::map<std::string, CutRule> names = {
      {"auto", CutRule::kAuto}, {"order", CutRule::kOrder}, {"best", CutRule::kBest}};
  sub->add_option("--cut", *rule,
                  "Which cut: 'order' = a LOD position of the order list, 'best' = chosen top-down by "
                  "the hierarchy's errors, 'auto' (default) = order for a .lodh input, best for a mesh")
      ->transform(CLI::CheckedTransformer(names, CLI::ignore_case));
}

/// The cut for at most `faces` faces under the rule; *position gets the LOD position, or
/// kNoPosition when the cut is not one.
constexpr uint32_t kNoPosition = ~0u;
AppliedSet cut_for_faces(const Hierarchy& h, bool order, uint32_t faces, uint32_t* position) {
  if (!order) {
    *position = kNoPosition;
    return cut_for_face_budget(h, faces);
  }
  *position = position_for_face_count(h, faces);
  return applied_at_position(h, h.order, *position);
}

uint32_t faces_for_ratio(const Mesh& mesh, double ratio) {
  if (!(ratio > 0.0 && ratio <= 1.0))
    throw Error(ErrorCode::kInvalidArgument, "--ratio: must be in (0, 1], got " + std::to_string(ratio));
  return uint32_t(std::llround(double(mesh.face_count()) * ratio));
}

}  // namespace

void add_simplify_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string in, out;
    uint32_t faces = 0;
    double ratio = 0, error = -1;
    CutRule cut = CutRule::kAuto;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "simplify", "Build the simplification hierarchy and write the cut at a face count, a ratio "
                  "of the input's faces, or an error bound");
  sub->add_option("IN", args->in, "Input mesh, or a .lodh hierarchy (used as stored)")->required();
  sub->add_option("-o,--output", args->out, "Output mesh (.obj .ply .gltf .glb)")->required();
  auto* f = sub->add_option("--faces", args->faces, "Target face count (the result has at most this many)");
  auto* r = sub->add_option("--ratio", args->ratio, "Target as a fraction of the input's faces, in (0,1]");
  auto* e = sub->add_option("--error", args->error,
                            "Largest conservative error bound, as a fraction of the bounding-box "
                            "diagonal (0.01 = 1%)");
  add_cut_option(sub, &args->cut);
  f->excludes(r)->excludes(e);
  r->excludes(e);
  sub->callback([&g, &action, args, f, r, e] {
    if (f->count() + r->count() + e->count() != 1)
      throw CLI::ValidationError("simplify", "give exactly one of --faces, --ratio, --error");
    action = [&g, args, f, r] {
      Input input = load_input(g, args->in);
      const Mesh& mesh = input.mesh;
      const Hierarchy& h = hierarchy_of(g, input);
      const bool order = use_order(args->cut, input);
      uint32_t k = 0;
      AppliedSet applied;
      if (f->count()) {
        applied = cut_for_faces(h, order, args->faces, &k);
      } else if (r->count()) {
        applied = cut_for_faces(h, order, faces_for_ratio(mesh, args->ratio), &k);
      } else {
        if (!(args->error >= 0.0) || !std::isfinite(args->error))
          throw Error(ErrorCode::kInvalidArgument, "--error: must be a finite number >= 0");
        float bound = float(args->error * double(compute_stats(mesh).diagonal()));
        if (order) {
          k = position_for_error(h, bound);
          applied = applied_at_position(h, h.order, k);
        } else {
          k = kNoPosition;
          applied = cut_for_error(h, bound);
        }
      }
      CutMapping mapping;
      Mesh cut = extract_cut(h, mesh, applied, &mapping);
      export_mesh(cut, args->out);
      float diag = compute_stats(mesh).diagonal();
      float err = cut_error(h, mapping);
      std::string where = k == kNoPosition ? std::string("best cut")
                                           : "LOD position " + std::to_string(k) + " of " + std::to_string(h.order.size());
      std::printf("wrote %s: %u faces, %u vertices (from %u faces; %s; error bound %g = %.4g%% of diagonal)\n",
                  args->out.c_str(), cut.face_count(), cut.vertex_count(), mesh.face_count(), where.c_str(),
                  double(err), diag > 0 ? 100.0 * double(err / diag) : 0.0);
      return int(kExitOk);
    };
  });
}

void add_lods_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string in, out;
    std::vector<uint32_t> faces;
    std::vector<double> ratios;
    uint32_t viewport = 1080;
    CutRule cut = CutRule::kAuto;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "lods", "Write a discrete LOD chain as one glTF/GLB (MSFT_lod with MSFT_screencoverage hints)");
  sub->add_option("IN", args->in, "Input mesh, or a .lodh hierarchy (used as stored)")->required();
  sub->add_option("-o,--output", args->out, "Output (.glb or .gltf)")->required();
  auto* f = sub->add_option("--faces", args->faces, "Face counts, finest first (e.g. 5000,1000,200)")->delimiter(',');
  auto* r = sub->add_option("--ratios", args->ratios, "Fractions of the input's faces, finest first")->delimiter(',');
  sub->add_option("--viewport", args->viewport,
                  "Screen height in pixels the coverage hints assume (1 px error at the switch)");
  add_cut_option(sub, &args->cut);
  f->excludes(r);
  sub->callback([&g, &action, args, f, r] {
    if ((f->count() > 0) + (r->count() > 0) != 1) throw CLI::ValidationError("lods", "give --faces or --ratios");
    action = [&g, args, r] {
      Input input = load_input(g, args->in);
      const Mesh& mesh = input.mesh;
      std::vector<uint32_t> targets = args->faces;
      if (r->count())
        for (double ratio : args->ratios) targets.push_back(faces_for_ratio(mesh, ratio));
      for (size_t i = 1; i < targets.size(); ++i)
        if (targets[i] >= targets[i - 1])
          throw Error(ErrorCode::kInvalidArgument, "--faces/--ratios: must be strictly decreasing");
      if (args->viewport == 0) throw Error(ErrorCode::kInvalidArgument, "--viewport: must be > 0");
      const Hierarchy& h = hierarchy_of(g, input);
      float diag = compute_stats(mesh).diagonal();
      std::vector<Mesh> lods;
      std::vector<float> bounds;
      std::vector<double> errors;  // measured symmetric Hausdorff distance to the input
      for (uint32_t target : targets) {
        CutMapping mapping;
        uint32_t position = 0;
        lods.push_back(extract_cut(h, mesh, cut_for_faces(h, use_order(args->cut, input), target, &position), &mapping));
        bounds.push_back(cut_error(h, mapping));
        ProgressBar bar(g, "measure");
        MeasureOptions mo;
        mo.progress = bar.fn();
        errors.push_back(lods.back().face_count() == mesh.face_count() && lods.back().vertex_count() == mesh.vertex_count()
                             ? 0.0
                             : measure_distance(mesh, lods.back(), mo).hausdorff);
      }
      // MSFT_screencoverage[i] is the smallest screen-area fraction at which LOD i is shown.
      // LOD i+1 may take over once its measured error projects to at most one pixel: with
      // the object's diagonal spanning about sqrt(coverage)·H pixels, that is
      // coverage <= (diag/(e·H))². (The conservative bound would be safe but, counting
      // tangential sliding, switches far too late.)
      const double H = double(args->viewport);
      std::vector<float> coverage(lods.size());
      for (size_t i = 0; i < lods.size(); ++i) {
        double c = 1.0 / (H * H);  // the last LOD: until the object is below a pixel
        if (i + 1 < lods.size()) {
          double e = std::max(double(errors[i + 1]), 1e-12);
          c = std::min(1.0, std::pow(double(diag) / (e * H), 2.0));
        }
        if (i > 0) c = std::min(c, double(coverage[i - 1]) * 0.999);  // strictly decreasing
        coverage[i] = float(c);
      }
      export_lod_chain(lods, coverage, args->out);
      std::printf("wrote %s: %zu LODs\n", args->out.c_str(), lods.size());
      for (size_t i = 0; i < lods.size(); ++i)
        std::printf("  LOD%zu  %7u faces  Hausdorff %-10.4g (%.3g%% of diagonal; bound %.3g%%)  screen coverage >= %g\n",
                    i, lods[i].face_count(), errors[i], diag > 0 ? 100.0 * errors[i] / double(diag) : 0.0,
                    diag > 0 ? 100.0 * double(bounds[i] / diag) : 0.0, double(coverage[i]));
      return int(kExitOk);
    };
  });
}

}  // namespace semisimp::cli
