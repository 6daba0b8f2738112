// `semisimp edit IN --script EDITS.json -o OUT.lodh`: applies an edit script
// (docs/edit-script.md) to a hierarchy and writes it with the extended journal.
#include <cstdio>
#include <optional>
#include <nlohmann/json.hpp>

#include "cli.h"

namespace semisimp::cli {

void add_edit_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string in, out, script, journal_out;
    bool verify = false, flat = false, exact = false, quadrics = false, build_order_ids = false;
    uint32_t position_bits = 16;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "edit", "Apply an edit script (reorder, refine, simplify, preserve, eliminate) to a hierarchy and write .lodh");
  sub->add_option("IN", args->in, "Input .lodh (its journal is continued) or mesh (built first)")->required();
  sub->add_option("-o,--output", args->out, "Output .lodh file");
  sub->add_option("--script", args->script, "Edit script (JSON, docs/edit-script.md)");
  sub->add_option("--journal-out", args->journal_out, "Also write the whole journal as an edit script");
  sub->add_flag("--verify", args->verify,
                "Check that the journal replayed on the input gives the output hierarchy and order bit for bit");
  sub->add_flag("--flat", args->flat, "Write the exact, uncompressed layout");
  sub->add_flag("--exact", args->exact, "Packed but not quantized");
  sub->add_option("--position-bits", args->position_bits, "Quantization of positions, bits per axis (8..24)");
  sub->add_flag("--quadrics", args->quadrics, "Also store per-node quadrics");
  sub->add_flag("--build-order-ids", args->build_order_ids,
                "A mesh input: keep the builder's ids instead of the depth-first ids `build` gives by default "
                "(the script's node ids are read in the numbering chosen)");
  sub->callback([&g, &action, args] {
    if (!args->out.empty() && !is_lodh_path(args->out)) throw CLI::ValidationError("--output", "must end in .lodh");
    if (args->out.empty() && args->journal_out.empty() && !args->verify)
      throw CLI::ValidationError("edit", "nothing to do: give -o, --journal-out or --verify");
    if (args->position_bits < 8 || args->position_bits > 24)
      throw CLI::ValidationError("--position-bits", "must be in [8, 24]");
    action = [&g, args] {
      std::string script_text;
      if (!args->script.empty()) {
        std::vector<uint8_t> bytes = read_file(args->script);
        script_text.assign(bytes.begin(), bytes.end());
      }
      Input input = load_input(g, args->in);
      const bool built = !input.hierarchy;
      (void)hierarchy_of(g, input);
      // A mesh input gets the ids `semisimp build` would give it (depth-first by default), so
      // node ids in a script mean the same as in that file; renumbered before any edit, as the
      // journal names ids. A .lodh input keeps its ids (its journal names them).
      if (built && !args->build_order_ids) renumber_depth_first(input.mesh, *input.hierarchy);
      Hierarchy h = std::move(*input.hierarchy);
      // The replay base for --verify: the hierarchy as loaded. With no earlier journal it is
      // what the whole journal starts from; with one, only order edits can be undone by
      // resetting the order list (moves, segments and partitions change the hierarchy itself).
      std::optional<Hierarchy> loaded;
      if (args->verify) loaded = h;
      const bool prior = !input.journal.empty();
      EditSession session(std::move(input.mesh), std::move(h), input.journal);
      const size_t before = session.undo_depth();
      if (!script_text.empty()) session.apply_script(script_text, args->script);
      const std::string journal = session.journal_json();
      if (!g.quiet)
        std::fprintf(stderr, "semisimp: %zu edits applied; position %u of %u, %u faces\n",
                     session.undo_depth() - before, session.position(), session.max_position(),
                     session.face_count());
      if (args->verify) {
        const nlohmann::json edits = nlohmann::json::parse(journal)["edits"];
        bool order_only = true;
        for (const nlohmann::json& e : nlohmann::json::parse(input.journal.empty() ? "{}" : input.journal)
                                           .value("edits", nlohmann::json::array())) {
          const std::string op = e.value("op", "");
          if (op == "move" || op == "segment" || op == "partition") order_only = false;
        }
        if (prior && !order_only)
          throw Error(ErrorCode::kInvalidArgument,
                      args->in + ": cannot verify: its earlier journal has move, segment or partition edits, "
                                 "which replay only on the hierarchy they started from (verify the original file)");
        Hierarchy base = std::move(*loaded);
        if (prior) base.order = automatic_order(base);
        EditSession replay(session.mesh(), std::move(base));
        replay.apply_script(journal, args->in + " (journal)");
        const Hierarchy& a = replay.hierarchy();
        const Hierarchy& b = session.hierarchy();
        if (a.order != b.order || a.children != b.children || a.position != b.position ||
            a.face_death != b.face_death)
          throw Error(ErrorCode::kInvalidData,
                      args->in + ": the journal does not replay to this hierarchy (edited by another tool?)");
        std::printf("verified: the journal's %zu edits replay to the same hierarchy and order list\n", edits.size());
      }
      if (!args->journal_out.empty()) {
        std::string pretty = nlohmann::json::parse(journal).dump(1) + "\n";
        write_file_atomic(args->journal_out, pretty.data(), pretty.size());
      }
      if (!args->out.empty()) {
        LodhWriteOptions options;
        options.flat = args->flat;
        options.exact = args->exact;
        options.position_bits = args->position_bits;
        options.store_quadrics = args->quadrics;
        options.journal_json = journal;
        write_lodh(args->out, session.mesh(), session.hierarchy(), options);
        std::printf("wrote %s: %u collapses, journal of %zu edits\n", args->out.c_str(), session.max_position(),
                    nlohmann::json::parse(journal)["edits"].size());
      }
      return int(kExitOk);
    };
  });
}

}  // namespace semisimp::cli
