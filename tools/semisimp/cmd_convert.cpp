// `semisimp convert IN -o OUT`: re-encode a mesh, keeping attributes, seams and materials.
#include <cstdio>

#include "cli.h"

namespace semisimp::cli {

void add_convert_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string in, out;
    bool embed = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand("convert", "Convert a mesh between formats (.obj .ply .off "
                                                ".stl .gltf .glb in; .obj .ply .gltf .glb out)");
  sub->add_option("IN", args->in, "Input mesh")->required();
  sub->add_option("-o,--output", args->out, "Output mesh (.obj .ply .gltf .glb)")->required();
  sub->add_flag("--embed-textures", args->embed, "glTF: embed textures instead of referencing them");
  sub->callback([&g, &action, args] {
    action = [&g, args] {
      Mesh mesh = load_mesh(g, args->in);
      ExportOptions options;
      options.embed_textures = args->embed;
      export_mesh(mesh, args->out, options);
      note(g, "wrote " + args->out + " (" + std::to_string(mesh.vertex_count()) + " vertices, " +
                  std::to_string(mesh.face_count()) + " faces, " +
                  std::to_string(mesh.materials.size()) + " materials)");
      return int(kExitOk);
    };
  });
}

}  // namespace semisimp::cli
