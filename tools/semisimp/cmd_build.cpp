// `semisimp build IN -o OUT.lodh`: import, build the whole hierarchy, write the container
// (depth-first ids by default; the build order is stored, so the order list stays automatic).
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli.h"

namespace semisimp::cli {

void add_build_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string in, out;
    bool flat = false, exact = false, quadrics = false, streaming = false, compact = false, dfs = false,
         build_order_ids = false;
    uint32_t position_bits = 16, error_mantissa_bits = 8;
    std::string partition, placement = "optimal";
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand("build", "Build the simplification hierarchy of a mesh and write it as .lodh");
  sub->add_option("IN", args->in, "Input mesh")->required();
  sub->add_option("-o,--output", args->out, "Output .lodh file")->required();
  sub->add_flag("--flat", args->flat, "Exact, uncompressed layout usable in place from a memory map");
  sub->add_flag("--exact", args->exact, "Packed but not quantized: every float stored exactly");
  sub->add_option("--position-bits", args->position_bits, "Quantization of positions, bits per axis (8..24)");
  sub->add_flag("--quadrics", args->quadrics, "Also store per-node quadrics (for geometric editing)");
  sub->add_flag("--streaming-ids", args->streaming,
                "Format 2.0: store ids in streaming order (smaller packed file; readers get children-first ids)");
  sub->add_flag("--dfs-ids", args->dfs,
                "The default: number vertices, nodes, wedges and faces in depth-first order (each subtree "
                "contiguous, interior nodes in post-order): faster view-dependent cut updates in the runtime and a "
                "smaller packed file; the build order is recorded, so the order list still reads as automatic. "
                "Skipped with --streaming-ids or --compact (they renumber again)");
  sub->add_flag("--build-order-ids", args->build_order_ids,
                "Keep the builder's ids instead (vertices as imported, interior nodes in collapse order; a .lodh "
                "input keeps its stored ids): the default before depth-first ids");
  sub->add_flag("--compact", args->compact,
                "Format 3.2: streaming ids and range-coded positions, tree, error bounds and faces (smallest file)");
  sub->add_option("--error-mantissa-bits", args->error_mantissa_bits,
                  "Mantissa bits kept of error bounds, rounded up (4..23; 4 makes bounds up to 6.25% looser)");
  sub->add_option("--placement", args->placement,
                  "Where a collapse puts its node: optimal (quadric minimiser) or endpoint (half-edge collapse: "
                  "the node keeps one child's position, which a --compact file stores as a flag); rebuilds a .lodh "
                  "input's hierarchy")
      ->check(CLI::IsMember({"optimal", "endpoint"}));
  sub->add_option("--partition", args->partition,
                  "Simplify each partition on its own before they merge: material, uv-chart or skin "
                  "(dominant joint); rebuilds a .lodh input's hierarchy")
      ->check(CLI::IsMember({"material", "uv-chart", "skin"}));
  sub->callback([&g, &action, args] {
    if (!is_lodh_path(args->out)) throw CLI::ValidationError("--output", "must end in .lodh");
    if (args->streaming && args->flat) throw CLI::ValidationError("--streaming-ids", "applies to packed files, not --flat");
    if (args->position_bits < 8 || args->position_bits > 24)
      throw CLI::ValidationError("--position-bits", "must be in [8, 24]");
    if (args->compact && (args->flat || args->exact))
      throw CLI::ValidationError("--compact", "applies to packed quantized files, not --flat or --exact");
    if (args->dfs && args->build_order_ids)
      throw CLI::ValidationError("--dfs-ids", "cannot be combined with --build-order-ids (choose one numbering)");
    if (args->error_mantissa_bits < 4 || args->error_mantissa_bits > 23)
      throw CLI::ValidationError("--error-mantissa-bits", "must be in [4, 23]");
    action = [&g, args] {
      Input input = load_input(g, args->in);
      const bool endpoint = args->placement == "endpoint";
      if (!args->partition.empty() || endpoint) {
        ProgressBar bar(g, "simplify");
        BuildOptions bo;
        if (!args->partition.empty()) {
          PartitionBy by = args->partition == "material"   ? PartitionBy::kMaterial
                           : args->partition == "uv-chart" ? PartitionBy::kUVChart
                                                           : PartitionBy::kSkin;
          bo.partition = partition_vertices(input.mesh, by);
        }
        if (endpoint) bo.placement = Placement::kEndpoint;
        bo.progress = bar.fn();
        input.hierarchy = build_hierarchy(input.mesh, bo);
      }
      (void)hierarchy_of(g, input);  // sets input.hierarchy
      // Depth-first ids unless the layout renumbers again (streaming ids) or the caller
      // keeps the builder's; the build order is recorded either way (Hierarchy::build_order).
      const bool renumbers = args->streaming || args->compact;
      const bool dfs = !args->build_order_ids && !renumbers;
      if (args->dfs && renumbers)
        note(g, "--dfs-ids skipped: " + std::string(args->compact ? "--compact" : "--streaming-ids") +
                    " numbers the file in streaming order");
      if (dfs) renumber_depth_first(input.mesh, *input.hierarchy);
      const Hierarchy& h = *input.hierarchy;
      LodhWriteOptions options;
      options.flat = args->flat;
      options.exact = args->exact;
      options.position_bits = args->position_bits;
      options.store_quadrics = args->quadrics;
      options.renumber = args->streaming;
      options.compact = args->compact;
      options.error_mantissa_bits = args->error_mantissa_bits;
      nlohmann::json build = {{"builder", "quadric edge collapse"}, {"defaults", args->partition.empty() && !endpoint}};
      if (!args->partition.empty()) build["partition"] = args->partition;
      if (endpoint) build["placement"] = "endpoint";
      const bool stored = input.hierarchy && is_lodh_path(args->in) && args->partition.empty() && !endpoint;
      build["ids"] = dfs ? "depth-first" : renumbers ? "streaming" : stored ? "as stored" : "build-order";
      options.build_options_json = build.dump();
      write_lodh(args->out, input.mesh, h, options);
      size_t bytes = read_file(args->out).size();
      std::printf("wrote %s: %u leaves, %u collapses, %u faces, %zu bytes (%.1f bits per input vertex)\n",
                  args->out.c_str(), h.leaf_count, h.interior_count(), input.mesh.face_count(), bytes,
                  input.mesh.vertex_count() ? 8.0 * double(bytes) / input.mesh.vertex_count() : 0.0);
      return int(kExitOk);
    };
  });
}

}  // namespace semisimp::cli
