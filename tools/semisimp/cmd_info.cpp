// `semisimp info FILE [--json]`: what a mesh contains and how its surface is connected.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli.h"

namespace semisimp::cli {

namespace {

std::string attribute_names(uint32_t mask) {
  static const std::pair<uint32_t, const char*> kNames[] = {
      {kAttrNormal, "normal"}, {kAttrUV0, "uv0"},         {kAttrUV1, "uv1"},
      {kAttrColor, "color"},   {kAttrJoints, "joints"},   {kAttrWeights, "weights"}};
  std::string s;
  for (auto [bit, name] : kNames)
    if (mask & bit) s += (s.empty() ? "" : ",") + std::string(name);
  return s.empty() ? "none" : s;
}

}  // namespace

void add_info_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string file;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand("info", "Print vertices, faces, wedges, components, boundary, "
                                             "non-manifold and seam edges, materials, bounding box");
  sub->add_option("FILE", args->file, "Mesh (.obj .ply .off .stl .gltf .glb)")->required();
  sub->add_flag("--json", args->json, "Print one JSON object instead of text");
  sub->callback([&g, &action, args] {
    action = [&g, args] {
      ImportReport report;
      Mesh mesh = load_mesh(g, args->file, &report);
      MeshStats s = compute_stats(mesh);
      if (args->json) {
        nlohmann::json j = {
            {"file", args->file},
            {"vertices", s.vertices},
            {"faces", s.faces},
            {"wedges", s.wedges},
            {"components", s.components},
            {"boundary_edges", s.boundary_edges},
            {"non_manifold_edges", s.non_manifold_edges},
            {"seam_edges", s.seam_edges},
            {"materials", s.materials},
            {"attributes", attribute_names(s.attributes)},
            {"bbox_min", {s.bbox_min[0], s.bbox_min[1], s.bbox_min[2]}},
            {"bbox_max", {s.bbox_max[0], s.bbox_max[1], s.bbox_max[2]}},
            {"diagonal", s.diagonal()},
            {"import",
             {{"input_vertices", report.input_vertices},
              {"input_faces", report.input_faces},
              {"triangulated_polygons", report.triangulated_polygons},
              {"degenerate_faces_dropped", report.degenerate_faces_dropped},
              {"duplicate_faces_dropped", report.duplicate_faces_dropped},
              {"warnings", report.warnings}}}};
        std::printf("%s\n", j.dump(2).c_str());
      } else {
        std::printf("file               %s\n", args->file.c_str());
        std::printf("vertices           %u\n", s.vertices);
        std::printf("faces              %u\n", s.faces);
        std::printf("wedges             %u\n", s.wedges);
        std::printf("components         %u\n", s.components);
        std::printf("boundary edges     %u\n", s.boundary_edges);
        std::printf("non-manifold edges %u\n", s.non_manifold_edges);
        std::printf("seam edges         %u\n", s.seam_edges);
        std::printf("materials          %u\n", s.materials);
        std::printf("attributes         %s\n", attribute_names(s.attributes).c_str());
        std::printf("bounding box       [%g %g %g] .. [%g %g %g] (diagonal %g)\n", s.bbox_min[0],
                    s.bbox_min[1], s.bbox_min[2], s.bbox_max[0], s.bbox_max[1], s.bbox_max[2],
                    double(s.diagonal()));
        std::printf("dropped on import  %u degenerate, %u duplicate faces\n",
                    report.degenerate_faces_dropped, report.duplicate_faces_dropped);
      }
      return int(kExitOk);
    };
  });
}

}  // namespace semisimp::cli
