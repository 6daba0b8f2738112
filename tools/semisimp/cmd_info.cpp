// `semisimp info FILE [--json]`: what a mesh contains and how its surface is connected.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "semisimp/format.h"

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
  sub->add_option("FILE", args->file, "Mesh (.obj .ply .off .stl .gltf .glb) or .lodh hierarchy")->required();
  sub->add_flag("--json", args->json, "Print one JSON object instead of text");
  sub->callback([&g, &action, args] {
    action = [&g, args] {
      ImportReport report;
      Input input;
      if (is_lodh_path(args->file)) {
        input = load_input(g, args->file);
      } else {
        input.mesh = load_mesh(g, args->file, &report);
      }
      const Mesh& mesh = input.mesh;
      MeshStats s = compute_stats(mesh);
      nlohmann::json hier;
      if (input.hierarchy) {
        const Hierarchy& h = *input.hierarchy;
        uint32_t roots = 0;
        for (NodeId p : h.parent) roots += p.valid() ? 0 : 1;
        std::vector<uint8_t> bytes = read_file(args->file);
        auto fi = format::read_info(bytes.data(), bytes.size());
        size_t journal_edits = 0;
        if (!input.journal.empty()) {
          nlohmann::json jj = nlohmann::json::parse(input.journal, nullptr, false);
          if (jj.is_object() && jj.contains("edits") && jj["edits"].is_array()) journal_edits = jj["edits"].size();
        }
        hier = {{"nodes", h.node_count()},
                {"order", h.order == automatic_order(h) ? "automatic" : "edited"},
                {"journal_edits", journal_edits},
                {"leaves", h.leaf_count},
                {"collapses", h.interior_count()},
                {"roots", roots},
                {"wedges", h.wedge_count()},
                {"file_bytes", bytes.size()},
                {"bits_per_vertex", h.leaf_count ? 8.0 * double(bytes.size()) / h.leaf_count : 0.0},
                {"format_version", fi.ok() ? std::to_string(fi->version_major) + "." + std::to_string(fi->version_minor) : "?"},
                {"layout", fi.ok() ? (fi->layout == format::Layout::kFlat ? "flat" : (fi->quantized ? "packed, quantized" : "packed, exact")) : "?"}};
      }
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
        if (!hier.is_null()) j["hierarchy"] = hier;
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
        if (hier.is_null()) {
          std::printf("dropped on import  %u degenerate, %u duplicate faces\n",
                      report.degenerate_faces_dropped, report.duplicate_faces_dropped);
        } else {
          std::printf("hierarchy          %u nodes (%u leaves, %u collapses), %u roots\n",
                      hier["nodes"].get<uint32_t>(), hier["leaves"].get<uint32_t>(),
                      hier["collapses"].get<uint32_t>(), hier["roots"].get<uint32_t>());
          std::printf("order list         %s, journal of %zu edits\n", hier["order"].get<std::string>().c_str(),
                      hier["journal_edits"].get<size_t>());
          std::printf("file               .lodh %s, %s, %zu bytes (%.1f bits per vertex)\n",
                      hier["format_version"].get<std::string>().c_str(), hier["layout"].get<std::string>().c_str(),
                      hier["file_bytes"].get<size_t>(), hier["bits_per_vertex"].get<double>());
        }
      }
      return int(kExitOk);
    };
  });
}

}  // namespace semisimp::cli
