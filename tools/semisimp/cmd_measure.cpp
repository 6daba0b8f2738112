// `semisimp measure A B [--json]`: Metro-style symmetric surface distance between meshes.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli.h"

namespace semisimp::cli {

void add_measure_command(CLI::App& app, Globals& g, Action& action) {
  struct Args {
    std::string a, b;
    bool json = false;
    uint32_t samples = 0;
    uint32_t seed = 1;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "measure", "Symmetric Hausdorff, mean and RMS distance between two meshes (area-uniform "
                 "samples, closest points by Embree), absolute and relative to A's bounding-box diagonal");
  sub->add_option("A", args->a, "Reference mesh (a .lodh file stands for its original mesh)")->required();
  sub->add_option("B", args->b, "Compared mesh")->required();
  sub->add_option("--samples", args->samples, "Samples per mesh (0: about 10 per face)");
  sub->add_option("--seed", args->seed, "Sampling seed (results are deterministic per seed)");
  sub->add_flag("--json", args->json, "Print one JSON object");
  sub->callback([&g, &action, args] {
    action = [&g, args] {
      Mesh a = load_input(g, args->a).mesh;
      Mesh b = load_input(g, args->b).mesh;
      ProgressBar bar(g, "measure");
      MeasureOptions options;
      options.samples = args->samples;
      options.seed = args->seed;
      options.progress = bar.fn();
      SurfaceDistance d = measure_distance(a, b, options);
      bar.done();
      double diag = d.diagonal > 0 ? d.diagonal : 1.0;
      if (args->json) {
        nlohmann::json j = {{"a", args->a},
                            {"b", args->b},
                            {"hausdorff", d.hausdorff},
                            {"mean", d.mean},
                            {"rms", d.rms},
                            {"a_to_b_max", d.a_to_b_max},
                            {"b_to_a_max", d.b_to_a_max},
                            {"a_to_b_mean", d.a_to_b_mean},
                            {"b_to_a_mean", d.b_to_a_mean},
                            {"diagonal", d.diagonal},
                            {"relative", {{"hausdorff", d.hausdorff / diag}, {"mean", d.mean / diag}, {"rms", d.rms / diag}}},
                            {"samples", {{"a", d.samples_a}, {"b", d.samples_b}}}};
        std::printf("%s\n", j.dump(2).c_str());
      } else {
        std::printf("             absolute      relative to diagonal (%g)\n", d.diagonal);
        std::printf("hausdorff    %-13.6g %.6g\n", d.hausdorff, d.hausdorff / diag);
        std::printf("mean         %-13.6g %.6g\n", d.mean, d.mean / diag);
        std::printf("rms          %-13.6g %.6g\n", d.rms, d.rms / diag);
        std::printf("A->B max     %-13.6g %.6g\n", d.a_to_b_max, d.a_to_b_max / diag);
        std::printf("B->A max     %-13.6g %.6g\n", d.b_to_a_max, d.b_to_a_max / diag);
        std::printf("samples      %u on A, %u on B\n", d.samples_a, d.samples_b);
      }
      return int(kExitOk);
    };
  });
}

}  // namespace semisimp::cli
