// semisimp — the command-line tool. Subcommands are registered from cmd_*.cpp.
// Exit codes: 0 success, 1 bad input (a file that cannot be read, parsed or used),
// 2 usage (unknown subcommand or option, bad option value).
#include <cstdio>
#include <exception>

#include "cli.h"

int main(int argc, char** argv) {
  using namespace semisimp::cli;
  CLI::App app{"semisimp — semiautomatic simplification: build, edit and ship LOD hierarchies.\n"
               "Exit codes: 0 ok, 1 bad input, 2 usage."};
  app.set_version_flag("--version", "semisimp 0.1.0");
  app.require_subcommand(1);
  Globals g;
  app.add_flag("-q,--quiet", g.quiet, "No progress bar or informational messages on stderr");
  Action action;
  add_info_command(app, g, action);
  add_convert_command(app, g, action);
  add_measure_command(app, g, action);
  add_simplify_command(app, g, action);
  add_lods_command(app, g, action);
  add_build_command(app, g, action);
  add_render_command(app, g, action);
  add_edit_command(app, g, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  try {
    return action ? action() : kExitUsage;
  } catch (const semisimp::Error& e) {
    std::fprintf(stderr, "semisimp: %s\n", e.what());
    return e.code() == semisimp::ErrorCode::kInvalidArgument ? kExitUsage : kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "semisimp: out of memory\n");
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semisimp: internal error: %s\n", e.what());
    return kExitBadInput;
  }
}
