// `semisimp edit IN --script EDITS.json -o OUT.lodh`: applies an edit script
// (docs/edit-script.md) to a hierarchy and writes it with the extended journal.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli.h"

namespace semisimp::cli {

void add_edit_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string in, out, script, journal_out;
    bool verify = false, flat = false, exact = false, quadrics = false;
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
                "Check that the journal replayed on the automatic order gives the output order bit for bit");
  sub->add_flag("--flat", args->flat, "Write the exact, uncompressed layout");
  sub->add_flag("--exact", args->exact, "Packed but not quantized");
  sub->add_option("--position-bits", args->position_bits, "Quantization of positions, bits per axis (8..24)");
  sub->add_flag("--quadrics", args->quadrics, "Also store per-node quadrics");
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
      Hierarchy h = hierarchy_of(g, input);
      EditSession session(std::move(input.mesh), std::move(h), input.journal);
      const size_t before = session.undo_depth();
      if (!script_text.empty()) session.apply_script(script_text, args->script);
      const std::string journal = session.journal_json();
      if (!g.quiet)
        std::fprintf(stderr, "semisimp: %zu edits applied; position %u of %u, %u faces\n",
                     session.undo_depth() - before, session.position(), session.max_position(),
                     session.face_count());
      if (args->verify) {
        Hierarchy base = session.hierarchy();
        base.order = automatic_order(base);
        EditSession replay(session.mesh(), std::move(base));
        replay.apply_script(journal, args->in + " (journal)");
        if (replay.hierarchy().order != session.hierarchy().order)
          throw Error(ErrorCode::kInvalidData,
                      args->in + ": the journal does not replay to this order list (edited by another tool?)");
        std::printf("verified: the journal's %zu edits replay to the same order list\n",
                    nlohmann::json::parse(journal)["edits"].size());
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
