// `icocal design`: the icosahedron design and its optimality figures.
#include <cstdio>

#include "app/commands.hpp"
#include "core/files/design_json.hpp"
#include "core/model/design.hpp"

namespace icocal::cli {

void addDesignCommand(CLI::App& cli, Run& run) {
  auto* cmd = cli.add_subcommand("design",
                                 "Show the 12 icosahedron targets and the design's "
                                 "moment matrix, G- and D-efficiency");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->callback([&run, json] {
    run = [json] {
      const auto& targets = icosahedronTargets();
      const DesignMetrics m = evaluateDesign(targets);
      if (*json) {
        std::printf("%s\n", icosahedronDesignToJson().dump(2).c_str());
        return 0;
      }
      std::printf(
          "Icosahedron design (Ye & Su 2015, Table 2): hold the device so that gravity\n"
          "points along each target, in the device's own axes.\n\n");
      std::printf("  pose      x        y        z      θx      θy      θz\n");
      for (int k = 0; k < kTargetCount; ++k) {
        const Vec3& t = targets[k];
        const Vec3 a = tiltAnglesDeg(t);
        std::printf("  %4d  %7.4f  %7.4f  %7.4f  %5.1f°  %5.1f°  %5.1f°\n", k + 1, t(0), t(1), t(2),
                    a(0), a(1), a(2));
      }
      std::printf("\nM⁻¹ (order v1 v2 v3 v1² v2² v3² v1v2 v1v3 v2v3):\n");
      for (int i = 0; i < 9; ++i) {
        std::printf(" ");
        for (int k = 0; k < 9; ++k) std::printf(" %6.2f", m.moment_inverse(i, k) + 0.0);
        std::printf("\n");
      }
      std::printf("\ndet M                 %.6e\n", m.det_moment);
      std::printf("max d(x) on |x| = 1   %.6f  (p = 9: G-optimal)\n", m.max_prediction_variance);
      std::printf("G-efficiency          %.2f %%\n", 100.0 * m.g_efficiency);
      std::printf("D-efficiency          %.2f %%\n", 100.0 * m.d_efficiency);
      return 0;
    };
  });
}

}  // namespace icocal::cli
