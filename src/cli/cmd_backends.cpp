// `landsight backends`: which backends this build has and which run on this machine.
#include <algorithm>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "landsight/backend.h"

namespace landsight::cli {

void add_backends_command(CLI::App& app, Action& action) {
  CLI::App* cmd = app.add_subcommand(
      "backends", "List the backends this build has and which run on this machine");
  cmd->footer(
      "Table columns: backend, compiled (built into this binary: yes/no), available (usable on "
      "this machine now: yes/no), stages (those with a port to it in this build), detail (why "
      "not, or the CPU feature / OpenCL device). Then what `auto` picks for each stage here: the "
      "first port of its preference order that is compiled in and available. The default of "
      "every command's --backend is the environment variable LANDSIGHT_BACKEND when set, else "
      "the build's default (CMake -DLANDSIGHT_DEFAULT_BACKEND, auto unless set).");
  cmd->callback([&action] {
    action = [] {
      std::vector<std::vector<std::string>> rows = {
          {"backend", "compiled", "available", "stages", "detail"}};
      for (Backend b : kAllBackends) {
        const BackendStatus s = backend_status(b);
        std::string stages;
        for (const char* stage : {"fast", "lk", "fit", "texton", "segment"}) {
          if (stage_has_port(stage, b)) stages += (stages.empty() ? "" : ",") + std::string(stage);
        }
        rows.push_back({std::string(backend_name(b)), s.compiled ? "yes" : "no",
                        s.available ? "yes" : "no", stages.empty() ? "-" : stages, s.detail});
      }
      constexpr std::size_t kPadded = 4;  // columns before the free-text detail
      std::vector<std::size_t> width(kPadded, 0);
      for (const auto& r : rows)
        for (std::size_t c = 0; c < kPadded; ++c) width[c] = std::max(width[c], r[c].size());
      std::ostringstream out;
      for (const auto& r : rows) {
        for (std::size_t c = 0; c < kPadded; ++c) out << r[c] << std::string(width[c] - r[c].size() + 2, ' ');
        out << r[kPadded] << '\n';
      }
      out << "\ndefault: " << backend_request_name(default_backend_request())
          << (backend_from_environment() ? " (from LANDSIGHT_BACKEND)" : " (built in)") << "\n"
          << "auto picks (preference order):\n";
      for (const char* stage : {"fast", "lk", "fit", "texton", "segment"}) {
        std::string order;
        for (Backend b : auto_preference(stage)) {
          if (stage_has_port(stage, b)) order += (order.empty() ? "" : " > ") + std::string(backend_name(b));
        }
        out << "  " << stage << std::string(9 - std::string_view(stage).size(), ' ')
            << backend_name(auto_backend(stage)) << std::string(8 - backend_name(auto_backend(stage)).size(), ' ')
            << "(" << order << ")\n";
      }
      std::cout << out.str();
      return 0;
    };
  });
}

}  // namespace landsight::cli
